/* dp.c — the drive model (eqs 1-61, as sim.c runs it) as a DP problem, the forward pass and
 * the schedule (dp.h). */
#include "dp.h"

#include <math.h>
#include <stdio.h> /* snprintf into buffers only */
#include <stdlib.h>
#include <string.h>

#include "text.h"
#include "units.h"

const char *ah_dp_state_name(ah_dp_state s)
{
    switch (s) {
    case AH_DP_STATE_AUTO: return "auto";
    case AH_DP_STATE_NONE: return "none";
    case AH_DP_STATE_PRESSURE: return "pressure";
    case AH_DP_STATE_FULL: return "pressure+temperature";
    }
    return "?";
}

static const char *const end_names[] = {"charge-sustaining", "free", "fixed"};

const char *ah_dp_end_name(ah_dp_end e)
{
    return e >= 0 && e <= AH_DP_END_FIXED ? end_names[e] : "?";
}

int ah_dp_end_parse(const char *name, ah_dp_end *e)
{
    for (int i = 0; i <= AH_DP_END_FIXED; i++)
        if (strcmp(name, end_names[i]) == 0) {
            *e = (ah_dp_end)i;
            return 0;
        }
    return -1;
}

void ah_dp_options_defaults(ah_dp_options *o)
{
    memset(o, 0, sizeof *o);
    o->levels = 101;
    o->temperature_levels = 13;
    o->end = AH_DP_END_CHARGE_SUSTAINING;
    o->state = AH_DP_STATE_AUTO;
    o->threads = 1;
}

/* ---- the model ----------------------------------------------------------------------------- */

/* One scenario step along the trace, followed exactly. */
typedef struct {
    double t, h;     /* s */
    double v0, v1;   /* m/s at t and t + h */
    double grade;
    double fdem;     /* N: the driver's demand on the trace (feed-forward, no error) */
    unsigned overrev; /* bit g - 1: in gear g an engaged engine over-revs on the trace */
} step_info;

typedef struct {
    ah_mode mode;
    int gear;
} control;

typedef struct {
    const ah_sim_config *cfg;
    ah_engine eng;
    ah_load_model lm;
    ah_tank_params tp;
    int has_tank, dims;
    double T_nominal; /* K: the temperature given to the load solves in the pressure state */
    int n_steps, n_stages, substeps;
    step_info *steps;
    unsigned modes; /* the modes the controls use */
    int n_controls;
    control ctl[2 + 6 * AH_MAX_GEARS];
    /* the controls that do not touch the tank, precomputed per stage: feasible, fuel (J) and
     * the mode run at the stage's last step */
    signed char *fixed_ok;
    double *fixed_fuel;
    signed char *fixed_mode;
} dp_model;

/* The engine's part of one step: sim.c's engine stage (clutch, stall, overrun cut-off, a
 * slipping clutch that cannot brake), for a decision without explicit controls or fallback.
 * It must stay the same computation as sim.c's; the replay tests check that it is. */
typedef struct {
    ah_mode mode;
    ah_clutch clutch;
    double omega;
    ah_operating_point op;
} engine_out;

static ah_status engine_stage(const dp_model *md, const ah_tank *tank, ah_mode m, int gear,
                              double v, double fdem, engine_out *o)
{
    const ah_sim_config *cfg = md->cfg;
    const ah_vehicle *veh = &cfg->vehicle;
    const ah_engine *e = &md->eng;
    ah_reservoir tk = {tank->p, tank->T};
    double omega_d = ah_driveline_speed(veh, gear, v);
    double tdem = ah_driveline_torque(veh, gear, fdem);
    ah_status st;

    memset(o, 0, sizeof *o);
    o->mode = m;
    if (ah_mode_get(m)->pneumatic && !cfg->charging_valve) return AH_ERR_RANGE;
    if ((m == AH_MODE_MOTOR || m == AH_MODE_SUPERCHARGE) && tk.p <= md->tp.min_pressure)
        return AH_ERR_UNREACHABLE;
    if ((m == AH_MODE_PUMP || m == AH_MODE_UNDERCHARGE) && tk.p >= md->tp.max_pressure)
        return AH_ERR_UNREACHABLE;
    switch (m) {
    case AH_MODE_OFF:
        o->clutch = AH_CLUTCH_OPEN;
        return ah_load_solve(&md->lm, m, 0.0, tk, 0.0, &o->op, NULL, 0);
    case AH_MODE_IDLE:
        o->clutch = AH_CLUTCH_OPEN;
        o->omega = e->idle_speed;
        return ah_load_solve(&md->lm, m, o->omega, tk, 0.0, &o->op, NULL, 0);
    default: break;
    }
    if (ah_mode_get(m)->throttled && omega_d < cfg->driveline.clutch_slip_speed) {
        if (m != AH_MODE_CUTOFF && tdem > 0.0) {
            o->clutch = AH_CLUTCH_SLIPPING;
            o->omega = cfg->driveline.clutch_slip_speed;
        } else {
            o->mode = AH_MODE_IDLE;
            o->clutch = AH_CLUTCH_OPEN;
            o->omega = e->idle_speed;
            return ah_load_solve(&md->lm, AH_MODE_IDLE, o->omega, tk, 0.0, &o->op, NULL, 0);
        }
    } else {
        o->clutch = AH_CLUTCH_ENGAGED;
        o->omega = omega_d;
    }
    if ((st = ah_load_solve(&md->lm, m, o->omega, tk, tdem, &o->op, NULL, 0))) return st;
    if (m == AH_MODE_CONVENTIONAL && cfg->driveline.fuel_cutoff &&
        o->op.fit == AH_FIT_CLAMPED_MIN && o->clutch == AH_CLUTCH_ENGAGED) {
        ah_operating_point cut;
        if ((st = ah_load_solve(&md->lm, AH_MODE_CUTOFF, o->omega, tk, 0.0, &cut, NULL, 0)))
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
        o->mode = AH_MODE_IDLE;
        o->clutch = AH_CLUTCH_OPEN;
        o->omega = e->idle_speed;
        return ah_load_solve(&md->lm, AH_MODE_IDLE, o->omega, tk, 0.0, &o->op, NULL, 0);
    }
    return AH_OK;
}

