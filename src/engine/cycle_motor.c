/* cycle_motor.c — pneumatic motor, two-stroke (paper section 3.1, eqs 1-11, Figure 2).
 *
 * 1 -> 2: the charging valve opens at TDC and the tank fills the clearance at constant volume
 * (eqs 1-3); 2 -> 3: admission at tank pressure until the valve closes at V_3 (eqs 4-7);
 * 3 -> 4: isentropic expansion to BDC (eqs 8-9); 4 -> 5: the exhaust opens (blowdown, or
 * back-flow from the exhaust when over-expanded); 5 -> 1: exhaust stroke at p_e (eq 10).
 * At low load the valve closes before the cylinder reaches p_t: points 2 and 3 coincide at
 * V_m with p_3 < p_t (section 2.1).  The residual gas at point 1 is the periodic one: its
 * state follows in closed form from the rest of the cycle (docs/model.md, "motor residual").
 */
#include <math.h>

#include "cycle_modes.h"
#include "numeric.h"
#include "cylinder.h"

double ah_motor_full_expansion_volume(const ah_engine *e, double tank_pressure)
{
    double V3 = ah_engine_compression_volume(e, e->exhaust_pressure, tank_pressure);
    if (V3 < e->v_min) return e->v_min;
    if (V3 > e->v_max) return e->v_max;
    return V3;
}

ah_status ah_cycle_motor(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                         ah_cycle *out, char *err, size_t errsz)
{
    const ah_gas *g = &e->gas;
    const double pe = e->exhaust_pressure, Vm = e->v_min, VM = e->v_max;
    const double pt = tank.p, Tt = tank.T;

    ah_status rc = ah_cycle_check_tank(tank, err, errsz);
    if (rc) return rc;
    if (!(pt > pe))
        return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                       "the pneumatic motor needs the tank above the exhaust pressure: p_t = %g "
                       "Pa, p_e = %g Pa",
                       pt, pe);

    double V3 = c->charging_close, p3 = c->charging_close_pressure;
    if (isnan(V3) && isnan(p3)) {
        /* full expansion, p_4 = p_e; above p_e (V_M/V_m)^gamma it needs p_3 < p_t */
        V3 = ah_motor_full_expansion_volume(e, pt);
        double p3_max = ah_engine_compression_pressure(e, pe);
        if (p3_max < pt) p3 = p3_max;
    }
    if (!isnan(p3)) {
        if (!isnan(V3) && V3 > Vm * (1.0 + 1e-12))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "charging_close = %g m^3 and charging_close_pressure = %g Pa exclude "
                           "each other: closing below tank pressure means closing at V_m = %g "
                           "m^3",
                           V3, p3, Vm);
        if (!ah_within(p3, pe, pt))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "charging_close_pressure = %g Pa is not allowed: it must lie between "
                           "p_e = %g Pa and p_t = %g Pa",
                           p3, pe, pt);
        p3 = ah_clamp(p3, pe, pt);
        V3 = Vm;
    } else {
        if ((rc = ah_cycle_event_volume(e, "charging_close", &V3, err, errsz))) return rc;
        p3 = pt;
    }

    /* Tank air admitted (eqs 3 and 5): independent of the residual's temperature. */
    double D = (Vm * (p3 - pe) / g->gamma + (V3 > Vm ? pt * (V3 - Vm) : 0.0)) / (g->r * Tt);
    double p4 = p3 * pow(V3 / VM, g->gamma);
    double m1;
    if (p4 >= pe) {
        /* blowdown: the gas left in the cylinder expands isentropically from p_3 to p_e */
        double pix = pow(pe / p3, g->k);
        m1 = pe * Vm * D / (pix * p3 * V3 - pe * Vm);
    } else {
        /* over-expanded: exhaust gas at backflow_temperature refills the cylinder to p_e */
        double B = VM * (pe - p4) / (g->gamma * g->r * e->backflow_temperature);
        m1 = (D + B) / (e->compression_ratio - 1.0);
    }
    double T1 = pe * Vm / (g->r * m1);

    ah_cyl cy;
    ah_reservoir tk = {pt, Tt};
    ah_cyl_start(&cy, g, out, AH_MODE_MOTOR, 1, "1", pe, Vm, T1);
    if (V3 > Vm) {
        ah_cyl_fill(&cy, AH_PORT_TANK, tk, pt, "2");
        ah_cyl_admit(&cy, AH_PORT_TANK, tk, V3, "3");
    } else {
        ah_cyl_fill(&cy, AH_PORT_TANK, tk, p3, "2=3");
    }
    ah_cyl_isentrope_to_volume(&cy, VM, "4");
    if (cy.p >= pe)
        ah_cyl_blowdown(&cy, AH_PORT_EXHAUST, pe, "5");
    else
        ah_cyl_fill(&cy, AH_PORT_EXHAUST, (ah_reservoir){pe, e->backflow_temperature}, pe, "5");
    ah_cyl_expel(&cy, AH_PORT_EXHAUST, Vm, "1");
    double mis = ah_cyl_finish(&cy);
    if (mis < 0.0 || !(mis < 1e-9))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "motor cycle did not close (mismatch %g) at p_t = %g Pa, V_3 = %g m^3",
                       mis, pt, V3);
    out->fuel = 0.0;
    return ah_cycle_check_peak(e, out, err, errsz);
}
