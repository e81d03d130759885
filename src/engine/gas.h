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

/* Specific entropy of the state (T, p) over that of the reference (T0, p0), J/(kg K):
 * c_p ln(T/T0) - r ln(p/p0) (the tank's exergy, docs/model.md). */
static inline double ah_gas_ds(const ah_gas *g, double T, double p, double T0, double p0)
{
    return g->cp * log(T / T0) - g->r * log(p / p0);
}

/* The volume (m^3) at which gas at pressure p in volume V reaches pressure p2 along an
 * isentrope, p V^gamma constant: V (p / p2)^(1/gamma).  The valve-event volumes of the
 * paper are all of this form: the motor's full-expansion closing V_3 (p_4 = p_e), the
 * pump's re-expansion V_1 (eq 13) and opening V_3 (eq 16), supercharging's V_10 (eq 43). */
static inline double ah_gas_isentrope_volume(const ah_gas *g, double V, double p, double p2)
{
    return V * pow(p / p2, 1.0 / g->gamma);
}

#endif
