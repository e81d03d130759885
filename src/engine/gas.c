/* gas.c — ideal gas constants (paper Table I: r, gamma). */
#include "gas.h"

ah_status ah_gas_init(ah_gas *g, double r, double gamma, char *err, size_t errsz)
{
    if (!(r > 0.0) || !isfinite(r))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "gas constant r = %g J/(kg K) is not allowed: it must be positive", r);
    if (!(gamma > 1.0) || !isfinite(gamma))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "heat-capacity ratio gamma = %g is not allowed: it must be > 1", gamma);
    g->r = r;
    g->gamma = gamma;
    g->cv = r / (gamma - 1.0);
    g->cp = gamma * r / (gamma - 1.0);
    g->k = (gamma - 1.0) / gamma;
    return AH_OK;
}