/* The vehicle along the forward pass: the speed and the driver, as sim.c carries them, so
 * that the forward pass is the very computation the replay makes (the tank's pressure can be
 * unstable under an open-loop schedule: docs/model.md, "replaying the optimum"). */
typedef struct {
    double v;       /* m/s */
    ah_driver drv;
} vehicle_state;

/* One scenario step with mode m in gear: sim.c's forces (eqs 55-59), engine energy and tank
 * exchange (eqs 52-54), in sim.c's order of operations.  On the trace (vs NULL) the speed is
 * the trace's and the demand its feed-forward; along the forward pass (vs) the speed and the
 * driver are carried.  Returns 1 and updates the tank and the fuel (kg) when the step follows
 * the trace; 0 when not (behind by more than the 1 N sim.c tolerates, over-revved, the mode
 * cannot run, the tank would be emptied). */
static int sim_step(const dp_model *md, const step_info *s, ah_mode m, int gear, ah_tank *tank,
                    vehicle_state *vs, double *fuel, ah_mode *ran)
{
    const ah_sim_config *cfg = md->cfg;
    const ah_vehicle *veh = &cfg->vehicle;
    engine_out eo;
    double h = s->h, grade = s->grade, v = s->v0, fdem = s->fdem;
    ah_driver drv = {0.0};
    /* on the trace, a gear that over-revs the engaged engine is out before any load solve */
    if (!vs && m != AH_MODE_OFF && m != AH_MODE_IDLE && (s->overrev >> (gear - 1) & 1u))
        return 0;
    if (vs) {
        v = vs->v;
        drv = vs->drv;
        fdem = ah_driver_force(&cfg->driver, &drv, veh, h, v, s->v0, s->v1, grade);
    }
    if (engine_stage(md, tank, m, gear, v, fdem, &eo)) return 0;
    const ah_operating_point *op = &eo.op;
    double fe = eo.clutch == AH_CLUTCH_OPEN ? 0.0 : ah_driveline_force(veh, gear, op->torque);
    double fr = ah_vehicle_rolling_force(veh, grade);
    double fa = ah_vehicle_aero_force(veh, v);
    double fg = ah_vehicle_grade_force(veh, grade);
    double fb = fe > fdem ? fe - fdem : 0.0;
    double m_tot = veh->mass;
    if (v <= 0.0 && fe - fb - fa - fg <= fr) {
        fr = fe - fb - fa - fg;
        if (fr < 0.0) {
            fb += -fr;
            fr = 0.0;
        }
    }
    double acc = (fe - fb - fr - fa - fg) / m_tot;
    double v1 = v + acc * h;
    if (v1 < 0.0) {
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
    /* behind the trace by more than sim.c's trace-miss margin (1 N of force over the step);
     * on the speed, not the force, so that a car held at rest by static friction against a
     * round-off of speed (the driver then asks for the rolling resistance) is not "behind" */
    if (v1 < s->v1 - 1.0 * h / m_tot - 1e-12) return 0;
    double vavg = 0.5 * (v + v1);
    double omega_d = ah_driveline_speed(veh, gear, vavg);
    double omega_e = eo.clutch == AH_CLUTCH_ENGAGED ? omega_d : eo.omega;
    if (omega_e > md->eng.max_speed) return 0;
    double ncyc = ah_load_cycles(op, omega_e, h);
    *fuel += op->fuel * ncyc;
    double tdm = op->tank_mass * ncyc, tdh = op->tank_enthalpy * ncyc;
    if (md->has_tank) {
        if ((tdm != 0.0 || tdh != 0.0) &&
            ah_tank_exchange(tank, &md->tp, &md->eng.gas, tdm, tdh, NULL, 0))
            return 0;
        ah_tank_wall_heat(tank, &md->tp, &md->eng.gas, h);
    }
    if (ran) *ran = eo.mode;
    if (vs) {
        vs->v = v1;
        vs->drv = drv;
    }
    return 1;
}

static int control_is_fixed(const dp_model *md, int u)
{
    return !ah_mode_get(md->ctl[u].mode)->pneumatic && md->tp.wall_conductance <= 0.0;
}

/* A whole stage with control u from a tank (updated) and, along the forward pass, the
 * vehicle (vs, updated; NULL on the trace).  Fuel energy in *cost (J). */
static int stage_sim(const dp_model *md, int k, int u, ah_tank *tank, vehicle_state *vs,
                     double *cost, ah_mode *ran)
{
    double fuel = 0.0;
    for (int i = 0; i < md->substeps; i++) {
        const step_info *s = &md->steps[k * md->substeps + i];
        if (!sim_step(md, s, md->ctl[u].mode, md->ctl[u].gear, tank, vs, &fuel, ran)) return 0;
    }
    *cost = fuel * md->eng.lhv;
    return 1;
}

/* A whole stage from grid state x with control u, on the trace. */
static int stage_run(const dp_model *md, int k, int u, const double x[2], ah_dp_move *mv,
                     ah_mode *ran)
{
    ah_tank tank = {0.0, 0.0, 0.0};
    const ah_gas *g = &md->eng.gas;
    if (md->has_tank) {
        tank.p = x[0];
        tank.T = x[1] > 0.0 ? x[1] : md->T_nominal;
        tank.m = tank.p * md->tp.volume / (g->r * tank.T);
    }
    if (!stage_sim(md, k, u, &tank, NULL, &mv->cost, ran)) return 0;
    mv->x[0] = tank.p;
    mv->x[1] = tank.T;
    return 1;
}

static int model_step(const void *model, int k, int u, const double x[2], ah_dp_move *mv)
{
    const dp_model *md = model;
    if (control_is_fixed(md, u)) {
        size_t i = (size_t)k * (size_t)md->n_controls + (size_t)u;
        if (!md->fixed_ok[i]) return 0;
        mv->cost = md->fixed_fuel[i];
        mv->x[0] = x[0];
        mv->x[1] = x[1];
        return 1;
    }
    return stage_run(md, k, u, x, mv, NULL);
}

static void model_free(dp_model *md)
{
    free(md->steps);
    free(md->fixed_ok);
    free(md->fixed_fuel);
    free(md->fixed_mode);
}

/* Whether supercharging can do anything conventional combustion cannot: its envelope starts
 * where the conventional one ends (its least torque is the conventional full load, with no
 * tank air: load.h, checked by test_optimize), so below the full-load torque it runs clamped
 * at that least torque, burning the full-load fuel while the brakes take the excess: never
 * better than conventional at the torque asked (fuel rises with torque).  It matters only in
 * a step whose demand exceeds the conventional full load in some gear at a speed the engine
 * can turn. */
static int supercharge_useful(const dp_model *md)
{
    const ah_sim_config *cfg = md->cfg;
    ah_reservoir tk = {cfg->tank_pressure, cfg->tank_temperature};
    for (int k = 0; k < md->n_steps; k++) {
        const step_info *s = &md->steps[k];
        for (int g = 1; g <= cfg->vehicle.n_gears; g++) {
            double w = ah_driveline_speed(&cfg->vehicle, g, s->v0);
            if (w < cfg->driveline.clutch_slip_speed) w = cfg->driveline.clutch_slip_speed;
            if (w > md->eng.max_speed) continue;
            double tdem = ah_driveline_torque(&cfg->vehicle, g, s->fdem);
            ah_envelope env;
            if (tdem <= 0.0) continue;
            if (ah_load_envelope(&md->lm, AH_MODE_CONVENTIONAL, w, tk, &env, NULL, 0)) continue;
            if (tdem > env.torque_max * (1.0 + 1e-9)) return 1;
        }
    }
    return 0;
}

/* The default mode set: see dp.h. */
static unsigned default_modes(const dp_model *md)
{
    if (!md->has_tank)
        return 1u << AH_MODE_IDLE | 1u << AH_MODE_CUTOFF | 1u << AH_MODE_CONVENTIONAL;
    unsigned all = (1u << AH_MODE_COUNT) - 1u;
    return supercharge_useful(md) ? all : all & ~(1u << AH_MODE_SUPERCHARGE);
}

static void build_controls(dp_model *md, unsigned modes)
{
    int n = 0;
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        if (!(modes & (1u << m))) continue;
        /* off and idle are declutched: the gear does not matter, one control each */
        int ng = (m == AH_MODE_OFF || m == AH_MODE_IDLE) ? 1 : md->cfg->vehicle.n_gears;
        for (int g = 1; g <= ng; g++) md->ctl[n++] = (control){(ah_mode)m, g};
    }
    md->n_controls = n;
}

