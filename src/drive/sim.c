/* sim.c — the step loop and the energy accounting (see sim.h; paper sections 4-5). */
#include "sim.h"

#include <math.h>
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
    c->dt = 0.1;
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

typedef struct {
    const ah_sim_config *cfg;
    const ah_engine *e;
    ah_load_model lm;
    ah_tank tank;
} run_ctx;

/* a <- (1 - f) a + f b for every per-cycle quantity: a fraction f of the cycles run as b. */
static void op_blend(ah_operating_point *a, const ah_operating_point *b, double f)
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
    MIX(intake_mass);
    MIX(intake_enthalpy);
    MIX(exhaust_mass);
    MIX(exhaust_enthalpy);
#undef MIX
    if (b->peak_pressure > a->peak_pressure) a->peak_pressure = b->peak_pressure;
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
        st = ah_load_solve(&rc->lm, m, o->omega, tk, tdem, &o->op, why, whysz);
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
                op_blend(&o->op, &cut, f);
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

/* Every number of the summary must be finite, except the ratios that have no value when their
 * denominator is zero (efficiency, charge balance, L/100 km, corrected fuel: NaN, written as
 * null), which must still not be infinite.  Returns 0 and names the first bad field. */
static int finite_summary(const ah_sim_summary *s, const char **bad)
{
#define CHK(f)                                                                              \
    if (!isfinite(s->f)) {                                                                 \
        *bad = #f;                                                                         \
        return 0;                                                                          \
    }
#define CHK_OR_NAN(f)                                                                       \
    if (isinf(s->f)) {                                                                     \
        *bad = #f;                                                                         \
        return 0;                                                                          \
    }
    CHK(duration) CHK(distance) CHK(fuel_mass) CHK(fuel_energy) CHK(effective_work)
    CHK(engine_brake_work) CHK(indicated_work) CHK(friction_work) CHK(wheel_positive_energy)
    CHK(wheel_negative_energy) CHK(brake_energy) CHK(clutch_slip_energy) CHK(driveline_loss)
    CHK(rolling_energy) CHK(aero_energy) CHK(grade_energy) CHK(kinetic_energy_change)
    CHK(exhaust_energy) CHK(combustion_loss) CHK(tank_energy_change) CHK(tank_wall_heat)
    CHK(recovered_braking_energy) CHK(pump_wheel_energy) CHK(energy_balance_residual)
    CHK(clutch_slip_time) CHK(brake_time) CHK(trace_miss_time) CHK(max_speed_error)
    CHK(tank_initial_pressure) CHK(tank_final_pressure) CHK(tank_initial_temperature)
    CHK(tank_final_temperature) CHK(tank_initial_mass) CHK(tank_final_mass)
    CHK(tank_min_pressure) CHK(tank_max_pressure) CHK(tank_initial_exergy)
    CHK(tank_final_exergy) CHK(tank_mass_in) CHK(tank_mass_out)
    CHK_OR_NAN(efficiency) CHK_OR_NAN(charge_balance) CHK_OR_NAN(corrected_fuel_energy)
    CHK_OR_NAN(fuel_consumption_l100km)
#undef CHK
#undef CHK_OR_NAN
    for (int m = 0; m < AH_MODE_COUNT; m++)
        if (!isfinite(s->time_in_mode[m])) {
            *bad = "time_in_mode";
            return 0;
        }
    return 1;
}

#ifndef NDEBUG
/* Debug builds check the step's state before anything is written: the first non-finite
 * quantity stops the run with its name and the time. */
static ah_status check_step(double t, const double *x, const char *const *names, int n,
                            const ah_sim_summary *sum, char *err, size_t errsz)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return ah_errf(AH_ERR_NUMERIC, err, errsz,
                           "at t = %.3f s the step produced a non-finite %s (%g)", t, names[i],
                           x[i]);
    const char *bad;
    if (!finite_summary(sum, &bad))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "at t = %.3f s the step made the summary's %s non-finite", t, bad);
    return AH_OK;
}
#endif

