/* gas.h — the working fluid: an ideal gas with constant specific heats.
 *
 * The paper (Table I) uses r = 288 J/(kg K) and gamma = 1.4 for air in every mode, burned gas
 * included; c_v = r/(gamma-1) and c_p = gamma r/(gamma-1) are derived, never typed in.
 * Internal energy and enthalpy are referred to 0 K (u = c_v T, h = c_p T), as in eqs 1-49.
 */
#ifndef AH_GAS_H
#define AH_GAS_H

#include <math.h>
#include <stddef.h>

#include "status.h"

typedef struct {
    double r;     /* specific gas constant, J/(kg K) */
    double gamma; /* c_p / c_v, > 1 */
    double cv;    /* derived, J/(kg K) */
    double cp;    /* derived, J/(kg K) */
    double k;     /* derived, (gamma - 1) / gamma: exponent of T against p on an isentrope */
} ah_gas;

ah_status ah_gas_init(ah_gas *g, double r, double gamma, char *err, size_t errsz);

/* Specific entropy, J/(kg K), up to a constant: s = c_p ln T - r ln p. */
static inline double ah_gas_s(const ah_gas *g, double T, double p)
{
    return g->cp * log(T) - g->r * log(p);
}

#endif
