/* sim.c — the step loop (eqs 52-61 around the engine's load solve) and the energy accounting
 * (see sim.h; paper sections 4-5). */
#include "sim.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "friction.h"
#include "units.h"

const char *ah_clutch_name(ah_clutch c)
{
    switch (c) {
    case AH_CLUTCH_OPEN: return "open";
    case AH_CLUTCH_ENGAGED: return "engaged";
    case AH_CLUTCH_SLIPPING: return "slipping";
    }
    return "?";
}

void ah_sim_config_defaults(ah_sim_config *c)
{
    memset(c, 0, sizeof *c);
    ah_engine_defaults(&c->engine);
    c->charging_valve = 1;
    c->tank.volume = 0.05;
    c->tank.max_pressure = ah_engine_max_tank_pressure(&c->engine);
    c->tank.min_pressure = 0.2e6;
    c->tank.wall_conductance = 0.0;
    c->tank.ambient_temperature = 300.0;
    c->tank_pressure = 2e6;
    c->tank_temperature = 300.0;
    ah_vehicle_defaults(&c->vehicle);
    ah_driveline_defaults(&c->driveline);
    ah_driver_defaults(&c->driver);
    c->dt = AH_SIM_DT_DEFAULT;
    c->ambient_pressure = c->engine.intake_pressure;
}

/* The engine's part of one step. */
typedef struct {
    ah_mode mode;
    ah_clutch clutch;
    double omega;       /* rad/s engine speed at the start of the step (for the solve) */
    double force;       /* N at the wheels */
    ah_operating_point op;
} engine_out;

/* The run: its constants, set up once, and the state one step hands to the next. */
typedef struct {
    const ah_sim_config *cfg;
    const ah_engine *e;      /* &eng */
    ah_engine eng;           /* the configured engine, initialised */
    const ah_vehicle *veh;
    const ah_gas *g;
    ah_load_model lm;
    ah_load_memo memo[AH_MODE_COUNT]; /* per mode: the full-cycle solves' ends at the last tank */
    ah_tank soc_tank;        /* the tank state soc_exergy was last computed at */
    double soc_x;            /* J, its exergy (the rows' exergy rate starts from it) */
    double soc_exergy;       /* its exergy SOC (the tank changes only when air flows) */
    ah_tank_params tp;       /* the tank's parameters (a nominal tank without a charging valve) */
    ah_tank tank;
    double p0;               /* Pa, dead state for exergy */
    double x_full;           /* J, exergy of a full tank at ambient temperature (SOC scale) */
    double t0, t_end;        /* s, the trace's ends */
    long nsteps;
    /* carried from step to step */
    double v;                /* m/s */
    int gear;
    ah_mode mode;
    ah_clutch clutch;
    ah_driver drv;
    int braking;             /* 1 while the friction brakes are on */
    size_t hint, hint1, hintg; /* trace lookup hints */
    ah_sim_summary *sum;
} run_ctx;

/* One step's quantities, stage by stage (the arrows of the data flow in the design notes). */
typedef struct {
    long k;
    double t, h;             /* s: the step runs from t to t + h */
    /* input */
    double v0t, v1t;         /* m/s the trace asks for at t and t + h */
    double grade;
    double fdem;             /* N demanded at the wheels */
    ah_sim_input in;
    /* decision and engine */
    ah_decision d;
    engine_out eo;
    int fell_back;
    /* forces and the vehicle (eqs 55-59) */
    double fe, fb, fr, fa, fg; /* N: engine, friction brakes, rolling, aerodynamic, grade */
    double acc, v1, dx;      /* m/s^2, m/s at t + h, m over the step */
    /* the engine's energy over the step and the tank */
    double omega_e;          /* rad/s */
    double w_ind, w_fric, w_brake, slip, wheel, loss; /* J */
    double fuel, heat;       /* kg, J */
    double tdm, tdh;         /* kg, J into the tank */
    double exhaust;          /* J, enthalpy to the exhaust net of the intake's */
    double u_before, u_after, qwall; /* J */
    double x0;               /* J, the tank's exergy at t (for the row's exergy rate) */
} step_state;

/* Formats the message of a failure at simulation time t: "at t = ... s " and the reason, in
 * one place. */
#if defined(__GNUC__)
__attribute__((format(printf, 5, 6)))
#endif
static ah_status fail_at(ah_status st, double t, char *err, size_t errsz, const char *fmt, ...)
{
    if (err && errsz) {
        int n = snprintf(err, errsz, "at t = %.3f s ", t);
        if (n >= 0 && (size_t)n < errsz) {
            va_list ap;
            va_start(ap, fmt);
            vsnprintf(err + n, errsz - (size_t)n, fmt, ap);
            va_end(ap);
        }
    }
    return st;
}

