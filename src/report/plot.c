/* plot.c — draws an ah_figure with PLplot's cairo drivers (svgcairo, pngcairo, pdfcairo).
 *
 * One walk over the figure (render) serves both the real drawing and the dry run: it
 * computes every array in drawn coordinates, hands it to the trace hook and, only when a
 * PLplot stream is live, to PLplot.  The arrays the hook sees are therefore the arrays PLplot
 * gets, by construction.
 *
 * PLplot habits this file works around:
 *   - plexit() (fatal errors: a file that cannot be opened, an unknown device, no memory)
 *     prints to stderr and calls exit().  Inputs are validated first, the output file is
 *     created here before PLplot opens it, the driver's presence is checked, and as a last
 *     resort an exit handler longjmps back so the caller gets AH_ERR_IO instead of exit;
 *   - plabort() messages are captured with plsError instead of going to stderr;
 *   - '#' is PLplot's text escape, so user text reaches PLplot with '#' doubled;
 *   - world coordinates become integer device coordinates, so geometry is clipped to
 *     LIMIT_SPANS window spans around the window before it reaches PLplot.
 */
#include "plot.h"

#include <errno.h>
#include <math.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "plot_dl.h"
#include "svg_compact.h"
#include "text.h" /* PLplot, loaded when the first figure is drawn */

/* The trace hook receives our double arrays and PLplot gets the same pointers. */
_Static_assert(sizeof(PLFLT) == sizeof(double), "PLplot must be built with double PLFLT");

#define LIMIT_SPANS 1000.0 /* overflow guard, see ah_draw in plot.h */
#define MAX_MAGNITUDE 1e250 /* larger drawn values could overflow the guard arithmetic */
#define MIN_REL_SPAN 1e-9   /* narrower windows (relative to their values) are degenerate */
#define ENVELOPE_ALPHA 0.25 /* envelope tint, so grid lines and scattered points show through */
#define MARKER_SCALE 0.7    /* marker glyph size relative to the text height */
#define LABEL_SCALE 0.9     /* point labels */
#define MAX_LEGEND 64
#define TEXT_BUF (2 * AH_PLOT_MAX_TEXT + 1) /* room for every '#' doubled */

/* ---- palette ---------------------------------------------------------------------------- */

/* One style per operating mode.  The colours step down in Rec. 709 luma by at least 0.11
 * (AH_PLOT_MODE_MIN_LUMA_GAP promises 0.10) so a greyscale print keeps them apart; hue, dash,
 * hatch and marker are redundant cues.  Luma of each colour:
 *   off          #EBEBEB  0.922  light grey: nothing happens
 *   idle         #F2D04A  0.806  yellow, horizontal hatch
 *   cutoff       #7FB8E0  0.685  light blue, vertical hatch
 *   conventional #E88420  0.573  orange, solid: the baseline
 *   motor        #3C8C3C  0.460  green, +45 degree hatch
 *   pump         #2A55B8  0.326  blue, -45 degree hatch
 *   supercharge  #781C7C  0.214  purple, cross hatch
 *   undercharge  #400C06  0.089  dark brown, grid hatch */
static const ah_style mode_styles[AH_MODE_COUNT] = {
    [AH_MODE_OFF] = {{0xEB, 0xEB, 0xEB}, AH_DASH_TRIPLE_TIGHT, 0.0, AH_MARKER_CIRCLE,
                     AH_HATCH_NONE, 0},
    [AH_MODE_IDLE] = {{0xF2, 0xD0, 0x4A}, AH_DASH_SHORT, 0.0, AH_MARKER_OPEN_SQUARE,
                      AH_HATCH_HORIZONTAL, 0},
    [AH_MODE_CUTOFF] = {{0x7F, 0xB8, 0xE0}, AH_DASH_LONG, 0.0, AH_MARKER_OPEN_TRIANGLE,
                        AH_HATCH_VERTICAL, 0},
    [AH_MODE_CONVENTIONAL] = {{0xE8, 0x84, 0x20}, AH_DASH_SOLID, 0.0, AH_MARKER_DISC,
                              AH_HATCH_NONE, 0},
    [AH_MODE_MOTOR] = {{0x3C, 0x8C, 0x3C}, AH_DASH_LONG_TIGHT, 0.0, AH_MARKER_SQUARE,
                       AH_HATCH_UP, 0},
    [AH_MODE_PUMP] = {{0x2A, 0x55, 0xB8}, AH_DASH_DOT, 0.0, AH_MARKER_TRIANGLE, AH_HATCH_DOWN,
                      0},
    [AH_MODE_SUPERCHARGE] = {{0x78, 0x1C, 0x7C}, AH_DASH_DOT_WIDE, 0.0, AH_MARKER_DIAMOND,
                             AH_HATCH_CROSS, 0},
    [AH_MODE_UNDERCHARGE] = {{0x40, 0x0C, 0x06}, AH_DASH_TRIPLE, 0.0, AH_MARKER_CROSS,
                             AH_HATCH_GRID, 0},
};

/* Overlays live in their own row of the band, on white: clutch slip red (luma 0.30) with a
 * +30 degree hatch no mode uses, friction brake near-black (0.10), solid. */
static const ah_band_category overlay_categories[AH_OVERLAY_COUNT] = {
    [AH_OVERLAY_CLUTCH_SLIP] = {"clutch slip",
                                {{0xD6, 0x27, 0x28}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE,
                                 AH_HATCH_UP30, 0}},
    [AH_OVERLAY_FRICTION_BRAKE] = {"friction brake",
                                   {{0x1A, 0x1A, 0x1A}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE,
                                    AH_HATCH_NONE, 0}},
};

static ah_band_category mode_categories[AH_MODE_COUNT];

ah_rgb ah_plot_mode_colour(ah_mode m)
{
    ah_rgb black = {0, 0, 0};
    return (m >= 0 && m < AH_MODE_COUNT) ? mode_styles[m].colour : black;
}

ah_style ah_plot_mode_style(ah_mode m)
{
    ah_style none = {{0, 0, 0}, AH_DASH_SOLID, 0.0, AH_MARKER_NONE, AH_HATCH_NONE, 0};
    return (m >= 0 && m < AH_MODE_COUNT) ? mode_styles[m] : none;
}

const ah_band_category *ah_plot_mode_categories(void)
{
    /* Filled on first use so the names stay those of ah_mode_name. */
    for (int i = 0; i < AH_MODE_COUNT; i++) {
        mode_categories[i].name = ah_mode_name((ah_mode)i);
        mode_categories[i].style = mode_styles[i];
    }
    return mode_categories;
}

const ah_band_category *ah_plot_overlay_categories(void)
{
    return overlay_categories;
}

double ah_plot_luma(ah_rgb c)
{
    return (0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b) / 255.0;
}

/* ---- text ----------------------------------------------------------------------------- */

/* Returns NULL when s is acceptable UTF-8 text for PLplot, else what is wrong with it. */
static const char *text_problem(const char *s)
{
    size_t len = strlen(s);
    if (len > AH_PLOT_MAX_TEXT) return "is longer than 200 bytes";
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        int extra;
        unsigned int cp;
        if (*p < 0x20 || *p == 0x7F) return "contains a control character";
        if (*p < 0x80) {
            p++;
            continue;
        } else if ((*p & 0xE0) == 0xC0) {
            extra = 1;
            cp = *p & 0x1Fu;
        } else if ((*p & 0xF0) == 0xE0) {
            extra = 2;
            cp = *p & 0x0Fu;
        } else if ((*p & 0xF8) == 0xF0) {
            extra = 3;
            cp = *p & 0x07u;
        } else {
            return "is not valid UTF-8";
        }
        p++;
        for (int k = 0; k < extra; k++, p++) {
            if ((*p & 0xC0) != 0x80) return "is not valid UTF-8";
            cp = (cp << 6) | (*p & 0x3Fu);
        }
        if ((extra == 1 && cp < 0x80) || (extra == 2 && cp < 0x800) ||
            (extra == 3 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0xD800 && cp <= 0xDFFF))
            return "is not valid UTF-8";
    }
    return NULL;
}

/* Copies s into out (size bytes) with PLplot's escape character doubled. */
static const char *pl_text(char *out, size_t size, const char *s)
{
    size_t k = 0;
    for (const char *p = s ? s : ""; *p && k + 2 < size; p++) {
        if (*p == '#') out[k++] = '#';
        out[k++] = *p;
    }
    out[k] = '\0';
    return out;
}

#define TITLE_FIT_CHAR_PX 11.5 /* advance of a title character, for deciding to break it */

static size_t utf8_chars(const char *s);

#define AXIS_CHAR_PX 12.0 /* advance of an axis label's character (DejaVu Sans), generous */

/* An axis' label, "quantity (unit)", fitted to px pixels (at AXIS_CHAR_PX a character): the
 * room the page has around the frame side's middle, where PLplot centres it.  A longer
 * quantity is cut with an ellipsis and the unit kept, so that a long factor's name does not
 * run off the page at both ends; a label that fits is as it was. */
static void axis_label(char *out, size_t sz, const ah_axis *a, double px)
{
    const char *q = a->quantity ? a->quantity : "";
    char unit[AH_PLOT_MAX_TEXT + 4] = "", cut[AH_PLOT_MAX_TEXT + 1];
    if (a->unit && *a->unit) snprintf(unit, sizeof unit, " (%s)", a->unit);
    double room = px / AXIS_CHAR_PX - (double)utf8_chars(unit);
    size_t max_chars = room >= 8.0 ? (size_t)room : 8;
    snprintf(out, sz, "%s%s", ah_utf8_shorten(cut, sizeof cut, q, max_chars), unit);
}

/* ---- validation ----------------------------------------------------------------------- */

static const char *kind_name(ah_series_kind k)
{
    switch (k) {
    case AH_SERIES_LINE: return "line";
    case AH_SERIES_POINTS: return "points";
    case AH_SERIES_BAND: return "band";
    case AH_SERIES_ENVELOPE: return "envelope";
    case AH_SERIES_RECTS: return "rects";
    case AH_SERIES_SEGMENTS: return "segments";
    }
    return "?";
}

static void series_name(char *buf, size_t sz, size_t p, size_t s, const ah_series *se)
{
    if (se->label && *se->label && !text_problem(se->label))
        snprintf(buf, sz, "panel %zu, series %zu (\"%s\")", p, s, se->label);
    else
        snprintf(buf, sz, "panel %zu, series %zu (%s)", p, s, kind_name(se->kind));
}

static double axis_scale(const ah_axis *a)
{
    return a->scale != 0.0 ? a->scale : 1.0;
}

/* Drawn value (data times scale) to world coordinate. */
static double drawn_to_world(const ah_axis *a, double d)
{
    return a->log ? log10(d) : d;
}

static double to_world(const ah_axis *a, double v)
{
    return drawn_to_world(a, v * axis_scale(a));
}

static ah_status check_values(const double *v, size_t n, const ah_axis *a, const char *who,
                              const char *arr, char *err, size_t errsz)
{
    double s = axis_scale(a);
    for (size_t i = 0; i < n; i++) {
        double d = v[i] * s;
        if (!isfinite(v[i]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: %s[%zu] is %g; every plotted value must be finite.", who, arr, i,
                           v[i]);
        if (!isfinite(d) || fabs(d) > MAX_MAGNITUDE)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: %s[%zu] = %g times the axis scale %g exceeds %g in magnitude.",
                           who, arr, i, v[i], s, MAX_MAGNITUDE);
        if (a->log && !(d > 0.0))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: %s[%zu] = %g (drawn %g) is not positive, which a log axis "
                           "requires.",
                           who, arr, i, v[i], d);
    }
    return AH_OK;
}

static ah_status check_text(const char *s, const char *what, char *err, size_t errsz)
{
    const char *why = s ? text_problem(s) : NULL;
    if (why) return ah_errf(AH_ERR_RANGE, err, errsz, "%s %s.", what, why);
    return AH_OK;
}

static ah_status check_style(const ah_style *st, const char *who, char *err, size_t errsz)
{
    if ((int)st->dash < 0 || st->dash >= AH_DASH_COUNT || (int)st->marker < 0 ||
        st->marker >= AH_MARKER_COUNT || (int)st->hatch < 0 || st->hatch >= AH_HATCH_COUNT)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: the style has a dash, marker or hatch outside its enum.", who);
    if (!(st->width >= 0.0 && st->width <= 20.0))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: line width %g is outside 0..20 pixels.", who, st->width);
    return AH_OK;
}