ah_status ah_sim_run(const ah_sim_config *cfg, ah_strategy_fn strategy, void *sud,
                     ah_row_fn row, void *rud, ah_sim_summary *sum, char *err, size_t errsz)
{
    ah_status st;
    char why[4096]; /* a strategy's traceback fits */
    run_ctx rc;
    memset(sum, 0, sizeof *sum);
    sum->corrected_fuel_energy = NAN;

    ah_engine eng = cfg->engine;
    if ((st = ah_engine_init(&eng, err, errsz))) return st;
    rc.cfg = cfg;
    rc.e = &eng;
    ah_load_model_init(&rc.lm, &eng);
    const ah_vehicle *veh = &cfg->vehicle;
    if ((st = ah_vehicle_check(veh, err, errsz))) return st;
    if ((st = ah_driveline_check(&cfg->driveline, err, errsz))) return st;
    if (!cfg->trace) return ah_errf(AH_ERR_RANGE, err, errsz, "no driving cycle was given");
    if ((st = ah_trace_check(cfg->trace, "cycle", err, errsz))) return st;
    if (!(cfg->dt > 0.0) || !isfinite(cfg->dt))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "dt = %g s is not allowed: the time step must be positive", cfg->dt);
    const ah_gas *g = &eng.gas;
    ah_tank_params tp = cfg->tank;
    if (cfg->charging_valve) {
        if ((st = ah_tank_params_check(&tp, err, errsz))) return st;
        if ((st = ah_tank_init(&rc.tank, &tp, g, cfg->tank_pressure, cfg->tank_temperature, err,
                               errsz)))
            return st;
    } else {
        /* no tank: a nominal one that nothing touches keeps the bookkeeping uniform */
        tp.volume = 1.0;
        tp.max_pressure = 2.0 * eng.intake_pressure;
        tp.min_pressure = 0.5 * eng.intake_pressure;
        tp.wall_conductance = 0.0;
        if (!(tp.ambient_temperature > 0.0)) tp.ambient_temperature = eng.intake_temperature;
        ah_tank_init(&rc.tank, &tp, g, eng.intake_pressure, tp.ambient_temperature, NULL, 0);
    }
    double p0 = cfg->ambient_pressure > 0.0 ? cfg->ambient_pressure : eng.intake_pressure;
    /* the exergy of a full tank at ambient temperature, once: the per-step SOC divides by it */
    ah_tank full;
    ah_tank_init(&full, &tp, g, tp.max_pressure, tp.ambient_temperature, NULL, 0);
    const double x_full = ah_tank_exergy(&full, g, p0, tp.ambient_temperature);

    const ah_trace *tr = cfg->trace;
    double t = tr->t[0], t_end = tr->t[tr->n - 1];
    double duration = t_end - t;
    long nsteps = (long)ceil(duration / cfg->dt - 1e-9);
    if (nsteps < 1) nsteps = 1;
    size_t hint = 0, hint1 = 0, hintg = 0;
    double v = ah_trace_speed(tr, t, &hint);
    int gear = 1;
    ah_mode mode = cfg->charging_valve ? AH_MODE_OFF : AH_MODE_IDLE;
    ah_clutch clutch = AH_CLUTCH_OPEN;
    ah_driver drv = {0.0};
    double U0 = ah_tank_energy(&rc.tank, g);
    int braking = 0;
    double m_tot = veh->mass;

    sum->tank_initial_pressure = sum->tank_min_pressure = sum->tank_max_pressure = rc.tank.p;
    sum->tank_initial_temperature = rc.tank.T;
    sum->tank_initial_mass = rc.tank.m;
    sum->tank_initial_exergy = ah_tank_exergy(&rc.tank, g, p0, tp.ambient_temperature);

    const double t0 = t;
    sum->has_tank = cfg->charging_valve;
    for (long k = 0; k < nsteps; k++) {
        /* times from the step count, not a running sum, so they do not drift */
        t = t0 + (double)k * cfg->dt;
        double h = (k == nsteps - 1) ? t_end - t : cfg->dt;
        if (h <= 0.0) break;
        double v0t = ah_trace_speed(tr, t, &hint);
        double v1t = ah_trace_speed(tr, t + h, &hint1);
        double grade = tr->grade ? ah_trace_grade(tr, t + 0.5 * h, &hintg) : 0.0;
        double fdem = ah_driver_force(&cfg->driver, &drv, veh, h, v, v0t, v1t, grade);

        ah_sim_input in;
        in.step = (int)k;
        in.t = t;
        in.dt = h;
        in.speed = v;
        in.target_speed = v1t;
        in.target_accel = (v1t - v0t) / h;
        in.grade = grade;
        in.force = fdem;
        in.power = fdem * v;
        in.gear = gear;
        in.engine_speed = ah_driveline_speed(veh, gear, v);
        in.mode = mode;
        in.clutch = clutch;
        in.tank_pressure = rc.tank.p;
        in.tank_temperature = rc.tank.T;
        in.tank_mass = rc.tank.m;
        in.soc = ah_tank_soc_mass(&rc.tank, &tp, g);
        in.soc_pressure = ah_tank_soc_pressure(&rc.tank, &tp);
        in.soc_exergy = ah_tank_exergy(&rc.tank, g, p0, tp.ambient_temperature) / x_full;
        in.distance = sum->distance;
        in.fuel_mass = sum->fuel_mass;

        ah_decision d;
        memset(&d, 0, sizeof d);
        d.mode = mode;
        d.gear = gear;
        if (strategy(sud, &in, &d, why, sizeof why))
            return ah_errf(AH_ERR_SCRIPT, err, errsz, "at t = %.3f s the strategy failed: %s",
                           t, why);
        if (d.mode < 0 || d.mode >= AH_MODE_COUNT)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "at t = %.3f s the strategy asked for mode %d, which does not exist",
                           t, (int)d.mode);
        if (d.gear < 1 || d.gear > veh->n_gears)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "at t = %.3f s the strategy asked for gear %d: gears 1 to %d exist",
                           t, d.gear, veh->n_gears);
        gear = d.gear;

        engine_out eo;
        st = engine_mode(&rc, d.mode, gear, v, fdem, &d, &eo, why, sizeof why);
        int fell_back = 0;
        if ((st == AH_ERR_UNREACHABLE || st == AH_ERR_PEAK ||
             (st == AH_OK && eo.op.fit != AH_FIT_EXACT)) &&
            d.has_fallback && d.fallback != d.mode) {
            ah_decision d2 = d;
            d2.has_controls = 0;
            engine_out eo2;
            char why2[4096];
            ah_status st2 = engine_mode(&rc, d.fallback, gear, v, fdem, &d2, &eo2, why2,
                                        sizeof why2);
            if (st2 == AH_OK) {
                eo = eo2;
                st = AH_OK;
                fell_back = 1;
            } else if (st) {
                return ah_errf(st2, err, errsz,
                               "at t = %.3f s neither mode '%s' (%s) nor its fallback '%s' (%s) "
                               "can run",
                               t, ah_mode_name(d.mode), why, ah_mode_name(d.fallback), why2);
            }
        }
        if (st)
            return ah_errf(st, err, errsz,
                           "at t = %.3f s the strategy asked for mode '%s' in gear %d, which "
                           "cannot run: %s (give the decision a fallback mode)",
                           t, ah_mode_name(d.mode), gear, why);
        if (d.strict && eo.op.fit != AH_FIT_EXACT)
            return ah_errf(AH_ERR_UNREACHABLE, err, errsz,
                           "at t = %.3f s mode '%s' cannot deliver %.2f N m (strict decision)",
                           t, ah_mode_name(eo.mode), ah_driveline_torque(veh, gear, fdem));
        if (fell_back) sum->fallback_steps++;
        if (eo.op.fit != AH_FIT_EXACT) sum->clamped_steps++;

        /* ---- forces and the vehicle (eqs 55-59) ---- */
        const ah_operating_point *op = &eo.op;
        double fe = eo.clutch == AH_CLUTCH_OPEN ? 0.0 : ah_driveline_force(veh, gear, op->torque);
        double fr = ah_vehicle_rolling_force(veh, grade);
        double fa = ah_vehicle_aero_force(veh, v);
        double fg = ah_vehicle_grade_force(veh, grade);
        double fb = fe > fdem ? fe - fdem : 0.0; /* eq 59: only what the engine cannot absorb */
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
        double vavg = 0.5 * (v + v1);
        double dx = vavg * h;

        /* ---- the engine's energy over the step ---- */
        double omega_d = ah_driveline_speed(veh, gear, vavg);
        double omega_e = eo.clutch == AH_CLUTCH_ENGAGED ? omega_d : eo.omega;
        double ncyc = op->revolutions > 0 ? omega_e * h / (2.0 * AH_PI * op->revolutions) : 0.0;
        double w_ind = op->work * ncyc;
        double w_fric = op->friction_torque * omega_e * h;
        double w_brake = w_ind - w_fric;
        double input = 0.0, slip = 0.0;
        if (eo.clutch == AH_CLUTCH_ENGAGED) input = w_brake;
        if (eo.clutch == AH_CLUTCH_SLIPPING) {
            input = op->torque * omega_d * h;
            slip = w_brake - input; /* eq 61: T |w_e - w_d| dt */
        }
        double wheel = fe * dx;
        double loss = input - wheel;
        double fuel = op->fuel * ncyc;
        double heat = op->heat * ncyc;
        double tdm = op->tank_mass * ncyc, tdh = op->tank_enthalpy * ncyc;

        double Ubefore = ah_tank_energy(&rc.tank, g);
        if (cfg->charging_valve && (tdm != 0.0 || tdh != 0.0)) {
            if ((st = ah_tank_exchange(&rc.tank, &tp, g, tdm, tdh, why, sizeof why)))
                return ah_errf(st, err, errsz, "at t = %.3f s in mode '%s': %s", t,
                               ah_mode_name(eo.mode), why);
        }
        double qwall = cfg->charging_valve ? ah_tank_wall_heat(&rc.tank, &tp, g, h) : 0.0;
        double Uafter = ah_tank_energy(&rc.tank, g);

        /* ---- accounting ---- */
        sum->steps++;
        sum->distance += dx;
        sum->fuel_mass += fuel;
        sum->fuel_energy += fuel * eng.lhv;
        sum->combustion_loss += fuel * eng.lhv - heat;
        sum->indicated_work += w_ind;
        sum->friction_work += w_fric;
        if (w_brake > 0.0) sum->effective_work += w_brake;
        else sum->engine_brake_work += -w_brake;
        if (wheel > 0.0) sum->wheel_positive_energy += wheel;
        else sum->wheel_negative_energy += -wheel;
        sum->brake_energy += fb * dx;
        sum->clutch_slip_energy += slip;
        sum->driveline_loss += loss;
        sum->rolling_energy += fr * dx;
        sum->aero_energy += fa * dx;
        sum->grade_energy += fg * dx;
        sum->kinetic_energy_change += 0.5 * m_tot * (v1 * v1 - v * v);
        sum->exhaust_energy += (op->exhaust_enthalpy - op->intake_enthalpy) * ncyc;
        sum->tank_energy_change += Uafter - Ubefore;
        sum->tank_wall_heat += qwall;
        if (tdm > 0.0) sum->tank_mass_in += tdm;
        else sum->tank_mass_out += -tdm;
        if (eo.mode == AH_MODE_PUMP) {
            sum->recovered_braking_energy += -w_ind;
            sum->pump_wheel_energy += -wheel;
        }
        sum->time_in_mode[eo.mode] += h;
        if (eo.clutch == AH_CLUTCH_SLIPPING) sum->clutch_slip_time += h;
        int brakes_on = fb > 1.0; /* N: below this the brakes are only rounding */
        if (brakes_on) {
            sum->brake_time += h;
            if (!braking) sum->brake_events++;
        }
        braking = brakes_on;
        int miss = op->fit == AH_FIT_CLAMPED_MAX && fe < fdem - 1.0;
        if (miss) {
            sum->trace_miss_steps++;
            sum->trace_miss_time += h;
        }
        if (omega_e > eng.max_speed) sum->over_rev_steps++;
        double serr = fabs(v1 - v1t);
        if (serr > sum->max_speed_error) sum->max_speed_error = serr;
        if (rc.tank.p < sum->tank_min_pressure) sum->tank_min_pressure = rc.tank.p;
        if (rc.tank.p > sum->tank_max_pressure) sum->tank_max_pressure = rc.tank.p;

