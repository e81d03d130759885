/* trace_formats.c — driving cycles of FASTSim, VECTO and SUMO: detection, parsing and
 * writing of text in memory (see trace_formats.h; the formats are described in
 * docs/scenarios.md, "Cycles from other tools").  The airhybrid layouts stay in trace.c. */
#include "trace_formats.h"
#include "text.h"
#include "units.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const format_names[AH_TRACE_FMT_COUNT] = {
    "airhybrid", "fastsim", "fastsim-legacy", "vecto", "sumo",
};

const char *ah_trace_format_name(ah_trace_format f)
{
    return (unsigned)f < AH_TRACE_FMT_COUNT ? format_names[f] : "?";
}

int ah_trace_format_parse(const char *name, ah_trace_format *f)
{
    for (int i = 0; name && i < AH_TRACE_FMT_COUNT; i++)
        if (strcmp(name, format_names[i]) == 0) {
            *f = (ah_trace_format)i;
            return 0;
        }
    return -1;
}

static char lower(char c)
{
    return c >= 'A' && c <= 'Z' ? (char)(c - 'A' + 'a') : c;
}

int ah_trace_is_file_name(const char *s)
{
    static const char *const ext[] = {".csv", ".vdri", ".dri", ".txt", ".dat"};
    size_t n = s ? strlen(s) : 0;
    for (size_t k = 0; k < sizeof ext / sizeof ext[0]; k++) {
        size_t m = strlen(ext[k]);
        if (n <= m) continue;
        size_t i = 0;
        while (i < m && lower(s[n - m + i]) == ext[k][i])
            i++;
        if (i == m) return 1;
    }
    return 0;
}

/* ---- reading lines and fields ------------------------------------------------------------ */

#define MAX_COLS 8

/* The next line that is not blank or a comment; 0 at the end. */
static int next_content(ah_scan_lines *r, const char **ls, const char **le)
{
    while (ah_scan_next_line(r, ls, le))
        if (ah_scan_is_content(*ls, *le)) return 1;
    return 0;
}

/* The grammar of text.h (ah_parse_decimal), with this file's messages kept: "nan" or "inf"
 * (no digit) is not a number here, only a decimal beyond the range of a double (1e999) is
 * not finite; a locale whose decimal point is not '.' (AH_NUM_LOCALE) reads as a bad number. */
static ah_num_result parse_number(const char *s, const char *e, double *x)
{
    ah_num_result r = ah_parse_decimal(s, (size_t)(e - s), x);
    if (r == AH_NUM_NONFINITE) {
        const char *p = s;
        while (p < e && !(*p >= '0' && *p <= '9'))
            p++;
        if (p == e) return AH_NUM_BAD;
    }
    return r;
}

/* Lower case, blanks dropped, and a trailing unit in brackets dropped ("<v> [km/h]" -> "<v>"):
 * 0 if too long to be a column name. */
static int column_name(const char *s, const char *e, char *out, size_t outsz)
{
    size_t k = 0;
    for (; s < e; s++) {
        if (ah_scan_is_blank(*s)) continue;
        if (k + 1 >= outsz) return 0;
        out[k++] = lower(*s);
    }
    out[k] = '\0';
    char *br = k > 0 && out[k - 1] == ']' ? strrchr(out, '[') : NULL;
    if (br && br > out) *br = '\0';
    return 1;
}

/* ---- the formats ------------------------------------------------------------------------- */

enum role { COL_TIME, COL_SPEED, COL_GRADE, COL_IGNORED };
enum grade_unit { GRADE_RATIO, GRADE_PERCENT, GRADE_DEGREES };

typedef struct {
    ah_trace_format fmt;
    char sep;
    int ncols;
    enum role role[MAX_COLS];
    int kmh;               /* the speed is in km/h (else m/s) */
    enum grade_unit grade; /* the grade column's unit */
    int has_grade;
    const char *layout;    /* for messages */
} layout;

typedef struct {
    const char *name;
    enum role role;
} column;

static const column fastsim_cols[] = {
    {"time_s", COL_TIME}, {"mps", COL_SPEED}, {"grade", COL_GRADE}, {"road_type", COL_IGNORED}};
