/* load.c — torque envelopes and load solving per mode (see load.h and docs/model.md). */
#include "load.h"

#include <math.h>
#include <string.h>

#include "friction.h"
#include "units.h"

static ah_status four_point(const ah_load_model *lm, ah_reservoir tk, double p1, double Vo,
                            double Vc, double mf, int peak_only, ah_operating_point *op,
                            char *err, size_t errsz);

void ah_load_model_init(ah_load_model *lm, const ah_engine *e)
{
    lm->e = e;
    lm->eps_g1 = pow(e->compression_ratio, e->gas.gamma - 1.0);
    lm->eps_g = lm->eps_g1 * e->compression_ratio;
    /* motored with the throttle closed: the closed part is reversible, what is left is the
     * pumping loop (p_e - p_min) V_M (docs/model.md, gas exchange) */
    lm->cutoff_work = (e->throttle_min_pressure - e->exhaust_pressure) * e->v_max;
    ah_reservoir none = {NAN, NAN};
    ah_operating_point a, b;
    double p1 = e->intake_pressure, p2 = 0.5 * e->intake_pressure;
    memset(&lm->conv_zero, 0, sizeof lm->conv_zero);
    memset(&lm->conv_slope, 0, sizeof lm->conv_slope);
    memset(&lm->cutoff, 0, sizeof lm->cutoff);
    if (four_point(lm, none, p1, NAN, NAN, NAN, 0, &a, NULL, 0) == AH_OK &&
        four_point(lm, none, p2, NAN, NAN, NAN, 0, &b, NULL, 0) == AH_OK) {
#define AFFINE(f)                                                                           \
    lm->conv_slope.f = (a.f - b.f) / (p1 - p2);                                            \
    lm->conv_zero.f = a.f - lm->conv_slope.f * p1
        AFFINE(work);
        AFFINE(fuel);
        AFFINE(heat);
        AFFINE(intake_mass);
        AFFINE(intake_enthalpy);
        AFFINE(exhaust_mass);
        AFFINE(exhaust_enthalpy);
        AFFINE(peak_pressure);
#undef AFFINE
    }
    ah_controls_default(&lm->cutoff.controls);
    four_point(lm, none, e->throttle_min_pressure, NAN, NAN, 0.0, 0, &lm->cutoff, NULL,
               0);
    lm->cutoff.mode = AH_MODE_CUTOFF;
}

/* The throttled conventional cycle at intake pressure p from the affine model. */
static void conv_affine(const ah_load_model *lm, double p, ah_operating_point *op)
{
    const ah_operating_point *z = &lm->conv_zero, *k = &lm->conv_slope;
#define SET(f) op->f = z->f + p * k->f
    SET(work);
    SET(fuel);
    SET(heat);
    SET(intake_mass);
    SET(intake_enthalpy);
    SET(exhaust_mass);
    SET(exhaust_enthalpy);
    SET(peak_pressure);
#undef SET
    op->tank_mass = op->tank_enthalpy = 0.0;
    op->revolutions = 2;
    op->controls.intake_pressure = p;
    op->controls.fuel_mass = op->fuel;
}

static void op_clear(ah_operating_point *op, ah_mode mode)
{
    memset(op, 0, sizeof *op);
    op->mode = mode;
    ah_controls_default(&op->controls);
}

/* Fills the torques from op->work at engine speed omega. */
static void torques(const ah_load_model *lm, double omega, ah_operating_point *op)
{
    op->friction_torque = op->revolutions > 0 ? ah_friction_torque(lm->e, omega) : 0.0;
    op->indicated_torque =
        op->revolutions > 0 ? op->work / (2.0 * AH_PI * op->revolutions) : 0.0;
    op->torque = op->indicated_torque - op->friction_torque;
}

void ah_load_from_cycle(const ah_load_model *lm, const ah_cycle *cy, double omega,
                        ah_operating_point *op)
{
    op->mode = cy->mode;
    op->revolutions = cy->revolutions;
    op->work = cy->work;
    op->fuel = cy->fuel;
    op->heat = cy->heat;
    op->tank_mass = cy->tank_mass;
    op->tank_enthalpy = cy->tank_enthalpy;
    op->intake_mass = cy->intake_mass;
    op->intake_enthalpy = cy->intake_enthalpy;
    op->exhaust_mass = cy->exhaust_mass;
    op->exhaust_enthalpy = cy->exhaust_enthalpy;
    op->peak_pressure = cy->peak_pressure;
    torques(lm, omega, op);
}

/* a <- (1 - f) a + f b for every per-cycle quantity: a fraction f of the cycles run as b. */
void ah_load_blend(ah_operating_point *a, const ah_operating_point *b, double f)
{
#define MIX(x) a->x = (1.0 - f) * a->x + f * b->x
    MIX(torque);
    MIX(indicated_torque);
    MIX(friction_torque);
    MIX(work);
    MIX(fuel);
    MIX(heat);
    MIX(tank_mass);
    MIX(tank_enthalpy);
    MIX(tank_exergy);
    MIX(intake_mass);
    MIX(intake_enthalpy);
    MIX(exhaust_mass);
    MIX(exhaust_enthalpy);
#undef MIX
    if (b->peak_pressure > a->peak_pressure) a->peak_pressure = b->peak_pressure;
}

/* ---- closed forms ------------------------------------------------------------------- */

/* The four-stroke cycle in closed form — the same process chain as cycle_fourstroke.c,
 * without recording state points or entropy: intake at p1 and T_i; if Vo is not NAN the
 * charging valve opens at Vo (tank air fills the cylinder, eqs 24-25, or the cylinder blows
 * down into the tank) and closes at Vc <= Vo (cylinder air pushed into the tank at its own
 * temperature, docs/model.md 3.4); compression (eqs 30-32 / 46-48); dual heat release of the
 * fuel mf (NAN: the load-control model's default on the trapped air; eqs 33-38); expansion
 * (eqs 39-40); the pumping loop (eq 41 with the clearance swept).  Used for conventional,
 * idle, supercharge and undercharge; tests replay every solution through the full chain.
 * LONG: one process chain in the order of the paper's equations, on the hot path of every
 * load solve; split, its dozen state values would travel through a struct between stages. */
