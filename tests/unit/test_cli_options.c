/* test_cli_options.c — the option table and its parser (cli_options.h), each case with the
 * exact message a user sees: the one number grammar (no hex, no inf; the CSV reader's),
 * ranges (--memory-limit values that used to round to 0 or overflow size_t), an option given
 * twice, a fourth --cycles, did-you-mean, another command's option, relative --cycles made
 * absolute against the working directory, the help listing only a command's rows, and the
 * engine options of cycle, map and pv (comma lists, -deg rows, their wording). */
#define _XOPEN_SOURCE 700
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "ahtest.h"
#include "cli.h"
#include "cli_engine.h"
#include "cli_options.h"
#include "text.h"

#include "ahcapture.h"

/* Parses words (after the command word) for cmd; returns the last ah_args_next result and
 * leaves the script options in *so and stderr in R.err. */
static ah_args A;
static ah_script_opts SO;
static int LAST;

static int parse_run(int argc, char **argv)
{
    ah_script_opts_defaults(&SO);
    ah_args_init(&A, (unsigned)atoi(argv[0]), "airhybrid x", argc, argv);
    int r;
    while ((r = ah_args_next(&A)) == AH_ARGS_OPTION || r == AH_ARGS_WORD)
        if (r == AH_ARGS_OPTION && ah_args_script(&A, &SO) == AH_ARGS_ERROR) {
            r = AH_ARGS_ERROR;
            break;
        }
    LAST = r;
    return r == AH_ARGS_ERROR ? 2 : 0;
}

static void parse(unsigned cmd, const char *const *words)
{
    char c[16];
    snprintf(c, sizeof c, "%u", cmd);
    const char *args[16] = {c};
    for (int i = 0; words[i]; i++) args[i + 1] = words[i];
    run(parse_run, args);
}

#define WORDS(...) ((const char *const[]){__VA_ARGS__, NULL})

static void expect_error(unsigned cmd, const char *const *words, const char *msg)
{
    parse(cmd, words);
    if (R.rc != 2 || strstr(R.err, msg) == NULL)
        fail_msg("exit %d, stderr '%s', expected the message '%s'", R.rc, R.err, msg);
}

/* The grammar of text.h: what the CSV reader refuses, the command line refuses too. */
static void test_number_grammar(void **state)
{
    (void)state;
    double x = 0;
    assert_int_equal(ah_parse_decimal("0x10", 4, &x), AH_NUM_BAD);
    assert_int_equal(ah_parse_decimal("inf", 3, &x), AH_NUM_NONFINITE);
    assert_int_equal(ah_parse_decimal("1e999", 5, &x), AH_NUM_NONFINITE);
    assert_int_equal(ah_parse_decimal(" 1", 2, &x), AH_NUM_BAD);
    assert_int_equal(ah_parse_decimal("", 0, &x), AH_NUM_EMPTY);
    assert_int_equal(ah_parse_decimal("-2.5e-3", 7, &x), AH_NUM_OK);
    assert_true(x == -2.5e-3);
    expect_error(AH_CMD_RUN, WORDS("--dt", "0x10"),
                 "airhybrid x: --dt '0x10' is not a number: a time step > 0 s (a plain decimal "
                 "such as 2, 0.5 or 1e-3)");
    expect_error(AH_CMD_RUN, WORDS("--dt=nan"), "--dt 'nan' is not a number");
    double v;
    assert_int_equal(ah_parse_number("0x10", &v), -1); /* the engine options' parser */
}

/* Issue: 1e-9 rounded to 0 and 1e20 overflowed size_t (undefined behaviour); both silently
 * became the 256 MiB default. */
static void test_memory_limit(void **state)
{
    (void)state;
    expect_error(AH_CMD_RUN, WORDS("--memory-limit", "1e-9"),
                 "airhybrid x: --memory-limit 1e-9 is not allowed: from 1 to 1048576 MiB");
    expect_error(AH_CMD_TEST, WORDS("--memory-limit", "1e20"),
                 "airhybrid x: --memory-limit 1e20 is not allowed: from 1 to 1048576 MiB");
    parse(AH_CMD_LUA, WORDS("--memory-limit", "64"));
    assert_int_equal(R.rc, 0);
    assert_true(SO.memory_limit == (size_t)64 << 20);
}