/* Runs mode m in gear for the demanded wheel force: speed, clutch, load solve. */
static ah_status engine_mode(run_ctx *rc, ah_mode m, int gear, double v, double fdem,
                             const ah_decision *d, engine_out *o, char *why, size_t whysz)
{
    const ah_sim_config *cfg = rc->cfg;
    const ah_vehicle *veh = &cfg->vehicle;
    const ah_engine *e = rc->e;
    ah_reservoir tk = {rc->tank.p, rc->tank.T};
    double omega_d = ah_driveline_speed(veh, gear, v);
    double tdem = ah_driveline_torque(veh, gear, fdem);
    ah_status st = AH_OK;

    memset(o, 0, sizeof *o);
    o->mode = m;
    if (ah_mode_get(m)->pneumatic && !cfg->charging_valve)
        return ah_errf(AH_ERR_RANGE, why, whysz,
                       "mode '%s' needs the charging valve, and this engine has none "
                       "(engine.charging_valve = false)",
                       ah_mode_name(m));
    if ((m == AH_MODE_MOTOR || m == AH_MODE_SUPERCHARGE) && tk.p <= cfg->tank.min_pressure)
        return ah_errf(AH_ERR_UNREACHABLE, why, whysz,
                       "the tank is empty (%.4g MPa, tank.min_pressure = %.4g MPa)", tk.p * 1e-6,
                       cfg->tank.min_pressure * 1e-6);
    if ((m == AH_MODE_PUMP || m == AH_MODE_UNDERCHARGE) && tk.p >= cfg->tank.max_pressure)
        return ah_errf(AH_ERR_UNREACHABLE, why, whysz,
                       "the tank is full (%.4g MPa, tank.max_pressure = %.4g MPa)", tk.p * 1e-6,
                       cfg->tank.max_pressure * 1e-6);

    switch (m) {
    case AH_MODE_OFF:
        o->clutch = AH_CLUTCH_OPEN;
        return ah_load_solve(&rc->lm, m, 0.0, tk, 0.0, &o->op, why, whysz);
    case AH_MODE_IDLE:
        o->clutch = AH_CLUTCH_OPEN;
        o->omega = e->idle_speed;
        return ah_load_solve(&rc->lm, m, o->omega, tk, 0.0, &o->op, why, whysz);
    default: break;
    }
    if (ah_mode_get(m)->throttled && omega_d < cfg->driveline.clutch_slip_speed) {
        /* too slow to run in gear: slip the clutch to drive, or open it and idle */
        if (m != AH_MODE_CUTOFF && tdem > 0.0) {
            o->clutch = AH_CLUTCH_SLIPPING;
            o->omega = cfg->driveline.clutch_slip_speed;
        } else {
            o->mode = AH_MODE_IDLE;
            o->clutch = AH_CLUTCH_OPEN;
            o->omega = e->idle_speed;
            return ah_load_solve(&rc->lm, AH_MODE_IDLE, o->omega, tk, 0.0, &o->op, why, whysz);
        }
    } else {
        o->clutch = AH_CLUTCH_ENGAGED;
        o->omega = omega_d;
    }
    if (d->has_controls && m != AH_MODE_CUTOFF)
        st = ah_load_apply(&rc->lm, m, o->omega, tk, &d->controls, &o->op, why, whysz);
    else
        st = ah_load_solve_memo(&rc->lm, &rc->memo[m], m, o->omega, tk, tdem, &o->op, why,
                                whysz);
    if (st) return st;
    if (m == AH_MODE_CONVENTIONAL && cfg->driveline.fuel_cutoff && !d->has_controls &&
        o->op.fit == AH_FIT_CLAMPED_MIN && o->clutch == AH_CLUTCH_ENGAGED) {
        /* overrun: less than the least fired torque is asked for, so the fuel is cut; a
         * demand between the cut-off torque and the least fired one is met by cutting the
         * fuel in that fraction of the cycles (docs/model.md, "overrun") */
        ah_operating_point cut;
        if ((st = ah_load_solve(&rc->lm, AH_MODE_CUTOFF, o->omega, tk, 0.0, &cut, why, whysz)))
            return st;
        if (cut.torque < o->op.torque) {
            if (tdem <= cut.torque) {
                o->op = cut;
                o->op.fit = tdem < cut.torque ? AH_FIT_CLAMPED_MIN : AH_FIT_EXACT;
            } else {
                double f = (o->op.torque - tdem) / (o->op.torque - cut.torque);
                ah_load_blend(&o->op, &cut, f);
                o->op.fit = AH_FIT_EXACT;
            }
            o->op.mode = AH_MODE_CUTOFF;
            o->mode = AH_MODE_CUTOFF;
        }
    }
    if (o->clutch == AH_CLUTCH_SLIPPING && o->op.torque < 0.0) {
        /* a slipping clutch driven by the faster engine cannot carry braking torque */
        o->mode = AH_MODE_IDLE;
        o->clutch = AH_CLUTCH_OPEN;
        o->omega = e->idle_speed;
        return ah_load_solve(&rc->lm, AH_MODE_IDLE, o->omega, tk, 0.0, &o->op, why, whysz);
    }
    return AH_OK;
}

/* ---- the summary's fields ---------------------------------------------------------------- */

