/* test_report_figures.c — the run report, `airhybrid pv` and `airhybrid map --plot`, run
 * in-process with their output captured.
 *
 * The report directory holds every file it lists, SVGs are well-formed XML (xmllint), PNGs
 * have their size in the IHDR chunk, and report.html refers only to files inside the
 * directory.  What the figures draw is compared with timeseries.csv through the trace hook
 * (the arrays handed to PLplot), not by reading pixels: speed, fuel and tank pressure equal
 * the CSV columns times the drawing scale, bit for bit, and the mode band's runs are the
 * CSV's mode column.  Each P-V polygon is closed and its area (shoelace over the drawn
 * polyline) equals the cycle work of cycle.h within 0.5 %, for every mode at two tank
 * pressures: the isentropes are drawn as chords of 400 samples, whose area error is about
 * 1e-5 of the work under the curve, far inside that tolerance.
 *
 * Set AH_REPORT_KEEP=1 to keep the written files (their directory is printed). */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ahtest.h"
#include "cli.h"
#include "report.h"
#include "report_figures.h"
#include "report_run.h"
#include "units.h"

#ifndef AH_TEST_SOURCE_DIR
#error "AH_TEST_SOURCE_DIR must name the source tree (tests/CMakeLists.txt sets it)"
#endif

static char tmp[256];
static char err[1024];

/* ---- running a command with its output captured ------------------------------------- */

#include "ahcapture.h"

#define RUN(...) run(ah_cmd_run, (const char *const[]){"run", __VA_ARGS__, NULL})
#define PV(...) run(ah_cmd_pv, (const char *const[]){"pv", __VA_ARGS__, NULL})
#define MAP(...) run(ah_cmd_map, (const char *const[]){"map", __VA_ARGS__, NULL})

static void expect_ok(void)
{
    if (R.rc != 0) fail_msg("exit %d, stderr: %s", R.rc, R.err);
}

/* ---- capture of the trace hook --------------------------------------------------------- */

typedef struct {
    char path[512];
    ah_draw d;
    double *x, *y;
    char text[AH_PLOT_MAX_TEXT + 1];
} rec;

typedef struct {
    rec *r;
    size_t n, cap;
} capture;

static capture C;

static void cap_fn(void *ctx, const char *path, const ah_draw *d)
{
    capture *c = ctx;
    if (c->n == c->cap) {
        c->cap = c->cap ? 2 * c->cap : 256;
        c->r = realloc(c->r, c->cap * sizeof *c->r);
        assert_non_null(c->r);
    }
    rec *r = &c->r[c->n++];
    snprintf(r->path, sizeof r->path, "%s", path ? path : "");
    r->d = *d;
    r->x = malloc((d->n ? d->n : 1) * sizeof *r->x);
    r->y = malloc((d->n ? d->n : 1) * sizeof *r->y);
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

static int ends_with(const char *s, const char *end)
{
    size_t a = strlen(s), b = strlen(end);
    return a >= b && strcmp(s + a - b, end) == 0;
}

/* The LINE records of one series of one file, joined (a line reaches PLplot in one call
 * unless the overflow guard splits it, which normal data never meets). */
static size_t line_of(const capture *c, const char *file, size_t panel, size_t series, double **x,
                      double **y)
{
    size_t n = 0;
    *x = NULL;
    *y = NULL;
    for (size_t i = 0; i < c->n; i++) {
        const rec *r = &c->r[i];
        if (!ends_with(r->path, file) || r->d.kind != AH_DRAW_LINE || r->d.panel != panel ||
            r->d.series != series)
            continue;
        *x = realloc(*x, (n + r->d.n) * sizeof **x);
        *y = realloc(*y, (n + r->d.n) * sizeof **y);
        memcpy(*x + n, r->x, r->d.n * sizeof **x);
        memcpy(*y + n, r->y, r->d.n * sizeof **y);
        n += r->d.n;
    }
    return n;
}

/* What a time-series line draws, against its CSV columns tx (s) and ty (times yscale, as
 * drawn), derived without the drawing code: the panel's pixel columns come from its WINDOW
 * record.  When the series has more rows than twice its columns, the drawn vertices must be
 * rows of the CSV in their order (nothing invented), at most two per column, and each
 * column's lowest and highest value must be among them (min/max decimation keeps peaks);
 * otherwise every row is drawn exactly. */
static void check_line(const capture *c, const char *file, size_t panel, size_t series,
                       const double *tx, const double *ty, size_t n, double yscale)
{
    double xmin = NAN, xmax = NAN, cols = 0.0;
    for (size_t i = 0; i < c->n; i++)
        if (ends_with(c->r[i].path, file) && c->r[i].d.kind == AH_DRAW_WINDOW &&
            c->r[i].d.panel == panel) {
            xmin = c->r[i].x[0];
            xmax = c->r[i].x[1];
            cols = c->r[i].d.columns;
        }
    assert_true(cols > 100.0 && xmax > xmin);
    double *x, *y;
    size_t m = line_of(c, file, panel, series, &x, &y);
    if ((double)n <= 2.0 * cols) {
        assert_int_equal(m, n);
        for (size_t i = 0; i < n; i++)
            assert_true(x[i] == tx[i] && y[i] == ty[i] * yscale);
    } else {
        /* a subsequence of the rows */
        size_t j = 0;
        for (size_t i = 0; i < m; i++) {
            while (j < n && !(tx[j] == x[i] && ty[j] * yscale == y[i]))
                j++;
            if (j == n) fail_msg("%s: drawn vertex %zu (%g, %g) is no row of the CSV", file, i,
                                 x[i], y[i]);
            j++;
        }
        size_t ncol = (size_t)cols + 1;
        assert_true(m <= 2 * ncol);
        /* every column's extremes */
        double *lo = malloc(ncol * sizeof *lo), *hi = malloc(ncol * sizeof *hi);
        int *has = calloc(ncol, sizeof *has);
        for (size_t i = 0; i < n; i++) {
            size_t k = (size_t)floor((tx[i] - xmin) * cols / (xmax - xmin));
            if (k >= ncol) k = ncol - 1;
            double v = ty[i] * yscale;
            if (!has[k] || v < lo[k]) lo[k] = v;
            if (!has[k] || v > hi[k]) hi[k] = v;
            has[k] = 1;
        }
        for (size_t k = 0; k < ncol; k++) {
            if (!has[k]) continue;
            int got_lo = 0, got_hi = 0;
            for (size_t i = 0; i < m; i++) {
                size_t kk = (size_t)floor((x[i] - xmin) * cols / (xmax - xmin));
                if (kk >= ncol) kk = ncol - 1;
                if (kk != k) continue;
                got_lo |= y[i] == lo[k];
                got_hi |= y[i] == hi[k];
            }
            if (!got_lo || !got_hi)
                fail_msg("%s: pixel column %zu lost its %s (%g)", file, k,
                         got_lo ? "maximum" : "minimum", got_lo ? hi[k] : lo[k]);
        }
        free(lo);
        free(hi);
        free(has);
    }
    free(x);
    free(y);
}

/* ---- files ------------------------------------------------------------------------------ */

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) fail_msg("cannot open %s: %s", path, strerror(errno));
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *b = malloc((size_t)n + 1);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    b[n] = '\0';
    fclose(f);
    if (len) *len = (size_t)n;
    return b;
}

static unsigned long be32(const unsigned char *b)
{
    return (unsigned long)b[0] << 24 | (unsigned long)b[1] << 16 | (unsigned long)b[2] << 8 | b[3];
}

static void png_size(const char *path, unsigned long *w, unsigned long *h)
{
    unsigned char b[24];
    FILE *fp = fopen(path, "rb");
    if (!fp) fail_msg("missing %s", path);
    assert_int_equal(fread(b, 1, sizeof b, fp), sizeof b);
    fclose(fp);
    assert_memory_equal(b, "\x89PNG\r\n\x1a\n", 8);
    assert_int_equal(be32(b + 8), 13);
    assert_memory_equal(b + 12, "IHDR", 4);
    *w = be32(b + 16);
    *h = be32(b + 20);
}

static int have_xmllint(void)
{
    return system("command -v xmllint >/dev/null 2>&1") == 0;
}

static void check_svg(const char *path)
{
    size_t n;
    char *b = read_all(path, &n);
    assert_true(n > 5 && memcmp(b, "<?xml", 5) == 0);
    free(b);
    if (have_xmllint()) {
        char cmd[700];
        snprintf(cmd, sizeof cmd, "xmllint --noout '%s'", path);
        if (system(cmd) != 0) fail_msg("%s is not well-formed XML (xmllint)", path);
    } else {
        print_message("xmllint not installed: %s checked for its XML header only\n", path);
    }
}

/* Every href= of the page names a plain file in dir (no scheme, no directory, no parent, and
 * the file exists), and every src= is a data: URI (the page is self-contained).  Returns how
 * many file references there were. */
static int check_html_refs(const char *dir, const char *html)
{
    int refs = 0;
    for (const char *p = html; (p = strpbrk(p, "sh")); p++) {
        size_t k = strncmp(p, "src=\"", 5) == 0 ? 5 : strncmp(p, "href=\"", 6) == 0 ? 6 : 0;
        if (!k || (p > html && (p[-1] != ' ' && p[-1] != '<'))) continue;
        const char *v = p + k, *e = strchr(v, '"');
        assert_non_null(e);
        if (k == 5) {
            if (strncmp(v, "data:image/svg+xml;base64,", 26) != 0)
                fail_msg("report.html loads \"%.40s\", not an embedded image", v);
            continue;
        }
        char ref[256];
        snprintf(ref, sizeof ref, "%.*s", (int)(e - v), v);
        if (!*ref || strchr(ref, '/') || strchr(ref, ':') || strchr(ref, '\\') || ref[0] == '.' ||
            strchr(ref, '?') || strchr(ref, '#'))
            fail_msg("report.html refers to \"%s\", not a file inside the directory", ref);
        char path[600];
        snprintf(path, sizeof path, "%s/%s", dir, ref);
        if (access(path, R_OK) != 0) fail_msg("report.html refers to %s, which is missing", ref);
        refs++;
    }
    return refs;
}

static const char b64chars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* Decodes base64 (RFC 4648) up to the first character outside its alphabet. */
static char *unbase64(const char *s, size_t *len)
{
    size_t n = strspn(s, "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/=");
    char *out = malloc(n / 4 * 3 + 4);
    size_t o = 0;
    for (size_t i = 0; i + 4 <= n; i += 4) {
        unsigned v = 0;
        int pad = 0;
        for (int j = 0; j < 4; j++) {
            const char *c = strchr(b64chars, s[i + j]);
            v = v << 6 | (unsigned)(s[i + j] == '=' ? (pad++, 0) : c - b64chars);
        }
        out[o++] = (char)(v >> 16);
        if (pad < 2) out[o++] = (char)(v >> 8);
        if (pad < 1) out[o++] = (char)v;
    }
    *len = o;
    return out;
}

