/* cli_options.c — the option table of the script-running commands and its parser (see
 * cli_options.h). */
#define _XOPEN_SOURCE 700 /* realpath */
#include "cli_options.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "report_figures.h"
#include "text.h"

#define RUN AH_CMD_RUN
#define TEST AH_CMD_TEST
#define INFO AH_CMD_CYCLE_INFO
#define LUA AH_CMD_LUA

/* ORDER OPTION: a command's --help lists its rows in this order.  Rows sharing an id differ
 * only in their help text and the commands they serve; no command takes two rows of one
 * name. */
const ah_option ah_option_table[] = {
    {"json", 0, AH_ARG_FLAG, 0, RUN, AH_O_JSON, NULL, 0, 0, NULL,
     "the summary as JSON on stdout (SI units)"},
    {"json", 0, AH_ARG_FLAG, 0, INFO, AH_O_JSON, NULL, 0, 0, NULL,
     "the statistics as JSON on stdout (SI units)"},
    {"csv", 0, AH_ARG_PATH, 0, RUN, AH_O_CSV, "FILE", 0, 0, NULL,
     "the time series of one scenario, one row per step (\"-\": stdout)"},
    {"report", 0, AH_ARG_PATH, 0, RUN, AH_O_REPORT, "DIR", 0, 0, NULL,
     "write a report of one scenario, or the comparison of two, into\n"
     "DIR (created if missing): summary.json, the time series, the\n"
     "paper's Figures 7-11, the operating points, their histogram,\n"
     "the energy audit and the tank's temperature and exergy as SVG\n"
     "and PNG, and report.html (default job: DIR is ./" AH_REPORT_DEFAULT_DIR ")"},
    {"no-report", 0, AH_ARG_FLAG, 0, RUN, AH_O_NO_REPORT, NULL, 0, 0, NULL,
     "the default job without its report"},
    {"output-every", 0, AH_ARG_TEXT, 0, RUN, AH_O_OUTPUT_EVERY, "N|Ts", 0, 0, NULL,
     "the time series of --csv and --report every N steps or every T\n"
     "seconds (e.g. 10, 1s; default: every step); the summary still\n"
     "counts every step"},
    {"window", 0, AH_ARG_TEXT, 0, RUN, AH_O_WINDOW, "T0:T1", 0, 0, NULL,
     "the report also draws the mode strip over T0 <= t <= T1 (s;\n"
     "numbers, T0 < T1, within the cycle): modes_window.svg/png"},
    {"dt", 0, AH_ARG_NUMBER, AH_OPTF_MIN_OPEN, RUN | AH_CMD_OPTIMIZE, AH_O_DT, "S", 0, DBL_MAX, "a time step > 0 s",
     "override the scenarios' time step (s)"},
    {"no-correct", 0, AH_ARG_FLAG, 0, RUN, AH_O_NO_CORRECT, NULL, 0, 0, NULL,
     "skip the charge-balance correction runs"},
    {"jobs", 'j', AH_ARG_WHOLE, 0, TEST, AH_O_JOBS, "N", 1, 64, "a whole number of jobs from 1 to 64",
     "scenarios run at the same time (default: the number of CPUs)"},
    {"filter", 0, AH_ARG_TEXT, 0, TEST, AH_O_FILTER, "TEXT", 0, 0, NULL,
     "only scenarios whose name or file path contains TEXT (plain\n"
     "text, not a pattern; the scenarios they compare with still run)"},
    {"junit", 0, AH_ARG_PATH, 0, TEST, AH_O_JUNIT, "FILE", 0, 0, NULL,
     "also write JUnit XML (a testsuite per scenario, a testcase per\n"
     "expectation), atomically"},
    {"vehicle", 0, AH_ARG_PATH, 0, INFO, AH_O_VEHICLE, "FILE.lua", 0, 0, NULL,
     "take the vehicle of this scenario for the traction energy"},
    {"export", 0, AH_ARG_TEXT, 0, INFO, AH_O_EXPORT, "FMT FILE", 0, 0, NULL,
     "also write the cycle to FILE in format FMT (one of those above;\n"
     "FILE \"-\": stdout, the cycle alone), to run it through the peer"},
    {"cycles", 0, AH_ARG_PATH, AH_OPTF_REPEAT, RUN | LUA | AH_CMD_OPTIMIZE | AH_CMD_SWEEP,
     AH_O_CYCLES, "DIR", 0, 0, NULL,
     "a data directory scripts may read (NAME.csv cycles), relative to\n"
     "the working directory; up to 3 times"},
    {"cycles", 0, AH_ARG_PATH, AH_OPTF_REPEAT, TEST | INFO, AH_O_CYCLES, "DIR", 0, 0, NULL,
     "a data directory to find NAME.csv cycles in, relative to the\n"
     "working directory; up to 3 times (default $AH_CYCLES_DIR when set)"},
    {"trust", 0, AH_ARG_FLAG, 0, AH_CMDS_ALL, AH_O_TRUST, NULL, 0, 0, NULL,
     "lift the Lua sandbox (your own scripts: docs/security.md)"},
    {"memory-limit", 0, AH_ARG_NUMBER, 0, AH_CMDS_SCRIPT & ~TEST, AH_O_MEMORY_LIMIT, "MIB", 1,
     1048576, "from 1 to 1048576 MiB", "Lua memory ceiling (MiB, default 256)"},
    {"memory-limit", 0, AH_ARG_NUMBER, 0, TEST, AH_O_MEMORY_LIMIT, "MIB", 1, 1048576,
     "from 1 to 1048576 MiB", "Lua memory ceiling per scenario (MiB, default 256)"},
    {"time-budget", 0, AH_ARG_NUMBER, 0, RUN | AH_CMD_OPTIMIZE | AH_CMD_SWEEP, AH_O_TIME_BUDGET,
     "S", 0, 1e9, "from 0 to 1e9 s (0: no budget)",
     "CPU seconds each scenario load and each strategy call may take\n"
     "(default 10 s per load, 1 s per call; 0: no budget)"},
    {"time-budget", 0, AH_ARG_NUMBER, 0, LUA, AH_O_TIME_BUDGET, "S", 0, 1e9,
     "from 0 to 1e9 s (0: no budget)",
     "CPU seconds the script (and each strategy call) may take\n"
     "(default 60 s for the script, 1 s per call; 0: no budget)"},
    {"max-steps", 0, AH_ARG_NUMBER, 0, AH_CMDS_SCRIPT, AH_O_MAX_STEPS, "N", 1, 1e12,
     "from 1 to 1e12 steps",
     "the most steps a run may take, checked when the scenario loads\n"
     "(default 3e7: 83 h of driving at dt = 0.01 s)"},
    {"run-budget", 0, AH_ARG_NUMBER, 0, AH_CMDS_SCRIPT, AH_O_RUN_BUDGET, "S", 0, 1e9,
     "from 0 to 1e9 s (0: no budget)",
     "CPU seconds one whole run of an untrusted scenario may take\n"
     "(default 600 s; 0: no budget)"},
    {"set", 0, AH_ARG_TEXT, AH_OPTF_MANY, RUN | AH_CMD_OPTIMIZE | AH_CMD_SWEEP, AH_O_SET,
     "PATH=VALUE", 0, 0, NULL,
     "set a scenario field or strategy parameter before validation\n"
     "(repeatable): tank.volume=0.08, strategy.fill_target=0.6"},
    {"set", 0, AH_ARG_TEXT, AH_OPTF_MANY, TEST, AH_O_SET, "PATH=VALUE", 0, 0, NULL,
     "set a field or strategy parameter of every scenario before\n"
     "its validation (repeatable; docs/scripting.md)"},
    {"timeout", 0, AH_ARG_NUMBER, AH_OPTF_MIN_OPEN, TEST, AH_O_TIMEOUT, "S", 0, 1e9,
     "a wall time > 0 s and <= 1e9 s",
     "stop a scenario's process after S s of wall time (default 300)"},
    {"verbose", 0, AH_ARG_FLAG, 0, TEST, AH_O_VERBOSE, NULL, 0, 0, NULL,
     "show ignored files and the Lua tracebacks of errors"},
    {"no-fork", 0, AH_ARG_FLAG, 0, TEST, AH_O_NO_FORK, NULL, 0, 0, NULL,
     "run in this process, one scenario after the other (for\n"
     "debuggers and leak checkers: a crash then ends the runner)"},
    /* airhybrid optimize (cli_optimize.c) */
    {"json", 0, AH_ARG_FLAG, 0, AH_CMD_OPTIMIZE, AH_O_JSON, NULL, 0, 0, NULL,
     "one JSON object: predicted_fuel_energy_J, replay (as run --json),\n"
     "state, grid, stages, wall_time_s, ..."},
    {"schedule", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_SCHEDULE, "FILE", 0, 0, NULL,
     "write the schedule (time_s, mode, gear, ..., equivalence_factor)"},
    {"csv", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_CSV, "FILE", 0, 0, NULL,
     "the replay's time series, one row per step (\"-\": stdout)"},
    {"report", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_REPORT, "DIR", 0, 0, NULL,
     "the replay's run report; with --compare, beside that scenario's"},
    {"compare", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_COMPARE, "SCENARIO", 0, 0, NULL,
     "the strategy run to set beside the optimum in the report"},
    {"grid", 0, AH_ARG_WHOLE, 0, AH_CMD_OPTIMIZE, AH_O_GRID, "N", 2, 10001,
     "a whole number of levels from 2 to 10001",
     "tank pressure levels (default 101)"},
    {"temperature-grid", 0, AH_ARG_WHOLE, 0, AH_CMD_OPTIMIZE, AH_O_TEMPERATURE_GRID, "N", 2,
     1001, "a whole number of levels from 2 to 1001",
     "tank temperature levels of the full state (default 13)"},
    {"stage", 0, AH_ARG_NUMBER, AH_OPTF_MIN_OPEN, AH_CMD_OPTIMIZE, AH_O_STAGE, "S", 0, DBL_MAX,
     "a stage > 0 s (a multiple of dt dividing the cycle)",
     "stage length, s: a multiple of dt dividing the cycle (default dt)"},
    {"end", 0, AH_ARG_TEXT, 0, AH_CMD_OPTIMIZE, AH_O_END, "E", 0, 0, NULL,
     "charge-sustaining (default: the tank ends at least at its initial\n"
     "pressure, i.e. internal energy), free, or fixed (at it, within\n"
     "0.5 % or one grid cell)"},
    {"modes", 0, AH_ARG_TEXT, 0, AH_CMD_OPTIMIZE, AH_O_MODES, "LIST", 0, 0, NULL,
     "modes the optimum may use, comma-separated (default: every mode\n"
     "with a tank, supercharge where not dominated; idle, cutoff,\n"
     "conventional without)"},
    {"state", 0, AH_ARG_TEXT, 0, AH_CMD_OPTIMIZE, AH_O_STATE, "S", 0, 0, NULL,
     "auto (default), pressure, or full (pressure and temperature)"},
    {"jobs", 'j', AH_ARG_WHOLE, 0, AH_CMD_OPTIMIZE, AH_O_JOBS, "N", 1, 64,
     "a whole number of threads from 1 to 64", "threads for the stage loop (default 1)"},
    /* sweep (docs/studies.md) */
    {"jobs", 'j', AH_ARG_WHOLE, 0, AH_CMD_SWEEP, AH_O_JOBS, "N", 1, 256,
     "a whole number of workers from 1 to 256",
     "worker processes (default: the number of CPUs)"},
    {"out", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_OUT, "FILE", 0, 0, NULL,
     "the CSV (default results.csv; -: stdout, at the end); it must\n"
     "not exist, unless"},
    {"resume", 0, AH_ARG_FLAG, 0, AH_CMD_SWEEP, AH_O_RESUME, NULL, 0, 0, NULL,
     "continue FILE: the points it holds are kept, the rest run"},
    {"json", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_JSON_FILE, "FILE", 0, 0, NULL,
     "also the rows as JSON"},
    {"report", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_REPORT, "DIR", 0, 0, NULL,
     "figures: main effects, heat map, Pareto front (index.html)"},
    {"shard", 0, AH_ARG_TEXT, 0, AH_CMD_SWEEP, AH_O_SHARD, "K/N", 0, 0, NULL,
     "only the points with (id - 1) mod N = K - 1"},
    {"merge", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_MERGE, "OUT", 0, 0, NULL,
     "join the shard files given as words into OUT, exactly the\n"
     "file one run writes"},
    {"slurm", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_SLURM, "DIR", 0, 0, NULL,
     "write DIR/sweep.sbatch (a job array, one task per shard) and\n"
     "DIR/merge.sbatch (the merge after it)"},
    {"shards", 0, AH_ARG_WHOLE, 0, AH_CMD_SWEEP, AH_O_SHARDS, "N", 1, 100000,
     "a whole number from 1 to 100000",
     "array tasks of --slurm (default 8, at most the points)"},
    {"submit", 0, AH_ARG_FLAG, 0, AH_CMD_SWEEP, AH_O_SUBMIT, NULL, 0, 0, NULL,
     "with --slurm: submit both with sbatch, print the job ids"},
    {"partition", 0, AH_ARG_TEXT, 0, AH_CMD_SWEEP, AH_O_PARTITION, "P", 0, 0, NULL,
     "#SBATCH --partition of the --slurm jobs"},
    {"time", 0, AH_ARG_TEXT, 0, AH_CMD_SWEEP, AH_O_TIME_LIMIT, "T", 0, 0, NULL,
     "#SBATCH --time of each array task"},
    {"quiet", 0, AH_ARG_FLAG, 0, AH_CMD_SWEEP, AH_O_QUIET, NULL, 0, 0, NULL,
     "no progress line and no final line on stderr"},
    {"quiet", 0, AH_ARG_FLAG, 0, RUN, AH_O_QUIET, NULL, 0, 0, NULL,
     "no progress line on stderr (shown only on a terminal, for\n"
     "runs longer than about a second)"},
    {"help", 'h', AH_ARG_FLAG, 0, AH_CMDS_ALL, AH_O_HELP, NULL, 0, 0, NULL,
     "this text"},
};
const size_t ah_option_count = sizeof ah_option_table / sizeof ah_option_table[0];