static ah_status four_point(const ah_load_model *lm, ah_reservoir tk, double p1, double Vo,
                            double Vc, double mf, int peak_only, ah_operating_point *op,
                            char *err, size_t errsz)
{
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    const double Ti = e->intake_temperature, Vm = e->v_min, VM = e->v_max, gm1 = g->gamma - 1.0;
    double m1 = p1 * VM / (g->r * Ti);
    double m = m1, T = Ti, p = p1, V = VM, W = 0.0;
    double mtank = 0.0, htank = 0.0, peak = p1;
    if (!isnan(Vo)) {
        double ratio = VM / Vo, tr = pow(ratio, gm1);
        double T10 = Ti * tr, p10 = p1 * tr * ratio;
        W += m * g->cv * (Ti - T10); /* eq 23 */
        T = T10;
        p = p10;
        V = Vo;
        if (p10 > peak) peak = p10;
        if (fabs(p10 - tk.p) <= 1e-12 * tk.p) {
            /* undercharging: the cylinder reaches p_t as the valve opens (eq 44) */
        } else if (p10 < tk.p) {
            double dm = Vo * (tk.p - p10) / (g->gamma * g->r * tk.T); /* eq 25 */
            m += dm;
            T = tk.p * Vo / (g->r * m); /* eq 24 */
            mtank -= dm;
            htank -= dm * g->cp * tk.T;
        } else {
            double T2 = T * pow(tk.p / p, g->k);
            double m2 = tk.p * V / (g->r * T2);
            mtank += m - m2;
            htank += g->cv * V * (p - tk.p) / g->r;
            m = m2;
            T = T2;
        }
        p = tk.p;
        if (p > peak) peak = p;
        if (Vc < Vo) {
            double m2 = m * Vc / Vo; /* T_12 = T_11 */
            W += p * (Vc - Vo);
            mtank += m - m2;
            htank += (m - m2) * g->cp * T;
            m = m2;
            V = Vc;
        }
    }
    /* at V = V_m (the charging valve closing at TDC: undercharging's lower segment) there is
     * nothing to compress, and pow(1, y) is 1 exactly: skipped */
    double ratio = V / Vm, tr = ratio == 1.0 ? 1.0 : pow(ratio, gm1);
    double T2 = T * tr, p2 = p * tr * ratio;
    W += m * g->cv * (T - T2); /* eqs 32, 48 */
    if (p2 > peak) peak = p2;
    double max_fuel = m / e->afr_rich;
    if (isnan(mf)) {
        mf = e->control == AH_CONTROL_THROTTLE ? m / e->afr_stoich : max_fuel;
    } else if (mf > max_fuel * (1.0 + 1e-12) || mf < 0.0) {
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "fuel_mass = %g kg is not allowed: with %g kg of air trapped it must lie "
                       "between 0 and %g kg",
                       mf, m, max_fuel);
    }
    double Q = e->combustion_efficiency * mf * e->lhv; /* eq 33 */
    if (Q > 0.0) {
        double T3 = T2 + e->eps_v * Q / (m * g->cv); /* eq 36 */
        double p3 = m * g->r * T3 / Vm;
        double T4 = T3 + (1.0 - e->eps_v) * Q / (m * g->cp); /* eq 37 */
        double V4 = Vm * T4 / T3;
        if (V4 > VM)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "the constant-pressure heat release would end past BDC (V_4' = %g "
                           "m^3 > V_M = %g m^3)",
                           V4, VM);
        if (p3 > peak) peak = p3;
        if (peak_only) {
            op->peak_pressure = peak;
            return AH_OK;
        }
        double T5 = T4 * pow(V4 / VM, gm1);
        W += p3 * (V4 - Vm) + m * g->cv * (T4 - T5); /* eqs 38, 40 */
    } else {
        if (peak_only) {
            op->peak_pressure = peak;
            return AH_OK;
        }
        W += m * g->cv * (T2 - T2 / lm->eps_g1); /* motored: back down the same isentrope */
    }
    W += (p1 - e->exhaust_pressure) * VM; /* the pumping loop, docs/model.md 3.3 */
    op->revolutions = 2;
    op->work = W;
    op->fuel = mf;
    op->heat = Q;
    op->tank_mass = mtank;
    op->tank_enthalpy = htank;
    op->intake_mass = m1;
    op->intake_enthalpy = m1 * g->cp * Ti;
    op->exhaust_mass = m1 - mtank;
    op->exhaust_enthalpy = Q + op->intake_enthalpy - htank - W; /* first law over the cycle */
    op->peak_pressure = peak;
    op->controls.intake_pressure = p1;
    op->controls.fuel_mass = mf;
    if (!isnan(Vo)) {
        op->controls.charging_open = Vo;
        op->controls.charging_close = Vc;
    }
    return AH_OK;
}

/* The motor's indicated work per cycle on the low branch, the charging valve closing at V_m
 * with the cylinder at p_3 (eqs 1-7): the isentropic expansion of the clearance air from p_3
 * minus the exhaust stroke at p_e.  Affine in p_3: W = k_1 p_3 - p_e V_d, k_1 = V_m (1 -
 * (V_m/V_M)^(gamma-1)) / (gamma - 1).  Written once: the path, its ends and the Newton solve
 * all use it. */
static double motor_k1(const ah_load_model *lm)
{
    const ah_engine *e = lm->e;
    return e->v_min * (1.0 - 1.0 / lm->eps_g1) / (e->gas.gamma - 1.0);
}

static double motor_low_work(const ah_load_model *lm, double p3)
{
    return motor_k1(lm) * p3 - lm->e->exhaust_pressure * lm->e->displacement;
}

/* The pump's symbols at tank pressure p_t, named where the paper introduces them: V_1, where
 * the clearance air re-expanded from p_t reaches p_i (eq 13); T_3, the temperature at the end
 * of the compression from p_i to p_t (eq 15); V_3, where the compression of a full charge
 * from BDC reaches p_t; m_full, the greatest mass inducted, intake closing at BDC (eq 12). */
