/* report_figures.h — the figures of the paper drawn from the simulation, and the run report.
 *
 * A run report is one directory: summary.json, the time series as CSV, the figures as SVG
 * and PNG — vehicle speed against the driving cycle (Figure 7), the operating modes under
 * the speed trace (Figures 8-9), the tank pressure (Figure 10), the fuel mass consumed
 * (Figure 11), the engine's operating points over the torque envelopes of the modes used
 * (load.h) — and report.html, one self-contained page with the energy balance (Tables IV-V)
 * and the SAE J1711 charge-balance verdict (report_html.c).  One run gives the scenario's
 * report; two give the comparison of the paper (both on each figure, tables side by side).
 *
 * Also the P-V diagram of ideal cycles (Figures 2-6): state points joined by the real
 * process curves, isentropes sampled densely (p V^gamma = const), isobars and isochores as
 * straight lines, so that the polygon's area is the cycle work.
 *
 * Every figure written here passes through one trace hook (ah_report_set_trace), so tests
 * compare what is drawn with what the CSV holds without reading pixels.
 */
#ifndef AH_REPORT_FIGURES_H
#define AH_REPORT_FIGURES_H

#include <stddef.h>

#include "cycle.h"
#include "sim.h"
#include "status.h"

#ifdef AH_HAVE_PLOT
#include "plot.h"
#endif

#define AH_REPORT_DEFAULT_DIR "report" /* the default job's comparison report, cwd-relative */

/* ---- rows kept for the figures ----------------------------------------------------------- */

/* The time series of one run in memory, collected only when a report is asked for. */
typedef struct {
    ah_sim_row *rows;
    size_t n, cap;
    int nomem;      /* an allocation failed: the run stops, the report is not written */
    ah_row_fn next; /* every row is passed on (the --csv stream); NULL: none */
    void *next_ud;
} ah_report_rows;

/* An ah_row_fn: ud is an ah_report_rows.  Appends the row (amortised doubling), then calls
 * next; non-zero stops the run (out of memory, or next failed). */
int ah_report_rows_add(void *ud, const ah_sim_row *r);
void ah_report_rows_free(ah_report_rows *rr);

/* ---- the run report ------------------------------------------------------------------------ */

/* One run as the report shows it. */
typedef struct {
    const char *name; /* scenario name */
    const ah_sim_summary *sum;
    const ah_sim_row *rows; /* in time order, at least 2 */
    size_t n_rows;
    ah_engine engine;         /* the scenario's engine, ah_engine_init'ed (torque envelopes) */
    int charging_valve;       /* 0: conventional engine, no tank */
    double tank_min_pressure; /* Pa, the tank's limits drawn on Figure 10 (NAN: not drawn) */
    double tank_max_pressure; /* Pa */
    double tank_temperature;  /* K, initial: T_t for the torque envelopes */
} ah_report_run;

/* 1 when this build can draw figures (PLplot); the report needs them. */
int ah_report_available(void);

/* Creates dir (and missing parents) and checks that files can be written in it, so that a
 * command fails before a long simulation rather than after it.  AH_ERR_IO names the path. */
ah_status ah_report_prepare_dir(const char *dir, char *err, size_t errsz);

/* Writes the report of 1 or 2 runs into dir (already prepared).  Every file is written
 * atomically.  The file names are those ah_report_files lists. */
ah_status ah_report_write(const char *dir, const ah_report_run *runs, size_t n_runs, char *err,
                          size_t errsz);

/* The files ah_report_write writes for these runs, NULL-terminated, in a static buffer
 * (valid until the next call): for tests and the page's file list. */
const char *const *ah_report_files(const ah_report_run *runs, size_t n_runs);

/* The file of run k of n: "STEM.EXT" for one run, "STEM_NAME.EXT" for each of two (NAME
 * is the run's name with other characters than letters, digits, '-' and '_' made '_').
 * ext NULL: no extension. */
void ah_report_file_name(char *out, size_t sz, const ah_report_run *runs, size_t n, size_t k,
                         const char *stem, const char *ext);

/* report_html.c: report.html into dir, referencing only the files named by ah_report_files. */
ah_status ah_report_write_html(const char *dir, const ah_report_run *runs, size_t n_runs, char *err,
                               size_t errsz);

/* The mean tank pressure over a run's rows (Pa): the state the torque envelopes of the
 * operating-point figure are computed at.  NAN without a tank. */
double ah_report_envelope_pressure(const ah_report_run *run);

#ifdef AH_HAVE_PLOT

/* ---- the trace hook --------------------------------------------------------------------- */

/* Called for every primitive of every figure written through this module (the run report,
 * `airhybrid pv`, `airhybrid map --plot`), with the file's path.  Process-wide, like
 * PLplot's own state; NULL switches it off. */
typedef void (*ah_report_trace_fn)(void *ctx, const char *path, const ah_draw *d);
void ah_report_set_trace(ah_report_trace_fn fn, void *ctx);

/* ah_plot_write through the trace hook (f->trace is replaced for the call). */
ah_status ah_report_plot(const ah_figure *f, const char *path, char *err, size_t errsz);

/* ---- P-V diagrams ------------------------------------------------------------------------- */

#define AH_REPORT_PV_MAX_CURVES 12
#define AH_REPORT_PV_SAMPLES 400 /* points per isentrope: the chord error of the area is ~1e-5 */

typedef struct {
    const ah_cycle *cy;
    const char *label; /* legend text, e.g. "charging-close=0.00025" */
    int reference;     /* the atmospheric cycle of Figures 5-6: solid, conventional colour */
} ah_report_pv_curve;

/* The figure and the arrays it points into. */
typedef struct {
    ah_figure fig;
    ah_panel panel;
    ah_series series[2 * AH_REPORT_PV_MAX_CURVES];
    double *buf;        /* every x and y array */
    const char **text;  /* point labels */
    char (*labels)[16]; /* storage of merged labels ("4=5") */
    char legend[AH_REPORT_PV_MAX_CURVES][AH_PLOT_MAX_TEXT + 1];
    char title[AH_PLOT_MAX_TEXT + 1];
    int dropped_zero; /* log axes: V = 0 points were left out */
} ah_report_pv;

/* Builds the P-V diagram of n cycles (1..AH_REPORT_PV_MAX_CURVES): for curve k, series 2k is the
 * closed process polyline (V in cm^3, p in MPa as drawn) and 2k+1 its numbered state points.
 * log_axes: log-log, with the V = 0 points of the four-stroke gas exchange (7', 8') left out
 * and the title saying so.  title: the first part of the title. */
ah_status ah_report_pv_build(ah_report_pv *pv, const ah_report_pv_curve *curves, size_t n,
                             int log_axes, const char *title, char *err, size_t errsz);
void ah_report_pv_free(ah_report_pv *pv);

#endif /* AH_HAVE_PLOT */

#endif
