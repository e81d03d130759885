/* cli_options.c — the option table of the script-running commands and its parser (see
 * cli_options.h). */
#define _XOPEN_SOURCE 700 /* realpath */
#include "cli_options.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_engine.h"
#include "report_figures.h"
#include "text.h"

#define RUN AH_CMD_RUN
#define TEST AH_CMD_TEST
#define INFO AH_CMD_CYCLE_INFO
#define LUA AH_CMD_LUA
#define ENG AH_CMDS_ENGINE

/* The engine option rows: any finite number (the engine's own checks follow, ah_engine_init),
 * given any number of times (the last counts), allowed: the unit the messages name. */
#define NUM_ROW(name, id, metavar, unit, data)                                                     \
    {name, 0, AH_ARG_NUMBER, AH_OPTF_MANY, ENG, id, metavar, -DBL_MAX, DBL_MAX, unit, "", data}
#define ENGINE_ROW(name, metavar, unit, field)                                                     \
    NUM_ROW(name, AH_O_ENGINE_FIELD, metavar, unit, offsetof(ah_engine_opts, field))
/* A control (ah_control_defs[k]) as a comma list in its unit, and a valve event's crank-angle
 * row beside it.  The names are ah_control_defs' (test_cli_options checks they agree). */
#define CONTROL_ROW(name, k, metavar)                                                              \
    {name, 0, AH_ARG_LIST, AH_OPTF_MANY, ENG, AH_O_CONTROL, metavar, 0, 0, NULL, "", k}
#define CONTROL_ROWS(name, k, metavar)                                                             \
    CONTROL_ROW(name, k, metavar),                                                                 \
    {name "-deg", 0, AH_ARG_LIST, AH_OPTF_MANY, ENG, AH_O_CONTROL_DEG, "DEG", 0, 0, NULL, "", k}

/* ORDER OPTION: a command's --help lists its rows in this order.  Rows sharing an id differ
 * only in their help text and the commands they serve; no command takes two rows of one
 * name. */