/* Every SVG of the report is embedded in the page byte for byte, in the order of the list. */
static void check_html_embeds(const char *dir, const char *html, const char *const *files)
{
    const char *p = html;
    for (const char *const *f = files; *f; f++) {
        if (!ends_with(*f, ".svg")) continue;
        p = strstr(p, "src=\"data:image/svg+xml;base64,");
        if (!p) fail_msg("report.html does not embed %s", *f);
        p += 31;
        size_t n, m;
        char *img = unbase64(p, &n);
        char path[600];
        snprintf(path, sizeof path, "%s/%s", dir, *f);
        char *svg = read_all(path, &m);
        if (n != m || memcmp(img, svg, n) != 0) fail_msg("the page's image is not %s", *f);
        free(img);
        free(svg);
    }
}

#define AH_TEST_SVG_MAX (300 * 1000) /* bytes, issue 17 */

/* The directory holds exactly the report's files; each is checked by its kind. */
static void check_report_dir(const char *dir, const ah_report_run *runs, size_t n)
{
    const char *const *files = ah_report_files(runs, n);
    size_t listed = 0;
    for (const char *const *f = files; *f; f++, listed++) {
        char path[600];
        snprintf(path, sizeof path, "%s/%s", dir, *f);
        struct stat st;
        if (stat(path, &st) != 0 || st.st_size == 0) fail_msg("%s is missing or empty", path);
        if (ends_with(*f, ".svg")) check_svg(path);
        /* issue 17: each SVG at most 300 kB (lines drawn at the picture's resolution; they
         * were 1.9-2.2 MB with every sample of the NEDC's 11800 steps drawn) */
        if (ends_with(*f, ".svg") && st.st_size > AH_TEST_SVG_MAX)
            fail_msg("%s is %lld bytes, more than %d", path, (long long)st.st_size,
                     AH_TEST_SVG_MAX);
        if (ends_with(*f, ".png")) {
            unsigned long w, h;
            png_size(path, &w, &h);
            assert_int_equal(w, 1000);
            assert_true(h >= 600 && h <= 720);
        }
    }
    /* nothing else: no temporary left behind */
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    size_t found = 0;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.' && (!e->d_name[1] || (e->d_name[1] == '.' && !e->d_name[2])))
            continue;
        int ok = 0;
        for (const char *const *f = files; *f && !ok; f++)
            ok = strcmp(*f, e->d_name) == 0;
        if (!ok) fail_msg("unexpected file %s in the report directory", e->d_name);
        found++;
    }
    closedir(d);
    assert_int_equal(found, listed);

    char path[600];
    snprintf(path, sizeof path, "%s/report.html", dir);
    char *html = read_all(path, NULL);
    assert_non_null(strstr(html, "<!DOCTYPE html>"));
    assert_null(strstr(html, "http:"));
    assert_null(strstr(html, "https:"));
    assert_true(check_html_refs(dir, html) >= 10);
    /* every figure embedded, every file linked */
    check_html_embeds(dir, html, files);
    for (const char *const *f = files; *f; f++) {
        if (strcmp(*f, "report.html") == 0) continue;
        char needle[200];
        snprintf(needle, sizeof needle, "href=\"%s\"", *f);
        if (!strstr(html, needle)) fail_msg("report.html does not link %s", *f);
    }
    assert_non_null(strstr(html, "<h2>Provenance</h2>"));
    if (have_xmllint()) {
        char cmd[700];
        /* silent: not a single complaint of the HTML parser */
        snprintf(cmd, sizeof cmd, "test -z \"$(xmllint --html --noout '%s' 2>&1)\"", path);
        if (system(cmd) != 0) fail_msg("%s does not parse cleanly as HTML (xmllint --html)", path);
    }
    free(html);
}

static ah_timeseries read_csv(const char *path)
{
    size_t n;
    char *text = read_all(path, &n);
    ah_timeseries ts;
    if (ah_timeseries_read(text, n, &ts, err, sizeof err)) fail_msg("%s: %s", path, err);
    free(text);
    return ts;
}

/* The runs as the report saw them, for the file list (names and tank only matter). */
static void runs_for_list(ah_report_run *runs, ah_sim_summary *sums, size_t n,
                          const char *const *names, const int *tank)
{
    memset(runs, 0, n * sizeof *runs);
    memset(sums, 0, n * sizeof *sums);
    for (size_t k = 0; k < n; k++) {
        sums[k].has_tank = tank[k];
        runs[k].name = names[k];
        runs[k].sum = &sums[k];
        runs[k].charging_valve = tank[k];
    }
}

/* ---- the single-run report -------------------------------------------------------------- */

static void test_report_hybrid(void **state)
{
    (void)state;
    char dir[300], scen[400];
    snprintf(dir, sizeof dir, "%s/hybrid/new/dir", tmp); /* parents created too */
    snprintf(scen, sizeof scen, "%s/scenarios/paper_hybrid.lua", AH_TEST_SOURCE_DIR);
    char csv[300];
    snprintf(csv, sizeof csv, "%s/hybrid.csv", tmp);
    ah_report_set_trace(cap_fn, &C);
    RUN(scen, "--report", dir, "--csv", csv);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    /* the table, then the report's place on the last line */
    assert_non_null(strstr(R.out, "Energy balance: paper_hybrid"));
    char last[400];
    snprintf(last, sizeof last, "Report written to %s/report.html\n", dir);
    assert_true(ends_with(R.out, last));

    ah_report_run runs[1];
    ah_sim_summary sums[1];
    runs_for_list(runs, sums, 1, (const char *const[]){"paper_hybrid"}, (const int[]){1});
    check_report_dir(dir, runs, 1);

    char path[400];
    snprintf(path, sizeof path, "%s/timeseries.csv", dir);
    ah_timeseries ts = read_csv(path);
    assert_true(ts.n > 1000);
    /* the report's time series is the --csv stream, byte for byte */
    size_t na, nb;
    char *from_report = read_all(path, &na), *from_csv = read_all(csv, &nb);
    assert_int_equal(na, nb);
    assert_memory_equal(from_report, from_csv, na);
    free(from_report);
    free(from_csv);

    /* Figure 7: series 0 the target, 1 the vehicle, in km/h as drawn; 11 800 rows over
     * ~850 pixel columns, so min/max-decimated */
    double *x, *y;
    const double *t = ts.col[AH_TS_TIME];
    check_line(&C, "/speed.png", 0, 0, t, ts.col[AH_TS_TARGET_SPEED], ts.n, 3.6);
    check_line(&C, "/speed.png", 0, 1, t, ts.col[AH_TS_SPEED], ts.n, 3.6);
    /* Figure 11 in g, Figure 10 in MPa */
    check_line(&C, "/fuel.png", 0, 0, t, ts.col[AH_TS_FUEL_MASS], ts.n, 1e3);
    check_line(&C, "/tank.png", 0, 0, t, ts.col[AH_TS_TANK_PRESSURE], ts.n, 1e-6);
    /* the SVG draws what the PNG draws */
    size_t n = line_of(&C, "/fuel.svg", 0, 0, &x, &y);
    free(x);
    free(y);
    size_t n_png = line_of(&C, "/fuel.png", 0, 0, &x, &y);
    assert_int_equal(n, n_png);
    assert_true(n < ts.n); /* decimated */
    free(x);
    free(y);

    /* Figure 9: the mode band (panel 1, series 0) is one rectangle per run of equal modes;
     * each covers its rows' steps and has their mode */
    size_t fills = 0, next = 0;
    int overlay_slip = 0, overlay_brake = 0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (!ends_with(r->path, "/modes.png") || r->d.kind != AH_DRAW_FILL || r->d.panel != 1)
            continue;
        size_t k = r->d.index;
        if (r->d.series == 0) {
            assert_int_equal(k, next); /* contiguous: every step has a mode */
            size_t j = k;
            while (j < ts.n && ts.col[AH_TS_MODE][j] == r->d.category)
                j++;
            assert_true(j > k);
            /* the rectangle spans the run's steps, from the start of its first to the end of
             * its last */
            double t0 = k ? ts.col[AH_TS_TIME][k - 1] : 0.0, t1 = ts.col[AH_TS_TIME][j - 1];
            assert_close(r->x[0], t0, 1e-9);
            assert_close(r->x[1], t1, 1e-9);
            next = j;
            fills++;
        } else if (r->d.series == 1) {
            assert_int_equal(r->d.category, AH_OVERLAY_CLUTCH_SLIP);
            assert_int_equal(ts.col[AH_TS_CLUTCH][k], AH_CLUTCH_SLIPPING);
            overlay_slip++;
        } else if (r->d.series == 2) {
            assert_int_equal(r->d.category, AH_OVERLAY_FRICTION_BRAKE);
            assert_true(ts.col[AH_TS_FORCE_BRAKE][k] > 1.0);
            overlay_brake++;
        }
    }
    assert_int_equal(next, ts.n);
    assert_true(fills > 20);
    /* the runs of the CSV's overlays are the rectangles of the overlay rows */
    int runs_slip = 0, runs_brake = 0;
    for (size_t i = 0; i < ts.n; i++) {
        int s = ts.col[AH_TS_CLUTCH][i] == AH_CLUTCH_SLIPPING;
        int b = ts.col[AH_TS_FORCE_BRAKE][i] > 1.0;
        int ps = i && ts.col[AH_TS_CLUTCH][i - 1] == AH_CLUTCH_SLIPPING;
        int pb = i && ts.col[AH_TS_FORCE_BRAKE][i - 1] > 1.0;
        runs_slip += s && !ps;
        runs_brake += b && !pb;
    }
    assert_int_equal(overlay_slip, runs_slip);
    assert_int_equal(overlay_brake, runs_brake);
    assert_true(runs_brake > 0 && runs_slip > 0);

    /* operating points: every marker is a step of its mode, at its speed and torque */
    size_t markers = 0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (!ends_with(r->path, "/operating_points.png") || r->d.kind != AH_DRAW_POINTS) continue;
        for (size_t m = 0; m < r->d.n; m++, markers++) {
            int hit = 0;
            for (size_t j = 0; j < ts.n && !hit; j++)
                hit = r->x[m] == ts.col[AH_TS_ENGINE_SPEED][j] * (1.0 / AH_RPM) &&
                      r->y[m] == ts.col[AH_TS_ENGINE_TORQUE][j];
            if (!hit)
                fail_msg("operating point %zu (%g rpm, %g N m) is no step of the run", m, r->x[m],
                         r->y[m]);
        }
    }
    assert_true(markers > 50);
    /* The envelopes span the tank pressures the points were taken at: every step of a
     * pneumatic mode whose torque was delivered exactly lies inside its mode's drawn band
     * (the lower and upper LINE of its ENVELOPE series, interpolated at the step's speed;
     * 1 N m for the chords between the 61 grid speeds).  Broke: the envelopes were drawn at
     * the run's mean tank pressure (0.74 MPa), under pump steps taken at up to 2.24 MPa
     * whose braking torque lay above the pump's upper line. */
    {
        static const int enveloped[] = {AH_MODE_CUTOFF, AH_MODE_CONVENTIONAL, AH_MODE_MOTOR,
                                        AH_MODE_PUMP, AH_MODE_SUPERCHARGE, AH_MODE_UNDERCHARGE};
        int used[AH_MODE_COUNT] = {0};
        for (size_t j = 0; j < ts.n; j++) used[(int)ts.col[AH_TS_MODE][j]] = 1;
        size_t series = 0, checked = 0;
        for (int m = 0; m < AH_MODE_COUNT; m++) {
            int has = 0;
            for (size_t q = 0; q < sizeof enveloped / sizeof enveloped[0]; q++) has |= enveloped[q] == m;
            if (!used[m] || !has) continue;
            size_t s = series++;
            if (m != AH_MODE_MOTOR && m != AH_MODE_PUMP && m != AH_MODE_UNDERCHARGE) continue;
            const rec *lo = NULL, *hi = NULL;
            for (size_t i = 0; i < C.n; i++) {
                const rec *r = &C.r[i];
                if (!ends_with(r->path, "/operating_points.png") || r->d.kind != AH_DRAW_LINE ||
                    r->d.series != s)
                    continue;
                if (!lo) lo = r;
                else if (!hi) hi = r;
            }
            assert_true(lo && hi && lo->d.n == hi->d.n && lo->d.n >= 2);
            for (size_t j = 0; j < ts.n; j++) {
                if ((int)ts.col[AH_TS_MODE][j] != m || ts.col[AH_TS_FIT][j] != AH_FIT_EXACT)
                    continue;
                double w = ts.col[AH_TS_ENGINE_SPEED][j] / AH_RPM, T = ts.col[AH_TS_ENGINE_TORQUE][j];
                size_t g = 0;
                while (g + 2 < lo->d.n && lo->x[g + 1] < w) g++;
                if (w < lo->x[0] || w > lo->x[lo->d.n - 1]) continue;
                double f = (w - lo->x[g]) / (lo->x[g + 1] - lo->x[g]);
                double tl = lo->y[g] + f * (lo->y[g + 1] - lo->y[g]);
                double th = hi->y[g] + f * (hi->y[g + 1] - hi->y[g]);
                if (!(T >= tl - 1.0 && T <= th + 1.0))
                    fail_msg("%s step at t = %g s (%.0f rpm, %.2f N m, %.3g MPa) is outside the "
                             "drawn band %.2f..%.2f N m",
                             ah_mode_name((ah_mode)m), ts.col[AH_TS_TIME][j], w, T,
                             ts.col[AH_TS_TANK_PRESSURE][j] * 1e-6, tl, th);
                checked++;
            }
        }
        assert_true(checked > 500);
    }
    ah_timeseries_free(&ts);
    cap_free(&C);
}