void ah_args_init(ah_args *a, unsigned cmd, const char *cmd_name, int argc, char **argv)
{
    memset(a, 0, sizeof *a);
    a->cmd = cmd;
    a->cmd_name = cmd_name;
    a->argc = argc;
    a->argv = argv;
    a->i = 1;
}

/* The row of cmd named name (long, or the short letter when len is 0 and name[0] is it). */
static const ah_option *find_row(unsigned cmd, const char *name, size_t len, char letter)
{
    for (size_t k = 0; k < ah_option_count; k++) {
        const ah_option *r = &ah_option_table[k];
        if (!(r->cmds & cmd)) continue;
        if (letter ? r->short_name == letter
                   : strlen(r->name) == len && strncmp(r->name, name, len) == 0)
            return r;
    }
    return NULL;
}

/* "run, lua": the commands with a row of this name, for "an option of ..." */
static void commands_taking(const char *name, size_t len, char *out, size_t n)
{
    static const struct {
        unsigned bit;
        const char *name;
    } cmds[] = {{AH_CMD_RUN, "run"},       {AH_CMD_TEST, "test"},
                {AH_CMD_CYCLE_INFO, "cycle-info"}, {AH_CMD_LUA, "lua"},
                {AH_CMD_OPTIMIZE, "optimize"}, {AH_CMD_SWEEP, "sweep"}};
    unsigned bits = 0;
    for (size_t k = 0; k < ah_option_count; k++)
        if (strlen(ah_option_table[k].name) == len &&
            strncmp(ah_option_table[k].name, name, len) == 0)
            bits |= ah_option_table[k].cmds;
    out[0] = '\0';
    for (size_t c = 0; c < sizeof cmds / sizeof cmds[0]; c++)
        if (bits & cmds[c].bit) {
            size_t used = strlen(out);
            snprintf(out + used, n - used, "%s%s", used ? ", " : "", cmds[c].name);
        }
}

