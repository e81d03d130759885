/* test_plot.c — the plotting module: one figure of each kind (stacked lines sharing x, a
 * mode band, labelled points on log-log axes, an envelope) written as SVG, PNG and PDF and
 * checked as files (PNG size from the IHDR chunk, SVG well-formed, PDF header); the data path
 * (what is handed to PLplot equals the data given, log10 on log axes); errors; and the
 * greyscale separation of the mode palette.
 *
 * Set AH_PLOT_KEEP=1 to keep the written files (their directory is printed). */
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "plot_dl.h" /* plgstrm only: the caller's stream must survive a write */

#include "ahtest.h"
#include "plot.h"

static char dir[64];
static char err[512];

/* ---- capture of the trace hook ---------------------------------------------------------- */

typedef struct {
    ah_draw d;      /* x, y, text point into the copies below */
    double *x, *y;
    char text[AH_PLOT_MAX_TEXT + 1];
} rec;

typedef struct {
    rec *r;
    size_t n, cap;
} capture;

static void cap_fn(void *ctx, const ah_draw *d)
{
    capture *c = ctx;
    if (c->n == c->cap) {
        c->cap = c->cap ? 2 * c->cap : 64;
        c->r = realloc(c->r, c->cap * sizeof *c->r);
        assert_non_null(c->r);
    }
    rec *r = &c->r[c->n++];
    r->d = *d;
    r->x = malloc(d->n * sizeof *r->x);
    r->y = malloc(d->n * sizeof *r->y);
    assert_true(r->x && r->y);
    memcpy(r->x, d->x, d->n * sizeof *r->x);
    memcpy(r->y, d->y, d->n * sizeof *r->y);
    snprintf(r->text, sizeof r->text, "%s", d->text ? d->text : "");
}

static void cap_free(capture *c)
{
    for (size_t i = 0; i < c->n; i++) {
        free(c->r[i].x);
        free(c->r[i].y);
    }
    free(c->r);
    memset(c, 0, sizeof *c);
}

/* The k-th record of a kind for (panel, series); NULL when there is none. */
static const rec *find(const capture *c, ah_draw_kind kind, size_t panel, size_t series, int k)
{
    for (size_t i = 0; i < c->n; i++)
        if (c->r[i].d.kind == kind && c->r[i].d.panel == panel && c->r[i].d.series == series &&
            k-- == 0)
            return &c->r[i];
    return NULL;
}

static size_t count(const capture *c, ah_draw_kind kind, size_t panel, size_t series)
{
    size_t n = 0;
    for (size_t i = 0; i < c->n; i++)
        n += c->r[i].d.kind == kind && c->r[i].d.panel == panel && c->r[i].d.series == series;
    return n;
}

/* ---- data: one figure of each kind --------------------------------------------------- */

#define NT 121
static double t[NT], v[NT], ptank[NT], fuel_c[NT], fuel_h[NT];

/* Figure 7/10/11-like traces: a speed ramp and plateau, a tank pressure, two fuel masses. */
static void make_traces(void)
{
    for (int i = 0; i < NT; i++) {
        t[i] = i;
        v[i] = i < 20 ? 0.0 : i < 40 ? 2.5 * (i - 20) : i < 80 ? 50.0 : 50.0 - 1.25 * (i - 80);
        if (v[i] < 0.0) v[i] = 0.0;
        ptank[i] = 12e5 + 3e5 * sin(i / 15.0);
        fuel_c[i] = 0.02 * i;
        fuel_h[i] = 0.016 * i + 0.1 * (i > 60);
    }
}

static ah_series speed_series(void)
{
    ah_series s = {.kind = AH_SERIES_LINE, .label = "vehicle speed", .n = NT, .x = t, .y = v};
    s.style.colour = (ah_rgb){0, 0, 0};
    return s;
}

/* Figure 10/11: two panels sharing the time axis. */
static ah_figure lines_figure(ah_series *top, ah_series *bottom, ah_panel *pa)
{
    top[0] = speed_series();
    top[1] = (ah_series){.kind = AH_SERIES_LINE, .label = "tank pressure / 10", .n = NT, .x = t,
                         .y = ptank};
    top[1].style = ah_plot_mode_style(AH_MODE_PUMP);
    top[1].style.marker = AH_MARKER_NONE;
    bottom[0] = (ah_series){.kind = AH_SERIES_LINE, .label = "conventional", .n = NT, .x = t,
                            .y = fuel_c};
    bottom[0].style = ah_plot_mode_style(AH_MODE_CONVENTIONAL);
    bottom[0].style.marker = AH_MARKER_NONE;
    bottom[1] = (ah_series){.kind = AH_SERIES_LINE, .label = "hybrid (#2)", .n = NT, .x = t,
                            .y = fuel_h};
    bottom[1].style = ah_plot_mode_style(AH_MODE_MOTOR);
    pa[0] = (ah_panel){.x = {.quantity = "time", .unit = "s"},
                       .y = {.quantity = "speed", .unit = "km/h"},
                       .legend = AH_LEGEND_UPPER_LEFT, .series = top, .n_series = 1};
    /* The pressure shares the speed panel only in the data-path test (scale 1e-6: MPa*10). */
    pa[1] = (ah_panel){.x = {.quantity = "time", .unit = "s"},
                       .y = {.quantity = "fuel mass consumed", .unit = "g"},
                       .legend = AH_LEGEND_UPPER_LEFT, .series = bottom, .n_series = 2};
    return (ah_figure){.title = "Fuel mass consumed (Figure 11 layout)", .panels = pa,
                       .n_panels = 2, .share_x = 1};
}