static void test_report_conventional_no_tank(void **state)
{
    (void)state;
    char dir[300], scen[400];
    snprintf(dir, sizeof dir, "%s/conv", tmp);
    snprintf(scen, sizeof scen, "%s/scenarios/paper_conventional.lua", AH_TEST_SOURCE_DIR);
    RUN(scen, "--report", dir, "--json");
    expect_ok();
    /* stdout stays JSON; the report's line goes to stderr */
    assert_int_equal(R.out[0], '{');
    assert_non_null(strstr(R.err, "Report written to"));
    ah_report_run runs[1];
    ah_sim_summary sums[1];
    runs_for_list(runs, sums, 1, (const char *const[]){"paper_conventional"}, (const int[]){0});
    check_report_dir(dir, runs, 1);
    char path[400];
    snprintf(path, sizeof path, "%s/tank.png", dir);
    assert_int_not_equal(access(path, F_OK), 0); /* no tank, no Figure 10 */
    snprintf(path, sizeof path, "%s/report.html", dir);
    char *html = read_all(path, NULL);
    assert_non_null(strstr(html, "no air tank"));
    free(html);
    /* the summary is the one --json printed, plus its provenance */
    snprintf(path, sizeof path, "%s/summary.json", dir);
    char *js = read_all(path, NULL);
    json_error_t je;
    json_t *rep = json_loads(js, 0, &je), *printed = json_loads(R.out, 0, &je);
    assert_true(rep && printed);
    json_t *prov = json_object_get(rep, "provenance");
    assert_non_null(prov);
    assert_string_equal(json_string_value(json_object_get(prov, "version")), "0.1.0");
    assert_non_null(strstr(json_string_value(json_object_get(prov, "command_line")),
                           "airhybrid run "));
    const char *date = json_string_value(json_object_get(prov, "date"));
    assert_true(date && strlen(date) == 20 && date[10] == 'T' && date[19] == 'Z');
    json_t *sc0 = json_array_get(json_object_get(prov, "scenarios"), 0);
    assert_string_equal(json_string_value(json_object_get(sc0, "file")), scen);
    /* the scenario's fingerprint, from the file's bytes */
    size_t sl;
    char *sbytes = read_all(scen, &sl), hex[65];
    ah_sha256_hex(sbytes, sl, hex);
    free(sbytes);
    assert_string_equal(json_string_value(json_object_get(sc0, "sha256")), hex);
    json_object_del(rep, "provenance");
    assert_true(json_equal(rep, printed));
    json_decref(rep);
    json_decref(printed);
    free(js);
}

/* ---- the default job: the comparison ----------------------------------------------------- */

static void test_default_comparison(void **state)
{
    (void)state;
    char dir[300], cwd[1024];
    snprintf(dir, sizeof dir, "%s/default", tmp);
    assert_int_equal(mkdir(dir, 0777), 0);
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_int_equal(chdir(dir), 0);
    ah_report_set_trace(cap_fn, &C);
    run(ah_cmd_run, (const char *const[]){"run", NULL});
    ah_report_set_trace(NULL, NULL);
    assert_int_equal(chdir(cwd), 0);
    expect_ok();
    assert_true(ends_with(R.out, "\nReport written to " AH_REPORT_DEFAULT_DIR "/report.html\n"));

    char rdir[400];
    snprintf(rdir, sizeof rdir, "%s/" AH_REPORT_DEFAULT_DIR, dir);
    ah_report_run runs[2];
    ah_sim_summary sums[2];
    runs_for_list(runs, sums, 2, (const char *const[]){"paper_conventional", "paper_hybrid"},
                  (const int[]){0, 1});
    check_report_dir(rdir, runs, 2);

    /* both fuel curves on one Figure 11, each equal to its CSV */
    static const char *const csv[2] = {"timeseries_paper_conventional.csv",
                                       "timeseries_paper_hybrid.csv"};
    double fuel_end[2];
    for (size_t k = 0; k < 2; k++) {
        char path[600];
        snprintf(path, sizeof path, "%s/%s", rdir, csv[k]);
        ah_timeseries ts = read_csv(path);
        /* the later run is drawn first (wide, grey), the first on top */
        check_line(&C, "/fuel.png", 0, 1 - k, ts.col[AH_TS_TIME], ts.col[AH_TS_FUEL_MASS],
                   ts.n, 1e3);
        fuel_end[k] = ts.col[AH_TS_FUEL_MASS][ts.n - 1];
        /* both mode bands: panel 1 the conventional car's, panel 2 the hybrid's */
        size_t next = 0;
        for (size_t i = 0; i < C.n; i++) {
            const rec *r = &C.r[i];
            if (!ends_with(r->path, "/modes.png") || r->d.kind != AH_DRAW_FILL ||
                r->d.panel != 1 + k || r->d.series != 0)
                continue;
            assert_int_equal(r->d.index, next);
            while (next < ts.n && ts.col[AH_TS_MODE][next] == r->d.category)
                next++;
        }
        assert_int_equal(next, ts.n);
        ah_timeseries_free(&ts);
    }
    assert_true(fuel_end[1] < fuel_end[0]); /* the hybrid saves fuel */
    /* both balances side by side, with the saving */
    char path[600];
    snprintf(path, sizeof path, "%s/report.html", rdir);
    char *html = read_all(path, NULL);
    assert_non_null(strstr(html, "<th>paper_conventional</th><th>paper_hybrid</th>"));
    assert_non_null(strstr(html, "Fuel saving of paper_hybrid against paper_conventional"));
    assert_non_null(strstr(html, "charge-sustaining"));
    /* the table's numbers are the text table's: each row of the terminal's table appears as
     * the same cells */
    char *line = strstr(R.out, "  Total energy consumed (MJ)");
    assert_non_null(line);
    char a[32], b[32], d[32];
    assert_int_equal(sscanf(line + 28, "%31s %31s %31s", a, b, d), 3);
    char row[200];
    snprintf(row, sizeof row,
             "<td>Total energy consumed (MJ)</td><td>%s</td><td>%s</td><td>%s</td>", a, b, d);
    assert_non_null(strstr(html, row));
    /* the paper's Tables IV and V beside ours, as the terminal shows them: the paper's cells
     * are its printed values (Table IV: 26.4 MJ, 2.10 MJ, 0.92 kJ, 4.19 kJ, 7.96 %; Table V:
     * 22.4 MJ, 2.10 MJ, 0.46 kJ recovered, 9.38 %; a dash where a table has no row), ours
     * the runs' (the fuel energy, as the terminal's table has it) */
    static const struct {
        const char *label, *unit, *table4, *table5;
    } paper[] = {
        {"Total energy consumed", "MJ", "26.4", "22.4"},
        {"Total mechanical energy provided", "MJ", "2.1", "2.1"},
        {"Total braking energy", "kJ", "0.92", "&ndash;"},
        {"Total clutch slipping energy", "kJ", "4.19", "&ndash;"},
        {"Braking energy recovered", "kJ", "&ndash;", "0.46"},
        {"Global driving cycle efficiency", "%", "7.96", "9.38"},
    };
    assert_non_null(strstr(html, "<h2>Beside the paper (Tables IV and V)</h2>"));
    for (size_t i = 0; i < sizeof paper / sizeof paper[0]; i++) {
        char head[160];
        snprintf(head, sizeof head, "<tr><td>%s</td><td>%s</td><td>", paper[i].label,
                 paper[i].unit);
        const char *r = strstr(html, head);
        if (!r) fail_msg("report.html has no row %s", head);
        char c[4][32]; /* paper IV, ours, paper V, ours */
        if (sscanf(r + strlen(head), "%31[^<]</td><td>%31[^<]</td><td>%31[^<]</td><td>%31[^<]",
                   c[0], c[1], c[2], c[3]) != 4)
            fail_msg("row %s: %.200s", paper[i].label, r);
        assert_string_equal(c[0], paper[i].table4);
        assert_string_equal(c[2], paper[i].table5);
        if (i == 0) { /* ours: the terminal table's conventional and hybrid fuel energy */
            assert_string_equal(c[1], a);
            assert_string_equal(c[3], b);
        }
    }
    free(html);
    cap_free(&C);

    /* --no-report: no directory */
    snprintf(dir, sizeof dir, "%s/none", tmp);
    assert_int_equal(mkdir(dir, 0777), 0);
    assert_int_equal(chdir(dir), 0);
    run(ah_cmd_run, (const char *const[]){"run", "--no-report", NULL});
    assert_int_equal(chdir(cwd), 0);
    expect_ok();
    assert_null(strstr(R.out, "Report written"));
    snprintf(path, sizeof path, "%s/" AH_REPORT_DEFAULT_DIR, dir);
    assert_int_not_equal(access(path, F_OK), 0);
}

/* An unwritable directory is refused before any simulation: nothing is printed but the
 * error. */
