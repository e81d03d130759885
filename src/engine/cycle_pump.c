/* cycle_pump.c — pneumatic pump, two-stroke (paper section 3.2, eqs 12-20, Figures 3-4).
 *
 * 1 -> 2: intake at p_i, T_i (eq 12); 2 -> 2': retarded intake closing pushes air back;
 * 2' -> 3: isentropic compression to p_t (eqs 15-16); 3 -> 4: air pushed into the tank at
 * p_t (eqs 17-18); 4 -> 1: the clearance air re-expands to p_i (eqs 13, 19).  Figure 4's
 * variants: the charging valve opened early (5 -> 6: tank air fills the cylinder, then is
 * pushed back) or late (7 -> 8: blowdown into the tank); retarded closing 4 -> 4' (tank air
 * back into the cylinder, Figure 3); the exhaust opened at TDC (4 -> 9, no expansion) or after a
 * partial expansion (4'').  The cycle is periodic: where mixing makes the state at point 1
 * depend on itself, it is found by fixed-point iteration.
 */
#include <math.h>

#include "cycle_modes.h"
#include "numeric.h"
#include "cylinder.h"

double ah_pump_natural_opening_volume(const ah_engine *e, double tank_pressure)
{
    return ah_engine_compression_volume(e, e->intake_pressure, tank_pressure);
}

typedef struct {
    double V2, Vo, Vc, Veo, Vec, V3n;
    int exhaust;
} pump_valves;

/* One pass of the cycle from point 1 at (p_i, V1, T1).  Leaves the end state in *cy. */
static ah_status pass(const ah_engine *e, ah_reservoir tk, const pump_valves *v, double V1,
                      double T1, ah_cyl *cy, ah_cycle *out, char *err, size_t errsz)
{
    const ah_gas *g = &e->gas;
    const double pi = e->intake_pressure, pe = e->exhaust_pressure, VM = e->v_max,
                 Vm = e->v_min;
    ah_reservoir in = {pi, e->intake_temperature};
    ah_reservoir ex = {pe, e->backflow_temperature};

    if (!(V1 <= v->V2 * (1.0 + 1e-12)))
        return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                       "the pump's clearance air re-expands to p_i only at V = %g m^3, past the "
                       "intake closing V_2' = %g m^3: no air is pumped",
                       V1, v->V2);
    ah_cyl_start(cy, g, out, AH_MODE_PUMP, 1, "1", pi, V1, T1);
    ah_cyl_admit(cy, AH_PORT_INTAKE, in, VM, "2");
    if (v->V2 < VM) ah_cyl_expel(cy, AH_PORT_INTAKE, v->V2, "2'");

    if (fabs(v->Vo - v->V3n) <= 1e-12 * VM) {
        ah_cyl_isentrope_to_pressure(cy, tk.p, "3");
    } else if (v->Vo > v->V3n) { /* advanced opening: tank air rushes in (Figure 4, 5-6) */
        if (v->Vo < cy->V) ah_cyl_isentrope_to_volume(cy, v->Vo, "5");
        ah_cyl_fill(cy, AH_PORT_TANK, tk, tk.p, "6");
    } else { /* retarded opening: over-compression, then blowdown into the tank (7-8) */
        ah_cyl_isentrope_to_volume(cy, v->Vo, "7");
        ah_cyl_blowdown(cy, AH_PORT_TANK, tk.p, "8");
    }
    ah_cyl_expel(cy, AH_PORT_TANK, Vm, "4");
    if (v->Vc > Vm) ah_cyl_admit(cy, AH_PORT_TANK, tk, v->Vc, "4'");

    if (!v->exhaust) {
        ah_cyl_isentrope_to_pressure(cy, pi, "1");
        if (cy->V > VM * (1.0 + 1e-12))
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "the pump's clearance air does not re-expand to p_i before BDC "
                           "(it would need V = %g m^3 > V_M = %g m^3)",
                           cy->V, VM);
        return AH_OK;
    }
    if (v->Veo > cy->V) {
        /* partial expansion; the exhaust must open before the cylinder falls to p_i */
        double p_at = cy->p * pow(cy->V / v->Veo, g->gamma);
        if (p_at < pi)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "exhaust_open = %g m^3 is too late: the cylinder is already below "
                           "p_i there (the intake opens first at the eq 13 volume)",
                           v->Veo);
        ah_cyl_isentrope_to_volume(cy, v->Veo, "4''");
    }
    const char *l9 = v->Veo > Vm ? "9'" : "9";
    if (cy->p > pe)
        ah_cyl_blowdown(cy, AH_PORT_EXHAUST, pe, l9);
    else
        ah_cyl_fill(cy, AH_PORT_EXHAUST, ex, pe, l9);
    if (v->Vec > cy->V) ah_cyl_admit(cy, AH_PORT_EXHAUST, ex, v->Vec, "1e");
    if (pe > pi)
        ah_cyl_blowdown(cy, AH_PORT_INTAKE, pi, "1");
    else
        ah_cyl_fill(cy, AH_PORT_INTAKE, in, pi, "1");
    return AH_OK;
}

