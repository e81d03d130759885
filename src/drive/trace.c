/* trace.c — driving cycles: the CSV reader, interpolation and the cycle statistics.
 *
 * Speed and grade are piecewise linear in time.  The reader works on a buffer of known length
 * (no NUL terminator needed, one linear pass to count and one to read), converts to SI once
 * and names the first unreadable line by source:line.  Statistics are defined in trace.h.
 */
#include "trace.h"
#include "text.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------------------------------- */
/* Storage and validation                                                                   */

void ah_trace_free(ah_trace *tr)
{
    if (!tr) return;
    free(tr->t);
    free(tr->v);
    free(tr->grade);
    tr->n = 0;
    tr->t = tr->v = tr->grade = NULL;
}

ah_status ah_trace_alloc(ah_trace *tr, size_t n, int with_grade, char *err, size_t errsz)
{
    if (!tr) return ah_errf(AH_ERR_RANGE, err, errsz, "trace: no trace to allocate into");
    tr->n = 0;
    tr->t = tr->v = tr->grade = NULL;
    /* calloc(0) may legitimately return NULL; an empty trace is simply all NULL. */
    if (n == 0) return AH_OK;
    if (n > SIZE_MAX / sizeof(double))
        return ah_errf(AH_ERR_NOMEM, err, errsz,
                       "trace: %zu samples do not fit in the address space", n);
    tr->t = calloc(n, sizeof(double));
    tr->v = calloc(n, sizeof(double));
    if (with_grade) tr->grade = calloc(n, sizeof(double));
    if (!tr->t || !tr->v || (with_grade && !tr->grade)) {
        ah_trace_free(tr);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "trace: cannot allocate %zu samples", n);
    }
    tr->n = n;
    return AH_OK;
}

ah_status ah_trace_check(const ah_trace *tr, const char *source, char *err, size_t errsz)
{
    const char *src = source ? source : "trace";
    size_t n = tr ? tr->n : 0;
    if (n < 2)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: %zu sample%s: a trace needs at least two samples", src, n,
                       n == 1 ? "" : "s");
    if (!tr->t || !tr->v)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: the time or speed array is missing", src);
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(tr->t[i]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: time %.10g s is not allowed: time must be finite", src,
                           i + 1, tr->t[i]);
        if (!(fabs(tr->t[i]) <= AH_TRACE_TIME_MAX_S))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: time %.10g s is not allowed: time must be within "
                           "+-%g s",
                           src, i + 1, tr->t[i], AH_TRACE_TIME_MAX_S);
        if (i > 0 && !(tr->t[i] > tr->t[i - 1]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: time %.10g s is not after the previous sample "
                           "(%.10g s): time must increase strictly",
                           src, i + 1, tr->t[i], tr->t[i - 1]);
        if (i > 0 && !(tr->t[i] - tr->t[i - 1] >= AH_TRACE_STEP_MIN_S))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: time %.10g s is %.3g s after the previous sample: "
                           "samples must be at least %g s apart",
                           src, i + 1, tr->t[i], tr->t[i] - tr->t[i - 1], AH_TRACE_STEP_MIN_S);
        if (!isfinite(tr->v[i]) || !(tr->v[i] >= 0.0))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: speed %.10g m/s is not allowed: speed must be "
                           "finite and >= 0",
                           src, i + 1, tr->v[i]);
        if (tr->v[i] > AH_TRACE_SPEED_MAX_MPS)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: speed %.10g m/s is not allowed: speed must be at "
                           "most %g m/s (%g km/h)",
                           src, i + 1, tr->v[i], AH_TRACE_SPEED_MAX_MPS,
                           AH_TRACE_SPEED_MAX_MPS * 3.6);
        if (tr->grade && !isfinite(tr->grade[i]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: sample %zu: grade %.10g is not allowed: grade must be finite", src,
                           i + 1, tr->grade[i]);
    }
    return AH_OK;
}

/* ---------------------------------------------------------------------------------------- */
/* CSV reader                                                                               */

enum speed_unit { SPEED_MPS, SPEED_KMH, SPEED_MPH };
enum grade_unit { GRADE_NONE, GRADE_RATIO, GRADE_PERCENT };

typedef struct {
    char sep;
    int ncols; /* 2 or 3 */
    enum speed_unit speed;
    enum grade_unit grade;
} csv_layout;

