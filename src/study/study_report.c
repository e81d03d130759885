/* study_report.c — the study report (`sweep --report DIR`), in the style of the run report:
 * SVG and PNG figures through the plot module and an index.html.
 *   - main effects: for each factor, the mean of each output (up to three, one panel each)
 *     over the points at each of the factor's values, one line per scenario and run;
 *   - a heat map: the mean of one output over two factors, each cell a marker coloured by
 *     its value's bin and labelled with the value;
 *   - the Pareto front of two columns (factors or outputs), both minimised: the points no other
 *     point beats in both.
 * Only the points whose status is "ok" count. */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <errno.h>
#include <sys/stat.h>
#include <unistd.h>

#include "plot.h"
#include "study_internal.h"

/* A figure's title cut in place to what PLplot takes (AH_PLOT_MAX_TEXT bytes), on a character
 * boundary and marked with an ellipsis: three names of up to 63 bytes and their units can
 * exceed it, and the whole report would fail after every point ran. */
static void fit_title(char *title)
{
    char cut[AH_PLOT_MAX_TEXT + 1];
    ah_utf8_shorten(cut, sizeof cut, title, AH_PLOT_MAX_TEXT);
    strcpy(title, cut);
}

#define MAXG 16 /* groups: scenario x run */

typedef struct {
    size_t n;          /* rows that are ok */
    char ***cells;     /* cells[r][c] */
    int ncols;
    char **cols;
    char groups[MAXG][AH_STUDY_NAME_MAX * 2];
    size_t ngroups;
    int *group;        /* of each row */
} table;

static int col_index(const table *t, const char *name)
{
    for (int c = 0; c < t->ncols; c++)
        if (strcmp(t->cols[c], name) == 0) return c;
    return -1;
}

static int number(const char *s, double *v)
{
    char *end;
    if (!s || !s[0]) return 0;
    *v = strtod(s, &end);
    return *end == '\0' && isfinite(*v);
}

/* Whether every ok row holds a number in column c. */
static int numeric_col(const table *t, int c)
{
    double v;
    for (size_t r = 0; r < t->n; r++)
        if (!number(t->cells[r][c], &v)) return 0;
    return t->n > 0;
}

static void table_free(table *t)
{
    for (size_t r = 0; r < t->n; r++) {
        for (int c = 0; c < t->ncols; c++) free(t->cells[r][c]);
        free(t->cells[r]);
    }
    free(t->cells);
    for (int c = 0; c < t->ncols; c++) free(t->cols[c]);
    free(t->cols);
    free(t->group);
}

static int table_load(table *t, const ah_design *d, char *const *rows)
{
    memset(t, 0, sizeof *t);
    char *header = ah_study_header(d);
    int maxc = AH_STUDY_MAX_FACTORS + AH_STUDY_MAX_OUTPUTS + 4;
    t->cols = calloc((size_t)maxc, sizeof *t->cols);
    t->cells = calloc(d->n ? d->n : 1, sizeof *t->cells);
    t->group = calloc(d->n ? d->n : 1, sizeof *t->group);
    if (!header || !t->cols || !t->cells || !t->group) {
        free(header);
        return -1;
    }
    t->ncols = ah_csv_split(header, strlen(header), t->cols, maxc);
    free(header);
    int run_c = col_index(t, "run");
    for (size_t i = 0; i < d->n; i++) {
        if (!rows[i]) continue;
        char **f = calloc((size_t)maxc, sizeof *f);
        int nf = f ? ah_csv_split(rows[i], strlen(rows[i]), f, maxc) : -1;
        if (nf != t->ncols || strcmp(f[nf - 1], "ok") != 0) {
            for (int k = 0; k < nf; k++) free(f[k]);
            free(f);
            continue;
        }
        char g[AH_STUDY_NAME_MAX * 2];
        snprintf(g, sizeof g, "%s, %s", f[1], f[run_c]);
        size_t gi = 0;
        while (gi < t->ngroups && strcmp(t->groups[gi], g) != 0) gi++;
        if (gi == t->ngroups && t->ngroups < MAXG) snprintf(t->groups[t->ngroups++], sizeof g, "%s", g);
        if (gi >= MAXG) gi = MAXG - 1;
        t->group[t->n] = (int)gi;
        t->cells[t->n++] = f;
    }
    return 0;
}

static const ah_rgb palette[] = {{31, 119, 180}, {214, 39, 40},  {44, 160, 44},  {148, 103, 189},
                                 {255, 127, 14}, {140, 86, 75},  {227, 119, 194}, {127, 127, 127},
                                 {188, 189, 34}, {23, 190, 207}};