static ah_status model_init(dp_model *md, const ah_sim_config *cfg, const ah_dp_options *opt,
                            double stage, char *err, size_t errsz)
{
    ah_status st;
    memset(md, 0, sizeof *md);
    md->cfg = cfg;
    md->eng = cfg->engine;
    if ((st = ah_engine_init(&md->eng, err, errsz))) return st;
    ah_load_model_init(&md->lm, &md->eng);
    if ((st = ah_vehicle_check(&cfg->vehicle, err, errsz))) return st;
    if ((st = ah_driveline_check(&cfg->driveline, err, errsz))) return st;
    if (!cfg->trace) return ah_errf(AH_ERR_RANGE, err, errsz, "no driving cycle was given");
    if ((st = ah_trace_check(cfg->trace, "cycle", err, errsz))) return st;
    md->has_tank = cfg->charging_valve;
    md->tp = cfg->tank;
    if (md->has_tank) {
        ah_tank t0;
        if ((st = ah_tank_params_check(&md->tp, err, errsz))) return st;
        if ((st = ah_tank_init(&t0, &md->tp, &md->eng.gas, cfg->tank_pressure,
                               cfg->tank_temperature, err, errsz)))
            return st;
    } else {
        md->tp.wall_conductance = 0.0;
    }
    md->T_nominal = cfg->tank_temperature;
    const ah_trace *tr = cfg->trace;
    double dt = cfg->dt, t0 = tr->t[0], dur = tr->t[tr->n - 1] - t0;
    double m = stage / dt;
    md->substeps = (int)floor(m + 0.5);
    md->n_stages = (int)floor(dur / stage + 0.5);
    md->n_steps = md->n_stages * md->substeps;
    md->steps = malloc((size_t)md->n_steps * sizeof *md->steps);
    if (!md->steps) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory for the DP's stages");
    size_t hint = 0, hint1 = 0, hintg = 0;
    ah_driver drv = {0.0};
    for (int k = 0; k < md->n_steps; k++) {
        step_info *s = &md->steps[k];
        /* sim.c's times: from the step count, the last step up to the end of the trace */
        s->t = t0 + (double)k * dt;
        s->h = k == md->n_steps - 1 ? tr->t[tr->n - 1] - s->t : dt;
        s->v0 = ah_trace_speed(tr, s->t, &hint);
        s->v1 = ah_trace_speed(tr, s->t + s->h, &hint1);
        s->grade = tr->grade ? ah_trace_grade(tr, s->t + 0.5 * s->h, &hintg) : 0.0;
        drv.integral = 0.0;
        s->fdem = ah_driver_force(&cfg->driver, &drv, &cfg->vehicle, s->h, s->v0, s->v0, s->v1,
                                  s->grade);
        s->overrev = 0;
        for (int g = 1; g <= cfg->vehicle.n_gears; g++)
            if (ah_driveline_speed(&cfg->vehicle, g, 0.5 * (s->v0 + s->v1)) > md->eng.max_speed)
                s->overrev |= 1u << (g - 1);
    }
    md->modes = opt->modes ? opt->modes : default_modes(md);
    build_controls(md, md->modes);
    size_t nf = (size_t)md->n_stages * (size_t)md->n_controls;
    md->fixed_ok = calloc(nf, 1);
    md->fixed_fuel = calloc(nf, sizeof(double));
    md->fixed_mode = calloc(nf, 1);
    if (!md->fixed_ok || !md->fixed_fuel || !md->fixed_mode)
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory for the DP's stage table");
    /* per stage and control, once: what does not depend on the tank */
    for (int k = 0; k < md->n_stages; k++)
        for (int u = 0; u < md->n_controls; u++) {
            if (!control_is_fixed(md, u)) continue;
            double x[2] = {cfg->tank_pressure, cfg->tank_temperature};
            ah_dp_move mv;
            ah_mode ran = md->ctl[u].mode;
            size_t i = (size_t)k * (size_t)md->n_controls + (size_t)u;
            md->fixed_ok[i] = (signed char)stage_run(md, k, u, x, &mv, &ran);
            md->fixed_fuel[i] = md->fixed_ok[i] ? mv.cost : AH_DP_INF;
            md->fixed_mode[i] = (signed char)ran;
        }
    return AH_OK;
}