/* Figure 8/9: speed on top, the operating-mode band under it with an overlay row. */
#define NB 12
static double band_x[NB + 1] = {0, 20, 22, 40, 55, 80, 84, 90, 100, 104, 110, 118, 120};
static int band_mode[NB] = {AH_MODE_IDLE,        AH_MODE_MOTOR,   AH_MODE_CONVENTIONAL,
                            AH_MODE_UNDERCHARGE, AH_MODE_CUTOFF,  AH_MODE_PUMP,
                            AH_MODE_SUPERCHARGE, AH_MODE_CUTOFF,  AH_MODE_PUMP,
                            AH_MODE_CONVENTIONAL, AH_MODE_IDLE,   AH_MODE_OFF};
static double over_x[6] = {0, 20, 23, 99, 99.5, 120};
static int over_cat[5] = {-1, AH_OVERLAY_CLUTCH_SLIP, -1, AH_OVERLAY_FRICTION_BRAKE, -1};

static ah_figure band_figure(ah_series *top, ah_series *bands, ah_panel *pa)
{
    top[0] = speed_series();
    bands[0] = (ah_series){.kind = AH_SERIES_BAND, .n = NB, .x = band_x, .category = band_mode,
                           .categories = ah_plot_mode_categories(),
                           .n_categories = AH_MODE_COUNT, .row_lo = 0.0, .row_hi = 0.68};
    bands[1] = (ah_series){.kind = AH_SERIES_BAND, .n = 5, .x = over_x, .category = over_cat,
                           .categories = ah_plot_overlay_categories(),
                           .n_categories = AH_OVERLAY_COUNT, .row_lo = 0.74, .row_hi = 1.0,
                           .min_px = 3.0};
    pa[0] = (ah_panel){.x = {.quantity = "time", .unit = "s"},
                       .y = {.quantity = "speed", .unit = "km/h"},
                       .legend = AH_LEGEND_OUTSIDE_RIGHT, .series = top, .n_series = 1};
    pa[1] = (ah_panel){.x = {.quantity = "time", .unit = "s"}, .y = {.quantity = "mode"},
                       .legend = AH_LEGEND_OUTSIDE_RIGHT, .series = bands, .n_series = 2,
                       .height = 0.8};
    return (ah_figure){.title = "Hybrid engine operating modes (Figure 9 layout)", .panels = pa,
                       .n_panels = 2, .share_x = 1};
}

/* A P-V diagram: a pump-like cycle on log-log axes with numbered state points. */
#define NPV 6
static double pv_V[NPV] = {0.222e-3, 2.44e-3, 1.8e-3, 0.245e-3, 0.222e-3, 0.6e-3};
static double pv_p[NPV] = {1.0e5, 1.0e5, 1.0e5, 25e5, 25e5, 6.5e5};
static const char *pv_text[NPV] = {"1", "2", "2'", "3", "4", "10"};
#define NCURVE 40
static double cv_V[NCURVE], cv_p[NCURVE];

static ah_figure pv_figure(ah_series *s, ah_panel *pa)
{
    for (int i = 0; i < NCURVE; i++) { /* an isentrope through state 2 */
        cv_V[i] = 0.222e-3 * pow(2.44e-3 / 0.222e-3, i / (NCURVE - 1.0));
        cv_p[i] = 1.0e5 * pow(2.44e-3 / cv_V[i], 1.4);
    }
    s[0] = (ah_series){.kind = AH_SERIES_LINE, .label = "isentrope 2-3", .n = NCURVE, .x = cv_V,
                       .y = cv_p};
    s[0].style = ah_plot_mode_style(AH_MODE_PUMP);
    s[0].style.marker = AH_MARKER_NONE;
    s[1] = (ah_series){.kind = AH_SERIES_POINTS, .label = "state points", .n = NPV, .x = pv_V,
                       .y = pv_p, .text = pv_text};
    pa[0] = (ah_panel){.x = {.quantity = "cylinder volume", .unit = "cm³", .scale = 1e6, .log = 1},
                       .y = {.quantity = "pressure", .unit = "bar", .scale = 1e-5, .log = 1},
                       .legend = AH_LEGEND_UPPER_RIGHT, .series = s, .n_series = 2};
    return (ah_figure){.title = "Pneumatic pump P-V diagram (log-log)", .panels = pa,
                       .n_panels = 1};
}

/* Torque envelopes of two modes with operating points scattered over them. */
#define NE 30
#define NOP 25
static double ev_w[NE], ev_lo_m[NE], ev_hi_m[NE], ev_lo_c[NE], ev_hi_c[NE];
static double op_w[NOP], op_T[NOP];

