/* trace_formats.h — driving cycles in the formats of the simulators beside airhybrid:
 * FASTSim, VECTO and SUMO (docs/scenarios.md, "Cycles from other tools").  Parsing and
 * writing work on text in memory (the CLI and the Lua boundary do the file I/O).
 *
 *   fastsim         time_s,mps,grade[,road_type]          header; m/s, grade rise over run
 *   fastsim-legacy  cycSecs,cycMps,cycGrade[,cycRoadType]  the same, FASTSim's older names
 *   vecto           <t>,<v>[,<grad>]                      header; km/h, grade in %
 *                   (a distance-based cycle <s>,<v>,<stop> is refused: see the message)
 *   sumo            t;v[;a[;slope]]                        no header; m/s, m/s^2, degrees
 *   airhybrid       time_s,speed_mps[,grade]  and every layout of ah_trace_parse_csv
 */
#ifndef AH_TRACE_FORMATS_H
#define AH_TRACE_FORMATS_H

#include <stddef.h>

#include "status.h"
#include "trace.h"

typedef enum {
    AH_TRACE_FMT_AIRHYBRID, /* ah_trace_parse_csv's layouts; written as time_s,speed_mps[,grade] */
    AH_TRACE_FMT_FASTSIM,
    AH_TRACE_FMT_FASTSIM_LEGACY,
    AH_TRACE_FMT_VECTO,
    AH_TRACE_FMT_SUMO,
    AH_TRACE_FMT_COUNT
} ah_trace_format;

/* "airhybrid", "fastsim", "fastsim-legacy", "vecto", "sumo". */
const char *ah_trace_format_name(ah_trace_format f);
/* 0 and *f set, or -1 for an unknown name. */
int ah_trace_format_parse(const char *name, ah_trace_format *f);
/* The names, for messages: "airhybrid, fastsim, fastsim-legacy, vecto, sumo". */
#define AH_TRACE_FORMAT_NAMES "airhybrid, fastsim, fastsim-legacy, vecto, sumo"

/* 1 if a cycle given as a string names a file of one of these formats (it ends in .csv,
 * .vdri, .dri, .txt or .dat, any case), 0 if it is a name (nedc, NAME for NAME.csv, ...). */
int ah_trace_is_file_name(const char *s);

/* Detects the format from the first line that is not blank or a '#' comment (a header with
 * "<t>" or "<s>": VECTO; "cycSecs": FASTSim's older names; "time_s" with "mps": FASTSim;
 * numbers separated by ';' and no header: SUMO; anything else: ah_trace_parse_csv) and
 * parses the text.  *detected (may be NULL) gets the format.  Errors name source:line. */
ah_status ah_trace_parse(const char *text, size_t len, const char *source, ah_trace *out,
                         ah_trace_format *detected, char *err, size_t errsz);

/* Writes tr in format f into a new buffer (*text, NUL-terminated, *len bytes without the
 * NUL; free it).  Numbers have 17 significant digits, so reading the text back gives the
 * same trace to the last bit in SI formats and to within an ulp where units are converted
 * (km/h, %, degrees).  SUMO gets t;v without a grade, t;v;a;slope with one (a the forward
 * difference of v, 0 at the last sample), and refuses a grade steeper than
 * AH_TRACE_SUMO_GRADE_MAX, which degrees would not carry back to its value. */
#define AH_TRACE_SUMO_GRADE_MAX 100.0
ah_status ah_trace_write(const ah_trace *tr, ah_trace_format f, char **text, size_t *len,
                         char *err, size_t errsz);

#endif