/* ---- options ------------------------------------------------------------------------------ */

static ah_status check_options(const ah_sim_config *cfg, const ah_dp_options *o, double *stage,
                               char *err, size_t errsz)
{
    if (o->levels < 2 || o->levels > AH_DP_LEVELS_MAX)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "grid = %d is not allowed: the tank grid takes 2 to %d pressure levels",
                       o->levels, AH_DP_LEVELS_MAX);
    if (o->temperature_levels < 2 || o->temperature_levels > AH_DP_TLEVELS_MAX)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "temperature_grid = %d is not allowed: 2 to %d temperature levels",
                       o->temperature_levels, AH_DP_TLEVELS_MAX);
    if (o->threads < 1 || o->threads > AH_DP_THREADS_MAX)
        return ah_errf(AH_ERR_RANGE, err, errsz, "threads = %d is not allowed: 1 to %d",
                       o->threads, AH_DP_THREADS_MAX);
    if ((unsigned)o->end > AH_DP_END_FIXED)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "end = %d is not allowed: charge-sustaining, free or fixed", (int)o->end);
    if (o->modes >> AH_MODE_COUNT)
        return ah_errf(AH_ERR_RANGE, err, errsz, "modes = 0x%x names a mode that does not exist",
                       o->modes);
    if (!(o->end_tolerance >= 0.0) || !isfinite(o->end_tolerance))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "end_tolerance = %g Pa is not allowed: it must be >= 0 (0: the default)",
                       o->end_tolerance);
    double dt = cfg->dt;
    if (!(dt > 0.0) || !isfinite(dt))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "dt = %g s is not allowed: the time step must be positive", dt);
    if (!cfg->trace || cfg->trace->n < 2)
        return ah_errf(AH_ERR_RANGE, err, errsz, "no driving cycle was given");
    double dur = cfg->trace->t[cfg->trace->n - 1] - cfg->trace->t[0];
    double s = o->stage > 0.0 ? o->stage : dt;
    if (!isfinite(o->stage) || o->stage < 0.0)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "stage = %g s is not allowed: a positive multiple of dt = %g s", o->stage,
                       dt);
    double m = s / dt;
    if (m < 1.0 - 1e-9 || fabs(m - floor(m + 0.5)) > 1e-6 * m)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "stage = %g s is not allowed: a stage is a whole number of steps of "
                       "dt = %g s (dt, 2 dt, ...), at least one",
                       s, dt);
    double n = dur / s;
    if (fabs(n - floor(n + 0.5)) > 1e-6 * (n > 1.0 ? n : 1.0) || floor(n + 0.5) < 1.0)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "stage = %g s is not allowed: it must divide the cycle's %g s (with "
                       "dt = %g s: a multiple of dt that divides the duration)",
                       s, dur, dt);
    if (n > 1e7)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "stage = %g s makes %.0f stages: at most 10^7 (a longer stage)", s, n);
    *stage = s;
    return AH_OK;
}

/* ---- the optimum --------------------------------------------------------------------------- */

/* A stage no control can follow from any tank state: the cycle cannot be followed there. */
static ah_status check_followable(const dp_model *md, const ah_dp_problem *pb, char *err,
                                  size_t errsz)
{
    for (int k = 0; k < md->n_stages; k++) {
        int ok = 0;
        for (int u = 0; u < md->n_controls && !ok; u++) {
            if (control_is_fixed(md, u)) {
                ok = md->fixed_ok[(size_t)k * (size_t)md->n_controls + (size_t)u];
                continue;
            }
            /* the tank's most favourable states: full for the motor, half for the pump */
            double xs[3] = {pb->hi[0], 0.5 * (pb->lo[0] + pb->hi[0]), pb->lo[0]};
            for (int i = 0; i < 3 && !ok; i++) {
                double x[2] = {xs[i], md->T_nominal};
                ah_dp_move mv;
                ok = stage_run(md, k, u, x, &mv, NULL);
            }
        }
        if (!ok) {
            const step_info *s = &md->steps[k * md->substeps];
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "at t = %.3f s no mode and gear can follow the cycle (it asks for "
                           "%.0f N at the wheels at %.1f km/h, from %.1f to %.1f km/h over the "
                           "stage): the car cannot follow this trace",
                           s->t, s->fdem, s->v0 * 3.6, s->v0 * 3.6,
                           md->steps[k * md->substeps + md->substeps - 1].v1 * 3.6);
        }
    }
    return AH_OK;
}

