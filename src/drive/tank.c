/* tank.c — air tank, eqs 52-54 (see tank.h). */
#include "tank.h"

#include <math.h>

ah_status ah_tank_params_check(const ah_tank_params *tp, char *err, size_t errsz)
{
    if (!(tp->volume > 0.0) || !isfinite(tp->volume))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.volume = %g m^3 is not allowed: it must be positive", tp->volume);
    if (!(tp->max_pressure > 0.0) || !isfinite(tp->max_pressure))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.max_pressure = %g Pa is not allowed: it must be positive",
                       tp->max_pressure);
    if (!(tp->min_pressure > 0.0) || !(tp->min_pressure < tp->max_pressure))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.min_pressure = %g Pa is not allowed: it must be positive and below "
                       "tank.max_pressure = %g Pa",
                       tp->min_pressure, tp->max_pressure);
    if (!(tp->wall_conductance >= 0.0) || !isfinite(tp->wall_conductance))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.wall_conductance = %g W/K is not allowed: it must be >= 0",
                       tp->wall_conductance);
    if (!(tp->ambient_temperature > 0.0) || !isfinite(tp->ambient_temperature))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.ambient_temperature = %g K is not allowed: it must be positive",
                       tp->ambient_temperature);
    return AH_OK;
}

ah_status ah_tank_init(ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double p,
                       double T, char *err, size_t errsz)
{
    if (!(p > 0.0) || !isfinite(p))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.pressure = %g Pa is not allowed: it must be positive", p);
    if (p > tp->max_pressure)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.pressure = %g Pa is not allowed: it is above tank.max_pressure = "
                       "%g Pa",
                       p, tp->max_pressure);
    if (!(T > 0.0) || !isfinite(T))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank.temperature = %g K is not allowed: it must be positive", T);
    t->p = p;
    t->T = T;
    t->m = p * tp->volume / (g->r * T);
    return AH_OK;
}

ah_status ah_tank_exchange(ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double dm,
                           double dh, char *err, size_t errsz)
{
    double m2 = t->m + dm;
    double U2 = g->cv * t->m * t->T + dh;
    if (!(m2 > 0.0) || !(U2 > 0.0))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "the tank would be emptied: %g kg held, %g kg asked for", t->m, -dm);
    t->m = m2;
    t->T = U2 / (g->cv * m2);
    t->p = m2 * g->r * t->T / tp->volume;
    return AH_OK;
}

double ah_tank_wall_heat(ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double dt)
{
    if (tp->wall_conductance <= 0.0 || dt <= 0.0) return 0.0;
    double Ta = tp->ambient_temperature;
    double T2 = Ta + (t->T - Ta) * exp(-tp->wall_conductance * dt / (t->m * g->cv));
    double q = g->cv * t->m * (t->T - T2);
    t->T = T2;
    t->p = t->m * g->r * T2 / tp->volume;
    return q;
}

double ah_tank_energy(const ah_tank *t, const ah_gas *g)
{
    return g->cv * t->m * t->T;
}

double ah_tank_exergy(const ah_tank *t, const ah_gas *g, double p0, double T0)
{
    /* X = m [(u - u0) + p0 (v - v0) - T0 (s - s0)] */
    double du = g->cv * (t->T - T0);
    double dv = g->r * (t->T / t->p - T0 / p0);
    double ds = ah_gas_ds(g, t->T, t->p, T0, p0);
    return t->m * (du + p0 * dv - T0 * ds);
}

double ah_tank_soc_mass(const ah_tank *t, const ah_tank_params *tp, const ah_gas *g)
{
    return t->m * g->r * tp->ambient_temperature / (tp->max_pressure * tp->volume);
}

double ah_tank_soc_pressure(const ah_tank *t, const ah_tank_params *tp)
{
    return t->p / tp->max_pressure;
}

double ah_tank_soc_exergy(const ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double p0)
{
    double T0 = tp->ambient_temperature;
    ah_tank full = {tp->max_pressure * tp->volume / (g->r * T0), T0, tp->max_pressure};
    return ah_tank_exergy(t, g, p0, T0) / ah_tank_exergy(&full, g, p0, T0);
}