typedef struct {
    double V1, T3, V3, m_full;
} pump_symbols;

static pump_symbols pump_at(const ah_load_model *lm, double pt)
{
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    double pi = e->intake_pressure, Ti = e->intake_temperature;
    pump_symbols y;
    y.V1 = e->v_min * pow(pt / pi, 1.0 / g->gamma);
    y.T3 = Ti * pow(pt / pi, g->k);
    y.V3 = e->v_max * pow(pi / pt, 1.0 / g->gamma);
    y.m_full = pi * (e->v_max - y.V1) / (g->r * Ti);
    return y;
}

/* Motor along its path: x in [0,1] closes the charging valve at V_m with p_3 from p_e to
 * p_t; x in [1,2] closes it at V_3 from V_m to V_M (eqs 1-10). */
static void motor_point(const ah_load_model *lm, ah_reservoir tk, double x,
                        ah_operating_point *op)
{
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    double pe = e->exhaust_pressure, Vm = e->v_min, VM = e->v_max, Vd = e->displacement;
    double W, D;
    if (x <= 1.0) {
        double p3 = pe + x * (tk.p - pe);
        W = motor_low_work(lm, p3);
        D = Vm * (p3 - pe) / (g->gamma * g->r * tk.T);
        op->controls.charging_close_pressure = p3;
        op->controls.charging_close = Vm;
        op->peak_pressure = p3;
    } else {
        double V3 = Vm + (x - 1.0) * Vd;
        if (V3 > VM) V3 = VM;
        double p4 = tk.p * pow(V3 / VM, g->gamma);
        W = tk.p * (V3 - Vm) + (tk.p * V3 - p4 * VM) / (g->gamma - 1.0) - pe * Vd;
        D = (Vm * (tk.p - pe) / g->gamma + tk.p * (V3 - Vm)) / (g->r * tk.T);
        op->controls.charging_close = V3;
        op->peak_pressure = tk.p;
    }
    op->revolutions = 1;
    op->work = W;
    op->tank_mass = -D;
    op->tank_enthalpy = -D * g->cp * tk.T;
    op->exhaust_mass = D;
    op->exhaust_enthalpy = D * g->cp * tk.T - W;
}

/* Pump along its path: x in [0,1] retards the intake closing from V_1 (no air) to V_M (the
 * greatest mass, eqs 12-19); x in [1,2] advances the charging-valve opening from the point
 * where compression reaches p_t to BDC (Figure 4, 1-2-5-6-4-1).  Work, mass and tank
 * enthalpy do not depend on the mixed temperatures, hence the closed forms. */
static void pump_point(const ah_load_model *lm, ah_reservoir tk, double x,
                       ah_operating_point *op)
{
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    double pi = e->intake_pressure, Ti = e->intake_temperature, Vm = e->v_min, VM = e->v_max;
    const pump_symbols y = pump_at(lm, tk.p);
    const double V1 = y.V1, T3 = y.T3;
    double W, dm;
    if (x <= 1.0) {
        double V2 = V1 + x * (VM - V1);
        dm = pi * (V2 - V1) / (g->r * Ti);                            /* eq 12 */
        W = -dm * g->cp * (T3 - Ti);                                  /* eqs 14-19 summed */
        op->controls.intake_close = V2;
    } else {
        double Vo = y.V3 + (x - 1.0) * (VM - y.V3);
        double p5 = pi * pow(VM / Vo, g->gamma);
        dm = y.m_full;
        W = pi * (VM - V1) + (pi * VM - p5 * Vo) / (g->gamma - 1.0) - tk.p * (Vo - Vm) +
            (tk.p * Vm - pi * V1) / (g->gamma - 1.0);
        op->controls.intake_close = VM;
        op->controls.charging_open = Vo;
    }
    op->revolutions = 1;
    op->work = W;
    op->tank_mass = dm;
    op->intake_mass = dm;
    op->intake_enthalpy = dm * g->cp * Ti;
    op->tank_enthalpy = op->intake_enthalpy - W; /* first law over the periodic cycle */
    op->peak_pressure = tk.p;
}

/* ---- paths of the modes solved on the full cycle ------------------------------------ */

typedef struct {
    const ah_load_model *lm;
    ah_mode mode;
    ah_reservoir tk;
    double p_lo; /* undercharge: the intake pressure at which compression just reaches p_t */
    double v10_wot;
    ah_status rc;
    char *err;
    size_t errsz;
} path_ctx;

static void controls_at(const path_ctx *pc, double x, ah_controls *c)
{
    const ah_engine *e = pc->lm->e;
    ah_controls_default(c);
    switch (pc->mode) {
    case AH_MODE_SUPERCHARGE:
        if (x > 0.0) c->charging_open = x;
        break;
    case AH_MODE_UNDERCHARGE:
        if (e->control == AH_CONTROL_THROTTLE) {
            if (x <= 1.0) {
                c->intake_pressure = pc->p_lo + x * (e->intake_pressure - pc->p_lo);
                c->charging_close = e->v_min;
            } else {
                c->intake_pressure = e->intake_pressure;
                c->charging_close = e->v_min + (x - 1.0) * (pc->v10_wot - e->v_min);
            }
        } else {
            c->intake_pressure = e->intake_pressure;
            if (x <= 1.0) {
                c->charging_close = e->v_min;
                /* fuel as a fraction of the richest mixture on the air left at V_m */
                double m1 = e->intake_pressure * e->v_max / (e->gas.r * e->intake_temperature);
                double m12 = m1 * e->v_min / pc->v10_wot;
                c->fuel_mass = x * m12 / e->afr_rich;
            } else {
                c->charging_close = e->v_min + (x - 1.0) * (pc->v10_wot - e->v_min);
            }
        }
        break;
    default:
        break;
    }
}

/* The cycle at x on the path; with peak_only, only op->peak_pressure is set (the same
 * number the whole cycle gives: the search for the peak-pressure limit needs no more). */