#ifndef NDEBUG
        {
            static const char *const names[] = {
                "speed", "acceleration", "engine force", "brake force", "rolling force",
                "aerodynamic force", "grade force", "engine speed", "engine torque",
                "friction torque", "fuel", "tank mass flow", "tank enthalpy flow",
                "tank pressure", "tank temperature", "tank mass"};
            const double x[] = {v1,          acc,       fe,        fb,     fr,  fa,
                                fg,          omega_e,   op->torque, op->friction_torque,
                                fuel,        tdm,       tdh,       rc.tank.p,
                                rc.tank.T,   rc.tank.m};
            if ((st = check_step(t + h, x, names, (int)(sizeof x / sizeof x[0]), sum, err,
                                 errsz)))
                return st;
        }
#endif
        if (row) {
            ah_sim_row r;
            r.step = (int)k;
            r.t = t + h;
            r.target_speed = v1t;
            r.speed = v1;
            r.accel = acc;
            r.force_demand = fdem;
            r.force_engine = fe;
            r.force_brake = fb;
            r.engine_speed = omega_e;
            r.engine_torque = op->torque;
            r.friction_torque = op->friction_torque;
            r.gear = gear;
            r.mode = eo.mode;
            r.requested = d.mode;
            r.clutch = eo.clutch;
            r.fit = op->fit;
            r.fuel_rate = fuel / h;
            r.fuel_mass = sum->fuel_mass;
            r.tank_pressure = rc.tank.p;
            r.tank_temperature = rc.tank.T;
            r.tank_mass = rc.tank.m;
            r.tank_flow = tdm / h;
            r.soc = ah_tank_soc_mass(&rc.tank, &tp, g);
            r.distance = sum->distance;
            r.intake_pressure = ah_mode_get(eo.mode)->throttled || eo.mode == AH_MODE_IDLE
                                    ? op->controls.intake_pressure
                                    : NAN;
            r.charging_close = op->controls.charging_close;
            r.peak_pressure = op->peak_pressure;
            if (row(rud, &r))
                return ah_errf(AH_ERR_IO, err, errsz,
                               "at t = %.3f s the time series could not be written", t + h);
        }

        v = v1;
        mode = eo.mode;
        clutch = eo.clutch;
    }
    t = t_end;

    sum->duration = duration;
    sum->tank_final_pressure = rc.tank.p;
    sum->tank_final_temperature = rc.tank.T;
    sum->tank_final_mass = rc.tank.m;
    sum->tank_final_exergy = ah_tank_exergy(&rc.tank, g, p0, tp.ambient_temperature);
    (void)U0;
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
    sum->charge_sustaining =
        !cfg->charging_valve || (isfinite(sum->charge_balance) && fabs(sum->charge_balance) <= 0.01);
    sum->fuel_consumption_l100km =
        sum->distance > 0.0 ? sum->fuel_mass / AH_FUEL_DENSITY * 1e3 / (sum->distance / 1e5)
                            : NAN;
    const char *bad;
    if (!finite_summary(sum, &bad))
        return ah_errf(AH_ERR_NUMERIC, err, errsz,
                       "the run produced a non-finite %s by its end (t = %.3f s)", bad, t);
    return AH_OK;
}