/* -dJ/dU at stage k from pressure p: a central difference over one grid cell, one-sided at
 * the feasible edges. */
static double equivalence(const ah_dp_table *tab, const dp_model *md, int k, const double x[2])
{
    const ah_dp_problem *pb = tab->pb;
    if (pb->dims == 0) return NAN;
    double d = 0.5 * (pb->hi[0] - pb->lo[0]) / (double)(pb->levels[0] - 1);
    double xa[2] = {x[0] - d, x[1]}, xb[2] = {x[0] + d, x[1]}, xc[2] = {x[0], x[1]};
    double Ja = ah_dp_cost_to_go(tab, k, xa), Jb = ah_dp_cost_to_go(tab, k, xb);
    double Jc = ah_dp_cost_to_go(tab, k, xc);
    double dp;
    if (!AH_DP_FEASIBLE(Jc)) return NAN;
    if (AH_DP_FEASIBLE(Ja) && AH_DP_FEASIBLE(Jb)) dp = (Jb - Ja) / (2.0 * d);
    else if (AH_DP_FEASIBLE(Jb)) dp = (Jb - Jc) / d;
    else if (AH_DP_FEASIBLE(Ja)) dp = (Jc - Ja) / d;
    else return NAN;
    /* U = p V / (gamma - 1): the tank's internal energy is proportional to its pressure */
    double dUdp = md->tp.volume / (md->eng.gas.gamma - 1.0);
    return -dp / dUdp;
}

void ah_dp_result_free(ah_dp_result *r)
{
    free(r->stages);
    memset(r, 0, sizeof *r);
}

/* The state the DP runs on: none without a tank; the full state (pressure and temperature)
 * when the tank exchanges heat with its wall or supercharging (which draws on the tank's
 * temperature) is among the modes, or when asked; the pressure alone otherwise.  Refuses a
 * pressure state that cannot determine what follows and tank modes without a charging valve;
 * sets md->dims. */
static ah_status choose_state(dp_model *md, const ah_dp_options *opt, ah_dp_state *state,
                              char *err, size_t errsz)
{
    int full_needed = md->has_tank && (md->tp.wall_conductance > 0.0 ||
                                       (md->modes & (1u << AH_MODE_SUPERCHARGE)));
    *state = !md->has_tank   ? AH_DP_STATE_NONE
             : full_needed   ? AH_DP_STATE_FULL
                             : AH_DP_STATE_PRESSURE;
    if (opt->state == AH_DP_STATE_FULL && md->has_tank) *state = AH_DP_STATE_FULL;
    if (opt->state == AH_DP_STATE_PRESSURE && *state == AH_DP_STATE_FULL)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "state = pressure is not allowed here: %s, so the tank's pressure alone "
                       "does not determine what follows (docs/model.md); use the full state",
                       md->tp.wall_conductance > 0.0 ? "the tank exchanges heat with its wall"
                                                     : "supercharging is among the modes");
    if ((opt->modes & (1u << AH_MODE_SUPERCHARGE) || opt->modes & (1u << AH_MODE_MOTOR) ||
         opt->modes & (1u << AH_MODE_PUMP) || opt->modes & (1u << AH_MODE_UNDERCHARGE)) &&
        !md->has_tank)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "modes: this engine has no charging valve (engine.charging_valve = "
                       "false), so only off, idle, cutoff and conventional can be chosen");
    md->dims = *state == AH_DP_STATE_NONE ? 0 : *state == AH_DP_STATE_PRESSURE ? 1 : 2;
    return AH_OK;
}

/* The DP problem over md: its stages, controls and model, and with a tank the state grid and
 * the end constraint's band. */
static void set_problem(ah_dp_problem *pb, dp_model *md, const ah_sim_config *cfg,
                        const ah_dp_options *opt)
{
    memset(pb, 0, sizeof *pb);
    pb->n_stages = md->n_stages;
    pb->n_controls = md->n_controls;
    pb->dims = md->dims;
    pb->step = model_step;
    pb->model = md;
    pb->threads = opt->threads;
    double p0 = cfg->tank_pressure;
    if (!md->has_tank) return;
    /* the pressure grid: from half the lower of the initial and the "empty" pressure (the
     * motor overshoots tank.min_pressure by up to a stage of flow) to 5 % above
     * tank.max_pressure (the pump overshoots it by up to a stage) */
    double lo = 0.5 * fmin(p0, md->tp.min_pressure), hi = 1.05 * md->tp.max_pressure;
    pb->levels[0] = opt->levels;
    pb->lo[0] = lo;
    pb->hi[0] = hi;
    /* the temperature grid of the full state: the adiabatic tank cools to about half its
     * temperature emptying from the top of its range and the pump heats it towards gamma
     * T_c, about twice the ambient (docs/model.md) */
    double Ta = fmin(md->tp.ambient_temperature, cfg->tank_temperature);
    double Tb = fmax(md->tp.ambient_temperature, cfg->tank_temperature);
    pb->levels[1] = md->dims == 2 ? opt->temperature_levels : 1;
    pb->lo[1] = 0.4 * Ta;
    pb->hi[1] = 2.6 * Tb;
    /* the fixed end's band is at least one grid cell wide: a narrower one can fall between
     * two nodes, and the states that reach it form bands narrower than a cell that
     * interpolation between infeasible nodes cannot see (test_end_constraints) */
    double tol = opt->end_tolerance > 0.0
                     ? opt->end_tolerance
                     : fmax(0.005 * p0, (hi - lo) / (double)(opt->levels - 1));
    switch (opt->end) {
    case AH_DP_END_CHARGE_SUSTAINING: pb->end_lo = p0, pb->end_hi = hi; break;
    case AH_DP_END_FREE: pb->end_lo = lo, pb->end_hi = hi; break;
    case AH_DP_END_FIXED: pb->end_lo = p0 - tol, pb->end_hi = p0 + tol; break;
    }
}