static void test_report_unwritable(void **state)
{
    (void)state;
    char file[300], dir[400], scen[400];
    snprintf(file, sizeof file, "%s/plain_file", tmp);
    FILE *f = fopen(file, "w");
    assert_non_null(f);
    fclose(f);
    snprintf(dir, sizeof dir, "%s/sub", file); /* a directory under a file */
    snprintf(scen, sizeof scen, "%s/scenarios/paper_hybrid.lua", AH_TEST_SOURCE_DIR);
    RUN(scen, "--report", dir);
    assert_int_equal(R.rc, 2);
    assert_string_equal(R.out, "");
    assert_non_null(strstr(R.err, "cannot create the report directory"));
    assert_non_null(strstr(R.err, "Not a directory"));
    RUN(scen, "--report", file);
    assert_int_equal(R.rc, 2);
    assert_string_equal(R.out, "");
    assert_non_null(strstr(R.err, "is not a directory"));
    RUN(scen, scen, scen, scen, scen, scen, scen, scen, scen, "--report", tmp);
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "--report shows one scenario or compares up to 8; 9 given"));
    RUN("--report", tmp, "--no-report");
    assert_int_equal(R.rc, 2);
}

/* ---- replaced whole or not at all (issue 11 item 7) --------------------------------------- */

typedef struct {
    char name[256];
    char *bytes;
    size_t len;
} snap_file;

/* Every file of dir, sorted by name (readdir order is arbitrary). */
static size_t snapshot(const char *dir, snap_file *out, size_t max)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    size_t n = 0;
    while ((e = readdir(d)) && n < max) {
        if (e->d_name[0] == '.') continue;
        char p[600];
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        snprintf(out[n].name, sizeof out[n].name, "%s", e->d_name);
        out[n].bytes = read_all(p, &out[n].len);
        n++;
    }
    closedir(d);
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++)
            if (strcmp(out[j].name, out[i].name) < 0) {
                snap_file t = out[i];
                out[i] = out[j];
                out[j] = t;
            }
    return n;
}

static void snap_free(snap_file *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        free(s[i].bytes);
}

static void expect_same(const char *dir, const snap_file *was, size_t n, const char *after)
{
    snap_file now[64];
    size_t m = snapshot(dir, now, 64);
    if (m != n) fail_msg("after %s the report holds %zu files, not %zu", after, m, n);
    for (size_t i = 0; i < n; i++)
        if (strcmp(now[i].name, was[i].name) || now[i].len != was[i].len ||
            memcmp(now[i].bytes, was[i].bytes, was[i].len))
            fail_msg("after %s %s changed", after, was[i].name);
    snap_free(now, m);
}

/* Nothing but the report directory itself in its parent: no DIR.tmpXXXXXX, no DIR.old. */
static void expect_no_siblings(const char *parent, const char *name)
{
    DIR *d = opendir(parent);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d)))
        if (strncmp(e->d_name, name, strlen(name)) == 0 && strcmp(e->d_name, name) != 0)
            fail_msg("%s left behind in %s", e->d_name, parent);
    closedir(d);
}

static void test_report_atomic(void **state)
{
    (void)state;
    char parent[300], dir[400], scen[400], failing[400];
    snprintf(parent, sizeof parent, "%s/atomic", tmp);
    assert_int_equal(mkdir(parent, 0777), 0);
    snprintf(dir, sizeof dir, "%s/rep", parent);
    snprintf(scen, sizeof scen, "%s/scenarios/paper_hybrid.lua", AH_TEST_SOURCE_DIR);
    RUN(scen, "--report", dir);
    expect_ok();
    snap_file first[64];
    size_t n = snapshot(dir, first, 64);
    assert_true(n >= 12);

    /* a run that fails part-way through the simulation */
    snprintf(failing, sizeof failing, "%s/fails.lua", parent);
    FILE *f = fopen(failing, "w");
    assert_non_null(f);
    fprintf(f, "local s = dofile(\"%s\")\n"
               "s.strategy = function(st) if st.step == 500 then error(\"stop here\") end "
               "return \"off\", 1 end\nreturn s\n",
            scen);
    fclose(f);
    RUN("--trust", failing, "--report", dir);
    assert_int_equal(R.rc, 1);
    expect_same(dir, first, n, "a failed simulation");
    expect_no_siblings(parent, "rep");

    /* a run whose writing fails half-way (a full disk: the file size limit, EFBIG) */
    struct rlimit old, lim;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    lim = old;
    lim.rlim_cur = 1 << 20; /* the time series (4 MB) cannot be written */
    void (*old_handler)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    RUN(scen, "--report", dir, "--dt", "0.05");
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, old_handler);
    assert_int_equal(R.rc, 1);
    assert_non_null(strstr(R.err, "could not be written")); /* streamed into the new report */
    expect_same(dir, first, n, "a failed write");
    expect_no_siblings(parent, "rep");

    /* a directory with anything but a report's files is never replaced */
    char other[400], keep[500];
    snprintf(other, sizeof other, "%s/mine", parent);
    assert_int_equal(mkdir(other, 0777), 0);
    snprintf(keep, sizeof keep, "%s/notes.txt", other);
    f = fopen(keep, "w");
    fclose(f);
    RUN(scen, "--report", other);
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "holds 'notes.txt', which is not a report's file"));
    assert_int_equal(access(keep, F_OK), 0);

    /* two runs at once into one directory: each swaps in a whole report, never a mix (the
     * summary's step count is the CSV's row count; the 0.2 s run has half the rows) */
    pid_t pid[2];
    static const char *const dts[2] = {"0.1", "0.2"};
    for (int k = 0; k < 2; k++) {
        fflush(NULL);
        pid[k] = fork();
        assert_true(pid[k] >= 0);
        if (pid[k] == 0) {
            int dn = open("/dev/null", O_WRONLY);
            dup2(dn, 1);
            dup2(dn, 2);
            char *args[] = {(char *)"run", scen, (char *)"--report", dir, (char *)"--dt",
                            (char *)dts[k], NULL};
            _exit(ah_cmd_run(6, args));
        }
    }
    for (int k = 0; k < 2; k++) {
        int st;
        assert_int_equal(waitpid(pid[k], &st, 0), pid[k]);
        assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    }
    expect_no_siblings(parent, "rep");
    char path[600];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    char *js = read_all(path, NULL);
    json_error_t je;
    json_t *j = json_loads(js, 0, &je);
    assert_non_null(j);
    long steps = (long)json_integer_value(json_object_get(j, "steps"));
    json_decref(j);
    free(js);
    snprintf(path, sizeof path, "%s/timeseries.csv", dir);
    ah_timeseries ts = read_csv(path);
    assert_true(steps == 11800 || steps == 5900);
    assert_int_equal((long)ts.n, steps + 1); /* the initial state's row and one per step */
    ah_timeseries_free(&ts);
    snap_file last[64];
    size_t m = snapshot(dir, last, 64);
    assert_int_equal(m, n);
    snap_free(last, m);
    snap_free(first, n);
}

/* ---- the rows kept for the figures: memory flat for a long run (issue 11 item 9) --------- */

/* Two million rows of a synthetic run (a sine speed with one spike, modes switching every
 * 997 rows) through the keeper: it never holds more than AH_REPORT_KEEP_ROWS, passes every
 * row on, and keeps the run's ends, the spike and each group's extremes, derived here from
 * the same grid of groups. */
static long passed_on;
static ah_status count_row(void *ud, const ah_sim_row *r)
{
    (void)ud, (void)r;
    passed_on++;
    return AH_OK;
}

static void test_rows_kept_flat(void **state)
{
    (void)state;
    const size_t n = 2000000;
    ah_report_rows rr;
    memset(&rr, 0, sizeof rr);
    rr.next = count_row;
    passed_on = 0;
    size_t max_held = 0;
    double *speed = malloc(n * sizeof *speed);
    assert_non_null(speed);
    for (size_t i = 0; i < n; i++) {
        ah_sim_row r;
        memset(&r, 0, sizeof r);
        r.step = (int)i;
        r.t = 0.01 * (double)(i + 1);
        r.speed = speed[i] = 10.0 + 5.0 * sin(1e-4 * (double)i) + (i == 1234567 ? 30.0 : 0.0);
        r.mode = (i / 997) % 2 ? AH_MODE_CONVENTIONAL : AH_MODE_IDLE;
        assert_int_equal(ah_report_rows_add(&rr, &r), AH_OK);
        if (rr.n > max_held) max_held = rr.n;
    }
    assert_int_equal(passed_on, (long)n);
    assert_true(max_held <= AH_REPORT_KEEP_ROWS);
    assert_true(rr.cap == AH_REPORT_KEEP_ROWS);
    assert_true(rr.n > 2 * AH_REPORT_KEEP_GROUPS);
    assert_true(rr.group >= n / AH_REPORT_KEEP_GROUPS / 2);
    /* in time order, the first and last rows, the spike */
    assert_true(rr.rows[0].t == 0.01);
    assert_true(rr.rows[rr.n - 1].t == 0.01 * (double)n);
    int spike = 0;
    for (size_t i = 0; i < rr.n; i++) {
        if (i) assert_true(rr.rows[i].t > rr.rows[i - 1].t);
        spike |= rr.rows[i].speed == speed[1234567];
    }
    assert_true(spike);
    /* each group of the final grid keeps its lowest and highest speed */
    size_t g = rr.group;
    for (size_t a = 0; a < n; a += g) {
        size_t b = a + g < n ? a + g : n;
        double lo = speed[a], hi = speed[a];
        for (size_t i = a; i < b; i++) {
            if (speed[i] < lo) lo = speed[i];
            if (speed[i] > hi) hi = speed[i];
        }
        int got_lo = 0, got_hi = 0;
        for (size_t i = 0; i < rr.n; i++) {
            size_t k = (size_t)rr.rows[i].step;
            if (k < a || k >= b) continue;
            got_lo |= rr.rows[i].speed == lo;
            got_hi |= rr.rows[i].speed == hi;
        }
        if (!got_lo || !got_hi) fail_msg("group at row %zu lost its extremes", a);
    }
    /* every mode change is kept: the row before and the row after it */
    for (size_t c = 997; c < n; c += 997) {
        int before = 0, after = 0;
        for (size_t i = 0; i < rr.n; i++) {
            before |= (size_t)rr.rows[i].step == c - 1;
            after |= (size_t)rr.rows[i].step == c;
        }
        if (!before || !after) fail_msg("the mode change at row %zu was lost", c);
    }
    ah_report_rows_free(&rr);
    free(speed);
}

/* ---- P-V diagrams -------------------------------------------------------------------------- */

static capture PVC;

static void pv_trace(void *ctx, const ah_draw *d)
{
    cap_fn(ctx, "pv", d);
}

/* Signed area of a closed polygon (counter-clockwise positive). */
static double shoelace(const double *x, const double *y, size_t n)
{
    double a = 0.0;
    for (size_t i = 0; i + 1 < n; i++)
        a += x[i] * y[i + 1] - x[i + 1] * y[i];
    a += x[n - 1] * y[0] - x[0] * y[n - 1];
    return 0.5 * a;
}

/* Draws one cycle through the dry run and returns the polyline of its series 0. */
static size_t pv_polyline(const ah_cycle *cy, int log_axes, double **x, double **y,
                          ah_report_pv *pv)
{
    ah_report_pv_curve cv = {cy, "test", NULL, 0};
    if (ah_report_pv_build(pv, &cv, 1, log_axes, "test", err, sizeof err))
        fail_msg("pv build: %s", err);
    pv->fig.trace = pv_trace;
    pv->fig.trace_ctx = &PVC;
    if (ah_plot_layout(&pv->fig, err, sizeof err)) fail_msg("pv layout: %s", err);
    return line_of(&PVC, "pv", 0, 0, x, y);
}