static ah_figure envelope_figure(ah_series *s, ah_panel *pa)
{
    for (int i = 0; i < NE; i++) {
        ev_w[i] = 1000.0 + 4000.0 * i / (NE - 1.0);
        ev_hi_c[i] = 150.0 - 0.000002 * pow(ev_w[i] - 3000.0, 2);
        ev_lo_c[i] = -15.0 - 0.002 * ev_w[i];
        ev_hi_m[i] = 90.0 - 0.012 * ev_w[i];
        ev_lo_m[i] = 5.0;
    }
    for (int i = 0; i < NOP; i++) {
        op_w[i] = 1200.0 + 150.0 * i;
        op_T[i] = 20.0 + 40.0 * sin(i * 0.7) + 30.0;
    }
    s[0] = (ah_series){.kind = AH_SERIES_ENVELOPE, .label = "conventional", .n = NE, .x = ev_w,
                       .y = ev_lo_c, .y_upper = ev_hi_c};
    s[0].style = ah_plot_mode_style(AH_MODE_CONVENTIONAL);
    s[1] = (ah_series){.kind = AH_SERIES_ENVELOPE, .label = "motor", .n = NE, .x = ev_w,
                       .y = ev_lo_m, .y_upper = ev_hi_m};
    s[1].style = ah_plot_mode_style(AH_MODE_MOTOR);
    s[2] = (ah_series){.kind = AH_SERIES_POINTS, .label = "operating points", .n = NOP, .x = op_w,
                       .y = op_T};
    s[2].style.marker = AH_MARKER_CROSS;
    pa[0] = (ah_panel){.x = {.quantity = "engine speed", .unit = "rpm"},
                       .y = {.quantity = "brake torque", .unit = "N m"},
                       .legend = AH_LEGEND_UPPER_RIGHT, .series = s, .n_series = 3};
    return (ah_figure){.title = "Torque envelopes", .panels = pa, .n_panels = 1};
}

/* ---- file checks ------------------------------------------------------------------------ */

static unsigned long be32(const unsigned char *b)
{
    return (unsigned long)b[0] << 24 | (unsigned long)b[1] << 16 | (unsigned long)b[2] << 8 | b[3];
}

/* Width and height from the IHDR chunk, which PNG requires first after the signature. */
static void png_size(const char *path, unsigned long *w, unsigned long *h)
{
    unsigned char b[24];
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    assert_int_equal(fread(b, 1, sizeof b, fp), sizeof b);
    fclose(fp);
    assert_memory_equal(b, "\x89PNG\r\n\x1a\n", 8);
    assert_int_equal(be32(b + 8), 13); /* IHDR length */
    assert_memory_equal(b + 12, "IHDR", 4);
    *w = be32(b + 16);
    *h = be32(b + 20);
}

static long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

static int have_xmllint(void)
{
    return system("command -v xmllint >/dev/null 2>&1") == 0;
}

static void check_svg(const char *path)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    char head[6] = {0};
    assert_int_equal(fread(head, 1, 5, fp), 5);
    fclose(fp);
    assert_string_equal(head, "<?xml");
    if (have_xmllint()) {
        char cmd[256];
        snprintf(cmd, sizeof cmd, "xmllint --noout '%s'", path);
        if (system(cmd) != 0) fail_msg("%s is not well-formed XML (xmllint)", path);
    } else {
        print_message("xmllint not installed: %s checked for its XML header only\n", path);
    }
}

static void check_pdf(const char *path)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    char head[5] = {0};
    assert_int_equal(fread(head, 1, 4, fp), 4);
    fclose(fp);
    assert_string_equal(head, "%PDF");
}

/* No temporary file of ours is left in dir. */
static void no_temporaries(void)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, ".ah_plot.", 9) == 0) fail_msg("left behind: %s", e->d_name);
    closedir(d);
}

static void write_all_formats(const ah_figure *f, const char *stem, int w, int h)
{
    static const char *ext[3] = {"svg", "png", "pdf"};
    for (int k = 0; k < 3; k++) {
        char path[160];
        snprintf(path, sizeof path, "%s/%s.%s", dir, stem, ext[k]);
        ah_status rc = ah_plot_write(f, path, err, sizeof err);
        if (rc) fail_msg("%s: %s", path, err);
        if (file_size(path) <= 0) fail_msg("%s is missing or empty", path);
        if (k == 0) check_svg(path);
        if (k == 1) {
            unsigned long pw, ph;
            png_size(path, &pw, &ph);
            assert_int_equal(pw, w);
            assert_int_equal(ph, h);
        }
        if (k == 2) check_pdf(path);
    }
    no_temporaries();
}

/* ---- tests: files ----------------------------------------------------------------------- */

static void test_lines_file(void **state)
{
    (void)state;
    ah_series top[2], bottom[2];
    ah_panel pa[2];
    ah_figure f = lines_figure(top, bottom, pa);
    write_all_formats(&f, "lines", 1000, 600);
}

static void test_band_file(void **state)
{
    (void)state;
    ah_series top[1], bands[2];
    ah_panel pa[2];
    ah_figure f = band_figure(top, bands, pa);
    write_all_formats(&f, "band", 1000, 600);
}

static void test_pv_file(void **state)
{
    (void)state;
    ah_series s[2];
    ah_panel pa[1];
    ah_figure f = pv_figure(s, pa);
    write_all_formats(&f, "pv", 1000, 600);
}

static void test_envelope_file(void **state)
{
    (void)state;
    ah_series s[3];
    ah_panel pa[1];
    ah_figure f = envelope_figure(s, pa);
    f.width = 800;
    f.height = 500;
    write_all_formats(&f, "envelope", 800, 500);
}

/* ---- tests: the data path ----------------------------------------------------------------- */