/* The message when no schedule from the initial state meets the end constraint. */
static ah_status unreachable_start(const dp_model *md, const ah_dp_problem *pb,
                                   const ah_dp_table *tab, const ah_sim_config *cfg,
                                   const ah_dp_options *opt, char *err, size_t errsz)
{
    const ah_trace *tr = cfg->trace;
    double p0 = cfg->tank_pressure;
    if (md->has_tank && isfinite(tab->blo[0]))
        return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                       "the end constraint (--end %s: the tank at %s%.4g MPa at t = %.3f s) "
                       "cannot be met from tank.pressure = %.4g MPa: the optimum needs at "
                       "least %.4g MPa at the start",
                       ah_dp_end_name(opt->end), opt->end == AH_DP_END_FIXED ? "" : "at least ",
                       (opt->end == AH_DP_END_FIXED ? p0 : pb->end_lo) * 1e-6,
                       tr->t[tr->n - 1], p0 * 1e-6, tab->blo[0] * 1e-6);
    return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                   "no schedule of modes and gears follows the cycle%s and meets the end "
                   "constraint (--end %s) from tank.pressure = %.4g MPa (from t = %.3f s)",
                   md->has_tank ? "" : " with this engine", ah_dp_end_name(opt->end), p0 * 1e-6,
                   tr->t[0]);
}

/* A control of the forward pass and where it leads. */
typedef struct {
    int u;           /* the control; -1: none ran */
    double cost;     /* J, its fuel energy over the stage */
    ah_tank tank;    /* the tank after it */
    vehicle_state vs;
    ah_mode ran;     /* the mode the engine ran in */
} fwd_choice;

/* The control of stage k from the real state (tank, vs): the best against the interpolated
 * cost-to-go of stage k + 1; when none is feasible (the state is just off the feasible set:
 * round-off, or a band of reachable states narrower than a grid cell) the one that comes
 * nearest to the next stage's feasible band (its first row: the pressure edges), then holds
 * the most air, so that the schedule stays on the trace.  best.u < 0: no control ran. */
static fwd_choice forward_stage(const dp_model *md, const ah_dp_table *tab,
                                const ah_dp_problem *pb, int k, const ah_tank *tank,
                                const vehicle_state *vs)
{
    double best_total = AH_DP_INF;
    fwd_choice best = {-1, 0.0, *tank, *vs, AH_MODE_OFF};
    double most = -INFINITY; /* the fallback's measure */
    fwd_choice nearest = {-1, 0.0, *tank, *vs, AH_MODE_OFF};
    for (int c = 0; c < md->n_controls; c++) {
        fwd_choice f = {c, 0.0, *tank, *vs, md->ctl[c].mode};
        if (!stage_sim(md, k, c, &f.tank, &f.vs, &f.cost, &f.ran)) continue;
        double nx[2] = {f.tank.p, f.tank.T};
        double tot = f.cost + ah_dp_cost_to_go(tab, k + 1, nx);
        if (tot < best_total) {
            best_total = tot;
            best = f;
        }
        double score = -INFINITY;
        if (md->has_tank) {
            size_t e1 = (size_t)(k + 1) * (size_t)tab->rows;
            double lo1 = k + 1 == md->n_stages ? pb->end_lo : tab->blo[e1];
            double hi1 = k + 1 == md->n_stages ? pb->end_hi : tab->bhi[e1];
            double dist = f.tank.p < lo1 ? lo1 - f.tank.p : f.tank.p > hi1 ? f.tank.p - hi1 : 0.0;
            score = -dist * 1e6 + f.tank.p * 1e-6;
        }
        if (score > most || nearest.u < 0) {
            most = score;
            nearest = f;
        }
    }
    if (best.u < 0 || !AH_DP_FEASIBLE(best_total)) return nearest;
    return best;
}

/* The forward pass: from the initial state, each stage's control (forward_stage), the tank
 * and the vehicle carried exactly as sim.c carries them (so that the replay is the same
 * computation), into out->stages; *fuel the path's fuel energy, x the final state. */