static ah_status full_point(path_ctx *pc, double x, int peak_only, ah_operating_point *op)
{
    const ah_engine *e = pc->lm->e;
    ah_controls c;
    controls_at(pc, x, &c);
    double p1 = isnan(c.intake_pressure) ? e->intake_pressure : c.intake_pressure;
    double Vo = c.charging_open, Vc = c.charging_close;
    if (pc->mode == AH_MODE_UNDERCHARGE && isnan(Vo))
        Vo = e->v_max * pow(p1 / pc->tk.p, 1.0 / e->gas.gamma); /* eq 43 */
    if (isnan(Vc)) Vc = Vo;
    ah_status rc =
        four_point(pc->lm, pc->tk, p1, Vo, Vc, c.fuel_mass, peak_only, op, pc->err, pc->errsz);
    if (peak_only) return rc;
    op->controls = c;
    return rc;
}

/* ---- the generic path ------------------------------------------------------------------ */

typedef struct {
    const ah_load_model *lm;
    ah_mode mode;
    ah_reservoir tk;
    double omega;
    path_ctx pc;
    ah_load_memo *memo; /* the full-cycle pneumatic modes' ends, or NULL (load.h) */
} solver;

static ah_status point(solver *s, double x, ah_operating_point *op, char *err, size_t errsz)
{
    const ah_engine *e = s->lm->e;
    op_clear(op, s->mode);
    ah_status rc = AH_OK;
    switch (s->mode) {
    case AH_MODE_MOTOR: motor_point(s->lm, s->tk, x, op); break;
    case AH_MODE_PUMP: pump_point(s->lm, s->tk, x, op); break;
    case AH_MODE_CONVENTIONAL:
    case AH_MODE_IDLE:
        if (e->control == AH_CONTROL_THROTTLE)
            conv_affine(s->lm, x, op);
        else
            rc = four_point(s->lm, s->tk, e->intake_pressure, NAN, NAN, x, 0, op, err, errsz);
        break;
    case AH_MODE_SUPERCHARGE:
    case AH_MODE_UNDERCHARGE:
        s->pc.err = err;
        s->pc.errsz = errsz;
        rc = full_point(&s->pc, x, 0, op);
        break;
    default: break;
    }
    op->mode = s->mode;
    if (!rc) torques(s->lm, s->omega, op);
    return rc;
}

/* The path's ends for a mode; AH_ERR_UNREACHABLE when the mode cannot run. */
static ah_status path_range(solver *s, double *x0, double *x1, char *err, size_t errsz)
{
    const ah_engine *e = s->lm->e;
    const ah_gas *g = &e->gas;
    double pt = s->tk.p;
    int tank_mode = ah_mode_get(s->mode)->pneumatic;
    if (tank_mode && (!(pt > 0.0) || !isfinite(pt) || !(s->tk.T > 0.0) || !isfinite(s->tk.T)))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank state p_t = %g Pa, T_t = %g K is not allowed", pt, s->tk.T);
    switch (s->mode) {
    case AH_MODE_MOTOR:
        if (!(pt > e->exhaust_pressure))
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "the motor needs the tank above the exhaust pressure (p_t = %g Pa, "
                           "p_e = %g Pa)",
                           pt, e->exhaust_pressure);
        *x0 = 0.0;
        *x1 = 2.0;
        return AH_OK;
    case AH_MODE_PUMP:
        if (pt < e->intake_pressure)
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "the pump needs the tank at or above the intake pressure (p_t = %g "
                           "Pa, p_i = %g Pa)",
                           pt, e->intake_pressure);
        if (!(pt < e->intake_pressure * s->lm->eps_g * (1.0 - 1e-12)))
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "the pump cannot reach the tank: p_t = %g Pa is at or above the "
                           "compression end pressure %g Pa",
                           pt, e->intake_pressure * s->lm->eps_g);
        *x0 = 0.0;
        *x1 = 2.0;
        return AH_OK;
    case AH_MODE_CONVENTIONAL:
    case AH_MODE_IDLE:
        if (e->control == AH_CONTROL_THROTTLE) {
            *x0 = e->throttle_min_pressure;
            *x1 = e->intake_pressure;
        } else {
            *x0 = 0.0;
            *x1 = e->intake_pressure * e->v_max / (g->r * e->intake_temperature) / e->afr_rich;
        }
        return AH_OK;
    case AH_MODE_SUPERCHARGE: {
        double p1 = e->intake_pressure;
        if (!(pt > p1))
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "supercharging needs the tank above the intake pressure (p_t = %g "
                           "Pa, p_i = %g Pa)",
                           pt, p1);
        double v10 = ah_engine_compression_volume(e, p1, pt); /* eq 43 */
        if (v10 < e->v_min) v10 = e->v_min;
        *x0 = v10;
        *x1 = e->v_max;
        return AH_OK;
    }
    case AH_MODE_UNDERCHARGE: {
        double plo = pt / s->lm->eps_g;
        if (!(plo < e->intake_pressure))
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "undercharging is not possible: compression from the intake reaches "
                           "only %g Pa, not p_t = %g Pa",
                           e->intake_pressure * s->lm->eps_g, pt);
        if (plo < e->throttle_min_pressure) plo = e->throttle_min_pressure;
        s->pc.p_lo = plo * (1.0 + 1e-12);
        s->pc.v10_wot = ah_engine_compression_volume(e, e->intake_pressure, pt); /* eq 43 */
        *x0 = 0.0;
        *x1 = 2.0;
        return AH_OK;
    }
    default:
        return ah_errf(AH_ERR_RANGE, err, errsz, "mode '%s' has no load path",
                       ah_mode_name(s->mode));
    }
}

static void solver_init(solver *s, const ah_load_model *lm, ah_mode mode, double omega,
                        ah_reservoir tank)
{
    s->lm = lm;
    s->mode = mode;
    s->tk = tank;
    s->omega = omega;
    memset(&s->pc, 0, sizeof s->pc);
    s->pc.lm = lm;
    s->pc.mode = mode;
    s->pc.tk = tank;
    s->memo = NULL;
}

