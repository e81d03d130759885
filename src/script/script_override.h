/* script_override.h — `PATH=VALUE` overrides of a scenario's fields (`--set`, the design
 * studies' factors), applied to the scenario table after its file ran and before it is
 * validated, so that an overridden value is checked exactly as if it had been written in the
 * file (docs/scripting.md, "Overrides").
 *
 * Grammar (one for the command line and the studies):
 *   PATH  = SEGMENT { "." SEGMENT } ;   SEGMENT = NAME [ "[" INDEX "]" ]
 *           NAME an identifier ([A-Za-z_][A-Za-z0-9_]*), INDEX an integer >= 1
 *   VALUE = "true" | "false"            a boolean
 *         | a decimal number            (strtod syntax, finite: 0.08, 1.6e-3, -2) a number
 *         | '"' text '"' | "'" text "'" a string, quotes removed (to force a string)
 *         | any other text              a string as written (`cycle=wltc_class3b`)
 * `strategy.NAME=VALUE` rebuilds a tunable strategy (every shipped one, or a factory wrapped
 * by airhybrid.tunable) with parameter NAME changed; `strategy=NAME` puts the shipped
 * strategy NAME with its default parameters in place of the scenario's.  Overrides apply in
 * order; a later one of the same path wins.
 */
#ifndef AH_SCRIPT_OVERRIDE_H
#define AH_SCRIPT_OVERRIDE_H

#include <stddef.h>

#include "script.h"

/* Most overrides at a time (command line plus a study's factors). */
#define AH_OVERRIDE_MAX 64
/* Longest PATH (bytes). */
#define AH_OVERRIDE_PATH_MAX 128

/* Checks the syntax of "PATH=VALUE" without any scenario: AH_OK, or AH_ERR_RANGE with a
 * message naming the text and the grammar. */
ah_status ah_override_check(const char *spec, char *err, size_t errsz);

/* The overrides every scenario loaded by S from now on receives (ah_script_load_scenario and
 * `airhybrid test`).  The strings are copied.  n = 0 removes them. */
ah_status ah_script_set_overrides(ah_script *S, const char *const *specs, size_t n, char *err,
                                  size_t errsz);

/* After a scenario load by S that failed with AH_ERR_UNKNOWN_FIELD in the scenario's
 * validation (a field name that names nothing, written by the file or by an override): the
 * field's whole path ("tank.volme") into path and the rest of the message into hint, the
 * nearest field by its whole path (" (did you mean 'tank.volume'?)") or the fields of its
 * table ("; the fields of tank are: ..."), for a caller that names the field its own way (a
 * study's factor).  1, or 0 with nothing written when that load refused no field name (an
 * override that cannot be applied, a strategy parameter: their messages say it). */
int ah_script_unknown_field(const ah_script *S, char *path, size_t pn, char *hint, size_t hn);

/* A VALUE of the grammar, parsed: a boolean, a number or a string (text/len point into the
 * given text, quotes excluded). */
typedef enum { AH_VALUE_BOOL = 0, AH_VALUE_NUMBER, AH_VALUE_STRING } ah_value_kind;
typedef struct {
    ah_value_kind kind;
    int boolean;
    double number;
    const char *text;
    size_t len;
} ah_override_value;
void ah_override_value_parse(const char *text, ah_override_value *out);

/* The shortest decimal text of v that reads back as exactly v ("0.08", not
 * "0.080000000000000002"). */
void ah_format_number(double v, char *buf, size_t n);

#endif