static ah_status check_axis(const ah_axis *a, const char *who, char *err, size_t errsz)
{
    char what[96];
    snprintf(what, sizeof what, "%s quantity", who);
    ah_status rc = check_text(a->quantity, what, err, errsz);
    if (rc) return rc;
    snprintf(what, sizeof what, "%s unit", who);
    if ((rc = check_text(a->unit, what, err, errsz))) return rc;
    if (!isfinite(a->scale))
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s scale %g is not finite.", who, a->scale);
    if (a->n_ticks > AH_PLOT_MAX_TICKS || (a->n_ticks && (!a->ticks || !a->tick_labels)))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: %zu extra ticks; an axis takes 0 to %d, with values and labels.", who,
                       a->n_ticks, AH_PLOT_MAX_TICKS);
    for (size_t i = 0; i < a->n_ticks; i++) {
        double d = a->ticks[i] * axis_scale(a);
        if (!isfinite(d) || fabs(d) > MAX_MAGNITUDE || (a->log && !(d > 0.0)))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: tick %zu at %g is not finite%s.", who, i, a->ticks[i],
                           a->log ? " and positive" : "");
        snprintf(what, sizeof what, "%s tick %zu label", who, i);
        if ((rc = check_text(a->tick_labels[i], what, err, errsz))) return rc;
    }
    if (a->min < a->max) {
        if (!isfinite(a->min) || !isfinite(a->max))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s range %g..%g must be finite.", who, a->min, a->max);
        if (a->log && !(a->min > 0.0))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s range %g..%g must be positive on a log axis.", who, a->min,
                           a->max);
        if (fabs(a->min) > MAX_MAGNITUDE || fabs(a->max) > MAX_MAGNITUDE)
            return ah_errf(AH_ERR_RANGE, err, errsz, "%s range %g..%g exceeds %g in magnitude.",
                           who, a->min, a->max, MAX_MAGNITUDE);
        double lo = a->log ? log10(a->min) : a->min, hi = a->log ? log10(a->max) : a->max;
        if (hi - lo <= MIN_REL_SPAN * fmax(fabs(lo), fabs(hi)))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s range %.17g..%.17g is narrower than the drawing can resolve.",
                           who, a->min, a->max);
    }
    return AH_OK;
}

/* The categories of a BAND or RECTS series: a table of valid, visible styles and indices
 * into it. */
static ah_status check_categories(const ah_series *se, const char *who, char *err, size_t errsz)
{
    ah_status rc;
    char what[400];
    const char *kind = kind_name(se->kind);
    if (!se->category) return ah_errf(AH_ERR_RANGE, err, errsz, "%s: category is NULL.", who);
    if (se->n_categories > AH_PLOT_MAX_CATEGORIES || (se->n_categories && !se->categories))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: %zu categories; a %s takes 0 to %d, with a table.", who,
                       se->n_categories, kind, AH_PLOT_MAX_CATEGORIES);
    for (size_t c = 0; c < se->n_categories; c++) {
        snprintf(what, sizeof what, "%s: category %zu name", who, c);
        if ((rc = check_text(se->categories[c].name, what, err, errsz))) return rc;
        snprintf(what, sizeof what, "%s: category %zu", who, c);
        if ((rc = check_style(&se->categories[c].style, what, err, errsz))) return rc;
        if (se->categories[c].style.no_fill && se->categories[c].style.hatch == AH_HATCH_NONE)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: category %zu has no fill and no hatch, so it would be "
                           "invisible.",
                           who, c);
    }
    for (size_t i = 0; i < se->n; i++)
        if (se->category[i] >= 0 && (size_t)se->category[i] >= se->n_categories)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: category[%zu] = %d but the %s has %zu categories.", who, i,
                           se->category[i], kind, se->n_categories);
    return AH_OK;
}

static ah_status check_series(const ah_series *se, const ah_axis *ax, const ah_axis *ay,
                              const char *who, char *err, size_t errsz)
{
    ah_status rc;
    size_t min_n = (se->kind == AH_SERIES_LINE || se->kind == AH_SERIES_ENVELOPE) ? 2 : 1;
    if ((int)se->kind < 0 || se->kind > AH_SERIES_SEGMENTS)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: unknown series kind %d.", who,
                       (int)se->kind);
    /* a line is decimated to the picture's resolution and a band merges its runs, so their
     * length is bounded by memory only */
    size_t max_n = se->kind == AH_SERIES_LINE || se->kind == AH_SERIES_BAND ? (size_t)-1 / 16
                                                                           : AH_PLOT_MAX_POINTS;
    if (se->n < min_n || se->n > max_n)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: n = %zu; a %s series needs %zu to %zu %s.",
                       who, se->n, kind_name(se->kind), min_n, max_n,
                       se->kind == AH_SERIES_BAND || se->kind == AH_SERIES_SEGMENTS ? "segments"
                       : se->kind == AH_SERIES_RECTS                                 ? "rectangles"
                                                                                     : "points");
    char what[400];
    snprintf(what, sizeof what, "%s: the label", who);
    if ((rc = check_text(se->label, what, err, errsz))) return rc;
    if ((rc = check_style(&se->style, who, err, errsz))) return rc;
    if (!se->x)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: x is NULL.", who);

    if (se->kind == AH_SERIES_BAND) {
        if ((rc = check_values(se->x, se->n + 1, ax, who, "x", err, errsz))) return rc;
        for (size_t i = 0; i < se->n; i++)
            if (se->x[i + 1] < se->x[i])
                return ah_errf(AH_ERR_RANGE, err, errsz,
                               "%s: segment edges must not decrease, but x[%zu] = %g > x[%zu] "
                               "= %g.",
                               who, i, se->x[i], i + 1, se->x[i + 1]);
        if ((rc = check_categories(se, who, err, errsz))) return rc;
        if (!(se->row_lo == 0.0 && se->row_hi == 0.0) &&
            !(se->row_lo >= 0.0 && se->row_lo < se->row_hi && se->row_hi <= 1.0))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: row %g..%g must satisfy 0 <= row_lo < row_hi <= 1.", who,
                           se->row_lo, se->row_hi);
        if (!(se->min_px >= 0.0 && se->min_px <= 50.0))
            return ah_errf(AH_ERR_RANGE, err, errsz, "%s: min_px = %g is outside 0..50.", who,
                           se->min_px);
        return AH_OK;
    }

    if (!se->y) return ah_errf(AH_ERR_RANGE, err, errsz, "%s: y is NULL.", who);
    size_t nv = se->kind == AH_SERIES_SEGMENTS ? 2 * se->n : se->n;
    if ((rc = check_values(se->x, nv, ax, who, "x", err, errsz))) return rc;
    if ((rc = check_values(se->y, nv, ay, who, "y", err, errsz))) return rc;
    if (se->kind == AH_SERIES_RECTS) {
        if (!se->x_upper || !se->y_upper)
            return ah_errf(AH_ERR_RANGE, err, errsz, "%s: x_upper or y_upper is NULL.", who);
        if ((rc = check_values(se->x_upper, se->n, ax, who, "x_upper", err, errsz))) return rc;
        if ((rc = check_values(se->y_upper, se->n, ay, who, "y_upper", err, errsz))) return rc;
        for (size_t i = 0; i < se->n; i++)
            if (se->x_upper[i] < se->x[i] || se->y_upper[i] < se->y[i])
                return ah_errf(AH_ERR_RANGE, err, errsz,
                               "%s: rectangle %zu is [%g, %g] x [%g, %g]; its upper edges must "
                               "not be below its lower ones.",
                               who, i, se->x[i], se->x_upper[i], se->y[i], se->y_upper[i]);
        return check_categories(se, who, err, errsz);
    }
    if (se->kind == AH_SERIES_ENVELOPE) {
        if (!se->y_upper) return ah_errf(AH_ERR_RANGE, err, errsz, "%s: y_upper is NULL.", who);
        if ((rc = check_values(se->y_upper, se->n, ay, who, "y_upper", err, errsz))) return rc;
    }
    if (se->kind == AH_SERIES_POINTS && se->text)
        for (size_t i = 0; i < se->n; i++) {
            snprintf(what, sizeof what, "%s: text[%zu]", who, i);
            if ((rc = check_text(se->text[i], what, err, errsz))) return rc;
        }
    return AH_OK;
}

/* ---- geometry ------------------------------------------------------------------------- */

typedef struct {
    double xmin, xmax, ymin, ymax; /* world window */
    double vx0, vx1, vy0, vy1;     /* viewport, normalised device coordinates */
    int band_only;
} geom;

enum { COL_BG = 0, COL_FG, COL_GRID, COL_CLEAR, COL_FIRST_FREE, COL_MAX = 256 };

typedef struct {
    const ah_figure *f;
    int live;  /* a PLplot stream is current and initialised */
    int svg;   /* the stream writes an SVG (draw_band's order) */
    int quiet; /* draws without tracing (a second pass over what was traced) */
    int width, height;
    size_t np;
    geom g[AH_PLOT_MAX_PANELS];
    int right_legend;
    ah_rgb col[COL_MAX];
    double alpha[COL_MAX];
    int ncol;
    double *buf, *buf2; /* scratch: transformed arrays, clipped arrays */
    size_t cap, cap2;
    double (*labels)[4]; /* point labels placed so far in panel label_panel: pixel boxes */
    size_t n_labels, cap_labels, label_panel;
    PLINT pl_code;      /* plsError: set when PLplot aborted an operation */
    char pl_msg[1024];  /* plsError: its message */
    char *err;
    size_t errsz;
} rctx;

static const ah_axis *x_axis(const rctx *rc, size_t p)
{
    return rc->f->share_x ? &rc->f->panels[rc->np - 1].x : &rc->f->panels[p].x;
}

static void widen(double *lo, double *hi, double v)
{
    if (v < *lo) *lo = v;
    if (v > *hi) *hi = v;
}

/* Widens [lo, hi] by panel p's x data; sets *marked when some series draws markers. */
static void x_extent(const rctx *rc, size_t p, double *lo, double *hi, int *marked)
{
    const ah_panel *pa = &rc->f->panels[p];
    const ah_axis *ax = x_axis(rc, p);
    for (size_t s = 0; s < pa->n_series; s++) {
        const ah_series *se = &pa->series[s];
        if (se->kind == AH_SERIES_POINTS ||
            (se->kind == AH_SERIES_LINE && se->style.marker != AH_MARKER_NONE))
            *marked = 1;
        size_t n = se->kind == AH_SERIES_BAND       ? se->n + 1
                   : se->kind == AH_SERIES_SEGMENTS ? 2 * se->n
                                                    : se->n;
        for (size_t i = 0; i < n; i++) widen(lo, hi, to_world(ax, se->x[i]));
        if (se->kind == AH_SERIES_RECTS)
            for (size_t i = 0; i < se->n; i++) widen(lo, hi, to_world(ax, se->x_upper[i]));
    }
}

/* Fixed range when given, else the data range: exact on x (time axes end where the data
 * end) unless markers would be cut in half at the frame, 5 % padding on y; a degenerate range
 * opens to +-10 % (or +-1, +-0.5 decade). */
static void finish_range(const ah_axis *a, double *lo, double *hi, double pad)
{
    if (a->min < a->max) {
        *lo = drawn_to_world(a, a->min);
        *hi = drawn_to_world(a, a->max);
        return;
    }
    if (!(*lo <= *hi)) { /* no data (a band-free axis): any sane window */
        *lo = 0.0;
        *hi = 1.0;
        return;
    }
    double span = *hi - *lo;
    /* A span of a few ulps (a constant computed with round-off) counts as none: PLplot's
     * tick loop never ends on a window narrower than its own arithmetic resolves. */
    if (span <= MIN_REL_SPAN * fmax(fabs(*lo), fabs(*hi))) {
        double mid = 0.5 * (*lo + *hi);
        double d = a->log ? 0.5 : (mid != 0.0 ? 0.1 * fabs(mid) : 1.0);
        *lo = mid - d;
        *hi = mid + d;
    } else {
        *lo -= pad * span;
        *hi += pad * span;
    }
}

/* Margins in pixels: the cairo drivers draw text at a fixed size, so margins must not scale
 * with the figure. */