#define F(key, field, kind, unit) {key, offsetof(ah_sim_summary, field), kind, unit, 0}
#define T(key, field, kind, unit) {key, offsetof(ah_sim_summary, field), kind, unit, 1}
const ah_sum_field ah_summary_fields[] = {
    F("steps", steps, AH_SUM_INT, ""),
    F("duration_s", duration, AH_SUM_REAL, "s"),
    F("distance_m", distance, AH_SUM_REAL, "m"),
    F("fuel_mass_kg", fuel_mass, AH_SUM_REAL, "kg"),
    F("fuel_energy_J", fuel_energy, AH_SUM_REAL, "J"),
    F("fuel_consumption_l_per_100km", fuel_consumption_l100km, AH_SUM_RATIO, "L/100 km"),
    F("effective_work_J", effective_work, AH_SUM_REAL, "J"),
    F("efficiency", efficiency, AH_SUM_RATIO, ""),
    F("engine_brake_work_J", engine_brake_work, AH_SUM_REAL, "J"),
    F("indicated_work_J", indicated_work, AH_SUM_REAL, "J"),
    F("friction_work_J", friction_work, AH_SUM_REAL, "J"),
    F("wheel_positive_energy_J", wheel_positive_energy, AH_SUM_REAL, "J"),
    F("wheel_negative_energy_J", wheel_negative_energy, AH_SUM_REAL, "J"),
    F("brake_energy_J", brake_energy, AH_SUM_REAL, "J"),
    F("clutch_slip_energy_J", clutch_slip_energy, AH_SUM_REAL, "J"),
    F("driveline_loss_J", driveline_loss, AH_SUM_REAL, "J"),
    F("rolling_energy_J", rolling_energy, AH_SUM_REAL, "J"),
    F("aero_energy_J", aero_energy, AH_SUM_REAL, "J"),
    F("grade_energy_J", grade_energy, AH_SUM_REAL, "J"),
    F("kinetic_energy_change_J", kinetic_energy_change, AH_SUM_REAL, "J"),
    F("exhaust_energy_J", exhaust_energy, AH_SUM_REAL, "J"),
    F("combustion_loss_J", combustion_loss, AH_SUM_REAL, "J"),
    F("tank_energy_change_J", tank_energy_change, AH_SUM_REAL, "J"),
    F("tank_wall_heat_J", tank_wall_heat, AH_SUM_REAL, "J"),
    F("recovered_braking_energy_J", recovered_braking_energy, AH_SUM_REAL, "J"),
    F("pump_wheel_energy_J", pump_wheel_energy, AH_SUM_REAL, "J"),
    F("energy_balance_residual", energy_balance_residual, AH_SUM_REAL, ""),
    F("time_in_mode_s", time_in_mode, AH_SUM_MODES, "s"),
    F("fuel_energy_in_mode_J", fuel_energy_in_mode, AH_SUM_MODES, "J"),
    F("distance_in_mode_m", distance_in_mode, AH_SUM_MODES, "m"),
    F("steps_in_mode", steps_in_mode, AH_SUM_MODES_INT, ""),
    F("clutch_slip_time_s", clutch_slip_time, AH_SUM_REAL, "s"),
    F("brake_time_s", brake_time, AH_SUM_REAL, "s"),
    F("brake_events", brake_events, AH_SUM_INT, ""),
    F("trace_miss_time_s", trace_miss_time, AH_SUM_REAL, "s"),
    F("trace_miss_steps", trace_miss_steps, AH_SUM_INT, ""),
    F("clamped_steps", clamped_steps, AH_SUM_INT, ""),
    F("fallback_steps", fallback_steps, AH_SUM_INT, ""),
    F("over_rev_steps", over_rev_steps, AH_SUM_INT, ""),
    F("max_speed_error_mps", max_speed_error, AH_SUM_REAL, "m/s"),
    F("trace_followed", trace_followed, AH_SUM_BOOL, ""),
    F("has_tank", has_tank, AH_SUM_BOOL, ""),
    T("tank_initial_pressure_Pa", tank_initial_pressure, AH_SUM_REAL, "Pa"),
    T("tank_final_pressure_Pa", tank_final_pressure, AH_SUM_REAL, "Pa"),
    T("tank_initial_temperature_K", tank_initial_temperature, AH_SUM_REAL, "K"),
    T("tank_final_temperature_K", tank_final_temperature, AH_SUM_REAL, "K"),
    T("tank_initial_mass_kg", tank_initial_mass, AH_SUM_REAL, "kg"),
    T("tank_final_mass_kg", tank_final_mass, AH_SUM_REAL, "kg"),
    T("tank_min_pressure_Pa", tank_min_pressure, AH_SUM_REAL, "Pa"),
    T("tank_max_pressure_Pa", tank_max_pressure, AH_SUM_REAL, "Pa"),
    T("tank_initial_exergy_J", tank_initial_exergy, AH_SUM_REAL, "J"),
    T("tank_final_exergy_J", tank_final_exergy, AH_SUM_REAL, "J"),
    T("tank_mass_in_kg", tank_mass_in, AH_SUM_REAL, "kg"),
    T("tank_mass_out_kg", tank_mass_out, AH_SUM_REAL, "kg"),
    F("charge_balance", charge_balance, AH_SUM_RATIO, ""),
    F("exergy_charge_balance", exergy_charge_balance, AH_SUM_RATIO, ""),
    F("charge_sustaining", charge_sustaining, AH_SUM_BOOL, ""),
    F("corrected_fuel_energy_J", corrected_fuel_energy, AH_SUM_RATIO, "J"),
};
#undef F
#undef T
const int ah_summary_field_count = (int)(sizeof ah_summary_fields / sizeof ah_summary_fields[0]);

/* Every number of the summary must be finite, except the ratios that have no value when their
 * denominator is zero (efficiency, charge balance, L/100 km, corrected fuel: NaN, written as
 * null), which must still not be infinite.  Returns 0 and names the first bad field. */
static int finite_summary(const ah_sim_summary *s, const char **bad)
{
    for (int i = 0; i < ah_summary_field_count; i++) {
        const ah_sum_field *f = &ah_summary_fields[i];
        int ok = 1;
        switch (f->kind) {
        case AH_SUM_INT:
        case AH_SUM_BOOL:
        case AH_SUM_MODES_INT: break;
        case AH_SUM_REAL: ok = isfinite(*ah_sum_real(s, f)); break;
        case AH_SUM_RATIO: ok = !isinf(*ah_sum_real(s, f)); break;
        case AH_SUM_MODES:
            for (int m = 0; m < AH_MODE_COUNT; m++) ok = ok && isfinite(ah_sum_real(s, f)[m]);
            break;
        }
        if (!ok) {
            *bad = f->key;
            return 0;
        }
    }
    return 1;
}

/* ---- setting up ---------------------------------------------------------------------------- */

