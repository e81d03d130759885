/* report_run.h — the run report as a whole: which files it holds, in which order they are
 * written, and how the directory replaces the previous report atomically.
 *
 * A run report is one directory: summary.json (with a provenance object), the time series as
 * CSV, the figures of report_figures.h as SVG and PNG, and report.html (report_html.c), one
 * self-contained page.  This module owns the file list (ah_report_files, ah_report_file_name)
 * and the writing order (ah_report_write); the figures and the page only consume the list.
 *
 * Atomicity: ah_report_begin builds the report in a fresh directory beside the target
 * (`DIR.tmpXXXXXX`), ah_report_commit swaps it in with one rename (an exchange when DIR
 * exists, so a reader never sees half of one report and half of another) and removes the old
 * one; ah_report_abort removes the unfinished one.  A failed run leaves the previous report
 * byte-identical, two concurrent runs each swap in a whole report, and SIGINT/SIGTERM remove
 * the unfinished directory (the registry of report.h).
 */
#ifndef AH_REPORT_RUN_H
#define AH_REPORT_RUN_H

#include <stddef.h>

#include "engine.h"
#include "sim.h"
#include "status.h"

#define AH_REPORT_DEFAULT_DIR "report" /* the default job's comparison report, cwd-relative */
#define AH_REPORT_MAX_RUNS 8 /* a comparison of up to 8 (ah_summary_print_compare_n) */
#define AH_REPORT_SIGNAL_PANELS 3 /* the signals figure's panels (plot.h's AH_PLOT_MAX_PANELS) */

/* Where a report came from (summary.json's "provenance", the page's footer).  Any field may
 * be NULL (left out). */
typedef struct {
    const char *version;      /* the program's, "0.1.0" */
    const char *git_revision; /* the source tree's at build time, when the build knew it */
    const char *command_line; /* the arguments, shell-quoted and joined */
    const char *date;         /* UTC, ISO 8601: "2026-12-17T02:50:00Z" */
} ah_report_provenance;

/* One run as the report shows it. */
typedef struct {
    const char *name; /* scenario name */
    const char *scenario_file; /* its path (provenance; its SHA-256 is computed); NULL: none */
    const ah_sim_summary *sum;
    const ah_sim_row *rows; /* in time order, at least 2 (decimated rows are fine) */
    size_t n_rows;
    int timeseries_streamed;  /* 1: its CSV (every output row) was streamed into the report's
                                 directory during the run; 0: ah_report_write writes it from
                                 rows */
    ah_engine engine;         /* the scenario's engine, ah_engine_init'ed (torque envelopes) */
    int charging_valve;       /* 0: conventional engine, no tank */
    double tank_min_pressure; /* Pa, the tank's limits drawn on Figure 10 (NAN: not drawn) */
    double tank_max_pressure; /* Pa */
    double tank_temperature;  /* K, initial: T_t for the torque envelopes */
    int paper_table;          /* 4 or 5: the paper's Table IV or V is shown beside it; 0: none */
    /* the strategy's logged signals: their names (NULL or n = 0: none) and each row's values,
     * AH_SIM_MAX_SIGNALS per row (ah_report_rows keeps them) */
    const ah_sim_signals *signal_names;
    const double *signals;
    /* the signals the signals figure draws, one panel each in this order: columns of
     * signal_names (ah_report_pick_signals); n_signal_pick 0: the first
     * AH_REPORT_SIGNAL_PANELS in column order */
    int signal_pick[AH_REPORT_SIGNAL_PANELS];
    size_t n_signal_pick;
    double tank_ambient_temperature; /* K, the dead state of the tank's exergy */
    double ambient_pressure;  /* Pa, the dead state's pressure; 0: the engine's intake pressure */
    double window_t0, window_t1; /* s, --window: the mode strip over t0 <= t <= t1 is drawn
                                    as well when t0 < t1 (the same in every run) */
} ah_report_run;

/* 1 when this build can draw figures (PLplot); the report needs them. */
int ah_report_available(void);

/* ---- the file list ------------------------------------------------------------------------- */

/* The figures a report can hold (each written as STEM.svg and STEM.png). */
typedef enum {
    AH_FIG_SPEED = 0, /* Figure 7: speed against the cycle */
    AH_FIG_MODES,     /* Figures 8-9: the mode strip under the speed trace */
    AH_FIG_TANK,      /* Figure 10: tank pressure (a run with a tank) */
    AH_FIG_FUEL,      /* Figure 11: fuel mass consumed */
    AH_FIG_POINTS,    /* per run: operating points over the torque envelopes */
    AH_FIG_SIGNALS,   /* per run with logged signals: the strategy's signals against time */
    AH_FIG_TANK_STATE, /* the tank's temperature and exergy (a run with a tank) */
    AH_FIG_ENERGY,     /* the energy audit: fuel energy and its sinks, a bar pair per run */
    AH_FIG_HISTOGRAM,  /* per run: time-weighted operating-point histogram */
    AH_FIG_MODES_WINDOW, /* the mode strip over --window T0:T1 (runs[0].window_t0 < t1) */
    AH_FIG_EFFICIENCY_MAP, /* per run: the fired operating points over the conventional
                            * mode's brake-efficiency contours */
    AH_FIG_KIND_COUNT
} ah_report_fig_kind;

