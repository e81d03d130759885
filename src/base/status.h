/* status.h — result codes and the one place error messages are formatted.
 *
 * Every function that can fail returns an ah_status and, when given a buffer, writes one
 * sentence into it that names the field or file, the value and what is allowed.  Physics
 * code never prints and never aborts.
 */
#ifndef AH_STATUS_H
#define AH_STATUS_H

#include <stddef.h>

typedef enum {
    AH_OK = 0,
    AH_ERR_RANGE,       /* an input is outside its allowed range */
    AH_ERR_UNREACHABLE, /* the mode cannot deliver what was asked (envelope, tank) */
    AH_ERR_PEAK,        /* the request would exceed the peak cylinder-pressure limit */
    AH_ERR_NUMERIC,     /* a solver failed to converge or produced a non-finite value */
    AH_ERR_IO,          /* a file could not be read or written */
    AH_ERR_PARSE,       /* a file could not be parsed */
    AH_ERR_SCRIPT,      /* a Lua script failed */
    AH_ERR_NOMEM,       /* allocation failed or the memory ceiling was hit */
    AH_ERR_BUDGET,      /* a script exceeded its time or instruction budget */
    AH_ERR_UNKNOWN_FIELD /* a field or parameter name (a scenario's, a --set path's) names
                          * nothing: the same for every value, unlike AH_ERR_RANGE */
} ah_status;

/* Formats into err (if err != NULL and errsz > 0) and returns rc, so that a caller can write
 * `return ah_errf(AH_ERR_RANGE, err, errsz, "...", ...)`. */
ah_status ah_errf(ah_status rc, char *err, size_t errsz, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

const char *ah_status_name(ah_status rc);

#endif