#define NPAL (sizeof palette / sizeof palette[0])

static void safe_name(char *out, size_t n, const char *s)
{
    size_t k = 0;
    for (; *s && k + 1 < n; s++) out[k++] = (char)(((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') || *s == '_') ? *s : '_');
    out[k] = '\0';
}

static int write_both(const ah_figure *f, const char *dir, const char *base, FILE *html,
                      const char *caption, const char *cmd)
{
    char path[4200], err[1024];
    const char *ext[] = {"svg", "png"};
    for (int e = 0; e < 2; e++) {
        int n = snprintf(path, sizeof path, "%s/%s.%s", dir, base, ext[e]);
        if (n < 0 || (size_t)n >= sizeof path) { /* never write to a cut path */
            fprintf(stderr, "%s: --report: %s/%s.%s: the path is longer than %zu bytes\n", cmd,
                    dir, base, ext[e], sizeof path - 1);
            return -1;
        }
        if (ah_plot_write(f, path, err, sizeof err)) {
            fprintf(stderr, "%s: --report: %s: %s\n", cmd, path, err);
            return -1;
        }
    }
    fprintf(html, "<figure><a href=\"%s.svg\"><img src=\"%s.png\" width=\"900\"></a>"
                  "<figcaption>%s</figcaption></figure>\n",
            base, base, caption);
    return 0;
}

/* distinct values of column c (numeric: sorted) */
static size_t distinct(const table *t, int c, int numeric, char **vals, double *xs, size_t max)
{
    size_t n = 0;
    for (size_t r = 0; r < t->n; r++) {
        const char *v = t->cells[r][c];
        size_t k = 0;
        while (k < n && strcmp(vals[k], v) != 0) k++;
        if (k == n && n < max) {
            vals[n] = t->cells[r][c];
            if (numeric) number(v, &xs[n]);
            else xs[n] = (double)(n + 1);
            n++;
        }
    }
    if (numeric)
        for (size_t i = 1; i < n; i++)
            for (size_t j = i; j > 0 && xs[j - 1] > xs[j]; j--) {
                double tx = xs[j];
                xs[j] = xs[j - 1], xs[j - 1] = tx;
                char *tv = vals[j];
                vals[j] = vals[j - 1], vals[j - 1] = tv;
            }
    return n;
}

#define MAXV 256

/* The largest |v| of n values. */
static double largest(const double *v, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(v[i])) m = fmax(m, fabs(v[i]));
    return m;
}

static int main_effects(const table *t, const ah_study *st, const char *dir, FILE *html,
                        const char *cmd)
{
    int outs[3], no = 0;
    for (size_t k = 0; k < st->n_outputs && no < 3; k++) {
        int c = col_index(t, st->outputs[k].name);
        if (c >= 0 && numeric_col(t, c)) outs[no++] = c;
    }
    if (no == 0) return 0;
    fprintf(html, "<h2>Main effects</h2>\n<p>The mean of each output over the points at each "
                  "value of a factor, one line per scenario and run.</p>\n");
    for (size_t f = 0; f < st->n_factors; f++) {
        int c = col_index(t, st->factors[f].name);
        if (c < 0) continue;
        int numeric = numeric_col(t, c);
        static char *vals[MAXV];
        static double xs[MAXV];
        size_t nv = distinct(t, c, numeric, vals, xs, MAXV);
        if (nv < 2) continue;
        static double ys[3][MAXG][MAXV];
        static double gx[3][MAXG][MAXV];
        static size_t gn[3][MAXG];
        ah_series ser[3][MAXG + 1];
        ah_panel pan[3];
        char yunit[3][32], xunit[32];
        memset(ser, 0, sizeof ser);
        memset(pan, 0, sizeof pan);
        for (int p = 0; p < no; p++) {
            size_t ns = 0;
            for (size_t g = 0; g < t->ngroups; g++) {
                gn[p][g] = 0;
                for (size_t k = 0; k < nv; k++) {
                    double sum = 0, y;
                    size_t cnt = 0;
                    for (size_t r = 0; r < t->n; r++)
                        if (t->group[r] == (int)g && strcmp(t->cells[r][c], vals[k]) == 0 &&
                            number(t->cells[r][outs[p]], &y))
                            sum += y, cnt++;
                    if (!cnt) continue;
                    gx[p][g][gn[p][g]] = xs[k];
                    ys[p][g][gn[p][g]++] = sum / (double)cnt;
                }
                if (gn[p][g] == 0) continue;
                ah_series *s = &ser[p][ns++];
                s->kind = gn[p][g] >= 2 ? AH_SERIES_LINE : AH_SERIES_POINTS;
                s->label = t->ngroups > 1 || p == 0 ? t->groups[g] : NULL;
                s->style.colour = palette[g % NPAL];
                s->style.marker = AH_MARKER_DISC;
                s->n = gn[p][g];
                s->x = gx[p][g];
                s->y = ys[p][g];
            }
            if (!numeric && ns < MAXG + 1) {
                /* text factor: the level names on a row of points at the bottom */
                static double lx[MAXV], ly[3][MAXV];
                double lo = INFINITY;
                for (size_t g = 0; g < t->ngroups; g++)
                    for (size_t k = 0; k < gn[p][g]; k++) lo = fmin(lo, ys[p][g][k]);
                for (size_t k = 0; k < nv; k++) lx[k] = xs[k], ly[p][k] = lo;
                ah_series *s = &ser[p][ns++];
                s->kind = AH_SERIES_POINTS;
                s->style.colour = (ah_rgb){0, 0, 0};
                s->style.marker = AH_MARKER_CROSS;
                s->n = nv;
                s->x = lx;
                s->y = ly[p];
                s->text = (const char *const *)vals;
            }
            pan[p].x.quantity = numeric ? st->factors[f].name : "level";
            pan[p].y.quantity = t->cols[outs[p]];
            double ym = 0;
            for (size_t g = 0; g < t->ngroups; g++) ym = fmax(ym, largest(ys[p][g], gn[p][g]));
            ah_plot_engineering_axis(&pan[p].y, t->cols[outs[p]], ym, yunit[p], sizeof yunit[p]);
            if (numeric) /* every panel: they share the x axis */
                ah_plot_engineering_axis(&pan[p].x, st->factors[f].name, largest(xs, nv), xunit,
                                 sizeof xunit);
            pan[p].legend = p == 0 ? AH_LEGEND_OUTSIDE_RIGHT : AH_LEGEND_NONE;
            pan[p].series = ser[p];
            pan[p].n_series = ns;
        }
        char title[256], base[200], cap[512], safe[AH_STUDY_NAME_MAX];
        snprintf(title, sizeof title, "Main effect of %s", st->factors[f].name);
        fit_title(title);
        ah_figure fig = {title, 1000, 300 + 260 * no, pan, (size_t)no, 1, NULL, NULL};
        safe_name(safe, sizeof safe, st->factors[f].name);
        snprintf(base, sizeof base, "main_effect_%s", safe);
        snprintf(cap, sizeof cap, "Main effect of %s", st->factors[f].name);
        if (write_both(&fig, dir, base, html, cap, cmd)) return -1;
    }
    return 0;
}

/* The heat map's columns: the study's heat_map = {x, y, z}, or the first two numeric factors
 * that are not derived and the first numeric output.  0 when there is no map to draw. */
static int heat_columns(const table *t, const ah_study *st, int *cx, int *cy, int *cz)
{
    *cx = *cy = *cz = -1;
    if (st->heat_x[0]) {
        *cx = col_index(t, st->heat_x), *cy = col_index(t, st->heat_y);
        *cz = col_index(t, st->heat_z);
    } else {
        for (size_t f = 0; f < st->n_factors; f++) {
            int c = col_index(t, st->factors[f].name);
            if (st->factors[f].kind == AH_FACTOR_DERIVED || !numeric_col(t, c)) continue;
            if (*cx < 0) *cx = c;
            else if (*cy < 0) *cy = c;
        }
        for (size_t k = 0; k < st->n_outputs && *cz < 0; k++) {
            int c = col_index(t, st->outputs[k].name);
            if (numeric_col(t, c)) *cz = c;
        }
    }
    return *cx >= 0 && *cy >= 0 && *cz >= 0 && numeric_col(t, *cx) && numeric_col(t, *cy) &&
           numeric_col(t, *cz);
}

static int heat_map(const table *t, const ah_study *st, const char *dir, FILE *html,
                    const char *cmd)
{
    int cx, cy, cz;
    if (!heat_columns(t, st, &cx, &cy, &cz)) return 0;
    static char *vx[MAXV], *vy[MAXV];
    static double xs[MAXV], yv[MAXV];
    size_t nx = distinct(t, cx, 1, vx, xs, MAXV), ny = distinct(t, cy, 1, vy, yv, MAXV);
    if (nx < 2 || ny < 2 || nx * ny > 4096) return 0;
    size_t nc = nx * ny;
    double *cxv = calloc(nc, sizeof *cxv), *cyv = calloc(nc, sizeof *cyv),
           *cz_ = calloc(nc, sizeof *cz_);
    char **lab = calloc(nc, sizeof *lab);
    size_t n = 0;
    double lo = INFINITY, hi = -INFINITY;
    /* the first group only: one scenario and run per map */
    for (size_t i = 0; i < nx; i++)
        for (size_t j = 0; j < ny; j++) {
            double sum = 0, z;
            size_t cnt = 0;
            for (size_t r = 0; r < t->n; r++)
                if (t->group[r] == 0 && strcmp(t->cells[r][cx], vx[i]) == 0 &&
                    strcmp(t->cells[r][cy], vy[j]) == 0 && number(t->cells[r][cz], &z))
                    sum += z, cnt++;
            if (!cnt) continue;
            cxv[n] = xs[i], cyv[n] = yv[j], cz_[n] = sum / (double)cnt;
            lo = fmin(lo, cz_[n]), hi = fmax(hi, cz_[n]);
            n++;
        }
    /* seven bins, light to dark */
    /* viridis at 7 steps: ordered in lightness, every one visible on white */
    static const ah_rgb seq[7] = {{68, 1, 84},    {68, 57, 131},  {49, 104, 142}, {33, 145, 140},
                                  {53, 183, 121}, {144, 215, 67}, {220, 227, 25}};
    /* labels in units of a power of 1000 named in the title */
    double big = fmax(fabs(lo), fabs(hi));
    ah_axis za; /* the values' scale and unit, as an axis of them would have */
    char zunit[32];
    memset(&za, 0, sizeof za);
    ah_plot_engineering_axis(&za, t->cols[cz], big, zunit, sizeof zunit);
    double sc = za.scale > 0 ? za.scale : 1.0;
    static double bx[7][4096], by[7][4096];
    static const char *bt[7][4096];
    static char labels[7][96];
    size_t bn[7] = {0};
    for (size_t k = 0; k < n; k++) {
        int b = hi > lo ? (int)((cz_[k] - lo) / (hi - lo) * 7) : 0;
        if (b > 6) b = 6;
        lab[k] = malloc(32);
        snprintf(lab[k], 32, "%.4g", cz_[k] * sc);
        bx[b][bn[b]] = cxv[k], by[b][bn[b]] = cyv[k], bt[b][bn[b]++] = lab[k];
    }
    ah_series ser[7];
    size_t ns = 0;
    memset(ser, 0, sizeof ser);
    for (int b = 0; b < 7; b++) {
        if (!bn[b]) continue;
        snprintf(labels[b], sizeof labels[b], "%.4g to %.4g", (lo + (hi - lo) * b / 7.0) * sc,
                 (lo + (hi - lo) * (b + 1) / 7.0) * sc);
        ser[ns].kind = AH_SERIES_POINTS;
        ser[ns].label = labels[b];
        ser[ns].style.colour = seq[b];
        ser[ns].style.marker = AH_MARKER_SQUARE;
        ser[ns].n = bn[b];
        ser[ns].x = bx[b];
        ser[ns].y = by[b];
        ser[ns].text = bt[b];
        ns++;
    }
    ah_panel pan;
    memset(&pan, 0, sizeof pan);
    pan.x.quantity = t->cols[cx];
    pan.y.quantity = t->cols[cy];
    char xunit[32], yunit[32];
    ah_plot_engineering_axis(&pan.x, t->cols[cx], largest(xs, nx), xunit, sizeof xunit);
    ah_plot_engineering_axis(&pan.y, t->cols[cy], largest(yv, ny), yunit, sizeof yunit);
    pan.legend = AH_LEGEND_OUTSIDE_RIGHT;
    pan.series = ser;
    pan.n_series = ns;
    char title[300], cap[400];
    if (za.unit)
        snprintf(title, sizeof title, "%s (%s) over %s and %s (%s)", t->cols[cz], za.unit,
                 t->cols[cx], t->cols[cy], t->groups[0]);
    else
        snprintf(title, sizeof title, "%s over %s and %s (%s)", t->cols[cz], t->cols[cx],
                 t->cols[cy], t->groups[0]);
    fit_title(title);
    ah_figure fig = {title, 1100, 700, &pan, 1, 0, NULL, NULL};
    fprintf(html, "<h2>Heat map</h2>\n");
    snprintf(cap, sizeof cap, "The mean of %s at each pair of values of %s and %s, over the "
                              "other factors (%s)",
             t->cols[cz], t->cols[cx], t->cols[cy], t->groups[0]);
    int rc = write_both(&fig, dir, "heat_map", html, cap, cmd);
    for (size_t k = 0; k < n; k++) free(lab[k]);
    free(lab), free(cxv), free(cyv), free(cz_);
    return rc;
}

static int pareto(const table *t, const ah_study *st, const char *dir, FILE *html,
                  const char *cmd)
{
    int cx = -1, cy = -1;
    if (st->pareto_x[0]) {
        cx = col_index(t, st->pareto_x), cy = col_index(t, st->pareto_y);
    } else {
        for (size_t f = 0; f < st->n_factors && cx < 0; f++) {
            int c = col_index(t, st->factors[f].name);
            if (numeric_col(t, c)) cx = c;
        }
        for (size_t k = 0; k < st->n_outputs && cy < 0; k++) {
            int c = col_index(t, st->outputs[k].name);
            if (numeric_col(t, c)) cy = c;
        }
    }
    if (cx < 0 || cy < 0 || !numeric_col(t, cx) || !numeric_col(t, cy)) return 0;
    size_t n = t->n;
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
    size_t *ord = malloc(n * sizeof *ord);
    for (size_t r = 0; r < n; r++) number(t->cells[r][cx], &x[r]), number(t->cells[r][cy], &y[r]), ord[r] = r;
    for (size_t i = 1; i < n; i++)
        for (size_t j = i; j > 0 && (x[ord[j - 1]] > x[ord[j]] ||
                                     (x[ord[j - 1]] == x[ord[j]] && y[ord[j - 1]] > y[ord[j]]));
             j--) {
            size_t tt = ord[j];
            ord[j] = ord[j - 1], ord[j - 1] = tt;
        }
    double *fx = malloc(n * sizeof *fx), *fy = malloc(n * sizeof *fy);
    size_t *fr = malloc(n * sizeof *fr);
    size_t nf = 0;
    double best = INFINITY;
    for (size_t i = 0; i < n; i++) {
        size_t r = ord[i];
        if (y[r] < best) {
            best = y[r];
            fx[nf] = x[r], fy[nf] = y[r], fr[nf++] = r;
        }
    }
    ah_series ser[2];
    memset(ser, 0, sizeof ser);
    ser[0].kind = AH_SERIES_POINTS;
    ser[0].label = "every point";
    ser[0].style.colour = (ah_rgb){160, 160, 160};
    ser[0].style.marker = AH_MARKER_CIRCLE;
    ser[0].n = n, ser[0].x = x, ser[0].y = y;
    ser[1].kind = nf >= 2 ? AH_SERIES_LINE : AH_SERIES_POINTS;
    ser[1].label = "Pareto front";
    ser[1].style.colour = (ah_rgb){214, 39, 40};
    ser[1].style.marker = AH_MARKER_DISC;
    ser[1].n = nf, ser[1].x = fx, ser[1].y = fy;
    ah_panel pan;
    memset(&pan, 0, sizeof pan);
    pan.x.quantity = t->cols[cx];
    pan.y.quantity = t->cols[cy];
    char xunit[32], yunit[32];
    ah_plot_engineering_axis(&pan.x, t->cols[cx], largest(x, n), xunit, sizeof xunit);
    ah_plot_engineering_axis(&pan.y, t->cols[cy], largest(y, n), yunit, sizeof yunit);
    pan.legend = AH_LEGEND_UPPER_RIGHT;
    pan.series = ser;
    pan.n_series = 2;
    char title[300], cap[400];
    snprintf(title, sizeof title, "Pareto front of %s and %s (both minimised)", t->cols[cx],
             t->cols[cy]);
    fit_title(title);
    ah_figure fig = {title, 1000, 650, &pan, 1, 0, NULL, NULL};
    fprintf(html, "<h2>Pareto front</h2>\n");
    snprintf(cap, sizeof cap, "The points no other point beats in both %s and %s", t->cols[cx],
             t->cols[cy]);
    int rc = write_both(&fig, dir, "pareto", html, cap, cmd);
    fprintf(html, "<table border=\"1\" cellspacing=\"0\" cellpadding=\"3\"><tr>");
    for (int c = 0; c < t->ncols; c++) fprintf(html, "<th>%s</th>", t->cols[c]);
    fprintf(html, "</tr>\n");
    for (size_t i = 0; i < nf; i++) {
        fprintf(html, "<tr>");
        for (int c = 0; c < t->ncols; c++) fprintf(html, "<td>%s</td>", t->cells[fr[i]][c]);
        fprintf(html, "</tr>\n");
    }
    fprintf(html, "</table>\n");
    free(x), free(y), free(ord), free(fx), free(fy), free(fr);
    return rc;
}

/* mkdir -p of dir's parents */
static void make_parents(const char *dir)
{
    char p[4096];
    snprintf(p, sizeof p, "%s", dir);
    for (char *s = p + 1; *s; s++)
        if (*s == '/') {
            *s = '\0';
            mkdir(p, 0755);
            *s = '/';
        }
}

/* A previous study report in dir: its files (index.html, *.svg, *.png) and nothing else, or
 * an empty directory.  Returns 0 if dir is free to replace, -1 (with why) if not. */
static int removable(const char *dir, char *why, size_t n)
{
    DIR *d = opendir(dir);
    if (!d) {
        if (errno == ENOENT) return 0;
        snprintf(why, n, "%s: %s", dir, strerror(errno));
        return -1;
    }
    struct dirent *e;
    int ok = 1;
    while ((e = readdir(d))) {
        const char *nm = e->d_name;
        if (strcmp(nm, ".") == 0 || strcmp(nm, "..") == 0) continue;
        size_t l = strlen(nm);
        if (strcmp(nm, "index.html") == 0 || (l > 4 && (strcmp(nm + l - 4, ".svg") == 0 ||
                                                         strcmp(nm + l - 4, ".png") == 0)))
            continue;
        snprintf(why, n, "%s holds %s, which is not a file of a study report: give another "
                         "--report directory",
                 dir, nm);
        ok = 0;
        break;
    }
    closedir(d);
    return ok ? 0 : -1;
}

static void remove_tree(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char p[4400];
    while ((e = readdir(d))) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        unlink(p);
    }
    closedir(d);
    rmdir(dir);
}

/* The report is built in DIR.tmpXXXXXX beside DIR and renamed into place when complete, so a
 * failure leaves the previous report as it was. */
int ah_study_report(const ah_study *st, const ah_design *d, char *const *rows, const char *dir,
                    const char *cmd)
{
    char why[4400];
    if (removable(dir, why, sizeof why)) {
        fprintf(stderr, "%s: --report: %s\n", cmd, why);
        return 2;
    }
    make_parents(dir);
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmpXXXXXX", dir);
    if (!mkdtemp(tmp)) {
        fprintf(stderr, "%s: --report: %s: %s\n", cmd, tmp, strerror(errno));
        return 2;
    }
    table t;
    if (table_load(&t, d, rows)) {
        fprintf(stderr, "%s: --report: out of memory\n", cmd);
        remove_tree(tmp);
        return 2;
    }
    char path[4300];
    snprintf(path, sizeof path, "%s/index.html", tmp);
    FILE *html = fopen(path, "w");
    if (!html) {
        fprintf(stderr, "%s: --report: %s: %s\n", cmd, path, strerror(errno));
        table_free(&t);
        remove_tree(tmp);
        return 2;
    }
    fprintf(html, "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Study %s</title>"
                  "</head>\n<body style=\"font-family: sans-serif\">\n<h1>Study %s</h1>\n"
                  "<p>%zu points, %zu ran ok.  SI units: the columns are named for them.</p>\n",
            st->name, st->name, d->n, t.n);
    int rc = 0;
    if (t.n == 0) fprintf(html, "<p>No point ran ok: nothing to draw.</p>\n");
    else if (main_effects(&t, st, tmp, html, cmd) || heat_map(&t, st, tmp, html, cmd) ||
             pareto(&t, st, tmp, html, cmd))
        rc = 2;
    fprintf(html, "</body></html>\n");
    if (fclose(html) != 0) rc = 2;
    table_free(&t);
    if (!rc) {
        remove_tree(dir); /* checked above: only a previous study report's files */
        if (rename(tmp, dir) != 0) {
            fprintf(stderr, "%s: --report: %s: %s\n", cmd, dir, strerror(errno));
            rc = 2;
        }
    }
    if (rc) remove_tree(tmp);
    else fprintf(stderr, "%s: report written to %s/index.html\n", cmd, dir);
    return rc;
}