/* The message for an option cmd does not take: another command's, a near miss, or none. */
static int unknown_option(const ah_args *a, const char *word, const char *name, size_t len)
{
    char other[128], shown[80];
    snprintf(shown, sizeof shown, "%.*s", (int)(len < 64 ? len : 64), name);
    commands_taking(name, len, other, sizeof other);
    if (other[0])
        return ah_usage_error(a->cmd_name, "%s is not an option of this command (it is one of: %s; "
                              "%s --help)", word, other, a->cmd_name);
    const char *best = NULL;
    size_t best_d = SIZE_MAX, wl = strlen(shown);
    for (size_t k = 0; k < ah_option_count; k++) {
        const ah_option *r = &ah_option_table[k];
        if (!(r->cmds & a->cmd)) continue;
        size_t d = ah_edit_distance(shown, r->name);
        /* a word the user cut short is as good as one slip */
        if (wl >= 3 && wl < strlen(r->name) && strncmp(r->name, shown, wl) == 0 && d > 1) d = 1;
        if (d < best_d) best_d = d, best = r->name;
    }
    if (best && best_d <= 2 && best_d < wl)
        return ah_usage_error(a->cmd_name, "unknown option %s: did you mean --%s? (%s --help)",
                              word, best, a->cmd_name);
    return ah_usage_error(a->cmd_name, "unknown option %s (%s --help)", word, a->cmd_name);
}

