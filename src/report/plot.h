/* plot.h — figures described as plain data, written to SVG, PNG or PDF through PLplot.
 *
 * A caller fills an ah_figure with pointers to its own arrays (nothing is copied or kept
 * after the call) and calls ah_plot_write.  A figure is 1-3 panels stacked vertically,
 * optionally sharing the x axis; a panel holds series of four kinds:
 *   - LINE: y(x) polyline, optional markers on the vertices;
 *   - POINTS: markers with an optional text label each (numbered P-V state points), each
 *     label put at the one of eight places around its point that collides least with the
 *     other labels, markers, lines and the frame;
 *   - BAND: a horizontal strip of coloured segments over x (the operating-mode timeline
 *     under the speed trace of Figures 8-9; overlays such as clutch slip in their own row);
 *   - ENVELOPE: the region between y_lower(x) and y_upper(x) (torque envelope of a mode);
 *   - RECTS: filled rectangles, each of a category (histogram cells, stacked bars);
 *   - SEGMENTS: separate straight segments in one style (contour lines).
 *
 * Every array is checked before PLplot sees it: PLplot reports some errors only on stderr
 * and calls exit() on others, so inputs that could reach those paths (n too small, NaN,
 * non-positive values on a log axis, invalid or over-long text) come back as an ah_status
 * whose message names the panel and the series.
 *
 * The data path is observable.  The figure's trace hook is called for every array handed to
 * PLplot (after the axis scale factor, log10 on log axes and the overflow guard described at
 * ah_draw), both by ah_plot_write and by the dry run ah_plot_layout, which runs the same code
 * with the PLplot calls switched off.  Tests assert on what is drawn, not on pixels.
 *
 * Threads: PLplot keeps process-global state (the current stream, the exit handler), so
 * ah_plot_write and ah_plot_layout must be called from one thread at a time.  Scenario runs
 * that plot in parallel must use separate processes or serialise their plotting.  Several
 * figures per process are fine: each write uses its own PLplot stream and ends it.
 */
#ifndef AH_PLOT_H
#define AH_PLOT_H

#include <stddef.h>

#include "cycle.h" /* ah_mode, for the palette only */
#include "status.h"

#define AH_PLOT_MAX_PANELS 3
#define AH_PLOT_MAX_SERIES 32     /* per panel */
#define AH_PLOT_MAX_CATEGORIES 32 /* per band series */
#define AH_PLOT_MAX_TEXT 200      /* bytes of UTF-8 in any title, label or category name */
#define AH_PLOT_MAX_POINTS 10000000 /* POINTS and ENVELOPE series; LINE and BAND: unbounded */
/* A LINE whose x never decreases and that has more vertices than this many per pixel column
 * of its panel is drawn min/max-decimated: of each column's run of vertices the lowest and
 * the highest, in their order (the trace hook sees what is drawn). */
#define AH_PLOT_DECIMATE_FACTOR 2
#define AH_PLOT_DEFAULT_WIDTH 1000
#define AH_PLOT_DEFAULT_HEIGHT 600

/* Every pair of operating-mode colours differs by at least this much in Rec. 709 luma
 * (0..1), so the mode timeline stays readable when printed in greyscale. */
#define AH_PLOT_MODE_MIN_LUMA_GAP 0.10

typedef struct {
    unsigned char r, g, b;
} ah_rgb;

/* PLplot's eight predefined line styles (pllsty 1-8), in micrometres of mark and gap. They
 * are the only ones pllegend can reproduce, so the legend always matches the plot. */
typedef enum {
    AH_DASH_SOLID = 0,    /* continuous */
    AH_DASH_SHORT,        /* 1 mm mark, 1 mm gap */
    AH_DASH_LONG,         /* 2 mm mark, 2 mm gap */
    AH_DASH_LONG_TIGHT,   /* 2 mm mark, 1 mm gap */
    AH_DASH_DOT,          /* 2.5/1 mm marks, 1/1 mm gaps */
    AH_DASH_DOT_WIDE,     /* 2/1 mm marks, 2/1 mm gaps */
    AH_DASH_TRIPLE,       /* 1/1.5/2 mm marks, 1/1.5/2 mm gaps */
    AH_DASH_TRIPLE_TIGHT, /* 1/1.5/2 mm marks, 1/1/1 mm gaps */
    AH_DASH_COUNT
} ah_dash;

typedef enum {
    AH_MARKER_NONE = 0,
    AH_MARKER_DISC,
    AH_MARKER_SQUARE,
    AH_MARKER_TRIANGLE,
    AH_MARKER_DIAMOND,
    AH_MARKER_CIRCLE, /* open */
    AH_MARKER_OPEN_SQUARE,
    AH_MARKER_OPEN_TRIANGLE,
    AH_MARKER_CROSS,
    AH_MARKER_COUNT
} ah_marker;