/* Header names after normalisation (lower case, no blanks, "(...)" read as "[...]"). */
static const char *const time_names[] = {"time_s", "time[s]", "t", "t[s]"};
static const struct {
    const char *name;
    enum speed_unit unit;
} speed_names[] = {
    {"speed_kmh", SPEED_KMH},  {"speed[km/h]", SPEED_KMH}, {"speed_mps", SPEED_MPS},
    {"speed[m/s]", SPEED_MPS}, {"v", SPEED_MPS},           {"speed_mph", SPEED_MPH},
    {"speed[mph]", SPEED_MPH},
};
static const struct {
    const char *name;
    enum grade_unit unit;
} grade_names[] = {
    {"grade", GRADE_RATIO}, {"grade_percent", GRADE_PERCENT}, {"grade[%]", GRADE_PERCENT}};

#define ACCEPTED_LAYOUTS                                                                           \
    "accepted layouts are \"time_s,speed_kmh\", \"time_s,speed_mps\" with an optional third "      \
    "column \"grade\" (rise over run) or \"grade_percent\", and \"t;v\" (v in m/s); the time "     \
    "column may also be \"time [s]\", the speed column \"speed [km/h]\", \"speed [m/s]\", "        \
    "\"speed_mph\" or \"v\" (m/s); ',' or ';' separates the columns"

/* ---- the CSV scanner (trace.h), shared with trace_formats.c ----------------------------- */

int ah_scan_is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

void ah_scan_trim(const char **s, const char **e)
{
    while (*s < *e && ah_scan_is_blank(**s))
        (*s)++;
    while (*e > *s && ah_scan_is_blank((*e)[-1]))
        (*e)--;
}

/* Quotes input in a message: control and non-ASCII bytes become '?' so that a fuzzed or binary
 * file cannot put terminal escapes or broken UTF-8 into the error text. */
const char *ah_scan_snip(const char *s, const char *e, char buf[AH_SCAN_SNIP_BUF])
{
    size_t n = (size_t)(e - s), k = n > AH_SCAN_SNIP_MAX ? AH_SCAN_SNIP_MAX : n;
    for (size_t i = 0; i < k; i++) {
        unsigned char c = (unsigned char)s[i];
        buf[i] = (c < 0x20 || c >= 0x7f) ? '?' : (char)c;
    }
    if (n > k) {
        memcpy(buf + k, "...", 3);
        k += 3;
    }
    buf[k] = '\0';
    return buf;
}

int ah_scan_next_line(ah_scan_lines *r, const char **ls, const char **le)
{
    if (r->p >= r->end) return 0;
    const char *nl = memchr(r->p, '\n', (size_t)(r->end - r->p));
    *ls = r->p;
    *le = nl ? nl : r->end;
    r->p = nl ? nl + 1 : r->end;
    r->lineno++;
    ah_scan_trim(ls, le);
    return 1;
}

int ah_scan_is_content(const char *ls, const char *le)
{
    return ls < le && *ls != '#';
}

/* Numbers follow the one grammar of text.h (ah_parse_decimal): plain decimals, no hex, inf or
 * nan, '.' the decimal point whatever the locale. */
static ah_num_result parse_number(const char *s, const char *e, double *x)
{
    return ah_parse_decimal(s, (size_t)(e - s), x);
}

ah_status ah_scan_time_order(const char *src, size_t lineno, double t, double t_prev,
                             size_t prev_line, char *err, size_t errsz)
{
    if (t > t_prev) return AH_OK;
    return ah_errf(AH_ERR_PARSE, err, errsz,
                   "%s:%zu: time %.10g s is not after the previous sample (%.10g s, line %zu): "
                   "time must increase strictly",
                   src, lineno, t, t_prev, prev_line);
}

