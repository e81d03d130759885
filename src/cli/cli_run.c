/* cli_run.c — `airhybrid run [SCENARIO...]`: runs scenarios and prints their energy balance
 * (Tables IV and V); with no scenario, the paper's comparison of the conventional and the
 * hybrid car over the NEDC, also written as a report with its figures (report_figures.h). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "cli_options.h"
#include "report.h"
#include "report_figures.h"
#include "report_run.h"
#include "script.h"
#include "script_test.h"
#include "version.h"

typedef struct {
    ah_script_opts so;
    double dt;        /* s, overrides the scenario's when > 0 */
    const char *csv;  /* time series of a single scenario */
    int json;
    int no_correct;
    const char *report; /* --report DIR */
    int no_report;
    ah_row_thin thin;   /* --output-every: the rows of --csv and the report */
    const char *window; /* --window T0:T1 as given */
    double window_t0, window_t1; /* s */
    const char *signals_arg; /* --signals NAME,... as given */
    char signals_buf[256];   /* its names, each NUL-terminated */
    const char *signals[AH_REPORT_SIGNAL_PANELS];
    size_t n_signals;
    int quiet;          /* --quiet: no progress line */
    int progress;       /* a progress line on stderr: a terminal there and no --quiet */
} run_opts;

static void help(void)
{
    printf("usage: airhybrid run [options] [SCENARIO.lua ...]\n\n"
           "Runs each scenario and prints its energy balance laid out like the paper's Tables\n"
           "IV and V.  With no scenario: the paper's comparison, scenarios/paper_conventional.lua\n"
           "against scenarios/paper_hybrid.lua over the NEDC, side by side with the fuel saving.\n"
           "A hybrid run that is not charge-sustaining (SAE J1711: tank energy change beyond 1 %%\n"
           "of the fuel energy) is repeated at two other initial tank pressures and its fuel is\n"
           "corrected by regression to zero net tank energy change.  A file that returns a list of\n"
           "scenarios (a generator) runs each of them, one table per scenario, and with --json\n"
           "gives an array of their summaries in file order; --csv writes one scenario's output\n"
           "and refuses such a file (docs/scenarios.md, \"Generators\").  Three runs or more\n"
           "(files, a list's entries, or a directory's scenarios: a suite, as `airhybrid test`\n"
           "finds them) are also printed side by side, and --report compares up to 8 of them in\n"
           "one report.\n\n");
    ah_args_help(stdout, AH_CMD_RUN);
}

typedef struct {
    char name[128];
    int charging_valve;
    ah_tank_params tank;
    double tank_pressure;
    double tank_temperature;
    double ambient_pressure;
    ah_engine engine;
    char report_signals[AH_SCENARIO_REPORT_SIGNALS][AH_SIM_SIGNAL_NAME]; /* report.signals */
    int n_report_signals;
} run_info;

/* The command as typed, for the report's provenance: "airhybrid run ...", each argument that
 * holds anything but letters, digits and -_./=:,+ in single quotes. */
static const char *ah_join_command_line(char *out, size_t sz, int argc, char **argv)
{
    size_t n = (size_t)snprintf(out, sz, "airhybrid");
    for (int i = 0; i < argc && n + 4 < sz; i++) {
        const char *a = argv[i];
        int plain = *a != '\0';
        for (const char *p = a; *p && plain; p++)
            plain = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') ||
                    (*p >= '0' && *p <= '9') || strchr("-_./=:,+", *p);
        out[n++] = ' ';
        if (!plain) out[n++] = '\'';
        for (const char *p = a; *p && n + 6 < sz; p++) {
            if (*p == '\'') { /* 'it'\''s' */
                memcpy(out + n, "'\\''", 4);
                n += 4;
            } else {
                out[n++] = *p;
            }
        }
        if (!plain && n + 2 < sz) out[n++] = '\'';
        out[n] = '\0';
    }
    return out;
}

/* Now in UTC as ISO 8601 ("2026-12-17T02:50:00Z"). */
static const char *ah_utc_now(char *out, size_t sz)
{
    time_t t = time(NULL);
    struct tm tm;
    if (!gmtime_r(&t, &tm) || !strftime(out, sz, "%Y-%m-%dT%H:%M:%SZ", &tm)) return NULL;
    return out;
}

/* ---- the progress line ------------------------------------------------------------------ */

/* A run that takes longer than about a second shows, on a terminal's stderr, how far it is:
 * "  NAME  42 %  495.0 of 1180.0 s simulated  about 3 s left", redrawn in place at most ten
 * times a second and cleared when the run ends, so the table that follows starts on a clean
 * line.  Never on anything but a terminal (a pipe, a file, CI), never with --quiet. */
