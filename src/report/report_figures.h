/* report_figures.h — the figures of the paper drawn from the simulation.
 *
 * The run report's figures (the list and file names are report_run.h's): vehicle speed
 * against the driving cycle (Figure 7), the operating modes under the speed trace (Figures
 * 8-9), the tank pressure (Figure 10), the fuel mass consumed (Figure 11), the engine's
 * operating points over the torque envelopes of the modes used (load.h), the fired points
 * over the conventional mode's brake-efficiency contours, the operating-point histogram, the
 * energy audit, the tank's temperature and exergy, the mode strip over a window.  One run gives the
 * scenario's figures; two give the comparison of the paper (both on each figure); up to
 * AH_REPORT_MAX_RUNS more a comparison of them all (the mode strip stacks their bands).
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
#include "report_run.h"
#include "sim.h"
#include "status.h"

#ifdef AH_HAVE_PLOT
#include "plot.h"
#endif

/* ---- rows kept for the figures ----------------------------------------------------------- */

/* The rows of one run kept for its figures, collected only when a report is asked for: all
 * of them up to AH_REPORT_KEEP_ROWS, beyond that the ones a picture needs (report_figures.c:
 * each of at most AH_REPORT_KEEP_GROUPS groups keeps its ends, extremes and mode changes), so
 * memory stays flat however long the run. */
#define AH_REPORT_KEEP_ROWS 32768
#define AH_REPORT_KEEP_GROUPS 1024
#define AH_REPORT_KEEP_CHANGES 6
typedef struct {
    ah_sim_row *rows;
    size_t n, cap;
    size_t *ord;         /* each kept row's ordinal among all rows */
    unsigned char *mark; /* scratch of the compaction */
    size_t seen;         /* rows passed so far */
    size_t group;        /* rows per group after the last compaction (0: none yet) */
    int nomem;      /* an allocation failed: the run stops, the report is not written */
    /* the strategy's logged signals: the names of the first row that has them, each kept
     * row's values (AH_SIM_MAX_SIGNALS per row, NAN where none) beside it */
    ah_sim_signals names;
    double *sig;
    ah_row_fn next; /* every row is passed on (the --csv stream); NULL: none */
    void *next_ud;
} ah_report_rows;

/* An ah_row_fn: ud is an ah_report_rows.  Keeps the row (see above), then calls next; an
 * error stops the run (out of memory, or next failed). */
ah_status ah_report_rows_add(void *ud, const ah_sim_row *r);
void ah_report_rows_free(ah_report_rows *rr);

/* ---- the run report's figures -------------------------------------------------------------- */

/* Draws the figures figs (from ah_report_figures) of these runs into dir, each as STEM.svg
 * and STEM.png, every file atomically. */
ah_status ah_report_draw_figures(const char *dir, const ah_report_run *runs, size_t n_runs,
                                 const ah_report_fig *figs, size_t n_figs, char *err,
                                 size_t errsz);

/* ---- data of the figures (for their tests) ------------------------------------------------ */

/* The tank's closed-system exergy (J) at a row's state, dead state (ambient_pressure, or the
 * engine's intake pressure when 0; tank_ambient_temperature): tank.c's ah_tank_exergy. */
double ah_report_tank_exergy(const ah_report_run *run, const ah_sim_row *r);

/* The energy audit's segments: the sinks of the run's energy balance (sim.c's stage_summary),
 * whose sum is the fuel energy to the run's residual, in the order they are stacked. */
#define AH_REPORT_ENERGY_KINDS 12
void ah_report_energy_terms(const ah_sim_summary *s, double out[AH_REPORT_ENERGY_KINDS]);
const char *ah_report_energy_kind_name(size_t k); /* NULL past the last */

/* The time-weighted operating-point histogram: the time (s) of the steps whose engine speed
 * and brake torque fall in each cell (a step's time is the gap to the row before it; the
 * first row's is the next gap), over the cells of width dx (rad/s, 250 rpm unless the range
 * needs more than AH_REPORT_HIST_NX) and dy (N m, a 1-2-5 step) from (x0, y0).  Steps with
 * the engine off go to off_time, so the cells and off_time sum to total_time.  Returns 0
 * when the engine never ran. */
#define AH_REPORT_HIST_NX 24
#define AH_REPORT_HIST_NY 16
typedef struct {
    double x0, dx, y0, dy;
    int nx, ny;
    double time[AH_REPORT_HIST_NX][AH_REPORT_HIST_NY];
    double off_time, total_time;
} ah_report_hist;
int ah_report_histogram(const ah_report_run *run, ah_report_hist *h);

/* The brake-efficiency map of the engine in conventional mode, the ideal cycle of eqs 33-41
 * and 46-49 with friction eq 51 as load.c solves it: at each speed of a grid from the idle
 * speed to the top of the operating-point figure's axis, the full-load torque and torques
 * from 0 to it, T_max (b / (ny - 1))^2 (the grid follows the envelope and is finest at low
 * torque, where the efficiency bends most), each node's brake efficiency
 * eta_b = T 2 pi n_rev / (m_f Q_LHV) per cycle (0 at zero torque).  Returns 0 when the
 * engine cannot be mapped (no envelope at some speed). */
#define AH_REPORT_MAP_NX 36
#define AH_REPORT_MAP_NY 25
typedef struct {
    int nx, ny;
    double speed[AH_REPORT_MAP_NX];      /* rad/s */
    double torque_max[AH_REPORT_MAP_NX]; /* N m, full load */
    double torque[AH_REPORT_MAP_NX][AH_REPORT_MAP_NY];     /* N m, the node's delivered torque */
    double efficiency[AH_REPORT_MAP_NX][AH_REPORT_MAP_NY]; /* brake efficiency, 0..1 */
} ah_report_effmap;
int ah_report_efficiency_map(const ah_report_run *run, ah_report_effmap *map);

/* The contour of the map at efficiency `level` (marching squares, linear along each cell's
 * edges), as at most max segments: x[2i], y[2i] to x[2i+1], y[2i+1] (rad/s, N m).  Returns
 * how many. */
size_t ah_report_map_contours(const ah_report_effmap *map, double level, double *x, double *y,
                              size_t max);

/* The rows of the --window figure: the first row with t >= window_t0 and the number of rows
 * from there with t <= window_t1; returns 0 (and 0 rows) when the run has no window. */
int ah_report_window(const ah_report_run *run, size_t *first, size_t *count);

/* The brake-torque band of mode m at engine speed omega (rad/s) that the operating-point
 * figure draws: the least torque_min and greatest torque_max of ah_load_envelope over the
 * tank pressures at which the run was in mode m (sampled across their range; a mode that did
 * not run: the mean tank pressure), at the run's initial tank temperature.  0 when the mode
 * cannot run at that speed at any of them. */
int ah_report_envelope_band(const ah_report_run *run, ah_mode m, double omega, double *tmin,
                            double *tmax);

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
    const char *label; /* its name, e.g. "charging-close=0.00025" */
    const char *legend; /* legend text in the axes' units ("charging-close 250 cm³"); NULL:
                           label */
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
    double vm;          /* m^3, the clearance volume: a labelled tick on the volume axis */
    char vm_label[32];
    const char *vm_text;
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