const ah_option ah_option_table[] = {
    {"json", 0, AH_ARG_FLAG, 0, RUN, AH_O_JSON, NULL, 0, 0, NULL,
     "the summary as JSON on stdout (SI units)", 0},
    {"json", 0, AH_ARG_FLAG, 0, INFO, AH_O_JSON, NULL, 0, 0, NULL,
     "the statistics as JSON on stdout (SI units)", 0},
    {"csv", 0, AH_ARG_PATH, 0, RUN, AH_O_CSV, "FILE", 0, 0, NULL,
     "the time series of one scenario, one row per step (\"-\": stdout)", 0},
    {"report", 0, AH_ARG_PATH, 0, RUN, AH_O_REPORT, "DIR", 0, 0, NULL,
     "write a report of one scenario, or the comparison of two, into\n"
     "DIR (created if missing): summary.json, the time series, the\n"
     "paper's Figures 7-11, the operating points, their histogram,\n"
     "the energy audit and the tank's temperature and exergy as SVG\n"
     "and PNG, and report.html (default job: DIR is ./" AH_REPORT_DEFAULT_DIR ")", 0},
    {"no-report", 0, AH_ARG_FLAG, 0, RUN, AH_O_NO_REPORT, NULL, 0, 0, NULL,
     "the default job without its report", 0},
    {"output-every", 0, AH_ARG_TEXT, 0, RUN, AH_O_OUTPUT_EVERY, "N|Ts", 0, 0, NULL,
     "the time series of --csv and --report every N steps or every T\n"
     "seconds (e.g. 10, 1s; default: every step); the summary still\n"
     "counts every step", 0},
    {"window", 0, AH_ARG_TEXT, 0, RUN, AH_O_WINDOW, "T0:T1", 0, 0, NULL,
     "the report also draws the mode strip over T0 <= t <= T1 (s;\n"
     "numbers, T0 < T1, within the cycle): modes_window.svg/png", 0},
    {"signals", 0, AH_ARG_TEXT, 0, RUN, AH_O_SIGNALS, "NAME,...", 0, 0, NULL,
     "the report's signals figure draws these logged signals, one\n"
     "panel each in this order (1 to 3 names; default: the first\n"
     "three in column order); each must be one the strategy logged", 0},
    {"dt", 0, AH_ARG_NUMBER, AH_OPTF_MIN_OPEN, RUN | AH_CMD_OPTIMIZE, AH_O_DT, "S", 0, DBL_MAX, "a time step > 0 s",
     "override the scenarios' time step (s)", 0},
    {"no-correct", 0, AH_ARG_FLAG, 0, RUN, AH_O_NO_CORRECT, NULL, 0, 0, NULL,
     "skip the charge-balance correction runs", 0},
    {"jobs", 'j', AH_ARG_WHOLE, 0, TEST, AH_O_JOBS, "N", 1, 64, "a whole number of jobs from 1 to 64",
     "scenarios run at the same time (default: the number of CPUs)", 0},
    {"filter", 0, AH_ARG_TEXT, 0, TEST, AH_O_FILTER, "TEXT", 0, 0, NULL,
     "only scenarios whose name or file path contains TEXT (plain\n"
     "text, not a pattern; the scenarios they compare with still run)", 0},
    {"junit", 0, AH_ARG_PATH, 0, TEST, AH_O_JUNIT, "FILE", 0, 0, NULL,
     "also write JUnit XML (a testsuite per scenario, a testcase per\n"
     "expectation), atomically", 0},
    {"vehicle", 0, AH_ARG_PATH, 0, INFO, AH_O_VEHICLE, "FILE.lua", 0, 0, NULL,
     "take the vehicle of this scenario for the traction energy", 0},
    {"export", 0, AH_ARG_TEXT, 0, INFO, AH_O_EXPORT, "FMT FILE", 0, 0, NULL,
     "also write the cycle to FILE in format FMT (one of those above;\n"
     "FILE \"-\": stdout, the cycle alone), to run it through the peer", 0},
    {"cycles", 0, AH_ARG_PATH, AH_OPTF_REPEAT, RUN | LUA | AH_CMD_OPTIMIZE | AH_CMD_SWEEP,
     AH_O_CYCLES, "DIR", 0, 0, NULL,
     "a data directory scripts may read (NAME.csv cycles), relative to\n"
     "the working directory; up to 3 times", 0},
    {"cycles", 0, AH_ARG_PATH, AH_OPTF_REPEAT, TEST | INFO, AH_O_CYCLES, "DIR", 0, 0, NULL,
     "a data directory to find NAME.csv cycles in, relative to the\n"
     "working directory; up to 3 times (default $AH_CYCLES_DIR when set)", 0},
    {"trust", 0, AH_ARG_FLAG, 0, AH_CMDS_ALL, AH_O_TRUST, NULL, 0, 0, NULL,
     "lift the Lua sandbox (your own scripts: docs/security.md)", 0},
    {"memory-limit", 0, AH_ARG_NUMBER, 0, AH_CMDS_SCRIPT & ~TEST, AH_O_MEMORY_LIMIT, "MIB", 1,
     1048576, "from 1 to 1048576 MiB", "Lua memory ceiling (MiB, default 256)", 0},
    {"memory-limit", 0, AH_ARG_NUMBER, 0, TEST, AH_O_MEMORY_LIMIT, "MIB", 1, 1048576,
     "from 1 to 1048576 MiB", "Lua memory ceiling per scenario (MiB, default 256)", 0},
    {"time-budget", 0, AH_ARG_NUMBER, 0, RUN | AH_CMD_OPTIMIZE | AH_CMD_SWEEP, AH_O_TIME_BUDGET,
     "S", 0, 1e9, "from 0 to 1e9 s (0: no budget)",
     "CPU seconds each scenario load and each strategy call may take\n"
     "(default 10 s per load, 1 s per call; 0: no budget)", 0},
    {"time-budget", 0, AH_ARG_NUMBER, 0, LUA, AH_O_TIME_BUDGET, "S", 0, 1e9,
     "from 0 to 1e9 s (0: no budget)",
     "CPU seconds the script (and each strategy call) may take\n"
     "(default 60 s for the script, 1 s per call; 0: no budget)", 0},
    {"max-steps", 0, AH_ARG_NUMBER, 0, AH_CMDS_SCRIPT, AH_O_MAX_STEPS, "N", 1, 1e12,
     "from 1 to 1e12 steps",
     "the most steps a run may take, checked when the scenario loads\n"
     "(default 3e7: 83 h of driving at dt = 0.01 s)", 0},
    {"run-budget", 0, AH_ARG_NUMBER, 0, AH_CMDS_SCRIPT, AH_O_RUN_BUDGET, "S", 0, 1e9,
     "from 0 to 1e9 s (0: no budget)",
     "CPU seconds one whole run of an untrusted scenario may take\n"
     "(default 600 s; 0: no budget)", 0},
    {"set", 0, AH_ARG_TEXT, AH_OPTF_MANY, RUN | AH_CMD_OPTIMIZE | AH_CMD_SWEEP, AH_O_SET,
     "PATH=VALUE", 0, 0, NULL,
     "set a scenario field or strategy parameter before validation\n"
     "(repeatable): tank.volume=0.08, strategy.fill_target=0.6", 0},
    {"set", 0, AH_ARG_TEXT, AH_OPTF_MANY, TEST, AH_O_SET, "PATH=VALUE", 0, 0, NULL,
     "set a field or strategy parameter of every scenario before\n"
     "its validation (repeatable; docs/scripting.md)", 0},
    {"timeout", 0, AH_ARG_NUMBER, AH_OPTF_MIN_OPEN, TEST, AH_O_TIMEOUT, "S", 0, 1e9,
     "a wall time > 0 s and <= 1e9 s",
     "stop a scenario's process after S s of wall time (default 300)", 0},
    {"verbose", 0, AH_ARG_FLAG, 0, TEST, AH_O_VERBOSE, NULL, 0, 0, NULL,
     "show ignored files and the Lua tracebacks of errors", 0},
    {"no-fork", 0, AH_ARG_FLAG, 0, TEST, AH_O_NO_FORK, NULL, 0, 0, NULL,
     "run in this process, one scenario after the other (for\n"
     "debuggers and leak checkers: a crash then ends the runner)", 0},
    /* airhybrid optimize (cli_optimize.c) */
    {"json", 0, AH_ARG_FLAG, 0, AH_CMD_OPTIMIZE, AH_O_JSON, NULL, 0, 0, NULL,
     "one JSON object: predicted_fuel_energy_J, replay (as run --json),\n"
     "state, grid, stages, wall_time_s, ...", 0},
    {"schedule", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_SCHEDULE, "FILE", 0, 0, NULL,
     "write the schedule (time_s, mode, gear, ..., equivalence_factor)", 0},
    {"csv", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_CSV, "FILE", 0, 0, NULL,
     "the replay's time series, one row per step (\"-\": stdout)", 0},
    {"report", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_REPORT, "DIR", 0, 0, NULL,
     "the replay's run report; with --compare, beside that scenario's", 0},
    {"compare", 0, AH_ARG_PATH, 0, AH_CMD_OPTIMIZE, AH_O_COMPARE, "SCENARIO", 0, 0, NULL,
     "the strategy run to set beside the optimum in the report", 0},
    {"grid", 0, AH_ARG_WHOLE, 0, AH_CMD_OPTIMIZE, AH_O_GRID, "N", 2, 10001,
     "a whole number of levels from 2 to 10001",
     "tank pressure levels (default 101)", 0},
    {"temperature-grid", 0, AH_ARG_WHOLE, 0, AH_CMD_OPTIMIZE, AH_O_TEMPERATURE_GRID, "N", 2,
     1001, "a whole number of levels from 2 to 1001",
     "tank temperature levels of the full state (default 13)", 0},
    {"stage", 0, AH_ARG_NUMBER, AH_OPTF_MIN_OPEN, AH_CMD_OPTIMIZE, AH_O_STAGE, "S", 0, DBL_MAX,
     "a stage > 0 s (a multiple of dt dividing the cycle)",
     "stage length, s: a multiple of dt dividing the cycle (default dt)", 0},
    {"end", 0, AH_ARG_TEXT, 0, AH_CMD_OPTIMIZE, AH_O_END, "E", 0, 0, NULL,
     "charge-sustaining (default: the tank ends at least at its initial\n"
     "pressure, i.e. internal energy), free, or fixed (at it, within\n"
     "0.5 % or one grid cell)", 0},
    {"modes", 0, AH_ARG_TEXT, 0, AH_CMD_OPTIMIZE, AH_O_MODES, "LIST", 0, 0, NULL,
     "modes the optimum may use, comma-separated (default: every mode\n"
     "with a tank, supercharge where not dominated; idle, cutoff,\n"
     "conventional without)", 0},
    {"state", 0, AH_ARG_TEXT, 0, AH_CMD_OPTIMIZE, AH_O_STATE, "S", 0, 0, NULL,
     "auto (default), pressure, or full (pressure and temperature)", 0},
    {"jobs", 'j', AH_ARG_WHOLE, 0, AH_CMD_OPTIMIZE, AH_O_JOBS, "N", 1, 64,
     "a whole number of threads from 1 to 64", "threads for the stage loop (default 1)", 0},
    /* sweep (docs/studies.md) */
    {"jobs", 'j', AH_ARG_WHOLE, 0, AH_CMD_SWEEP, AH_O_JOBS, "N", 1, 256,
     "a whole number of workers from 1 to 256",
     "worker processes (default: the number of CPUs)", 0},
    {"out", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_OUT, "FILE", 0, 0, NULL,
     "the CSV (default results.csv; -: stdout, at the end); it must\n"
     "not exist, unless", 0},
    {"resume", 0, AH_ARG_FLAG, 0, AH_CMD_SWEEP, AH_O_RESUME, NULL, 0, 0, NULL,
     "continue FILE: the points it holds are kept, the rest run", 0},
    {"json", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_JSON_FILE, "FILE", 0, 0, NULL,
     "also the rows as JSON", 0},
    {"report", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_REPORT, "DIR", 0, 0, NULL,
     "figures: main effects, heat map, Pareto front (index.html)", 0},
    {"shard", 0, AH_ARG_TEXT, 0, AH_CMD_SWEEP, AH_O_SHARD, "K/N", 0, 0, NULL,
     "only the points with (id - 1) mod N = K - 1", 0},
    {"merge", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_MERGE, "OUT", 0, 0, NULL,
     "join the shard files given as words into OUT, exactly the\n"
     "file one run writes", 0},
    {"slurm", 0, AH_ARG_PATH, 0, AH_CMD_SWEEP, AH_O_SLURM, "DIR", 0, 0, NULL,
     "write DIR/sweep.sbatch (a job array, one task per shard) and\n"
     "DIR/merge.sbatch (the merge after it)", 0},
    {"shards", 0, AH_ARG_WHOLE, 0, AH_CMD_SWEEP, AH_O_SHARDS, "N", 1, 100000,
     "a whole number from 1 to 100000",
     "array tasks of --slurm (default 8, at most the points)", 0},
    {"submit", 0, AH_ARG_FLAG, 0, AH_CMD_SWEEP, AH_O_SUBMIT, NULL, 0, 0, NULL,
     "with --slurm: submit both with sbatch, print the job ids", 0},
    {"partition", 0, AH_ARG_TEXT, 0, AH_CMD_SWEEP, AH_O_PARTITION, "P", 0, 0, NULL,
     "#SBATCH --partition of the --slurm jobs", 0},
    {"time", 0, AH_ARG_TEXT, 0, AH_CMD_SWEEP, AH_O_TIME_LIMIT, "T", 0, 0, NULL,
     "#SBATCH --time of each array task", 0},
    {"quiet", 0, AH_ARG_FLAG, 0, AH_CMD_SWEEP, AH_O_QUIET, NULL, 0, 0, NULL,
     "no progress line and no final line on stderr", 0},
    {"quiet", 0, AH_ARG_FLAG, 0, RUN, AH_O_QUIET, NULL, 0, 0, NULL,
     "no progress line on stderr (shown only on a terminal, for\n"
     "runs longer than about a second)", 0},
    {"help", 'h', AH_ARG_FLAG, 0, AH_CMDS_ALL, AH_O_HELP, NULL, 0, 0, NULL,
     "this text", 0},
    /* cycle, map, pv (cli_engine.c).  Their --help is laid out by cli_engine.c with the
     * engine's defaults, so these rows carry no help of their own; their order is the order
     * of the "did you mean" candidates: the command's own options, the controls (each valve
     * event with its crank-angle row), the command's extras, then the engine and tank. */
    {"help", 'h', AH_ARG_FLAG, 0, ENG, AH_O_HELP, NULL, 0, 0, NULL, "this text", 0},
    {"json", 0, AH_ARG_FLAG, 0, ENG, AH_O_JSON, NULL, 0, 0, NULL, "", 0},
    NUM_ROW("rpm", AH_O_RPM, "RPM", "rpm", 0),
    NUM_ROW("rod-ratio", AH_O_ROD_RATIO, "L", "crank radius / rod length", 0),
    CONTROL_ROWS("charging-open", AH_CTL_CHARGING_OPEN, "M3"),
    CONTROL_ROWS("charging-close", AH_CTL_CHARGING_CLOSE, "M3"),
    CONTROL_ROW("charging-close-pressure", AH_CTL_CHARGING_CLOSE_PRESSURE, "PA"),
    CONTROL_ROWS("intake-close", AH_CTL_INTAKE_CLOSE, "M3"),
    CONTROL_ROWS("exhaust-open", AH_CTL_EXHAUST_OPEN, "M3"),
    CONTROL_ROWS("exhaust-close", AH_CTL_EXHAUST_CLOSE, "M3"),
    CONTROL_ROW("intake-pressure", AH_CTL_INTAKE_PRESSURE, "PA"),
    CONTROL_ROW("fuel-mass", AH_CTL_FUEL_MASS, "KG"),
    {"tank-pressure", 0, AH_ARG_TEXT, AH_OPTF_MANY, AH_CMD_MAP, AH_O_TANK_PRESSURE, "FROM:TO:N",
     0, 0, NULL, "", 0},
    {"plot", 0, AH_ARG_TEXT, AH_OPTF_MANY, AH_CMD_MAP, AH_O_PLOT, "FILE", 0, 0, NULL, "", 0},
    {"out", 0, AH_ARG_TEXT, AH_OPTF_MANY, AH_CMD_PV, AH_O_OUT, "FILE", 0, 0, NULL, "", 0},
    {"log", 0, AH_ARG_FLAG, 0, AH_CMD_PV, AH_O_LOG, NULL, 0, 0, NULL, "", 0},
    {"reference", 0, AH_ARG_FLAG, 0, AH_CMD_PV, AH_O_REFERENCE, NULL, 0, 0, NULL, "", 0},
    ENGINE_ROW("displacement", "M3", "m^3", engine.displacement),
    ENGINE_ROW("compression-ratio", "R", "a ratio", engine.compression_ratio),
    ENGINE_ROW("gas-constant", "R", "J/(kg K)", engine.gas.r),
    ENGINE_ROW("gamma", "G", "a ratio > 1", engine.gas.gamma),
    ENGINE_ROW("wot-intake-pressure", "PA", "Pa", engine.intake_pressure),
    ENGINE_ROW("intake-temperature", "K", "K", engine.intake_temperature),
    ENGINE_ROW("exhaust-pressure", "PA", "Pa", engine.exhaust_pressure),
    ENGINE_ROW("backflow-temperature", "K", "K", engine.backflow_temperature),
    ENGINE_ROW("lhv", "J_KG", "J/kg", engine.lhv),
    ENGINE_ROW("combustion-efficiency", "F", "a fraction", engine.combustion_efficiency),
    ENGINE_ROW("eps-v", "F", "a fraction", engine.eps_v),
    ENGINE_ROW("afr", "R", "a ratio", engine.afr_stoich),
    ENGINE_ROW("afr-rich", "R", "a ratio", engine.afr_rich),
    {"load-control", 0, AH_ARG_TEXT, AH_OPTF_MANY, ENG, AH_O_LOAD_CONTROL, "MODEL", 0, 0, NULL,
     "", 0},
    ENGINE_ROW("throttle-min-pressure", "PA", "Pa", engine.throttle_min_pressure),
    ENGINE_ROW("peak-pressure-limit", "PA", "Pa", engine.peak_pressure_limit),
    ENGINE_ROW("friction-a", "X", "bar", engine.fmep_a),
    ENGINE_ROW("friction-b", "X", "bar per 1000 rpm", engine.fmep_b),
    ENGINE_ROW("friction-c", "X", "bar per (1000 rpm)^2", engine.fmep_c),
    {"tank-pressure", 0, AH_ARG_NUMBER, AH_OPTF_MANY, AH_CMD_CYCLE | AH_CMD_PV,
     AH_O_ENGINE_FIELD, "PA", -DBL_MAX, DBL_MAX, "Pa", "",
     offsetof(ah_engine_opts, tank_pressure)},
    ENGINE_ROW("tank-temperature", "K", "K", tank_temperature),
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
    a->engine_style = (cmd & AH_CMDS_ENGINE) != 0;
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

/* The engine commands' "did you mean": the nearest of the command's option names, a word cut
 * short counting as one slip, within half the word's length (at least 2). */
static int engine_unknown_option(const ah_args *a, const char *dashes, const char *name,
                                 size_t len)
{
    char word[128];
    snprintf(word, sizeof word, "%.*s", (int)(len < 127 ? len : 127), name);
    const char *best = NULL;
    size_t best_d = SIZE_MAX, wl = strlen(word);
    for (size_t k = 0; k < ah_option_count; k++) {
        const ah_option *r = &ah_option_table[k];
        size_t rl = strlen(r->name);
        if (!(r->cmds & a->cmd) || rl == 0 || rl >= 64) continue;
        size_t d = ah_edit_distance(word, r->name);
        if (wl >= 3 && wl < rl && strncmp(r->name, word, wl) == 0 && d > 1) d = 1;
        if (d < best_d) best_d = d, best = r->name;
    }
    size_t limit = wl / 2 > 2 ? wl / 2 : 2;
    if (best && best_d <= limit)
        return ah_usage_error(a->cmd_name, "unknown option %s%s; did you mean --%s? (%s --help)",
                              dashes, word, best, a->cmd_name);
    return ah_usage_error(a->cmd_name, "unknown option %s%s (%s --help lists the options)",
                          dashes, word, a->cmd_name);
}

/* The message for an option cmd does not take: another command's, a near miss, or none. */
static int unknown_option(const ah_args *a, const char *word, const char *name, size_t len)
{
    if (a->engine_style) return engine_unknown_option(a, word[1] == '-' ? "--" : "-", name, len);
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

/* An AH_ARG_LIST argument: comma-separated numbers (text.h's grammar) into a->list.  The unit
 * a bad item's message names: crank degrees for an angle row, the control's otherwise. */
static int take_list(ah_args *a, const ah_option *r)
{
    const char *unit = r->id == AH_O_CONTROL_DEG ? "crank degrees"
                       : r->id == AH_O_CONTROL   ? ah_control_defs[r->data].unit
                                                 : r->allowed;
    const char *v = a->value, *p = v;
    a->n_list = 0;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        double x;
        if (len >= 64)
            return ah_usage_error(a->cmd_name, "--%s '%s' is not a number (%s expected)",
                                  r->name, v, unit);
        if (ah_parse_decimal(p, len, &x) != AH_NUM_OK)
            return ah_usage_error(a->cmd_name, "--%s '%.*s' is not a number (%s expected)",
                                  r->name, (int)len, p, unit);
        if (a->n_list >= AH_ARGS_MAX_LIST)
            return ah_usage_error(a->cmd_name, "--%s has more than %d values", r->name,
                                  AH_ARGS_MAX_LIST);
        a->list[a->n_list++] = x;
        if (!comma) return 0;
        p = comma + 1;
    }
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
    if (r->arg == AH_ARG_LIST) return take_list(a, r);
    double x;
    ah_num_result nr = ah_parse_decimal(a->value, strlen(a->value), &x);
    if (nr != AH_NUM_OK && a->engine_style)
        return ah_usage_error(a->cmd_name, "--%s '%s' is not a number (%s expected)", r->name,
                              a->value, r->allowed);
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
        /* the engine commands take -h alone, no short option with a value */
        if (!(r = find_row(a->cmd, NULL, 0, w[1])) || (a->engine_style && w[2]))
            return unknown_option(a, w, w + 1, strlen(w + 1));
        if (w[2]) inline_value = w + 2;
        snprintf(shown, sizeof shown, "-%c", r->short_name);
    }
    a->opt = r;
    a->value = NULL;
    if (a->before_value && a->before_value(a->before_ud, r)) return AH_ARGS_ERROR;
    if (r->arg == AH_ARG_FLAG) {
        /* the engine commands: --help=anything is help, as it always was */
        if (inline_value && a->engine_style && r->id != AH_O_HELP)
            return ah_usage_error(a->cmd_name, "--%s takes no value", r->name);
        if (inline_value && !a->engine_style)
            return ah_usage_error(a->cmd_name, "%s takes no value ('%s')", shown, w);
        a->seen[r->id] = 1;
        return AH_ARGS_OPTION;
    }
    if (!inline_value && a->i >= a->argc && a->engine_style)
        return ah_usage_error(a->cmd_name, "--%s needs a value", r->name);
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