static const column legacy_cols[] = {{"cycsecs", COL_TIME},
                                     {"cycmps", COL_SPEED},
                                     {"cycgrade", COL_GRADE},
                                     {"cycroadtype", COL_IGNORED}};
static const column vecto_cols[] = {{"<t>", COL_TIME}, {"<v>", COL_SPEED}, {"<grad>", COL_GRADE}};

#define VECTO_DISTANCE_REFUSAL                                                                     \
    "a distance-based VECTO cycle (<s>, <v>, <stop>) gives target speeds by position and stop "   \
    "times; VECTO's driver model turns it into a time trace with its own acceleration limits, "    \
    "look-ahead coasting and braking, which airhybrid does not reproduce, so converting it here "  \
    "would drive a different cycle than VECTO drives: give the time-based cycle <t>, <v>, <grad> " \
    "instead (VECTO writes the time trace it drove in its modal results)"

/* Maps a header line onto the format's columns; refuses unknown, repeated and missing ones. */
static ah_status map_header(const char *ls, const char *le, const column *cols, size_t ncols,
                            layout *lay, const char *src, size_t lineno, char *err,
                            size_t errsz)
{
    char sn[AH_SCAN_SNIP_BUF];
    const char *fs[MAX_COLS], *fe[MAX_COLS];
    size_t nf = ah_scan_split(ls, le, lay->sep, fs, fe, MAX_COLS);
    if (nf > MAX_COLS)
        return ah_errf(
            AH_ERR_PARSE, err, errsz,
            "%s:%zu: %s header \"%s\" has %zu columns, more than the %d a cycle can have (%s)", src,
            lineno, ah_trace_format_name(lay->fmt), ah_scan_snip(ls, le, sn), nf, MAX_COLS,
            lay->layout);
    int seen[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < nf; i++) {
        char name[40];
        int found = -1;
        if (column_name(fs[i], fe[i], name, sizeof name))
            for (size_t k = 0; k < ncols; k++)
                if (strcmp(name, cols[k].name) == 0) found = (int)k;
        if (found < 0 && lay->fmt == AH_TRACE_FMT_VECTO &&
            (strcmp(name, "<s>") == 0 || strcmp(name, "<stop>") == 0))
            return ah_errf(AH_ERR_PARSE, err, errsz, "%s:%zu: %s", src, lineno,
                           VECTO_DISTANCE_REFUSAL);
        if (found < 0)
            return ah_errf(AH_ERR_PARSE, err, errsz,
                           "%s:%zu: %s column \"%s\" is not one airhybrid reads: the columns are "
                           "%s%s",
                           src, lineno, ah_trace_format_name(lay->fmt),
                           ah_scan_snip(fs[i], fe[i], sn), lay->layout,
                           lay->fmt == AH_TRACE_FMT_VECTO
                               ? " (the model has no input for auxiliary power, air speed or "
                                 "gear columns: remove them)"
                               : "");
        enum role r = cols[found].role;
        if (seen[r]++ && r != COL_IGNORED)
            return ah_errf(AH_ERR_PARSE, err, errsz, "%s:%zu: %s column \"%s\" appears twice",
                           src, lineno, ah_trace_format_name(lay->fmt), cols[found].name);
        lay->role[i] = r;
    }
    if (!seen[COL_TIME] || !seen[COL_SPEED])
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: %s header \"%s\" has no %s column: the columns are %s", src,
                       lineno, ah_trace_format_name(lay->fmt), ah_scan_snip(ls, le, sn),
                       seen[COL_TIME] ? "speed" : "time", lay->layout);
    lay->ncols = (int)nf;
    lay->has_grade = seen[COL_GRADE] > 0;
    return AH_OK;
}

