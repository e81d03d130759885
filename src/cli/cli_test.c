/* cli_test.c — `airhybrid test [PATH ...]`: finds the scenario files under the paths, learns
 * what each holds (one forked probe per file), then runs every scenario in its own forked
 * process with its own Lua state (script_test.h), at most -j at a time, scenarios that others
 * compare with first, and prints one line per expectation in path order, whatever the
 * parallelism.  A worker that crashes, hangs past --timeout or fails to load costs its
 * scenario one failure, never the runner.  The modules: the planner (cli_test_plan.c), the
 * pool of workers (cli_test_pool.c), the JUnit writer (cli_test_junit.c) and the text
 * sanitising (cli_test_text.c); this file reads the options, prints the report and runs the
 * stages.
 */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "cli_options.h"
#include "cli_test.h"
#include "report.h"

static void help(void)
{
    printf("usage: airhybrid test [options] [PATH ...]\n\n"
           "Runs the scenarios under each PATH (a .lua file, or a directory searched\n"
           "recursively for *.lua; default ./scenarios, else the scenarios shipped next to\n"
           "the Lua library) and checks their `expect` tables (docs/scenarios.md).  Files and\n"
           "directories whose names start with '_' or '.' are helpers and are not loaded; a\n"
           "file that returns something other than a scenario table or a list of them is\n"
           "ignored.  Each scenario runs in its own process and Lua state.  Prints one line per\n"
           "expectation (PASS, FAIL or SKIP) in path order, then \"N passed, N failed\".\n"
           "Exit status 0 when every expectation passed, 1 when one failed or no scenario was\n"
           "found, 2 for a bad command line.\n\n");
    ah_args_help(stdout, AH_CMD_TEST);
}

/* ---- the report on stdout ---------------------------------------------------------------- */

/* Every line of text with the prefix, the scenario's characters sanitised. */
static void print_block(FILE *f, const char *prefix, const char *text)
{
    const char *p = text;
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        fputs(prefix, f);
        ah_tr_put_terminal(f, p, n);
        fputc('\n', f);
        p += n + (nl ? 1 : 0);
    }
}

/* "FAIL name: first line" with the other lines indented. */
static void print_line(const char *tag, const char *name, const char *text)
{
    const char *nl = strchr(text, '\n');
    printf("%s ", tag);
    ah_tr_put_terminal(stdout, name, strlen(name));
    fputs(": ", stdout);
    ah_tr_put_terminal(stdout, text, nl ? (size_t)(nl - text) : strlen(text));
    fputc('\n', stdout);
    if (nl) print_block(stdout, "    ", nl + 1);
}

/* The run's warnings (a consumption no car has, ...) on stderr as `airhybrid run` gives them,
 * naming the file and the scenario, after its lines on stdout. */
static void print_warnings(const ah_tr_entry *e)
{
    const json_t *ws = e->result ? json_object_get(e->result, "warnings") : NULL;
    size_t i;
    const json_t *w;
    if (json_array_size(ws) == 0) return;
    fflush(stdout);
    json_array_foreach(ws, i, w)
    {
        if (!json_is_string(w)) continue;
        fputs("airhybrid test: warning: ", stderr);
        ah_tr_put_terminal(stderr, e->path, strlen(e->path));
        fputs(" (", stderr);
        ah_tr_put_terminal(stderr, e->name, strlen(e->name));
        fputs("): ", stderr);
        ah_tr_put_terminal(stderr, json_string_value(w), json_string_length(w));
        fputc('\n', stderr);
    }
    fflush(stderr);
}

static void report_entry(const ah_tr_runner *R, const ah_tr_entry *e, ah_tr_counts *c)
{
    c->scenarios++;
    const char *skip = e->result ? ah_tr_jget_str(e->result, "skip") : NULL;
    ah_tr_buf m = {0};
    if (e->error) {
        ah_tr_message_text(e->error, R->to->verbose, &m);
        print_line("FAIL", e->name, m.p);
        c->failed++;
    } else if (skip) {
        print_line("SKIP", e->name, skip);
        c->skipped++;
    } else {
        const json_t *rs = e->result ? json_object_get(e->result, "results") : NULL;
        size_t i;
        const json_t *r;
        json_array_foreach(rs, i, r)
        {
            const char *st = ah_tr_jget_str(r, "status"), *text = ah_tr_jget_str(r, "text");
            const char *detail = ah_tr_jget_str(r, "detail");
            int pass = st && strcmp(st, "pass") == 0, sk = st && strcmp(st, "skip") == 0;
            print_line(pass ? "PASS" : sk ? "SKIP" : "FAIL", e->name, text ? text : "?");
            if (!pass && !sk && detail) print_block(stdout, "    why: ", detail);
            if (pass) c->passed++;
            else if (sk) c->skipped++;
            else c->failed++;
        }
        if (!rs || json_array_size(rs) == 0) {
            print_line("SKIP", e->name, "its expect table checks nothing");
            c->skipped++;
        }
    }
    free(m.p);
    if (e->output && *e->output) print_block(stdout, "    | ", e->output);
    print_warnings(e);
}

/* Reports every finished entry not reported yet, up to the first one still running: the
 * output streams in path order whatever the order the workers finish in. */
static void flush_reports(ah_tr_runner *R)
{
    while (R->next_print < R->nentries) {
        const ah_tr_entry *e = &R->entries[R->next_print];
        if (e->kind != AH_TR_SUMMARY) {
            if (e->state != AH_TR_DONE) break;
            report_entry(R, e, &R->c);
        }
        R->next_print++;
    }
    fflush(stdout);
}

