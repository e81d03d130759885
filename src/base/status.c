/* status.c — error formatting (see status.h). */
#include "status.h"

#include <stdarg.h>
#include <stdio.h>

ah_status ah_errf(ah_status rc, char *err, size_t errsz, const char *fmt, ...)
{
    if (err && errsz > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errsz, fmt, ap);
        va_end(ap);
    }
    return rc;
}

const char *ah_status_name(ah_status rc)
{
    switch (rc) {
    case AH_OK: return "ok";
    case AH_ERR_RANGE: return "out of range";
    case AH_ERR_UNREACHABLE: return "unreachable";
    case AH_ERR_PEAK: return "peak pressure limit";
    case AH_ERR_NUMERIC: return "numerical failure";
    case AH_ERR_IO: return "i/o error";
    case AH_ERR_PARSE: return "parse error";
    case AH_ERR_SCRIPT: return "script error";
    case AH_ERR_NOMEM: return "out of memory";
    case AH_ERR_BUDGET: return "budget exceeded";
    case AH_ERR_UNKNOWN_FIELD: return "unknown field";
    }
    return "unknown error";
}