/* The format of a first content line (see ah_trace_parse). */
static ah_trace_format detect(const char *ls, const char *le)
{
    char low[256];
    size_t n = (size_t)(le - ls) < sizeof low - 1 ? (size_t)(le - ls) : sizeof low - 1;
    for (size_t i = 0; i < n; i++)
        low[i] = lower(ls[i]);
    low[n] = '\0';
    if (strstr(low, "<t>") || strstr(low, "<s>") || strstr(low, "<v>")) return AH_TRACE_FMT_VECTO;
    if (strstr(low, "cycsecs")) return AH_TRACE_FMT_FASTSIM_LEGACY;
    const char *fs[MAX_COLS], *fe[MAX_COLS];
    size_t nf = ah_scan_split(ls, le, ',', fs, fe, MAX_COLS);
    int time_s = 0, mps = 0;
    for (size_t i = 0; i < nf && i < MAX_COLS; i++) {
        char name[40];
        if (!column_name(fs[i], fe[i], name, sizeof name)) continue;
        if (strcmp(name, "time_s") == 0) time_s = 1;
        if (strcmp(name, "mps") == 0) mps = 1;
    }
    if (time_s && mps) return AH_TRACE_FMT_FASTSIM;
    if (memchr(ls, ';', n)) {
        nf = ah_scan_split(ls, le, ';', fs, fe, MAX_COLS);
        double x;
        if (nf >= 1 && parse_number(fs[0], fe[0], &x) == AH_NUM_OK) return AH_TRACE_FMT_SUMO;
    }
    return AH_TRACE_FMT_AIRHYBRID;
}

static const char *const role_label[] = {"time", "speed", "grade", "ignored"};

static ah_status parse_row(const char *ls, const char *le, const layout *lay, const char *src,
                           size_t lineno, double row[3], char *err, size_t errsz)
{
    char sl[AH_SCAN_SNIP_BUF], sf[AH_SCAN_SNIP_BUF];
    const char *fs[MAX_COLS], *fe[MAX_COLS];
    size_t nf = ah_scan_split(ls, le, lay->sep, fs, fe, MAX_COLS);
    int ok_count = lay->fmt == AH_TRACE_FMT_SUMO ? nf >= 2 && nf <= 4 : nf == (size_t)lay->ncols;
    if (!ok_count)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: \"%s\" has %zu field%s where %s expects %s", src, lineno,
                       ah_scan_snip(ls, le, sl), nf, nf == 1 ? "" : "s",
                       ah_trace_format_name(lay->fmt), lay->layout);
    if (lay->fmt == AH_TRACE_FMT_SUMO && nf != (size_t)lay->ncols)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: \"%s\" has %zu fields but the first line has %d: every line of "
                       "a SUMO cycle has the same columns",
                       src, lineno, ah_scan_snip(ls, le, sl), nf, lay->ncols);
    row[2] = 0.0;
    for (size_t i = 0; i < nf; i++) {
        enum role r = lay->role[i];
        double x = 0.0;
        const char *what = lay->fmt == AH_TRACE_FMT_SUMO && i == 2 ? "acceleration"
                                                                   : role_label[r];
        ah_num_result nr = parse_number(fs[i], fe[i], &x);
        if (nr == AH_NUM_LOCALE) nr = AH_NUM_BAD; /* parse_number's reading (above) */
        if (nr != AH_NUM_OK) {
            if ((nr == AH_NUM_EMPTY || nr == AH_NUM_BAD) && r == COL_IGNORED &&
                lay->fmt != AH_TRACE_FMT_SUMO)
                continue; /* road type */
            return ah_scan_number_error(nr, src, lineno, what, fs[i], fe[i], ls, le, err, errsz);
        }
        if (r == COL_SPEED && x < 0.0)
            return ah_errf(AH_ERR_PARSE, err, errsz,
                           "%s:%zu: speed %s in \"%s\" is negative: speed must be >= 0", src,
                           lineno, ah_scan_snip(fs[i], fe[i], sf), ah_scan_snip(ls, le, sl));
        if (r == COL_GRADE && lay->grade == GRADE_DEGREES && !(fabs(x) < 90.0))
            return ah_errf(AH_ERR_PARSE, err, errsz,
                           "%s:%zu: slope %s in \"%s\" is not between -90 and 90 degrees", src,
                           lineno, ah_scan_snip(fs[i], fe[i], sf), ah_scan_snip(ls, le, sl));
        if (r != COL_IGNORED) row[r] = x;
    }
    /* to SI: km/h / 3.6 exactly as trace.c does; grade as rise over run */
    if (lay->kmh) row[1] = row[1] / 3.6 + 0.0;
    if (lay->grade == GRADE_PERCENT) row[2] /= 100.0;
    if (lay->grade == GRADE_DEGREES) row[2] = tan(row[2] * (AH_PI / 180.0));
    return AH_OK;
}

