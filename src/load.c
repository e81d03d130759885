/* load.c — torque envelopes and load solving per mode (see load.h and docs/model.md). */
#include "load.h"

#include <math.h>
#include <string.h>

#include "friction.h"
#include "units.h"

void ah_load_model_init(ah_load_model *lm, const ah_engine *e)
{
    lm->e = e;
    lm->eps_g1 = pow(e->compression_ratio, e->gas.gamma - 1.0);
    lm->eps_g = lm->eps_g1 * e->compression_ratio;
    /* motored with the throttle closed: the closed part is reversible, what is left is the
     * pumping loop (p_e - p_min) V_M (docs/model.md, gas exchange) */
    lm->cutoff_work = (e->throttle_min_pressure - e->exhaust_pressure) * e->v_max;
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

/* ---- closed forms ------------------------------------------------------------------- */

/* Conventional cycle (eqs 46-49, heat release 33-38) at intake pressure p1 and fuel mf:
 * the same process chain as cycle_fourstroke.c, in closed form. */
static ah_status conv_point(const ah_load_model *lm, double p1, double mf,
                            ah_operating_point *op, char *err, size_t errsz)
{
    const ah_engine *e = lm->e;
    const ah_gas *g = &e->gas;
    double Ti = e->intake_temperature, Vm = e->v_min, VM = e->v_max;
    double m = p1 * VM / (g->r * Ti);
    double T2 = Ti * lm->eps_g1;
    double W = m * g->cv * (Ti - T2); /* eq 48 */
    double Q = e->combustion_efficiency * mf * e->lhv;
    double peak;
    if (Q > 0.0) {
        double T3 = T2 + e->eps_v * Q / (m * g->cv);
        double p3 = m * g->r * T3 / Vm;
        double T4 = T3 + (1.0 - e->eps_v) * Q / (m * g->cp);
        double V4 = Vm * T4 / T3;
        if (V4 > VM)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "the constant-pressure heat release would end past BDC (V_4 = %g "
                           "m^3 > V_M = %g m^3)",
                           V4, VM);
        double T5 = T4 * pow(V4 / VM, g->gamma - 1.0);
        W += p3 * (V4 - Vm) + m * g->cv * (T4 - T5); /* eqs 38, 40 */
        peak = p3;
    } else {
        W += m * g->cv * (T2 - Ti);
        peak = p1 * lm->eps_g;
    }
    W += (p1 - e->exhaust_pressure) * VM; /* pumping loop, eq 41 with the clearance swept */
    op->revolutions = 2;
    op->work = W;
    op->fuel = mf;
    op->heat = Q;
    op->intake_mass = m;
    op->intake_enthalpy = m * g->cp * Ti;
    op->exhaust_mass = m;
    op->exhaust_enthalpy = Q + op->intake_enthalpy - W; /* first law over the cycle */
    op->tank_mass = op->tank_enthalpy = 0.0;
    op->peak_pressure = peak;
    op->controls.intake_pressure = p1;
    op->controls.fuel_mass = mf;
    return AH_OK;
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
        W = p3 * Vm * (1.0 - 1.0 / lm->eps_g1) / (g->gamma - 1.0) - pe * Vd;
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
    double V1 = Vm * pow(tk.p / pi, 1.0 / g->gamma);                 /* eq 13 */
    double T3 = Ti * pow(tk.p / pi, g->k);                            /* eq 15 */
    double W, dm;
    if (x <= 1.0) {
        double V2 = V1 + x * (VM - V1);
        dm = pi * (V2 - V1) / (g->r * Ti);                            /* eq 12 */
        W = -dm * g->cp * (T3 - Ti);                                  /* eqs 14-19 summed */
        op->controls.intake_close = V2;
    } else {
        double V3n = VM * pow(pi / tk.p, 1.0 / g->gamma);
        double Vo = V3n + (x - 1.0) * (VM - V3n);
        double p5 = pi * pow(VM / Vo, g->gamma);
        dm = pi * (VM - V1) / (g->r * Ti);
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

static ah_status full_point(path_ctx *pc, double x, double omega, ah_operating_point *op)
{
    ah_cycle cy;
    ah_controls c;
    controls_at(pc, x, &c);
    ah_status rc = ah_cycle_eval(pc->lm->e, pc->mode, pc->tk, &c, &cy, pc->err, pc->errsz);
    if (rc && rc != AH_ERR_PEAK) return rc;
    ah_load_from_cycle(pc->lm, &cy, omega, op);
    op->controls = c;
    return AH_OK;
}

/* ---- the generic path ------------------------------------------------------------------ */

typedef struct {
    const ah_load_model *lm;
    ah_mode mode;
    ah_reservoir tk;
    double omega;
    path_ctx pc;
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
            rc = conv_point(s->lm, x, x * e->v_max / (e->gas.r * e->intake_temperature) /
                                          e->afr_stoich,
                            op, err, errsz);
        else
            rc = conv_point(s->lm, e->intake_pressure, x, op, err, errsz);
        break;
    case AH_MODE_SUPERCHARGE:
    case AH_MODE_UNDERCHARGE:
        s->pc.err = err;
        s->pc.errsz = errsz;
        rc = full_point(&s->pc, x, s->omega, op);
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
    int tank_mode = s->mode == AH_MODE_MOTOR || s->mode == AH_MODE_PUMP ||
                    s->mode == AH_MODE_SUPERCHARGE || s->mode == AH_MODE_UNDERCHARGE;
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
        double v10 = e->v_max * pow(p1 / pt, 1.0 / g->gamma);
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
        s->pc.v10_wot = e->v_max * pow(e->intake_pressure / pt, 1.0 / g->gamma);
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
}

/* Supercharging stops where the peak pressure reaches its limit: bisect on the opening. */
static ah_status super_limit(solver *s, double x0, double *x1, char *err, size_t errsz)
{
    ah_operating_point op;
    ah_status rc;
    double limit = s->lm->e->peak_pressure_limit;
    if ((rc = point(s, *x1, &op, err, errsz))) return rc;
    if (op.peak_pressure <= limit) return AH_OK;
    if ((rc = point(s, x0, &op, err, errsz))) return rc;
    if (op.peak_pressure > limit)
        return ah_errf(AH_ERR_PEAK, err, errsz,
                       "supercharging is not possible: even without tank air the peak "
                       "pressure %.4g MPa exceeds engine.peak_pressure_limit = %.4g MPa",
                       op.peak_pressure * 1e-6, limit * 1e-6);
    double a = x0, b = *x1;
    for (int i = 0; i < 60 && b - a > 1e-13 * s->lm->e->v_max; i++) {
        double m = 0.5 * (a + b);
        if ((rc = point(s, m, &op, err, errsz))) return rc;
        if (op.peak_pressure <= limit) a = m;
        else b = m;
    }
    *x1 = a;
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
    double x0, x1;
    if ((rc = path_range(&s, &x0, &x1, err, errsz))) return rc;
    if (mode == AH_MODE_SUPERCHARGE && (rc = super_limit(&s, x0, &x1, err, errsz))) return rc;
    if ((rc = point(&s, x0, &a, err, errsz)) || (rc = point(&s, x1, &b, err, errsz))) return rc;
    env->x_min = x0;
    env->x_max = x1;
    env->torque_min = a.torque < b.torque ? a.torque : b.torque;
    env->torque_max = a.torque < b.torque ? b.torque : a.torque;
    return AH_OK;
}

/* Brent's method for x in [a, b] with W(x) = target, fa and fb bracketing (residuals). */
static ah_status brent(solver *s, double a, double fa, double b, double fb, double tol,
                       ah_operating_point *best, char *err, size_t errsz)
{
    ah_operating_point op;
    ah_status rc;
    double target = best->work; /* carried in by the caller */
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

ah_status ah_load_solve(const ah_load_model *lm, ah_mode mode, double omega, ah_reservoir tank,
                        double torque, ah_operating_point *op, char *err, size_t errsz)
{
    ah_status rc;
    if (mode == AH_MODE_OFF) {
        op_clear(op, mode);
        return AH_OK;
    }
    if (mode == AH_MODE_CUTOFF) {
        op_clear(op, mode);
        ah_cycle cy;
        if ((rc = ah_cycle_cutoff(lm->e, &cy, err, errsz))) return rc;
        ah_load_from_cycle(lm, &cy, omega, op);
        op->controls.intake_pressure = lm->e->throttle_min_pressure;
        op->controls.fuel_mass = 0.0;
        op->fit = AH_FIT_EXACT;
        return AH_OK;
    }
    if (mode == AH_MODE_IDLE) torque = 0.0;
    if (!isfinite(torque))
        return ah_errf(AH_ERR_RANGE, err, errsz, "requested torque %g N m is not finite",
                       torque);

    solver s;
    solver_init(&s, lm, mode, omega, tank);
    double x0, x1;
    if ((rc = path_range(&s, &x0, &x1, err, errsz))) return rc;
    if (mode == AH_MODE_SUPERCHARGE && (rc = super_limit(&s, x0, &x1, err, errsz))) return rc;
    ah_operating_point a, b;
    if ((rc = point(&s, x0, &a, err, errsz)) || (rc = point(&s, x1, &b, err, errsz))) return rc;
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
    op->work = target;
    if ((rc = brent(&s, x0, a.work - target, x1, b.work - target, tol, op, err, errsz)))
        return rc;
    op->fit = AH_FIT_EXACT;
    if (mode == AH_MODE_IDLE) op->torque = 0.0; /* by definition, not to the solver's tolerance */
    return AH_OK;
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
    return AH_OK;
}