typedef struct {
    ah_row_fn next; /* the outputs' chain, or NULL */
    void *next_ud;
    const char *name;
    double t0, t1;          /* s: the cycle's start and end */
    double wall0, last;     /* s: when the run began, the last drawing */
    unsigned long rows;
    int shown;              /* a line is on the terminal */
} run_progress;

static double wall_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static ah_status progress_row(void *ud, const ah_sim_row *r)
{
    run_progress *p = ud;
    /* the clock every 256 rows: a few ns a step, nothing the run's numbers depend on */
    if ((++p->rows & 255u) == 0) {
        double now = wall_seconds(), span = p->t1 - p->t0;
        if (now - p->wall0 >= 1.0 && now - p->last >= 0.1 && span > 0.0) {
            double frac = (r->t - p->t0) / span;
            if (frac < 0.0) frac = 0.0;
            if (frac > 1.0) frac = 1.0;
            char eta[48] = "";
            if (frac > 0.0)
                snprintf(eta, sizeof eta, "  about %.0f s left",
                         ceil((now - p->wall0) * (1.0 - frac) / frac));
            /* \033[K clears what a longer line left */
            fprintf(stderr, "\r  %.60s  %3.0f %%  %.1f of %.1f s simulated%s\033[K", p->name,
                    100.0 * frac, r->t - p->t0, span, eta);
            fflush(stderr);
            p->last = now;
            p->shown = 1;
        }
    }
    return p->next ? p->next(p->next_ud, r) : AH_OK;
}

static void progress_clear(run_progress *p)
{
    if (p->shown) {
        fputs("\r\033[K", stderr);
        fflush(stderr);
        p->shown = 0;
    }
}

/* keep: the rows are kept for the report's figures, report_csv its time series, csv the
 * --csv stream (each NULL: none); the output interval thins what the CSVs and the figures
 * get, never what the summary counts. */
static ah_status run_one(const char *path, int index, const run_opts *ro, double tank_p,
                         FILE *csv, FILE *report_csv, ah_report_rows *keep, ah_sim_summary *sum,
                         run_info *info, char *err, size_t errsz)
{
    ah_script *S;
    ah_status rc = ah_script_new(&S, &ro->so, err, errsz);
    if (rc) return rc;
    ah_script_test_module(S); /* a generator reads its data directory as under `test` */
    ah_scenario sc;
    rc = ah_script_load_scenario_at(S, path, index, &sc, err, errsz);
    if (!rc) {
        if (ro->dt > 0) sc.config.dt = ro->dt;
        if (tank_p > 0) sc.config.tank_pressure = tank_p;
        if (info) {
            snprintf(info->name, sizeof info->name, "%s", sc.name);
            info->charging_valve = sc.config.charging_valve;
            info->tank = sc.config.tank;
            info->tank_pressure = sc.config.tank_pressure;
            info->tank_temperature = sc.config.tank_temperature;
            info->ambient_pressure = sc.config.ambient_pressure;
            info->engine = sc.config.engine;
            memcpy(info->report_signals, sc.report_signals, sizeof info->report_signals);
            info->n_report_signals = sc.n_report_signals;
        }
        /* thin -> keep (figures) -> tee (--csv, the report's CSV) */
        ah_ts_writer w[2];
        ah_row_tee tee = {{NULL, NULL}, {NULL, NULL}};
        FILE *out[2] = {csv, report_csv};
        for (int k = 0; k < 2 && !rc; k++)
            if (out[k]) {
                /* the header comes with the first row: a strategy names its logged signals
                 * (extra columns) at its first step */
                ah_timeseries_begin_lazy(&w[k], out[k]);
                tee.fn[k] = ah_timeseries_row;
                tee.ud[k] = &w[k];
            }
        ah_row_fn row = csv || report_csv ? ah_row_tee_row : NULL;
        void *rud = &tee;
        if (keep) {
            keep->next = row;
            keep->next_ud = rud;
            row = ah_report_rows_add;
            rud = keep;
        }
        ah_row_thin thin = ro->thin;
        if (row && (thin.every_steps > 1 || thin.every_s > 0.0)) {
            thin.next = row;
            thin.next_ud = rud;
            row = ah_row_thin_row;
            rud = &thin;
        }
        run_progress prog = {row, rud, sc.name, 0.0, 0.0, 0.0, 0.0, 0, 0};
        if (ro->progress && sc.trace.n > 0) { /* first in the chain: it sees every step */
            prog.t0 = sc.trace.t[0];
            prog.t1 = sc.trace.t[sc.trace.n - 1];
            prog.wall0 = wall_seconds();
            row = progress_row;
            rud = &prog;
        }
        if (!rc) rc = ah_script_simulate(S, &sc, row, rud, sum, err, errsz);
        progress_clear(&prog);
        for (int k = 0; k < 2; k++) /* the header of a run that wrote no row */
            if (out[k]) {
                char why[256]; /* a failed run keeps its own message */
                ah_status e = ah_timeseries_end(&w[k], why, sizeof why);
                if (e && !rc) rc = ah_errf(e, err, errsz, "%s", why);
            }
        if (rc && keep && keep->nomem)
            snprintf(err, errsz, "out of memory keeping the time series for the report");
        ah_scenario_free(S, &sc);
    }
    ah_script_free(S);
    return rc;
}