#define M_LEFT 100.0
#define M_RIGHT 30.0
#define M_RIGHT_LEGEND 235.0 /* at least; wider for long legend texts, see legend_margin */
#define LEGEND_CHAR_PX 10.0   /* advance of a legend character, generous (DejaVu Sans) */
#define LEGEND_FIXED_PX 95.0  /* gap to the frame, sample, padding, box */
#define TITLE_CHAR_PX 10.0    /* advance of a title character, generous */
#define M_TOP_TITLE 50.0
#define M_TOP_TITLE2 72.0     /* a title on two lines */
#define M_TOP 25.0
#define M_BOTTOM 60.0
#define M_GAP_SHARED 14.0
#define M_GAP 70.0
#define MIN_PANEL_PX 40.0

static size_t utf8_chars(const char *s)
{
    size_t n = 0;
    for (const unsigned char *c = (const unsigned char *)s; c && *c; c++) n += (*c & 0xC0) != 0x80;
    return n;
}

/* The right margin a legend outside the frame needs: its longest entry, within 235 pixels
 * and 45 % of the figure. */
static double legend_margin(const ah_figure *f, double W)
{
    size_t longest = 0;
    for (size_t p = 0; p < f->n_panels; p++) {
        const ah_panel *pa = &f->panels[p];
        if (pa->legend != AH_LEGEND_OUTSIDE_RIGHT) continue;
        for (size_t s = 0; s < pa->n_series; s++) {
            const ah_series *se = &pa->series[s];
            int cats = se->kind == AH_SERIES_BAND || se->kind == AH_SERIES_RECTS;
            size_t n = cats ? 0 : utf8_chars(se->label);
            if (n > longest) longest = n;
            if (!cats) continue;
            for (size_t c = 0; c < se->n_categories; c++) {
                size_t k = 0;
                while (k < se->n && se->category[k] != (int)c) k++;
                if (k < se->n && (n = utf8_chars(se->categories[c].name)) > longest) longest = n;
            }
        }
    }
    double m = LEGEND_FIXED_PX + LEGEND_CHAR_PX * (double)longest;
    if (m < M_RIGHT_LEGEND) m = M_RIGHT_LEGEND;
    if (m > 0.45 * W) m = 0.45 * W;
    return m;
}

/* A title wider than the page (less a margin) is broken after its last "; " (else ", ",
 * else " ") whose first part fits; returns the length of the first line, or 0 for one line,
 * and in *skip the separator's length. */
static size_t title_break(const char *t, double W, size_t *skip)
{
    *skip = 0;
    if (!t || TITLE_FIT_CHAR_PX * (double)utf8_chars(t) <= W - 60.0) return 0;
    static const char *const seps[3] = {"; ", ", ", " "};
    for (int k = 0; k < 3; k++) {
        size_t best = 0;
        for (const char *q = strstr(t, seps[k]); q; q = strstr(q + 1, seps[k])) {
            size_t len = (size_t)(q - t);
            char head[AH_PLOT_MAX_TEXT + 1];
            memcpy(head, t, len);
            head[len] = '\0';
            if (TITLE_FIT_CHAR_PX * (double)utf8_chars(head) <= W - 60.0) best = len;
        }
        if (best) {
            *skip = strlen(seps[k]);
            return best;
        }
    }
    return 0;
}

/* prepare's first stage: the figure's sizes, panels, axes and series checked, and rc set up. */
static ah_status check_figure(rctx *rc, const ah_figure *f, char *err, size_t errsz)
{
    memset(rc, 0, sizeof *rc);
    rc->err = err;
    rc->errsz = errsz;
    if (!f) return ah_errf(AH_ERR_RANGE, err, errsz, "the figure is NULL.");
    rc->f = f;
    rc->width = f->width ? f->width : AH_PLOT_DEFAULT_WIDTH;
    rc->height = f->height ? f->height : AH_PLOT_DEFAULT_HEIGHT;
    if (rc->width < 300 || rc->width > 10000 || rc->height < 200 || rc->height > 10000)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "figure size %d x %d is outside 300..10000 x 200..10000 pixels.",
                       rc->width, rc->height);
    if (!f->panels || f->n_panels < 1 || f->n_panels > AH_PLOT_MAX_PANELS)
        return ah_errf(AH_ERR_RANGE, err, errsz, "the figure has %zu panels; it takes 1 to %d.",
                       f->n_panels, AH_PLOT_MAX_PANELS);
    rc->np = f->n_panels;
    ah_status st = check_text(f->title, "the figure title", err, errsz);
    if (st) return st;

    char who[320];
    for (size_t p = 0; p < rc->np; p++) {
        const ah_panel *pa = &f->panels[p];
        if (!pa->series || pa->n_series < 1 || pa->n_series > AH_PLOT_MAX_SERIES)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "panel %zu has %zu series; a panel takes 1 to %d.", p, pa->n_series,
                           AH_PLOT_MAX_SERIES);
        if ((int)pa->legend < 0 || pa->legend > AH_LEGEND_OUTSIDE_RIGHT)
            return ah_errf(AH_ERR_RANGE, err, errsz, "panel %zu: unknown legend position %d.", p,
                           (int)pa->legend);
        if (!(pa->height >= 0.0 && pa->height <= 100.0))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "panel %zu: relative height %g is outside 0..100.", p, pa->height);
        snprintf(who, sizeof who, "panel %zu x axis", p);
        if ((st = check_axis(&pa->x, who, err, errsz))) return st;
        snprintf(who, sizeof who, "panel %zu y axis", p);
        if ((st = check_axis(&pa->y, who, err, errsz))) return st;
        if (pa->legend == AH_LEGEND_OUTSIDE_RIGHT) rc->right_legend = 1;
        rc->g[p].band_only = 1;
        for (size_t s = 0; s < pa->n_series; s++) {
            const ah_series *se = &pa->series[s];
            series_name(who, sizeof who, p, s, se);
            if ((st = check_series(se, x_axis(rc, p), &pa->y, who, err, errsz))) return st;
            if (se->kind != AH_SERIES_BAND) rc->g[p].band_only = 0;
        }
    }
    return AH_OK;
}

/* The world windows: each panel's x range (shared or its own) and y range, with margins. */
static void windows(rctx *rc, const ah_figure *f)
{
    double sxlo = INFINITY, sxhi = -INFINITY;
    int smarked = 0;
    if (f->share_x)
        for (size_t p = 0; p < rc->np; p++) x_extent(rc, p, &sxlo, &sxhi, &smarked);
    for (size_t p = 0; p < rc->np; p++) {
        const ah_panel *pa = &f->panels[p];
        geom *g = &rc->g[p];
        int marked = smarked;
        g->xmin = sxlo;
        g->xmax = sxhi;
        if (!f->share_x) {
            g->xmin = INFINITY;
            g->xmax = -INFINITY;
            x_extent(rc, p, &g->xmin, &g->xmax, &marked);
        }
        finish_range(x_axis(rc, p), &g->xmin, &g->xmax, marked ? 0.03 : 0.0);
        if (g->band_only) {
            g->ymin = 0.0;
            g->ymax = 1.0;
            continue;
        }
        g->ymin = INFINITY;
        g->ymax = -INFINITY;
        for (size_t s = 0; s < pa->n_series; s++) {
            const ah_series *se = &pa->series[s];
            if (se->kind == AH_SERIES_BAND) continue;
            size_t nv = se->kind == AH_SERIES_SEGMENTS ? 2 * se->n : se->n;
            for (size_t i = 0; i < nv; i++) {
                widen(&g->ymin, &g->ymax, to_world(&pa->y, se->y[i]));
                if (se->kind == AH_SERIES_ENVELOPE || se->kind == AH_SERIES_RECTS)
                    widen(&g->ymin, &g->ymax, to_world(&pa->y, se->y_upper[i]));
            }
        }
        finish_range(&pa->y, &g->ymin, &g->ymax, 0.05);
    }
}

/* The viewports, top to bottom: each panel's share of the height left by the margins. */
static ah_status viewports(rctx *rc, const ah_figure *f, char *err, size_t errsz)
{
    double W = rc->width, H = rc->height;
    size_t skip;
    double top = (f->title && *f->title)
                     ? (title_break(f->title, W, &skip) ? M_TOP_TITLE2 : M_TOP_TITLE)
                     : M_TOP;
    double gap = f->share_x ? M_GAP_SHARED : M_GAP;
    double avail = H - top - M_BOTTOM - gap * (double)(rc->np - 1);
    double wsum = 0.0;
    for (size_t p = 0; p < rc->np; p++)
        wsum += f->panels[p].height > 0.0 ? f->panels[p].height : 1.0;
    double y = H - top;
    for (size_t p = 0; p < rc->np; p++) {
        double w = f->panels[p].height > 0.0 ? f->panels[p].height : 1.0;
        double h = avail * w / wsum;
        if (h < MIN_PANEL_PX)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "panel %zu would be %.0f pixels tall; make the figure taller than "
                           "%d pixels or the panel relatively higher.",
                           p, h, rc->height);
        geom *g = &rc->g[p];
        g->vx0 = M_LEFT / W;
        g->vx1 = 1.0 - (rc->right_legend ? legend_margin(f, W) : M_RIGHT) / W;
        g->vy1 = y / H;
        g->vy0 = (y - h) / H;
        y -= h + gap;
    }
    return AH_OK;
}

static ah_status prepare(rctx *rc, const ah_figure *f, char *err, size_t errsz)
{
    ah_status st = check_figure(rc, f, err, errsz);
    if (st) return st;
    windows(rc, f);
    return viewports(rc, f, err, errsz);
}

/* ---- primitives: trace, then PLplot ---------------------------------------------------- */

static void trace(rctx *rc, ah_draw_kind k, size_t p, size_t s, size_t idx, int cat, size_t n,
                  const double *x, const double *y, const char *text)
{
    if (!rc->f->trace || rc->quiet) return;
    ah_draw d = {k, p, s, idx, cat, n, x, y, text, 0.0, 0.0};
    if (k == AH_DRAW_WINDOW) d.columns = (rc->g[p].vx1 - rc->g[p].vx0) * rc->width;
    if (k == AH_DRAW_WINDOW) d.rows = (rc->g[p].vy1 - rc->g[p].vy0) * rc->height;
    rc->f->trace(rc->f->trace_ctx, &d);
}

static double *scratch(double **buf, size_t *cap, size_t n)
{
    if (n > *cap) {
        double *b = realloc(*buf, n * sizeof *b);
        if (!b) return NULL;
        *buf = b;
        *cap = n;
    }
    return *buf;
}

static ah_status nomem(rctx *rc)
{
    return ah_errf(AH_ERR_NOMEM, rc->err, rc->errsz, "out of memory while laying out a figure.");
}

static ah_status colour(rctx *rc, ah_rgb c, double a, int *out)
{
    for (int i = COL_FIRST_FREE; i < rc->ncol; i++)
        if (rc->col[i].r == c.r && rc->col[i].g == c.g && rc->col[i].b == c.b &&
            rc->alpha[i] == a) {
            *out = i;
            return AH_OK;
        }
    if (rc->ncol >= COL_MAX)
        return ah_errf(AH_ERR_RANGE, rc->err, rc->errsz,
                       "the figure uses more than %d colours.", COL_MAX - COL_FIRST_FREE);
    int i = rc->ncol++;
    rc->col[i] = c;
    rc->alpha[i] = a;
    if (rc->live) plscol0a(i, c.r, c.g, c.b, a);
    *out = i;
    return AH_OK;
}

/* Hatch over an opaque fill: black on light colours, white on dark ones. */
static ah_status contrast(rctx *rc, ah_rgb fill, int *out)
{
    ah_rgb black = {0, 0, 0}, white = {255, 255, 255};
    return ah_plot_luma(fill) > 0.45 ? colour(rc, black, 0.4, out) : colour(rc, white, 0.8, out);
}

static void limits(const rctx *rc, size_t p, double lim[4])
{
    const geom *g = &rc->g[p];
    double sx = g->xmax - g->xmin, sy = g->ymax - g->ymin;
    lim[0] = g->xmin - LIMIT_SPANS * sx;
    lim[1] = g->xmax + LIMIT_SPANS * sx;
    lim[2] = g->ymin - LIMIT_SPANS * sy;
    lim[3] = g->ymax + LIMIT_SPANS * sy;
}

static int inside(const double lim[4], double x, double y)
{
    return x >= lim[0] && x <= lim[1] && y >= lim[2] && y <= lim[3];
}

/* Liang-Barsky: clips the segment to lim; returns 0 when nothing is left, and sets *cut0 /
 * *cut1 when the start / end was moved. */