/* ---- the stages ------------------------------------------------------------------------- */

/* The options into to and the paths: -1 go on, 0 help was printed, 2 a bad command line. */
static int parse_options(test_opts *to, ah_args *a, int argc, char **argv, const char **paths,
                         int *np)
{
    memset(to, 0, sizeof *to);
    ah_script_opts_defaults(&to->so);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    to->jobs = ncpu > 0 ? (int)(ncpu > 64 ? 64 : ncpu) : 1;
    to->timeout = 300.0;
    ah_args_init(a, AH_CMD_TEST, "airhybrid test", argc, argv);
    int r;
    while ((r = ah_args_next(a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) return 2;
        if (r == AH_ARGS_WORD) {
            if (*np >= 256) return ah_usage_error(a->cmd_name, "at most 256 paths at a time");
            paths[(*np)++] = a->value;
            continue;
        }
        int s = ah_args_script(a, &to->so);
        if (s == AH_ARGS_ERROR) return 2;
        if (s) continue;
        switch (a->opt->id) {
        case AH_O_HELP: help(); return 0;
        case AH_O_JOBS: to->jobs = (int)a->number; break;
        case AH_O_FILTER: to->filter = a->value; break;
        case AH_O_JUNIT: to->junit = a->value; break;
        case AH_O_TIMEOUT: to->timeout = a->number; break;
        case AH_O_VERBOSE: to->verbose = 1; break;
        case AH_O_NO_FORK: to->no_fork = 1; break;
        default: return ah_usage_error(a->cmd_name, "--%s is not handled", a->opt->name);
        }
    }
    ah_args_cycles_env(a, &to->so);
    char err[4096];
    if (to->junit && ah_out_check_writable(to->junit, err, sizeof err)) {
        fprintf(stderr, "airhybrid test: --junit: %s\n", err);
        return 2;
    }
    return -1;
}

/* No PATH: ./scenarios, else the scenarios shipped next to the Lua library. */
static int default_paths(const char **paths, int *np, char *dflt, size_t n)
{
    struct stat st;
    if (*np > 0) return 0;
    if (stat("scenarios", &st) == 0 && S_ISDIR(st.st_mode)) {
        paths[(*np)++] = "scenarios";
    } else if (ah_script_lua_dir()) {
        snprintf(dflt, n, "%s/../scenarios", ah_script_lua_dir());
        paths[(*np)++] = dflt;
    } else {
        return ah_usage_error("airhybrid test", "no ./scenarios directory and no Lua library to "
                                                "find the shipped scenarios by: give a PATH");
    }
    return 0;
}

/* The totals, and the exit status: 1 when something failed, nothing was found (a mistyped
 * path or --filter must not pass a CI job) or the report could not be written. */
static int print_totals(const ah_tr_runner *R)
{
    const ah_tr_counts *c = &R->c;
    if (c->scenarios == 0)
        printf("no scenarios found under the given paths%s\n", R->to->filter ? " (--filter)" : "");
    printf("%d scenarios, %d skipped\n", c->scenarios, c->skipped);
    printf("%d passed, %d failed\n", c->passed, c->failed);
    int rc = c->failed || c->scenarios == 0 ? 1 : 0;
    if (ah_cli_flush_stdout("airhybrid test")) rc = 1;
    return rc;
}

static void runner_free(ah_tr_runner *R)
{
    for (size_t i = 0; i < R->nfiles; i++) {
        free(R->files[i].path);
        free(R->files[i].error);
        json_decref(R->files[i].probe);
    }
    for (size_t i = 0; i < R->nentries; i++) {
        ah_tr_entry *e = &R->entries[i];
        free(e->path);
        free(e->name);
        free(e->error);
        free(e->output);
        json_decref(e->result);
    }
    free(R->files);
    free(R->entries);
    json_decref(R->others);
}

int ah_cmd_test(int argc, char **argv)
{
    test_opts to;
    ah_args args; /* holds the --cycles directories and --set overrides the workers read */
    const char *paths[256];
    int np = 0, rc;
    static char dflt[PATH_MAX];
    if ((rc = parse_options(&to, &args, argc, argv, paths, &np)) >= 0) return rc;
    if (default_paths(paths, &np, dflt, sizeof dflt)) return 2;

    ah_tr_runner R;
    memset(&R, 0, sizeof R);
    R.to = &to;
    R.report = flush_reports;
    if (!(R.others = json_object())) return ah_usage_error("airhybrid test", "out of memory");
    if (ah_tr_find_files(&R, paths, np, "airhybrid test")) {
        runner_free(&R);
        return 2;
    }
    if (!to.no_fork) ah_tr_catch_signals(); /* passed on to the workers, which are reaped */
    double t0 = ah_tr_now();
    int sig = ah_tr_run_pool(&R, &ah_tr_probe_phase);
    if (!sig) {
        ah_tr_plan(&R);
        flush_reports(&R); /* files that did not load, skipped scenarios, before the first run */
        sig = ah_tr_run_pool(&R, &ah_tr_run_phase);
    }
    if (sig) {
        fflush(stdout);
        fprintf(stderr, "airhybrid test: stopped by %s; the workers were stopped and reaped\n",
                strsignal(sig));
        runner_free(&R);
        return 128 + sig;
    }
    flush_reports(&R); /* what is left (and all of it when nothing had to run) */
    rc = print_totals(&R);
    char err[4096];
    if (to.junit && ah_tr_write_junit(&R, &R.c, ah_tr_now() - t0, err, sizeof err)) {
        fprintf(stderr, "airhybrid test: --junit: %s\n", err);
        rc = 2;
    }
    runner_free(&R);
    return rc;
}