static void test_line_data_path(void **state)
{
    (void)state;
    ah_series top[2], bottom[2];
    ah_panel pa[2];
    ah_figure f = lines_figure(top, bottom, pa);
    capture dry = {0}, real = {0};
    f.trace = cap_fn;
    f.trace_ctx = &dry;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);

    const rec *r = find(&dry, AH_DRAW_LINE, 0, 0, 0);
    assert_non_null(r);
    assert_int_equal(r->d.n, NT);
    assert_memory_equal(r->x, t, sizeof t); /* bit for bit */
    assert_memory_equal(r->y, v, sizeof v);
    r = find(&dry, AH_DRAW_LINE, 1, 1, 0);
    assert_non_null(r);
    assert_memory_equal(r->y, fuel_h, sizeof fuel_h);
    /* The marked series also draws its markers at the same points. */
    r = find(&dry, AH_DRAW_POINTS, 1, 1, 0);
    assert_non_null(r);
    assert_memory_equal(r->y, fuel_h, sizeof fuel_h);
    /* Shared x: one window for both panels, padded by 3 % because the hybrid line has
     * markers that would otherwise be cut in half at the frame. */
    const rec *w0 = find(&dry, AH_DRAW_WINDOW, 0, (size_t)-1, 0);
    const rec *w1 = find(&dry, AH_DRAW_WINDOW, 1, (size_t)-1, 0);
    assert_true(w0 && w1);
    assert_close(w0->x[0], -0.03 * (NT - 1.0), 1e-12);
    assert_close(w0->x[1], 1.03 * (NT - 1.0), 1e-12);
    assert_memory_equal(w0->x, w1->x, 2 * sizeof(double));
    assert_true(w0->y[0] < 0.0 && w0->y[1] > 50.0);

    /* The real write goes through the same path: the same primitives, the same arrays. */
    char path[160];
    snprintf(path, sizeof path, "%s/lines_traced.png", dir);
    f.trace_ctx = &real;
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_OK);
    assert_int_equal(real.n, dry.n);
    for (size_t i = 0; i < dry.n; i++) {
        assert_int_equal(real.r[i].d.kind, dry.r[i].d.kind);
        assert_int_equal(real.r[i].d.n, dry.r[i].d.n);
        assert_memory_equal(real.r[i].x, dry.r[i].x, dry.r[i].d.n * sizeof(double));
        assert_memory_equal(real.r[i].y, dry.r[i].y, dry.r[i].d.n * sizeof(double));
    }
    cap_free(&dry);
    cap_free(&real);
}

/* A line of 3 000 000 points (far beyond a picture, never an error) is drawn min/max
 * decimated: at most two vertices per pixel column, each an input point, and a one-sample
 * spike and a one-sample dip both survive.  The file is written too. */
static void test_long_line_decimated(void **state)
{
    (void)state;
    const size_t n = 3000000;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    assert_true(x && y);
    for (size_t i = 0; i < n; i++) {
        x[i] = (double)i * 1e-3;
        y[i] = sin((double)i * 1e-4);
    }
    y[1234567] = 50.0;  /* a spike of one sample */
    y[2345678] = -40.0; /* a dip of one sample */
    ah_series se = {.kind = AH_SERIES_LINE, .n = n, .x = x, .y = y, .label = "long"};
    ah_panel pa = {.x = {.quantity = "t", .unit = "s"}, .y = {.quantity = "y"}, .series = &se,
                   .n_series = 1};
    ah_figure f = {.title = "long", .panels = &pa, .n_panels = 1};
    capture dry = {0};
    f.trace = cap_fn;
    f.trace_ctx = &dry;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    const rec *w = find(&dry, AH_DRAW_WINDOW, 0, (size_t)-1, 0);
    assert_non_null(w);
    assert_true(w->d.columns > 500.0 && w->d.columns < 1000.0);
    size_t m = 0, j = 0;
    int spike = 0, dip = 0;
    for (size_t i = 0; i < dry.n; i++) {
        const rec *r = &dry.r[i];
        if (r->d.kind != AH_DRAW_LINE) continue;
        for (size_t k = 0; k < r->d.n; k++, m++) {
            while (j < n && !(x[j] == r->x[k] && y[j] == r->y[k]))
                j++;
            assert_true(j < n); /* an input point, in order */
            spike |= r->y[k] == 50.0;
            dip |= r->y[k] == -40.0;
        }
    }
    assert_true(m >= 2 * (size_t)w->d.columns - 4);
    assert_true(m <= 2 * ((size_t)w->d.columns + 1));
    assert_true(spike && dip);
    char path[160];
    snprintf(path, sizeof path, "%s/long.svg", dir);
    f.trace = NULL;
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_OK);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_true(st.st_size < 300 * 1000);
    cap_free(&dry);
    free(x);
    free(y);
}

static void test_scale_data_path(void **state)
{
    (void)state;
    ah_series s = {.kind = AH_SERIES_LINE, .label = "tank pressure", .n = NT, .x = t, .y = ptank};
    ah_panel pa = {.x = {.quantity = "time", .unit = "s"},
                   .y = {.quantity = "tank pressure", .unit = "bar", .scale = 1e-5},
                   .series = &s, .n_series = 1};
    ah_figure f = {.panels = &pa, .n_panels = 1};
    capture c = {0};
    f.trace = cap_fn;
    f.trace_ctx = &c;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    const rec *r = find(&c, AH_DRAW_LINE, 0, 0, 0);
    assert_non_null(r);
    for (int i = 0; i < NT; i++) assert_true(r->y[i] == ptank[i] * 1e-5);
    cap_free(&c);
}