static void test_repeats(void **state)
{
    (void)state;
    expect_error(AH_CMD_RUN, WORDS("--dt", "1", "--dt=2"),
                 "airhybrid x: --dt is given twice: once is allowed");
    /* a fourth --cycles was silently ignored */
    expect_error(AH_CMD_TEST, WORDS("--cycles", "a", "--cycles", "b", "--cycles", "c", "--cycles", "d"),
                 "airhybrid x: --cycles is given more than 3 times");
    parse(AH_CMD_TEST, WORDS("--cycles", "a", "--cycles", "b", "--cycles", "c"));
    assert_int_equal(R.rc, 0);
    assert_non_null(SO.data_dirs[2]);
    assert_null(SO.data_dirs[3]);
}

static void test_unknown(void **state)
{
    (void)state;
    expect_error(AH_CMD_RUN, WORDS("--jsno"),
                 "airhybrid x: unknown option --jsno: did you mean --json? (airhybrid x --help)");
    expect_error(AH_CMD_RUN, WORDS("--memory"),
                 "unknown option --memory: did you mean --memory-limit?");
    expect_error(AH_CMD_RUN, WORDS("--frobnicate"),
                 "airhybrid x: unknown option --frobnicate (airhybrid x --help)");
    expect_error(AH_CMD_RUN, WORDS("--junit", "x.xml"),
                 "airhybrid x: --junit is not an option of this command (it is one of: test; "
                 "airhybrid x --help)");
    expect_error(AH_CMD_LUA, WORDS("--no-fork"), "--no-fork is not an option of this command (it "
                                                 "is one of: test;");
    expect_error(AH_CMD_RUN, WORDS("--json=1"), "airhybrid x: --json takes no value ('--json=1')");
    expect_error(AH_CMD_RUN, WORDS("--csv"), "airhybrid x: --csv needs a value (FILE)");
    expect_error(AH_CMD_TEST, WORDS("-j", "0"),
                 "airhybrid x: -j 0 is not allowed: a whole number of jobs from 1 to 64");
    expect_error(AH_CMD_TEST, WORDS("-j2.5"), "-j 2.5 is not allowed");
    parse(AH_CMD_TEST, WORDS("-j3", "a", "--", "--b"));
    assert_int_equal(R.rc, 0);
}

/* Issue: a relative --cycles DIR was resolved against lua/airhybrid/, not the working
 * directory. */
static void test_cycles_absolute(void **state)
{
    (void)state;
    char cwd[4096], want[8192];
    assert_non_null(getcwd(cwd, sizeof cwd));
    parse(AH_CMD_RUN, WORDS("--cycles", "no_such_dir_here"));
    assert_int_equal(R.rc, 0);
    snprintf(want, sizeof want, "%s/no_such_dir_here", cwd);
    assert_string_equal(SO.data_dirs[0], want);
    parse(AH_CMD_RUN, WORDS("--cycles=."));
    assert_string_equal(SO.data_dirs[0], cwd);
    setenv("AH_CYCLES_DIR", "rel_env_dir", 1);
    ah_args_cycles_env(&A, &SO); /* a --cycles was given: the variable is not read */
    assert_string_equal(SO.data_dirs[0], cwd);
    parse(AH_CMD_TEST, WORDS("--trust"));
    ah_args_cycles_env(&A, &SO);
    snprintf(want, sizeof want, "%s/rel_env_dir", cwd);
    assert_string_equal(SO.data_dirs[0], want);
    assert_int_equal(SO.trusted, 1);
    unsetenv("AH_CYCLES_DIR");
}

static int help_run(int argc, char **argv)
{
    (void)argc;
    ah_args_help(stdout, (unsigned)atoi(argv[0]));
    return 0;
}

/* Each command lists only the options it takes (issue: pv and the global help listed
 * options the command refused). */
static void test_help(void **state)
{
    (void)state;
    char c[16];
    snprintf(c, sizeof c, "%u", (unsigned)AH_CMD_LUA);
    run(help_run, (const char *const[]){c, NULL});
    assert_non_null(strstr(R.out, "  --memory-limit MIB   Lua memory ceiling (MiB, default 256)\n"));
    assert_non_null(strstr(R.out, "(default 60 s for the script, 1 s per call; 0: no budget)"));
    assert_null(strstr(R.out, "--json"));
    assert_null(strstr(R.out, "--junit"));
    snprintf(c, sizeof c, "%u", (unsigned)AH_CMD_TEST);
    run(help_run, (const char *const[]){c, NULL});
    assert_non_null(strstr(R.out, "  -j N, --jobs N       scenarios run at the same time"));
    assert_null(strstr(R.out, "--time-budget"));
    assert_null(strstr(R.out, "--csv"));
}

/* cycle, map and pv read their engine options from the table (issue 10): a comma list
 * (AH_ARG_LIST) into a->list, the crank-angle row of a valve event with the control's index,
 * and the messages those commands always had. */