/* The reruns of the correction (ah_j1711_correct): the same file and entry from another
 * initial tank pressure. */
typedef struct {
    const char *path;
    int index;
    const run_opts *ro;
} rerun_ctx;

static ah_status rerun(void *ud, double p, ah_sim_summary *out)
{
    const rerun_ctx *c = ud;
    char err[1024];
    return run_one(c->path, c->index, c->ro, p, NULL, NULL, NULL, out, NULL, err, sizeof err);
}

static void correct(const char *path, int index, const run_opts *ro, const run_info *info,
                    ah_sim_summary *sum)
{
    rerun_ctx c = {path, index, ro};
    ah_j1711_correct(sum, info->tank_pressure, info->tank.min_pressure, info->tank.max_pressure,
                     ro->no_correct ? NULL : rerun, &c);
}

static int find_default(const char *name, char *out, size_t n)
{
    const char *ld = ah_script_lua_dir();
    if (!ld) return -1;
    snprintf(out, n, "%s/../scenarios/%s", ld, name);
    FILE *f = fopen(out, "r");
    if (!f) return -1;
    fclose(f);
    return 0;
}

/* ---- the stages of `airhybrid run` ------------------------------------------------------ */

#define MAX_ARGS 64       /* scenario files on the command line */
#define MAX_SCENARIOS 256 /* runs, once the lists are expanded */

typedef struct {
    run_opts ro;
    const char *args[MAX_ARGS]; /* the files as given */
    int nargs;
    const char *paths[MAX_SCENARIOS]; /* a file for each run, a list's once per entry */
    int index[MAX_SCENARIOS];         /* the entry of the file's list, -1: a single scenario */
    int np;
    int count[MAX_SCENARIOS];         /* the length of that list */
    const char *list;  /* the first file that holds a list of scenarios, or NULL */
    int compare; /* the default job: the paper's two scenarios side by side */
    const char *report; /* the report's directory, or NULL */
    ah_out csv_out;
    ah_sim_summary sums[MAX_SCENARIOS];
    run_info infos[MAX_SCENARIOS];
    ah_report_rows *kept; /* the time series kept for the report */
    ah_report_dest dest;  /* the report built beside its directory, swapped in at the end */
    char dflt[2][4096];
    char *found[MAX_SCENARIOS]; /* the files found in a suite's directory (owned) */
    int nfound;
    int argc;             /* the command line, for the report's provenance */
    char **argv;
} run_job;

/* --window T0:T1: two numbers (s), 0 <= T0 < T1; that they lie within the cycle is checked
 * once the runs know their duration (check_window). */
static int parse_window(const char *cmd, const char *v, run_opts *ro)
{
    const char *colon = strchr(v, ':');
    char a[64], b[64];
    if (!colon || (size_t)(colon - v) >= sizeof a || strlen(colon + 1) >= sizeof b)
        return ah_usage_error(cmd, "--window '%s' must be T0:T1, two times in seconds "
                                   "(e.g. --window 200:400)", v);
    memcpy(a, v, (size_t)(colon - v));
    a[colon - v] = '\0';
    snprintf(b, sizeof b, "%s", colon + 1);
    double t0, t1;
    if (ah_parse_number(a, &t0) || ah_parse_number(b, &t1))
        return ah_usage_error(cmd, "--window '%s': T0 and T1 must be numbers (s), e.g. "
                                   "--window 200:400", v);
    if (!(t0 >= 0.0) || !(t0 < t1))
        return ah_usage_error(cmd, "--window '%s': need 0 <= T0 < T1, got T0 = %g s, T1 = %g s",
                              v, t0, t1);
    ro->window = v;
    ro->window_t0 = t0;
    ro->window_t1 = t1;
    return 0;
}

/* --signals NAME,...: 1 to AH_REPORT_SIGNAL_PANELS names, none empty, none twice; that each
 * is a signal the strategy logged is checked once the runs have logged them (pick_signals). */