/* PLplot's predefined fill patterns (plpsty 1-8); the hatch lines are drawn over the fill. */
typedef enum {
    AH_HATCH_NONE = 0,
    AH_HATCH_HORIZONTAL,
    AH_HATCH_VERTICAL,
    AH_HATCH_UP,      /* +45 degrees */
    AH_HATCH_DOWN,    /* -45 degrees */
    AH_HATCH_UP30,    /* +30 degrees */
    AH_HATCH_DOWN30,  /* -30 degrees */
    AH_HATCH_GRID,    /* horizontal and vertical */
    AH_HATCH_CROSS,   /* +45 and -45 degrees */
    AH_HATCH_COUNT
} ah_hatch;

typedef struct {
    ah_rgb colour;
    ah_dash dash;
    double width;     /* line width in pixels; 0: 2 */
    ah_marker marker; /* LINE: marker on every vertex; POINTS: the marker (NONE: a disc) */
    ah_hatch hatch;   /* BAND, ENVELOPE: hatch over the fill, in black or white for contrast */
    int no_fill;      /* BAND, ENVELOPE: no solid fill; the hatch is drawn in the colour */
} ah_style;

/* One category of a band: its legend text and how its segments are filled. */
typedef struct {
    const char *name;
    ah_style style;
} ah_band_category;

typedef enum {
    AH_SERIES_LINE = 0,
    AH_SERIES_POINTS,
    AH_SERIES_BAND,
    AH_SERIES_ENVELOPE,
    AH_SERIES_RECTS,   /* n rectangles [x, x_upper] x [y, y_upper], filled by category */
    AH_SERIES_SEGMENTS /* n segments (x[2i], y[2i]) - (x[2i+1], y[2i+1]), one line style */
} ah_series_kind;

typedef struct {
    ah_series_kind kind;
    const char *label; /* legend text (LINE, POINTS, ENVELOPE); NULL or "": not in the legend.
                          Series of equal labels share the first one's entry; a POINTS series
                          adds its marker to the entry of a LINE or ENVELOPE before it */
    ah_style style;    /* LINE, POINTS, ENVELOPE */
    size_t n;          /* points (LINE >= 2, POINTS >= 1, ENVELOPE >= 2), BAND segments (>= 1),
                          RECTS rectangles (>= 1) or SEGMENTS segments (>= 1) */
    const double *x;   /* n values; BAND: n + 1 non-decreasing segment edges; RECTS: left
                          edges; SEGMENTS: 2n values, each segment's two ends */
    const double *y;   /* LINE, POINTS: n values; ENVELOPE: lower curve; RECTS: bottoms;
                          SEGMENTS: 2n values */
    const double *y_upper;       /* ENVELOPE: upper curve, n values; RECTS: tops */
    const double *x_upper;       /* RECTS: right edges, n values (x_upper >= x) */
    const char *const *text;     /* POINTS: NULL, or n labels ("1", "2'", ...; NULL entries) */
    const int *category;         /* BAND, RECTS: n indices into categories; < 0 leaves a gap */
    const ah_band_category *categories; /* BAND, RECTS: the legend lists the categories used */
    size_t n_categories;
    double row_lo, row_hi; /* BAND: vertical extent as fractions of the panel (both 0: all) */
    double min_px;         /* BAND: narrower segments are widened to this many pixels about
                              their centre so that one-second events stay visible; 0: off */
} ah_series;

typedef struct {
    const char *quantity; /* "time" */
    const char *unit;     /* "s": the label reads "time (s)"; NULL or "": no parentheses */
    double scale;         /* drawn value = data value * scale (0: 1), e.g. 1e-5 for Pa -> bar */
    double min, max;      /* fixed range in drawn units when min < max, else automatic */
    int log;              /* log10 axis; drawn values (data * scale) must all be > 0 */
    int no_numbers;       /* no numbers along the axis (its ticks label it, e.g. run names) */
    /* Extra labelled ticks (data units), e.g. V_m on a log volume axis that the 1-2-5 numbers
     * miss; a tick outside the window is not drawn.  At most AH_PLOT_MAX_TICKS. */
    const double *ticks;
    const char *const *tick_labels; /* n_ticks texts */
    size_t n_ticks;
} ah_axis;
#define AH_PLOT_MAX_TICKS 8

typedef enum {
    AH_LEGEND_NONE = 0,
    AH_LEGEND_UPPER_RIGHT,
    AH_LEGEND_UPPER_LEFT,
    AH_LEGEND_LOWER_RIGHT,
    AH_LEGEND_LOWER_LEFT,
    AH_LEGEND_OUTSIDE_RIGHT /* in a right margin reserved for every panel of the figure */
} ah_legend_pos;

typedef struct {
    ah_axis x, y; /* with ah_figure.share_x, the x axis of the last panel serves all */
    ah_legend_pos legend;
    const ah_series *series; /* drawn in this order, so later series are on top */
    size_t n_series;
    double height; /* relative height among the panels; 0: 1 */
} ah_panel;

/* One PLplot primitive as the trace hook sees it.  x and y are exactly the arrays passed to
 * PLplot and are valid only during the call.  World coordinates are drawn values: data times
 * the axis scale, log10 of that on log axes.  Overflow guard: PLplot converts world to integer
 * device coordinates, so geometry more than 1000 window spans outside a fixed range is clipped
 * there (a line may then arrive as several LINE calls); normal data never reaches it. */
