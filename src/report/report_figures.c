/* report_figures.c — the run report's figures (see report_figures.h; which figures and
 * their file names are report_run.c's): the paper's Figures 7-11 and the operating points
 * over the torque envelopes of load.h (eq 51 friction included: brake torque) built from the
 * rows of the run, and the P-V diagram of Figures 2-6 built from the cycles of cycle.h.
 *
 * The figures hand the rows to plot.c as they are; plot.c min/max-decimates every time-series
 * line to its pixel columns (AH_PLOT_DECIMATE_FACTOR), so the drawn vertices are a subset of
 * the CSV's rows that keeps each column's extremes, which the tests check through the trace
 * hook.  The operating-point scatter is thinned to one marker per cell of a 200 x 200 grid,
 * about four pixels: a marker is eight pixels wide, so nothing visible is lost, and each
 * marker is a glyph that costs far more than a line vertex.
 */
#include "report_figures.h"
#include "text.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "load.h"
#include "report.h"
#include "report_run.h"
#include "units.h"

/* The buffer of a name cut to a label's characters (ah_utf8_shorten, which also stops at
 * the buffer's end, on a character boundary): a scenario's name is at most 127 bytes. */
#define AH_NAME_LABEL 128

#define PATH_MAX_ 4096

/* ---- rows kept for the figures ----------------------------------------------------------- */

/* Memory stays flat however long the run: up to AH_REPORT_KEEP_ROWS rows are kept as they
 * come; when that fills, the rows are grouped into at most AH_REPORT_KEEP_GROUPS groups of
 * consecutive rows (by their ordinal, so every later row falls in the same grid) and of each
 * group only the rows a picture needs are kept: its first and last, the lowest and highest of
 * every quantity a figure draws (speed, target, tank pressure and temperature, engine speed and
 * torque), and the first rows where the mode, the clutch slip or the friction brake change
 * (at most AH_REPORT_KEEP_CHANGES).  With more groups than a figure has pixel columns, each
 * column keeps its extremes (to within one column where a group straddles two), which is what
 * plot.c's decimation would keep of the full series; the CSV still gets every row. */

static int brake_on(const ah_sim_row *r)
{
    return r->force_brake > 1.0;
}

static int state_changed(const ah_sim_row *a, const ah_sim_row *b)
{
    return a->mode != b->mode || (a->clutch == AH_CLUTCH_SLIPPING) != (b->clutch == AH_CLUTCH_SLIPPING) ||
           brake_on(a) != brake_on(b);
}

/* The quantities whose extremes each group keeps. */
static double drawn_quantity(const ah_sim_row *r, int q)
{
    switch (q) {
    case 0: return r->speed;
    case 1: return r->target_speed;
    case 2: return r->tank_pressure;
    case 3: return r->tank_temperature;
    case 4: return r->engine_speed;
    default: return r->engine_torque;
    }
}
#define N_DRAWN 6

/* Keeps the needed rows of rows[a, b) (one group), compacted to rows[*out...]. */
static void keep_group(ah_report_rows *rr, size_t a, size_t b, size_t *out)
{
    unsigned char *keep = rr->mark + a;
    memset(keep, 0, b - a);
    keep[0] = 1;
    keep[b - a - 1] = 1;
    for (int q = 0; q < N_DRAWN; q++) {
        size_t lo = a, hi = a;
        for (size_t i = a + 1; i < b; i++) {
            double v = drawn_quantity(&rr->rows[i], q);
            if (v < drawn_quantity(&rr->rows[lo], q)) lo = i;
            if (v > drawn_quantity(&rr->rows[hi], q)) hi = i;
        }
        keep[lo - a] = keep[hi - a] = 1;
    }
    int changes = 0;
    for (size_t i = a + 1; i < b && changes < AH_REPORT_KEEP_CHANGES; i++)
        if (state_changed(&rr->rows[i - 1], &rr->rows[i])) {
            keep[i - a] = keep[i - 1 - a] = 1;
            changes++;
        }
    for (size_t i = a; i < b; i++)
        if (keep[i - a]) {
            rr->rows[*out] = rr->rows[i];
            rr->ord[*out] = rr->ord[i];
            memmove(rr->sig + *out * AH_SIM_MAX_SIGNALS, rr->sig + i * AH_SIM_MAX_SIGNALS,
                    AH_SIM_MAX_SIGNALS * sizeof *rr->sig);
            (*out)++;
        }
}

static void compact(ah_report_rows *rr)
{
    size_t group = rr->group ? rr->group : 1;
    while (rr->seen / group > AH_REPORT_KEEP_GROUPS)
        group *= 2;
    rr->group = group;
    size_t out = 0, a = 0;
    while (a < rr->n) {
        size_t g = rr->ord[a] / group, b = a + 1;
        while (b < rr->n && rr->ord[b] / group == g)
            b++;
        keep_group(rr, a, b, &out);
        a = b;
    }
    rr->n = out;
}

ah_status ah_report_rows_add(void *ud, const ah_sim_row *r)
{
    ah_report_rows *rr = ud;
    if (!rr->rows) {
        rr->cap = AH_REPORT_KEEP_ROWS;
        rr->rows = malloc(rr->cap * sizeof *rr->rows);
        rr->ord = malloc(rr->cap * sizeof *rr->ord);
        rr->mark = malloc(rr->cap);
        rr->sig = malloc(rr->cap * AH_SIM_MAX_SIGNALS * sizeof *rr->sig);
        if (!rr->rows || !rr->ord || !rr->mark || !rr->sig) {
            rr->nomem = 1;
            return AH_ERR_NOMEM;
        }
    }
    if (rr->n == rr->cap) compact(rr);
    /* 26 rows per group at most (ends, 12 extremes, 12 around changes) x 1024 groups: the
     * compaction always frees room; the guard only keeps a broken invariant from writing
     * past the array */
    if (rr->n == rr->cap) return rr->next ? rr->next(rr->next_ud, r) : AH_OK;
    if (r->signals && !rr->names.n) rr->names = *r->signals;
    double *v = rr->sig + rr->n * AH_SIM_MAX_SIGNALS;
    for (int i = 0; i < rr->names.n; i++)
        v[i] = r->signals && i < r->signals->n ? r->signals->value[i] : NAN;
    rr->rows[rr->n] = *r;
    rr->rows[rr->n].signals = NULL; /* the row's pointer is valid only during this call */
    rr->ord[rr->n++] = rr->seen++;
    return rr->next ? rr->next(rr->next_ud, r) : AH_OK;
}

void ah_report_rows_free(ah_report_rows *rr)
{
    free(rr->rows);
    free(rr->ord);
    free(rr->mark);
    free(rr->sig);
    rr->rows = NULL;
    rr->ord = NULL;
    rr->mark = NULL;
    rr->sig = NULL;
    rr->names.n = 0;
    rr->n = rr->cap = rr->seen = rr->group = 0;
}

#ifdef AH_HAVE_PLOT

/* ---- the trace hook --------------------------------------------------------------------- */

static ah_report_trace_fn trace_fn;
static void *trace_ctx;
static const char *trace_path;

void ah_report_set_trace(ah_report_trace_fn fn, void *ctx)
{
    trace_fn = fn;
    trace_ctx = ctx;
}

static void trace_relay(void *ctx, const ah_draw *d)
{
    (void)ctx;
    if (trace_fn) trace_fn(trace_ctx, trace_path, d);
}

ah_status ah_report_plot(const ah_figure *f, const char *path, char *err, size_t errsz)
{
    ah_figure g = *f;
    g.trace = trace_fn ? trace_relay : NULL;
    g.trace_ctx = NULL;
    trace_path = path;
    ah_status rc = ah_plot_write(&g, path, err, errsz);
    trace_path = NULL;
    return rc;
}

/* ---- figure storage ------------------------------------------------------------------------ */

#define MAX_ALLOCS 64

typedef struct {
    ah_figure f;
    ah_panel pa[AH_PLOT_MAX_PANELS];
    ah_series se[AH_PLOT_MAX_PANELS][AH_PLOT_MAX_SERIES];
    char title[AH_PLOT_MAX_TEXT + 1];
    char text[AH_PLOT_MAX_SERIES][AH_PLOT_MAX_TEXT + 1]; /* series labels */
    size_t ntext;
    void *mem[MAX_ALLOCS];
    size_t nmem;
    int nomem;
} figbuf;

static void fb_init(figbuf *fb)
{
    memset(fb, 0, sizeof *fb);
    fb->f.panels = fb->pa;
    for (size_t p = 0; p < AH_PLOT_MAX_PANELS; p++)
        fb->pa[p].series = fb->se[p];
}

static void *fb_alloc(figbuf *fb, size_t bytes)
{
    void *p = fb->nmem < MAX_ALLOCS ? malloc(bytes ? bytes : 1) : NULL;
    if (!p) {
        fb->nomem = 1;
        return NULL;
    }
    fb->mem[fb->nmem++] = p;
    return p;
}

static void fb_free(figbuf *fb)
{
    for (size_t i = 0; i < fb->nmem; i++)
        free(fb->mem[i]);
    fb->nmem = 0;
}