ah_status ah_trace_parse(const char *text, size_t len, const char *source, ah_trace *out,
                         ah_trace_format *detected, char *err, size_t errsz)
{
    const char *src = source ? source : "trace";
    if (!out) return ah_errf(AH_ERR_RANGE, err, errsz, "%s: no trace to parse into", src);
    out->n = 0;
    out->t = out->v = out->grade = NULL;
    if (!text) return ah_trace_parse_csv(text, len, source, out, err, errsz);
    ah_scan_lines r = {text, text + len, 0};
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) r.p += 3; /* a UTF-8 byte-order mark */
    const char *ls, *le;
    ah_scan_lines first = r;
    ah_trace_format f = next_content(&first, &ls, &le) ? detect(ls, le) : AH_TRACE_FMT_AIRHYBRID;
    if (detected) *detected = f;
    if (f == AH_TRACE_FMT_AIRHYBRID) return ah_trace_parse_csv(text, len, source, out, err, errsz);

    layout lay = {f, ',', 0, {COL_TIME}, 0, GRADE_RATIO, 0, ""};
    ah_status rc;
    ah_scan_lines body = r;
    switch (f) {
    case AH_TRACE_FMT_FASTSIM:
        lay.layout = "time_s, mps and optionally grade (rise over run) and road_type (ignored)";
        next_content(&body, &ls, &le);
        rc = map_header(ls, le, fastsim_cols, 4, &lay, src, body.lineno, err, errsz);
        break;
    case AH_TRACE_FMT_FASTSIM_LEGACY:
        lay.layout = "cycSecs, cycMps and optionally cycGrade (rise over run) and cycRoadType "
                     "(ignored)";
        next_content(&body, &ls, &le);
        rc = map_header(ls, le, legacy_cols, 4, &lay, src, body.lineno, err, errsz);
        break;
    case AH_TRACE_FMT_VECTO:
        lay.layout = "<t> (s), <v> (km/h) and optionally <grad> (%)";
        lay.kmh = 1;
        lay.grade = GRADE_PERCENT;
        next_content(&body, &ls, &le);
        rc = map_header(ls, le, vecto_cols, 3, &lay, src, body.lineno, err, errsz);
        break;
    default: { /* SUMO: no header; the first line sets the number of columns */
        lay.layout = "t;v (s, m/s), optionally ;a (m/s^2, not used: the speed trace fixes it) "
                     "and ;slope (degrees)";
        lay.sep = ';';
        lay.grade = GRADE_DEGREES;
        const char *fs[MAX_COLS], *fe[MAX_COLS];
        size_t nf = ah_scan_split(ls, le, ';', fs, fe, MAX_COLS);
        lay.ncols = nf >= 2 && nf <= 4 ? (int)nf : 2;
        enum role sumo_roles[4] = {COL_TIME, COL_SPEED, COL_IGNORED, COL_GRADE};
        memcpy(lay.role, sumo_roles, sizeof sumo_roles);
        lay.has_grade = nf == 4;
        rc = AH_OK;
        break;
    }
    }
    if (rc != AH_OK) return rc;

    ah_scan_lines count = body;
    size_t n = 0;
    while (next_content(&count, &ls, &le))
        n++;
    if (n < 2)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s: %zu data line%s%s: a trace needs at least two samples", src, n,
                       n == 1 ? "" : "s", f == AH_TRACE_FMT_SUMO ? "" : " after the header");
    rc = ah_trace_alloc(out, n, lay.has_grade, err, errsz);
    if (rc != AH_OK) return rc;
    size_t k = 0, prev_line = 0;
    while (next_content(&body, &ls, &le)) {
        double row[3];
        rc = parse_row(ls, le, &lay, src, body.lineno, row, err, errsz);
        if (rc != AH_OK) goto fail;
        if (k > 0 && (rc = ah_scan_time_order(src, body.lineno, row[0], out->t[k - 1],
                                              prev_line, err, errsz)))
            goto fail;
        out->t[k] = row[0];
        out->v[k] = row[1];
        if (out->grade) out->grade[k] = row[2];
        prev_line = body.lineno;
        k++;
    }
    rc = ah_trace_check(out, src, err, errsz);
    if (rc == AH_OK) return AH_OK;