static int clip_segment(const double lim[4], double *x0, double *y0, double *x1, double *y1,
                        int *cut0, int *cut1)
{
    double t0 = 0.0, t1 = 1.0, dx = *x1 - *x0, dy = *y1 - *y0;
    double pk[4] = {-dx, dx, -dy, dy};
    double qk[4] = {*x0 - lim[0], lim[1] - *x0, *y0 - lim[2], lim[3] - *y0};
    for (int k = 0; k < 4; k++) {
        if (pk[k] == 0.0) {
            if (qk[k] < 0.0) return 0;
            continue;
        }
        double r = qk[k] / pk[k];
        if (pk[k] < 0.0) {
            if (r > t1) return 0;
            if (r > t0) t0 = r;
        } else {
            if (r < t0) return 0;
            if (r < t1) t1 = r;
        }
    }
    double ax = *x0, ay = *y0;
    *cut0 = t0 > 0.0;
    *cut1 = t1 < 1.0;
    if (*cut0) {
        *x0 = ax + t0 * dx;
        *y0 = ay + t0 * dy;
    }
    if (*cut1) {
        *x1 = ax + t1 * dx;
        *y1 = ay + t1 * dy;
    }
    return 1;
}

static void line_out(rctx *rc, size_t p, size_t s, size_t n, const double *x, const double *y)
{
    trace(rc, AH_DRAW_LINE, p, s, 0, -1, n, x, y, NULL);
    if (rc->live) plline((PLINT)n, x, y);
}

static ah_status emit_line(rctx *rc, size_t p, size_t s, size_t n, const double *x,
                           const double *y)
{
    double lim[4];
    limits(rc, p, lim);
    size_t i = 0;
    while (i < n && inside(lim, x[i], y[i])) i++;
    if (i == n) {
        line_out(rc, p, s, n, x, y);
        return AH_OK;
    }
    /* Rare: far outside a fixed range.  Runs of clipped segments, each a polyline. */
    double *cx = scratch(&rc->buf2, &rc->cap2, 4 * n);
    if (!cx) return nomem(rc);
    double *cy = cx + 2 * n;
    size_t m = 0;
    for (size_t k = 0; k + 1 < n; k++) {
        double x0 = x[k], y0 = y[k], x1 = x[k + 1], y1 = y[k + 1];
        int cut0, cut1;
        if (!clip_segment(lim, &x0, &y0, &x1, &y1, &cut0, &cut1)) {
            if (m >= 2) line_out(rc, p, s, m, cx, cy);
            m = 0;
            continue;
        }
        if (m == 0 || cut0) {
            if (m >= 2) line_out(rc, p, s, m, cx, cy);
            cx[0] = x0;
            cy[0] = y0;
            m = 1;
        }
        cx[m] = x1;
        cy[m] = y1;
        m++;
        if (cut1) {
            line_out(rc, p, s, m, cx, cy);
            m = 0;
        }
    }
    if (m >= 2) line_out(rc, p, s, m, cx, cy);
    return AH_OK;
}

/* Sutherland-Hodgman against one side of lim: side 0..3 = x >= lim0, x <= lim1, y >= lim2,
 * y <= lim3. */
static size_t clip_polygon_side(const double *ix, const double *iy, size_t n, double *ox,
                                double *oy, const double lim[4], int side)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        size_t j = (i + 1) % n;
        double a = side < 2 ? ix[i] : iy[i], b = side < 2 ? ix[j] : iy[j];
        double l = lim[side];
        int ain = (side % 2 == 0) ? a >= l : a <= l;
        int bin = (side % 2 == 0) ? b >= l : b <= l;
        if (ain) {
            ox[m] = ix[i];
            oy[m] = iy[i];
            m++;
        }
        if (ain != bin) {
            double t = (l - a) / (b - a);
            ox[m] = ix[i] + t * (ix[j] - ix[i]);
            oy[m] = iy[i] + t * (iy[j] - iy[i]);
            if (side < 2)
                ox[m] = l;
            else
                oy[m] = l;
            m++;
        }
    }
    return m;
}

/* Fills polygon (x, y) in colour index ci (unless ci < 0) and then hatches it in hc (unless
 * hatch is NONE). */
static ah_status emit_fill(rctx *rc, size_t p, size_t s, size_t idx, int cat, size_t n,
                           const double *x, const double *y, int ci, ah_hatch hatch, int hc)
{
    double lim[4];
    limits(rc, p, lim);
    size_t i = 0;
    while (i < n && inside(lim, x[i], y[i])) i++;
    if (i < n) {
        /* Each side adds at most one vertex per crossing: 2n + 8 bounds all four passes. */
        size_t cap = 2 * n + 8;
        double *b = scratch(&rc->buf2, &rc->cap2, 4 * cap);
        if (!b) return nomem(rc);
        double *ax = b, *ay = b + cap, *bx = b + 2 * cap, *by = b + 3 * cap;
        memcpy(ax, x, n * sizeof *x);
        memcpy(ay, y, n * sizeof *y);
        for (int side = 0; side < 4 && n > 0; side++) {
            n = clip_polygon_side(ax, ay, n, bx, by, lim, side);
            double *t = ax;
            ax = bx;
            bx = t;
            t = ay;
            ay = by;
            by = t;
        }
        if (n < 3) return AH_OK;
        x = ax;
        y = ay;
    }
    trace(rc, AH_DRAW_FILL, p, s, idx, cat, n, x, y, NULL);
    if (!rc->live) return AH_OK;
    if (ci >= 0) {
        plpsty(0);
        plcol0(ci);
        plfill((PLINT)n, x, y);
    }
    if (hatch != AH_HATCH_NONE) {
        plwidth(1.0);
        plpsty((PLINT)hatch);
        plcol0(hc);
        plfill((PLINT)n, x, y);
        plpsty(0);
    }
    return AH_OK;
}

static const char *marker_glyph(ah_marker m)
{
    /* Unicode geometric shapes, which DejaVu Sans (Debian's default sans) covers. */
    switch (m) {
    case AH_MARKER_NONE:
    case AH_MARKER_DISC: return "\u25CF";
    case AH_MARKER_SQUARE: return "\u25A0";
    case AH_MARKER_TRIANGLE: return "\u25B2";
    case AH_MARKER_DIAMOND: return "\u25C6";
    case AH_MARKER_CIRCLE: return "\u25CB";
    case AH_MARKER_OPEN_SQUARE: return "\u25A1";
    case AH_MARKER_OPEN_TRIANGLE: return "\u25B3";
    case AH_MARKER_CROSS: return "\u00D7";
    case AH_MARKER_COUNT: break;
    }
    return "\u25CF";
}

/* Markers at the points inside the overflow guard. */
static ah_status emit_points(rctx *rc, size_t p, size_t s, size_t n, const double *x,
                             const double *y, ah_marker m)
{
    double lim[4];
    limits(rc, p, lim);
    size_t i = 0;
    while (i < n && inside(lim, x[i], y[i])) i++;
    if (i < n) {
        double *cx = scratch(&rc->buf2, &rc->cap2, 2 * n);
        if (!cx) return nomem(rc);
        double *cy = cx + n;
        size_t k = 0;
        for (i = 0; i < n; i++)
            if (inside(lim, x[i], y[i])) {
                cx[k] = x[i];
                cy[k] = y[i];
                k++;
            }
        if (k == 0) return AH_OK;
        n = k;
        x = cx;
        y = cy;
    }
    trace(rc, AH_DRAW_POINTS, p, s, 0, -1, n, x, y, NULL);
    if (rc->live) {
        plschr(0.0, MARKER_SCALE);
        plstring((PLINT)n, x, y, marker_glyph(m));
        plschr(0.0, 1.0);
    }
    return AH_OK;
}

static void set_line(const ah_style *st)
{
    pllsty((PLINT)st->dash + 1);
    plwidth(st->width > 0.0 ? st->width : 2.0);
}

/* Transforms n x values (axis ax) and n y values (axis ay) into the scratch buffer. */
static ah_status transform(rctx *rc, size_t n, const double *x, const ah_axis *ax,
                           const double *y, const ah_axis *ay, double **tx, double **ty)
{
    double *b = scratch(&rc->buf, &rc->cap, 2 * n);
    if (!b) return nomem(rc);
    *tx = b;
    *ty = b + n;
    for (size_t i = 0; i < n; i++) {
        (*tx)[i] = to_world(ax, x[i]);
        (*ty)[i] = to_world(ay, y[i]);
    }
    return AH_OK;
}

/* ---- series ---------------------------------------------------------------------------- */

/* Min/max decimation of a polyline whose x never decreases (a time series), to what the
 * picture can show: of each run of consecutive vertices that fall in one pixel column, the
 * lowest and the highest are kept, in their order.  Every column's extremes survive (so do
 * peaks one step wide), the column's vertical stroke is the one the whole run would paint,
 * and nothing drawn is invented: every vertex kept is an input vertex.
 * Compacts x, y in place and returns the new count; lines with fewer than
 * AH_PLOT_DECIMATE_FACTOR vertices per column, or whose x decreases, are left whole. */
static size_t decimate(const rctx *rc, size_t p, size_t n, double *x, double *y)
{
    const geom *g = &rc->g[p];
    double cols = (g->vx1 - g->vx0) * rc->width;
    if (!(cols >= 1.0) || (double)n <= AH_PLOT_DECIMATE_FACTOR * cols) return n;
    for (size_t i = 1; i < n; i++)
        if (x[i] < x[i - 1]) return n;
    double scale = cols / (g->xmax - g->xmin);
    size_t out = 0, i = 0;
    while (i < n) {
        double c = floor((x[i] - g->xmin) * scale);
        size_t j = i, lo = i, hi = i;
        while (j + 1 < n && floor((x[j + 1] - g->xmin) * scale) == c) {
            j++;
            if (y[j] < y[lo]) lo = j;
            if (y[j] > y[hi]) hi = j;
        }
        size_t keep[2] = {lo < hi ? lo : hi, lo < hi ? hi : lo};
        for (int k = 0; k < 2; k++) {
            if (k > 0 && keep[k] == keep[k - 1]) continue;
            x[out] = x[keep[k]];
            y[out] = y[keep[k]];
            out++;
        }
        i = j + 1;
    }
    return out;
}

static ah_status draw_line(rctx *rc, size_t p, size_t s, const ah_series *se)
{
    double *x, *y;
    int ci;
    ah_status st = transform(rc, se->n, se->x, x_axis(rc, p), se->y, &rc->f->panels[p].y, &x, &y);
    if (st || (st = colour(rc, se->style.colour, 1.0, &ci))) return st;
    if (rc->live) {
        plcol0(ci);
        set_line(&se->style);
    }
    /* markers mark every vertex: such a line is drawn whole */
    size_t n = se->style.marker == AH_MARKER_NONE ? decimate(rc, p, se->n, x, y) : se->n;
    if ((st = emit_line(rc, p, s, n, x, y))) return st;
    if (rc->live) pllsty(1);
    if (se->style.marker != AH_MARKER_NONE)
        return emit_points(rc, p, s, se->n, x, y, se->style.marker);
    return AH_OK;
}

/* ---- point labels ----------------------------------------------------------------------- *
 * Each label goes to the one of eight places around its point (right-up first) that
 * collides least with what the panel shows: other labels already placed (worst), other
 * markers, the lines' segments, and the frame.  Sizes are estimated from the text height the
 * figure is drawn at, so the dry run places them exactly where the drawing does. */

#define LABEL_PX (13.0 * LABEL_SCALE) /* text height on the page, pixels */
#define LABEL_CHAR_PX (0.7 * LABEL_PX)
#define MARKER_PX 4.0                  /* marker radius */

typedef struct {
    double x0, y0, x1, y1;
} box;

static double px_x(const rctx *rc, size_t p, double wx)
{
    const geom *g = &rc->g[p];
    return (g->vx0 + (wx - g->xmin) / (g->xmax - g->xmin) * (g->vx1 - g->vx0)) * rc->width;
}

static double px_y(const rctx *rc, size_t p, double wy)
{
    const geom *g = &rc->g[p];
    return (g->vy0 + (wy - g->ymin) / (g->ymax - g->ymin) * (g->vy1 - g->vy0)) * rc->height;
}

static int boxes_meet(const box *a, const box *b)
{
    return a->x0 < b->x1 && b->x0 < a->x1 && a->y0 < b->y1 && b->y0 < a->y1;
}

/* Does segment (ax, ay)-(bx, by) cross box r?  Liang-Barsky on the box. */
static int segment_meets(const box *r, double ax, double ay, double bx, double by)
{
    double lim[4] = {r->x0, r->x1, r->y0, r->y1};
    int c0, c1;
    return clip_segment(lim, &ax, &ay, &bx, &by, &c0, &c1);
}

