/* cycle_fourstroke.c — the four-stroke modes: conventional combustion (eqs 46-49),
 * pneumatic supercharging (eqs 21-42) and undercharging (eqs 43-45), and overrun cut-off.
 *
 * 1 -> 10: isentropic compression (eqs 21-23); 10 -> 11: the charging valve opens and tank air
 * fills the cylinder at constant volume (eqs 24-25) — or, undercharging, the cylinder already
 * at p_t (eq 43-44); 11 -> 12: the valve stays open while the piston rises, pushing cylinder
 * air into the tank at p_t with T_12 = T_11 (the physically consistent form of eqs 26-28,
 * docs/model.md); 12 -> 2': isentropic compression (eqs 30-32); 2' -> 3' -> 4': heat release at
 * constant volume then constant pressure (eqs 33-38); 4' -> 5': isentropic expansion (eqs
 * 39-40); 5' -> 6 -> 7: exhaust blowdown and stroke at p_e; 7 -> 8 -> 1: intake at p_i (the
 * pumping loop of eq 41; the burned gas is expelled whole, docs/model.md "gas exchange").
 */
#include <math.h>

#include "cycle_modes.h"
#include "numeric.h"
#include "cylinder.h"

/* Supercharging and undercharging, 1 -> 10 -> 11 -> 12: compression to the charging valve's
 * opening, the exchange with the tank there, and the push into the tank until it closes
 * (eqs 21-28, 43-44).  Checks the valve events against the mode's limits. */
static ah_status tank_phase(const ah_engine *e, ah_mode mode, ah_reservoir tank,
                            const ah_controls *c, double p1, ah_cyl *cy, char *err,
                            size_t errsz)
{
    const double Vm = e->v_min, VM = e->v_max;
    const double pt = tank.p;
    double V10n = ah_engine_compression_volume(e, p1, pt); /* compression reaches p_t (eq 43) */
    double Vo = c->charging_open, Vc = c->charging_close;
    if (mode == AH_MODE_UNDERCHARGE) {
        if (!(V10n > Vm))
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "undercharging is not possible: compression from p_i = %g Pa "
                           "reaches only %g Pa < p_t = %g Pa",
                           p1, ah_engine_compression_pressure(e, p1), pt);
        if (isnan(Vo)) Vo = V10n;
        if (!ah_within(Vo, Vm, V10n))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "charging_open = %g m^3 is not allowed in undercharging: the "
                           "valve opens at or after the point where compression reaches "
                           "p_t, V_10 = %g m^3 (eq 43), and before V_m = %g m^3",
                           Vo, V10n, Vm);
    } else {
        if (isnan(Vo)) Vo = NAN; /* no tank air: the conventional cycle */
        else if (!ah_within(Vo, V10n > Vm ? V10n : Vm, VM))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "charging_open = %g m^3 is not allowed in supercharging: it "
                           "must lie between V_10 = %g m^3 (compression reaches p_t) and "
                           "V_M = %g m^3",
                           Vo, V10n > Vm ? V10n : Vm, VM);
    }
    if (!isnan(Vo)) {
        Vo = ah_clamp(Vo, Vm, VM);
        if (isnan(Vc)) Vc = Vo;
        if (!ah_within(Vc, Vm, Vo))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "charging_close = %g m^3 is not allowed: it must lie between "
                           "V_m = %g m^3 and the opening %g m^3",
                           Vc, Vm, Vo);
        Vc = ah_clamp(Vc, Vm, Vo);
        ah_reservoir tk = tank;
        if (Vo < VM) ah_cyl_isentrope_to_volume(cy, Vo, "10");
        if (fabs(cy->p - pt) <= 1e-12 * pt) {
            cy->p = pt; /* undercharging: points 10 and 11 coincide (eq 44) */
        } else if (cy->p < pt) {
            ah_cyl_fill(cy, AH_PORT_TANK, tk, pt, "11");
        } else {
            ah_cyl_blowdown(cy, AH_PORT_TANK, pt, "11");
        }
        if (Vc < Vo) ah_cyl_expel(cy, AH_PORT_TANK, Vc, "12");
    } else if (!isnan(Vc)) {
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "charging_close = %g m^3 needs charging_open in supercharging", Vc);
    }
    return AH_OK;
}