#define AH_REPORT_MAX_FIGURES 40 /* 7 shared, 4 per run at most */

typedef struct {
    ah_report_fig_kind kind;
    size_t run;     /* the run of a per-run figure; 0 otherwise */
    char stem[160]; /* file name without the extension */
} ah_report_fig;

/* The figures of a report of these runs, in the order they are drawn and shown; returns
 * how many (at most AH_REPORT_MAX_FIGURES). */
size_t ah_report_figures(const ah_report_run *runs, size_t n_runs, ah_report_fig *out);

/* The files ah_report_write writes for these runs, NULL-terminated, in a static buffer
 * (valid until the next call), in the order they are written. */
const char *const *ah_report_files(const ah_report_run *runs, size_t n_runs);

/* The file of run k of n: "STEM.EXT" for one run, "STEM_NAME.EXT" for each of several (NAME
 * is the run's name with other characters than letters, digits, '-' and '_' made '_').
 * ext NULL: no extension. */
void ah_report_file_name(char *out, size_t sz, const ah_report_run *runs, size_t n, size_t k,
                         const char *stem, const char *ext);

/* Chooses the signals run's figure draws (`airhybrid run --signals`): names, n of them
 * (1..AH_REPORT_SIGNAL_PANELS), each one the run's strategy logged, drawn in this order.
 * `what` names the option or field for the message.  AH_ERR_RANGE when a name is not among
 * the run's signals (the message names it and lists those the strategy logged, or says it
 * logged none) or when n is out of range; the run is unchanged then. */
ah_status ah_report_pick_signals(ah_report_run *run, const char *const *names, size_t n,
                                 const char *what, char *err, size_t errsz);

/* 1 when any run has a tank (Figure 10 is drawn). */
int ah_report_any_tank(const ah_report_run *runs, size_t n);

/* The mean tank pressure over a run's rows (Pa); NAN without a tank. */
double ah_report_mean_tank_pressure(const ah_report_run *run);

/* ---- writing ------------------------------------------------------------------------------- */

/* Writes the report of 1 to AH_REPORT_MAX_RUNS runs into dir, which exists: summary.json, the time series,
 * the figures, report.html, in the order of ah_report_files.  prov may be NULL. */
ah_status ah_report_write(const char *dir, const ah_report_run *runs, size_t n_runs,
                          const ah_report_provenance *prov, char *err, size_t errsz);

/* A report being built beside its directory. */
typedef struct {
    char *dir;  /* the report's directory (owned) */
    char *tmp;  /* DIR.tmpXXXXXX (owned), NULL when nothing is being built */
    int slots[96]; /* signal-cleanup registry entries of the directory and its files */
    size_t n_slots;
} ah_report_dest;

/* Checks dir (a directory that holds only a report's files, or nothing yet; its parents are
 * created) and creates the temporary directory beside it, so that a command fails before a
 * long simulation rather than after it.  AH_ERR_IO names the path and what is wrong. */
ah_status ah_report_begin(ah_report_dest *d, const char *dir, char *err, size_t errsz);
/* Registers the files the report will hold for signal cleanup (call once the runs are known;
 * names only, nothing is written). */
void ah_report_track(ah_report_dest *d, const ah_report_run *runs, size_t n_runs);
/* Swaps the finished temporary directory in for dir and removes the previous report. */
ah_status ah_report_commit(ah_report_dest *d, char *err, size_t errsz);
/* Removes the temporary directory and whatever was written into it; dir is untouched.
 * Idempotent, harmless after a commit. */
void ah_report_abort(ah_report_dest *d);

/* The same in two calls, for commands that keep no handle: the check of ah_report_begin
 * (nothing is created but missing parents), and begin + write + commit (abort on failure). */
ah_status ah_report_prepare_dir(const char *dir, char *err, size_t errsz);
ah_status ah_report_write_atomic(const char *dir, const ah_report_run *runs, size_t n_runs,
                                 const ah_report_provenance *prov, char *err, size_t errsz);

/* SHA-256 of len bytes (FIPS 180-4) as 64 lowercase hex digits and a NUL in hex[65]. */
void ah_sha256_hex(const void *data, size_t len, char hex[65]);

#endif