ah_status ah_cycle_pump(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                        ah_cycle *out, char *err, size_t errsz)
{
    const ah_gas *g = &e->gas;
    const double pi = e->intake_pressure, Vm = e->v_min, VM = e->v_max;
    const double pt = tank.p;

    ah_status rc = ah_cycle_check_tank(tank, err, errsz);
    if (rc) return rc;
    if (pt < pi)
        return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                       "the pneumatic pump needs the tank at or above the intake pressure: p_t "
                       "= %g Pa, p_i = %g Pa",
                       pt, pi);

    pump_valves v;
    v.V2 = isnan(c->intake_close) ? VM : c->intake_close;
    if ((rc = ah_cycle_event_volume(e, "intake_close", &v.V2, err, errsz))) return rc;
    v.V3n = ah_gas_isentrope_volume(g, v.V2, pi, pt);
    if (v.V3n < Vm * (1.0 - 1e-12))
        return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                       "the pump cannot reach the tank: compression from V_2' = %g m^3 ends at "
                       "%g Pa < p_t = %g Pa",
                       v.V2, pi * pow(v.V2 / Vm, g->gamma), pt);
    if (v.V3n < Vm) v.V3n = Vm;
    v.Vo = isnan(c->charging_open) ? v.V3n : c->charging_open;
    if (!ah_within(v.Vo, Vm, v.V2))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "charging_open = %g m^3 is not allowed: it must lie between V_m = %g m^3 "
                       "and the intake closing %g m^3",
                       v.Vo, Vm, v.V2);
    v.Vo = ah_clamp(v.Vo, Vm, v.V2);
    v.Vc = isnan(c->charging_close) ? Vm : c->charging_close;
    if ((rc = ah_cycle_event_volume(e, "charging_close", &v.Vc, err, errsz))) return rc;
    v.exhaust = !isnan(c->exhaust_open);
    double V1_natural = ah_gas_isentrope_volume(g, v.Vc, pt, pi); /* eq 13 */
    if (v.exhaust) {
        v.Veo = c->exhaust_open;
        if (!ah_within(v.Veo, v.Vc, VM))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "exhaust_open = %g m^3 is not allowed: it must lie between the "
                           "charging closing %g m^3 and V_M = %g m^3",
                           v.Veo, v.Vc, VM);
        v.Veo = ah_clamp(v.Veo, v.Vc, VM);
        v.Vec = isnan(c->exhaust_close) ? V1_natural : c->exhaust_close;
        if (v.Vec < v.Veo) v.Vec = v.Veo;
        if (!ah_within(v.Vec, v.Veo, v.V2))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "exhaust_close = %g m^3 is not allowed: it must lie between the "
                           "exhaust opening %g m^3 and the intake closing %g m^3",
                           v.Vec, v.Veo, v.V2);
        v.Vec = ah_clamp(v.Vec, v.Veo, v.V2);
    } else {
        v.Veo = v.Vec = NAN;
        if (!isnan(c->exhaust_close))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "exhaust_close = %g m^3 needs exhaust_open: the exhaust valve of the "
                           "pump stays shut otherwise",
                           c->exhaust_close);
    }

    /* Start from the ideal point 1 (eq 13, T_1 = T_i); exact unless a variant mixes gases. */
    double V1 = v.exhaust ? v.Vec : V1_natural, T1 = e->intake_temperature;
    ah_cyl cy;
    for (int it = 0; it < 400; it++) {
        if ((rc = pass(e, tank, &v, V1, T1, &cy, out, err, errsz))) return rc;
        double dV = fabs(cy.V - V1) / VM, dT = fabs(cy.T - T1) / T1;
        V1 = cy.V;
        T1 = cy.T;
        if (dV < 1e-14 && dT < 1e-14) break;
    }
    double mis = ah_cyl_finish(&cy);
    if (mis < 0.0 || !(mis < 1e-9))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "pump cycle did not reach a periodic state (mismatch %g) at p_t = %g Pa",
                       mis, pt);
    out->fuel = 0.0;
    return ah_cycle_check_peak(e, out, err, errsz);
}