static void test_pv_area_every_mode(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
    /* a setting per mode that runs at both tank pressures, besides the defaults */
    struct {
        ah_mode mode;
        double open, close, intake_close, intake_pressure;
    } cases[] = {
        {AH_MODE_MOTOR, NAN, NAN, NAN, NAN},         {AH_MODE_MOTOR, NAN, 6e-4, NAN, NAN},
        {AH_MODE_PUMP, NAN, NAN, NAN, NAN},          {AH_MODE_PUMP, NAN, NAN, 1.9e-3, NAN},
        {AH_MODE_PUMP, 9e-4, 2.3e-4, NAN, NAN},      {AH_MODE_SUPERCHARGE, NAN, NAN, NAN, NAN},
        {AH_MODE_SUPERCHARGE, -1.08, NAN, NAN, NAN}, /* 8 % before compression reaches p_t */
        {AH_MODE_UNDERCHARGE, NAN, NAN, NAN, NAN},   {AH_MODE_UNDERCHARGE, NAN, 2.3e-4, NAN, NAN},
        {AH_MODE_CONVENTIONAL, NAN, NAN, NAN, NAN},  {AH_MODE_CONVENTIONAL, NAN, NAN, NAN, 0.04e6},
        {AH_MODE_CUTOFF, NAN, NAN, NAN, NAN},
    };
    const double pts[2] = {1.0e6, 2.0e6};
    int modes_seen[AH_MODE_COUNT] = {0};
    double worst = 0.0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++)
        for (int k = 0; k < 2; k++) {
            ah_controls ctl;
            ah_controls_default(&ctl);
            /* a negative opening: that factor times V_10, where compression reaches p_t */
            ctl.charging_open = cases[c].open < 0.0 ? -cases[c].open * e.v_max *
                                                          pow(e.intake_pressure / pts[k], 1.0 / 1.4)
                                                    : cases[c].open;
            ctl.charging_close = cases[c].close;
            ctl.intake_close = cases[c].intake_close;
            ctl.intake_pressure = cases[c].intake_pressure;
            ah_cycle cy;
            ah_reservoir tank = {pts[k], 300.0};
            if (ah_cycle_eval(&e, cases[c].mode, tank, &ctl, &cy, err, sizeof err))
                fail_msg("%s case %zu at %g Pa: %s", ah_mode_name(cases[c].mode), c, pts[k], err);
            ah_report_pv pv;
            double *x, *y;
            size_t n = pv_polyline(&cy, 0, &x, &y, &pv);
            assert_true(n > 100);
            /* closed: it ends where it starts */
            assert_true(x[0] == x[n - 1] && y[0] == y[n - 1]);
            /* clockwise encloses positive work: W = -(signed area), cm^3 x MPa = J */
            double w = -shoelace(x, y, n);
            if (fabs(w - cy.work) > worst * fabs(cy.work))
                worst = fabs(w - cy.work) / fabs(cy.work);
            if (!(fabs(w - cy.work) <= 0.005 * fabs(cy.work)))
                fail_msg("%s case %zu at p_t = %g Pa: drawn area %.6g J, cycle work %.6g J",
                         ah_mode_name(cases[c].mode), c, pts[k], w, cy.work);
            /* the state points are drawn and labelled as in the paper */
            size_t labels = 0;
            for (size_t i = 0; i < PVC.n; i++)
                if (PVC.r[i].d.kind == AH_DRAW_TEXT) {
                    int known = 0;
                    for (int j = 0; j < cy.n_points && !known; j++)
                        known = strncmp(PVC.r[i].text, cy.points[j].label,
                                        strlen(cy.points[j].label)) == 0;
                    assert_true(known);
                    labels++;
                }
            assert_true(labels >= 3);
            free(x);
            free(y);
            cap_free(&PVC);
            ah_report_pv_free(&pv);

            /* log axes: no V = 0 vertex reaches PLplot (it would be -inf), and the title
             * says which points were left out */
            n = pv_polyline(&cy, 1, &x, &y, &pv);
            for (size_t i = 0; i < n; i++)
                assert_true(isfinite(x[i]) && isfinite(y[i]));
            int four = cy.revolutions == 2;
            assert_int_equal(pv.dropped_zero, four);
            if (four) assert_non_null(strstr(pv.title, "7', 8' at V = 0 not drawn"));
            free(x);
            free(y);
            cap_free(&PVC);
            ah_report_pv_free(&pv);
            modes_seen[cases[c].mode] = 1;
        }
    for (int m = AH_MODE_CUTOFF; m < AH_MODE_COUNT; m++)
        assert_true(modes_seen[m]);
    print_message("largest relative difference of drawn area and cycle work: %.2g\n", worst);
}

static void test_pv_command(void **state)
{
    (void)state;
    char out[300];
    snprintf(out, sizeof out, "%s/fig2.png", tmp);
    ah_report_set_trace(cap_fn, &C);
    PV("motor", "--charging-close", "2.5e-4,4e-4,1e-3", "--out", out);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    unsigned long w, h;
    png_size(out, &w, &h);
    assert_int_equal(w, 1000);
    assert_int_equal(h, 700);
    assert_non_null(strstr(R.out, "3 cycles of the motor mode"));
    /* three closed curves (series 0, 2, 4), the later ones enclosing more work */
    double prev = 0.0;
    for (size_t k = 0; k < 3; k++) {
        double *x, *y;
        size_t n = line_of(&C, "/fig2.png", 0, 2 * k, &x, &y);
        assert_true(n > 100);
        double wk = -shoelace(x, y, n);
        assert_true(wk > prev);
        prev = wk;
        free(x);
        free(y);
    }
    /* Every point label reads as its own point's: the text's reference (its end nearest the
     * point) is nearer, in pixels, to the marker it labels than to any other marker.  Broke:
     * point 4 of the smallest charge (0.09 MPa) was labelled above itself, next to 5 at
     * 0.11 MPa, 8 pixels higher. */
    double wx[2] = {0}, wy[2] = {0}, cols = 0.0, rows = 0.0;
    for (size_t i = 0; i < C.n; i++)
        if (ends_with(C.r[i].path, "/fig2.png") && C.r[i].d.kind == AH_DRAW_WINDOW) {
            memcpy(wx, C.r[i].x, sizeof wx);
            memcpy(wy, C.r[i].y, sizeof wy);
            cols = C.r[i].d.columns;
            rows = C.r[i].d.rows;
        }
    assert_true(cols > 100.0 && rows > 100.0);
    double sx = cols / (wx[1] - wx[0]), sy = rows / (wy[1] - wy[0]); /* pixels per unit */
    size_t labels = 0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *t = &C.r[i];
        if (!ends_with(t->path, "/fig2.png") || t->d.kind != AH_DRAW_TEXT) continue;
        double tx = t->x[0] * sx, ty = t->y[0] * sy, ox = NAN, oy = NAN, other = INFINITY;
        for (size_t j = 0; j < C.n; j++) {
            const rec *m = &C.r[j];
            if (ends_with(m->path, "/fig2.png") && m->d.kind == AH_DRAW_POINTS &&
                m->d.series == t->d.series) {
                ox = m->x[t->d.index] * sx;
                oy = m->y[t->d.index] * sy;
            }
        }
        assert_true(isfinite(ox) && isfinite(oy));
        for (size_t j = 0; j < C.n; j++) {
            const rec *m = &C.r[j];
            if (!ends_with(m->path, "/fig2.png") || m->d.kind != AH_DRAW_POINTS) continue;
            for (size_t k = 0; k < m->d.n; k++) {
                double mx = m->x[k] * sx, my = m->y[k] * sy;
                /* its own marker, or another cycle's on the very same state */
                if (hypot(mx - ox, my - oy) < 0.5) continue;
                double d = hypot(tx - mx, ty - my);
                if (d < other) other = d;
            }
        }
        double own = hypot(tx - ox, ty - oy);
        labels++;
        if (!(own < other))
            fail_msg("label \"%s\" is %.1f px from its point but %.1f px from another", t->text,
                     own, other);
    }
    assert_true(labels >= 8);
    /* The legend gives each setting in the units of the volume axis, cm^3, as drawn
     * ("SETTING: W = ... J"): the options' 2.5e-4, 4e-4 and 1e-3 m^3 are 250, 400 and
     * 1000 cm^3 (x 1e6 cm^3 per m^3).  Broke: the legends read "0.00025 m³" beside an axis in
     * cm^3 (fixed by hand in f062965, no test held it). */
    static const char *const want_legend[] = {"charging-close 250 cm³",
                                              "charging-close 400 cm³",
                                              "charging-close 1000 cm³"};
    size_t entries = 0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (!ends_with(r->path, "/fig2.png") || r->d.kind != AH_DRAW_LEGEND) continue;
        assert_true(r->d.index == entries && entries < 3);
        /* "SETTING: W = ... J", the setting as the axis reads it */
        char setting[AH_PLOT_MAX_TEXT + 1];
        snprintf(setting, sizeof setting, "%.*s", (int)strcspn(r->text, ":"), r->text);
        assert_string_equal(setting, want_legend[entries]);
        entries++;
    }
    assert_int_equal(entries, 3);
    cap_free(&C);
    /* Figure 5 on log axes, with the atmospheric cycle; V_m has its own labelled tick (the
     * 1-2-5 numbers of a log axis from 200 to 2300 cm^3 skip it), at the least volume any
     * state point is drawn at */
    snprintf(out, sizeof out, "%s/fig5.svg", tmp);
    ah_report_set_trace(cap_fn, &C);
    PV("supercharge", "--charging-open", "2.8e-4", "--reference", "--log", "--out", out);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    check_svg(out);
    assert_non_null(strstr(R.out, "V = 0 points left out"));
    double vmin = INFINITY;
    const rec *tick = NULL;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (r->d.kind == AH_DRAW_POINTS)
            for (size_t k = 0; k < r->d.n; k++)
                if (r->x[k] < vmin) vmin = r->x[k];
        if (r->d.kind == AH_DRAW_TICK) tick = r;
    }
    assert_non_null(tick);
    assert_int_equal(tick->d.index, 0); /* on the x axis */
    assert_true(fabs(tick->x[0] - vmin) < 1e-12);
    char want[32];
    snprintf(want, sizeof want, "V_m %.0f", pow(10.0, vmin));
    assert_string_equal(tick->text, want);
    cap_free(&C);
    /* errors */
    PV("motor");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "needs --out"));
    PV("motor", "--reference", "--out", out);
    assert_int_equal(R.rc, 2);
    PV("motor", "--lgo", "--out", out);
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "did you mean --log?"));
    PV("supercharge", "--charging-open", "1.2e-3", "--out", out);
    assert_int_equal(R.rc, 1);
    assert_non_null(strstr(R.err, "peak_pressure_limit"));
    snprintf(out, sizeof out, "%s/plain_file/x.png", tmp);
    PV("motor", "--out", out);
    assert_int_equal(R.rc, 1);
    PV("motor", "--help");
    expect_ok();
    assert_non_null(strstr(R.out, "usage: airhybrid pv MODE"));
}

/* ---- map --plot -------------------------------------------------------------------------- */