ah_status ah_scan_number_error(ah_num_result nr, const char *src, size_t lineno, const char *what,
                               const char *fs, const char *fe, const char *ls, const char *le,
                               char *err, size_t errsz)
{
    char sl[AH_SCAN_SNIP_BUF], sf[AH_SCAN_SNIP_BUF];
    switch (nr) {
    case AH_NUM_EMPTY:
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: the %s field of \"%s\" is empty: expected a number", src, lineno,
                       what, ah_scan_snip(ls, le, sl));
    case AH_NUM_NONFINITE:
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: %s \"%s\" in \"%s\" is not finite: NaN and infinity are not "
                       "allowed",
                       src, lineno, what, ah_scan_snip(fs, fe, sf), ah_scan_snip(ls, le, sl));
    case AH_NUM_LONG:
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: %s \"%s\" is longer than %d characters: expected a number", src,
                       lineno, what, ah_scan_snip(fs, fe, sf), AH_NUM_MAX_LEN);
    case AH_NUM_LOCALE:
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: %s \"%s\" could not be converted: the numeric locale does "
                       "not use '.' as the decimal point; run under the \"C\" locale",
                       src, lineno, what, ah_scan_snip(fs, fe, sf));
    case AH_NUM_OK:
    case AH_NUM_BAD:
    default:
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: %s \"%s\" in \"%s\" is not a number: expected a decimal such "
                       "as 12.5 or 1e-3, with '.' as the decimal point",
                       src, lineno, what, ah_scan_snip(fs, fe, sf), ah_scan_snip(ls, le, sl));
    }
}

size_t ah_scan_split(const char *s, const char *e, char sep, const char **fs, const char **fe,
                     size_t max)
{
    size_t count = 0;
    for (;;) {
        const char *q = memchr(s, sep, (size_t)(e - s));
        const char *end = q ? q : e;
        if (count < max) {
            fs[count] = s;
            fe[count] = end;
            ah_scan_trim(&fs[count], &fe[count]);
        }
        count++;
        if (!q) break;
        s = q + 1;
    }
    return count;
}

/* Lower case, blanks dropped, parentheses read as brackets; 0 if too long to be a name. */
static int normalise_name(const char *s, const char *e, char *out, size_t outsz)
{
    size_t k = 0;
    for (; s < e; s++) {
        char c = *s;
        if (ah_scan_is_blank(c)) continue;
        if (c >= 'A' && c <= 'Z') c = (char)(c - 'A' + 'a');
        if (c == '(') c = '[';
        if (c == ')') c = ']';
        if (k + 1 >= outsz) return 0;
        out[k++] = c;
    }
    out[k] = '\0';
    return 1;
}

static ah_status parse_header(const char *ls, const char *le, const char *src, size_t lineno,
                              csv_layout *lay, char *err, size_t errsz)
{
    char sn[AH_SCAN_SNIP_BUF];
    lay->sep = memchr(ls, ';', (size_t)(le - ls)) ? ';' : ',';
    const char *fs[3], *fe[3];
    size_t nf = ah_scan_split(ls, le, lay->sep, fs, fe, 3);
    double dummy;
    if (nf >= 1 && parse_number(fs[0], fe[0], &dummy) == AH_NUM_OK)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: no header: \"%s\" is data, but the first line must name the "
                       "columns; " ACCEPTED_LAYOUTS,
                       src, lineno, ah_scan_snip(ls, le, sn));
    char name[3][32];
    int ok = nf == 2 || nf == 3;
    for (size_t i = 0; ok && i < nf; i++)
        ok = normalise_name(fs[i], fe[i], name[i], sizeof name[i]);
    int found_time = 0, found_speed = 0;
    lay->speed = SPEED_MPS;
    lay->grade = GRADE_NONE;
    if (ok) {
        for (size_t i = 0; i < sizeof time_names / sizeof time_names[0]; i++)
            if (strcmp(name[0], time_names[i]) == 0) found_time = 1;
        for (size_t i = 0; i < sizeof speed_names / sizeof speed_names[0]; i++)
            if (strcmp(name[1], speed_names[i].name) == 0) {
                found_speed = 1;
                lay->speed = speed_names[i].unit;
            }
        if (nf == 3)
            for (size_t i = 0; i < sizeof grade_names / sizeof grade_names[0]; i++)
                if (strcmp(name[2], grade_names[i].name) == 0) lay->grade = grade_names[i].unit;
    }
    if (!ok || !found_time || !found_speed || (nf == 3 && lay->grade == GRADE_NONE))
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: header \"%s\" is not recognised; " ACCEPTED_LAYOUTS, src, lineno,
                       ah_scan_snip(ls, le, sn));
    lay->ncols = (int)nf;
    return AH_OK;
}

static const char *const field_label[3] = {"time", "speed", "grade"};