/* Checks the configuration and fills the run's constants and its initial state. */
static ah_status run_setup(run_ctx *rc, const ah_sim_config *cfg, ah_sim_summary *sum,
                           char *err, size_t errsz)
{
    ah_status st;
    memset(rc, 0, sizeof *rc);
    memset(sum, 0, sizeof *sum);
    sum->corrected_fuel_energy = NAN;
    rc->cfg = cfg;
    rc->sum = sum;
    rc->eng = cfg->engine;
    if ((st = ah_engine_init(&rc->eng, err, errsz))) return st;
    rc->e = &rc->eng;
    ah_load_model_init(&rc->lm, &rc->eng);
    rc->veh = &cfg->vehicle;
    if ((st = ah_vehicle_check(rc->veh, err, errsz))) return st;
    if ((st = ah_driveline_check(&cfg->driveline, err, errsz))) return st;
    if (!cfg->trace) return ah_errf(AH_ERR_RANGE, err, errsz, "no driving cycle was given");
    if ((st = ah_trace_check(cfg->trace, "cycle", err, errsz))) return st;
    if (!(cfg->dt > 0.0) || !isfinite(cfg->dt))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "dt = %g s is not allowed: the time step must be positive", cfg->dt);
    const ah_engine *eng = rc->e;
    rc->g = &eng->gas;
    rc->tp = cfg->tank;
    ah_tank_params *tp = &rc->tp;
    if (cfg->charging_valve) {
        if ((st = ah_tank_params_check(tp, err, errsz))) return st;
        if ((st = ah_tank_init(&rc->tank, tp, rc->g, cfg->tank_pressure, cfg->tank_temperature,
                               err, errsz)))
            return st;
    } else {
        /* no tank: a nominal one that nothing touches keeps the bookkeeping uniform */
        tp->volume = 1.0;
        tp->max_pressure = 2.0 * eng->intake_pressure;
        tp->min_pressure = 0.5 * eng->intake_pressure;
        tp->wall_conductance = 0.0;
        if (!(tp->ambient_temperature > 0.0)) tp->ambient_temperature = eng->intake_temperature;
        ah_tank_init(&rc->tank, tp, rc->g, eng->intake_pressure, tp->ambient_temperature, NULL,
                     0);
    }
    rc->p0 = cfg->ambient_pressure > 0.0 ? cfg->ambient_pressure : eng->intake_pressure;
    /* the exergy of a full tank at ambient temperature, once: the per-step SOC divides by it */
    ah_tank full;
    ah_tank_init(&full, tp, rc->g, tp->max_pressure, tp->ambient_temperature, NULL, 0);
    rc->x_full = ah_tank_exergy(&full, rc->g, rc->p0, tp->ambient_temperature);

    const ah_trace *tr = cfg->trace;
    rc->t0 = tr->t[0];
    rc->t_end = tr->t[tr->n - 1];
    rc->nsteps = (long)ceil((rc->t_end - rc->t0) / cfg->dt - 1e-9);
    if (rc->nsteps < 1) rc->nsteps = 1;
    rc->v = ah_trace_speed(tr, rc->t0, &rc->hint);
    rc->gear = 1;
    rc->mode = cfg->charging_valve ? AH_MODE_OFF : AH_MODE_IDLE;
    rc->clutch = AH_CLUTCH_OPEN;

    sum->tank_initial_pressure = sum->tank_min_pressure = sum->tank_max_pressure = rc->tank.p;
    sum->tank_initial_temperature = rc->tank.T;
    sum->tank_initial_mass = rc->tank.m;
    sum->tank_initial_exergy = ah_tank_exergy(&rc->tank, rc->g, rc->p0, tp->ambient_temperature);
    sum->has_tank = cfg->charging_valve;
    return AH_OK;
}

/* ---- the stages of one step ---------------------------------------------------------------- */

/* cycle -> driver -> strategy input: the trace at both ends of the step, the demanded force
 * and the state the strategy sees. */
static void stage_input(run_ctx *rc, step_state *s)
{
    const ah_trace *tr = rc->cfg->trace;
    const ah_vehicle *veh = rc->veh;
    double t = s->t, h = s->h, v = rc->v;
    s->v0t = ah_trace_speed(tr, t, &rc->hint);
    s->v1t = ah_trace_speed(tr, t + h, &rc->hint1);
    s->grade = tr->grade ? ah_trace_grade(tr, t + 0.5 * h, &rc->hintg) : 0.0;
    s->fdem = ah_driver_force(&rc->cfg->driver, &rc->drv, veh, h, v, s->v0t, s->v1t, s->grade);

    ah_sim_input *in = &s->in;
    in->step = (int)s->k;
    in->t = t;
    in->dt = h;
    in->speed = v;
    in->target_speed = s->v1t;
    in->target_accel = (s->v1t - s->v0t) / h;
    in->grade = s->grade;
    in->force = s->fdem;
    in->power = s->fdem * v;
    in->gear = rc->gear;
    in->engine_speed = ah_driveline_speed(veh, rc->gear, v);
    in->mode = rc->mode;
    in->clutch = rc->clutch;
    in->tank_pressure = rc->tank.p;
    in->tank_temperature = rc->tank.T;
    in->tank_mass = rc->tank.m;
    in->soc = ah_tank_soc_mass(&rc->tank, &rc->tp, rc->g);
    in->soc_pressure = ah_tank_soc_pressure(&rc->tank, &rc->tp);
    if (s->k == 0 || rc->tank.m != rc->soc_tank.m || rc->tank.T != rc->soc_tank.T ||
        rc->tank.p != rc->soc_tank.p) {
        rc->soc_tank = rc->tank;
        rc->soc_x = ah_tank_exergy(&rc->tank, rc->g, rc->p0, rc->tp.ambient_temperature);
        rc->soc_exergy = rc->soc_x / rc->x_full;
    }
    in->soc_exergy = rc->soc_exergy;
    s->x0 = rc->soc_x;
    in->distance = rc->sum->distance;
    in->fuel_mass = rc->sum->fuel_mass;
}

/* strategy -> decision: calls the strategy and checks what it asked for.  The strategy's own
 * status passes through (a budget error stays one). */
static ah_status stage_decide(run_ctx *rc, step_state *s, ah_strategy_fn strategy, void *sud,
                              char *why, size_t whysz, char *err, size_t errsz)
{
    ah_decision *d = &s->d;
    memset(d, 0, sizeof *d);
    d->mode = rc->mode;
    d->gear = rc->gear;
    ah_status st = strategy(sud, &s->in, d, why, whysz);
    if (st) return fail_at(st, s->t, err, errsz, "the strategy failed: %s", why);
    if (d->mode < 0 || d->mode >= AH_MODE_COUNT)
        return fail_at(AH_ERR_RANGE, s->t, err, errsz,
                       "the strategy asked for mode %d, which does not exist", (int)d->mode);
    if (d->gear < 1 || d->gear > rc->veh->n_gears)
        return fail_at(AH_ERR_RANGE, s->t, err, errsz,
                       "the strategy asked for gear %d: gears 1 to %d exist", d->gear,
                       rc->veh->n_gears);
    rc->gear = d->gear;
    return AH_OK;
}