static void test_map_plot(void **state)
{
    (void)state;
    MAP("pump", "--tank-pressure", "2e5:2e6:10", "--charging-close", "2.3e-4,2.4e-4");
    expect_ok();
    char *plain = strdup(R.out);
    char out[300];
    snprintf(out, sizeof out, "%s/map.svg", tmp);
    ah_report_set_trace(cap_fn, &C);
    MAP("pump", "--tank-pressure", "2e5:2e6:10", "--charging-close", "2.3e-4,2.4e-4", "--plot",
        out);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    assert_string_equal(R.out, plain); /* the table is unchanged */
    check_svg(out);
    /* the top panel draws the CSV's specific mass (kg/J) in g/kJ, the bottom its IMEP in bar */
    const char *p = strchr(plain, '\n') + 1;
    for (size_t s = 0; s < 2; s++) {
        double *x, *y, *xi, *yi;
        size_t n = line_of(&C, "/map.svg", 0, s, &x, &y);
        size_t ni = line_of(&C, "/map.svg", 1, s, &xi, &yi);
        assert_int_equal(n, 10);
        assert_int_equal(ni, 10);
        for (size_t i = 0; i < n; i++) {
            double pt, work, imep, tm, fuel, zeta;
            const char *c = strchr(p, ',');
            assert_int_equal(
                sscanf(c, ",%lf,%lf,%lf,%lf,%lf,%lf", &pt, &work, &imep, &tm, &fuel, &zeta), 6);
            /* the CSV has 12 digits: compare at that precision */
            assert_rel(x[i], pt * 1e-6, 1e-11);
            assert_rel(y[i], zeta * 1e6, 1e-11);
            assert_rel(yi[i], imep * 1e-5, 1e-11);
            p = strchr(p, '\n') + 1;
        }
        free(x);
        free(y);
        free(xi);
        free(yi);
    }
    free(plain);
    cap_free(&C);
    /* gaps where the mode cannot run; a bad path fails before the table */
    snprintf(out, sizeof out, "%s/map2.png", tmp);
    MAP("undercharge", "--tank-pressure", "1e6:5e6:9", "--plot", out);
    expect_ok();
    unsigned long w, h;
    png_size(out, &w, &h);
    assert_int_equal(h, 700);
    snprintf(out, sizeof out, "%s/plain_file/m.png", tmp);
    MAP("motor", "--tank-pressure", "1e6:2e6:3", "--plot", out);
    assert_int_equal(R.rc, 1);
    assert_string_equal(R.out, "");
    MAP("motor", "--tank-pressure", "1e6:2e6:3", "--plto", out);
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "did you mean --plot?"));
}

/* ---- plot.c regressions found by these figures -------------------------------------------- */

/* What broke: `map undercharge --plot` with its default setting (no tank charging) draws an
 * efficiency that is constant up to round-off; the window was then a few ulps wide and
 * PLplot's grid loop never ended.  Such a span now opens like an exactly constant one, and a
 * fixed range that narrow is refused. */
static void test_plot_nearly_constant(void **state)
{
    (void)state;
    double x[4] = {0, 1, 2, 3}, y[4] = {0.4643036874, 0.4643036874, 0.4643036874, 0.4643036874};
    y[1] = nextafter(y[1], 1.0);
    y[3] = nextafter(y[3], 0.0);
    ah_series s = {.kind = AH_SERIES_LINE, .label = "eta", .n = 4, .x = x, .y = y};
    ah_panel pa = {.x = {.quantity = "x"},
                   .y = {.quantity = "eta", .unit = "%", .scale = 100.0},
                   .series = &s,
                   .n_series = 1};
    ah_figure f = {.panels = &pa, .n_panels = 1, .trace = pv_trace, .trace_ctx = &PVC};
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_OK);
    const rec *w = NULL;
    for (size_t i = 0; i < PVC.n && !w; i++)
        if (PVC.r[i].d.kind == AH_DRAW_WINDOW) w = &PVC.r[i];
    assert_non_null(w);
    assert_true(w->y[1] - w->y[0] > 1.0); /* +-10 % of 46.4 % */
    cap_free(&PVC);
    f.trace = NULL;
    char out[300];
    snprintf(out, sizeof out, "%s/flat.png", tmp);
    assert_int_equal(ah_plot_write(&f, out, err, sizeof err), AH_OK);
    pa.y.min = 46.43036874;
    pa.y.max = nextafter(pa.y.min, 100.0);
    assert_int_equal(ah_plot_layout(&f, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "narrower than the drawing can resolve"));
}

/* ---- fixtures --------------------------------------------------------------------------- */

static int setup(void **state)
{
    (void)state;
    snprintf(tmp, sizeof tmp, "/tmp/ah_report_test.XXXXXX");
    if (!mkdtemp(tmp)) return -1;
    char file[300];
    snprintf(file, sizeof file, "%s/plain_file", tmp);
    FILE *f = fopen(file, "w");
    if (!f) return -1;
    fclose(f);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    free(R.out);
    free(R.err);
    R.out = R.err = NULL;
    const char *keep = getenv("AH_REPORT_KEEP");
    if (keep && *keep && strcmp(keep, "0") != 0) {
        print_message("kept %s\n", tmp);
        return 0;
    }
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp);
    return system(cmd) == 0 ? 0 : -1;
}

/* ---- the figures of issue 13: histogram, energy audit, tank state, time window ------------------ */

/* The brake efficiency of conventional mode at (omega, torque) without the load solve: the
 * full four-stroke cycle (ah_load_apply, eqs 33-41 and 46-49 with friction eq 51) at intake
 * pressures bisected until it delivers the torque, then brake work over fuel heat per cycle
 * (two revolutions).  NAN when no intake pressure up to the engine's gives the torque. */
static double conventional_efficiency(const ah_load_model *lm, double omega, double torque)
{
    const ah_engine *e = lm->e;
    ah_reservoir tank = {e->intake_pressure, 300.0};
    double lo = e->throttle_min_pressure, hi = e->intake_pressure; /* the throttle's range */
    ah_controls c;
    ah_operating_point op;
    for (int it = 0; it < 200 && hi - lo > 1e-9 * hi; it++) {
        ah_controls_default(&c);
        c.intake_pressure = 0.5 * (lo + hi);
        if (ah_load_apply(lm, AH_MODE_CONVENTIONAL, omega, tank, &c, &op, err, sizeof err))
            return NAN;
        if (op.torque < torque) lo = c.intake_pressure;
        else hi = c.intake_pressure;
    }
    ah_controls_default(&c);
    c.intake_pressure = hi;
    if (ah_load_apply(lm, AH_MODE_CONVENTIONAL, omega, tank, &c, &op, err, sizeof err) ||
        fabs(op.torque - torque) > 1e-6 * (1.0 + fabs(torque)))
        return NAN;
    return torque * 4.0 * AH_PI / (op.fuel * e->lhv);
}