/* Checks the argument of row r against its kind and range. */
static int take_argument(ah_args *a, const ah_option *r, const char *shown)
{
    if (r->arg == AH_ARG_TEXT || r->arg == AH_ARG_PATH) {
        if (r->arg == AH_ARG_PATH && a->value[0] == '\0')
            return ah_usage_error(a->cmd_name, "%s needs a %s name, not an empty word", shown,
                                  r->metavar && strcmp(r->metavar, "DIR") == 0 ? "directory"
                                                                               : "file");
        return 0;
    }
    double x;
    ah_num_result nr = ah_parse_decimal(a->value, strlen(a->value), &x);
    if (nr != AH_NUM_OK)
        return ah_usage_error(a->cmd_name,
                              "%s '%.64s' is not a number: %s (a plain decimal such as 2, 0.5 "
                              "or 1e-3)",
                              shown, a->value, r->allowed);
    int low = (r->flags & AH_OPTF_MIN_OPEN) ? !(x > r->min) : !(x >= r->min);
    if (low || !(x <= r->max) || (r->arg == AH_ARG_WHOLE && x != floor(x)))
        return ah_usage_error(a->cmd_name, "%s %s is not allowed: %s", shown, a->value,
                              r->allowed);
    a->number = x;
    return 0;
}

/* One option word at a->argv[a->i]: "--name", "--name=value", "-x", "-xVALUE". */
static int take_option(ah_args *a, const char *w)
{
    const ah_option *r;
    const char *inline_value = NULL;
    char shown[80];
    a->i++;
    if (w[1] == '-') {
        const char *name = w + 2, *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        if (!(r = find_row(a->cmd, name, len, 0))) return unknown_option(a, w, name, len);
        if (eq) inline_value = eq + 1;
        snprintf(shown, sizeof shown, "--%s", r->name);
    } else {
        if (!(r = find_row(a->cmd, NULL, 0, w[1]))) return unknown_option(a, w, w + 1, strlen(w + 1));
        if (w[2]) inline_value = w + 2;
        snprintf(shown, sizeof shown, "-%c", r->short_name);
    }
    a->opt = r;
    a->value = NULL;
    if (r->arg == AH_ARG_FLAG) {
        if (inline_value)
            return ah_usage_error(a->cmd_name, "%s takes no value ('%s')", shown, w);
        a->seen[r->id] = 1;
        return AH_ARGS_OPTION;
    }
    if (!inline_value && a->i >= a->argc)
        return ah_usage_error(a->cmd_name, "%s needs a value (%s)", shown, r->metavar);
    a->value = inline_value ? inline_value : a->argv[a->i++];
    int most = (r->flags & AH_OPTF_REPEAT) ? AH_ARGS_MAX_REPEAT : 1;
    if (!(r->flags & AH_OPTF_MANY) && a->seen[r->id] >= most)
        return most == 1 ? ah_usage_error(a->cmd_name, "--%s is given twice: once is allowed",
                                          r->name)
                         : ah_usage_error(a->cmd_name, "--%s is given more than %d times",
                                          r->name, most);
    if (a->seen[r->id] < 255) a->seen[r->id]++;
    if (take_argument(a, r, shown)) return AH_ARGS_ERROR;
    return AH_ARGS_OPTION;
}