typedef enum {
    AH_DRAW_WINDOW, /* plwind: x = {xmin, xmax}, y = {ymin, ymax}, n = 2 */
    AH_DRAW_LINE,   /* plline: a LINE series, a marker-less outline of an ENVELOPE */
    AH_DRAW_POINTS, /* plstring: POINTS markers, LINE markers */
    AH_DRAW_FILL,   /* plfill: an ENVELOPE polygon, one BAND segment (run) rectangle, one
                       RECTS rectangle (index: its input index) */
    AH_DRAW_TEXT,   /* plptex: one point label, its end nearest the point at (x[0], y[0]) */
    AH_DRAW_TICK,   /* an axis' extra tick: x[0] or y[0] its world position, text its label */
    AH_DRAW_LEGEND, /* one legend entry, in its order (index): text as PLplot receives it */
    AH_DRAW_CAPTION /* a panel's axis label (index 0 x, 1 y) or the figure's title (index 2 its
                       first line, 3 its second), as fitted to the page: text */
} ah_draw_kind;

typedef struct {
    ah_draw_kind kind;
    size_t panel;
    size_t series;   /* index in the panel; (size_t)-1 for WINDOW */
    size_t index;    /* BAND FILL: first input segment of the run; RECTS FILL: the rectangle;
                        TEXT: point index; SEGMENTS LINE: the segment; TICK: 0 x, 1 y axis;
                        LEGEND: the entry */
    int category;    /* BAND FILL: its category; else -1 */
    size_t n;
    const double *x;
    const double *y;
    const char *text; /* TEXT: the label as given (PLplot receives it with '#' doubled) */
    double columns;   /* WINDOW: the plot area's width in pixels; pixel column c of a panel
                         holds world x in xmin + [c, c + 1) * (xmax - xmin) / columns */
    double rows;      /* WINDOW: the plot area's height in pixels (y grows upwards) */
} ah_draw;

/* Called synchronously while the figure is laid out or drawn; it must not call ah_plot_*. */
typedef void (*ah_plot_trace_fn)(void *ctx, const ah_draw *d);

typedef struct {
    const char *title;       /* NULL or "": none.  A title wider than the page is broken
                                into two lines at its last "; " or ", " that fits */
    int width, height;       /* pixels (PNG) or points (SVG, PDF); 0: 1000 x 600 */
    const ah_panel *panels;  /* top to bottom */
    size_t n_panels;         /* 1..AH_PLOT_MAX_PANELS */
    int share_x;             /* same x window; x numbers and label on the bottom panel only */
    ah_plot_trace_fn trace;  /* NULL: no tracing */
    void *trace_ctx;
} ah_figure;

/* Writes f to path; the format comes from the extension (.svg, .png or .pdf, any case).  The
 * figure is drawn into a temporary file in the same directory which is renamed into place
 * only when complete, so a failure never leaves a partial file at path.  AH_ERR_RANGE: the
 * figure is invalid; AH_ERR_IO: the path, the directory, the driver or PLplot failed. */
ah_status ah_plot_write(const ah_figure *f, const char *path, char *err, size_t errsz);

/* Dry run: validates f and calls f->trace for every primitive exactly as ah_plot_write would,
 * without touching PLplot or the file system. */
ah_status ah_plot_layout(const ah_figure *f, char *err, size_t errsz);

/* Sets a's scale and unit for a quantity called name whose values reach m in size (m >= 1e4
 * or < 1e-2): a power of 10^3 that keeps the numbers short, written into the label as "MJ"
 * or "MPa" for a name ending in _J or _Pa at 10^6, else as "×10ⁿ" (unit: a buffer of n bytes
 * that must outlive a).  PLplot's own exponent would be drawn at the axis' top end, over the
 * panel above.  Leaves a alone in between. */
void ah_plot_engineering_axis(ah_axis *a, const char *name, double m, char *unit, size_t n);

/* The fixed palette: one style per operating mode, the same in every figure.  Colours step
 * down in luma from off (lightest) to undercharge (darkest), and each mode also has its own
 * dash, hatch and marker so that series stay distinguishable without colour. */
ah_rgb ah_plot_mode_colour(ah_mode m);
ah_style ah_plot_mode_style(ah_mode m);
/* AH_MODE_COUNT categories named by ah_mode_name, indexed by ah_mode: a mode band can use
 * its ah_mode values directly as categories. */
const ah_band_category *ah_plot_mode_categories(void);

typedef enum { AH_OVERLAY_CLUTCH_SLIP = 0, AH_OVERLAY_FRICTION_BRAKE, AH_OVERLAY_COUNT } ah_overlay;
/* AH_OVERLAY_COUNT categories ("clutch slip", "friction brake") for a band drawn in its own
 * row above the mode strip (e.g. row 0.75..1 with the modes in 0..0.7) with min_px set. */
const ah_band_category *ah_plot_overlay_categories(void);

/* Rec. 709 luma of an sRGB colour, 0..1 (0.2126 R' + 0.7152 G' + 0.0722 B'). */
double ah_plot_luma(ah_rgb c);

#endif