/* The memo's cycle at x, with its torques at this solve's speed: the same numbers point()
 * gives (the cycle does not depend on the speed, the torques are recomputed). */
static void memo_point(const solver *s, const ah_operating_point *m, ah_operating_point *op)
{
    *op = *m;
    torques(s->lm, s->omega, op);
}

/* The peak pressure of the supercharged cycle opening at x: the cycle as point() runs it up
 * to its peak (eqs 21-36), not the expansion, the ledgers and the torques. */
static ah_status super_peak(solver *s, double x, double *peak, char *err, size_t errsz)
{
    ah_operating_point op;
    s->pc.err = err;
    s->pc.errsz = errsz;
    ah_status rc = full_point(&s->pc, x, 1, &op);
    *peak = op.peak_pressure;
    return rc;
}

/* Supercharging stops where the peak pressure reaches its limit: bisect on the opening.  *a
 * is set to the whole point at x0, which the caller needs as the path's end. */
static ah_status super_limit(solver *s, double x0, double *x1, ah_operating_point *a,
                             char *err, size_t errsz)
{
    ah_status rc;
    double limit = s->lm->e->peak_pressure_limit, pk;
    if ((rc = super_peak(s, *x1, &pk, err, errsz))) return rc;
    if ((rc = point(s, x0, a, err, errsz))) return rc;
    if (pk <= limit) return AH_OK;
    double fb = pk - limit;
    if (a->peak_pressure > limit)
        return ah_errf(AH_ERR_PEAK, err, errsz,
                       "supercharging is not possible: even without tank air the peak "
                       "pressure %.4g MPa exceeds engine.peak_pressure_limit = %.4g MPa",
                       a->peak_pressure * 1e-6, limit * 1e-6);
    /* regula falsi (Illinois) on the peak pressure, monotone in the opening */
    double lo = x0, fa = a->peak_pressure - limit, b = *x1;
    int side = 0;
    for (int i = 0; i < 100 && b - lo > 1e-12 * s->lm->e->v_max; i++) {
        double m = (lo * fb - b * fa) / (fb - fa);
        if (!(m > lo && m < b)) m = 0.5 * (lo + b);
        if ((rc = super_peak(s, m, &pk, err, errsz))) return rc;
        double fm = pk - limit;
        if (fm <= 0.0 && fm > -1e-9 * limit) { /* feasible and close enough: the end */
            lo = m;
            break;
        }
        if (fm <= 0.0) {
            lo = m;
            fa = fm;
            if (side == -1) fb *= 0.5;
            side = -1;
        } else {
            b = m;
            fb = fm;
            if (side == 1) fa *= 0.5;
            side = 1;
        }
    }
    *x1 = lo;
    return AH_OK;
}

ah_status ah_load_envelope(const ah_load_model *lm, ah_mode mode, double omega,
                           ah_reservoir tank, ah_envelope *env, char *err, size_t errsz)
{
    ah_operating_point a, b;
    ah_status rc;
    memset(env, 0, sizeof *env);
    if (mode == AH_MODE_OFF) return AH_OK;
    if (mode == AH_MODE_CUTOFF) {
        double t = lm->cutoff_work / (4.0 * AH_PI) - ah_friction_torque(lm->e, omega);
        env->torque_min = env->torque_max = t;
        return AH_OK;
    }
    solver s;
    solver_init(&s, lm, mode, omega, tank);
    double x0 = 0.0, x1 = 0.0; /* set by path_range when it succeeds */
    if ((rc = path_range(&s, &x0, &x1, err, errsz))) return rc;
    env->x_min = x0;
    env->x_max = x1;
    if (mode == AH_MODE_IDLE) return AH_OK; /* the clutch is open: zero, as solve gives */
    if (mode == AH_MODE_SUPERCHARGE) {
        if ((rc = super_limit(&s, x0, &x1, &a, err, errsz))) return rc;
    } else if ((rc = point(&s, x0, &a, err, errsz))) {
        return rc;
    }
    if ((rc = point(&s, x1, &b, err, errsz))) return rc;
    env->x_max = x1;
    env->torque_min = a.torque < b.torque ? a.torque : b.torque;
    env->torque_max = a.torque < b.torque ? b.torque : a.torque;
    return AH_OK;
}

/* Brent's method for x in [a, b] with W(x) = target, fa and fb bracketing (residuals W(a) -
 * target, W(b) - target).  The point found goes to *best. */
static ah_status brent(solver *s, double target, double a, double fa, double b, double fb,
                       double tol, ah_operating_point *best, char *err, size_t errsz)
{
    ah_operating_point op;
    ah_status rc;
    double c = a, fc = fa, d = b - a, e = d;
    for (int it = 0; it < 100; it++) {
        if ((fb > 0.0) == (fc > 0.0)) {
            c = a;
            fc = fa;
            e = d = b - a;
        }
        if (fabs(fc) < fabs(fb)) {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        double xtol = 2.0 * 1e-15 * fabs(b) + 1e-15;
        double m = 0.5 * (c - b);
        if (fabs(fb) <= tol || fabs(m) <= xtol) break;
        if (fabs(e) >= xtol && fabs(fa) > fabs(fb)) {
            double p, q, r, t = fb / fa;
            if (a == c) {
                p = 2.0 * m * t;
                q = 1.0 - t;
            } else {
                q = fa / fc;
                r = fb / fc;
                p = t * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0));
                q = (q - 1.0) * (r - 1.0) * (t - 1.0);
            }
            if (p > 0.0) q = -q;
            else p = -p;
            if (2.0 * p < fmin(3.0 * m * q - fabs(xtol * q), fabs(e * q))) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += fabs(d) > xtol ? d : (m > 0.0 ? xtol : -xtol);
        if ((rc = point(s, b, &op, err, errsz))) return rc;
        fb = op.work - target;
    }
    if ((rc = point(s, b, best, err, errsz))) return rc;
    if (!(fabs(best->work - target) <= 1e3 * tol))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "%s load solve did not converge: work %g J for %g J asked",
                       ah_mode_name(s->mode), best->work, target);
    return AH_OK;
}