int ah_args_next(ah_args *a)
{
    a->opt = NULL;
    a->value = NULL;
    if (a->i >= a->argc) return AH_ARGS_END;
    const char *w = a->argv[a->i];
    if (!a->rest && strcmp(w, "--") == 0) {
        a->rest = 1;
        a->i++;
        return ah_args_next(a);
    }
    if (a->rest || w[0] != '-' || w[1] == '\0') {
        if (a->stop_at_word) {
            a->value = w;
            return AH_ARGS_WORD; /* a->i stays at the word: the caller takes the rest */
        }
        a->i++;
        a->value = w;
        return AH_ARGS_WORD;
    }
    return take_option(a, w) == AH_ARGS_OPTION ? AH_ARGS_OPTION : AH_ARGS_ERROR;
}

/* A directory named on the command line, absolute against the working directory (scripts
 * open their data from other directories: issue of relative --cycles).  The directory need
 * not exist: a scenario that needs it says so. */
static int absolute_dir(const ah_args *a, const char *dir, char *out, size_t n)
{
    char real[4096];
    if (realpath(dir, real)) {
        snprintf(out, n, "%s", real);
        return 0;
    }
    if (dir[0] == '/') {
        if (strlen(dir) >= n) return ah_usage_error(a->cmd_name, "--cycles: the name is too long");
        snprintf(out, n, "%s", dir);
        return 0;
    }
    char cwd[4096];
    if (!getcwd(cwd, sizeof cwd))
        return ah_usage_error(a->cmd_name, "--cycles %s: the working directory is unknown: %s",
                              dir, strerror(errno));
    size_t lc = strlen(cwd), ld = strlen(dir);
    if (lc + 1 + ld >= n) return ah_usage_error(a->cmd_name, "--cycles: the name is too long");
    memcpy(out, cwd, lc);
    out[lc] = '/';
    memcpy(out + lc + 1, dir, ld + 1);
    return 0;
}