/* decision -> engine: the mode asked for, or its fallback when it cannot run or cannot
 * deliver the torque. */
static ah_status stage_engine(run_ctx *rc, step_state *s, char *why, size_t whysz, char *err,
                              size_t errsz)
{
    const ah_decision *d = &s->d;
    int gear = rc->gear;
    engine_out *eo = &s->eo;
    ah_status st = engine_mode(rc, d->mode, gear, rc->v, s->fdem, d, eo, why, whysz);
    s->fell_back = 0;
    if ((st == AH_ERR_UNREACHABLE || st == AH_ERR_PEAK ||
         (st == AH_OK && eo->op.fit != AH_FIT_EXACT)) &&
        d->has_fallback && d->fallback != d->mode) {
        ah_decision d2 = *d;
        d2.has_controls = 0;
        engine_out eo2;
        char why2[4096];
        ah_status st2 =
            engine_mode(rc, d->fallback, gear, rc->v, s->fdem, &d2, &eo2, why2, sizeof why2);
        if (st2 == AH_OK) {
            *eo = eo2;
            st = AH_OK;
            s->fell_back = 1;
        } else if (st) {
            return fail_at(st2, s->t, err, errsz,
                           "neither mode '%s' (%s) nor its fallback '%s' (%s) can run",
                           ah_mode_name(d->mode), why, ah_mode_name(d->fallback), why2);
        }
    }
    if (st)
        return fail_at(st, s->t, err, errsz,
                       "the strategy asked for mode '%s' in gear %d, which cannot run: %s (give "
                       "the decision a fallback mode)",
                       ah_mode_name(d->mode), gear, why);
    if (d->strict && eo->op.fit != AH_FIT_EXACT)
        return fail_at(AH_ERR_UNREACHABLE, s->t, err, errsz,
                       "mode '%s' cannot deliver %.2f N m (strict decision)",
                       ah_mode_name(eo->mode), ah_driveline_torque(rc->veh, gear, s->fdem));
    return AH_OK;
}

/* engine -> driveline -> vehicle: the forces at the wheels and eq 55 over the step (eqs
 * 55-59). */
static void stage_vehicle(const run_ctx *rc, step_state *s)
{
    const ah_vehicle *veh = rc->veh;
    const ah_operating_point *op = &s->eo.op;
    double v = rc->v, h = s->h, m_tot = veh->mass;
    double fe = s->eo.clutch == AH_CLUTCH_OPEN ? 0.0 : ah_driveline_force(veh, rc->gear, op->torque);
    double fr = ah_vehicle_rolling_force(veh, s->grade);
    double fa = ah_vehicle_aero_force(veh, v);
    double fg = ah_vehicle_grade_force(veh, s->grade);
    double fb = fe > s->fdem ? fe - s->fdem : 0.0; /* eq 59: only what the engine cannot absorb */
    if (v <= 0.0 && fe - fb - fa - fg <= fr) {
        /* at rest and not pushed hard enough to roll: static friction holds the car */
        fr = fe - fb - fa - fg;
        if (fr < 0.0) {
            fb += -fr;
            fr = 0.0;
        }
    }
    double acc = (fe - fb - fr - fa - fg) / m_tot;
    double v1 = v + acc * h;
    if (v1 < 0.0) {
        /* stops within the step: take back brake, then rolling, force to stop at zero */
        double excess = (-v / h - acc) * m_tot;
        double take = fb < excess ? fb : excess;
        fb -= take;
        excess -= take;
        take = fr < excess ? fr : excess;
        fr -= take;
        acc = (fe - fb - fr - fa - fg) / m_tot;
        v1 = v + acc * h;
        if (v1 < 0.0) v1 = 0.0;
    }
    s->fe = fe;
    s->fb = fb;
    s->fr = fr;
    s->fa = fa;
    s->fg = fg;
    s->acc = acc;
    s->v1 = v1;
    s->dx = 0.5 * (v + v1) * h;
}

/* engine -> tank: the engine's energy over the step (work, friction, clutch slip eq 61, fuel)
 * and the tank's exchange (eqs 52-54) with its wall heat. */
static ah_status stage_tank(run_ctx *rc, step_state *s, char *why, size_t whysz, char *err,
                            size_t errsz)
{
    const ah_operating_point *op = &s->eo.op;
    double h = s->h;
    double vavg = 0.5 * (rc->v + s->v1);
    double omega_d = ah_driveline_speed(rc->veh, rc->gear, vavg);
    double omega_e = s->eo.clutch == AH_CLUTCH_ENGAGED ? omega_d : s->eo.omega;
    double ncyc = ah_load_cycles(op, omega_e, h);
    s->omega_e = omega_e;
    s->w_ind = op->work * ncyc;
    s->w_fric = op->friction_torque * omega_e * h;
    s->w_brake = s->w_ind - s->w_fric;
    double input = 0.0;
    s->slip = 0.0;
    if (s->eo.clutch == AH_CLUTCH_ENGAGED) input = s->w_brake;
    if (s->eo.clutch == AH_CLUTCH_SLIPPING) {
        input = op->torque * omega_d * h;
        s->slip = s->w_brake - input; /* eq 61: T |w_e - w_d| dt */
    }
    s->wheel = s->fe * s->dx;
    s->loss = input - s->wheel;
    s->fuel = op->fuel * ncyc;
    s->heat = op->heat * ncyc;
    s->tdm = op->tank_mass * ncyc;
    s->tdh = op->tank_enthalpy * ncyc;
    s->exhaust = (op->exhaust_enthalpy - op->intake_enthalpy) * ncyc;

    const ah_sim_config *cfg = rc->cfg;
    ah_status st;
    s->u_before = ah_tank_energy(&rc->tank, rc->g);
    if (cfg->charging_valve && (s->tdm != 0.0 || s->tdh != 0.0)) {
        if ((st = ah_tank_exchange(&rc->tank, &rc->tp, rc->g, s->tdm, s->tdh, why, whysz)))
            return fail_at(st, s->t, err, errsz, "in mode '%s': %s", ah_mode_name(s->eo.mode),
                           why);
    }
    s->qwall = cfg->charging_valve ? ah_tank_wall_heat(&rc->tank, &rc->tp, rc->g, h) : 0.0;
    s->u_after = ah_tank_energy(&rc->tank, rc->g);
    return AH_OK;
}