static ah_status forward_pass(const dp_model *md, const ah_dp_table *tab,
                              const ah_dp_problem *pb, const ah_sim_config *cfg,
                              ah_dp_result *out, double *fuel, double x[2], char *err,
                              size_t errsz)
{
    double p0 = cfg->tank_pressure;
    ah_tank tank = {0.0, 0.0, 0.0};
    if (md->has_tank)
        ah_tank_init(&tank, &md->tp, &md->eng.gas, p0, cfg->tank_temperature, NULL, 0);
    vehicle_state vs = {md->steps[0].v0, {0.0}};
    *fuel = 0.0;
    for (int k = 0; k < md->n_stages; k++) {
        ah_dp_stage *o = &out->stages[k];
        x[0] = tank.p;
        x[1] = tank.T;
        fwd_choice f = forward_stage(md, tab, pb, k, &tank, &vs);
        if (f.u < 0)
            return ah_errf(AH_ERR_NUMERIC, err, errsz,
                           "at t = %.3f s the optimum's forward pass found no feasible control "
                           "at tank %.4g MPa (a bug: please report it)",
                           md->steps[k * md->substeps].t, x[0] * 1e-6);
        o->t = md->steps[k * md->substeps].t;
        o->mode = md->ctl[f.u].mode;
        o->gear = md->ctl[f.u].gear;
        o->mode_run = f.ran;
        o->fuel_energy = f.cost;
        o->tank_pressure = md->has_tank ? x[0] : NAN;
        o->tank_temperature = md->has_tank ? x[1] : NAN;
        o->equivalence_factor = equivalence(tab, md, k, x);
        *fuel += f.cost;
        tank = f.tank;
        vs = f.vs;
    }
    x[0] = tank.p;
    x[1] = tank.T;
    return AH_OK;
}

/* The result's description of the problem solved and of the path found. */
static void describe_result(ah_dp_result *out, const dp_model *md, const ah_dp_problem *pb,
                            const ah_sim_config *cfg, const ah_dp_options *opt,
                            ah_dp_state state, double stage, double J0, double fuel,
                            const double x[2])
{
    out->state = state;
    out->end = opt->end;
    out->levels = md->dims >= 1 ? pb->levels[0] : 1;
    out->temperature_levels = md->dims == 2 ? pb->levels[1] : 1;
    out->grid_lo = md->has_tank ? pb->lo[0] : NAN;
    out->grid_hi = md->has_tank ? pb->hi[0] : NAN;
    out->tgrid_lo = md->dims == 2 ? pb->lo[1] : NAN;
    out->tgrid_hi = md->dims == 2 ? pb->hi[1] : NAN;
    out->modes = md->modes;
    out->n_controls = md->n_controls;
    out->n_stages = md->n_stages;
    out->substeps = md->substeps;
    out->stage = stage;
    out->dt = cfg->dt;
    out->end_lo = md->has_tank ? pb->end_lo : NAN;
    out->end_hi = md->has_tank ? pb->end_hi : NAN;
    out->predicted_fuel_energy = J0;
    out->path_fuel_energy = fuel;
    out->final_tank_pressure = md->has_tank ? x[0] : NAN;
    out->final_tank_temperature = md->has_tank ? x[1] : NAN;
}

ah_status ah_dp_optimize(const ah_sim_config *cfg, const ah_dp_options *opt, ah_dp_result *out,
                         char *err, size_t errsz)
{
    ah_status st;
    double stage = 0.0;
    memset(out, 0, sizeof *out);
    if ((st = check_options(cfg, opt, &stage, err, errsz))) return st;
    dp_model md;
    ah_dp_state state;
    ah_dp_problem pb;
    if ((st = model_init(&md, cfg, opt, stage, err, errsz)) ||
        (st = choose_state(&md, opt, &state, err, errsz))) {
        model_free(&md);
        return st;
    }
    set_problem(&pb, &md, cfg, opt);
    ah_dp_table tab;
    if ((st = check_followable(&md, &pb, err, errsz)) ||
        (st = ah_dp_solve(&pb, &tab, err, errsz))) {
        model_free(&md);
        return st;
    }
    double x[2] = {cfg->tank_pressure, cfg->tank_temperature}, fuel = 0.0;
    double J0 = ah_dp_cost_to_go(&tab, 0, x);
    out->edge_min_pressure = md.has_tank ? tab.blo[0] : NAN;
    if (!AH_DP_FEASIBLE(J0))
        st = unreachable_start(&md, &pb, &tab, cfg, opt, err, errsz);
    else if (!(out->stages = calloc((size_t)md.n_stages, sizeof *out->stages)))
        st = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory for the schedule");
    else if ((st = forward_pass(&md, &tab, &pb, cfg, out, &fuel, x, err, errsz)))
        ah_dp_result_free(out);
    else
        describe_result(out, &md, &pb, cfg, opt, state, stage, J0, fuel, x);
    ah_dp_table_free(&tab);
    model_free(&md);
    return st;
}

/* ---- the schedule -------------------------------------------------------------------------- */

void ah_schedule_free(ah_schedule *s)
{
    free(s->t);
    free(s->mode);
    free(s->gear);
    memset(s, 0, sizeof *s);
}

static ah_status schedule_alloc(ah_schedule *s, size_t n, char *err, size_t errsz)
{
    memset(s, 0, sizeof *s);
    s->t = malloc((n ? n : 1) * sizeof *s->t);
    s->mode = malloc((n ? n : 1) * sizeof *s->mode);
    s->gear = malloc((n ? n : 1) * sizeof *s->gear);
    if (!s->t || !s->mode || !s->gear) {
        ah_schedule_free(s);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory for a schedule of %zu rows", n);
    }
    s->n = n;
    return AH_OK;
}

ah_status ah_schedule_from_result(const ah_dp_result *r, ah_schedule *s, char *err,
                                  size_t errsz)
{
    ah_status st = schedule_alloc(s, (size_t)r->n_stages, err, errsz);
    if (st) return st;
    for (int k = 0; k < r->n_stages; k++) {
        s->t[k] = r->stages[k].t;
        s->mode[k] = r->stages[k].mode;
        s->gear[k] = r->stages[k].gear;
    }
    return AH_OK;
}