static ah_status parse_row(const char *ls, const char *le, const csv_layout *lay, const char *src,
                           size_t lineno, double row[3], char *err, size_t errsz)
{
    char sl[AH_SCAN_SNIP_BUF], sf[AH_SCAN_SNIP_BUF];
    const char *fs[3], *fe[3];
    size_t nf = ah_scan_split(ls, le, lay->sep, fs, fe, 3);
    if (nf != (size_t)lay->ncols)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: \"%s\" has %zu field%s where %d are expected (%s) separated by "
                       "'%c'%s",
                       src, lineno, ah_scan_snip(ls, le, sl), nf, nf == 1 ? "" : "s", lay->ncols,
                       lay->ncols == 3 ? "time, speed, grade" : "time, speed", lay->sep,
                       lay->sep == ',' && nf > (size_t)lay->ncols
                           ? "; if ',' is meant as a decimal point, use '.'"
                           : "");
    for (int i = 0; i < lay->ncols; i++) {
        ah_num_result nr = parse_number(fs[i], fe[i], &row[i]);
        if (nr != AH_NUM_OK)
            return ah_scan_number_error(nr, src, lineno, field_label[i], fs[i], fe[i], ls, le,
                                        err, errsz);
    }
    if (row[1] < 0.0)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s:%zu: speed %s in \"%s\" is negative: speed must be >= 0", src, lineno,
                       ah_scan_snip(fs[1], fe[1], sf), ah_scan_snip(ls, le, sl));
    return AH_OK;
}

/* km/h / 3.6 and mph * 0.44704 are the exact definitions; dividing (not multiplying by a
 * rounded 1/3.6) keeps 36 km/h at exactly the double nearest 10 m/s. */
static double speed_to_si(double x, enum speed_unit u)
{
    switch (u) {
    case SPEED_KMH:
        return x / 3.6 + 0.0; /* + 0.0 turns -0 into +0 */
    case SPEED_MPH:
        return x * 0.44704 + 0.0;
    case SPEED_MPS:
        break;
    }
    return x + 0.0;
}

ah_status ah_trace_parse_csv(const char *text, size_t len, const char *source, ah_trace *out,
                             char *err, size_t errsz)
{
    const char *src = source ? source : "trace";
    if (!out) return ah_errf(AH_ERR_RANGE, err, errsz, "%s: no trace to parse into", src);
    out->n = 0;
    out->t = out->v = out->grade = NULL;
    if (!text && len > 0)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: no text (NULL) but length %zu", src, len);
    if (!text) text = "";

    ah_scan_lines r = {text, text + len, 0};
    /* A UTF-8 byte-order mark, as spreadsheet exports write it. */
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) r.p += 3;

    const char *ls = NULL, *le = NULL;
    int have;
    do
        have = ah_scan_next_line(&r, &ls, &le);
    while (have && !ah_scan_is_content(ls, le));
    if (!have)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s: no header line (the text is empty or holds only blank and comment "
                       "lines); expected a header such as \"time_s,speed_kmh\"",
                       src);
    csv_layout lay = {',', 2, SPEED_MPS, GRADE_NONE};
    ah_status rc = parse_header(ls, le, src, r.lineno, &lay, err, errsz);
    if (rc != AH_OK) return rc;

    /* First pass: count the data lines so that the arrays are allocated once, exactly. */
    ah_scan_lines body = r;
    size_t n = 0;
    while (ah_scan_next_line(&r, &ls, &le))
        if (ah_scan_is_content(ls, le)) n++;
    if (n < 2)
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s: %zu data line%s after the header: a trace needs at least two samples",
                       src, n, n == 1 ? "" : "s");
    rc = ah_trace_alloc(out, n, lay.grade != GRADE_NONE, err, errsz);
    if (rc != AH_OK) return rc;

    size_t k = 0, prev_line = 0;
    while (ah_scan_next_line(&body, &ls, &le)) {
        if (!ah_scan_is_content(ls, le)) continue;
        double row[3] = {0.0, 0.0, 0.0};
        rc = parse_row(ls, le, &lay, src, body.lineno, row, err, errsz);
        if (rc != AH_OK) goto fail;
        /* Checked here, not only in ah_trace_check, so that the message names the line. */
        if (k > 0 && (rc = ah_scan_time_order(src, body.lineno, row[0], out->t[k - 1],
                                              prev_line, err, errsz)))
            goto fail;
        out->t[k] = row[0];
        out->v[k] = speed_to_si(row[1], lay.speed);
        if (out->grade) out->grade[k] = lay.grade == GRADE_PERCENT ? row[2] / 100.0 : row[2];
        prev_line = body.lineno;
        k++;
    }
    rc = ah_trace_check(out, src, err, errsz);
    if (rc != AH_OK) goto fail;
    return AH_OK;