/* accounting: every joule of the step booked by kind, and the step's counters. */
static void stage_book(run_ctx *rc, const step_state *s)
{
    ah_sim_summary *sum = rc->sum;
    const ah_engine *eng = rc->e;
    double h = s->h, dx = s->dx, v = rc->v, v1 = s->v1;
    if (s->fell_back) sum->fallback_steps++;
    if (s->eo.op.fit != AH_FIT_EXACT) sum->clamped_steps++;
    sum->steps++;
    sum->distance += dx;
    sum->fuel_mass += s->fuel;
    sum->fuel_energy += s->fuel * eng->lhv;
    sum->combustion_loss += s->fuel * eng->lhv - s->heat;
    sum->indicated_work += s->w_ind;
    sum->friction_work += s->w_fric;
    if (s->w_brake > 0.0) sum->effective_work += s->w_brake;
    else sum->engine_brake_work += -s->w_brake;
    if (s->wheel > 0.0) sum->wheel_positive_energy += s->wheel;
    else sum->wheel_negative_energy += -s->wheel;
    sum->brake_energy += s->fb * dx;
    sum->clutch_slip_energy += s->slip;
    sum->driveline_loss += s->loss;
    sum->rolling_energy += s->fr * dx;
    sum->aero_energy += s->fa * dx;
    sum->grade_energy += s->fg * dx;
    sum->kinetic_energy_change += 0.5 * rc->veh->mass * (v1 * v1 - v * v);
    sum->exhaust_energy += s->exhaust;
    sum->tank_energy_change += s->u_after - s->u_before;
    sum->tank_wall_heat += s->qwall;
    if (s->tdm > 0.0) sum->tank_mass_in += s->tdm;
    else sum->tank_mass_out += -s->tdm;
    if (s->eo.mode == AH_MODE_PUMP) {
        sum->recovered_braking_energy += -s->w_ind;
        sum->pump_wheel_energy += -s->wheel;
    }
    sum->time_in_mode[s->eo.mode] += h;
    sum->fuel_energy_in_mode[s->eo.mode] += s->fuel * eng->lhv;
    sum->distance_in_mode[s->eo.mode] += dx;
    sum->steps_in_mode[s->eo.mode]++;
    if (s->eo.clutch == AH_CLUTCH_SLIPPING) sum->clutch_slip_time += h;
    int brakes_on = s->fb > 1.0; /* N: below this the brakes are only rounding */
    if (brakes_on) {
        sum->brake_time += h;
        if (!rc->braking) sum->brake_events++;
    }
    rc->braking = brakes_on;
    /* the wheels got less than the driver asked; holding the car at rest is not a miss */
    int at_rest = v < 1e-6 && v1 < 1e-6 && s->v1t < 1e-6; /* m/s: round-off of zero */
    int miss = s->fe < s->fdem - 1.0 && !at_rest;
    if (miss) {
        sum->trace_miss_steps++;
        sum->trace_miss_time += h;
    }
    if (s->omega_e > eng->max_speed) sum->over_rev_steps++;
    double serr = fabs(v1 - s->v1t);
    if (serr > sum->max_speed_error) sum->max_speed_error = serr;
    if (rc->tank.p < sum->tank_min_pressure) sum->tank_min_pressure = rc->tank.p;
    if (rc->tank.p > sum->tank_max_pressure) sum->tank_max_pressure = rc->tank.p;
}

/* Debug builds check the step's state before anything is written: the first non-finite
 * quantity stops the run with its name and the time.  Release builds check the summary once,
 * at the end (stage_summary). */
static ah_status stage_check(const run_ctx *rc, const step_state *s, char *err, size_t errsz)
{
#ifndef NDEBUG
    static const char *const names[] = {
        "speed",         "acceleration",     "engine force",   "brake force",
        "rolling force", "aerodynamic force", "grade force",   "engine speed",
        "engine torque", "friction torque",  "fuel",           "tank mass flow",
        "tank enthalpy flow", "tank pressure", "tank temperature", "tank mass"};
    const double x[] = {s->v1,       s->acc,     s->fe,       s->fb,
                        s->fr,       s->fa,      s->fg,       s->omega_e,
                        s->eo.op.torque, s->eo.op.friction_torque, s->fuel, s->tdm,
                        s->tdh,      rc->tank.p, rc->tank.T,  rc->tank.m};
    double t = s->t + s->h;
    for (int i = 0; i < (int)(sizeof x / sizeof x[0]); i++)
        if (!isfinite(x[i]))
            return fail_at(AH_ERR_NUMERIC, t, err, errsz, "the step produced a non-finite %s (%g)",
                           names[i], x[i]);
    const char *bad;
    if (!finite_summary(rc->sum, &bad))
        return fail_at(AH_ERR_NUMERIC, t, err, errsz, "the step made the summary's %s non-finite",
                       bad);
#else
    (void)rc;
    (void)s;
    (void)err;
    (void)errsz;
#endif
    return AH_OK;
}