/* Every marker and line vertex of panel p in pixels: xy[2k], xy[2k+1]; line[k] tells whether
 * vertex k starts a segment to vertex k+1. */
static ah_status panel_obstacles(rctx *rc, size_t p, double **xy_out, unsigned char **seg_out,
                                 size_t *n_out)
{
    const ah_panel *pa = &rc->f->panels[p];
    const ah_axis *ax = x_axis(rc, p), *ay = &pa->y;
    size_t n = 0;
    for (size_t s = 0; s < pa->n_series; s++)
        if (pa->series[s].kind == AH_SERIES_LINE || pa->series[s].kind == AH_SERIES_POINTS)
            n += pa->series[s].n;
    double *xy = malloc((2 * n + 2) * sizeof *xy);
    unsigned char *seg = malloc(n + 1);
    if (!xy || !seg) {
        free(xy);
        free(seg);
        return nomem(rc);
    }
    size_t k = 0;
    for (size_t s = 0; s < pa->n_series; s++) {
        const ah_series *se = &pa->series[s];
        if (se->kind != AH_SERIES_LINE && se->kind != AH_SERIES_POINTS) continue;
        for (size_t i = 0; i < se->n; i++, k++) {
            xy[2 * k] = px_x(rc, p, to_world(ax, se->x[i]));
            xy[2 * k + 1] = px_y(rc, p, to_world(ay, se->y[i]));
            seg[k] = se->kind == AH_SERIES_LINE && i + 1 < se->n;
        }
    }
    *xy_out = xy;
    *seg_out = seg;
    *n_out = k;
    return AH_OK;
}

/* What a label box b for the point at (px, py) costs, in pixels' terms: outside the frame,
 * over another label, over a marker, nearer to another marker than to its own point, or
 * crossing lines (xy, seg: the panel's obstacles). */
static double label_cost(const rctx *rc, const box *b, const box *frame, double px, double py,
                         const double *xy, const unsigned char *seg, size_t nob)
{
    double cost = 0.0;
    if (b->x0 < frame->x0 || b->x1 > frame->x1 || b->y0 < frame->y0 || b->y1 > frame->y1)
        cost += 1000.0;
    for (size_t k = 0; k < rc->n_labels; k++) {
        box o = {rc->labels[k][0], rc->labels[k][1], rc->labels[k][2], rc->labels[k][3]};
        if (boxes_meet(b, &o)) cost += 100.0;
    }
    int crossings = 0, nearer = 0;
    /* the label must read as its own point's: a marker nearer to the label's centre than its
     * own point is (two points a few pixels apart, 4 and 5 of Figure 2) makes it ambiguous */
    double bx = 0.5 * (b->x0 + b->x1), by = 0.5 * (b->y0 + b->y1);
    double own = hypot(bx - px, by - py);
    for (size_t k = 0; k < nob; k++) {
        double mx = xy[2 * k], my = xy[2 * k + 1];
        if (fabs(mx - px) < 0.5 && fabs(my - py) < 0.5) continue; /* its own point */
        box m = {mx - MARKER_PX, my - MARKER_PX, mx + MARKER_PX, my + MARKER_PX};
        if (!seg[k] && boxes_meet(b, &m)) cost += 20.0;
        if (!seg[k] && !nearer && hypot(bx - mx, by - my) < own) nearer = 1;
        if (seg[k] && crossings < 20 && segment_meets(b, mx, my, xy[2 * k + 2], xy[2 * k + 3]))
            crossings++;
    }
    return cost + 3.0 * crossings + 30.0 * nearer;
}

static ah_status place_labels(rctx *rc, size_t p, size_t s, const ah_series *se, const double *x,
                              const double *y)
{
    double lim[4];
    limits(rc, p, lim);
    if (rc->label_panel != p) {
        rc->n_labels = 0;
        rc->label_panel = p;
    }
    double *xy = NULL;
    unsigned char *seg = NULL;
    size_t nob = 0;
    ah_status st = panel_obstacles(rc, p, &xy, &seg, &nob);
    if (st) return st;
    const geom *g = &rc->g[p];
    /* inside the frame by a few pixels: the text must not touch its lines */
    box frame = {g->vx0 * rc->width + 3.0, g->vy0 * rc->height + 3.0, g->vx1 * rc->width - 3.0,
                 g->vy1 * rc->height - 3.0};
    char buf[TEXT_BUF];
    if (rc->live) {
        plcol0(COL_FG);
        plschr(0.0, LABEL_SCALE);
    }
    for (size_t i = 0; i < se->n && !st; i++) {
        if (!se->text[i] || !*se->text[i] || !inside(lim, x[i], y[i])) continue;
        /* width from the characters (UTF-8 continuation bytes do not count) */
        size_t chars = 0;
        for (const unsigned char *c = (const unsigned char *)se->text[i]; *c; c++)
            chars += (*c & 0xC0) != 0x80;
        double w = chars * LABEL_CHAR_PX + 2.0, h = LABEL_PX, gap = MARKER_PX + 2.0;
        double px = px_x(rc, p, x[i]), py = px_y(rc, p, y[i]);
        /* the box's lower-left corner for each candidate: right-up, left-up, right-down,
         * left-down, right, left, up, down */
        const double cx[8] = {px + gap,     px - gap - w, px + gap,         px - gap - w,
                              px + gap,     px - gap - w, px - w / 2,       px - w / 2};
        const double cy[8] = {py + gap / 2, py + gap / 2, py - gap / 2 - h, py - gap / 2 - h,
                              py - h / 2,   py - h / 2,   py + gap,         py - gap - h};
        int best = 0;
        double best_cost = INFINITY;
        for (int c = 0; c < 8; c++) {
            box b = {cx[c], cy[c], cx[c] + w, cy[c] + h};
            /* c * 0.01: ties keep the preferred order (the costs are whole numbers) */
            double cost = c * 0.01 + label_cost(rc, &b, &frame, px, py, xy, seg, nob);
            if (cost < best_cost) {
                best_cost = cost;
                best = c;
            }
        }
        if (rc->n_labels == rc->cap_labels) {
            size_t cap = rc->cap_labels ? 2 * rc->cap_labels : 32;
            double(*nl)[4] = realloc(rc->labels, cap * sizeof *nl);
            if (!nl) {
                st = nomem(rc);
                break;
            }
            rc->labels = nl;
            rc->cap_labels = cap;
        }
        double *L = rc->labels[rc->n_labels++];
        L[0] = cx[best];
        L[1] = cy[best];
        L[2] = cx[best] + w;
        L[3] = cy[best] + h;
        /* plptex's reference, at half the text's height: its end nearest the point (the
         * left end right of the point, the right end left of it, the middle above or below),
         * so that a text wider than estimated grows away from its point */
        static const double just[8] = {0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.5, 0.5};
        double ax = cx[best] + just[best] * w;
        double tx[1] = {g->xmin + (ax / rc->width - g->vx0) / (g->vx1 - g->vx0) *
                                      (g->xmax - g->xmin)};
        double ty[1] = {g->ymin + ((cy[best] + h / 2) / rc->height - g->vy0) /
                                      (g->vy1 - g->vy0) * (g->ymax - g->ymin)};
        trace(rc, AH_DRAW_TEXT, p, s, i, -1, 1, tx, ty, se->text[i]);
        if (rc->live)
            plptex(tx[0], ty[0], 1.0, 0.0, just[best], pl_text(buf, sizeof buf, se->text[i]));
    }
    if (rc->live) plschr(0.0, 1.0);
    free(xy);
    free(seg);
    return st;
}

static ah_status draw_points(rctx *rc, size_t p, size_t s, const ah_series *se)
{
    double *x, *y;
    int ci;
    ah_status st = transform(rc, se->n, se->x, x_axis(rc, p), se->y, &rc->f->panels[p].y, &x, &y);
    if (st || (st = colour(rc, se->style.colour, 1.0, &ci))) return st;
    if (rc->live) plcol0(ci);
    if ((st = emit_points(rc, p, s, se->n, x, y, se->style.marker))) return st;
    if (!se->text) return AH_OK;

    return place_labels(rc, p, s, se, x, y);
}

static ah_status draw_envelope(rctx *rc, size_t p, size_t s, const ah_series *se)
{
    size_t n = se->n;
    const ah_axis *ax = x_axis(rc, p), *ay = &rc->f->panels[p].y;
    double *b = scratch(&rc->buf, &rc->cap, 7 * n);
    if (!b) return nomem(rc);
    double *x = b, *lo = b + n, *hi = b + 2 * n, *px = b + 3 * n, *py = b + 5 * n;
    for (size_t i = 0; i < n; i++) {
        x[i] = to_world(ax, se->x[i]);
        lo[i] = to_world(ay, se->y[i]);
        hi[i] = to_world(ay, se->y_upper[i]);
    }
    /* The polygon runs along the lower curve and back along the upper one. */
    for (size_t i = 0; i < n; i++) {
        px[i] = x[i];
        py[i] = lo[i];
        px[n + i] = x[n - 1 - i];
        py[n + i] = hi[n - 1 - i];
    }
    int tint = -1, line;
    ah_status st = colour(rc, se->style.colour, 1.0, &line);
    if (st) return st;
    if (!se->style.no_fill && (st = colour(rc, se->style.colour, ENVELOPE_ALPHA, &tint)))
        return st;
    if ((st = emit_fill(rc, p, s, 0, -1, 2 * n, px, py, tint, se->style.hatch, line))) return st;
    if (rc->live) {
        plcol0(line);
        set_line(&se->style);
    }
    if ((st = emit_line(rc, p, s, n, x, lo)) || (st = emit_line(rc, p, s, n, x, hi))) return st;
    if (rc->live) pllsty(1);
    return AH_OK;
}

#define HATCH_MIN_PX 14.0

/* A category's fill colour (-1 for a hatch-only category) and its hatch's colour: the
 * contrast colour over a fill, the category's own colour on white. */
static ah_status category_colours(rctx *rc, const ah_style *cs, int *fill, int *hc)
{
    *fill = -1;
    if (cs->no_fill) return colour(rc, cs->colour, 1.0, hc);
    ah_status st = colour(rc, cs->colour, 1.0, fill);
    return st ? st : contrast(rc, cs->colour, hc);
}

/* The rectangle of the run of equal categories starting at step i (its last step in *j),
 * widened to min_px (px_world: world x units per pixel) and clipped to lim: returns 0 when it
 * has no category or nothing of it is inside the frame. */
static int band_run(const ah_axis *ax, const ah_series *se, double px_world, const double *lim,
                    size_t i, size_t *j, double *x0, double *x1)
{
    int c = se->category[i];
    /* A run of equal categories is one rectangle: per-step mode arrays would otherwise
     * produce thousands of touching rectangles. */
    *j = i;
    while (*j + 1 < se->n && se->category[*j + 1] == c) (*j)++;
    if (c < 0) return 0;
    *x0 = to_world(ax, se->x[i]);
    *x1 = to_world(ax, se->x[*j + 1]);
    double min_w = se->min_px * px_world;
    if (*x1 - *x0 < min_w) {
        double mid = 0.5 * (*x0 + *x1);
        *x0 = mid - 0.5 * min_w;
        *x1 = mid + 0.5 * min_w;
    }
    if (*x0 < lim[0]) *x0 = lim[0];
    if (*x1 > lim[1]) *x1 = lim[1];
    return *x1 > *x0;
}

/* parts: 1 the fill, 2 the hatch, 3 both; only: the category to draw, or -1 for all. */
static ah_status band_pass(rctx *rc, size_t p, size_t s, const ah_series *se, int only,
                           int parts)
{
    const geom *g = &rc->g[p];
    double lo = se->row_hi > 0.0 ? se->row_lo : 0.0, hi = se->row_hi > 0.0 ? se->row_hi : 1.0;
    double y0 = g->ymin + lo * (g->ymax - g->ymin), y1 = g->ymin + hi * (g->ymax - g->ymin);
    /* World units per pixel, for min_px and the hatch's room. */
    double px_world = (g->xmax - g->xmin) / ((g->vx1 - g->vx0) * rc->width);
    double lim[4];
    limits(rc, p, lim);
    const ah_axis *ax = x_axis(rc, p);
    size_t i = 0, j;
    while (i < se->n) {
        double x0, x1;
        int c = se->category[i];
        if (band_run(ax, se, px_world, lim, i, &j, &x0, &x1) && (only < 0 || c == only)) {
            const ah_style *cs = &se->categories[c].style;
            double rx[4] = {x0, x1, x1, x0}, ry[4] = {y0, y0, y1, y1};
            int fill, hc;
            ah_status st = category_colours(rc, cs, &fill, &hc);
            /* a hatch needs room to show (its lines are ~1.5 mm apart): a segment
             * narrower than HATCH_MIN_PX is filled plainly, which keeps a strip of a
             * thousand short runs from costing a thousand hatch paths in the SVG */
            ah_hatch h = (x1 - x0) / px_world >= HATCH_MIN_PX ? cs->hatch : AH_HATCH_NONE;
            if (cs->no_fill) h = cs->hatch; /* a hatch-only category has nothing else */
            if (!(parts & 1)) fill = -1;
            if (!(parts & 2)) h = AH_HATCH_NONE;
            if (!st && (fill >= 0 || h != AH_HATCH_NONE))
                st = emit_fill(rc, p, s, i, c, 4, rx, ry, fill, h, hc);
            if (st) return st;
        }
        i = j + 1;
    }
    return AH_OK;
}