/* A label kept in the figure's own storage (the legend needs it until the write). */
static const char *fb_text(figbuf *fb, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

static const char *fb_text(figbuf *fb, const char *fmt, ...)
{
    if (fb->ntext >= AH_PLOT_MAX_SERIES) return "";
    char *t = fb->text[fb->ntext++];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(t, AH_PLOT_MAX_TEXT + 1, fmt, ap);
    va_end(ap);
    ah_utf8_trim_partial(t); /* PLplot refuses a character cut short */
    return t;
}

/* Appends a series to panel p; NULL when the panel is full. */
static ah_series *fb_series(figbuf *fb, size_t p)
{
    ah_panel *pa = &fb->pa[p];
    if (pa->n_series >= AH_PLOT_MAX_SERIES) return NULL;
    ah_series *s = &fb->se[p][pa->n_series++];
    memset(s, 0, sizeof *s);
    return s;
}

/* A RECTS series of m rectangles [x0, x1] x [y0, y1] in categories cat of cats, into the
 * first panel (the energy bars and the histogram's cells). */
static void rects_series(figbuf *fb, size_t m, const double *x0, const double *x1,
                         const double *y0, const double *y1, const int *cat,
                         const ah_band_category *cats, size_t n_cats)
{
    ah_series *s = fb_series(fb, 0);
    *s = (ah_series){.kind = AH_SERIES_RECTS,
                     .n = m,
                     .x = x0,
                     .x_upper = x1,
                     .y = y0,
                     .y_upper = y1,
                     .category = cat,
                     .categories = cats,
                     .n_categories = n_cats};
}

/* Writes DIR/STEM.svg and DIR/STEM.png. */
static ah_status fb_write(figbuf *fb, const char *dir, const char *stem, char *err, size_t errsz)
{
    if (fb->nomem) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    static const char *const ext[2] = {"svg", "png"};
    for (int k = 0; k < 2; k++) {
        char path[PATH_MAX_];
        snprintf(path, sizeof path, "%s/%s.%s", dir, stem, ext[k]);
        ah_status rc = ah_report_plot(&fb->f, path, err, errsz);
        if (rc) return rc;
    }
    return AH_OK;
}

/* ---- the columns the figures draw ---------------------------------------------------------- */

/* N: the brakes count as on above this, as in sim.c's brake time and events (below it the
 * brake force is round-off of the force balance, e.g. holding the car at rest). */
#define BRAKE_ON 1.0

typedef struct {
    size_t n;
    double *t;     /* s, end of each step */
    double *edges; /* n + 1 step boundaries: the band segments */
    double *v, *target, *fuel, *ptank;
    int *mode, *slip, *brake; /* band categories (-1: nothing in that row) */
} columns;

static int columns_make(columns *c, const ah_report_run *run)
{
    size_t n = run->n_rows;
    memset(c, 0, sizeof *c);
    c->n = n;
    c->t = malloc(n * sizeof *c->t);
    c->edges = malloc((n + 1) * sizeof *c->edges);
    c->v = malloc(n * sizeof *c->v);
    c->target = malloc(n * sizeof *c->target);
    c->fuel = malloc(n * sizeof *c->fuel);
    c->ptank = malloc(n * sizeof *c->ptank);
    c->mode = malloc(n * sizeof *c->mode);
    c->slip = malloc(n * sizeof *c->slip);
    c->brake = malloc(n * sizeof *c->brake);
    if (!c->t || !c->edges || !c->v || !c->target || !c->fuel || !c->ptank || !c->mode ||
        !c->slip || !c->brake)
        return -1;
    const ah_sim_row *r = run->rows;
    for (size_t i = 0; i < n; i++) {
        c->t[i] = r[i].t;
        c->v[i] = r[i].speed;
        c->target[i] = r[i].target_speed;
        c->fuel[i] = r[i].fuel_mass;
        c->ptank[i] = r[i].tank_pressure;
        c->mode[i] = (int)r[i].mode;
        c->slip[i] = r[i].clutch == AH_CLUTCH_SLIPPING ? AH_OVERLAY_CLUTCH_SLIP : -1;
        c->brake[i] = r[i].force_brake > BRAKE_ON ? AH_OVERLAY_FRICTION_BRAKE : -1;
        c->edges[i + 1] = r[i].t;
    }
    /* each row ends its step: the first step starts one step before the first row, unless
     * that row is the initial state (step 0, sim.h), an instant that no step ran up to */
    double dt = n >= 2 ? r[1].t - r[0].t : 0.0;
    c->edges[0] = r[0].step == 0 ? r[0].t : r[0].t - (dt > 0.0 ? dt : 0.0);
    return 0;
}

static void columns_free(columns *c)
{
    free(c->t);
    free(c->edges);
    free(c->v);
    free(c->target);
    free(c->fuel);
    free(c->ptank);
    free(c->mode);
    free(c->slip);
    free(c->brake);
    memset(c, 0, sizeof *c);
}

/* ---- styles ------------------------------------------------------------------------------ */

/* Runs are not modes: they are drawn in black and grey, so that the mode colours keep their
 * one meaning.  The later runs are drawn first, wide and grey, the first run last, thin and
 * black on top: where two coincide the black line shows with a grey halo, where they part
 * both show.  Solid lines only: a dashed line reaches the SVG as one element per dash, which
 * made a figure of two NEDC runs 2 MB. */
static ah_style run_style(size_t k)
{
    ah_style s;
    memset(&s, 0, sizeof s);
    if (k == 0) {
        s.colour = (ah_rgb){0x10, 0x10, 0x10};
        s.width = 1.6;
    } else if (k == 1) {
        s.colour = (ah_rgb){0x80, 0x80, 0x80};
        s.width = 4.0;
    } else {
        /* more runs (up to AH_REPORT_MAX_RUNS): greys alternating light and dark between the
         * first two, each narrower than the one drawn before it, so that every one shows */
        static const unsigned char grey[] = {0xB4, 0x4C, 0xA0, 0x60, 0xC4, 0x38};
        unsigned char g = grey[(k - 2) % sizeof grey];
        s.colour = (ah_rgb){g, g, g};
        s.width = 3.5 - 0.3 * (double)(k - 2);
    }
    return s;
}

static ah_style target_style(void)
{
    ah_style s;
    memset(&s, 0, sizeof s);
    s.colour = (ah_rgb){0xC4, 0xC4, 0xC4}; /* a wide pale halo the vehicle's line sits on */
    s.width = 6.0;
    return s;
}

/* Time from the start of the first step to the end of the last, over every run drawn. */
static ah_axis time_axis(const columns *c, size_t n)
{
    ah_axis a = {.quantity = "time", .unit = "s"};
    a.min = c[0].edges[0];
    a.max = c[0].t[c[0].n - 1];
    for (size_t k = 1; k < n; k++) {
        if (c[k].edges[0] < a.min) a.min = c[k].edges[0];
        if (c[k].t[c[k].n - 1] > a.max) a.max = c[k].t[c[k].n - 1];
    }
    return a;
}
static const ah_axis speed_axis = {.quantity = "vehicle speed", .unit = "km/h", .scale = 3.6};

static const char *run_label(figbuf *fb, const ah_report_run *runs, size_t n, size_t k,
                             const char *single)
{
    return n == 1 ? single : fb_text(fb, "%s", runs[k].name);
}

/* ---- Figure 7: vehicle speed against the driving cycle -------------------------------------- */

static ah_status figure_speed(const char *dir, const char *stem, const ah_report_run *runs, const columns *c,
                              size_t n, char *err, size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing speed.");
    fb_init(fb);
    fb->f.title = "Vehicle speed against the driving cycle (paper Figure 7)";
    fb->f.n_panels = 1;
    ah_panel *pa = &fb->pa[0];
    pa->x = time_axis(c, n);
    pa->y = speed_axis;
    pa->legend = AH_LEGEND_OUTSIDE_RIGHT; /* any driving cycle: never over the trace */
    ah_series *s = fb_series(fb, 0);
    *s = (ah_series){.kind = AH_SERIES_LINE,
                     .label = "target speed",
                     .n = c[0].n,
                     .x = c[0].t,
                     .y = c[0].target,
                     .style = target_style()};
    for (size_t j = 0; j < n; j++) {
        size_t k = n - 1 - j; /* the first run on top */
        s = fb_series(fb, 0);
        *s = (ah_series){.kind = AH_SERIES_LINE,
                         .label = run_label(fb, runs, n, k, "vehicle"),
                         .n = c[k].n,
                         .x = c[k].t,
                         .y = c[k].v,
                         .style = run_style(k)};
    }
    ah_status rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- Figures 8-9: operating modes under the speed trace -------------------------------------- */

/* The band's y label: short enough to stand beside a band a hundred pixels tall.  The
 * paper's pair is "conventional" and "hybrid"; other pairs are "run 1" and "run 2", named in
 * full in the speed legend. */
static int pair_by_engine(const ah_report_run *runs, size_t n)
{
    return n == 2 && runs[0].charging_valve != runs[1].charging_valve;
}

static const char *band_label(figbuf *fb, const ah_report_run *runs, size_t n, size_t k)
{
    if (n == 1) return "mode";
    if (pair_by_engine(runs, n)) return runs[k].charging_valve ? "hybrid" : "conventional";
    return fb_text(fb, "run %zu", k + 1);
}

static const char *speed_label(figbuf *fb, const ah_report_run *runs, size_t n, size_t k)
{
    if (n == 1) return "vehicle speed";
    /* "conventional car", not "conventional": the legend merges equal labels, and the
     * conventional mode needs its own swatch */
    if (pair_by_engine(runs, n)) return runs[k].charging_valve ? "hybrid car" : "conventional car";
    char nm[AH_NAME_LABEL];
    return fb_text(fb, "run %zu: %s", k + 1, ah_utf8_shorten(nm, sizeof nm, runs[k].name, 22));
}

/* One legend for every band, in the right margin from the top panel down: a legend beside
 * each band would have to fit its hundred pixels.  The legend lists the categories a band
 * uses, so two bands of zero-width segments (drawn as nothing) in the top panel carry every
 * category used below. */
static void modes_legend(figbuf *fb, const columns *c, size_t n, const ah_band_category *modes,
                         const ah_band_category *over)
{
    int *used = fb_alloc(fb, (AH_MODE_COUNT + AH_OVERLAY_COUNT) * sizeof *used);
    double *zero = fb_alloc(fb, (AH_MODE_COUNT + AH_OVERLAY_COUNT + 1) * sizeof *zero);
    if (used && zero) {
        int seen[AH_MODE_COUNT + AH_OVERLAY_COUNT] = {0};
        for (size_t k = 0; k < n; k++)
            for (size_t i = 0; i < c[k].n; i++) {
                if (c[k].mode[i] >= 0 && c[k].mode[i] < AH_MODE_COUNT) seen[c[k].mode[i]] = 1;
                if (c[k].slip[i] >= 0) seen[AH_MODE_COUNT + c[k].slip[i]] = 1;
                if (c[k].brake[i] >= 0) seen[AH_MODE_COUNT + c[k].brake[i]] = 1;
            }
        size_t nm = 0, no = 0;
        for (int m = 0; m < AH_MODE_COUNT; m++)
            if (seen[m]) used[nm++] = m;
        for (int v = 0; v < AH_OVERLAY_COUNT; v++)
            if (seen[AH_MODE_COUNT + v]) used[nm + no++] = v;
        for (size_t i = 0; i <= nm + no; i++)
            zero[i] = c[0].edges[0];
        ah_series *s;
        if (nm && (s = fb_series(fb, 0)))
            *s = (ah_series){.kind = AH_SERIES_BAND,
                             .n = nm,
                             .x = zero,
                             .category = used,
                             .categories = modes,
                             .n_categories = AH_MODE_COUNT};
        if (no && (s = fb_series(fb, 0)))
            *s = (ah_series){.kind = AH_SERIES_BAND,
                             .n = no,
                             .x = zero,
                             .category = used + nm,
                             .categories = over,
                             .n_categories = AH_OVERLAY_COUNT};
    }
}

/* One band row of run k's strip: categories cat over the steps, between the fractions lo and
 * hi of the panel's height, segments widened to min_px. */
static void strip_band(figbuf *fb, size_t panel, const columns *ck, const int *cat,
                       const ah_band_category *cats, size_t n_cats, double lo, double hi,
                       double min_px)
{
    ah_series *s = fb_series(fb, panel);
    if (!s) return;
    *s = (ah_series){.kind = AH_SERIES_BAND,
                     .n = ck->n,
                     .x = ck->edges,
                     .category = cat,
                     .categories = cats,
                     .n_categories = n_cats,
                     .row_lo = lo,
                     .row_hi = hi,
                     .min_px = min_px};
}

/* Run k's strip under the speed trace, in its own panel or (stacked: more than two runs)
 * the k-th slice from the top of the one band panel: the modes fill the lower part; clutch
 * slip and friction braking, which happen during a mode, have a row each above it, widened
 * to 2 pixels so that a one-step event stays visible. */
static void mode_strip(figbuf *fb, const ah_report_run *runs, const columns *c, size_t n,
                       size_t k, int stacked, const ah_axis *x, const ah_band_category *modes,
                       const ah_band_category *over)
{
    size_t p = stacked ? 1 : 1 + k;
    double lo = stacked ? (double)(n - 1 - k) / (double)n : 0.0;
    double span = stacked ? 0.9 / (double)n : 1.0;
    if (!stacked) {
        ah_panel *pb = &fb->pa[p];
        pb->x = *x;
        pb->y = (ah_axis){.quantity = band_label(fb, runs, n, k)};
        pb->height = n == 1 ? 0.55 : 0.45;
    }
    strip_band(fb, p, &c[k], c[k].mode, modes, AH_MODE_COUNT, lo, lo + 0.6 * span, 0.0);
    strip_band(fb, p, &c[k], c[k].slip, over, AH_OVERLAY_COUNT, lo + 0.66 * span,
               lo + 0.81 * span, 2.0);
    strip_band(fb, p, &c[k], c[k].brake, over, AH_OVERLAY_COUNT, lo + 0.85 * span, lo + span,
               2.0);
}

/* The modes of every run under the speed trace; t0 < t1: over that window only (the
 * columns hold its rows), with the axis fixed to it. */
static ah_status figure_modes_in(const char *dir, const char *stem, const ah_report_run *runs,
                                 const columns *c, size_t n, double t0, double t1, char *err,
                                 size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing modes.");
    fb_init(fb);
    int conv = 0, hyb = 0;
    for (size_t k = 0; k < n; k++) {
        if (runs[k].charging_valve)
            hyb = 1;
        else
            conv = 1;
    }
    fb->f.title = conv && hyb ? "Operating modes (paper Figures 8 and 9)"
                  : hyb       ? "Operating modes of the hybrid engine (paper Figure 9)"
                              : "Operating modes of the conventional engine (paper Figure 8)";
    if (t1 > t0) {
        snprintf(fb->title, sizeof fb->title, "%.120s, %g-%g s", fb->f.title, t0, t1);
        ah_utf8_trim_partial(fb->title);
        fb->f.title = fb->title;
    }
    /* one band panel per run for one or two (the paper's Figures 8 and 9); for more, one
     * panel of n bands, run 1 at the top (the figure has at most AH_PLOT_MAX_PANELS) */
    int stacked = n > 2;
    fb->f.n_panels = stacked ? 2 : 1 + n;
    fb->f.share_x = 1;
    fb->f.height = n == 1 ? 600 : 720;
    ah_panel *pa = &fb->pa[0];
    pa->x = time_axis(c, n);
    if (t1 > t0) {
        pa->x.min = t0;
        pa->x.max = t1;
    }
    pa->y = speed_axis;
    pa->legend = AH_LEGEND_OUTSIDE_RIGHT;
    for (size_t j = 0; j < n; j++) {
        size_t k = n - 1 - j; /* the first run on top */
        ah_series *s = fb_series(fb, 0);
        *s = (ah_series){.kind = AH_SERIES_LINE,
                         .label = speed_label(fb, runs, n, k),
                         .n = c[k].n,
                         .x = c[k].t,
                         .y = c[k].v,
                         .style = run_style(k)};
    }
    const ah_band_category *modes = ah_plot_mode_categories();
    const ah_band_category *over = ah_plot_overlay_categories();

    modes_legend(fb, c, n, modes, over);
    if (stacked) {
        ah_panel *pb = &fb->pa[1];
        pb->x = pa->x;
        pb->y = (ah_axis){.quantity = fb_text(fb, "runs 1-%zu, top down", n)};
        pb->height = 0.2 * (double)n;
    }
    for (size_t k = 0; k < n; k++) mode_strip(fb, runs, c, n, k, stacked, &pa->x, modes, over);
    ah_status rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
    free(fb);
    return rc;
}

static ah_status figure_modes(const char *dir, const char *stem, const ah_report_run *runs,
                              const columns *c, size_t n, char *err, size_t errsz)
{
    return figure_modes_in(dir, stem, runs, c, n, 0.0, 0.0, err, errsz);
}

/* ---- Figure 10: tank pressure ------------------------------------------------------------ */

static ah_status figure_tank(const char *dir, const char *stem, const ah_report_run *runs, const columns *c, size_t n,
                             char *err, size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing tank.");
    fb_init(fb);
    fb->f.title = "Air tank pressure (paper Figure 10)";
    fb->f.n_panels = 1;
    ah_panel *pa = &fb->pa[0];
    pa->x = time_axis(c, n);
    pa->y = (ah_axis){.quantity = "tank pressure", .unit = "MPa", .scale = 1e-6};
    pa->legend = AH_LEGEND_OUTSIDE_RIGHT;
    int labelled = 0;
    size_t drawn = 0;
    for (size_t k = 0; k < n; k++) {
        if (!runs[k].sum->has_tank) continue;
        ah_series *s = fb_series(fb, 0);
        *s = (ah_series){.kind = AH_SERIES_LINE,
                         .label = run_label(fb, runs, n, k, "tank pressure"),
                         .n = c[k].n,
                         .x = c[k].t,
                         .y = c[k].ptank,
                         .style = run_style(drawn++)};
        /* the tank's limits: below the least it counts as empty, no mode fills it past the
         * greatest */
        const double lim[2] = {runs[k].tank_min_pressure, runs[k].tank_max_pressure};
        for (int j = 0; j < 2; j++) {
            if (!isfinite(lim[j])) continue;
            double *x = fb_alloc(fb, 2 * sizeof *x), *y = fb_alloc(fb, 2 * sizeof *y);
            ah_series *l = fb_series(fb, 0);
            if (!x || !y || !l) break;
            x[0] = c[k].edges[0];
            x[1] = c[k].t[c[k].n - 1];
            y[0] = y[1] = lim[j];
            *l = (ah_series){.kind = AH_SERIES_LINE,
                             .n = 2,
                             .x = x,
                             .y = y,
                             .label = labelled ? NULL : "tank limits"};
            l->style.colour = (ah_rgb){0x90, 0x90, 0x90};
            l->style.dash = AH_DASH_SHORT;
            l->style.width = 1.5;
            labelled = 1;
        }
    }
    ah_status rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- Figure 11: fuel mass consumed -------------------------------------------------------- */

static ah_status figure_fuel(const char *dir, const char *stem, const ah_report_run *runs, const columns *c, size_t n,
                             char *err, size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing fuel.");
    fb_init(fb);
    fb->f.title = "Fuel mass consumed (paper Figure 11)";
    fb->f.n_panels = 1;
    ah_panel *pa = &fb->pa[0];
    pa->x = time_axis(c, n);
    pa->y = (ah_axis){.quantity = "fuel mass consumed", .unit = "g", .scale = 1e3};
    pa->legend = AH_LEGEND_UPPER_LEFT;
    for (size_t j = 0; j < n; j++) {
        size_t k = n - 1 - j; /* the first run on top */
        ah_series *s = fb_series(fb, 0);
        *s = (ah_series){.kind = AH_SERIES_LINE,
                         .label = run_label(fb, runs, n, k, "fuel"),
                         .n = c[k].n,
                         .x = c[k].t,
                         .y = c[k].fuel,
                         .style = run_style(k)};
    }
    ah_status rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- the strategy's logged signals -------------------------------------------------------- */

_Static_assert(AH_REPORT_SIGNAL_PANELS <= AH_PLOT_MAX_PANELS,
               "the chosen signals fit the figure's panels");

/* One panel per signal against time: the chosen ones in the order chosen (run->signal_pick,
 * `run --signals`), or else the first AH_REPORT_SIGNAL_PANELS of the run's signals in their
 * column order; a step that logged none leaves a gap.  SI values as logged: the names carry
 * their units when the strategy gives them (recoverable_J). */
static ah_status figure_signals(const char *dir, const char *stem, const ah_report_run *run,
                                const columns *c, char *err, size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing signals.");
    fb_init(fb);
    const ah_sim_signals *sig = run->signal_names;
    size_t np = sig && sig->n > 0 ? (size_t)sig->n : 0;
    if (np > AH_REPORT_SIGNAL_PANELS) np = AH_REPORT_SIGNAL_PANELS;
    if (run->n_signal_pick > 0 && np > 0) np = run->n_signal_pick;
    char nm[AH_NAME_LABEL];
    fb->f.title = fb_text(fb, "Signals logged by the strategy of %s",
                          ah_utf8_shorten(nm, sizeof nm, run->name, 100));
    fb->f.n_panels = np;
    fb->f.share_x = 1;
    for (size_t p = 0; p < np; p++) {
        /* the panel's column among the signals */
        size_t col = run->n_signal_pick > 0 ? (size_t)run->signal_pick[p] : p;
        if (col >= (size_t)sig->n) break; /* not a column (ah_report_pick_signals checks) */
        double *x = fb_alloc(fb, c->n * sizeof *x), *y = fb_alloc(fb, c->n * sizeof *y);
        if (!x || !y) break;
        /* the finite values, in runs between the steps that logged none */
        size_t m = 0, runs_n = 0;
        for (size_t i = 0; i < c->n; i++) {
            double v = run->signals[i * AH_SIM_MAX_SIGNALS + col];
            if (!isfinite(v)) continue;
            if (m == 0 || !isfinite(run->signals[(i - 1) * AH_SIM_MAX_SIGNALS + col])) runs_n++;
            x[m] = c->t[i];
            y[m++] = v;
        }
        ah_panel *pa = &fb->pa[p];
        pa->x = time_axis(c, 1);
        pa->y = (ah_axis){.quantity = sig->name[col], .unit = "", .scale = 1.0};
        pa->legend = AH_LEGEND_NONE;
        ah_style st = run_style(p);
        if (runs_n > AH_PLOT_MAX_SERIES - 1) runs_n = 1; /* too many gaps: one line through all */
        /* one series per run of consecutive finite rows (a lone value is a marker) */
        size_t k = 0;
        for (size_t i = 0; i < c->n && m > 0;) {
            if (!isfinite(run->signals[i * AH_SIM_MAX_SIGNALS + col])) {
                i++;
                continue;
            }
            size_t j = i;
            while (j < c->n && isfinite(run->signals[j * AH_SIM_MAX_SIGNALS + col])) j++;
            size_t len = runs_n == 1 ? m : j - i;
            ah_series *s = fb_series(fb, p);
            if (!s) break;
            *s = (ah_series){.kind = len >= 2 ? AH_SERIES_LINE : AH_SERIES_POINTS,
                             .label = k == 0 ? sig->name[col] : NULL, .n = len, .x = x + k,
                             .y = y + k, .style = st};
            k += len;
            if (runs_n == 1) break;
            i = j;
        }
    }
    ah_status rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- operating points over the torque envelopes ------------------------------------------- */

#define ENV_GRID 61
/* Tank pressures sampled across a mode's range: each pneumatic envelope edge is monotone in
 * the tank pressure (the work scales with p_t, eqs 11, 20, 42, 45), so the ends bound it and
 * the inner samples only guard a curvature we do not expect. */
#define ENV_PRESSURES 7

static int has_envelope(ah_mode m)
{
    return m == AH_MODE_CONVENTIONAL || m == AH_MODE_MOTOR || m == AH_MODE_PUMP ||
           m == AH_MODE_SUPERCHARGE || m == AH_MODE_UNDERCHARGE || m == AH_MODE_CUTOFF;
}

/* The engine cannot fire below its idle speed (section 4.1: no torque at 0 rpm); the
 * pneumatic modes run from standstill. */
static int pneumatic(ah_mode m)
{
    return m == AH_MODE_MOTOR || m == AH_MODE_PUMP;
}

/* The modes whose envelope moves with the tank pressure. */
static int pneumatic_envelope(ah_mode m)
{
    return m == AH_MODE_MOTOR || m == AH_MODE_PUMP || m == AH_MODE_SUPERCHARGE ||
           m == AH_MODE_UNDERCHARGE;
}

typedef struct {
    uint64_t key;
    size_t i;
} cell;

static int cell_cmp(const void *a, const void *b)
{
    const cell *x = a, *y = b;
    if (x->key != y->key) return x->key < y->key ? -1 : 1;
    return x->i < y->i ? -1 : x->i > y->i;
}

static int index_cmp(const void *a, const void *b)
{
    const cell *x = a, *y = b;
    return x->i < y->i ? -1 : x->i > y->i;
}

/* The rows of mode m, one per cell of a grid `res` cells across each axis range (about four
 * figure pixels): the first row in time of each occupied cell. */
static size_t thin_points(const ah_report_run *run, ah_mode m, int fired, double wmax, double tlo,
                          double thi, double *x, double *y, cell *scratch)
{
    const double res = 160.0; /* cells of ~5 px: about half a marker */
    size_t k = 0;
    for (size_t i = 0; i < run->n_rows; i++) {
        const ah_sim_row *r = &run->rows[i];
        if (r->mode != m || !isfinite(r->engine_speed) || !isfinite(r->engine_torque)) continue;
        if (fired && !(r->fuel_rate > 0.0)) continue; /* fired: the steps that burnt fuel */
        double fx = r->engine_speed / wmax, fy = (r->engine_torque - tlo) / (thi - tlo);
        if (fx < 0.0) fx = 0.0;
        if (fx > 1.0) fx = 1.0;
        if (fy < 0.0) fy = 0.0;
        if (fy > 1.0) fy = 1.0;
        scratch[k].key = (uint64_t)(fx * res) * 4096u + (uint64_t)(fy * res);
        scratch[k].i = i;
        k++;
    }
    qsort(scratch, k, sizeof *scratch, cell_cmp);
    size_t u = 0;
    for (size_t j = 0; j < k; j++)
        if (u == 0 || scratch[j].key != scratch[u - 1].key) scratch[u++] = scratch[j];
    qsort(scratch, u, sizeof *scratch, index_cmp);
    for (size_t j = 0; j < u; j++) {
        x[j] = run->rows[scratch[j].i].engine_speed;
        y[j] = run->rows[scratch[j].i].engine_torque;
    }
    return u;
}

/* The tank pressures at which mode m ran (Pa); 0 when it never ran. */
static int mode_pressures(const ah_report_run *run, ah_mode m, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t i = 0; i < run->n_rows; i++)
        if (run->rows[i].mode == m && isfinite(run->rows[i].tank_pressure)) {
            if (run->rows[i].tank_pressure < *lo) *lo = run->rows[i].tank_pressure;
            if (run->rows[i].tank_pressure > *hi) *hi = run->rows[i].tank_pressure;
        }
    return *lo <= *hi;
}

int ah_report_envelope_band(const ah_report_run *run, ah_mode m, double omega, double *tmin,
                            double *tmax)
{
    ah_engine e = run->engine;
    char msg[256];
    if (ah_engine_init(&e, msg, sizeof msg)) return 0;
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    double plo = e.intake_pressure, phi = e.intake_pressure;
    if (run->charging_valve && !mode_pressures(run, m, &plo, &phi)) {
        double pt = ah_report_mean_tank_pressure(run);
        plo = phi = isfinite(pt) ? pt : e.intake_pressure;
    }
    *tmin = INFINITY;
    *tmax = -INFINITY;
    for (int j = 0; j < ENV_PRESSURES; j++) {
        double p = plo + (phi - plo) * j / (ENV_PRESSURES - 1.0);
        ah_reservoir tank = {p, run->tank_temperature};
        ah_envelope env;
        if (ah_load_envelope(&lm, m, omega, tank, &env, msg, sizeof msg)) continue;
        if (env.torque_min < *tmin) *tmin = env.torque_min;
        if (env.torque_max > *tmax) *tmax = env.torque_max;
    }
    return *tmin <= *tmax;
}

/* figure_points' envelope of mode m (over the tank pressures it ran at) under the points,
 * the frame's torque range *tlo..*thi widened to hold it where it is fixed, *env_label the
 * legend entry the mode's points join.  0 when the figure is full (stop adding). */
static int add_envelope(figbuf *fb, const ah_report_run *run, const ah_engine *e, int m,
                        double wmax, double *tlo, double *thi, const char **env_label)
{
    double w0 = pneumatic((ah_mode)m) ? 0.0 : e->idle_speed;
    double *x = fb_alloc(fb, ENV_GRID * sizeof *x), *lo = fb_alloc(fb, ENV_GRID * sizeof *lo),
           *hi = fb_alloc(fb, ENV_GRID * sizeof *hi);
    if (!x || !lo || !hi) return 0;
    size_t k = 0;
    for (int g = 0; g < ENV_GRID; g++) {
        double w = w0 + (wmax - w0) * g / (ENV_GRID - 1.0);
        /* the band over the tank pressures the mode ran at: the least torque_min and
         * the greatest torque_max (a speed where the mode cannot run is left out) */
        if (!ah_report_envelope_band(run, (ah_mode)m, w, &lo[k], &hi[k])) continue;
        x[k] = w;
        k++;
    }
    if (k < 2) return 1;
    ah_series *s = fb_series(fb, 0);
    if (!s) return 0;
    /* No translucent tints (overlapping tints of five modes mix into mud) and no hatch
     * (five overlapping hatches bury the points and cost 400 kB of SVG): the outline
     * alone, solid, in the mode's colour (the palette keeps the colours 0.10 apart in
     * luma, so the outlines stay apart in greyscale; each mode's points have their own
     * marker shape too).  Not dashed: PLplot draws each dash as its own SVG path, and
     * the dashed outlines alone took 120 kB of the 300 kB an SVG may have. */
    ah_style st = ah_plot_mode_style((ah_mode)m);
    st.marker = AH_MARKER_NONE;
    st.no_fill = 1;
    st.hatch = AH_HATCH_NONE;
    st.width = 2.0;
    st.dash = AH_DASH_SOLID;
    double plo, phi;
    const char *label = ah_mode_name((ah_mode)m);
    if (run->charging_valve && pneumatic_envelope((ah_mode)m) &&
        mode_pressures(run, (ah_mode)m, &plo, &phi))
        label = fb_text(fb, "%s, %.2f-%.2f MPa", ah_mode_name((ah_mode)m), plo * 1e-6,
                        phi * 1e-6);
    /* cutoff has one torque per speed: a line */
    *s = (ah_series){.kind = m == AH_MODE_CUTOFF ? AH_SERIES_LINE : AH_SERIES_ENVELOPE,
                     .n = k,
                     .x = x,
                     .y = lo,
                     .y_upper = m == AH_MODE_CUTOFF ? NULL : hi,
                     .style = st,
                     .label = label};
    /* the points of the mode join this entry (same label) */
    *env_label = label;
    /* the frame holds the points and the fixed envelopes (conventional, cut-off); a
     * pneumatic envelope's edges at high tank pressure reach several times the torques
     * driven and are cut by the frame rather than squeezing the points flat */
    if (!pneumatic_envelope((ah_mode)m) || !run->charging_valve)
        for (size_t i = 0; i < k; i++) {
            if (lo[i] < *tlo) *tlo = lo[i];
            if (hi[i] > *thi) *thi = hi[i];
        }
    return 1;
}

/* figure_points' operating points of mode m, thinned to one per cell of the frame
 * (wmax, tlo..thi), joining the legend entry env_label.  0 when the figure is full. */
static int add_points(figbuf *fb, const ah_report_run *run, int m, double wmax, double tlo,
                      double thi, const char *env_label, cell *scratch)
{
    double *x = fb_alloc(fb, run->n_rows * sizeof *x),
           *y = fb_alloc(fb, run->n_rows * sizeof *y);
    if (!x || !y) return 0;
    size_t k = thin_points(run, (ah_mode)m, 0, wmax, tlo, thi, x, y, scratch);
    if (k == 0) return 1;
    ah_series *s = fb_series(fb, 0);
    if (!s) return 0;
    ah_style st = ah_plot_mode_style((ah_mode)m);
    /* An open glyph in a light colour (idle's yellow square) is all but invisible on
     * white, in the legend too: it is drawn filled, with a dark outline over it. */
    ah_marker outline = AH_MARKER_NONE;
    if (ah_plot_luma(st.colour) > 0.75 && st.marker == AH_MARKER_OPEN_SQUARE) {
        st.marker = AH_MARKER_SQUARE;
        outline = AH_MARKER_OPEN_SQUARE;
    }
    /* the same label: the legend shows the envelope and the marker in one entry */
    *s = (ah_series){.kind = AH_SERIES_POINTS,
                     .n = k,
                     .x = x,
                     .y = y,
                     .style = st,
                     .label = env_label ? env_label : ah_mode_name((ah_mode)m)};
    if (outline != AH_MARKER_NONE && (s = fb_series(fb, 0))) {
        ah_style os = st;
        os.colour = (ah_rgb){0x30, 0x30, 0x30};
        os.marker = outline;
        *s = (ah_series){.kind = AH_SERIES_POINTS, .n = k, .x = x, .y = y, .style = os};
    }
    return 1;
}

/* The one panel of an engine-map figure (operating points, histogram, efficiency map):
 * engine speed in rpm against brake torque, the legend outside, the title fb->title. */
static ah_panel *speed_torque_panel(figbuf *fb)
{
    fb->f.title = fb->title;
    fb->f.n_panels = 1;
    fb->f.height = 640;
    ah_panel *pa = &fb->pa[0];
    pa->x = (ah_axis){.quantity = "engine speed", .unit = "rpm", .scale = 1.0 / AH_RPM};
    pa->y = (ah_axis){.quantity = "brake torque", .unit = "N m"};
    pa->legend = AH_LEGEND_OUTSIDE_RIGHT;
    return pa;
}

/* The top of the speed axis of the operating-point figures (rad/s): the run's highest
 * engine speed with 10 % room (at least 1.65 idle speeds), within the engine's limit. */
static double speed_range(const ah_report_run *run, const ah_engine *e)
{
    double wmax = e->idle_speed * 1.5;
    for (size_t i = 0; i < run->n_rows; i++)
        if (run->rows[i].engine_speed > wmax) wmax = run->rows[i].engine_speed;
    wmax *= 1.1;
    return wmax > e->max_speed ? e->max_speed : wmax;
}

static ah_status figure_points(const char *dir, const char *stem, const ah_report_run *run,
                               char *err, size_t errsz)
{
    ah_engine e = run->engine;
    char msg[256];
    if (ah_engine_init(&e, msg, sizeof msg))
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: %s", run->name, msg);
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    double wmax = speed_range(run, &e);
    double tlo = INFINITY, thi = -INFINITY;
    int used[AH_MODE_COUNT] = {0};
    for (size_t i = 0; i < run->n_rows; i++) {
        const ah_sim_row *r = &run->rows[i];
        if (r->mode >= 0 && r->mode < AH_MODE_COUNT) used[r->mode] = 1;
        if (r->mode != AH_MODE_OFF && isfinite(r->engine_torque)) {
            if (r->engine_torque < tlo) tlo = r->engine_torque;
            if (r->engine_torque > thi) thi = r->engine_torque;
        }
    }

    figbuf *fb = calloc(1, sizeof *fb);
    cell *scratch = malloc((run->n_rows ? run->n_rows : 1) * sizeof *scratch);
    if (!fb || !scratch) {
        free(fb);
        free(scratch);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    }
    fb_init(fb);
    char nm[AH_NAME_LABEL];
    snprintf(fb->title, sizeof fb->title,
             run->charging_valve
                 ? "Operating points of %s; envelopes over the tank pressures of each mode"
                 : "Operating points and torque envelopes of %s",
             ah_utf8_shorten(nm, sizeof nm, run->name, 40));
    ah_utf8_trim_partial(fb->title);
    ah_panel *pa = speed_torque_panel(fb);

    /* envelopes underneath, in the palette's order */
    const char *env_label[AH_MODE_COUNT] = {0};
    for (int m = 0; m < AH_MODE_COUNT; m++)
        if (used[m] && has_envelope((ah_mode)m) &&
            !add_envelope(fb, run, &e, m, wmax, &tlo, &thi, &env_label[m]))
            break;
    if (!(tlo < thi)) {
        tlo = -1.0;
        thi = 1.0;
    }
    pa->y.min = tlo - 0.08 * (thi - tlo);
    pa->y.max = thi + 0.08 * (thi - tlo);
    /* the operating points on top, one series per mode */
    for (int m = 0; m < AH_MODE_COUNT; m++)
        if (used[m] && m != AH_MODE_OFF &&
            !add_points(fb, run, m, wmax, tlo, thi, env_label[m], scratch))
            break;
    free(scratch);
    ah_status rc = pa->n_series ? fb_write(fb, dir, stem, err, errsz)
                                : ah_errf(AH_ERR_RANGE, err, errsz,
                                          "%s: no operating point to draw.", run->name);
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- the engine's brake-efficiency map ------------------------------------------------------ */

int ah_report_efficiency_map(const ah_report_run *run, ah_report_effmap *map)
{
    memset(map, 0, sizeof *map);
    ah_engine e = run->engine;
    char msg[256];
    if (ah_engine_init(&e, msg, sizeof msg)) return 0;
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    /* conventional mode does not use the tank; the reservoir is the intake's */
    ah_reservoir tank = {e.intake_pressure, run->tank_temperature > 0.0 ? run->tank_temperature
                                                                         : 300.0};
    double w0 = e.idle_speed, w1 = speed_range(run, &e);
    if (!(w1 > w0)) w1 = e.max_speed;
    map->nx = AH_REPORT_MAP_NX;
    map->ny = AH_REPORT_MAP_NY;
    for (int a = 0; a < map->nx; a++) {
        double w = w0 + (w1 - w0) * a / (map->nx - 1.0);
        ah_envelope env;
        if (ah_load_envelope(&lm, AH_MODE_CONVENTIONAL, w, tank, &env, msg, sizeof msg) ||
            !(env.torque_max > 0.0))
            return 0;
        map->speed[a] = w;
        map->torque_max[a] = env.torque_max;
        for (int b = 0; b < map->ny; b++) {
            /* torques from 0 to the full load at this speed (a grid that follows the
             * envelope), closer together at low torque, where the efficiency bends most
             * (it rises from 0 as T / (T + friction and pumping)) */
            double u = b / (map->ny - 1.0), t = env.torque_max * u * u;
            ah_operating_point op;
            if (ah_load_solve(&lm, AH_MODE_CONVENTIONAL, w, tank, t, &op, msg, sizeof msg))
                return 0;
            map->torque[a][b] = op.torque;
            /* brake work per cycle over the fuel's heat per cycle */
            double fuel_heat = op.fuel * e.lhv;
            map->efficiency[a][b] =
                fuel_heat > 0.0 ? op.torque * 2.0 * AH_PI * op.revolutions / fuel_heat : 0.0;
        }
    }
    return 1;
}

size_t ah_report_map_contours(const ah_report_effmap *map, double level, double *x, double *y,
                              size_t max)
{
    size_t n = 0;
    for (int a = 0; a + 1 < map->nx; a++)
        for (int b = 0; b + 1 < map->ny; b++) {
            /* the corners counter-clockwise and the four edges between them */
            const int ca[4] = {a, a + 1, a + 1, a}, cb[4] = {b, b, b + 1, b + 1};
            double px[4], py[4];
            int k = 0;
            for (int q = 0; q < 4; q++) {
                int i = q, j = (q + 1) % 4;
                double vi = map->efficiency[ca[i]][cb[i]], vj = map->efficiency[ca[j]][cb[j]];
                if ((vi < level) == (vj < level)) continue;
                double f = (level - vi) / (vj - vi);
                px[k] = map->speed[ca[i]] + f * (map->speed[ca[j]] - map->speed[ca[i]]);
                py[k] = map->torque[ca[i]][cb[i]] +
                        f * (map->torque[ca[j]][cb[j]] - map->torque[ca[i]][cb[i]]);
                k++;
            }
            /* two crossings: one segment; four (a saddle): two, in edge order */
            for (int q = 0; q + 1 < k && n < max; q += 2) {
                x[2 * n] = px[q];
                y[2 * n] = py[q];
                x[2 * n + 1] = px[q + 1];
                y[2 * n + 1] = py[q + 1];
                n++;
            }
        }
    return n;
}

/* The fired modes whose operating points the map shows (a positive brake torque). */
static int fired_mode(ah_mode m)
{
    return m == AH_MODE_CONVENTIONAL || m == AH_MODE_SUPERCHARGE || m == AH_MODE_UNDERCHARGE ||
           m == AH_MODE_IDLE || m == AH_MODE_CUTOFF;
}

#define MAP_SEGMENTS (2 * AH_REPORT_MAP_NX * AH_REPORT_MAP_NY)

static ah_status figure_efficiency_map(const char *dir, const char *stem, const ah_report_run *run,
                                       char *err, size_t errsz)
{
    ah_report_effmap *map = malloc(sizeof *map);
    figbuf *fb = calloc(1, sizeof *fb);
    cell *scratch = malloc((run->n_rows ? run->n_rows : 1) * sizeof *scratch);
    ah_status rc = AH_OK;
    if (!map || !fb || !scratch) {
        rc = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
        goto done;
    }
    if (!ah_report_efficiency_map(run, map)) {
        rc = ah_errf(AH_ERR_RANGE, err, errsz,
                     "%s: the engine has no conventional envelope to map (%s).", run->name, stem);
        goto done;
    }
    fb_init(fb);
    char nm[AH_NAME_LABEL];
    snprintf(fb->title, sizeof fb->title,
             "Brake efficiency in conventional mode (ideal cycle), fired points of %s",
             ah_utf8_shorten(nm, sizeof nm, run->name, 40));
    ah_utf8_trim_partial(fb->title);
    ah_panel *pa = speed_torque_panel(fb);
    double emax = 0.0, tmax = 0.0;
    for (int a = 0; a < map->nx; a++) {
        if (map->torque_max[a] > tmax) tmax = map->torque_max[a];
        for (int b = 0; b < map->ny; b++)
            if (map->efficiency[a][b] > emax) emax = map->efficiency[a][b];
    }
    double tlo = 0.0;
    for (size_t i = 0; i < run->n_rows; i++)
        if (fired_mode(run->rows[i].mode) && run->rows[i].fuel_rate > 0.0 &&
            run->rows[i].engine_torque < tlo)
            tlo = run->rows[i].engine_torque;
    pa->y.min = tlo - 0.04 * (tmax - tlo);
    pa->y.max = tmax + 0.04 * (tmax - tlo);
    pa->x.min = 0.95 * map->speed[0] / AH_RPM; /* room for the idle points at the idle speed */
    pa->x.max = map->speed[map->nx - 1] / AH_RPM;
    /* the contours every 5 %, darker as the efficiency rises */
    int nlev = (int)floor(emax / 0.05 + 1e-9);
    for (int l = 1; l <= nlev && l <= 12; l++) {
        double *x = fb_alloc(fb, 2 * MAP_SEGMENTS * sizeof *x),
               *y = fb_alloc(fb, 2 * MAP_SEGMENTS * sizeof *y);
        if (!x || !y) break;
        size_t n = ah_report_map_contours(map, 0.05 * l, x, y, MAP_SEGMENTS);
        if (n == 0) continue;
        ah_series *s = fb_series(fb, 0);
        if (!s) break;
        /* darker and wider as the level rises, so that the legend tells them apart; solid:
         * a dashed contour is drawn dash by dash and took the SVG from 260 to 350 kB */
        double f = nlev > 1 ? (l - 1.0) / (nlev - 1.0) : 1.0;
        unsigned char g = (unsigned char)(0xB8 - (0xB8 - 0x18) * f);
        *s = (ah_series){.kind = AH_SERIES_SEGMENTS,
                         .n = n,
                         .x = x,
                         .y = y,
                         .style = {.colour = {g, g, g}, .width = 1.0 + 1.5 * f},
                         .label = fb_text(fb, "brake efficiency %d %%", 5 * l)};
    }
    /* the full-load torque of conventional mode */
    ah_series *s = fb_series(fb, 0);
    if (s)
        *s = (ah_series){.kind = AH_SERIES_LINE,
                         .n = (size_t)map->nx,
                         .x = map->speed,
                         .y = map->torque_max,
                         .style = {.colour = {0x90, 0x10, 0x10}, .width = 2.5},
                         .label = "full load, conventional"};
    /* the run's fired operating points on top, one series per mode */
    double wmax = map->speed[map->nx - 1];
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        if (!fired_mode((ah_mode)m)) continue;
        double *x = fb_alloc(fb, run->n_rows * sizeof *x),
               *y = fb_alloc(fb, run->n_rows * sizeof *y);
        if (!x || !y) break;
        size_t k = thin_points(run, (ah_mode)m, 1, wmax, pa->y.min, pa->y.max, x, y, scratch);
        if (k == 0) continue;
        if (!(s = fb_series(fb, 0))) break;
        ah_style st = ah_plot_mode_style((ah_mode)m);
        if (ah_plot_luma(st.colour) > 0.75 && st.marker == AH_MARKER_OPEN_SQUARE)
            st.marker = AH_MARKER_SQUARE; /* idle's light open square: filled to be seen */
        *s = (ah_series){.kind = AH_SERIES_POINTS,
                         .n = k,
                         .x = x,
                         .y = y,
                         .style = st,
                         .label = ah_mode_name((ah_mode)m)};
    }
    rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
done:
    free(scratch);
    free(fb);
    free(map);
    return rc;
}

/* ---- the tank's temperature and exergy ------------------------------------------------------ */

double ah_report_tank_exergy(const ah_report_run *run, const ah_sim_row *r)
{
    /* the closed-system exergy of the tank contents, as tank.c's ah_tank_exergy, from the
     * row's state: X = m [(u - u0) + p0 (v - v0) - T0 (s - s0)], v = r T / p (ideal gas) */
    const ah_gas *g = &run->engine.gas;
    double p0 = run->ambient_pressure > 0.0 ? run->ambient_pressure : run->engine.intake_pressure;
    double T0 = run->tank_ambient_temperature;
    double p = r->tank_pressure, T = r->tank_temperature;
    double du = g->cv * (T - T0);
    double dv = g->r * (T / p - T0 / p0);
    double ds = g->cp * log(T / T0) - g->r * log(p / p0);
    return r->tank_mass * (du + p0 * dv - T0 * ds);
}

static ah_status figure_tank_state(const char *dir, const char *stem, const ah_report_run *runs,
                                   const columns *c, size_t n, char *err, size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    fb_init(fb);
    fb->f.title = "Air tank temperature and exergy";
    fb->f.n_panels = 2;
    fb->f.share_x = 1;
    fb->f.height = 700;
    fb->pa[0].x = fb->pa[1].x = time_axis(c, n);
    fb->pa[0].y = (ah_axis){.quantity = "tank temperature", .unit = "K"};
    fb->pa[1].y = (ah_axis){.quantity = "tank exergy", .unit = "kJ", .scale = 1e-3};
    fb->pa[0].legend = fb->pa[1].legend = AH_LEGEND_OUTSIDE_RIGHT;
    size_t drawn = 0;
    for (size_t k = 0; k < n; k++) {
        if (!runs[k].sum->has_tank) continue;
        double *T = fb_alloc(fb, c[k].n * sizeof *T), *X = fb_alloc(fb, c[k].n * sizeof *X);
        if (!T || !X) break;
        for (size_t i = 0; i < c[k].n; i++) {
            T[i] = runs[k].rows[i].tank_temperature;
            X[i] = ah_report_tank_exergy(&runs[k], &runs[k].rows[i]);
        }
        ah_style st = run_style(drawn++);
        ah_series *s = fb_series(fb, 0);
        if (s)
            *s = (ah_series){.kind = AH_SERIES_LINE,
                             .label = run_label(fb, runs, n, k, "temperature"),
                             .n = c[k].n,
                             .x = c[k].t,
                             .y = T,
                             .style = st};
        if ((s = fb_series(fb, 1)))
            *s = (ah_series){.kind = AH_SERIES_LINE,
                             .label = run_label(fb, runs, n, k, "exergy"),
                             .n = c[k].n,
                             .x = c[k].t,
                             .y = X,
                             .style = st};
    }
    ah_status rc = fb_write(fb, dir, stem, err, errsz);
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- the energy audit ------------------------------------------------------------------------ */

/* The sinks of the run's energy balance (sim.c's stage_summary: fuel = the sum of these, to
 * the residual), in the order they are stacked: the engine's losses, the tank, the driveline,
 * the brakes, the road.  A negative term (the tank or the car giving energy back, a descent)
 * is stacked below zero. */
static const struct {
    const char *name;
    size_t off;
    ah_style style;
} energy_kinds[AH_REPORT_ENERGY_KINDS] = {
    {"combustion loss", offsetof(ah_sim_summary, combustion_loss),
     {{0x6E, 0x6E, 0x6E}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0}},
    {"exhaust", offsetof(ah_sim_summary, exhaust_energy),
     {{0x8C, 0x2D, 0x04}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_UP, 0}},
    {"engine friction", offsetof(ah_sim_summary, friction_work),
     {{0xF4, 0xA5, 0x82}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0}},
    {"tank internal energy", offsetof(ah_sim_summary, tank_energy_change),
     {{0x1F, 0x77, 0xB4}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_DOWN, 0}},
    {"tank wall heat", offsetof(ah_sim_summary, tank_wall_heat),
     {{0xA6, 0xC8, 0xEC}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0}},
    {"clutch slip", offsetof(ah_sim_summary, clutch_slip_energy),
     {{0xD6, 0x27, 0x28}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_UP30, 0}},
    {"driveline", offsetof(ah_sim_summary, driveline_loss),
     {{0xCF, 0xB8, 0xE0}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0}},
    {"friction brakes", offsetof(ah_sim_summary, brake_energy),
     {{0x1A, 0x1A, 0x1A}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0}},
    {"rolling resistance", offsetof(ah_sim_summary, rolling_energy),
     {{0x1B, 0x9E, 0x77}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_VERTICAL, 0}},
    {"aerodynamic drag", offsetof(ah_sim_summary, aero_energy),
     {{0xA8, 0xDC, 0x90}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0}},
    {"grade", offsetof(ah_sim_summary, grade_energy),
     {{0x8C, 0x56, 0x4B}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_HORIZONTAL, 0}},
    {"kinetic energy change", offsetof(ah_sim_summary, kinetic_energy_change),
     {{0xDD, 0xDD, 0x77}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_GRID, 0}},
};

const char *ah_report_energy_kind_name(size_t k)
{
    return k < AH_REPORT_ENERGY_KINDS ? energy_kinds[k].name : NULL;
}

void ah_report_energy_terms(const ah_sim_summary *s, double out[AH_REPORT_ENERGY_KINDS])
{
    for (size_t k = 0; k < AH_REPORT_ENERGY_KINDS; k++)
        out[k] = *(const double *)(const void *)((const char *)s + energy_kinds[k].off);
}

static ah_status figure_energy(const char *dir, const char *stem, const ah_report_run *runs,
                               size_t n, char *err, size_t errsz)
{
    figbuf *fb = calloc(1, sizeof *fb);
    if (!fb) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    fb_init(fb);
    fb->f.title = "Energy audit: where the fuel's energy went";
    fb->f.n_panels = 1;
    fb->f.height = 640;
    ah_panel *pa = &fb->pa[0];
    /* one bar pair per run at x = k: the fuel energy (left, hatched outline) and its sinks
     * stacked (right); the runs are named by ticks under them */
    double *ticks = fb_alloc(fb, n * sizeof *ticks);
    const char **names = fb_alloc(fb, n * sizeof *names);
    size_t nr = n * (AH_REPORT_ENERGY_KINDS + 1);
    double *x0 = fb_alloc(fb, nr * sizeof *x0), *x1 = fb_alloc(fb, nr * sizeof *x1),
           *y0 = fb_alloc(fb, nr * sizeof *y0), *y1 = fb_alloc(fb, nr * sizeof *y1);
    int *cat = fb_alloc(fb, nr * sizeof *cat);
    ah_band_category *cats = fb_alloc(fb, (AH_REPORT_ENERGY_KINDS + 1) * sizeof *cats);
    ah_status rc = AH_OK;
    if (ticks && names && x0 && x1 && y0 && y1 && cat && cats) {
        cats[0] = (ah_band_category){"fuel energy",
                                     {{0x9E, 0x7A, 0x3C}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE,
                                      AH_HATCH_NONE, 0}};
        for (size_t j = 0; j < AH_REPORT_ENERGY_KINDS; j++)
            cats[j + 1] = (ah_band_category){energy_kinds[j].name, energy_kinds[j].style};
        size_t m = 0;
        for (size_t k = 0; k < n && k < AH_PLOT_MAX_TICKS; k++) {
            ticks[k] = (double)k;
            char nm[AH_NAME_LABEL];
            names[k] = n == 1 ? runs[k].name
                              : fb_text(fb, "%s", ah_utf8_shorten(nm, sizeof nm, runs[k].name, 30));
            x0[m] = k - 0.38;
            x1[m] = k - 0.02;
            y0[m] = 0.0;
            y1[m] = runs[k].sum->fuel_energy;
            cat[m++] = 0;
            double terms[AH_REPORT_ENERGY_KINDS], up = 0.0, down = 0.0;
            ah_report_energy_terms(runs[k].sum, terms);
            for (size_t j = 0; j < AH_REPORT_ENERGY_KINDS; j++) {
                x0[m] = k + 0.02;
                x1[m] = k + 0.38;
                if (terms[j] >= 0.0) {
                    y0[m] = up;
                    y1[m] = up += terms[j];
                } else {
                    y1[m] = down;
                    y0[m] = down += terms[j];
                }
                cat[m++] = (int)j + 1;
            }
        }
        pa->x = (ah_axis){.quantity = "fuel energy (left) and its sinks (right), by run",
                          .min = -0.6,
                          .max = (double)(n < AH_PLOT_MAX_TICKS ? n : AH_PLOT_MAX_TICKS) - 0.4,
                          .no_numbers = 1,
                          .ticks = ticks,
                          .tick_labels = names,
                          .n_ticks = n < AH_PLOT_MAX_TICKS ? n : AH_PLOT_MAX_TICKS};
        pa->y = (ah_axis){.quantity = "energy", .unit = "MJ", .scale = 1e-6};
        pa->legend = AH_LEGEND_OUTSIDE_RIGHT;
        rects_series(fb, m, x0, x1, y0, y1, cat, cats, AH_REPORT_ENERGY_KINDS + 1);
        rc = fb_write(fb, dir, stem, err, errsz);
    } else {
        rc = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    }
    fb_free(fb);
    free(fb);
    return rc;
}

/* ---- the operating-point histogram ------------------------------------------------------------ */

static double step_time(const ah_report_run *run, size_t i)
{
    /* each row ends its step; the first one's step is as long as the next, unless it is the
     * initial state (step 0, sim.h), an instant */
    if (i > 0) return run->rows[i].t - run->rows[i - 1].t;
    if (run->rows[0].step == 0) return 0.0;
    return run->n_rows > 1 ? run->rows[1].t - run->rows[0].t : 0.0;
}

int ah_report_histogram(const ah_report_run *run, ah_report_hist *h)
{
    memset(h, 0, sizeof *h);
    double wlo = INFINITY, whi = -INFINITY, tlo = INFINITY, thi = -INFINITY;
    for (size_t i = 0; i < run->n_rows; i++) {
        const ah_sim_row *r = &run->rows[i];
        if (r->mode == AH_MODE_OFF || !isfinite(r->engine_speed) || !isfinite(r->engine_torque))
            continue;
        if (r->engine_speed < wlo) wlo = r->engine_speed;
        if (r->engine_speed > whi) whi = r->engine_speed;
        if (r->engine_torque < tlo) tlo = r->engine_torque;
        if (r->engine_torque > thi) thi = r->engine_torque;
    }
    for (size_t i = 0; i < run->n_rows; i++) h->total_time += step_time(run, i);
    if (!(wlo <= whi)) {
        h->off_time = h->total_time;
        return 0;
    }
    /* bins of round widths: 250 rpm and a 1-2-5 torque step giving at most AH_REPORT_HIST_NY */
    double dw = 250.0 * AH_RPM;
    h->x0 = floor(wlo / dw) * dw;
    h->nx = (int)ceil((whi - h->x0) / dw + 1e-9);
    if (h->nx < 1) h->nx = 1;
    if (h->nx > AH_REPORT_HIST_NX) {
        dw = (whi - h->x0) / AH_REPORT_HIST_NX * (1.0 + 1e-9);
        h->nx = AH_REPORT_HIST_NX;
    }
    h->dx = dw;
    double span = thi - tlo, dt = 1.0;
    static const double steps[] = {1, 2, 5};
    for (int e = -1; e < 6; e++) {
        int done = 0;
        for (int q = 0; q < 3 && !done; q++) {
            dt = steps[q] * pow(10.0, e);
            done = span / dt < AH_REPORT_HIST_NY - 1;
        }
        if (done) break;
    }
    h->dy = dt;
    h->y0 = floor(tlo / dt) * dt;
    h->ny = (int)floor((thi - h->y0) / dt) + 1;
    if (h->ny > AH_REPORT_HIST_NY) h->ny = AH_REPORT_HIST_NY;
    for (size_t i = 0; i < run->n_rows; i++) {
        const ah_sim_row *r = &run->rows[i];
        double w = step_time(run, i);
        if (r->mode == AH_MODE_OFF || !isfinite(r->engine_speed) || !isfinite(r->engine_torque)) {
            h->off_time += w;
            continue;
        }
        int a = (int)floor((r->engine_speed - h->x0) / h->dx);
        int b = (int)floor((r->engine_torque - h->y0) / h->dy);
        if (a >= h->nx) a = h->nx - 1;
        if (b >= h->ny) b = h->ny - 1;
        if (a < 0) a = 0;
        if (b < 0) b = 0;
        h->time[a][b] += w;
    }
    return 1;
}

#define HIST_LEVELS 6

static ah_status figure_histogram(const char *dir, const char *stem, const ah_report_run *run,
                                  char *err, size_t errsz)
{
    ah_report_hist *h = malloc(sizeof *h);
    figbuf *fb = calloc(1, sizeof *fb);
    if (!h || !fb) {
        free(h);
        free(fb);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    }
    ah_status rc = AH_OK;
    if (!ah_report_histogram(run, h)) {
        rc = ah_errf(AH_ERR_RANGE, err, errsz, "%s: the engine never ran, no histogram.",
                     run->name);
        free(h);
        free(fb);
        return rc;
    }
    fb_init(fb);
    double tmax = 0.0;
    for (int a = 0; a < h->nx; a++)
        for (int b = 0; b < h->ny; b++)
            if (h->time[a][b] > tmax) tmax = h->time[a][b];
    char nm[AH_NAME_LABEL];
    snprintf(fb->title, sizeof fb->title,
             "Time at each engine speed and torque, %s (engine off %.0f s not shown)",
             ah_utf8_shorten(nm, sizeof nm, run->name, 40), h->off_time);
    ah_utf8_trim_partial(fb->title);
    (void)speed_torque_panel(fb);
    size_t nc = (size_t)h->nx * (size_t)h->ny;
    double *x0 = fb_alloc(fb, nc * sizeof *x0), *x1 = fb_alloc(fb, nc * sizeof *x1),
           *y0 = fb_alloc(fb, nc * sizeof *y0), *y1 = fb_alloc(fb, nc * sizeof *y1);
    int *cat = fb_alloc(fb, nc * sizeof *cat);
    ah_band_category *cats = fb_alloc(fb, HIST_LEVELS * sizeof *cats);
    if (x0 && x1 && y0 && y1 && cat && cats) {
        /* levels by halving from the fullest cell: a greyscale ramp, darker is longer */
        static const ah_rgb grey[HIST_LEVELS] = {{0xE4, 0xE4, 0xE4}, {0xC2, 0xC2, 0xC2},
                                                 {0x9C, 0x9C, 0x9C}, {0x74, 0x74, 0x74},
                                                 {0x4A, 0x4A, 0x4A}, {0x1E, 0x1E, 0x1E}};
        for (int l = 0; l < HIST_LEVELS; l++) {
            double hi = tmax / pow(2.0, HIST_LEVELS - 1 - l), lo = l ? hi / 2.0 : 0.0;
            cats[l].name = fb_text(fb, l ? "%.3g-%.3g s" : "up to %.3g s", l ? lo : hi, hi);
            cats[l].style = (ah_style){grey[l], AH_DASH_SOLID, 0.0, AH_MARKER_NONE,
                                       AH_HATCH_NONE, 0};
        }
        size_t m = 0;
        for (int a = 0; a < h->nx; a++)
            for (int b = 0; b < h->ny; b++) {
                double v = h->time[a][b];
                if (!(v > 0.0)) continue;
                int l = HIST_LEVELS - 1;
                while (l > 0 && v <= tmax / pow(2.0, HIST_LEVELS - l)) l--;
                x0[m] = h->x0 + a * h->dx;
                x1[m] = x0[m] + h->dx;
                y0[m] = h->y0 + b * h->dy;
                y1[m] = y0[m] + h->dy;
                cat[m++] = l;
            }
        rects_series(fb, m, x0, x1, y0, y1, cat, cats, HIST_LEVELS);
        rc = fb_write(fb, dir, stem, err, errsz);
    } else {
        rc = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", stem);
    }
    fb_free(fb);
    free(fb);
    free(h);
    return rc;
}

/* ---- the mode strip over a time window -------------------------------------------------------- */

int ah_report_window(const ah_report_run *run, size_t *first, size_t *count)
{
    *first = 0;
    *count = 0;
    if (!(run->window_t1 > run->window_t0)) return 0;
    size_t i = 0;
    while (i < run->n_rows && run->rows[i].t < run->window_t0) i++;
    size_t j = i;
    while (j < run->n_rows && run->rows[j].t <= run->window_t1) j++;
    *first = i;
    *count = j - i;
    return 1;
}

static ah_status figure_modes_window(const char *dir, const char *stem, const ah_report_run *runs,
                                     const columns *c, size_t n, char *err, size_t errsz)
{
    /* the rows with t0 <= t <= t1 of every run, as columns of their own */
    columns w[AH_REPORT_MAX_RUNS];
    memset(w, 0, sizeof w);
    ah_status rc = AH_OK;
    for (size_t k = 0; k < n && !rc; k++) {
        size_t first, count;
        ah_report_window(&runs[k], &first, &count);
        if (count < 2) {
            rc = ah_errf(AH_ERR_RANGE, err, errsz,
                         "%s: the window %g..%g s holds %zu rows; it needs at least 2.",
                         runs[k].name, runs[k].window_t0, runs[k].window_t1, count);
            break;
        }
        w[k].n = count;
        w[k].t = c[k].t + first;
        w[k].edges = c[k].edges + first;
        w[k].v = c[k].v + first;
        w[k].target = c[k].target + first;
        w[k].fuel = c[k].fuel + first;
        w[k].ptank = c[k].ptank + first;
        w[k].mode = c[k].mode + first;
        w[k].slip = c[k].slip + first;
        w[k].brake = c[k].brake + first;
    }
    if (!rc) rc = figure_modes_in(dir, stem, runs, w, n, runs[0].window_t0, runs[0].window_t1,
                                  err, errsz);
    return rc; /* w points into c: nothing to free */
}

/* ---- P-V diagrams --------------------------------------------------------------------------- */

static int near(double a, double b, double tol)
{
    double s = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
    return fabs(a - b) <= tol * s;
}

static int same_state(const ah_point *a, const ah_point *b, double tol)
{
    return near(a->p, b->p, tol) && near(a->V, b->V, tol);
}

/* Log axes cannot show the empty cylinder of the four-stroke gas exchange. */
static int drawable(const ah_point *p, int log_axes)
{
    return !log_axes || (p->V > 0.0 && p->p > 0.0);
}

static ah_style pv_style(const ah_report_pv_curve *cv, size_t k, int have_reference)
{
    /* one colour per mode; the settings of a mode differ by dash, solid first, or dashed
     * beside a reference as in the paper's Figures 2, 5 and 6 */
    static const ah_dash dashes[] = {AH_DASH_SOLID,  AH_DASH_LONG,        AH_DASH_SHORT,
                                     AH_DASH_DOT,    AH_DASH_LONG_TIGHT,  AH_DASH_DOT_WIDE,
                                     AH_DASH_TRIPLE, AH_DASH_TRIPLE_TIGHT};
    ah_style s = ah_plot_mode_style(cv->reference ? AH_MODE_CONVENTIONAL : cv->cy->mode);
    s.marker = AH_MARKER_NONE;
    s.width = 2.0;
    size_t d = cv->reference ? 0 : k + (have_reference ? 1 : 0);
    s.dash = dashes[d % (sizeof dashes / sizeof dashes[0])];
    return s;
}

/* The process path of cycle cy into x, y (at most n_points * AH_REPORT_PV_SAMPLES + 1
 * points): from each state point to the next, the last back to the first, isentropes as
 * curves; points a log axis cannot show left out.  Returns the count. */
static size_t process_path(const ah_cycle *cy, int log_axes, double *x, double *y)
{
    const ah_point *pt = cy->points;
    const int npt = cy->n_points;
    size_t m = 0;
    if (drawable(&pt[0], log_axes)) {
        x[m] = pt[0].V;
        y[m++] = pt[0].p;
    }
    for (int i = 0; i < npt; i++) {
        const ah_point *a = &pt[i], *z = &pt[(i + 1) % npt];
        if (cy->procs[i].kind == AH_PROC_ISENTROPE && a->V > 0.0 && z->V > 0.0 && a->p > 0.0 &&
            z->p > 0.0 && a->V != z->V) {
            /* p V^g = const through both ends: the exponent is read off the ends, which
             * is gamma for every isentrope the cycles produce */
            double g = log(z->p / a->p) / log(a->V / z->V);
            for (int j = 1; j < AH_REPORT_PV_SAMPLES; j++) {
                double V = a->V * pow(z->V / a->V, j / (AH_REPORT_PV_SAMPLES - 1.0));
                x[m] = V;
                y[m++] = a->p * pow(a->V / V, g);
            }
            x[m - 1] = z->V; /* the end exactly */
            y[m - 1] = z->p;
        } else if (drawable(z, log_axes)) {
            x[m] = z->V;
            y[m++] = z->p;
        }
    }
    return m;
}

/* The numbered state points of curve k into px, py and their labels into pv->text from t0:
 * coinciding points share one label ("4=5"), and a point already labelled by an earlier
 * cycle is not labelled again; the names of points a log axis cannot show are added to
 * dropped (dsz bytes).  Returns the count. */
static size_t state_points(ah_report_pv *pv, const ah_report_pv_curve *curves, size_t k,
                           int log_axes, double *px, double *py, size_t t0, char *dropped,
                           size_t dsz)
{
    const ah_point *pt = curves[k].cy->points;
    const int npt = curves[k].cy->n_points;
    size_t q = 0;
    for (int i = 0; i < npt; i++) {
        if (!drawable(&pt[i], log_axes)) {
            if (!strstr(dropped, pt[i].label) && strlen(dropped) + 8 < dsz) {
                if (*dropped) strcat(dropped, ", ");
                strcat(dropped, pt[i].label);
            }
            continue;
        }
        int first = 1;
        for (int j = 0; j < i && first; j++)
            first = !same_state(&pt[j], &pt[i], 1e-9);
        int shown = 0;
        for (size_t kk = 0; kk < k && !shown; kk++)
            for (int j = 0; j < curves[kk].cy->n_points && !shown; j++)
                shown = same_state(&curves[kk].cy->points[j], &pt[i], 1e-6);
        char *lab = pv->labels[t0 + q];
        if (first && !shown) {
            snprintf(lab, sizeof pv->labels[0], "%s", pt[i].label);
            for (int j = i + 1; j < npt; j++)
                if (same_state(&pt[j], &pt[i], 1e-9) &&
                    strlen(lab) + strlen(pt[j].label) + 2 <= sizeof pv->labels[0]) {
                    strcat(lab, "=");
                    strcat(lab, pt[j].label);
                }
            pv->text[t0 + q] = lab;
        }
        px[q] = pt[i].V;
        py[q] = pt[i].p;
        q++;
    }
    return q;
}

ah_status ah_report_pv_build(ah_report_pv *pv, const ah_report_pv_curve *curves, size_t n,
                             int log_axes, const char *title, char *err, size_t errsz)
{
    memset(pv, 0, sizeof *pv);
    if (n < 1 || n > AH_REPORT_PV_MAX_CURVES)
        return ah_errf(AH_ERR_RANGE, err, errsz, "a P-V diagram takes 1 to %d cycles, not %zu.",
                       AH_REPORT_PV_MAX_CURVES, n);
    size_t nd = 0, np = 0;
    int have_reference = 0;
    for (size_t k = 0; k < n; k++) {
        const ah_cycle *cy = curves[k].cy;
        if (!cy || cy->n_points < 2 || cy->n_points > AH_CYCLE_MAX_POINTS)
            return ah_errf(AH_ERR_RANGE, err, errsz, "P-V cycle %zu has no state points.", k);
        nd += 2 * ((size_t)cy->n_points * AH_REPORT_PV_SAMPLES + 1) + 2 * (size_t)cy->n_points;
        np += (size_t)cy->n_points;
        have_reference |= curves[k].reference;
    }
    pv->buf = malloc(nd * sizeof *pv->buf);
    pv->text = calloc(np, sizeof *pv->text);
    pv->labels = calloc(np, sizeof *pv->labels);
    if (!pv->buf || !pv->text || !pv->labels) {
        ah_report_pv_free(pv);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing a P-V diagram.");
    }
    char dropped[64] = "";
    double *b = pv->buf;
    size_t t0 = 0, k_non_ref = 0;
    for (size_t k = 0; k < n; k++) {
        const ah_cycle *cy = curves[k].cy;
        const int npt = cy->n_points;
        size_t cap = (size_t)npt * AH_REPORT_PV_SAMPLES + 1;
        double *x = b, *y = b + cap;
        b += 2 * cap;
        size_t m = process_path(cy, log_axes, x, y);
        ah_series *ln = &pv->series[2 * k], *ps = &pv->series[2 * k + 1];
        ah_style st = pv_style(&curves[k], curves[k].reference ? 0 : k_non_ref++, have_reference);
        char nm[AH_NAME_LABEL];
        snprintf(pv->legend[k], sizeof pv->legend[k], "%s: W = %.1f J",
                 ah_utf8_shorten(nm, sizeof nm,
                                 curves[k].legend  ? curves[k].legend
                                 : curves[k].label ? curves[k].label
                                                   : ah_mode_name(cy->mode),
                                 150),
                 cy->work);
        ah_utf8_trim_partial(pv->legend[k]);
        *ln = (ah_series){
            .kind = AH_SERIES_LINE, .label = pv->legend[k], .style = st, .n = m, .x = x, .y = y};

        /* the numbered state points */
        double *px = b, *py = b + npt;
        b += 2 * (size_t)npt;
        size_t q = state_points(pv, curves, k, log_axes, px, py, t0, dropped, sizeof dropped);
        ah_style pst = st;
        pst.marker = AH_MARKER_DISC;
        *ps = (ah_series){.kind = AH_SERIES_POINTS,
                          .style = pst,
                          .n = q,
                          .x = px,
                          .y = py,
                          .text = pv->text + t0};
        t0 += q;
    }
    if (log_axes && *dropped) {
        pv->dropped_zero = 1;
        char nm[AH_NAME_LABEL];
        snprintf(pv->title, sizeof pv->title, "%s; log-log, %s at V = 0 not drawn",
                 ah_utf8_shorten(nm, sizeof nm, title ? title : "P-V diagram", 100), dropped);
        ah_utf8_trim_partial(pv->title);
    } else {
        ah_utf8_shorten(pv->title, sizeof pv->title, title ? title : "P-V diagram", 180);
    }
    /* V_m, the clearance volume (the least positive volume of the cycles), as a labelled
     * tick: the paper's diagrams start there, and on a log axis the 1-2-5 numbers miss it */
    pv->vm = INFINITY;
    for (size_t k = 0; k < n; k++)
        for (int i = 0; i < curves[k].cy->n_points; i++)
            if (curves[k].cy->points[i].V > 0.0 && curves[k].cy->points[i].V < pv->vm)
                pv->vm = curves[k].cy->points[i].V;
    snprintf(pv->vm_label, sizeof pv->vm_label, "V_m %.0f", pv->vm * 1e6);
    pv->vm_text = pv->vm_label;
    pv->panel = (ah_panel){
        .x = {.quantity = "cylinder volume",
              .unit = "cm³",
              .scale = 1e6,
              .log = log_axes,
              .ticks = &pv->vm,
              .tick_labels = &pv->vm_text,
              .n_ticks = isfinite(pv->vm) ? 1 : 0},
        .y = {.quantity = "cylinder pressure", .unit = "MPa", .scale = 1e-6, .log = log_axes},
        .legend = AH_LEGEND_UPPER_RIGHT,
        .series = pv->series,
        .n_series = 2 * n};
    pv->fig = (ah_figure){
        .title = pv->title, .width = 1000, .height = 700, .panels = &pv->panel, .n_panels = 1};
    return AH_OK;
}

void ah_report_pv_free(ah_report_pv *pv)
{
    free(pv->buf);
    free(pv->text);
    free(pv->labels);
    pv->buf = NULL;
    pv->text = NULL;
    pv->labels = NULL;
}

/* ---- the report's figures, as report_run.c lists them ------------------------------------ */

ah_status ah_report_draw_figures(const char *dir, const ah_report_run *runs, size_t n_runs,
                                 const ah_report_fig *figs, size_t n_figs, char *err, size_t errsz)
{
    columns c[AH_REPORT_MAX_RUNS];
    memset(c, 0, sizeof c);
    ah_status rc = AH_OK;
    for (size_t k = 0; k < n_runs && !rc; k++)
        if (columns_make(&c[k], &runs[k]))
            rc = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing the figures.");
    for (size_t i = 0; i < n_figs && !rc; i++) {
        const ah_report_fig *f = &figs[i];
        switch (f->kind) {
        case AH_FIG_SPEED:
            rc = figure_speed(dir, f->stem, runs, c, n_runs, err, errsz);
            break;
        case AH_FIG_MODES:
            rc = figure_modes(dir, f->stem, runs, c, n_runs, err, errsz);
            break;
        case AH_FIG_TANK:
            rc = figure_tank(dir, f->stem, runs, c, n_runs, err, errsz);
            break;
        case AH_FIG_FUEL:
            rc = figure_fuel(dir, f->stem, runs, c, n_runs, err, errsz);
            break;
        case AH_FIG_POINTS:
            rc = figure_points(dir, f->stem, &runs[f->run], err, errsz);
            break;
        case AH_FIG_SIGNALS:
            rc = figure_signals(dir, f->stem, &runs[f->run], &c[f->run], err, errsz);
            break;
        case AH_FIG_HISTOGRAM:
            rc = figure_histogram(dir, f->stem, &runs[f->run], err, errsz);
            break;
        case AH_FIG_EFFICIENCY_MAP:
            rc = figure_efficiency_map(dir, f->stem, &runs[f->run], err, errsz);
            break;
        case AH_FIG_TANK_STATE:
            rc = figure_tank_state(dir, f->stem, runs, c, n_runs, err, errsz);
            break;
        case AH_FIG_ENERGY:
            rc = figure_energy(dir, f->stem, runs, n_runs, err, errsz);
            break;
        case AH_FIG_MODES_WINDOW:
            rc = figure_modes_window(dir, f->stem, runs, c, n_runs, err, errsz);
            break;
        case AH_FIG_KIND_COUNT:
            break;
        }
    }
    for (size_t k = 0; k < n_runs; k++)
        columns_free(&c[k]);
    return rc;
}

#else

ah_status ah_report_draw_figures(const char *dir, const ah_report_run *runs, size_t n_runs,
                                 const ah_report_fig *figs, size_t n_figs, char *err, size_t errsz)
{
    (void)dir, (void)runs, (void)n_runs, (void)figs, (void)n_figs;
    return ah_errf(AH_ERR_IO, err, errsz, "this airhybrid was built without PLplot.");
}

#endif /* AH_HAVE_PLOT */