fail:
    ah_trace_free(out);
    return rc;
}

/* ---------------------------------------------------------------------------------------- */
/* Interpolation                                                                            */

/* Segment i with t[i] <= t < t[i+1], for t0 < t < tn.  A time step usually stays in the
 * hinted segment or moves a few forward, so walk a little from the hint before bisecting. */
static size_t find_segment(const ah_trace *tr, double t, size_t *hint)
{
    const double *ts = tr->t;
    size_t last = tr->n - 2, i = hint ? *hint : 0;
    if (i > last) i = last;
    enum { WALK = 4 };
    if (t >= ts[i]) {
        for (int s = 0; s < WALK; s++) {
            if (t < ts[i + 1]) return i;
            i++; /* cannot pass last: t < tn */
        }
    } else {
        for (int s = 0; s < WALK && i > 0; s++) {
            i--;
            if (t >= ts[i]) return i;
        }
    }
    size_t lo = 0, hi = last + 1; /* t[lo] <= t < t[hi] */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (t >= ts[mid])
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

static double interpolate(const ah_trace *tr, const double *y, double t, size_t *hint)
{
    if (!tr || tr->n == 0 || !tr->t || !y) return NAN;
    if (isnan(t)) return NAN;
    size_t n = tr->n;
    if (n == 1 || t <= tr->t[0]) {
        if (hint) *hint = 0;
        return y[0];
    }
    if (t >= tr->t[n - 1]) {
        if (hint) *hint = n - 2;
        return y[n - 1];
    }
    size_t i = find_segment(tr, t, hint);
    if (hint) *hint = i;
    double t0 = tr->t[i], t1 = tr->t[i + 1];
    return y[i] + (y[i + 1] - y[i]) * ((t - t0) / (t1 - t0));
}

double ah_trace_speed(const ah_trace *tr, double t, size_t *hint)
{
    return interpolate(tr, tr ? tr->v : NULL, t, hint);
}

double ah_trace_grade(const ah_trace *tr, double t, size_t *hint)
{
    if (tr && !tr->grade) return 0.0; /* flat road */
    return interpolate(tr, tr ? tr->grade : NULL, t, hint);
}

/* ---------------------------------------------------------------------------------------- */
/* Statistics                                                                               */

/* Positive wheel work over dt with the speed linear from va to vb and the grade constant:
 * P = v (A + c v^2), A = m a + F_r + F_g constant, so with dt = dv / a the integral of
 * max(P, 0) is exact in closed form.  P < 0 only where v^2 < -A / c, i.e. below v*.  Rolling
 * resistance counts only while moving because P carries the factor v. */
static double positive_work(double dt, double va, double vb, double A, double c)
{
    double lo = fmin(va, vb), hi = fmax(va, vb);
    if (!(hi > 0.0)) return 0.0;
    if (!(hi > lo)) {
        double p = hi * (A + c * hi * hi);
        return p > 0.0 ? p * dt : 0.0;
    }
    double w = lo; /* lower end of the speed range with P >= 0 */
    if (A < 0.0) {
        if (!(c > 0.0)) return 0.0;
        double vstar = sqrt(-A / c);
        if (vstar >= hi) return 0.0;
        if (vstar > w) w = vstar;
    }
    /* (1/|a|) * integral_w^hi (A v + c v^3) dv, written without 1/a so that a near-flat
     * interval does not cancel: the factor (hi - w) / (hi - lo) is the fraction of dt with
     * P >= 0. */
    return dt * ((hi - w) / (hi - lo)) * (hi + w) * (0.5 * A + 0.25 * c * (hi * hi + w * w));
}

/* Where the grade varies inside an interval (user cycles only) the sign of P can change
 * because of the grade, not just the speed, and freezing the grade per sub-step would miss
 * both that and the grade-speed correlation (0.03 % off on a hilly test).  P = v B with
 * B = m a + F_r(g) + F_g(g) + c v^2 smooth in t, so each of 16 sub-steps is cut where B
 * changes sign (bisection) and the positive part integrated by 3-point Gauss-Legendre; against
 * a 10^5-step midpoint sum this agrees to better than 1e-9 relative. */
#define GRADE_SUBSTEPS 16

typedef struct {
    const ah_vehicle *veh;
    double c, ma, v0, dv, g0, dg; /* speed and grade linear in the fraction f of the interval */
} interval_load;

static double load_force(const interval_load *L, double f)
{
    double g = L->g0 + L->dg * f, v = L->v0 + L->dv * f;
    return L->ma + ah_vehicle_rolling_force(L->veh, g) + ah_vehicle_grade_force(L->veh, g) +
           L->c * v * v;
}

/* Integral of P over the fractions [fa, fb], in W times fraction. */
static double gauss3_power(const interval_load *L, double fa, double fb)
{
    static const double x[3] = {-0.77459666924148338, 0.0, 0.77459666924148338};
    static const double w[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
    double mid = 0.5 * (fa + fb), half = 0.5 * (fb - fa), sum = 0.0;
    for (int k = 0; k < 3; k++) {
        double f = mid + half * x[k];
        sum += w[k] * (L->v0 + L->dv * f) * load_force(L, f);
    }
    return sum * half;
}

static double interval_work(const ah_vehicle *veh, double c, double dt, double v0, double v1,
                            double g0, double g1)
{
    double ma = veh->mass * (v1 - v0) / dt;
    if (g0 == g1)
        return positive_work(
            dt, v0, v1, ma + ah_vehicle_rolling_force(veh, g0) + ah_vehicle_grade_force(veh, g0),
            c);
    if (v0 == 0.0 && v1 == 0.0) return 0.0;
    interval_load L = {veh, c, ma, v0, v1 - v0, g0, g1 - g0};
    double e = 0.0;
    for (int k = 0; k < GRADE_SUBSTEPS; k++) {
        double fa = (double)k / GRADE_SUBSTEPS, fb = (double)(k + 1) / GRADE_SUBSTEPS;
        int pa = load_force(&L, fa) >= 0.0, pb = load_force(&L, fb) >= 0.0;
        if (pa && pb) {
            e += gauss3_power(&L, fa, fb);
        } else if (pa != pb) {
            double lo = fa, hi = fb; /* B(lo) has the sign of B(fa) */
            for (int it = 0; it < 60 && hi - lo > 1e-15; it++) {
                double mid = 0.5 * (lo + hi);
                if ((load_force(&L, mid) >= 0.0) == pa)
                    lo = mid;
                else
                    hi = mid;
            }
            double r = 0.5 * (lo + hi);
            e += pa ? gauss3_power(&L, fa, r) : gauss3_power(&L, r, fb);
        }
    }
    return e * dt;
}

void ah_trace_stats_compute(const ah_trace *tr, const ah_vehicle *vehicle, ah_trace_stats *st)
{
    if (!st) return;
    memset(st, 0, sizeof *st);
    st->traction_energy_per_km = NAN;
    if (!tr || tr->n == 0 || !tr->t || !tr->v) return;
    size_t n = tr->n;
    const double *t = tr->t, *v = tr->v, *g = tr->grade;
    double c = vehicle ? ah_vehicle_aero_force(vehicle, 1.0) : 0.0;
    double dist = 0.0, idle = 0.0, pos_acc = 0.0, work = 0.0, vmax = v[0];
    double amax = 0.0, dmax = 0.0; /* 0 when the trace never accelerates (or decelerates) */
    int stops = 0;
    for (size_t i = 0; i + 1 < n; i++) {
        double dt = t[i + 1] - t[i], v0 = v[i], v1 = v[i + 1], dv = v1 - v0;
        double vm = 0.5 * (v0 + v1), slope = dv / dt;
        dist += vm * dt;
        if (v0 == 0.0 && v1 == 0.0) idle += dt;
        if (v0 > 0.0 && v1 == 0.0) stops++;
        if (v1 > vmax) vmax = v1;
        if (slope > amax) amax = slope;
        if (-slope > dmax) dmax = -slope;
        /* v_mid a+ dt = v_mid dv+, which is also the exact integral of v a over the interval */
        if (dv > 0.0) pos_acc += vm * dv;
        if (vehicle)
            work += interval_work(vehicle, c, dt, v0, v1, g ? g[i] : 0.0, g ? g[i + 1] : 0.0);
    }
    st->duration = t[n - 1] - t[0];
    st->distance = dist;
    st->max_speed = vmax;
    st->mean_speed = st->duration > 0.0 ? dist / st->duration : 0.0;
    st->idle_time = idle;
    st->stops = stops;
    st->max_accel = amax;
    st->max_decel = dmax;
    st->rpa = dist > 0.0 ? pos_acc / dist : 0.0;
    if (vehicle && dist > 0.0) st->traction_energy_per_km = work / (dist / 1000.0);
}