static int parse_signals(const char *cmd, const char *v, run_opts *ro)
{
    if (strlen(v) >= sizeof ro->signals_buf)
        return ah_usage_error(cmd, "--signals: the list of %zu characters is too long",
                              strlen(v));
    memcpy(ro->signals_buf, v, strlen(v) + 1);
    ro->n_signals = 0;
    for (char *p = ro->signals_buf, *e; p; p = e) {
        e = strchr(p, ',');
        if (e) *e++ = '\0';
        if (!*p)
            return ah_usage_error(cmd, "--signals '%s': an empty name; give NAME,NAME,... "
                                       "(e.g. --signals recoverable_J,spent)", v);
        if (ro->n_signals == AH_REPORT_SIGNAL_PANELS)
            return ah_usage_error(cmd, "--signals '%s': at most %d signals (one panel each)",
                                  v, AH_REPORT_SIGNAL_PANELS);
        for (size_t k = 0; k < ro->n_signals; k++)
            if (strcmp(ro->signals[k], p) == 0)
                return ah_usage_error(cmd, "--signals '%s': '%s' is named twice", v, p);
        ro->signals[ro->n_signals++] = p;
    }
    ro->signals_arg = v;
    return 0;
}

/* The options and the scenario paths: -1 go on, 0 help was printed, 2 a bad command line. */
static int parse_options(run_job *J, ah_args *a, int argc, char **argv)
{
    run_opts *ro = &J->ro;
    ah_script_opts_defaults(&ro->so);
    ah_args_init(a, AH_CMD_RUN, "airhybrid run", argc, argv);
    int r;
    while ((r = ah_args_next(a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) return 2;
        if (r == AH_ARGS_WORD) {
            if (J->nargs >= MAX_ARGS)
                return ah_usage_error(a->cmd_name, "at most %d scenario files at a time",
                                      MAX_ARGS);
            J->args[J->nargs++] = a->value;
            continue;
        }
        int s = ah_args_script(a, &ro->so);
        if (s == AH_ARGS_ERROR) return 2;
        if (s) continue;
        switch (a->opt->id) {
        case AH_O_HELP: help(); return 0;
        case AH_O_JSON: ro->json = 1; break;
        case AH_O_CSV: ro->csv = a->value; break;
        case AH_O_DT: ro->dt = a->number; break;
        case AH_O_REPORT: ro->report = a->value; break;
        case AH_O_NO_REPORT: ro->no_report = 1; break;
        case AH_O_NO_CORRECT: ro->no_correct = 1; break;
        case AH_O_WINDOW:
            if (parse_window(a->cmd_name, a->value, ro)) return 2;
            break;
        case AH_O_SIGNALS:
            if (parse_signals(a->cmd_name, a->value, ro)) return 2;
            break;
        case AH_O_QUIET: ro->quiet = 1; break;
        case AH_O_OUTPUT_EVERY: {
            char e[256];
            if (ah_row_thin_parse(&ro->thin, a->value, e, sizeof e))
                return ah_usage_error(a->cmd_name, "%s", e);
            break;
        }
        default: return ah_usage_error(a->cmd_name, "--%s is not handled", a->opt->name);
        }
    }
    ro->progress = !ro->quiet && isatty(STDERR_FILENO);
    return -1;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static void push_found(void *ud, char *path)
{
    run_job *J = ud;
    if (J->nfound < MAX_SCENARIOS) J->found[J->nfound++] = path;
    else free(path);
}

/* No scenario: the paper's comparison; then the combinations the options allow.  A
 * directory is a suite: its *.lua files as `airhybrid test` finds them (below it, '_' and
 * '.' names skipped), in path order. */
static int resolve_job(run_job *J)
{
    const char *cmd = "airhybrid run";
    for (int i = 0; i < J->nargs; i++) { /* each a scenario, until it proves a list */
        struct stat st;
        if (stat(J->args[i], &st) == 0 && S_ISDIR(st.st_mode)) {
            int first = J->nfound;
            ah_cli_walk_lua(J->args[i], push_found, J);
            if (J->nfound == first)
                return ah_usage_error(cmd, "the directory %s holds no scenario (*.lua)",
                                      J->args[i]);
            qsort(J->found + first, (size_t)(J->nfound - first), sizeof *J->found, cmp_str);
            for (int k = first; k < J->nfound; k++) {
                if (J->np >= MAX_SCENARIOS)
                    return ah_usage_error(cmd, "at most %d scenarios at a time", MAX_SCENARIOS);
                J->paths[J->np] = J->found[k];
                J->index[J->np++] = -1;
            }
            continue;
        }
        if (J->np >= MAX_SCENARIOS)
            return ah_usage_error(cmd, "at most %d scenarios at a time", MAX_SCENARIOS);
        J->paths[J->np] = J->args[i];
        J->index[J->np++] = -1;
    }
    if (J->np == 0) {
        if (find_default("paper_conventional.lua", J->dflt[0], sizeof J->dflt[0]) ||
            find_default("paper_hybrid.lua", J->dflt[1], sizeof J->dflt[1]))
            return ah_usage_error(cmd, "the paper's scenarios were not found next to the Lua "
                                       "library (scenarios/paper_*.lua)");
        J->paths[0] = J->dflt[0];
        J->paths[1] = J->dflt[1];
        J->index[0] = J->index[1] = -1;
        J->np = 2;
        J->compare = 1;
    }
    const run_opts *ro = &J->ro;
    if (ro->csv && J->np != 1)
        return ah_usage_error(cmd, "--csv writes the time series of one scenario; %d given",
                              J->np);
    if (ro->report && ro->no_report)
        return ah_usage_error(cmd, "--report and --no-report exclude each other");
    if (ro->report && J->np > AH_REPORT_MAX_RUNS)
        return ah_usage_error(cmd, "--report shows one scenario or compares up to %d; %d given",
                              AH_REPORT_MAX_RUNS, J->np);
    /* the default job writes a report unless told not to (or unless this build cannot draw) */
    J->report = ro->report;
    if (!J->report && J->compare && !ro->no_report && ah_report_available())
        J->report = AH_REPORT_DEFAULT_DIR;
    if (ro->window && !J->report)
        return ah_usage_error(cmd, "--window draws a figure of the report; give --report DIR "
                                   "(the default job writes one unless --no-report)");
    if (ro->signals_arg && !J->report)
        return ah_usage_error(cmd, "--signals chooses what the report's signals figure draws; "
                                   "give --report DIR (the default job writes one unless "
                                   "--no-report)");
    return 0;
}

/* The report's directory and the CSV are made and checked before any simulation runs. */
static int open_outputs(run_job *J)
{
    char err[4096];
    /* an interrupted run leaves no FILE.tmpXXXXXX and no half-built report behind */
    ah_out_cleanup_on_signals();
    if (J->report && ah_report_begin(&J->dest, J->report, err, sizeof err)) {
        fprintf(stderr, "airhybrid run: %s%s\n", err,
                J->ro.report ? "" : " (--report DIR writes it elsewhere, --no-report skips it)");
        return 2;
    }
    if (J->ro.csv && ah_out_open(&J->csv_out, J->ro.csv, err, sizeof err)) {
        fprintf(stderr, "airhybrid run: %s\n", err);
        return 2; /* the unfinished report goes in ah_cmd_run */
    }
    /* room for a list's entries too (expand_list: at most AH_REPORT_MAX_RUNS with a report) */
    if (J->report && !(J->kept = calloc(AH_REPORT_MAX_RUNS, sizeof *J->kept))) {
        if (J->ro.csv) ah_out_abort(&J->csv_out);
        fprintf(stderr, "airhybrid run: out of memory\n");
        return 1;
    }
    return 0;
}

/* A scenario that does not load because the file holds something else than a scenario or
 * a list of them (the loader's message would be about the missing fields): say what. */
static void explain_list(const char *path, const run_opts *ro, char *err, size_t errsz)
{
    ah_script *S;
    char perr[256];
    if (ah_script_new(&S, &ro->so, perr, sizeof perr)) return;
    json_t *probe = NULL;
    if (ah_script_test_probe(S, path, &probe, perr, sizeof perr) == AH_OK) {
        const json_t *kind = json_object_get(probe, "kind");
        size_t n = json_array_size(json_object_get(probe, "entries"));
        const json_t *skip = json_object_get(json_array_get(json_object_get(probe, "entries"), 0),
                                             "skip");
        int scenarios = json_is_string(kind) && strcmp(json_string_value(kind), "scenarios") == 0;
        if (scenarios && n == 1 && json_is_string(skip))
            snprintf(err, errsz,
                     "the file is a test that holds no scenario to run (%.300s); `airhybrid "
                     "test %s` checks it",
                     json_string_value(skip), path);
    }
    json_decref(probe);
    ah_script_free(S);
}

/* Where run i's report time series is streamed during the run: inside the report's
 * temporary directory, renamed to its final name (which needs every run's name) by
 * write_report. */
static void stream_path(const run_job *J, int i, char *out, size_t sz)
{
    snprintf(out, sz, "%s/timeseries.run%d.csv", J->dest.tmp, i);
}

/* Run i did not load: when its file returns a list of scenarios (a generator such as
 * scenarios/reference_cycles.lua) it becomes one run per entry, in file order, and -1 says
 * to run i again.  0: not a list (the load error stands); 2: a list the options refuse.
 * Only a file that failed to load as one scenario is probed: a plain run loads once. */
static int expand_list(run_job *J, int i)
{
    const char *cmd = "airhybrid run", *path = J->paths[i];
    ah_script *S;
    char err[1024];
    int n = 0;
    if (ah_script_new(&S, &J->ro.so, err, sizeof err)) return 0;
    ah_script_test_module(S);
    ah_script_count_scenarios(S, path, &n);
    ah_script_free(S);
    if (n <= 0) return 0;
    const run_opts *ro = &J->ro;
    /* one output file for many runs would mix them: a scenario of a list gets its own by a
     * file of its own (docs/scenarios.md, "Generators"); a report compares up to
     * AH_REPORT_MAX_RUNS runs, a list's entries among them */
    if (ro->csv || (ro->report && J->np - 1 + n > AH_REPORT_MAX_RUNS)) {
        if (!ro->csv)
            return ah_usage_error(cmd, "--report compares up to %d runs, and %s holds a list "
                                       "of %d (with the other scenarios, %d)",
                                  AH_REPORT_MAX_RUNS, path, n, J->np - 1 + n);
        const char *base = strrchr(path, '/');
        return ah_usage_error(cmd,
                              "%s writes the output of one scenario, and %s holds a list of %d; "
                              "give the scenario you want a file of its own beside the list, "
                              "holding `return dofile(\"%s\")[K]` for the K-th, and run that, or "
                              "run the list without %s",
                              ro->csv ? "--csv" : "--report", path, n, base ? base + 1 : path,
                              ro->csv ? "--csv" : "--report");
    }
    if (J->np - 1 + n > MAX_SCENARIOS)
        return ah_usage_error(cmd, "at most %d scenarios at a time (%s holds %d)",
                              MAX_SCENARIOS, path, n);
    for (int j = J->np - 1; j > i; j--) { /* the runs after i move up by n - 1 */
        J->paths[j + n - 1] = J->paths[j];
        J->index[j + n - 1] = J->index[j];
        J->count[j + n - 1] = J->count[j];
    }
    for (int k = 0; k < n; k++) {
        J->paths[i + k] = path;
        J->index[i + k] = k;
        J->count[i + k] = n;
    }
    J->np += n - 1;
    if (!J->list) J->list = path;
    return -1;
}

/* Every scenario, each corrected for its charge balance; 1 when one failed. */
static int run_all(run_job *J)
{
    char err[4096];
    int failed = 0;
    for (int i = 0; i < J->np; i++) {
        ah_out rcsv;
        char spath[4200];
        int streaming = J->report != NULL;
        if (streaming) {
            stream_path(J, i, spath, sizeof spath);
            if (ah_out_open(&rcsv, spath, err, sizeof err)) {
                fprintf(stderr, "airhybrid run: the report: %s\n", err);
                failed = 1;
                continue;
            }
        }
        ah_status rc = run_one(J->paths[i], J->index[i], &J->ro, 0.0,
                               J->ro.csv ? J->csv_out.f : NULL,
                               streaming ? rcsv.f : NULL, J->kept ? &J->kept[i] : NULL,
                               &J->sums[i], &J->infos[i], err, sizeof err);
        if (streaming) {
            char cerr[4096];
            if (rc)
                ah_out_abort(&rcsv);
            else if (ah_out_commit(&rcsv, cerr, sizeof cerr)) {
                fprintf(stderr, "airhybrid run: the report: %s\n", cerr);
                failed = 1;
            } else {
                ah_out_register_temp(spath, 0); /* a signal removes it with the directory */
            }
        }
        if (rc && J->index[i] < 0) {
            int x = expand_list(J, i);
            if (x == -1) {
                i--; /* its first entry now */
                continue;
            }
            if (x == 2) {
                if (J->ro.csv) ah_out_abort(&J->csv_out);
                return 2;
            }
        }
        char which[4200]; /* the file, and which of its list */
        if (J->index[i] >= 0)
            snprintf(which, sizeof which, "%s, scenario %d of %d", J->paths[i], J->index[i] + 1,
                     J->count[i]);
        else
            snprintf(which, sizeof which, "%s", J->paths[i]);
        if (rc) {
            if (J->index[i] < 0) explain_list(J->paths[i], &J->ro, err, sizeof err);
            fprintf(stderr, "airhybrid run: %s: %s\n", which, err);
            failed = 1;
            continue;
        }
        correct(J->paths[i], J->index[i], &J->ro, &J->infos[i], &J->sums[i]);
        char warn[512];
        for (int k = 0; ah_sim_warning(&J->sums[i], k, warn, sizeof warn); k++)
            fprintf(stderr, "airhybrid run: warning: %s: %s\n", which, warn);
    }
    if (J->ro.csv) {
        if (failed) ah_out_abort(&J->csv_out);
        else if (ah_out_commit(&J->csv_out, err, sizeof err)) {
            fprintf(stderr, "airhybrid run: %s\n", err);
            failed = 1;
        }
    }
    return failed;
}

static json_t *results_json(const run_job *J)
{
    if (J->list) { /* a list of scenarios: a list of summaries, in file order */
        json_t *arr = json_array();
        for (int i = 0; i < J->np; i++)
            json_array_append_new(arr, ah_summary_json(&J->sums[i], J->infos[i].name));
        return arr;
    }
    if (J->np == 1) return ah_summary_json(&J->sums[0], J->infos[0].name);
    json_t *j = json_object(), *arr = json_array();
    for (int i = 0; i < J->np; i++)
        json_array_append_new(arr, ah_summary_json(&J->sums[i], J->infos[i].name));
    json_object_set_new(j, "scenarios", arr);
    if (J->np >= 3 && J->np <= AH_COMPARE_MAX) { /* as the side-by-side table */
        const ah_sim_summary *S[AH_COMPARE_MAX];
        for (int i = 0; i < J->np; i++) S[i] = &J->sums[i];
        ah_savings_json(j, S, (size_t)J->np);
    }
    if (J->compare) {
        double a = J->sums[0].fuel_energy, b = J->sums[1].fuel_energy;
        json_object_set_new(j, "fuel_saving", json_real((a - b) / a));
        double ca = ah_summary_corrected_fuel(&J->sums[0]);
        double cb = ah_summary_corrected_fuel(&J->sums[1]);
        json_object_set_new(j, "fuel_saving_corrected",
                            isfinite(ca) && isfinite(cb) ? json_real((ca - cb) / ca)
                                                         : json_null());
    }
    return j;
}

/* The summary as JSON or as the tables; 1 when it could not be written. */
static int print_results(const run_job *J)
{
    if (J->ro.json) {
        return ah_cli_json_stdout("airhybrid run", results_json(J));
    }
    if (J->compare) {
        printf("The paper's comparison over the NEDC (Tables IV and V)\n\n");
        ah_summary_print_compare(stdout, &J->sums[0], J->infos[0].name, &J->sums[1],
                                 J->infos[1].name);
        printf("The paper reports 26.4 MJ and 22.4 MJ (Tables IV and V), a saving of more "
               "than 15 %%;\ndocs/validation.md sets our figures beside them and explains "
               "the differences.\n");
    } else {
        for (int i = 0; i < J->np; i++) {
            if (i) printf("\n");
            ah_summary_print(stdout, &J->sums[i], J->infos[i].name);
        }
        /* three runs or more (files, a list's entries): side by side as well */
        if (J->np >= 3 && J->np <= AH_COMPARE_MAX) {
            const ah_sim_summary *S[AH_COMPARE_MAX];
            const char *names[AH_COMPARE_MAX];
            for (int i = 0; i < J->np; i++) {
                S[i] = &J->sums[i];
                names[i] = J->infos[i].name;
            }
            printf("\nThe %d runs side by side (savings against the first)\n\n", J->np);
            ah_summary_print_compare_n(stdout, S, names, (size_t)J->np);
        }
    }
    return ah_cli_flush_stdout("airhybrid run");
}

/* A scenario's report.signals: its own run's choice, unless --signals gave one; 2 when a
 * name is not among the signals its strategy logged. */
static int pick_scenario_signals(const run_job *J, ah_report_run *runs)
{
    for (int i = 0; i < J->np; i++) {
        const run_info *in = &J->infos[i];
        if (in->n_report_signals == 0) continue;
        const char *names[AH_SCENARIO_REPORT_SIGNALS];
        for (int k = 0; k < in->n_report_signals; k++) names[k] = in->report_signals[k];
        char what[4200], err[4096];
        snprintf(what, sizeof what, "%s: report.signals", J->paths[i]);
        if (ah_report_pick_signals(&runs[i], names, (size_t)in->n_report_signals, what, err,
                                   sizeof err)) {
            fprintf(stderr, "airhybrid run: %s\n", err);
            return 2;
        }
    }
    return 0;
}

/* --signals: the chosen signals of each run whose strategy logged signals, which must all be
 * among them (a run that logged none draws no signals figure, as without the option); 2 when
 * a name is not, or no run logged any.  Without the option, each scenario's report.signals.
 * Checked before the report holds any file of its own (only the streamed time series, in its
 * temporary directory, which then goes). */
static int pick_signals(const run_job *J, ah_report_run *runs)
{
    if (!J->ro.signals_arg) return pick_scenario_signals(J, runs);
    char what[300], err[4096];
    snprintf(what, sizeof what, "--signals %s", J->ro.signals_arg);
    int any = 0;
    for (int i = 0; i < J->np; i++) {
        if (!(runs[i].signal_names && runs[i].signal_names->n > 0) && J->np > 1) continue;
        any = 1;
        if (ah_report_pick_signals(&runs[i], J->ro.signals, J->ro.n_signals, what, err,
                                   sizeof err)) {
            fprintf(stderr, "airhybrid run: %s\n", err);
            return 2;
        }
    }
    if (!any) {
        fprintf(stderr, "airhybrid run: %s: none of the %d runs' strategies logged signals (a "
                        "strategy logs signals with `log` in its decision)\n", what, J->np);
        return 2;
    }
    return 0;
}

/* The report of one run or the comparison of two, with its provenance; 1 when it could not
 * be written. */
static int write_report(run_job *J)
{
    char err[4096];
    ah_report_run runs[AH_REPORT_MAX_RUNS];
    for (int i = 0; i < J->np && i < AH_REPORT_MAX_RUNS; i++) {
        const run_info *in = &J->infos[i];
        runs[i] = (ah_report_run){.name = in->name,
                                  .scenario_file = J->paths[i],
                                  .sum = &J->sums[i],
                                  .rows = J->kept[i].rows,
                                  .n_rows = J->kept[i].n,
                                  .engine = in->engine,
                                  .charging_valve = in->charging_valve,
                                  .tank_min_pressure = in->tank.min_pressure,
                                  .tank_max_pressure = in->tank.max_pressure,
                                  .tank_temperature = in->tank_temperature,
                                  .paper_table = J->compare ? 4 + i : 0,
                                  .signal_names = &J->kept[i].names,
                                  .signals = J->kept[i].sig,
                                  .tank_ambient_temperature = in->tank.ambient_temperature,
                                  .ambient_pressure = in->ambient_pressure,
                                  .window_t0 = J->ro.window_t0,
                                  .window_t1 = J->ro.window_t1,
                                  .timeseries_streamed = 1};
        /* the window must lie within the cycle, which only the run knows */
        if (J->ro.window && J->ro.window_t1 > J->sums[i].duration) {
            fprintf(stderr,
                    "airhybrid run: --window %s: T1 = %g s is past the end of %s's cycle "
                    "(%g s); the window must lie within 0..%g s\n",
                    J->ro.window, J->ro.window_t1, in->name, J->sums[i].duration,
                    J->sums[i].duration);
            return 2;
        }
    }
    int rc = pick_signals(J, runs);
    if (rc) return rc;
    /* the streamed time series get their names now that every run's name is known */
    for (int i = 0; i < J->np; i++) {
        char from[4200], name[200], to[4400];
        stream_path(J, i, from, sizeof from);
        ah_report_file_name(name, sizeof name, runs, (size_t)J->np, (size_t)i, "timeseries", "csv");
        snprintf(to, sizeof to, "%s/%s", J->dest.tmp, name);
        if (rename(from, to) != 0) {
            fprintf(stderr, "airhybrid run: the report: cannot rename %s: %s\n", from,
                    strerror(errno));
            return 1;
        }
    }
    char cmdline[4096], date[32];
    const char *rev = ah_git_revision();
    ah_report_provenance prov = {
        .version = ah_version(),
        .git_revision = strcmp(rev, "unknown") != 0 ? rev : NULL,
        .command_line = ah_join_command_line(cmdline, sizeof cmdline, J->argc, J->argv),
        .date = ah_utc_now(date, sizeof date)};
    ah_report_track(&J->dest, runs, (size_t)J->np);
    if (ah_report_write(J->dest.tmp, runs, (size_t)J->np, &prov, err, sizeof err) ||
        ah_report_commit(&J->dest, err, sizeof err)) {
        fprintf(stderr, "airhybrid run: the report: %s\n", err);
        return 1;
    }
    /* last line of the output; on stderr when stdout carries JSON or CSV */
    int quiet = J->ro.json || (J->ro.csv && strcmp(J->ro.csv, "-") == 0);
    fprintf(quiet ? stderr : stdout, "%sReport written to %s/report.html\n", quiet ? "" : "\n",
            J->report);
    return quiet ? 0 : ah_cli_flush_stdout("airhybrid run");
}

int ah_cmd_run(int argc, char **argv)
{
    run_job *J = calloc(1, sizeof *J);
    ah_args *a = calloc(1, sizeof *a); /* holds the --cycles directories the runs read */
    int rc = 1;
    if (!J || !a) {
        fprintf(stderr, "airhybrid run: out of memory\n");
        goto done;
    }
    J->argc = argc;
    J->argv = argv;
    if ((rc = parse_options(J, a, argc, argv)) >= 0) goto done;
    if ((rc = resolve_job(J)) != 0) goto done;
    if ((rc = open_outputs(J)) == 0) {
        rc = run_all(J);
        if (!rc) rc = print_results(J);
        if (!rc && J->report) rc = write_report(J);
    }
    ah_report_abort(&J->dest); /* an unfinished report (a failed run) goes; a committed one stays */
    for (int i = 0; J->kept && i < J->np; i++) ah_report_rows_free(&J->kept[i]);
    free(J->kept);
done:
    for (int i = 0; J && i < J->nfound; i++) free(J->found[i]);
    free(J);
    free(a);
    return rc;
}
