/* trace.h — a driving cycle: the target vehicle speed (and road grade) against time.
 *
 * The speed between samples is linear in time.  Readers parse from memory (no file I/O here:
 * the CLI and the Lua boundary read files).  Statistics are those the regulations and the
 * literature quote: duration, distance (trapezoidal), speeds, idle time, stops,
 * accelerations, relative positive acceleration and positive traction energy per km.
 */
#ifndef AH_TRACE_H
#define AH_TRACE_H

#include <stddef.h>

#include "status.h"
#include "text.h"
#include "vehicle.h"

typedef struct {
    size_t n;
    double *t;     /* s, strictly increasing */
    double *v;     /* m/s, >= 0, finite */
    double *grade; /* rise over run (0.05 = 5 %); NULL when the road is flat */
} ah_trace;

/* Allocates n samples (grade only if with_grade), all zero.  AH_ERR_NOMEM on failure. */
ah_status ah_trace_alloc(ah_trace *tr, size_t n, int with_grade, char *err, size_t errsz);
void ah_trace_free(ah_trace *tr);

/* Bounds far beyond any road vehicle or speed logger that keep every statistic finite
 * (distance <= 2e12 m, |acceleration| <= 1e9 m/s^2) and a simulation finite in length. */
#define AH_TRACE_TIME_MAX_S 1e9      /* |t|, about 32 years */
#define AH_TRACE_SPEED_MAX_MPS 1000.0 /* 3600 km/h */
#define AH_TRACE_STEP_MIN_S 1e-6     /* samples closer than 1 us */

/* At least two samples; time finite, |t| <= AH_TRACE_TIME_MAX_S and strictly increasing by at
 * least AH_TRACE_STEP_MIN_S; speed in [0, AH_TRACE_SPEED_MAX_MPS]; grade finite.  The message
 * names the sample (1-based) and the value. */
ah_status ah_trace_check(const ah_trace *tr, const char *source, char *err, size_t errsz);

/* Parses a CSV text.  Accepted layouts (header required, case-insensitive):
 *   time_s,speed_kmh      time_s,speed_mps[,grade]      t;v   (semicolon, v in m/s)
 * plus header names with units (time [s] / time_s / t; speed_kmh, speed [km/h], speed_mps,
 * speed [m/s], speed_mph, v; grade, grade_percent).  Blank lines and lines starting with '#'
 * are skipped.  Errors name source:line and what could not be read. */
ah_status ah_trace_parse_csv(const char *text, size_t len, const char *source, ah_trace *out,
                             char *err, size_t errsz);

/* Speed (m/s) and grade at time t, linearly interpolated; held at the end values outside
 * the trace.  *hint (may be NULL) caches the segment for sequential access. */
double ah_trace_speed(const ah_trace *tr, double t, size_t *hint);
double ah_trace_grade(const ah_trace *tr, double t, size_t *hint);

typedef struct {
    double duration;       /* s, t_last - t_first */
    double distance;       /* m, trapezoidal */
    double max_speed;      /* m/s */
    double mean_speed;     /* m/s, distance / duration (idling included) */
    double idle_time;      /* s, intervals whose both ends are at zero speed */
    int stops;             /* number of times the speed comes to zero after moving */
    double max_accel;      /* m/s^2, largest (v[i+1]-v[i])/(t[i+1]-t[i]) */
    double max_decel;      /* m/s^2, largest deceleration, as a positive number */
    double rpa;            /* m/s^2, relative positive acceleration: sum(v a+ dt) / distance */
    double traction_energy_per_km; /* J/km at the wheels for the given vehicle, NAN if none */
} ah_trace_stats;

/* vehicle may be NULL (traction energy is then NAN). */
void ah_trace_stats_compute(const ah_trace *tr, const ah_vehicle *vehicle, ah_trace_stats *st);

/* ---- the CSV scanner of trace.c, shared with trace_formats.c -------------------------- */

/* Error messages quote at most this many bytes of the input. */
#define AH_SCAN_SNIP_MAX 40
#define AH_SCAN_SNIP_BUF (AH_SCAN_SNIP_MAX + 4)

typedef struct {
    const char *p, *end;
    size_t lineno;
} ah_scan_lines;

int ah_scan_is_blank(char c);
/* Drops blanks at both ends of [*s, *e). */
void ah_scan_trim(const char **s, const char **e);
/* Input quoted in a message: control and non-ASCII bytes as '?', at most AH_SCAN_SNIP_MAX bytes
 * and "..." after a cut.  Returns buf. */
const char *ah_scan_snip(const char *s, const char *e, char buf[AH_SCAN_SNIP_BUF]);
/* Next line with blanks (and a CR of CRLF) trimmed; 0 at the end of the text.  A last line
 * without a newline is a line; a final newline does not start an empty one. */
int ah_scan_next_line(ah_scan_lines *r, const char **ls, const char **le);
/* 1 for a line that is neither empty nor a '#' comment. */
int ah_scan_is_content(const char *ls, const char *le);
/* Splits [s, e) at sep into at most max trimmed fields; returns the total field count (which
 * may exceed max: the extra fields are counted, not stored). */
size_t ah_scan_split(const char *s, const char *e, char sep, const char **fs, const char **fe,
                    size_t max);
/* AH_OK when sample time t (s, on line lineno) comes after t_prev (on line prev_line);
 * AH_ERR_PARSE naming both lines otherwise: time must increase strictly. */
ah_status ah_scan_time_order(const char *src, size_t lineno, double t, double t_prev,
                             size_t prev_line, char *err, size_t errsz);
/* The message of a number field [fs, fe) of line [ls, le) that did not read (nr, not
 * AH_NUM_OK): "SRC:LINE: WHAT "x" in "line" is not a number: ..." and its kin.  Returns
 * AH_ERR_PARSE. */
ah_status ah_scan_number_error(ah_num_result nr, const char *src, size_t lineno, const char *what,
                               const char *fs, const char *fe, const char *ls, const char *le,
                               char *err, size_t errsz);

#endif