/* The tank's columns of a row: its state and its three states of charge. */
static void row_tank(const run_ctx *rc, ah_sim_row *r, double x)
{
    r->tank_pressure = rc->tank.p;
    r->tank_temperature = rc->tank.T;
    r->tank_mass = rc->tank.m;
    r->soc_mass = ah_tank_soc_mass(&rc->tank, &rc->tp, rc->g);
    r->soc_pressure = ah_tank_soc_pressure(&rc->tank, &rc->tp);
    r->soc_exergy = x / rc->x_full;
}

/* outputs: the row of the initial state, before the first step (sim.h): the trace's first
 * time and speed, the initial tank, the engine in its initial mode at no demand, and every
 * force, rate and power zero since no time has passed.  Only when rows are wanted. */
static ah_status row_initial(run_ctx *rc, ah_row_fn row, void *rud, char *err, size_t errsz)
{
    ah_sim_row r;
    memset(&r, 0, sizeof r);
    ah_decision d;
    memset(&d, 0, sizeof d);
    engine_out eo;
    char why[256];
    /* the initial mode (off or idle) at zero force needs no tank and cannot fail; were it to,
     * the zeros of the memset stand */
    if (engine_mode(rc, rc->mode, rc->gear, rc->v, 0.0, &d, &eo, why, sizeof why) != AH_OK) {
        memset(&eo, 0, sizeof eo);
        eo.mode = rc->mode;
        eo.clutch = rc->clutch;
    }
    r.step = 0;
    r.t = rc->t0;
    r.target_speed = rc->v; /* the trace at t0: the car starts on it */
    r.speed = rc->v;
    r.engine_speed = eo.omega;
    r.engine_torque = eo.op.torque;
    r.friction_torque = eo.op.friction_torque;
    r.gear = rc->gear;
    r.mode = r.requested = rc->mode;
    r.clutch = rc->clutch;
    r.fit = AH_FIT_EXACT;
    row_tank(rc, &r, ah_tank_exergy(&rc->tank, rc->g, rc->p0, rc->tp.ambient_temperature));
    r.intake_pressure = ah_mode_get(eo.mode)->throttled || eo.mode == AH_MODE_IDLE
                            ? eo.op.controls.intake_pressure
                            : NAN;
    r.charging_close = NAN;
    r.peak_pressure = eo.op.peak_pressure;
    ah_status st = row(rud, &r);
    if (st) return fail_at(st, r.t, err, errsz, "the time series could not be written");
    return AH_OK;
}

/* outputs: the time-series row at the end of the step (the row callback's status passes
 * through).  The power flows are the step's booked energies over its length, computed here
 * and not in the step, so a run without rows pays for none of them. */
static ah_status stage_row(const run_ctx *rc, const step_state *s, ah_row_fn row, void *rud,
                           char *err, size_t errsz)
{
    if (!row) return AH_OK;
    const ah_operating_point *op = &s->eo.op;
    double h = s->h;
    ah_sim_row r;
    r.step = (int)s->k + 1;
    r.t = s->t + h;
    r.target_speed = s->v1t;
    r.speed = s->v1;
    r.accel = s->acc;
    r.force_demand = s->fdem;
    r.force_engine = s->fe;
    r.force_brake = s->fb;
    r.torque_demand = ah_driveline_torque(rc->veh, rc->gear, s->fdem);
    r.engine_speed = s->omega_e;
    r.engine_torque = op->torque;
    r.friction_torque = op->friction_torque;
    r.gear = rc->gear;
    r.mode = s->eo.mode;
    r.requested = s->d.mode;
    r.clutch = s->eo.clutch;
    r.fit = op->fit;
    r.fuel_rate = s->fuel / h;
    r.fuel_mass = rc->sum->fuel_mass;
    /* each the step's term of one summary energy (stage_book) over h */
    r.engine_power = s->w_brake / h;
    r.wheel_power = s->wheel / h;
    r.brake_power = s->fb * s->dx / h;
    r.clutch_slip_power = s->slip / h;
    r.driveline_loss_power = s->loss / h;
    r.tank_enthalpy_rate = s->tdh / h;
    /* the tank changes only when air flows or its wall exchanges heat */
    int same = rc->tank.m == rc->soc_tank.m && rc->tank.T == rc->soc_tank.T &&
               rc->tank.p == rc->soc_tank.p;
    double x1 = same ? s->x0 : ah_tank_exergy(&rc->tank, rc->g, rc->p0, rc->tp.ambient_temperature);
    r.tank_exergy_rate = (x1 - s->x0) / h;
    row_tank(rc, &r, x1);
    r.tank_flow = s->tdm / h;
    r.distance = rc->sum->distance;
    r.intake_pressure = ah_mode_get(s->eo.mode)->throttled || s->eo.mode == AH_MODE_IDLE
                            ? op->controls.intake_pressure
                            : NAN;
    r.charging_close = op->controls.charging_close;
    r.peak_pressure = op->peak_pressure;
    r.signals = NULL;
    ah_status st = row(rud, &r);
    if (st) return fail_at(st, r.t, err, errsz, "the time series could not be written");
    return AH_OK;
}