int ah_args_script(ah_args *a, ah_script_opts *so)
{
    switch (a->opt->id) {
    case AH_O_TRUST:
        so->trusted = 1;
        return 1;
    case AH_O_CYCLES:
        if (absolute_dir(a, a->value, a->dirs[a->n_dirs], sizeof a->dirs[0]))
            return AH_ARGS_ERROR;
        so->data_dirs[a->n_dirs] = a->dirs[a->n_dirs];
        a->n_dirs++;
        return 1;
    case AH_O_TIME_BUDGET:
        so->time_budget = so->call_budget = a->number > 0 ? a->number : AH_SCRIPT_NO_BUDGET;
        return 1;
    case AH_O_MAX_STEPS:
        so->max_steps = a->number;
        return 1;
    case AH_O_RUN_BUDGET:
        so->run_budget = a->number > 0 ? a->number : AH_SCRIPT_NO_BUDGET;
        return 1;
    case AH_O_MEMORY_LIMIT:
        /* the range keeps the product finite and far below SIZE_MAX on 64-bit systems; the
         * test is for the others */
        if (!(a->number * 1048576.0 < (double)SIZE_MAX))
            return ah_usage_error(a->cmd_name, "--memory-limit %s is not allowed: %s", a->value,
                                  a->opt->allowed);
        so->memory_limit = (size_t)(a->number * 1048576.0);
        return 1;
    case AH_O_SET: {
        char err[512];
        if (ah_override_check(a->value, err, sizeof err))
            return ah_usage_error(a->cmd_name, "--set %s", err);
        if (a->n_sets >= AH_OVERRIDE_MAX)
            return ah_usage_error(a->cmd_name, "at most %d --set options", AH_OVERRIDE_MAX);
        a->sets[a->n_sets++] = a->value;
        so->overrides = a->sets;
        so->n_overrides = a->n_sets;
        return 1;
    }
    default:
        return 0;
    }
}

void ah_args_cycles_env(ah_args *a, ah_script_opts *so)
{
    const char *env = getenv("AH_CYCLES_DIR");
    if (a->n_dirs > 0 || !env || !env[0]) return;
    if (absolute_dir(a, env, a->dirs[0], sizeof a->dirs[0])) return;
    so->data_dirs[0] = a->dirs[0];
    a->n_dirs = 1;
}

void ah_args_help(FILE *f, unsigned cmd)
{
    fprintf(f, "Options:\n");
    for (size_t k = 0; k < ah_option_count; k++) {
        const ah_option *r = &ah_option_table[k];
        if (!(r->cmds & cmd)) continue;
        char head[64];
        if (r->short_name && r->metavar)
            snprintf(head, sizeof head, "-%c %s, --%s %s", r->short_name, r->metavar, r->name,
                     r->metavar);
        else if (r->short_name)
            snprintf(head, sizeof head, "-%c, --%s", r->short_name, r->name);
        else
            snprintf(head, sizeof head, "--%s%s%s", r->name, r->metavar ? " " : "",
                     r->metavar ? r->metavar : "");
        const char *p = r->help;
        int first = 1;
        while (*p) {
            const char *nl = strchr(p, '\n');
            int n = (int)(nl ? (size_t)(nl - p) : strlen(p));
            if (first && strlen(head) <= 20)
                fprintf(f, "  %-20s %.*s\n", head, n, p);
            else if (first)
                fprintf(f, "  %s\n%23s%.*s\n", head, "", n, p);
            else
                fprintf(f, "%23s%.*s\n", "", n, p);
            first = 0;
            p += n + (nl ? 1 : 0);
        }
    }
}