static int list_run(int argc, char **argv)
{
    ah_args_init(&A, AH_CMD_MAP, "airhybrid map", argc, argv);
    int r = ah_args_next(&A);
    if (r != AH_ARGS_OPTION) return 2;
    printf("%d %zu %d %.17g %.17g\n", (int)A.opt->id, A.opt->data, A.n_list, A.list[0],
           A.n_list > 1 ? A.list[1] : -1.0);
    return 0;
}

static void test_engine_list(void **state)
{
    (void)state;
    char want[128];
    /* inline, with the -deg row: two angles, as the words say */
    run(list_run, (const char *const[]){"map", "--intake-close-deg=200,250.5", NULL});
    assert_int_equal(R.rc, 0);
    snprintf(want, sizeof want, "%d %d 2 200 250.5\n", (int)AH_O_CONTROL_DEG,
             (int)AH_CTL_INTAKE_CLOSE);
    assert_string_equal(R.out, want);
    run(list_run, (const char *const[]){"map", "--fuel-mass", "1e-5", NULL});
    snprintf(want, sizeof want, "%d %d 1 1.0000000000000001e-05 -1\n", (int)AH_O_CONTROL,
             (int)AH_CTL_FUEL_MASS);
    assert_string_equal(R.out, want);
    expect_error(AH_CMD_MAP, WORDS("--intake-close", "1e-3,x"),
                 "airhybrid x: --intake-close 'x' is not a number (m^3 expected)");
    expect_error(AH_CMD_MAP, WORDS("--intake-close-deg", "1,,2"),
                 "airhybrid x: --intake-close-deg '' is not a number (crank degrees expected)");
    char many[33 * 2 + 1] = "";
    for (int i = 0; i < 33; i++) strcat(many, i ? ",1" : "1");
    expect_error(AH_CMD_PV, WORDS("--charging-close", many),
                 "airhybrid x: --charging-close has more than 32 values");
    /* the engine commands' wording for the parser's own messages */
    expect_error(AH_CMD_CYCLE, WORDS("--rpm"), "airhybrid x: --rpm needs a value\n");
    expect_error(AH_CMD_CYCLE, WORDS("--rpm", "0x10"),
                 "airhybrid x: --rpm '0x10' is not a number (rpm expected)");
    expect_error(AH_CMD_CYCLE, WORDS("--json=1"), "airhybrid x: --json takes no value\n");
    expect_error(AH_CMD_CYCLE, WORDS("--frction-b", "1"),
                 "airhybrid x: unknown option --frction-b; did you mean --friction-b? "
                 "(airhybrid x --help)");
    expect_error(AH_CMD_CYCLE, WORDS("--plot", "x"),
                 "airhybrid x: unknown option --plot (airhybrid x --help lists the options)");
    /* an engine number given again: the last counts, as it always did */
    parse(AH_CMD_CYCLE, WORDS("--rpm", "1000", "--rpm=2000", "--help=x"));
    assert_int_equal(R.rc, 0);
}

/* The control rows name ah_control_defs' options: one row per control with its index, and a
 * -deg row exactly for the valve events. */
static void test_engine_rows(void **state)
{
    (void)state;
    for (int k = 0; k < AH_CTL_COUNT; k++) {
        const ah_control_def *d = &ah_control_defs[k];
        char deg[64];
        snprintf(deg, sizeof deg, "%s-deg", d->opt);
        int plain = 0, angle = 0;
        for (size_t r = 0; r < ah_option_count; r++) {
            const ah_option *o = &ah_option_table[r];
            if (strcmp(o->name, d->opt) == 0)
                plain += o->id == AH_O_CONTROL && o->data == (size_t)k &&
                         o->cmds == AH_CMDS_ENGINE && o->arg == AH_ARG_LIST;
            if (strcmp(o->name, deg) == 0)
                angle += o->id == AH_O_CONTROL_DEG && o->data == (size_t)k &&
                         o->cmds == AH_CMDS_ENGINE && o->arg == AH_ARG_LIST;
        }
        if (plain != 1 || angle != (d->valve ? 1 : 0))
            fail_msg("control %s: %d rows, %d -deg rows (expected 1 and %d)", d->opt, plain,
                     angle, d->valve);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_number_grammar), cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_repeats),        cmocka_unit_test(test_unknown),
        cmocka_unit_test(test_cycles_absolute), cmocka_unit_test(test_help),
        cmocka_unit_test(test_engine_list),    cmocka_unit_test(test_engine_rows),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    free(R.out);
    free(R.err);
    return rc;
}