static void test_band_data_path(void **state)
{
    (void)state;
    ah_series top[1], bands[2];
    ah_panel pa[2];
    ah_figure f = band_figure(top, bands, pa);
    capture c = {0};
    f.trace = cap_fn;
    f.trace_ctx = &c;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);

    /* No two neighbours share a mode, so every segment is one rectangle, exactly its edges. */
    assert_int_equal(count(&c, AH_DRAW_FILL, 1, 0), NB);
    const rec *w = find(&c, AH_DRAW_WINDOW, 1, (size_t)-1, 0);
    assert_true(w->y[0] == 0.0 && w->y[1] == 1.0);
    for (int i = 0; i < NB; i++) {
        const rec *r = find(&c, AH_DRAW_FILL, 1, 0, i);
        assert_non_null(r);
        assert_int_equal(r->d.n, 4);
        assert_int_equal(r->d.index, i);
        assert_int_equal(r->d.category, band_mode[i]);
        assert_true(r->x[0] == band_x[i] && r->x[3] == band_x[i]);
        assert_true(r->x[1] == band_x[i + 1] && r->x[2] == band_x[i + 1]);
        assert_true(r->y[0] == 0.0 && r->y[2] == 0.68);
    }
    /* Overlays: gaps are not drawn; the half-second brake is widened to min_px = 3 pixels. */
    assert_int_equal(count(&c, AH_DRAW_FILL, 1, 1), 2);
    const rec *slip = find(&c, AH_DRAW_FILL, 1, 1, 0), *brake = find(&c, AH_DRAW_FILL, 1, 1, 1);
    assert_true(slip->x[0] == 20.0 && slip->x[1] == 23.0 && slip->d.index == 1);
    assert_int_equal(brake->d.category, AH_OVERLAY_FRICTION_BRAKE);
    double px = 120.0 / (1000.0 - 100.0 - 235.0); /* s per pixel in the 665-pixel panel */
    assert_close(brake->x[1] - brake->x[0], 3.0 * px, 1e-12);
    assert_close(0.5 * (brake->x[0] + brake->x[1]), 99.25, 1e-12);
    cap_free(&c);
}

static void test_band_runs_merge(void **state)
{
    (void)state;
    double x[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    int cat[7] = {0, 0, 1, 1, 1, -1, 2};
    ah_series s = {.kind = AH_SERIES_BAND, .n = 7, .x = x, .category = cat,
                   .categories = ah_plot_mode_categories(), .n_categories = AH_MODE_COUNT};
    ah_panel pa = {.x = {.quantity = "time", .unit = "s"}, .series = &s, .n_series = 1};
    ah_figure f = {.panels = &pa, .n_panels = 1};
    capture c = {0};
    f.trace = cap_fn;
    f.trace_ctx = &c;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    assert_int_equal(count(&c, AH_DRAW_FILL, 0, 0), 3);
    const double want[3][2] = {{0, 2}, {2, 5}, {6, 7}};
    const size_t first[3] = {0, 2, 6};
    for (int k = 0; k < 3; k++) {
        const rec *r = find(&c, AH_DRAW_FILL, 0, 0, k);
        assert_true(r->x[0] == want[k][0] && r->x[1] == want[k][1]);
        assert_int_equal(r->d.index, first[k]);
    }
    cap_free(&c);
}

static void test_loglog_data_path(void **state)
{
    (void)state;
    ah_series s[2];
    ah_panel pa[1];
    ah_figure f = pv_figure(s, pa);
    capture c = {0};
    f.trace = cap_fn;
    f.trace_ctx = &c;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    const rec *r = find(&c, AH_DRAW_POINTS, 0, 1, 0);
    assert_non_null(r);
    assert_int_equal(r->d.n, NPV);
    for (int i = 0; i < NPV; i++) {
        assert_true(r->x[i] == log10(pv_V[i] * 1e6));
        assert_true(r->y[i] == log10(pv_p[i] * 1e-5));
    }
    for (int i = 0; i < NPV; i++) {
        const rec *tx = find(&c, AH_DRAW_TEXT, 0, 1, i);
        assert_non_null(tx);
        assert_string_equal(tx->text, pv_text[i]);
        assert_int_equal(tx->d.index, i);
    }
    /* The window is in log10 units and contains every point. */
    const rec *w = find(&c, AH_DRAW_WINDOW, 0, (size_t)-1, 0);
    assert_true(w->x[0] < log10(222.0) && w->x[1] > log10(2440.0));
    assert_true(w->y[0] < 0.0 && w->y[1] > log10(25.0));

    /* Without a scale factor, what is drawn is log10 of the input itself. */
    pa[0].x.scale = 0.0;
    pa[0].y.scale = 0.0;
    cap_free(&c);
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    r = find(&c, AH_DRAW_LINE, 0, 0, 0);
    for (int i = 0; i < NCURVE; i++) {
        assert_true(r->x[i] == log10(cv_V[i]));
        assert_true(r->y[i] == log10(cv_p[i]));
    }
    cap_free(&c);
}

static void test_envelope_data_path(void **state)
{
    (void)state;
    ah_series s[3];
    ah_panel pa[1];
    ah_figure f = envelope_figure(s, pa);
    capture c = {0};
    f.trace = cap_fn;
    f.trace_ctx = &c;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    const rec *r = find(&c, AH_DRAW_FILL, 0, 1, 0);
    assert_non_null(r);
    assert_int_equal(r->d.n, 2 * NE);
    for (int i = 0; i < NE; i++) { /* along the lower curve, back along the upper one */
        assert_true(r->x[i] == ev_w[i] && r->y[i] == ev_lo_m[i]);
        assert_true(r->x[2 * NE - 1 - i] == ev_w[i] && r->y[2 * NE - 1 - i] == ev_hi_m[i]);
    }
    assert_memory_equal(find(&c, AH_DRAW_LINE, 0, 1, 0)->y, ev_lo_m, sizeof ev_lo_m);
    assert_memory_equal(find(&c, AH_DRAW_LINE, 0, 1, 1)->y, ev_hi_m, sizeof ev_hi_m);
    assert_memory_equal(find(&c, AH_DRAW_POINTS, 0, 2, 0)->y, op_T, sizeof op_T);
    cap_free(&c);
}

/* A point a billion window widths outside a fixed range is clipped before PLplot, where it
 * would overflow the integer device coordinates; the visible part is unchanged. */
static void test_overflow_guard(void **state)
{
    (void)state;
    double x[4] = {0, 1, 2, 3}, y[4] = {1, 2, 1e10, 3};
    ah_series s = {.kind = AH_SERIES_LINE, .label = "spike", .n = 4, .x = x, .y = y};
    ah_panel pa = {.x = {.quantity = "x"}, .y = {.quantity = "y", .min = 0.0, .max = 10.0},
                   .series = &s, .n_series = 1};
    ah_figure f = {.panels = &pa, .n_panels = 1, .trace = cap_fn};
    capture c = {0};
    f.trace_ctx = &c;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    assert_int_equal(count(&c, AH_DRAW_LINE, 0, 0), 2);
    const rec *a = find(&c, AH_DRAW_LINE, 0, 0, 0), *b = find(&c, AH_DRAW_LINE, 0, 0, 1);
    assert_int_equal(a->d.n, 3);
    assert_true(a->x[0] == 0.0 && a->y[0] == 1.0 && a->x[1] == 1.0 && a->y[1] == 2.0);
    assert_close(a->y[2], 10.0 + 1000.0 * 10.0, 1e-6);
    assert_int_equal(b->d.n, 2);
    assert_true(b->x[1] == 3.0 && b->y[1] == 3.0);
    cap_free(&c);
    char path[160];
    snprintf(path, sizeof path, "%s/spike.png", dir);
    f.trace = NULL;
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_OK);
}