static void test_new_figures(void **state)
{
    (void)state;
    char dir[300], scen[400], path[400];
    snprintf(dir, sizeof dir, "%s/newfigs", tmp);
    snprintf(scen, sizeof scen, "%s/scenarios/paper_hybrid.lua", AH_TEST_SOURCE_DIR);
    ah_report_set_trace(cap_fn, &C);
    RUN(scen, "--report", dir, "--json", "--window", "200:400");
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    json_error_t je;
    json_t *js = json_loads(R.out, 0, &je);
    assert_non_null(js);
    snprintf(path, sizeof path, "%s/timeseries.csv", dir);
    ah_timeseries ts = read_csv(path);
    assert_true(ts.n > 1000);
    /* the run as the figures see it, rebuilt from the CSV */
    ah_sim_row *rows = calloc(ts.n, sizeof *rows);
    assert_non_null(rows);
    for (size_t i = 0; i < ts.n; i++) {
        rows[i].t = ts.col[AH_TS_TIME][i];
        rows[i].mode = (ah_mode)ts.col[AH_TS_MODE][i];
        rows[i].engine_speed = ts.col[AH_TS_ENGINE_SPEED][i];
        rows[i].engine_torque = ts.col[AH_TS_ENGINE_TORQUE][i];
        rows[i].tank_pressure = ts.col[AH_TS_TANK_PRESSURE][i];
        rows[i].tank_temperature = ts.col[AH_TS_TANK_TEMPERATURE][i];
        rows[i].tank_mass = ts.col[AH_TS_TANK_MASS][i];
    }
    ah_report_run hrun = {.name = "paper_hybrid", .rows = rows, .n_rows = ts.n,
                         .window_t0 = 200.0, .window_t1 = 400.0,
                         .tank_ambient_temperature = 300.0};
    ah_engine_defaults(&hrun.engine);
    double duration = json_real_value(json_object_get(js, "duration_s"));
    assert_true(fabs(duration - 1180.0) < 1e-9);

    /* histogram: the cells and the engine-off time sum to the cycle's duration, and each cell
     * holds the steps the test bins itself from the CSV (each row's step: the gap to the row
     * before, the first row's the next gap) */
    ah_report_hist *h = malloc(sizeof *h);
    assert_non_null(h);
    assert_int_equal(ah_report_histogram(&hrun, h), 1);
    double sum = h->off_time;
    for (int a = 0; a < h->nx; a++)
        for (int b = 0; b < h->ny; b++) sum += h->time[a][b];
    assert_true(fabs(sum - duration) < 1e-9 * duration);
    assert_true(fabs(h->total_time - duration) < 1e-9 * duration);
    assert_true(fabs(h->off_time - json_real_value(json_object_get(
                                        json_object_get(js, "time_in_mode_s"), "off"))) < 1e-6);
    static double mine[AH_REPORT_HIST_NX][AH_REPORT_HIST_NY];
    memset(mine, 0, sizeof mine);
    for (size_t i = 0; i < ts.n; i++) {
        if ((int)ts.col[AH_TS_MODE][i] == AH_MODE_OFF) continue;
        /* the first row is the initial state at t = 0: no time */
        double dt = i ? ts.col[AH_TS_TIME][i] - ts.col[AH_TS_TIME][i - 1] : 0.0;
        int a = (int)floor((ts.col[AH_TS_ENGINE_SPEED][i] - h->x0) / h->dx);
        int b = (int)floor((ts.col[AH_TS_ENGINE_TORQUE][i] - h->y0) / h->dy);
        if (a == h->nx) a--; /* the top edge belongs to the last cell */
        if (b == h->ny) b--;
        assert_true(a >= 0 && a < h->nx && b >= 0 && b < h->ny);
        mine[a][b] += dt;
    }
    size_t cells = 0;
    for (int a = 0; a < h->nx; a++)
        for (int b = 0; b < h->ny; b++) {
            assert_true(fabs(mine[a][b] - h->time[a][b]) < 1e-9);
            cells += h->time[a][b] > 0.0;
        }
    /* one rectangle drawn per occupied cell, at its edges (rpm, N m as drawn) */
    size_t rects = 0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (!ends_with(r->path, "/operating_histogram.png") || r->d.kind != AH_DRAW_FILL) continue;
        int a = (int)floor((r->x[0] * AH_RPM - h->x0) / h->dx + 0.5);
        int b = (int)floor((r->y[0] - h->y0) / h->dy + 0.5);
        assert_true(a >= 0 && a < h->nx && b >= 0 && b < h->ny && h->time[a][b] > 0.0);
        rects++;
    }
    assert_int_equal(rects, cells);
    free(h);

    /* energy audit: the sinks stacked on the right bar are the balance's terms, read from the
     * JSON by their own names, and sum to the fuel energy (the left bar) to the residual */
    static const char *const keys[AH_REPORT_ENERGY_KINDS] = {
        "combustion_loss_J", "exhaust_energy_J", "friction_work_J", "tank_energy_change_J",
        "tank_wall_heat_J", "clutch_slip_energy_J", "driveline_loss_J", "brake_energy_J",
        "rolling_energy_J", "aero_energy_J", "grade_energy_J", "kinetic_energy_change_J"};
    double fuel = json_real_value(json_object_get(js, "fuel_energy_J")), total = 0.0;
    assert_true(fuel > 1e7);
    double drawn[AH_REPORT_ENERGY_KINDS + 1] = {0};
    size_t nd = 0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (!ends_with(r->path, "/energy_audit.png") || r->d.kind != AH_DRAW_FILL) continue;
        assert_true(nd <= AH_REPORT_ENERGY_KINDS);
        /* y extent in MJ; a negative term is drawn below its bar's running bottom */
        double lo = r->y[0], hi = r->y[0];
        for (size_t k = 1; k < r->d.n; k++) {
            if (r->y[k] < lo) lo = r->y[k];
            if (r->y[k] > hi) hi = r->y[k];
        }
        drawn[r->d.index] = hi - lo;
        nd++;
    }
    assert_true(fabs(drawn[0] - fuel * 1e-6) < 1e-9 * fuel * 1e-6);
    for (size_t k = 0; k < AH_REPORT_ENERGY_KINDS; k++) {
        json_t *v = json_object_get(js, keys[k]);
        if (!v) fail_msg("summary has no %s", keys[k]);
        double e = json_real_value(v);
        total += e;
        /* a zero term (no grade, an adiabatic tank) has no rectangle */
        if (e != 0.0)
            assert_true(fabs(drawn[k + 1] - fabs(e) * 1e-6) < 1e-9 * fuel * 1e-6);
    }
    assert_true(fabs(total - fuel) < 1e-9 * fuel);

    /* tank state: the exergy of the first row (the car at rest, the tank untouched) and the
     * last one are the summary's initial and final tank exergy */
    double x0 = ah_report_tank_exergy(&hrun, &rows[0]),
           x1 = ah_report_tank_exergy(&hrun, &rows[ts.n - 1]);
    assert_true(fabs(x0 - json_real_value(json_object_get(js, "tank_initial_exergy_J"))) <
                1e-6 * x0);
    assert_true(fabs(x1 - json_real_value(json_object_get(js, "tank_final_exergy_J"))) <
                1e-6 * x1);

    /* efficiency map: every node above zero torque is the independent efficiency of its
     * (speed, torque) to 1e-6; every contour drawn lies on its level to the error of linear
     * interpolation across a cell (0.2 %-point; 0.09 found: the grid is finest at low torque,
     * where the efficiency bends most, and a uniform one missed by 0.8 there); the
     * levels are 5 %, 10 %, ... in the order drawn; the fired operating points drawn are the
     * rows that burnt fuel, none above the full-load torque of conventional mode */
    {
        ah_engine e = hrun.engine;
        assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
        ah_load_model lm;
        ah_load_model_init(&lm, &e);
        ah_report_effmap *map = malloc(sizeof *map);
        assert_non_null(map);
        assert_int_equal(ah_report_efficiency_map(&hrun, map), 1);
        assert_true(fabs(map->speed[0] - e.idle_speed) < 1e-9);
        double emax = 0.0;
        for (int a = 0; a < map->nx; a += 5)
            for (int b = 1; b < map->ny; b += 3) {
                double want = conventional_efficiency(&lm, map->speed[a], map->torque[a][b]);
                if (!(fabs(map->efficiency[a][b] - want) < 1e-6))
                    fail_msg("map at %g rpm, %g N m: %.9g, the full cycle gives %.9g",
                             map->speed[a] / AH_RPM, map->torque[a][b], map->efficiency[a][b],
                             want);
                if (want > emax) emax = want;
            }
        /* the ideal cycle at full load: well above 30 %, below the Otto limit 1 - 10^-0.4 */
        assert_true(emax > 0.30 && emax < 0.602);
        size_t segs[16] = {0}, points = 0;
        double worst = 0.0;
        for (size_t i = 0; i < C.n; i++) {
            const rec *r = &C.r[i];
            if (!ends_with(r->path, "/efficiency_map.png") || r->d.panel != 0) continue;
            if (r->d.kind == AH_DRAW_LINE && r->d.n == 2 && r->d.series < 16) {
                double level = 0.05 * (double)(r->d.series + 1);
                for (int q = 0; q < 2; q++) {
                    double eta = conventional_efficiency(&lm, r->x[q] * AH_RPM, r->y[q]);
                    if (fabs(eta - level) > worst) worst = fabs(eta - level);
                    if (!(fabs(eta - level) < 0.002))
                        fail_msg("contour %zu at %g rpm, %g N m: efficiency %g, not %g",
                                 r->d.series, r->x[q], r->y[q], eta, level);
                }
                segs[r->d.series]++;
            }
            if (r->d.kind == AH_DRAW_POINTS) {
                for (size_t k = 0; k < r->d.n; k++) {
                    ah_envelope env;
                    ah_reservoir tank = {e.intake_pressure, 300.0};
                    assert_int_equal(ah_load_envelope(&lm, AH_MODE_CONVENTIONAL,
                                                      r->x[k] * AH_RPM, tank, &env, err,
                                                      sizeof err),
                                     AH_OK);
                    if (!(r->y[k] <= env.torque_max + 1e-6))
                        fail_msg("a fired point at %g rpm, %g N m is above full load (%g N m)",
                                 r->x[k], r->y[k], env.torque_max);
                    /* a row that burnt fuel is at this point */
                    int found = 0;
                    for (size_t j = 0; j < ts.n && !found; j++)
                        found = ts.col[AH_TS_FUEL_RATE][j] > 0.0 &&
                                fabs(ts.col[AH_TS_ENGINE_SPEED][j] / AH_RPM - r->x[k]) < 1e-6 &&
                                fabs(ts.col[AH_TS_ENGINE_TORQUE][j] - r->y[k]) < 1e-6;
                    if (!found) fail_msg("no fired row at %g rpm, %g N m", r->x[k], r->y[k]);
                    points++;
                }
            }
        }
        /* a contour every 5 % up to the best efficiency: each has segments */
        int levels = (int)floor(emax / 0.05);
        for (int l = 0; l < levels - 1; l++)
            if (segs[l] < 5) fail_msg("contour %d %% has %zu segments", 5 * (l + 1), segs[l]);
        assert_true(points > 100);
        print_message("efficiency map: best %.4f, contour error at most %.4f, %zu points\n",
                      emax, worst, points);
        free(map);
    }

    /* the window keeps exactly the rows with 200 <= t <= 400 */
    size_t first, count, want_first = 0, want_count = 0;
    for (size_t i = 0; i < ts.n; i++)
        if (ts.col[AH_TS_TIME][i] >= 200.0 && ts.col[AH_TS_TIME][i] <= 400.0) {
            if (!want_count) want_first = i;
            want_count++;
        }
    assert_int_equal(ah_report_window(&hrun, &first, &count), 1);
    assert_int_equal(first, want_first);
    assert_int_equal(count, want_count);
    /* and the window's mode band is drawn from those rows: its runs end at kept rows' times,
     * the last at the last kept row */
    double last_end = -1.0;
    for (size_t i = 0; i < C.n; i++) {
        const rec *r = &C.r[i];
        if (!ends_with(r->path, "/modes_window.png") || r->d.kind != AH_DRAW_FILL ||
            r->d.panel != 1 || r->d.series != 0)
            continue;
        assert_true(r->d.index < count);
        if (r->x[1] > last_end) last_end = r->x[1];
    }
    assert_true(fabs(last_end - ts.col[AH_TS_TIME][first + count - 1]) < 1e-9);
    /* its caption names the paper's figure (broke: "Figure s 8 and 9") */
    snprintf(path, sizeof path, "%s/report.html", dir);
    char *html = read_all(path, NULL);
    assert_non_null(strstr(html, "The operating modes of Figure 9 over the window 200-400 s"));
    free(html);
    free(rows);
    json_decref(js);
    ah_timeseries_free(&ts);
    cap_free(&C);

    /* --window errors, each before anything is written */
    RUN(scen, "--report", dir, "--window", "400:200");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "need 0 <= T0 < T1, got T0 = 400 s, T1 = 200 s"));
    RUN(scen, "--report", dir, "--window", "abc");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "must be T0:T1"));
    RUN(scen, "--window", "0:10");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "--window draws a figure of the report"));
    RUN(scen, "--report", dir, "--window", "100:5000");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "T1 = 5000 s is past the end of paper_hybrid's cycle (1180 s)"));
}

/* ---- three runs compared (issue 13.6: a report compared at most two) ---------------------- */

/* The value cell after `label` on the line of text that starts with it, n cells. */
static int row_cells(const char *text, const char *label, char cells[][32], int n)
{
    const char *l = strstr(text, label);
    if (!l) return 0;
    l += strlen(label);
    int k = 0;
    while (k < n && *l && *l != '\n') {
        while (*l == ' ') l++;
        int m = 0;
        while (*l && *l != ' ' && *l != '\n' && m < 31) cells[k][m++] = *l++;
        cells[k][m] = '\0';
        if (m) k++;
    }
    return k;
}