/* The motor and the pump have closed-form work along their paths (eqs 7-10, 14-19): the low
 * segments are linear, the high ones smooth with an analytic derivative, so Newton's method
 * (safeguarded by the bracket) needs 3-5 steps.  Returns 0 and the path position in *xout. */
static int newton_pneumatic(const solver *s, double target, double tol, double *xout)
{
    const ah_engine *e = s->lm->e;
    const ah_gas *g = &e->gas;
    const double pe = e->exhaust_pressure, pi = e->intake_pressure, Vm = e->v_min,
                 VM = e->v_max, Vd = e->displacement, pt = s->tk.p, gm1 = g->gamma - 1.0;
    if (s->mode == AH_MODE_MOTOR) {
        double w1 = motor_low_work(s->lm, pt); /* closing at V_m with p_3 = p_t */
        if (target <= w1) {
            double p3 = (target + pe * Vd) / motor_k1(s->lm); /* motor_low_work inverted */
            *xout = (p3 - pe) / (pt - pe);
            return *xout >= 0.0 && *xout <= 1.0 ? 0 : -1;
        }
        double lo = Vm, hi = VM, V = Vm + (VM - Vm) * (target - w1) / ((pt - pe) * Vd - w1);
        for (int it = 0; it < 50; it++) {
            double r = pow(V / VM, gm1);
            double W = pt * V * g->gamma / gm1 - pt * Vm - pt * V * r / gm1 - pe * Vd;
            double f = W - target;
            if (fabs(f) <= tol) {
                *xout = 1.0 + (V - Vm) / Vd;
                return 0;
            }
            if (f > 0) hi = V;
            else lo = V;
            double d = pt * g->gamma / gm1 * (1.0 - r);
            double Vn = d > 0.0 ? V - f / d : 0.5 * (lo + hi);
            V = (Vn > lo && Vn < hi) ? Vn : 0.5 * (lo + hi);
        }
        return -1;
    }
    /* pump: braking work is negative; its magnitude grows along the path */
    const pump_symbols y = pump_at(s->lm, pt);
    const double V1 = y.V1, V3n = y.V3;
    double w1 = -y.m_full * g->cp * (y.T3 - e->intake_temperature); /* pump_point, x = 1 */
    if (target >= w1) {
        *xout = w1 < 0.0 ? target / w1 : 0.0;
        return *xout >= 0.0 && *xout <= 1.0 ? 0 : -1;
    }
    double wfix = pi * (VM - V1) + pi * VM / gm1 + (pt * Vm - pi * V1) / gm1 + pt * Vm;
    double lo = V3n, hi = VM, V = 0.5 * (V3n + VM);
    for (int it = 0; it < 50; it++) {
        double p5 = pi * pow(VM / V, g->gamma);
        double W = wfix - p5 * V / gm1 - pt * V; /* the closed form of pump_point, x > 1 */
        double f = W - target;
        if (fabs(f) <= tol) {
            *xout = 1.0 + (V - V3n) / (VM - V3n);
            return 0;
        }
        if (f < 0) hi = V;
        else lo = V;
        double d = p5 - pt; /* dW/dV_o */
        double Vn = d != 0.0 ? V - f / d : 0.5 * (lo + hi);
        V = (Vn > lo && Vn < hi) ? Vn : 0.5 * (lo + hi);
    }
    return -1;
}

/* The motor and the pump: the path's ends in closed form (no powers), a request at or past
 * them clamped, Newton inside (eqs 7-10, 14-19).  *done = 1 when op holds the answer; 0 when
 * Newton did not converge and the general path (solve_path) must take over. */
static ah_status solve_pneumatic(solver *s, double x0, double x1, double torque,
                                 ah_operating_point *op, int *done, char *err, size_t errsz)
{
    const ah_load_model *lm = s->lm;
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    double pt = s->tk.p;
    double tf = ah_friction_torque(e, s->omega), rev = 2.0 * AH_PI;
    double w0, w2;
    ah_status rc;
    *done = 0;
    if (s->mode == AH_MODE_MOTOR) {
        w0 = motor_low_work(lm, e->exhaust_pressure);
        w2 = (pt - e->exhaust_pressure) * e->displacement;
    } else {
        double pi = e->intake_pressure, VM = e->v_max, Vm = e->v_min, gm1 = g->gamma - 1.0;
        double V1 = pump_at(lm, pt).V1;
        w0 = 0.0;
        /* opening at BDC: the whole stroke at p_t after a fill at V_M (pump_point, x = 2) */
        w2 = pi * (VM - V1) + (pt * Vm - pi * V1) / gm1 - pt * (VM - Vm);
    }
    double tmin = (w0 < w2 ? w0 : w2) / rev - tf, tmax = (w0 < w2 ? w2 : w0) / rev - tf;
    double ttol = 1e-12 * (fabs(tmin) + fabs(tmax)) + 1e-12;
    double xe = -1.0;
    ah_load_fit fit = AH_FIT_EXACT;
    if (torque >= tmax) {
        xe = s->mode == AH_MODE_MOTOR ? x1 : x0;
        if (torque > tmax + ttol) fit = AH_FIT_CLAMPED_MAX;
    } else if (torque <= tmin) {
        xe = s->mode == AH_MODE_MOTOR ? x0 : x1;
        if (torque < tmin - ttol) fit = AH_FIT_CLAMPED_MIN;
    }
    double target = (torque + tf) * rev, tol = 1e-10 * fabs(w2 - w0) + 1e-12;
    if (xe >= 0.0 || newton_pneumatic(s, target, tol, &xe) == 0) {
        if ((rc = point(s, xe, op, err, errsz))) return rc;
        if (fit != AH_FIT_EXACT || fabs(op->work - target) <= 1e3 * tol) {
            op->fit = fit;
            *done = 1;
        }
    }
    return AH_OK;
}

/* The path's end points a (at x0) and b (at *x1, which supercharging's peak-pressure limit may
 * lower), from the memo when it holds this tank state, else evaluated and memoised. */