static ah_status draw_band(rctx *rc, size_t p, size_t s, const ah_series *se)
{
    /* In an SVG, a band whose rectangles do not overlap (no widening) is drawn one category
     * after the other, fills first, then hatches: svg_compact.c folds consecutive
     * rectangles of one colour into one path (about 60 % of a band's bytes), and
     * rectangles that do not overlap look the same in any order. The raster files draw in
     * time order. The hatch pass is not traced again. */
    if (!rc->svg || se->min_px > 0.0) return band_pass(rc, p, s, se, -1, 3);
    ah_status st = AH_OK;
    for (int c = 0; c < (int)se->n_categories && !st; c++) st = band_pass(rc, p, s, se, c, 1);
    rc->quiet = 1;
    for (int c = 0; c < (int)se->n_categories && !st; c++) st = band_pass(rc, p, s, se, c, 2);
    rc->quiet = 0;
    return st;
}

/* Each rectangle filled in its category's colour (hatched over in the contrast colour), as
 * a band's segments are, so a histogram or a stacked bar reads like the mode strip. */
static ah_status draw_rects(rctx *rc, size_t p, size_t s, const ah_series *se)
{
    const ah_axis *ax = x_axis(rc, p), *ay = &rc->f->panels[p].y;
    const geom *g = &rc->g[p];
    double px_world = (g->xmax - g->xmin) / ((g->vx1 - g->vx0) * rc->width);
    for (size_t i = 0; i < se->n; i++) {
        int c = se->category[i];
        if (c < 0) continue;
        double x0 = to_world(ax, se->x[i]), x1 = to_world(ax, se->x_upper[i]);
        double y0 = to_world(ay, se->y[i]), y1 = to_world(ay, se->y_upper[i]);
        if (!(x1 > x0) || !(y1 > y0)) continue;
        const ah_style *cs = &se->categories[c].style;
        double rx[4] = {x0, x1, x1, x0}, ry[4] = {y0, y0, y1, y1};
        int fill, hc;
        ah_status st = category_colours(rc, cs, &fill, &hc);
        ah_hatch h = (x1 - x0) / px_world >= HATCH_MIN_PX || cs->no_fill ? cs->hatch
                                                                         : AH_HATCH_NONE;
        if (!st) st = emit_fill(rc, p, s, i, c, 4, rx, ry, fill, h, hc);
        if (st) return st;
    }
    return AH_OK;
}

/* Each segment as its own two-point line (contours: marching squares gives them unordered). */
static ah_status draw_segments(rctx *rc, size_t p, size_t s, const ah_series *se)
{
    double *x, *y;
    int ci;
    ah_status st = transform(rc, 2 * se->n, se->x, x_axis(rc, p), se->y, &rc->f->panels[p].y,
                             &x, &y);
    if (st || (st = colour(rc, se->style.colour, 1.0, &ci))) return st;
    if (rc->live) {
        plcol0(ci);
        set_line(&se->style);
    }
    double lim[4];
    limits(rc, p, lim);
    for (size_t i = 0; i < se->n; i++) {
        double x0 = x[2 * i], y0 = y[2 * i], x1 = x[2 * i + 1], y1 = y[2 * i + 1];
        int c0, c1;
        if (!clip_segment(lim, &x0, &y0, &x1, &y1, &c0, &c1)) continue;
        double sx[2] = {x0, x1}, sy[2] = {y0, y1};
        trace(rc, AH_DRAW_LINE, p, s, i, -1, 2, sx, sy, NULL);
        if (rc->live) plline(2, sx, sy);
    }
    if (rc->live) pllsty(1);
    return AH_OK;
}

/* ---- axes, labels, legend ------------------------------------------------------------- */

static void draw_grid(const rctx *rc, size_t p)
{
    if (rc->g[p].band_only) return;
    plcol0(COL_GRID);
    plwidth(1.0);
    pllsty(1);
    plbox(x_axis(rc, p)->log ? "gl" : "g", 0.0, 0, rc->f->panels[p].y.log ? "gl" : "g", 0.0, 0);
}

/* Numbers for a log axis at 1, 2, 5 (or 1..9, or whole decades) times powers of ten, as
 * plain numbers.  PLplot's 'l' labels only the decades as 10^k, which leaves a P-V diagram
 * spanning one decade of volume with a single number. */