/* A name without a directory is written next to the process's working directory, and the
 * caller's current PLplot stream is left as it was. */
static void test_relative_path_and_stream(void **state)
{
    (void)state;
    ah_series s[2];
    ah_panel pa[1];
    ah_figure f = pv_figure(s, pa);
    char cwd[512];
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(dir), 0);
    PLINT before = -1, after = -2;
    if (ah_plot_dl_load(err, sizeof err)) fail_msg("%s", err); /* PLplot is loaded on first use */
    plgstrm(&before);
    ah_status rc = ah_plot_write(&f, "relative.PDF", err, sizeof err);
    plgstrm(&after);
    assert_int_equal(chdir(cwd), 0);
    if (rc) fail_msg("relative.PDF: %s", err);
    assert_int_equal(before, after);
    char path[160];
    snprintf(path, sizeof path, "%s/relative.PDF", dir);
    check_pdf(path);
    no_temporaries();
}

/* ---- tests: errors ---------------------------------------------------------------------- */

static ah_figure simple_figure(ah_series *s, ah_panel *pa)
{
    *s = speed_series();
    *pa = (ah_panel){.x = {.quantity = "time", .unit = "s"},
                     .y = {.quantity = "speed", .unit = "km/h"}, .series = s, .n_series = 1};
    return (ah_figure){.title = "speed", .panels = pa, .n_panels = 1};
}

static void test_unknown_extension(void **state)
{
    (void)state;
    ah_series s;
    ah_panel pa;
    ah_figure f = simple_figure(&s, &pa);
    char path[160];
    snprintf(path, sizeof path, "%s/speed.gif", dir);
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, ".svg, .png or .pdf"));
    assert_int_equal(file_size(path), -1);
    snprintf(path, sizeof path, "%s/noext", dir);
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_ERR_RANGE);
    no_temporaries();
}

static void test_unwritable_directory(void **state)
{
    (void)state;
    ah_series s;
    ah_panel pa;
    ah_figure f = simple_figure(&s, &pa);
    assert_int_equal(ah_plot_write(&f, "/nonexistent/x.png", err, sizeof err), AH_ERR_IO);
    assert_non_null(strstr(err, "/nonexistent/x.png"));
    assert_int_equal(file_size("/nonexistent/x.png"), -1);
    /* A directory in the way of the file: the temporary is removed after rename fails. */
    char path[160];
    snprintf(path, sizeof path, "%s/adir.svg", dir);
    assert_int_equal(mkdir(path, 0700), 0);
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_ERR_IO);
    assert_non_null(strstr(err, path));
    no_temporaries();
    rmdir(path);
}