static ah_status path_ends(solver *s, double x0, double *x1, ah_operating_point *a,
                           ah_operating_point *b, char *err, size_t errsz)
{
    ah_status rc;
    ah_load_memo *memo = s->memo;
    if (memo && memo->valid) { /* the ends at this tank state are known (load_solve) */
        *x1 = memo->x1;
        memo_point(s, &memo->a, a);
        memo_point(s, &memo->b, b);
        return AH_OK;
    }
    if (s->mode == AH_MODE_SUPERCHARGE) {
        if ((rc = super_limit(s, x0, x1, a, err, errsz))) return rc;
    } else if ((rc = point(s, x0, a, err, errsz))) {
        return rc;
    }
    if ((rc = point(s, *x1, b, err, errsz))) return rc;
    if (memo) {
        memo->valid = 1;
        memo->has_joint = 0;
        memo->mode = s->mode;
        memo->p = s->tk.p;
        memo->T = s->tk.T;
        memo->x0 = x0;
        memo->x1 = *x1;
        memo->p_lo = s->pc.p_lo;
        memo->v10_wot = s->pc.v10_wot;
        memo->a = *a;
        memo->b = *b;
    }
    return AH_OK;
}

/* Any mode with a load path: the ends evaluated, a request past them clamped, the throttle
 * solved directly (affine), the others by the segment holding the target, one secant step
 * and Brent's method. */
static ah_status solve_path(solver *s, double x0, double x1, double torque,
                            ah_operating_point *op, char *err, size_t errsz)
{
    const ah_load_model *lm = s->lm;
    ah_mode mode = s->mode;
    ah_status rc;
    ah_load_memo *memo = s->memo;
    ah_operating_point a, b;
    if ((rc = path_ends(s, x0, &x1, &a, &b, err, errsz))) return rc;
    int up = b.torque >= a.torque; /* the pump's path runs towards more braking */
    const ah_operating_point *lo = up ? &a : &b, *hi = up ? &b : &a;
    /* a request at an end, to rounding, is delivered exactly */
    double ttol = 1e-12 * (fabs(hi->torque) + fabs(lo->torque)) + 1e-12;
    if (torque >= hi->torque) {
        *op = *hi;
        op->fit = torque > hi->torque + ttol ? AH_FIT_CLAMPED_MAX : AH_FIT_EXACT;
        return AH_OK;
    }
    if (torque <= lo->torque) {
        *op = *lo;
        op->fit = torque < lo->torque - ttol ? AH_FIT_CLAMPED_MIN : AH_FIT_EXACT;
        return AH_OK;
    }
    /* indicated work per cycle that gives the requested brake torque */
    double target = (torque + a.friction_torque) * 2.0 * AH_PI * a.revolutions;
    double tol = 1e-10 * fabs(b.work - a.work) + 1e-12;
    if ((mode == AH_MODE_CONVENTIONAL || mode == AH_MODE_IDLE) &&
        lm->e->control == AH_CONTROL_THROTTLE) {
        /* affine in the intake pressure: solved directly */
        double p = (target - lm->conv_zero.work) / lm->conv_slope.work;
        if (p < x0) p = x0;
        if (p > x1) p = x1;
        if ((rc = point(s, p, op, err, errsz))) return rc;
        op->fit = AH_FIT_EXACT;
        if (mode == AH_MODE_IDLE) op->torque = 0.0;
        return AH_OK;
    }
    double xa = x0, wa = a.work, xb = x1, wb = b.work;
    if (mode == AH_MODE_MOTOR || mode == AH_MODE_PUMP || mode == AH_MODE_UNDERCHARGE) {
        /* two segments joined at x = 1: pick the one that holds the target */
        ah_operating_point j;
        if (memo && memo->has_joint) {
            memo_point(s, &memo->joint, &j);
        } else {
            if ((rc = point(s, 1.0, &j, err, errsz))) return rc;
            if (memo) {
                memo->joint = j;
                memo->has_joint = 1;
            }
        }
        if ((target - wa) * (target - j.work) <= 0.0) {
            xb = 1.0;
            wb = j.work;
        } else {
            xa = 1.0;
            wa = j.work;
        }
    }
    /* one secant step: exact where the work is linear in the control (throttle, the motor's
     * low branch, the pump's intake closing), a good bracket elsewhere */
    double xs = wb != wa ? xa + (target - wa) * (xb - xa) / (wb - wa) : 0.5 * (xa + xb);
    if ((rc = point(s, xs, op, err, errsz))) return rc;
    if (fabs(op->work - target) > tol) {
        if ((op->work - target) * (wa - target) <= 0.0) {
            xb = xs;
            wb = op->work;
        } else {
            xa = xs;
            wa = op->work;
        }
        if ((rc = brent(s, target, xa, wa - target, xb, wb - target, tol, op, err, errsz)))
            return rc;
    }
    op->fit = AH_FIT_EXACT;
    if (mode == AH_MODE_IDLE) op->torque = 0.0; /* by definition, not to the solver's tolerance */
    return AH_OK;
}

/* How a request for `torque` compares with an envelope [lo, hi]: delivered exactly (to
 * rounding), above or below it. */
static ah_load_fit fit_of(double torque, double lo, double hi)
{
    double ttol = 1e-12 * (fabs(hi) + fabs(lo)) + 1e-12;
    if (torque > hi + ttol) return AH_FIT_CLAMPED_MAX;
    if (torque < lo - ttol) return AH_FIT_CLAMPED_MIN;
    return AH_FIT_EXACT;
}

/* Idle: the clutch is open, so the engine must deliver zero brake torque.  When even the
 * throttle's floor (engine.throttle_min_pressure) gives more than idling needs, the fuel is
 * cut in the fraction of the cycles that brings the mean torque to zero, as conventional mode
 * does in overrun (docs/model.md, "idle at the throttle floor"); otherwise the surplus would
 * be work that goes nowhere.  The fit compares the request with zero, idle's only torque. */