static void test_report_three_runs(void **state)
{
    (void)state;
    char dir[300], sc[3][400], path[600];
    static const char *const names[3] = {"paper_conventional", "paper_hybrid",
                                         "paper_hybrid_friction_braking"};
    for (int k = 0; k < 3; k++)
        snprintf(sc[k], sizeof sc[k], "%s/scenarios/%s.lua", AH_TEST_SOURCE_DIR, names[k]);
    snprintf(dir, sizeof dir, "%s/three", tmp);
    ah_report_set_trace(cap_fn, &C);
    RUN(sc[0], sc[1], sc[2], "--report", dir);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    /* the files of three runs, each figure of a run three times, nothing else */
    ah_report_run runs[3];
    ah_sim_summary sums[3];
    const int tank[3] = {0, 1, 1};
    runs_for_list(runs, sums, 3, names, tank);
    check_report_dir(dir, runs, 3);
    const char *const per_run[] = {"timeseries_%s.csv", "operating_points_%s.png",
                                   "operating_histogram_%s.png", "efficiency_map_%s.png"};
    for (int k = 0; k < 3; k++)
        for (size_t f = 0; f < sizeof per_run / sizeof per_run[0]; f++) {
            char name[200];
            snprintf(name, sizeof name, per_run[f], names[k]);
            snprintf(path, sizeof path, "%s/%s", dir, name);
            struct stat st;
            if (stat(path, &st) != 0) fail_msg("no %s", path);
        }
    /* the side-by-side table: each run's column is what its own table printed (the rows of
     * the tables above it, on the same stdout) */
    const char *side = strstr(R.out, "The 3 runs side by side");
    assert_non_null(side);
    char cells[8][32];
    assert_int_equal(row_cells(side, "Total energy consumed (MJ)", cells, 8), 3);
    const char *own = R.out;
    for (int k = 0; k < 3; k++) {
        char head[200], one[1][32];
        snprintf(head, sizeof head, "Energy balance: %s\n", names[k]);
        own = strstr(R.out, head);
        assert_non_null(own);
        assert_int_equal(row_cells(own, "Total energy consumed", one, 1), 1);
        if (strcmp(one[0], cells[k]) != 0)
            fail_msg("%s: %s MJ in its table, %s MJ side by side", names[k], one[0], cells[k]);
    }
    /* summary.json: the three summaries and each one's saving against the first, recomputed
     * here from their fuel energies */
    snprintf(path, sizeof path, "%s/summary.json", dir);
    json_error_t je;
    json_t *js = json_load_file(path, 0, &je);
    assert_non_null(js);
    json_t *arr = json_object_get(js, "scenarios"), *sv = json_object_get(js, "fuel_saving_vs_first");
    assert_int_equal(json_array_size(arr), 3);
    assert_int_equal(json_array_size(sv), 3);
    double f0 = json_real_value(json_object_get(json_array_get(arr, 0), "fuel_energy_J"));
    for (size_t k = 0; k < 3; k++) {
        const json_t *s = json_array_get(arr, k);
        assert_string_equal(json_string_value(json_object_get(s, "scenario")), names[k]);
        double fk = json_real_value(json_object_get(s, "fuel_energy_J"));
        assert_true(fabs(json_real_value(json_array_get(sv, k)) - (f0 - fk) / f0) < 1e-15);
    }
    /* the hybrids save 8-10 % against the conventional car (docs/validation.md) */
    assert_true(json_real_value(json_array_get(sv, 1)) > 0.08 &&
                json_real_value(json_array_get(sv, 1)) < 0.10);
    json_decref(js);
    /* the mode strip: one band panel holding three runs, run k in the k-th slice from the top,
     * each run's mode band (series 3k) drawn from its own CSV's modes */
    for (int k = 0; k < 3; k++) {
        char name[400];
        snprintf(name, sizeof name, "%s/timeseries_%s.csv", dir, names[k]);
        ah_timeseries ts = read_csv(name);
        int in_csv[AH_MODE_COUNT] = {0}, drawn[AH_MODE_COUNT] = {0};
        for (size_t i = 1; i < ts.n; i++) in_csv[(int)ts.col[AH_TS_MODE][i]] = 1;
        double lo = (2.0 - k) / 3.0, hi = lo + 1.0 / 3.0;
        size_t fills = 0;
        for (size_t i = 0; i < C.n; i++) {
            const rec *r = &C.r[i];
            if (!ends_with(r->path, "/modes.png") || r->d.kind != AH_DRAW_FILL ||
                r->d.panel != 1 || r->d.series != (size_t)(3 * k))
                continue;
            for (size_t q = 0; q < r->d.n; q++)
                if (!(r->y[q] >= lo - 1e-9 && r->y[q] <= hi + 1e-9))
                    fail_msg("run %d's band at y %g, outside its slice %g-%g", k + 1, r->y[q],
                             lo, hi);
            assert_true(r->d.category >= 0 && r->d.category < AH_MODE_COUNT);
            drawn[r->d.category] = 1;
            fills++;
        }
        assert_true(fills > 10);
        for (int m = 0; m < AH_MODE_COUNT; m++)
            if (in_csv[m] != drawn[m])
                fail_msg("run %d: mode %s in the CSV %d, drawn %d", k + 1,
                         ah_mode_name((ah_mode)m), in_csv[m], drawn[m]);
        ah_timeseries_free(&ts);
    }
    cap_free(&C);
}

/* ---- the signals figure: chosen signals (issue 13, "a report figure of chosen signals") ---- */

/* The panels of signals.png that draw data, and each one's signal: the strategy below logs
 * signal k (a_sig = 1, b_sig = 2, ...) as 1000 k + step, so every value a panel draws names
 * its signal (floor(y / 1000)); -1 where a panel draws values of two signals. */
static size_t drawn_signals(const capture *c, int *sig_of_panel, size_t max)
{
    size_t np = 0;
    for (size_t p = 0; p < max; p++) sig_of_panel[p] = 0;
    for (size_t i = 0; i < c->n; i++) {
        const rec *r = &c->r[i];
        if (!ends_with(r->path, "/signals.png") ||
            (r->d.kind != AH_DRAW_LINE && r->d.kind != AH_DRAW_POINTS))
            continue;
        assert_true(r->d.panel < max);
        for (size_t q = 0; q < r->d.n; q++) {
            int k = (int)floor(r->y[q] / 1000.0);
            int *s = &sig_of_panel[r->d.panel];
            if (*s == 0) *s = k;
            else if (*s != k) *s = -1;
        }
        if (r->d.panel + 1 > np) np = r->d.panel + 1;
    }
    return np;
}

static void test_report_chosen_signals(void **state)
{
    (void)state;
    char parent[300], dir[400], scen[400];
    snprintf(parent, sizeof parent, "%s/chosen", tmp);
    assert_int_equal(mkdir(parent, 0777), 0);
    snprintf(dir, sizeof dir, "%s/rep", parent);
    snprintf(scen, sizeof scen, "%s/four_signals.lua", parent);
    FILE *f = fopen(scen, "w");
    assert_non_null(f);
    fputs("local airhybrid = require \"airhybrid\"\n"
          "local P = airhybrid.presets\n"
          "return { name = \"four_signals\", engine = P.engine(), tank = P.tank(),\n"
          "  vehicle = P.vehicle(), dt = 0.1,\n"
          "  cycle = { time = { 0, 10, 20, 30, 40 }, speed = { 0, 5, 5, 5, 0 } },\n"
          "  strategy = function(s) return \"conventional\", 1, { log = {\n"
          "    a_sig = 1000 + s.step, b_sig = 2000 + s.step, c_sig = 3000 + s.step,\n"
          "    d_sig = 4000 + s.step } } end }\n",
          f);
    fclose(f);
    int sig[8];

    /* without --signals: the first three in column order (a, b, c), not d */
    ah_report_set_trace(cap_fn, &C);
    RUN(scen, "--report", dir);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    assert_int_equal(drawn_signals(&C, sig, 8), 3);
    assert_int_equal(sig[0], 1);
    assert_int_equal(sig[1], 2);
    assert_int_equal(sig[2], 3);
    cap_free(&C);

    /* chosen: those, and only those, one panel each in the order given */
    ah_report_set_trace(cap_fn, &C);
    RUN(scen, "--report", dir, "--signals", "d_sig,b_sig");
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    assert_int_equal(drawn_signals(&C, sig, 8), 2);
    assert_int_equal(sig[0], 4);
    assert_int_equal(sig[1], 2);
    cap_free(&C);
    {
        /* the page's caption says they were chosen (it said "the first 2 of 4") */
        char page[600];
        snprintf(page, sizeof page, "%s/report.html", dir);
        char *html = read_all(page, NULL);
        assert_non_null(strstr(html, "the 2 chosen (--signals or the scenario's "
                                     "report.signals) of 4, in the order given"));
        assert_null(strstr(html, "the first 2 of 4"));
        free(html);
    }
    ah_report_set_trace(cap_fn, &C);
    RUN(scen, "--report", dir, "--signals", "c_sig");
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    assert_int_equal(drawn_signals(&C, sig, 8), 1);
    assert_int_equal(sig[0], 3);
    cap_free(&C);

    /* a name the strategy did not log: refused, naming the option, the name and the logged
     * signals; the previous report stays as it was, no half-written one beside it */
    snap_file first[64];
    size_t n = snapshot(dir, first, 64);
    assert_true(n >= 10);
    RUN(scen, "--report", dir, "--signals", "b_sig,lambda");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "airhybrid run: --signals b_sig,lambda: the strategy of "
                                  "four_signals logged no signal 'lambda'; it logged: a_sig, "
                                  "b_sig, c_sig, d_sig"));
    expect_same(dir, first, n, "an unknown signal");
    expect_no_siblings(parent, "rep");
    snap_free(first, n);
    /* nor a new one where there was none */
    char fresh[400];
    snprintf(fresh, sizeof fresh, "%s/fresh", parent);
    RUN(scen, "--report", fresh, "--signals", "zz");
    assert_int_equal(R.rc, 2);
    assert_int_equal(access(fresh, F_OK), -1);
    expect_no_siblings(parent, "fresh");
    /* the scenario's own choice, report.signals: c then a; --signals wins over it; a name
     * its strategy did not log is refused naming the file and the field */
    char own[400];
    snprintf(own, sizeof own, "%s/own_choice.lua", parent);
    f = fopen(own, "w");
    assert_non_null(f);
    fprintf(f, "local s = dofile(\"%s\")\ns.report = { signals = { \"c_sig\", \"a_sig\" } }\n"
               "return s\n", scen);
    fclose(f);
    ah_report_set_trace(cap_fn, &C);
    RUN("--trust", own, "--report", dir);
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    assert_int_equal(drawn_signals(&C, sig, 8), 2);
    assert_int_equal(sig[0], 3);
    assert_int_equal(sig[1], 1);
    cap_free(&C);
    ah_report_set_trace(cap_fn, &C);
    RUN("--trust", own, "--report", dir, "--signals", "b_sig");
    ah_report_set_trace(NULL, NULL);
    expect_ok();
    assert_int_equal(drawn_signals(&C, sig, 8), 1);
    assert_int_equal(sig[0], 2);
    cap_free(&C);
    f = fopen(own, "w");
    assert_non_null(f);
    fprintf(f, "local s = dofile(\"%s\")\ns.report = { signals = { \"a_sig\", \"e_sig\" } }\n"
               "return s\n", scen);
    fclose(f);
    n = snapshot(dir, first, 64);
    RUN("--trust", own, "--report", dir);
    assert_int_equal(R.rc, 2);
    char want[600];
    snprintf(want, sizeof want, "airhybrid run: %s: report.signals: the strategy of four_signals "
                                "logged no signal 'e_sig'; it logged: a_sig, b_sig, c_sig, d_sig",
             own);
    if (!strstr(R.err, want)) fail_msg("no '%s' in: %s", want, R.err);
    expect_same(dir, first, n, "an unknown signal in report.signals");
    expect_no_siblings(parent, "rep");
    snap_free(first, n);

    /* a strategy that logs nothing has nothing to choose from */
    char none[400];
    snprintf(none, sizeof none, "%s/scenarios/paper_hybrid.lua", AH_TEST_SOURCE_DIR);
    RUN(none, "--report", fresh, "--signals", "a_sig", "--no-correct");
    assert_int_equal(R.rc, 2);
    assert_non_null(strstr(R.err, "--signals a_sig: the strategy of paper_hybrid logged no "
                                  "signals"));
    assert_int_equal(access(fresh, F_OK), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_report_hybrid),
        cmocka_unit_test(test_report_conventional_no_tank),
        cmocka_unit_test(test_default_comparison),
        cmocka_unit_test(test_report_unwritable),
        cmocka_unit_test(test_report_atomic),
        cmocka_unit_test(test_rows_kept_flat),
        cmocka_unit_test(test_pv_area_every_mode),
        cmocka_unit_test(test_pv_command),
        cmocka_unit_test(test_map_plot),
        cmocka_unit_test(test_plot_nearly_constant),
        cmocka_unit_test(test_new_figures),
        cmocka_unit_test(test_report_three_runs),
        cmocka_unit_test(test_report_chosen_signals),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