static void log_numbers(const char *side, double lo, double hi, double disp, double just)
{
    static const double sets[3][9] = {{1}, {1, 2, 5}, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
    static const int sizes[3] = {1, 3, 9};
    int k0 = (int)floor(lo), k1 = (int)ceil(hi);
    int step = (k1 - k0 + 7) / 8; /* at most about 8 decades labelled */
    if (step < 1) step = 1;
    int set = 0;
    for (set = 0; set < 2; set++) { /* the sparsest set giving at least three numbers */
        int n = 0;
        for (int k = k0; k <= k1; k += step)
            for (int m = 0; m < sizes[set]; m++) {
                double lv = log10(sets[set][m]) + k;
                n += lv >= lo - 1e-9 && lv <= hi + 1e-9;
            }
        if (n >= 3) break;
    }
    char buf[32];
    for (int k = k0; k <= k1; k += step)
        for (int m = 0; m < sizes[set]; m++) {
            double lv = log10(sets[set][m]) + k;
            if (lv < lo - 1e-9 || lv > hi + 1e-9) continue;
            snprintf(buf, sizeof buf, "%g", sets[set][m] * pow(10.0, k));
            plmtex(side, disp, (lv - lo) / (hi - lo), just, buf);
        }
}

/* The axis of a quantity whose values reach m in size, drawn in a power of 10^3 that keeps its
 * numbers short, the power written in the axis label ("fuel_energy_J (MJ)", "x (×10⁻³)"):
 * PLplot's own exponent, placed at the axis' top end, lands on the panel above it. */
void ah_plot_engineering_axis(ah_axis *a, const char *name, double m, char *unit, size_t n)
{
    if (!(m > 0) || !isfinite(m) || (m < 1e4 && m >= 1e-2)) return;
    int e = (int)floor(log10(m) / 3.0) * 3;
    a->scale = pow(10.0, -e);
    size_t len = strlen(name);
    if (e == 6 && len > 2 && strcmp(name + len - 2, "_J") == 0) snprintf(unit, n, "MJ");
    else if (e == 6 && len > 3 && strcmp(name + len - 3, "_Pa") == 0) snprintf(unit, n, "MPa");
    else {
        static const char *const sup[10] = {"⁰", "¹", "²", "³", "⁴", "⁵", "⁶", "⁷", "⁸", "⁹"};
        int k = snprintf(unit, n, "×10%s", e < 0 ? "⁻" : "");
        char digits[16];
        snprintf(digits, sizeof digits, "%d", e < 0 ? -e : e);
        for (const char *d = digits; *d && k > 0 && (size_t)k < n; d++)
            k += snprintf(unit + k, n - (size_t)k, "%s", sup[*d - '0']);
    }
    a->unit = unit;
}

/* The y label's distance from the frame (character heights): clear of the widest number
 * PLplot writes along a linear axis ("21.25" needs more room than the 5.0 that suits "2.4").
 * The numbers are PLplot's: its automatic tick step (pldtik's rule, from the decimal mantissa
 * of the range: 2, 1, 5 or 2 times a power of ten) with as many decimals as the step has. */
static double y_label_disp(const geom *g, const ah_axis *ay)
{
    double range = g->ymax - g->ymin;
    if (ay->log || ay->no_numbers || !(range > 0) || !isfinite(range)) return 5.0;
    double t1 = log10(range), np = floor(t1), t2;
    t1 -= np;
    if (t1 > 0.7781512503) t2 = 2.0;
    else if (t1 > 0.4771212549) t2 = 1.0;
    else if (t1 > 0.1760912591) t2 = 5.0, np -= 1;
    else t2 = 2.0, np -= 1;
    double step = t2 * pow(10.0, np);
    int dec = step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
    char a[64], b[64];
    int n = snprintf(a, sizeof a, "%.*f", dec, g->ymin);
    int m = snprintf(b, sizeof b, "%.*f", dec, g->ymax);
    int chars = n > m ? n : m;
    return fmin(fmax(5.0, 1.6 + 0.8 * chars), 6.0);
}

/* CAPTION records carry no coordinates; a pointer to nothing, not NULL, for the hook's
 * copies (memcpy of zero bytes from NULL is undefined) */
static const double caption_xy[1] = {0.0};

/* A panel's texts as they are drawn: the axis labels and (panel 0) the title's lines. */
typedef struct {
    char x[2 * AH_PLOT_MAX_TEXT + 8], y[2 * AH_PLOT_MAX_TEXT + 8];
    char line1[AH_PLOT_MAX_TEXT + 1], line2[AH_PLOT_MAX_TEXT + 1];
    int has_x, has_title, has_line2;
} captions;

/* The labels and the title fitted to the page (axis_label, title_break, then an ellipsis on
 * a title line with no separator in reach), traced in the dry and the live pass alike. */
static void panel_captions(rctx *rc, size_t p, captions *cp)
{
    const ah_figure *f = rc->f;
    const geom *g = &rc->g[p];
    memset(cp, 0, sizeof *cp);
    cp->has_x = !f->share_x || p == rc->np - 1;
    if (cp->has_x) {
        double cx = 0.5 * (g->vx0 + g->vx1) * rc->width;
        axis_label(cp->x, sizeof cp->x, x_axis(rc, p), 2.0 * fmin(cx, rc->width - cx) - 20.0);
        trace(rc, AH_DRAW_CAPTION, p, (size_t)-1, 0, -1, 0, caption_xy, caption_xy, cp->x);
    }
    double cy = 0.5 * (g->vy0 + g->vy1) * rc->height;
    axis_label(cp->y, sizeof cp->y, &f->panels[p].y, 2.0 * fmin(cy, rc->height - cy) - 20.0);
    trace(rc, AH_DRAW_CAPTION, p, (size_t)-1, 1, -1, 0, caption_xy, caption_xy, cp->y);
    if (p != 0 || !f->title || !*f->title) return;
    size_t skip, cut = title_break(f->title, rc->width, &skip);
    char head[AH_PLOT_MAX_TEXT + 1];
    const char *line1 = f->title;
    if (cut) {
        memcpy(head, f->title, cut);
        head[cut] = '\0';
        line1 = head;
    }
    size_t fit = (size_t)fmax(8.0, (rc->width - 60.0) / TITLE_FIT_CHAR_PX);
    ah_utf8_shorten(cp->line1, sizeof cp->line1, line1, fit);
    cp->has_title = 1;
    trace(rc, AH_DRAW_CAPTION, p, (size_t)-1, 2, -1, 0, caption_xy, caption_xy, cp->line1);
    if (cut) {
        ah_utf8_shorten(cp->line2, sizeof cp->line2, f->title + cut + skip, fit);
        cp->has_line2 = 1;
        trace(rc, AH_DRAW_CAPTION, p, (size_t)-1, 3, -1, 0, caption_xy, caption_xy, cp->line2);
    }
}

static void draw_axes(const rctx *rc, size_t p, const captions *cp)
{
    const ah_figure *f = rc->f;
    const geom *g = &rc->g[p];
    const ah_axis *ax = x_axis(rc, p), *ay = &f->panels[p].y;
    int bottom = cp->has_x;
    char xo[8], yo[8], buf[2 * sizeof cp->x + 1];
    /* Log axes get ticks from PLplot ('l') and numbers from log_numbers. */
    snprintf(xo, sizeof xo, "bc%s%s", ax->no_numbers ? "" : "st",
             ax->log ? "l" : bottom && !ax->no_numbers ? "n" : "");
    if (g->band_only)
        snprintf(yo, sizeof yo, "bc");
    else
        snprintf(yo, sizeof yo, "bcstv%s", ay->log ? "l" : "n");
    plcol0(COL_FG);
    plwidth(1.0);
    pllsty(1);
    plbox(xo, 0.0, 0, yo, 0.0, 0);
    if (bottom && ax->log && !ax->no_numbers) log_numbers("b", g->xmin, g->xmax, 1.5, 0.5);
    if (!g->band_only && ay->log) log_numbers("lv", g->ymin, g->ymax, 0.7, 1.0);
    if (bottom) plmtex("b", 3.0, 0.5, 0.5, pl_text(buf, sizeof buf, cp->x));
    plmtex("l", g->band_only ? 1.5 : y_label_disp(g, ay), 0.5, 0.5,
           pl_text(buf, sizeof buf, cp->y));
    if (cp->has_title) {
        /* over the frame; a title wider than the frame (a legend in the right margin
         * narrows it) is centred on the page instead, so that it does not run off the left;
         * one wider than the page is broken in two (title_break) */
        double frame = (g->vx1 - g->vx0) * rc->width;
        double pos = 0.5;
        size_t widest = utf8_chars(cp->line1);
        if (cp->has_line2 && utf8_chars(cp->line2) > widest) widest = utf8_chars(cp->line2);
        if (TITLE_CHAR_PX * (double)widest > frame - 20.0) pos = (0.5 - g->vx0) / (g->vx1 - g->vx0);
        plmtex("t", cp->has_line2 ? 2.9 : 1.5, pos, 0.5, pl_text(buf, sizeof buf, cp->line1));
        if (cp->has_line2) plmtex("t", 1.3, pos, 0.5, pl_text(buf, sizeof buf, cp->line2));
    }
}

typedef struct {
    int n;
    PLINT opt[MAX_LEGEND], opt2[MAX_LEGEND];
    char textbuf[MAX_LEGEND][TEXT_BUF];
    const char *text[MAX_LEGEND];
    PLINT text_colors[MAX_LEGEND], text_colors2[MAX_LEGEND];
    PLINT box_colors[MAX_LEGEND], box_patterns[MAX_LEGEND];
    PLINT box_colors2[MAX_LEGEND], box_patterns2[MAX_LEGEND];
    PLFLT box_scales[MAX_LEGEND], box_line_widths[MAX_LEGEND];
    PLINT line_colors[MAX_LEGEND], line_styles[MAX_LEGEND];
    PLFLT line_widths[MAX_LEGEND];
    PLINT symbol_colors[MAX_LEGEND], symbol_numbers[MAX_LEGEND];
    PLFLT symbol_scales[MAX_LEGEND];
    const char *symbols[MAX_LEGEND];
    int second_pass;
} legend;

/* The entry with this text, or -1. */
static int legend_find(legend *L, const char *text)
{
    char buf[TEXT_BUF];
    pl_text(buf, sizeof buf, text);
    for (int k = 0; k < L->n; k++)
        if (strcmp(L->textbuf[k], buf) == 0) return k;
    return -1;
}

/* Adds an entry unless one with the same text exists (two bands may share categories). */
static int legend_add(legend *L, const char *text)
{
    if (L->n >= MAX_LEGEND) return -1;
    int i = L->n;
    pl_text(L->textbuf[i], TEXT_BUF, text);
    for (int k = 0; k < i; k++)
        if (strcmp(L->textbuf[k], L->textbuf[i]) == 0) return -1;
    L->n++;
    L->text[i] = L->textbuf[i];
    L->opt[i] = PL_LEGEND_NONE;
    L->opt2[i] = PL_LEGEND_NONE;
    L->text_colors[i] = COL_FG;
    L->text_colors2[i] = COL_CLEAR;
    L->box_colors[i] = L->box_colors2[i] = COL_FG;
    L->box_patterns[i] = L->box_patterns2[i] = 0;
    L->box_scales[i] = 0.8;
    L->box_line_widths[i] = 1.0;
    L->line_colors[i] = COL_FG;
    L->line_styles[i] = 1;
    L->line_widths[i] = 2.0;
    L->symbol_colors[i] = COL_FG;
    L->symbol_numbers[i] = 1;
    L->symbol_scales[i] = MARKER_SCALE;
    L->symbols[i] = marker_glyph(AH_MARKER_DISC);
    return i;
}

static ah_status legend_build(rctx *rc, size_t p, legend *L)
{
    const ah_panel *pa = &rc->f->panels[p];
    ah_status st = AH_OK;
    for (size_t s = 0; s < pa->n_series && !st; s++) {
        const ah_series *se = &pa->series[s];
        const ah_style *ss = &se->style;
        int i, ci;
        if (se->kind == AH_SERIES_BAND || se->kind == AH_SERIES_RECTS) {
            for (size_t c = 0; c < se->n_categories && !st; c++) {
                const ah_band_category *cat = &se->categories[c];
                size_t k = 0;
                while (k < se->n && se->category[k] != (int)c) k++;
                if (k == se->n || !cat->name || !*cat->name) continue;
                if ((i = legend_add(L, cat->name)) < 0) continue;
                L->opt[i] = PL_LEGEND_COLOR_BOX;
                if ((st = colour(rc, cat->style.colour, 1.0, &ci))) break;
                L->box_colors[i] = ci;
                if (cat->style.no_fill) {
                    L->box_patterns[i] = (PLINT)cat->style.hatch;
                } else if (cat->style.hatch != AH_HATCH_NONE) {
                    if ((st = contrast(rc, cat->style.colour, &ci))) break;
                    L->opt2[i] = PL_LEGEND_COLOR_BOX;
                    L->box_colors2[i] = ci;
                    L->box_patterns2[i] = (PLINT)cat->style.hatch;
                    L->second_pass = 1;
                }
            }
            continue;
        }
        if (!se->label || !*se->label) continue;
        if (se->kind == AH_SERIES_POINTS && (i = legend_find(L, se->label)) >= 0) {
            /* markers over a line or envelope of the same label: one entry shows both */
            if (L->opt[i] & PL_LEGEND_SYMBOL) continue;
            if ((st = colour(rc, ss->colour, 1.0, &ci))) break;
            L->opt[i] |= PL_LEGEND_SYMBOL;
            L->symbol_colors[i] = ci;
            L->symbols[i] = marker_glyph(ss->marker);
            L->symbol_numbers[i] = 1;
            continue;
        }
        if ((i = legend_add(L, se->label)) < 0) continue;
        if ((st = colour(rc, ss->colour, 1.0, &ci))) break;
        L->line_colors[i] = L->symbol_colors[i] = ci;
        L->line_styles[i] = (PLINT)ss->dash + 1;
        L->line_widths[i] = ss->width > 0.0 ? ss->width : 2.0;
        L->symbols[i] = marker_glyph(ss->marker);
        if (se->kind == AH_SERIES_LINE || se->kind == AH_SERIES_SEGMENTS) {
            L->opt[i] = PL_LEGEND_LINE | (ss->marker != AH_MARKER_NONE ? PL_LEGEND_SYMBOL : 0);
            L->symbol_numbers[i] = 2;
        } else if (se->kind == AH_SERIES_POINTS) {
            L->opt[i] = PL_LEGEND_SYMBOL;
        } else { /* envelope: its tint (or hatch) with the outline across it */
            L->opt[i] = PL_LEGEND_COLOR_BOX | PL_LEGEND_LINE;
            if (ss->no_fill) {
                L->box_colors[i] = ci;
                L->box_patterns[i] = (PLINT)ss->hatch;
                if (ss->hatch == AH_HATCH_NONE) L->opt[i] = PL_LEGEND_LINE;
            } else {
                if ((st = colour(rc, ss->colour, ENVELOPE_ALPHA, &L->box_colors[i]))) break;
                if (ss->hatch != AH_HATCH_NONE) {
                    L->opt2[i] = PL_LEGEND_COLOR_BOX;
                    L->box_colors2[i] = ci;
                    L->box_patterns2[i] = (PLINT)ss->hatch;
                    L->second_pass = 1;
                }
            }
        }
    }
    return st;
}

static ah_status draw_legend(rctx *rc, size_t p)
{
    const ah_panel *pa = &rc->f->panels[p];
    if (pa->legend == AH_LEGEND_NONE) return AH_OK;
    legend *L = calloc(1, sizeof *L);
    if (!L) return nomem(rc);
    ah_status st = legend_build(rc, p, L);
    static const double none = 0.0; /* a LEGEND record has no coordinates (n = 0) */
    for (int i = 0; !st && i < L->n; i++)
        trace(rc, AH_DRAW_LEGEND, p, (size_t)-1, (size_t)i, -1, 0, &none, &none, L->text[i]);
    if (st || L->n == 0 || !rc->live) {
        free(L);
        return st;
    }
    const geom *g = &rc->g[p];
    int outside = pa->legend == AH_LEGEND_OUTSIDE_RIGHT;
    PLINT pos = PL_POSITION_INSIDE;
    double xoff = 0.01, yoff = 0.02;
    switch (pa->legend) {
    case AH_LEGEND_UPPER_LEFT: pos |= PL_POSITION_TOP | PL_POSITION_LEFT; break;
    case AH_LEGEND_LOWER_RIGHT: pos |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
    case AH_LEGEND_LOWER_LEFT: pos |= PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
    case AH_LEGEND_OUTSIDE_RIGHT:
        /* PLplot's OUTSIDE|RIGHT|TOP is the diagonal corner; to sit in the right margin with
         * its top level with the panel's, the legend is placed in page coordinates. */
        pos = PL_POSITION_SUBPAGE | PL_POSITION_INSIDE | PL_POSITION_LEFT | PL_POSITION_TOP;
        xoff = g->vx1 + 25.0 / rc->width; /* clear of the last x tick label */
        yoff = 1.0 - g->vy1;
        break;
    default: pos |= PL_POSITION_TOP | PL_POSITION_RIGHT; break;
    }
    /* Columns so that the legend fits the panel (or, outside, the height below its top). */
    const double spacing = 1.6, text_scale = 0.85;
    PLFLT def_mm, ht_mm, sx0, sx1, sy0, sy1;
    plgchr(&def_mm, &ht_mm);
    plgspa(&sx0, &sx1, &sy0, &sy1); /* subpage in mm: the figure's pixels per mm */
    double px_mm = sx1 > sx0 ? rc->width / (sx1 - sx0) : 72.0 / 25.4;
    double row_px = spacing * text_scale * ht_mm * px_mm;
    double room_px = (outside ? g->vy1 : g->vy1 - g->vy0) * rc->height - 10.0;
    int rows = row_px > 0.0 ? (int)(room_px / row_px) : L->n;
    if (rows < 1) rows = 1;
    int ncol = (L->n + rows - 1) / rows, nrow = (L->n + ncol - 1) / ncol;
    /* The sample (line, box, marker) is 30 pixels wide whatever the frame. */
    double frame_px = outside ? rc->width : (g->vx1 - g->vx0) * rc->width;
    double sample = 30.0 / frame_px;
    PLFLT w, h;
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, pos, xoff, yoff, sample,
             COL_BG, COL_FG, 1, nrow, ncol, L->n, L->opt, 0.7, text_scale, spacing, 0.0,
             L->text_colors, L->text, L->box_colors, L->box_patterns, L->box_scales,
             L->box_line_widths, L->line_colors, L->line_styles, L->line_widths,
             L->symbol_colors, L->symbol_scales, L->symbol_numbers, L->symbols);
    if (L->second_pass) {
        /* pllegend fills a box with one colour or one pattern; a hatched fill takes a second
         * legend at the same place with the text invisible (same text, same geometry). */
        pllegend(&w, &h, 0, pos, xoff, yoff, sample, COL_BG, COL_FG, 1, nrow, ncol, L->n, L->opt2,
                 0.7, text_scale, spacing, 0.0, L->text_colors2, L->text, L->box_colors2,
                 L->box_patterns2, L->box_scales, L->box_line_widths, L->line_colors,
                 L->line_styles, L->line_widths, L->symbol_colors, L->symbol_scales,
                 L->symbol_numbers, L->symbols);
    }
    plpsty(0);
    pllsty(1);
    free(L);
    return AH_OK;
}

/* ---- the walk ------------------------------------------------------------------------- */

static void tick_mark(double x0, double y0, double x1, double y1)
{
    double x[2] = {x0, x1}, y[2] = {y0, y1};
    plline(2, x, y);
}