static ah_status solve_idle(const ah_load_model *lm, double omega, ah_reservoir tank,
                            double torque, ah_operating_point *op, char *err, size_t errsz)
{
    solver s;
    solver_init(&s, lm, AH_MODE_IDLE, omega, tank);
    double x0 = 0.0, x1 = 0.0; /* set by path_range; -O3 cannot see it on every path */
    ah_status rc;
    if ((rc = path_range(&s, &x0, &x1, err, errsz))) return rc;
    if ((rc = solve_path(&s, x0, x1, 0.0, op, err, errsz))) return rc;
    if (op->fit == AH_FIT_CLAMPED_MIN) {
        ah_operating_point cut = lm->cutoff;
        torques(lm, omega, &cut);
        if (!(cut.torque < 0.0)) return AH_OK; /* nothing can absorb the surplus: say so */
        ah_load_blend(op, &cut, op->torque / (op->torque - cut.torque));
        op->mode = AH_MODE_IDLE;
        op->torque = 0.0; /* by definition, not to the blend's rounding */
    }
    op->fit = isfinite(torque) ? fit_of(torque, 0.0, 0.0) : AH_FIT_EXACT;
    return AH_OK;
}

static ah_status load_solve(const ah_load_model *lm, ah_load_memo *memo, ah_mode mode,
                            double omega, ah_reservoir tank, double torque,
                            ah_operating_point *op, char *err, size_t errsz)
{
    ah_status rc;
    if (mode == AH_MODE_OFF) {
        /* the engine stands still: zero is its only torque, and the fit says how the request
         * compares with it, as for idle (issue 13: "fit tells the truth for every mode") */
        op_clear(op, mode);
        op->fit = isfinite(torque) ? fit_of(torque, 0.0, 0.0) : AH_FIT_EXACT;
        return AH_OK;
    }
    if (!isfinite(torque) && mode != AH_MODE_IDLE)
        return ah_errf(AH_ERR_RANGE, err, errsz, "requested torque %g N m is not finite",
                       torque);
    if (mode == AH_MODE_CUTOFF) {
        *op = lm->cutoff; /* closed throttle, no fuel: speed-independent but for friction */
        torques(lm, omega, op);
        op->fit = fit_of(torque, op->torque, op->torque);
        return AH_OK;
    }
    if (mode == AH_MODE_IDLE) return solve_idle(lm, omega, tank, torque, op, err, errsz);

    solver s;
    solver_init(&s, lm, mode, omega, tank);
    double x0 = 0.0, x1 = 0.0; /* set by path_range, as above */
    if (memo && (mode == AH_MODE_SUPERCHARGE || mode == AH_MODE_UNDERCHARGE)) {
        if (memo->valid && memo->mode == mode && memo->p == tank.p && memo->T == tank.T) {
            /* path_range's results at this tank state (it succeeded there) */
            x0 = memo->x0;
            x1 = memo->x1;
            s.pc.p_lo = memo->p_lo;
            s.pc.v10_wot = memo->v10_wot;
            s.memo = memo;
            return solve_path(&s, x0, x1, torque, op, err, errsz);
        }
        memo->valid = 0;
        s.memo = memo;
    }
    if ((rc = path_range(&s, &x0, &x1, err, errsz))) return rc;
    if (mode == AH_MODE_MOTOR || mode == AH_MODE_PUMP) {
        int done;
        if ((rc = solve_pneumatic(&s, x0, x1, torque, op, &done, err, errsz))) return rc;
        if (done) return AH_OK;
    }
    return solve_path(&s, x0, x1, torque, op, err, errsz);
}

/* The exergy the cycle's air brings the tank at state (p_t, T_t), dead state (p_i, T_i).  With
 * the tank's volume fixed, T dS = dU - g dm (g = h - T s, the tank's specific Gibbs energy),
 * and X = U - m u_0 + p_0 (V - m v_0) - T_0 (S - m s_0), so
 * dX = dU (1 - T_0/T) + dm (T_0 g/T - g_0) = dH (1 - T_0/T) - dm T_0 s(T, p),
 * s = c_p ln(T/T_0) - r ln(p/p_0): at T = T_0 the isothermal flow exergy dm r T_0 ln(p/p_0). */
static void tank_exergy(const ah_load_model *lm, ah_reservoir tk, ah_operating_point *op)
{
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    op->tank_exergy = 0.0;
    if (op->tank_mass == 0.0 && op->tank_enthalpy == 0.0) return;
    if (!(tk.p > 0.0) || !(tk.T > 0.0) || !isfinite(tk.p) || !isfinite(tk.T)) return;
    double T0 = e->intake_temperature, p0 = e->intake_pressure;
    double s = g->cp * log(tk.T / T0) - g->r * log(tk.p / p0);
    op->tank_exergy = op->tank_enthalpy * (1.0 - T0 / tk.T) - op->tank_mass * T0 * s;
}

ah_status ah_load_solve_memo(const ah_load_model *lm, ah_load_memo *memo, ah_mode mode,
                             double omega, ah_reservoir tank, double torque,
                             ah_operating_point *op, char *err, size_t errsz)
{
    ah_status rc = load_solve(lm, memo, mode, omega, tank, torque, op, err, errsz);
    if (rc == AH_OK) tank_exergy(lm, tank, op);
    return rc;
}

ah_status ah_load_solve(const ah_load_model *lm, ah_mode mode, double omega, ah_reservoir tank,
                        double torque, ah_operating_point *op, char *err, size_t errsz)
{
    return ah_load_solve_memo(lm, NULL, mode, omega, tank, torque, op, err, errsz);
}

ah_status ah_load_apply(const ah_load_model *lm, ah_mode mode, double omega, ah_reservoir tank,
                        const ah_controls *c, ah_operating_point *op, char *err, size_t errsz)
{
    op_clear(op, mode);
    if (mode == AH_MODE_OFF) return AH_OK;
    ah_cycle cy;
    ah_status rc = ah_cycle_eval(lm->e, mode, tank, c, &cy, err, errsz);
    if (rc) return rc;
    ah_load_from_cycle(lm, &cy, omega, op);
    op->controls = *c;
    op->fit = AH_FIT_EXACT;
    tank_exergy(lm, tank, op);
    return AH_OK;
}