/* summary: the tank's final state, the energy balance and the ratios; every field checked. */
static ah_status stage_summary(run_ctx *rc, char *err, size_t errsz)
{
    ah_sim_summary *sum = rc->sum;
    const ah_sim_config *cfg = rc->cfg;
    sum->duration = rc->t_end - rc->t0;
    sum->tank_final_pressure = rc->tank.p;
    sum->tank_final_temperature = rc->tank.T;
    sum->tank_final_mass = rc->tank.m;
    sum->tank_final_exergy = ah_tank_exergy(&rc->tank, rc->g, rc->p0, rc->tp.ambient_temperature);
    sum->efficiency = sum->fuel_energy > 0.0 ? sum->effective_work / sum->fuel_energy : NAN;
    double sinks = sum->kinetic_energy_change + sum->rolling_energy + sum->aero_energy +
                   sum->grade_energy + sum->brake_energy + sum->driveline_loss +
                   sum->clutch_slip_energy + sum->friction_work + sum->exhaust_energy +
                   sum->combustion_loss + sum->tank_energy_change + sum->tank_wall_heat;
    double scale = fmax(sum->fuel_energy,
                        fmax(fabs(sum->indicated_work), fabs(sum->tank_energy_change)));
    sum->energy_balance_residual = scale > 0.0 ? (sum->fuel_energy - sinks) / scale : 0.0;
    sum->charge_balance =
        sum->fuel_energy > 0.0 ? sum->tank_energy_change / sum->fuel_energy : NAN;
    sum->exergy_charge_balance =
        sum->fuel_energy > 0.0 ? (sum->tank_final_exergy - sum->tank_initial_exergy) /
                                     sum->fuel_energy
                               : NAN;
    sum->charge_sustaining =
        !cfg->charging_valve || (isfinite(sum->charge_balance) && fabs(sum->charge_balance) <= 0.01);
    sum->fuel_consumption_l100km =
        sum->distance > 0.0 ? sum->fuel_mass / AH_FUEL_DENSITY * 1e3 / (sum->distance / 1e5)
                            : NAN;
    sum->trace_followed = sum->max_speed_error <= AH_TRACE_TOLERANCE;
    sum->trace_misses_expected = cfg->expect_trace_misses;
    const char *bad;
    if (!finite_summary(sum, &bad))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "the run produced a non-finite %s by its end (t = %.3f s)", bad, rc->t_end);
    if (!(fabs(sum->energy_balance_residual) <= AH_ENERGY_RESIDUAL_MAX))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "the energy balance does not close: %.3g J (a residual of %.3g of %.4g J) "
                       "is not booked, more than the bound %.0e allows (docs/model.md, \"energy "
                       "balance\"); the run's numbers are not a result",
                       sum->energy_balance_residual * scale, sum->energy_balance_residual, scale,
                       AH_ENERGY_RESIDUAL_MAX);
    return AH_OK;
}

/* ORDER LOSS: one name per ah_loss_kind (sim.h), in its order. */
const char *ah_loss_kind_name(int k)
{
    static const char *const names[AH_LOSS_KIND_COUNT] = {
        "engine_thermal", "engine_friction", "tank_wall_heat",
        "driveline",      "friction_brakes", "road"};
    return k >= 0 && k < AH_LOSS_KIND_COUNT ? names[k] : NULL;
}

void ah_sim_loss_kinds(const ah_sim_summary *s, double out[AH_LOSS_KIND_COUNT])
{
    /* the same terms as stage_summary's sinks, less the two stores (tank, kinetic) */
    out[AH_LOSS_ENGINE_THERMAL] = s->combustion_loss + s->exhaust_energy;
    out[AH_LOSS_ENGINE_FRICTION] = s->friction_work;
    out[AH_LOSS_TANK_WALL] = s->tank_wall_heat;
    out[AH_LOSS_DRIVELINE] = s->driveline_loss + s->clutch_slip_energy;
    out[AH_LOSS_FRICTION_BRAKES] = s->brake_energy;
    out[AH_LOSS_ROAD] = s->rolling_energy + s->aero_energy + s->grade_energy;
}

const char *ah_sim_warning(const ah_sim_summary *s, int i, char *buf, size_t n)
{
    int k = 0;
    if (!s->trace_followed && !s->trace_misses_expected && k++ == i) {
        snprintf(buf, n,
                 "the car did not follow its trace: largest speed error %.1f km/h (the "
                 "regulation allows 2 km/h), %d steps (%.1f s) short of the driver's demand",
                 s->max_speed_error * 3.6, s->trace_miss_steps, s->trace_miss_time);
        return buf;
    }
    if (s->fuel_consumption_l100km > AH_FUEL_PLAUSIBLE_MAX && k++ == i) {
        snprintf(buf, n,
                 "a fuel consumption of %.4g L/100 km is not plausible for a car (above %.0f "
                 "L/100 km): check the units of the scenario's fields",
                 s->fuel_consumption_l100km, AH_FUEL_PLAUSIBLE_MAX);
        return buf;
    }
    return NULL;
}

/* ---- the run ---------------------------------------------------------------------------- */

ah_status ah_sim_run(const ah_sim_config *cfg, ah_strategy_fn strategy, void *sud,
                     ah_row_fn row, void *rud, ah_sim_summary *sum, char *err, size_t errsz)
{
    ah_status st;
    char why[4096]; /* a strategy's traceback fits */
    run_ctx rc;
    if ((st = run_setup(&rc, cfg, sum, err, errsz))) return st;
    if (row && (st = row_initial(&rc, row, rud, err, errsz))) return st;
    for (long k = 0; k < rc.nsteps; k++) {
        step_state s;
        s.k = k;
        /* times from the step count, not a running sum, so they do not drift */
        s.t = rc.t0 + (double)k * cfg->dt;
        s.h = (k == rc.nsteps - 1) ? rc.t_end - s.t : cfg->dt;
        if (s.h <= 0.0) break;
        stage_input(&rc, &s);
        if ((st = stage_decide(&rc, &s, strategy, sud, why, sizeof why, err, errsz))) return st;
        if ((st = stage_engine(&rc, &s, why, sizeof why, err, errsz))) return st;
        stage_vehicle(&rc, &s);
        if ((st = stage_tank(&rc, &s, why, sizeof why, err, errsz))) return st;
        stage_book(&rc, &s);
        if ((st = stage_check(&rc, &s, err, errsz))) return st;
        if ((st = stage_row(&rc, &s, row, rud, err, errsz))) return st;
        rc.v = s.v1;
        rc.mode = s.eo.mode;
        rc.clutch = s.eo.clutch;
    }
    return stage_summary(&rc, err, errsz);
}