/* The axes' extra labelled ticks (ah_axis.ticks): a tick inside the frame at both edges and
 * the label beside the numbers.  Traced in the dry run too. */
static void draw_ticks(rctx *rc, size_t p)
{
    const geom *g = &rc->g[p];
    int bottom = !rc->f->share_x || p == rc->np - 1;
    for (int k = 0; k < 2; k++) {
        const ah_axis *a = k == 0 ? x_axis(rc, p) : &rc->f->panels[p].y;
        if ((k == 0 && !bottom) || (k == 1 && g->band_only)) continue;
        double lo = k == 0 ? g->xmin : g->ymin, hi = k == 0 ? g->xmax : g->ymax;
        double olo = k == 0 ? g->ymin : g->xmin, ohi = k == 0 ? g->ymax : g->xmax;
        for (size_t i = 0; i < a->n_ticks; i++) {
            double w = to_world(a, a->ticks[i]);
            if (!(w >= lo && w <= hi)) continue;
            double at[1] = {w}, other[1] = {olo};
            trace(rc, AH_DRAW_TICK, p, (size_t)-1, (size_t)k, -1, 1, k == 0 ? at : other,
                  k == 0 ? other : at, a->tick_labels[i]);
            if (!rc->live) continue;
            char buf[TEXT_BUF];
            double len = 0.025 * (ohi - olo);
            plcol0(COL_FG);
            plwidth(1.0);
            pllsty(1);
            /* plline, not pljoin: plot_dl.c loads only the PLplot functions this file calls */
            if (k == 0) {
                tick_mark(w, olo, w, olo + len);
                tick_mark(w, ohi, w, ohi - len);
                plmtex("b", 1.5, (w - lo) / (hi - lo), 0.5, pl_text(buf, sizeof buf, a->tick_labels[i]));
            } else {
                tick_mark(olo, w, olo + len, w);
                tick_mark(ohi, w, ohi - len, w);
                plmtex("lv", 0.7, (w - lo) / (hi - lo), 1.0, pl_text(buf, sizeof buf, a->tick_labels[i]));
            }
        }
    }
}

static ah_status render(rctx *rc)
{
    ah_status st = AH_OK;
    rc->ncol = COL_FIRST_FREE;
    if (rc->live) pladv(0);
    for (size_t p = 0; p < rc->np && !st; p++) {
        const geom *g = &rc->g[p];
        const ah_panel *pa = &rc->f->panels[p];
        double wx[2] = {g->xmin, g->xmax}, wy[2] = {g->ymin, g->ymax};
        trace(rc, AH_DRAW_WINDOW, p, (size_t)-1, 0, -1, 2, wx, wy, NULL);
        if (rc->live) {
            plvpor(g->vx0, g->vx1, g->vy0, g->vy1);
            plwind(g->xmin, g->xmax, g->ymin, g->ymax);
            draw_grid(rc, p);
        }
        for (size_t s = 0; s < pa->n_series && !st; s++) {
            const ah_series *se = &pa->series[s];
            switch (se->kind) {
            case AH_SERIES_LINE: st = draw_line(rc, p, s, se); break;
            case AH_SERIES_POINTS: st = draw_points(rc, p, s, se); break;
            case AH_SERIES_BAND: st = draw_band(rc, p, s, se); break;
            case AH_SERIES_ENVELOPE: st = draw_envelope(rc, p, s, se); break;
            case AH_SERIES_RECTS: st = draw_rects(rc, p, s, se); break;
            case AH_SERIES_SEGMENTS: st = draw_segments(rc, p, s, se); break;
            }
        }
        if (!st) draw_ticks(rc, p);
        captions cp;
        if (!st) panel_captions(rc, p, &cp);
        if (!st && rc->live) draw_axes(rc, p, &cp);
        if (!st) st = draw_legend(rc, p); /* dry: its entries traced, nothing drawn */
    }
    return st;
}

static void release(rctx *rc)
{
    free(rc->buf);
    free(rc->buf2);
    free(rc->labels);
    rc->buf = rc->buf2 = NULL;
    rc->labels = NULL;
    rc->cap = rc->cap2 = rc->n_labels = rc->cap_labels = 0;
}

ah_status ah_plot_layout(const ah_figure *f, char *err, size_t errsz)
{
    rctx rc;
    ah_status st = prepare(&rc, f, err, errsz);
    if (!st) st = render(&rc);
    release(&rc);
    return st;
}

/* ---- files ---------------------------------------------------------------------------- */

static const char *device_for(const char *path, const char **magic, size_t *magic_len)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(slash ? slash + 1 : path, '.');
    if (!dot) return NULL;
    if (strcasecmp(dot, ".png") == 0) {
        *magic = "\x89PNG\r\n\x1a\n";
        *magic_len = 8;
        return "pngcairo";
    }
    if (strcasecmp(dot, ".svg") == 0) {
        *magic = "<?xml";
        *magic_len = 5;
        return "svgcairo";
    }
    if (strcasecmp(dot, ".pdf") == 0) {
        *magic = "%PDF-";
        *magic_len = 5;
        return "pdfcairo";
    }
    return NULL;
}

/* plinit prompts on stdin for another device when the requested one is missing, so ask
 * PLplot for its device list first. */
static int device_available(const char *dev)
{
    enum { N = 128 };
    const char *menu[N], *names[N];
    const char **pm = menu, **pn = names;
    int n = N;
    plgDevs(&pm, &pn, &n);
    for (int i = 0; i < n; i++)
        if (names[i] && strcmp(names[i], dev) == 0) return 1;
    return 0;
}

static jmp_buf exit_jump;
static char exit_msg[256];

static int on_plexit(const char *msg)
{
    snprintf(exit_msg, sizeof exit_msg, "%s", msg && *msg ? msg : "fatal error");
    size_t n = strlen(exit_msg);
    while (n > 0 && (exit_msg[n - 1] == '.' || exit_msg[n - 1] == '\n')) exit_msg[--n] = '\0';
    longjmp(exit_jump, 1);
}

/* Draws into tmp with a fresh PLplot stream, restoring the caller's current stream. */
static ah_status draw_file(rctx *rc, const char *dev, const char *tmp, const char *path)
{
    static PLINT prev; /* static: must survive the longjmp unchanged */
    plgstrm(&prev);
    plsexit(on_plexit);
    if (setjmp(exit_jump) != 0) {
        /* PLplot hit a fatal error; its stream is abandoned (leaked), not ended, since
         * plend1 could fail the same way. */
        plsexit(NULL);
        plsstrm(prev);
        rc->live = 0;
        return ah_errf(AH_ERR_IO, rc->err, rc->errsz, "PLplot failed while writing %s: %s.",
                       path, exit_msg);
    }
    PLINT strm = -1;
    plmkstrm(&strm);
    if (strm < 0) {
        plsexit(NULL);
        plsstrm(prev);
        return ah_errf(AH_ERR_IO, rc->err, rc->errsz,
                       "PLplot has no free stream left to write %s.", path);
    }
    rc->pl_code = 0;
    rc->pl_msg[0] = '\0';
    plsError(&rc->pl_code, rc->pl_msg);
    plsdev(dev);
    /* An SVG's fills without cairo's seam-hiding stroke (PLplot strokes every antialiased
     * fill with a 1-pixel outline of its own colour): the viewer antialiases the SVG itself,
     * and each band rectangle's path loses the stroke's style, some 40 % of its bytes
     * (issue 17, at most 300 kB an SVG). PLplot keeps driver options across streams, so
     * every stream says which it wants. */
    plsetopt("drvopt", strcmp(dev, "svgcairo") == 0 ? "graphics_anti_aliasing=1"
                                                     : "graphics_anti_aliasing=0");
    plsfnam(tmp);
    plspage(0.0, 0.0, rc->width, rc->height, 0, 0);
    plscmap0n(COL_MAX);
    plscolbg(255, 255, 255);
    plscol0a(COL_FG, 0, 0, 0, 1.0);
    plscol0a(COL_GRID, 0xDD, 0xDD, 0xDD, 1.0);
    plscol0a(COL_CLEAR, 0, 0, 0, 0.0);
    plinit();
    /* PLplot sizes its default text by the page's mean side (plP_subpInit); the margins here
     * are fixed in pixels, so the text is held at its size on a 1000 x 600 page instead, and a
     * taller figure gets more room rather than larger letters that overrun the margins. */
    PLFLT def_mm, ht_mm;
    plgchr(&def_mm, &ht_mm);
    plschr(def_mm * (AH_PLOT_DEFAULT_WIDTH + AH_PLOT_DEFAULT_HEIGHT) / (rc->width + rc->height),
           1.0);
    rc->live = 1;
    rc->svg = strcmp(dev, "svgcairo") == 0;
    ah_status st = render(rc);
    plend1();
    rc->live = 0;
    rc->svg = 0;
    plsstrm(prev);
    plsexit(NULL);
    if (!st && rc->pl_code) {
        char *nl;
        while ((nl = strchr(rc->pl_msg, '\n'))) *nl = ' ';
        st = ah_errf(AH_ERR_IO, rc->err, rc->errsz, "PLplot could not draw %s:%s", path,
                     rc->pl_msg);
    }
    return st;
}

static ah_status check_written(const char *tmp, const char *path, const char *magic,
                               size_t magic_len, char *err, size_t errsz)
{
    char head[8] = {0};
    FILE *fp = fopen(tmp, "rb");
    size_t got = fp ? fread(head, 1, magic_len, fp) : 0;
    if (fp) fclose(fp);
    if (got != magic_len || memcmp(head, magic, magic_len) != 0)
        return ah_errf(AH_ERR_IO, err, errsz,
                       "PLplot produced an empty or malformed file for %s.", path);
    return AH_OK;
}

ah_status ah_plot_write(const ah_figure *f, const char *path, char *err, size_t errsz)
{
    const char *magic = NULL;
    size_t magic_len = 0;
    if (!path || !*path)
        return ah_errf(AH_ERR_RANGE, err, errsz, "the figure path is empty.");
    const char *dev = device_for(path, &magic, &magic_len);
    if (!dev)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: unknown figure format; the name must end in .svg, .png or .pdf.",
                       path);
    rctx rc;
    ah_status st = prepare(&rc, f, err, errsz);
    if (st) return st;
    if ((st = ah_plot_dl_load(err, errsz))) {
        release(&rc);
        return st;
    }
    if (!device_available(dev)) {
        release(&rc);
        return ah_errf(AH_ERR_IO, err, errsz,
                       "PLplot has no %s driver (package plplot-driver-cairo), needed for %s.",
                       dev, path);
    }

    /* The temporary file lives next to the target so that rename() is atomic, and exists
     * before PLplot opens it: PLplot exits the process when it cannot open its output. */
    const char *slash = strrchr(path, '/');
    size_t dirlen = slash ? (size_t)(slash - path) + 1 : 0;
    size_t tlen = dirlen + sizeof ".ah_plot.XXXXXX";
    char *tmp = malloc(tlen);
    if (!tmp) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory writing %s.", path);
    memcpy(tmp, path, dirlen);
    memcpy(tmp + dirlen, ".ah_plot.XXXXXX", sizeof ".ah_plot.XXXXXX");
    if (strstr(tmp, "%n")) { /* PLplot would read it as a family-member placeholder */
        free(tmp);
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: the directory name contains \"%%n\", which PLplot rewrites.", path);
    }
    int fd = mkstemp(tmp);
    if (fd < 0) {
        int e = errno;
        st = ah_errf(AH_ERR_IO, err, errsz, "cannot write %s: creating a file in %.*s failed: %s.",
                     path, dirlen ? (int)dirlen : 1, dirlen ? path : ".", strerror(e));
        free(tmp);
        return st;
    }
    mode_t mask = umask(0); /* mkstemp makes 0600; give the figure the usual permissions */
    umask(mask);
    fchmod(fd, 0666 & ~mask);
    close(fd);

    st = draw_file(&rc, dev, tmp, path);
    release(&rc);
    if (!st) st = check_written(tmp, path, magic, magic_len, err, errsz);
    if (!st && strcmp(dev, "svgcairo") == 0) st = ah_svg_compact_file(tmp, err, errsz);
    if (!st && rename(tmp, path) != 0) {
        int e = errno;
        st = ah_errf(AH_ERR_IO, err, errsz, "cannot write %s: rename from %s failed: %s.", path,
                     tmp, strerror(e));
    }
    if (st) unlink(tmp);
    free(tmp);
    return st;
}