/* The next field of a CSV line into buf; returns the position after it. */
static const char *csv_field(const char *p, const char *end, char *buf, size_t bufsz)
{
    size_t n = 0;
    while (p < end && (*p == ' ' || *p == '\t')) p++;
    while (p < end && *p != ',' && *p != '\n' && *p != '\r') {
        if (n + 1 < bufsz) buf[n++] = *p;
        p++;
    }
    while (n > 0 && (buf[n - 1] == ' ' || buf[n - 1] == '\t')) n--;
    buf[n] = '\0';
    return p;
}

ah_status ah_schedule_parse_csv(const char *text, size_t len, const char *source,
                                ah_schedule *s, char *err, size_t errsz)
{
    const char *p = text, *end = text + len;
    size_t rows = 0;
    for (size_t i = 0; i < len; i++) rows += text[i] == '\n';
    ah_status st = schedule_alloc(s, rows + 1, err, errsz);
    if (st) return st;
    int col_t = -1, col_m = -1, col_g = -1, have_header = 0, line = 0;
    size_t n = 0;
    while (p < end) {
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        if (!eol) eol = end;
        line++;
        const char *q = p;
        while (q < eol && (*q == ' ' || *q == '\t' || *q == '\r')) q++;
        if (q == eol || *q == '#') {
            p = eol + (eol < end);
            continue;
        }
        char f[3][64];
        int nf = 0, col = 0;
        char buf[64];
        int need = have_header ? 3 : 0;
        while (q <= eol && q < end + 1) {
            q = csv_field(q, eol, buf, sizeof buf);
            if (!have_header) {
                if (strcmp(buf, "time_s") == 0) col_t = col;
                else if (strcmp(buf, "mode") == 0) col_m = col;
                else if (strcmp(buf, "gear") == 0) col_g = col;
            } else {
                if (col == col_t) snprintf(f[0], sizeof f[0], "%s", buf), nf++;
                if (col == col_m) snprintf(f[1], sizeof f[1], "%s", buf), nf++;
                if (col == col_g) snprintf(f[2], sizeof f[2], "%s", buf), nf++;
            }
            col++;
            if (q >= eol || *q != ',') break;
            q++;
        }
        if (!have_header) {
            if (col_t < 0 || col_m < 0 || col_g < 0) {
                ah_schedule_free(s);
                return ah_errf(AH_ERR_PARSE, err, errsz,
                               "%s:%d: the header must name the columns time_s, mode and gear "
                               "(missing: %s)",
                               source, line,
                               col_t < 0 ? "time_s" : col_m < 0 ? "mode" : "gear");
            }
            have_header = 1;
        } else {
            char *e1, *e2;
            double t = strtod(f[0], &e1);
            long g = strtol(f[2], &e2, 10);
            ah_mode m;
            if (nf < need) {
                ah_schedule_free(s);
                return ah_errf(AH_ERR_PARSE, err, errsz, "%s:%d: a row needs time_s, mode and gear",
                               source, line);
            }
            if (e1 == f[0] || *e1 || !isfinite(t) || (n > 0 && !(t > s->t[n - 1]))) {
                ah_schedule_free(s);
                return ah_errf(AH_ERR_PARSE, err, errsz,
                               "%s:%d: time_s = '%s' is not allowed: a finite number of seconds, "
                               "increasing from row to row",
                               source, line, f[0]);
            }
            if (ah_mode_parse(f[1], &m)) {
                ah_schedule_free(s);
                return ah_errf(AH_ERR_PARSE, err, errsz,
                               "%s:%d: mode = '%s' is not a mode (off, idle, cutoff, "
                               "conventional, motor, pump, supercharge, undercharge)",
                               source, line, f[1]);
            }
            if (e2 == f[2] || *e2 || g < 1 || g > AH_MAX_GEARS) {
                ah_schedule_free(s);
                return ah_errf(AH_ERR_PARSE, err, errsz,
                               "%s:%d: gear = '%s' is not allowed: a whole number from 1 to %d",
                               source, line, f[2], AH_MAX_GEARS);
            }
            s->t[n] = t;
            s->mode[n] = m;
            s->gear[n] = (int)g;
            n++;
        }
        p = eol + (eol < end);
    }
    if (!have_header || n == 0) {
        ah_schedule_free(s);
        return ah_errf(AH_ERR_PARSE, err, errsz,
                       "%s: no schedule rows (a header time_s,mode,gear and one row per stage)",
                       source);
    }
    s->n = n;
    return AH_OK;
}

int ah_schedule_decide(const ah_schedule *s, size_t *hint, const ah_sim_input *in,
                       const ah_tank_params *tp, ah_decision *d)
{
    size_t i = hint ? *hint : 0;
    if (i >= s->n) i = 0;
    /* the entry in force: the last one starting at or before t (1 us of round-off) */
    if (s->t[i] > in->t + 1e-6) i = 0;
    while (i + 1 < s->n && s->t[i + 1] <= in->t + 1e-6) i++;
    if (hint) *hint = i;
    ah_mode m = s->mode[i];
    int g = s->gear[i];
    int guarded = 0;
    if ((m == AH_MODE_PUMP || m == AH_MODE_UNDERCHARGE) && in->tank_pressure >= tp->max_pressure) {
        m = m == AH_MODE_PUMP ? AH_MODE_CUTOFF : AH_MODE_CONVENTIONAL;
        guarded = 1;
    }
    if ((m == AH_MODE_MOTOR || m == AH_MODE_SUPERCHARGE) && in->tank_pressure <= tp->min_pressure) {
        m = AH_MODE_CONVENTIONAL;
        guarded = 1;
    }
    d->mode = m;
    d->gear = g;
    return guarded;
}

ah_status ah_schedule_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                               size_t errsz)
{
    (void)err;
    (void)errsz;
    ah_schedule_player *p = ud;
    p->guarded += ah_schedule_decide(p->schedule, &p->hint, in, p->tank, d);
    return AH_OK;
}