static void test_nan_names_series(void **state)
{
    (void)state;
    double y[NT];
    memcpy(y, v, sizeof y);
    y[17] = NAN;
    ah_series s;
    ah_panel pa;
    ah_figure f = simple_figure(&s, &pa);
    s.y = y;
    char path[160];
    snprintf(path, sizeof path, "%s/nan.png", dir);
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "\"vehicle speed\""));
    assert_non_null(strstr(err, "y[17]"));
    assert_int_equal(file_size(path), -1);

    /* An existing figure survives a failed rewrite. */
    s.y = v;
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_OK);
    long before = file_size(path);
    s.y = y;
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_ERR_RANGE);
    assert_int_equal(file_size(path), before);
    no_temporaries();
}

static void test_invalid_figures(void **state)
{
    (void)state;
    ah_series s;
    ah_panel pa;
    ah_figure f = simple_figure(&s, &pa);

    pa.y.log = 1; /* speed starts at 0 */
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "log axis"));
    assert_non_null(strstr(err, "vehicle speed"));
    pa.y.log = 0;

    s.n = 1;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "n = 1"));
    s.n = NT;

    s.label = "bad \xff label";
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "UTF-8"));
    s.label = "vehicle speed";

    f.n_panels = 4;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    f.n_panels = 1;

    double x[3] = {0, 2, 1};
    int cat[2] = {0, 1};
    ah_series b = {.kind = AH_SERIES_BAND, .n = 2, .x = x, .category = cat,
                   .categories = ah_plot_mode_categories(), .n_categories = AH_MODE_COUNT};
    pa.series = &b;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "must not decrease"));
    x[2] = 3;
    cat[1] = AH_MODE_COUNT;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "category[1]"));
    cat[1] = 1;
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
}

/* ---- tests: palette ----------------------------------------------------------------------- */

static double luma709(ah_rgb c)
{
    return 0.2126 * c.r / 255.0 + 0.7152 * c.g / 255.0 + 0.0722 * c.b / 255.0;
}

static void test_palette_greyscale(void **state)
{
    (void)state;
    const ah_band_category *cats = ah_plot_mode_categories();
    for (int i = 0; i < AH_MODE_COUNT; i++) {
        ah_rgb a = ah_plot_mode_colour((ah_mode)i);
        assert_string_equal(cats[i].name, ah_mode_name((ah_mode)i));
        assert_close(ah_plot_luma(a), luma709(a), 1e-12);
        for (int j = i + 1; j < AH_MODE_COUNT; j++) {
            ah_rgb b = ah_plot_mode_colour((ah_mode)j);
            double d = fabs(luma709(a) - luma709(b));
            if (d < AH_PLOT_MODE_MIN_LUMA_GAP)
                fail_msg("%s and %s differ by %.3f in luma, less than %.2f",
                         ah_mode_name((ah_mode)i), ah_mode_name((ah_mode)j), d,
                         AH_PLOT_MODE_MIN_LUMA_GAP);
            /* Redundant cues: no two modes share a dash pattern or a marker. */
            assert_int_not_equal(ah_plot_mode_style((ah_mode)i).dash,
                                 ah_plot_mode_style((ah_mode)j).dash);
            assert_int_not_equal(ah_plot_mode_style((ah_mode)i).marker,
                                 ah_plot_mode_style((ah_mode)j).marker);
        }
        /* Lightness steps down with the enum, off lightest. */
        if (i > 0) assert_true(luma709(a) < luma709(ah_plot_mode_colour((ah_mode)(i - 1))));
    }
}

/* ---- fixture ---------------------------------------------------------------------------- */

static int group_setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/ah_plot_test.XXXXXX");
    if (!mkdtemp(dir)) return -1;
    make_traces();
    return 0;
}

static int group_teardown(void **state)
{
    (void)state;
    const char *keep = getenv("AH_PLOT_KEEP");
    if (keep && *keep && strcmp(keep, "0") != 0) {
        print_message("figures kept in %s\n", dir);
        return 0;
    }
    DIR *d = opendir(dir);
    if (!d) return 0;
    struct dirent *e;
    char path[512];
    while ((e = readdir(d))) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        unlink(path);
    }
    closedir(d);
    rmdir(dir);
    return 0;
}


/* Study outputs in joules and pascals are drawn in MJ and MPa, others in a power of 10^3 named
 * in the label, so PLplot never writes its own "(x10^7)" over the panel above (a study report
 * defect); values between 1e-2 and 1e4 are left as they are. */
static void test_engineering_axis(void **state)
{
    (void)state;
    char u[32];
    ah_axis a;
    memset(&a, 0, sizeof a);
    ah_plot_engineering_axis(&a, "fuel_energy_J", 2.745e7, u, sizeof u);
    assert_true(a.scale == 1e-6);
    assert_string_equal(a.unit, "MJ");
    memset(&a, 0, sizeof a);
    ah_plot_engineering_axis(&a, "tank_final_pressure_Pa", 1.8e6, u, sizeof u);
    assert_true(a.scale == 1e-6);
    assert_string_equal(a.unit, "MPa");
    memset(&a, 0, sizeof a);
    ah_plot_engineering_axis(&a, "tank.max_pressure", 2.5e6, u, sizeof u); /* no unit in the name */
    assert_true(a.scale == 1e-6);
    assert_string_equal(a.unit, "\u00d710\u2076");
    memset(&a, 0, sizeof a);
    ah_plot_engineering_axis(&a, "charge_balance", 4.09e-3, u, sizeof u);
    assert_true(fabs(a.scale - 1e3) < 1e-9);
    assert_string_equal(a.unit, "\u00d710\u207b\u00b3");
    memset(&a, 0, sizeof a);
    ah_plot_engineering_axis(&a, "recovered_braking_energy_J", 3.2e5, u, sizeof u); /* kJ range */
    assert_true(fabs(a.scale - 1e-3) < 1e-18);
    assert_string_equal(a.unit, "\u00d710\u00b3");
    memset(&a, 0, sizeof a);
    ah_plot_engineering_axis(&a, "tank.volume", 0.15, u, sizeof u); /* already short */
    assert_true(a.scale == 0 && a.unit == NULL);
    ah_plot_engineering_axis(&a, "x", 5000.0, u, sizeof u);
    assert_true(a.scale == 0 && a.unit == NULL);
    ah_plot_engineering_axis(&a, "x", 0.0, u, sizeof u); /* nothing to scale */
    assert_true(a.scale == 0 && a.unit == NULL);
}