fail:
    ah_trace_free(out);
    return rc;
}

/* ---- writing ----------------------------------------------------------------------------- */

typedef struct {
    char *p;
    size_t len, cap;
} sbuf;

static void put(sbuf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(b->p + b->len, b->cap - b->len, fmt, ap);
    va_end(ap);
    if (n > 0) b->len += (size_t)n < b->cap - b->len ? (size_t)n : b->cap - b->len - 1;
}

/* 17 significant digits: the double back exactly. */
#define G17 "%.17g"
/* the most one row can take: four numbers of at most 24 characters, separators, newline */
#define ROW_MAX 112

ah_status ah_trace_write(const ah_trace *tr, ah_trace_format f, char **text, size_t *len,
                         char *err, size_t errsz)
{
    *text = NULL;
    *len = 0;
    if ((unsigned)f >= AH_TRACE_FMT_COUNT)
        return ah_errf(AH_ERR_RANGE, err, errsz, "unknown cycle format %d (allowed: %s)", (int)f,
                       AH_TRACE_FORMAT_NAMES);
    ah_status rc = ah_trace_check(tr, "cycle", err, errsz);
    if (rc != AH_OK) return rc;
    /* a slope in degrees carries a grade only while it is clearly below 90 degrees */
    for (size_t i = 0; f == AH_TRACE_FMT_SUMO && tr->grade && i < tr->n; i++)
        if (!(fabs(tr->grade[i]) <= AH_TRACE_SUMO_GRADE_MAX))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "grade[%zu] = %.10g is too steep for SUMO's slope in degrees (at most "
                           "%g, %.2f degrees)",
                           i + 1, tr->grade[i], AH_TRACE_SUMO_GRADE_MAX,
                           atan(AH_TRACE_SUMO_GRADE_MAX) * 180.0 / AH_PI);
    sbuf b = {NULL, 0, tr->n * ROW_MAX + 128};
    b.p = malloc(b.cap);
    if (!b.p)
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory writing %zu samples", tr->n);
    b.p[0] = '\0';
    switch (f) {
    case AH_TRACE_FMT_AIRHYBRID:
        put(&b, tr->grade ? "time_s,speed_mps,grade\n" : "time_s,speed_mps\n");
        break;
    case AH_TRACE_FMT_FASTSIM: put(&b, "time_s,mps,grade,road_type\n"); break;
    case AH_TRACE_FMT_FASTSIM_LEGACY: put(&b, "cycSecs,cycMps,cycGrade,cycRoadType\n"); break;
    case AH_TRACE_FMT_VECTO: put(&b, "<t>,<v>,<grad>\n"); break;
    default: break; /* SUMO has no header */
    }
    for (size_t i = 0; i < tr->n; i++) {
        double t = tr->t[i], v = tr->v[i], g = tr->grade ? tr->grade[i] : 0.0;
        switch (f) {
        case AH_TRACE_FMT_AIRHYBRID:
            if (tr->grade) put(&b, G17 "," G17 "," G17 "\n", t, v, g);
            else put(&b, G17 "," G17 "\n", t, v);
            break;
        case AH_TRACE_FMT_FASTSIM:
        case AH_TRACE_FMT_FASTSIM_LEGACY: put(&b, G17 "," G17 "," G17 ",0\n", t, v, g); break;
        case AH_TRACE_FMT_VECTO: put(&b, G17 "," G17 "," G17 "\n", t, v * 3.6, g * 100.0); break;
        default:
            if (!tr->grade) {
                put(&b, G17 ";" G17 "\n", t, v);
            } else {
                double a = i + 1 < tr->n ? (tr->v[i + 1] - v) / (tr->t[i + 1] - t) : 0.0;
                put(&b, G17 ";" G17 ";" G17 ";" G17 "\n", t, v, a, atan(g) * (180.0 / AH_PI));
            }
            break;
        }
    }
    *text = b.p;
    *len = b.len;
    return AH_OK;
}