static ah_status fourstroke(const ah_engine *e, ah_mode mode, ah_reservoir tank,
                            const ah_controls *c, ah_cycle *out, char *err, size_t errsz)
{
    const ah_gas *g = &e->gas;
    const double Vm = e->v_min, VM = e->v_max, pe = e->exhaust_pressure;
    const int charged = mode == AH_MODE_SUPERCHARGE || mode == AH_MODE_UNDERCHARGE;
    const int primed = charged;

    double p1 = mode == AH_MODE_CUTOFF ? e->throttle_min_pressure : c->intake_pressure;
    if (isnan(p1)) p1 = e->intake_pressure;
    if (!ah_within(p1, e->throttle_min_pressure, e->intake_pressure))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "intake_pressure = %g Pa is not allowed: the throttle spans %g Pa "
                       "(closed) to %g Pa (wide open)",
                       p1, e->throttle_min_pressure, e->intake_pressure);
    p1 = ah_clamp(p1, e->throttle_min_pressure, e->intake_pressure);

    ah_status rc;
    if (charged && (rc = ah_cycle_check_tank(tank, err, errsz))) return rc;

    ah_cyl cy;
    ah_cyl_start(&cy, g, out, mode, 2, "1", p1, VM, e->intake_temperature);

    if (charged && (rc = tank_phase(e, mode, tank, c, p1, &cy, err, errsz))) return rc;
    ah_cyl_isentrope_to_volume(&cy, Vm, primed ? "2'" : "2");

    double m_trapped = cy.m;
    double mf;
    double max_fuel = m_trapped / e->afr_rich;
    if (mode == AH_MODE_CUTOFF) {
        mf = 0.0;
    } else if (!isnan(c->fuel_mass)) {
        mf = c->fuel_mass;
        if (!ah_within(mf, 0.0, max_fuel))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "fuel_mass = %g kg is not allowed: with %g kg of air trapped it must "
                           "lie between 0 and %g kg (air-fuel ratio %g)",
                           mf, m_trapped, max_fuel, e->afr_rich);
        mf = ah_clamp(mf, 0.0, max_fuel);
    } else {
        mf = e->control == AH_CONTROL_THROTTLE ? m_trapped / e->afr_stoich : max_fuel;
    }
    double Q = e->combustion_efficiency * mf * e->lhv; /* eq 33 */
    if (Q > 0.0) {
        ah_cyl_heat_volume(&cy, e->eps_v * Q, primed ? "3'" : "3");           /* eqs 34, 36 */
        ah_cyl_heat_pressure(&cy, (1.0 - e->eps_v) * Q, primed ? "4'" : "4"); /* eqs 35, 37 */
        if (cy.V > VM)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "the constant-pressure heat release would end past BDC (V_4' = %g "
                           "m^3 > V_M = %g m^3): too much fuel for the trapped air",
                           cy.V, VM);
    }
    ah_cyl_isentrope_to_volume(&cy, VM, primed ? "5'" : "5");
    if (cy.p >= pe)
        ah_cyl_blowdown(&cy, AH_PORT_EXHAUST, pe, "6");
    else
        ah_cyl_fill(&cy, AH_PORT_EXHAUST, (ah_reservoir){pe, e->backflow_temperature}, pe, "6");
    ah_cyl_expel(&cy, AH_PORT_EXHAUST, Vm, "7");
    ah_cyl_expel(&cy, AH_PORT_EXHAUST, 0.0, "7'");
    ah_cyl_empty_to_pressure(&cy, p1, "8'");
    ah_reservoir in = {p1, e->intake_temperature};
    ah_cyl_admit(&cy, AH_PORT_INTAKE, in, Vm, "8");
    ah_cyl_admit(&cy, AH_PORT_INTAKE, in, VM, "1");
    double mis = ah_cyl_finish(&cy);
    if (mis < 0.0 || !(mis < 1e-9))
        return ah_errf(AH_ERR_NUMERIC, err, errsz, "%s cycle did not close (mismatch %g)",
                       ah_mode_name(mode), mis);
    out->fuel = mf;
    return ah_cycle_check_peak(e, out, err, errsz);
}

ah_status ah_cycle_conventional(const ah_engine *e, const ah_controls *c, ah_cycle *out,
                                char *err, size_t errsz)
{
    ah_reservoir none = {NAN, NAN};
    return fourstroke(e, AH_MODE_CONVENTIONAL, none, c, out, err, errsz);
}

ah_status ah_cycle_supercharge(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                               ah_cycle *out, char *err, size_t errsz)
{
    return fourstroke(e, AH_MODE_SUPERCHARGE, tank, c, out, err, errsz);
}

ah_status ah_cycle_undercharge(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                               ah_cycle *out, char *err, size_t errsz)
{
    return fourstroke(e, AH_MODE_UNDERCHARGE, tank, c, out, err, errsz);
}

ah_status ah_cycle_cutoff(const ah_engine *e, ah_cycle *out, char *err, size_t errsz)
{
    ah_controls c;
    ah_controls_default(&c);
    ah_reservoir none = {NAN, NAN};
    return fourstroke(e, AH_MODE_CUTOFF, none, &c, out, err, errsz);
}