/* Titles and axis labels that would run off the page are fitted to it (AH_DRAW_CAPTION
 * records what PLplot receives); ones that fit are as given.  A 1000 x 600 page: a title
 * line may take (1000 - 60) / 11.5 = 81.7, so 81 characters.  30 words "word" joined by
 * spaces (149 characters) break after the 16th (79 characters; 17 would be 84) and the other
 * 14 (69) are the second line; 150 characters without a space are cut to 80 and an ellipsis.
 * The y label of 150 "q" is cut, its unit kept; the short x label is untouched. */
static void write_caption_figure(const char *title, const char *ylabel, capture *c)
{
    double x[2] = {0, 1}, y[2] = {0, 1};
    ah_series s = {.kind = AH_SERIES_LINE, .n = 2, .x = x, .y = y, .label = "a"};
    ah_panel pa = {.x = {.quantity = "time", .unit = "s"},
                   .y = {.quantity = ylabel, .unit = "kPa"},
                   .series = &s,
                   .n_series = 1};
    ah_figure f = {.title = title, .width = 1000, .height = 600, .panels = &pa, .n_panels = 1};
    f.trace = cap_fn;
    f.trace_ctx = c;
    char path[128];
    snprintf(path, sizeof path, "%s/caption.png", dir);
    assert_int_equal(ah_plot_write(&f, path, err, sizeof err), AH_OK);
}

static const char *caption_text(const capture *c, size_t index)
{
    for (size_t i = 0; i < c->n; i++)
        if (c->r[i].d.kind == AH_DRAW_CAPTION && c->r[i].d.index == index) return c->r[i].text;
    return NULL;
}

static void test_captions_fit_the_page(void **state)
{
    (void)state;
    char words[200] = "", flat[151], qs[151], want1[200] = "", want2[200] = "";
    for (int k = 0; k < 30; k++) {
        strcat(words, k ? " word" : "word");
        strcat(k < 16 ? want1 : want2, (k == 0 || k == 16) ? "word" : " word");
    }
    memset(flat, 'x', 150);
    flat[150] = '\0';
    memset(qs, 'q', 150);
    qs[150] = '\0';
    capture c = {0};
    write_caption_figure(words, "pressure", &c);
    assert_string_equal(caption_text(&c, 0), "time (s)");
    assert_string_equal(caption_text(&c, 1), "pressure (kPa)");
    assert_string_equal(caption_text(&c, 2), want1);
    assert_string_equal(caption_text(&c, 3), want2);
    cap_free(&c);
    write_caption_figure(flat, qs, &c);
    char want[200];
    memset(want, 'x', 80);
    strcpy(want + 80, "\xE2\x80\xA6");
    assert_string_equal(caption_text(&c, 2), want);
    assert_null(caption_text(&c, 3));
    const char *yl = caption_text(&c, 1);
    size_t n = strlen(yl);
    /* q... then the ellipsis, then the unit; at 12 pixels a character within the 600 */
    assert_true(n > 12 && strcmp(yl + n - 6, " (kPa)") == 0);
    assert_memory_equal(yl + n - 9, "\xE2\x80\xA6", 3);
    assert_true(yl[0] == 'q' && n - 9 < 150 && 12.0 * (double)(n - 9 + 1 + 6) <= 600.0);
    cap_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lines_file),
        cmocka_unit_test(test_band_file),
        cmocka_unit_test(test_pv_file),
        cmocka_unit_test(test_envelope_file),
        cmocka_unit_test(test_line_data_path),
        cmocka_unit_test(test_long_line_decimated),
        cmocka_unit_test(test_scale_data_path),
        cmocka_unit_test(test_band_data_path),
        cmocka_unit_test(test_band_runs_merge),
        cmocka_unit_test(test_captions_fit_the_page),
        cmocka_unit_test(test_loglog_data_path),
        cmocka_unit_test(test_envelope_data_path),
        cmocka_unit_test(test_overflow_guard),
        cmocka_unit_test(test_relative_path_and_stream),
        cmocka_unit_test(test_unknown_extension),
        cmocka_unit_test(test_unwritable_directory),
        cmocka_unit_test(test_nan_names_series),
        cmocka_unit_test(test_invalid_figures),
        cmocka_unit_test(test_palette_greyscale),
        cmocka_unit_test(test_engineering_axis),
    };
    return cmocka_run_group_tests(tests, group_setup, group_teardown);
}
