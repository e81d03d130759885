/* test_energy.c — every energy category of the summary derived on its own from the time
 * series, not only the balance's residual (a closed balance does not notice joules booked in
 * the wrong category: docs/testing.md).
 *
 * Each step's expected share follows from the row (speeds, torques, forces, gear, clutch) and
 * the physics, never from the program's own sums:
 *   - the driveline's loss in closed form: (1 - eta) T w_d dt driving, (1/eta - 1) |T| w_d dt
 *     braking (eq 56 with the efficiency in the direction the power flows);
 *   - the clutch's slip energy, eq 61: T (w_e - w_d) dt while slipping;
 *   - the friction brakes: F_b v_avg dt;
 *   - the pump's recovered energy: its indicated work, (T + T_f) w_e dt, and the wheels' share
 *     F_e v_avg dt;
 *   - the fuel: its rate times dt. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ahtest.h"
#include "ahtrace.h"
#include "sim.h"
#include "units.h"

static char err[1024];

typedef struct {
    int n, cap;
    ah_sim_row *r;
} rows;

static ah_status keep_row(void *ud, const ah_sim_row *r)
{
    rows *rs = ud;
    if (rs->n == rs->cap) {
        rs->cap = rs->cap ? 2 * rs->cap : 1024;
        rs->r = realloc(rs->r, (size_t)rs->cap * sizeof *rs->r);
        if (!rs->r) return AH_ERR_NOMEM;
    }
    rs->r[rs->n++] = *r;
    return 0;
}

/* The paper's gear rule; the hybrid launches on the motor, pumps when braking, undercharges
 * below 80 % of the pressure, stops its engine at rest.  The conventional idles at rest. */
static ah_status rule_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *e, size_t n)
{
    (void)e, (void)n;
    int hybrid = *(int *)ud;
    int g = in->gear;
    if (in->engine_speed > 2500 * AH_RPM && g < 5) g++;
    else if (in->engine_speed < 1000 * AH_RPM && g > 1) g--;
    d->gear = g;
    if (in->speed < 0.01 && in->target_speed < 0.01) {
        d->mode = hybrid ? AH_MODE_OFF : AH_MODE_IDLE;
        d->gear = 1;
        return 0;
    }
    d->has_fallback = 1;
    d->fallback = AH_MODE_CONVENTIONAL;
    if (!hybrid) d->mode = AH_MODE_CONVENTIONAL;
    else if (in->force < 0) d->mode = AH_MODE_PUMP;
    else if (in->engine_speed < 1200 * AH_RPM && in->tank_pressure > 0.6e6) d->mode = AH_MODE_MOTOR;
    else if (in->soc_pressure < 0.8) d->mode = AH_MODE_UNDERCHARGE;
    else d->mode = AH_MODE_CONVENTIONAL;
    return 0;
}

/* A start from rest, a cruise, a hard and a gentle deceleration, a stop: every category. */
static ah_trace city(void)
{
    static const double t[] = {0, 3, 13, 40, 46, 60, 75, 80};
    static const double v[] = {0, 0, 50, 50, 20, 20, 0, 0}; /* km/h */
    ah_trace tr;
    ah_trace_alloc(&tr, 8, 0, NULL, 0);
    memcpy(tr.t, t, sizeof t);
    for (int i = 0; i < 8; i++) tr.v[i] = v[i] * AH_KMH;
    return tr;
}

typedef struct {
    double slip, loss, brake, brake_time, recovered, pump_wheel, fuel, effective, friction;
    double slip_time, max_force_error, max_demand_error;
    int n_exact, n_miss;
    int n_slip, n_pump, n_drive, n_engine_brake;
} expected;

/* Recomputes each category from the rows (see the file's comment). */
static expected derive(const ah_sim_config *c, const rows *rs)
{
    expected x;
    memset(&x, 0, sizeof x);
    const ah_vehicle *veh = &c->vehicle;
    const double eta = veh->driveline_efficiency;
    double t = c->trace->t[0], v = c->trace->v[0];
    for (int i = 0; i < rs->n; i++) {
        const ah_sim_row *r = &rs->r[i];
        double h = r->t - t, vavg = 0.5 * (v + r->speed), dx = vavg * h;
        double k = veh->gear_ratios[r->gear - 1] / veh->wheel_radius;
        double wd = k * vavg, T = r->engine_torque, we = r->engine_speed;
        if (r->clutch != AH_CLUTCH_OPEN) {
            /* eq 56 with the efficiency in the direction of the power */
            double fe = T >= 0.0 ? k * eta * T : k * T / eta;
            double ferr = fabs(r->force_engine - fe);
            if (ferr > x.max_force_error) x.max_force_error = ferr;
            x.loss += T >= 0.0 ? (1.0 - eta) * T * wd * h : (1.0 / eta - 1.0) * -T * wd * h;
            if (T >= 0.0) x.n_drive++;
            else x.n_engine_brake++;
        }
        if (r->clutch == AH_CLUTCH_SLIPPING) {
            x.slip += T * (we - wd) * h; /* eq 61 */
            x.slip_time += h;
            x.n_slip++;
        }
        x.brake += r->force_brake * dx;
        if (r->force_brake > 1.0) x.brake_time += h; /* the summary's "brakes on" (> 1 N) */
        if (r->mode == AH_MODE_PUMP) {
            x.recovered += -(T + r->friction_torque) * we * h; /* indicated work */
            x.pump_wheel += -r->force_engine * dx;
            x.n_pump++;
        }
        if (r->clutch != AH_CLUTCH_OPEN || r->mode == AH_MODE_IDLE) {
            double w = T * we * h;
            if (w > 0.0) x.effective += w;
            x.friction += r->friction_torque * we * h;
        }
        x.fuel += r->fuel_rate * h;
        /* a step the engine model delivers exactly gives the wheels what the driver asked
         * for, the brakes taking only what the engine could not absorb (eq 59); not at the
         * steps where the car stops within the step or stands (1 mN: the load solve's
         * tolerance, 1e-10 of the envelope's work span) */
        if (r->clutch != AH_CLUTCH_OPEN && r->fit == AH_FIT_EXACT && r->speed > 0.0 && v > 0.0) {
            double derr = fabs(r->force_engine - r->force_brake - r->force_demand);
            if (derr > x.max_demand_error) x.max_demand_error = derr;
            x.n_exact++;
        }
        if (r->fit == AH_FIT_CLAMPED_MAX && r->force_engine < r->force_demand - 1.0) x.n_miss++;
        t = r->t;
        v = r->speed;
    }
    return x;
}

static void run(ah_sim_config *c, int hybrid, rows *rs, ah_sim_summary *s)
{
    memset(rs, 0, sizeof *rs);
    int h = hybrid;
    assert_int_equal(ah_sim_run(c, rule_strategy, &h, keep_row, rs, s, err, sizeof err), AH_OK);
    /* one row per step and the initial state's before them (sim.h) */
    assert_int_equal(rs->n, s->steps + 1);
    assert_int_equal(rs->r[0].step, 0);
    assert_true(rs->r[0].t == c->trace->t[0]);
}

static void check_categories(const ah_sim_summary *s, const expected *x)
{
    double scale = s->fuel_energy > 0.0 ? s->fuel_energy : fabs(s->indicated_work);
    double tol = 1e-9 * scale;
    assert_true(x->max_force_error < 1e-9 * 1e4);
    assert_close(s->driveline_loss, x->loss, tol);
    assert_close(s->clutch_slip_energy, x->slip, tol);
    assert_close(s->clutch_slip_time, x->slip_time, 1e-9);
    assert_close(s->brake_energy, x->brake, tol);
    assert_close(s->brake_time, x->brake_time, 1e-9);
    assert_close(s->recovered_braking_energy, x->recovered, tol);
    assert_close(s->pump_wheel_energy, x->pump_wheel, tol);
    assert_close(s->fuel_mass, x->fuel, 1e-12 * s->fuel_mass + 1e-15);
    assert_close(s->effective_work, x->effective, tol);
    assert_close(s->friction_work, x->friction, tol);
    assert_true(x->n_exact > 100);
    if (!(x->max_demand_error < 1e-3)) fail_msg("demand missed by %g N", x->max_demand_error);
    assert_int_equal(s->trace_miss_steps, x->n_miss);
}

static void test_conventional_categories(void **state)
{
    (void)state;
    ah_trace tr = city();
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.charging_valve = 0;
    c.trace = &tr;
    rows rs;
    ah_sim_summary s;
    run(&c, 0, &rs, &s);
    expected x = derive(&c, &rs);
    /* the run exercises what it checks */
    assert_true(x.n_slip >= 5 && x.slip > 1e3);
    assert_true(x.n_engine_brake >= 5 && x.n_drive >= 50);
    assert_true(x.brake > 1e4);
    check_categories(&s, &x);
    free(rs.r);
    ah_trace_free(&tr);
}

static void test_hybrid_categories(void **state)
{
    (void)state;
    ah_trace tr = city();
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.tank_pressure = 1.2e6;
    c.trace = &tr;
    rows rs;
    ah_sim_summary s;
    run(&c, 1, &rs, &s);
    expected x = derive(&c, &rs);
    assert_true(x.n_pump >= 20 && x.recovered > 1e4);
    assert_true(s.time_in_mode[AH_MODE_MOTOR] > 1.0);
    check_categories(&s, &x);
    /* the pump's indicated work exceeds what the wheels gave by the friction it also beat:
     * recovered - wheel share = friction work + driveline loss in pump mode, both >= 0 */
    assert_true(s.recovered_braking_energy < s.pump_wheel_energy);
    free(rs.r);
    ah_trace_free(&tr);
}

/* The same at a time step that does not divide the cycle (80 s / 0.3 s: the last step is
 * 0.2 s) and a driveline efficiency away from the default. */
static void test_uneven_step(void **state)
{
    (void)state;
    ah_trace tr = city();
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.tank_pressure = 1.2e6;
    c.trace = &tr;
    c.dt = 0.3;
    c.vehicle.driveline_efficiency = 0.9;
    rows rs;
    ah_sim_summary s;
    run(&c, 1, &rs, &s);
    assert_int_equal(s.steps, 267); /* ceil(80 / 0.3) */
    assert_close(rs.r[rs.n - 1].t, 80.0, 1e-9);
    assert_close(rs.r[rs.n - 1].t - rs.r[rs.n - 2].t, 80.0 - 266 * 0.3, 1e-9);
    assert_close(s.duration, 80.0, 1e-12);
    expected x = derive(&c, &rs);
    check_categories(&s, &x);
    free(rs.r);
    ah_trace_free(&tr);
}

/* Charge-sustaining means |charge balance| <= 1 %: one run just inside, one outside. */
static ah_status fixed_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *e, size_t n)
{
    (void)e, (void)n;
    const double *t_switch = ud;
    d->gear = 3;
    d->mode = in->t < *t_switch ? AH_MODE_MOTOR : AH_MODE_CONVENTIONAL;
    return 0;
}

static void test_charge_sustaining_edge(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(60 * AH_KMH, 100.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.tank_pressure = 1.0e6;
    c.trace = &tr;
    /* the motor for the first t_switch seconds of a cruise, then conventional: the tank
     * loses energy, the fuel is that of the rest of the run; |balance| grows with t_switch
     * (0.25 s steps: about -0.25 % per step, 1 s gives -0.9987 %, 1.25 s -1.26 %) */
    double balance[8];
    int sustaining[8];
    for (int i = 0; i < 8; i++) {
        double ts = 0.25 * (i + 1);
        ah_sim_summary s;
        assert_int_equal(ah_sim_run(&c, fixed_strategy, &ts, NULL, NULL, &s, err, sizeof err),
                         AH_OK);
        balance[i] = s.charge_balance;
        sustaining[i] = s.charge_sustaining;
        assert_int_equal(s.charge_sustaining, fabs(s.charge_balance) <= 0.01);
    }
    /* the sweep crosses 1 % from inside to outside, within a factor of two either side */
    int inside = 0, outside = 0;
    for (int i = 0; i < 8; i++) {
        double b = fabs(balance[i]);
        if (b > 0.005 && b <= 0.01) inside += sustaining[i];
        if (b > 0.01 && b < 0.02) outside += !sustaining[i];
    }
    if (!(inside >= 1 && outside >= 1))
        fail_msg("the sweep did not straddle 1 %%: %g %g %g %g %g %g %g %g", balance[0],
                 balance[1], balance[2], balance[3], balance[4], balance[5], balance[6],
                 balance[7]);
    ah_trace_free(&tr);
}

/* ---- the power-flow columns and the by-mode splits ---------------------------------------- */

/* x within 1e-9 of scale (a round-off bound: each sum adds the same terms the summary adds,
 * once divided by the step's length and multiplied back by the difference of row times) */
static void near(const char *what, double got, double want, double scale)
{
    double tol = 1e-9 * scale + 1e-12;
    if (!(fabs(got - want) <= tol))
        fail_msg("%s: the rows give %.17g, the summary %.17g (tolerance %.3g)", what, got, want,
                 tol);
}

/* The rows' power flows (W, each an average over its step) times each step's length add up
 * to the summary's energies, sign by sign; the by-mode splits add up to the totals and equal
 * the rows' own sums by mode; the first row is the initial state with every flow zero; the
 * demanded torque is the driver's force through eq 56 and what an exact, unbraked, engaged
 * step delivers. */
static void check_flows(const ah_sim_config *c, const rows *rs, const ah_sim_summary *s)
{
    const ah_vehicle *veh = &c->vehicle;
    const ah_sim_row *r0 = &rs->r[0];
    assert_int_equal(r0->step, 0);
    assert_true(r0->t == c->trace->t[0]);
    assert_true(r0->speed == c->trace->v[0] && r0->target_speed == c->trace->v[0]);
    assert_int_equal(r0->mode, c->charging_valve ? AH_MODE_OFF : AH_MODE_IDLE);
    assert_int_equal(r0->gear, 1);
    assert_true(r0->fuel_mass == 0.0 && r0->distance == 0.0 && r0->fuel_rate == 0.0);
    const double zero[] = {r0->force_demand,     r0->force_engine,    r0->force_brake,
                           r0->torque_demand,    r0->engine_power,    r0->wheel_power,
                           r0->brake_power,      r0->clutch_slip_power, r0->driveline_loss_power,
                           r0->tank_enthalpy_rate, r0->tank_exergy_rate, r0->tank_flow, r0->accel};
    for (size_t i = 0; i < sizeof zero / sizeof zero[0]; i++)
        if (zero[i] != 0.0) fail_msg("the initial row's flow %zu is %g, not 0", i, zero[i]);
    if (c->charging_valve) {
        assert_true(r0->tank_pressure == s->tank_initial_pressure);
        assert_true(r0->tank_temperature == s->tank_initial_temperature);
    }

    double eng_pos = 0, eng_neg = 0, wh_pos = 0, wh_neg = 0, brake = 0, slip = 0, loss = 0;
    double enth = 0, enth_gross = 0, exer = 0, exer_gross = 0, fuel = 0;
    double time_m[AH_MODE_COUNT] = {0}, fuel_m[AH_MODE_COUNT] = {0}, dist_m[AH_MODE_COUNT] = {0};
    int steps_m[AH_MODE_COUNT] = {0}, n_tdem = 0;
    double max_tdem_err = 0.0;
    for (int i = 1; i < rs->n; i++) {
        const ah_sim_row *r = &rs->r[i], *p = &rs->r[i - 1];
        assert_int_equal(r->step, i);
        double h = r->t - p->t, dx = 0.5 * (p->speed + r->speed) * h;
        double e = r->engine_power * h, w = r->wheel_power * h;
        if (e > 0.0) eng_pos += e;
        else eng_neg += -e;
        if (w > 0.0) wh_pos += w;
        else wh_neg += -w;
        assert_true(r->brake_power >= 0.0);
        brake += r->brake_power * h;
        slip += r->clutch_slip_power * h;
        loss += r->driveline_loss_power * h;
        enth += r->tank_enthalpy_rate * h;
        enth_gross += fabs(r->tank_enthalpy_rate * h);
        exer += r->tank_exergy_rate * h;
        exer_gross += fabs(r->tank_exergy_rate * h);
        fuel += r->fuel_rate * h;
        time_m[r->mode] += h;
        fuel_m[r->mode] += r->fuel_rate * h * c->engine.lhv;
        dist_m[r->mode] += dx;
        steps_m[r->mode]++;
        /* eq 56 inverted for the demand: T = F r_w / (G eta) driving, F r_w eta / G braking */
        double k = veh->gear_ratios[r->gear - 1] / veh->wheel_radius, F = r->force_demand;
        double tdem = F >= 0.0 ? F / (k * veh->driveline_efficiency)
                               : F * veh->driveline_efficiency / k;
        near("torque_demand_Nm", r->torque_demand, tdem, fabs(tdem));
        if (r->clutch == AH_CLUTCH_ENGAGED && r->fit == AH_FIT_EXACT && r->force_brake == 0.0) {
            double d = fabs(r->engine_torque - r->torque_demand);
            if (d > max_tdem_err) max_tdem_err = d;
            n_tdem++;
        }
    }
    near("engine_power_W > 0", eng_pos, s->effective_work, s->effective_work);
    near("engine_power_W < 0", eng_neg, s->engine_brake_work, s->engine_brake_work);
    near("wheel_power_W > 0", wh_pos, s->wheel_positive_energy, s->wheel_positive_energy);
    near("wheel_power_W < 0", wh_neg, s->wheel_negative_energy, s->wheel_negative_energy);
    near("brake_power_W", brake, s->brake_energy, s->brake_energy);
    near("clutch_slip_power_W", slip, s->clutch_slip_energy, fabs(s->clutch_slip_energy));
    near("driveline_loss_W", loss, s->driveline_loss, fabs(s->driveline_loss));
    /* the enthalpy that flowed in is the internal energy gained plus the heat the wall lost */
    near("tank_enthalpy_rate_W", enth, s->tank_energy_change + s->tank_wall_heat,
         enth_gross + s->tank_initial_exergy);
    near("tank_exergy_rate_W", exer, s->tank_final_exergy - s->tank_initial_exergy,
         exer_gross + s->tank_initial_exergy);
    near("fuel_rate_kgps", fuel, s->fuel_mass, s->fuel_mass);
    /* the load solve's tolerance is 1e-10 of the envelope's span (some 100 N m) */
    assert_true(n_tdem > 50);
    if (!(max_tdem_err < 1e-6)) fail_msg("engine torque off the demand by %g N m", max_tdem_err);

    double tsum = 0, fsum = 0, dsum = 0;
    int nsum = 0;
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        near("time_in_mode_s", s->time_in_mode[m], time_m[m], s->duration);
        near("fuel_energy_in_mode_J", s->fuel_energy_in_mode[m], fuel_m[m], s->fuel_energy);
        near("distance_in_mode_m", s->distance_in_mode[m], dist_m[m], s->distance);
        assert_int_equal(s->steps_in_mode[m], steps_m[m]);
        tsum += s->time_in_mode[m];
        fsum += s->fuel_energy_in_mode[m];
        dsum += s->distance_in_mode[m];
        nsum += s->steps_in_mode[m];
    }
    near("the modes' times", tsum, s->duration, s->duration);
    near("the modes' fuel", fsum, s->fuel_energy, s->fuel_energy);
    near("the modes' distances", dsum, s->distance, s->distance);
    assert_int_equal(nsum, s->steps);
}

/* ---- energy by loss kind (the summary's energy_by_loss_kind_J) ---------------------------- */

/* The six kinds recomputed from the rows, each from its own physics (P dt over the steps),
 * and the stores from the states of the first and last rows:
 *   - engine_thermal: per step the fuel's energy less the indicated work (T + T_f) w_e and
 *     the enthalpy sent into the tank, both out of the engine's control volume;
 *   - engine_friction: T_f w_e dt (eq 51 as the row gives it);
 *   - tank_wall_heat: the enthalpy that flowed in less the internal energy the tank gained,
 *     U = m c_v T of the rows (eq 52);
 *   - driveline: the closed forms of derive (eq 56 loss and eq 61 slip);
 *   - friction_brakes: F_b v_avg dt;
 *   - road: Newton over each step, (F_e - F_b) dx less the kinetic energy gained (eq 55).
 * Summed with the stores they give the fuel only if the driveline's chain closes (engine
 * brake work = loss + slip + wheel work), which nothing here assumes. */
typedef struct {
    double kind[AH_LOSS_KIND_COUNT];
    double fuel, du, dke;
} loss_rows;

static loss_rows losses_from_rows(const ah_sim_config *c, const rows *rs)
{
    loss_rows L;
    memset(&L, 0, sizeof L);
    expected x = derive(c, rs);
    const double lhv = c->engine.lhv, cv = c->engine.gas.cv, m = c->vehicle.mass;
    double enth = 0.0, newton = 0.0;
    for (int i = 1; i < rs->n; i++) {
        const ah_sim_row *r = &rs->r[i], *p = &rs->r[i - 1];
        double h = r->t - p->t, dx = 0.5 * (p->speed + r->speed) * h;
        int turning = r->clutch != AH_CLUTCH_OPEN || r->mode == AH_MODE_IDLE;
        double w_ind = turning ? (r->engine_torque + r->friction_torque) * r->engine_speed : 0.0;
        double w_f = turning ? r->friction_torque * r->engine_speed : 0.0;
        L.fuel += r->fuel_rate * lhv * h;
        L.kind[AH_LOSS_ENGINE_THERMAL] += (r->fuel_rate * lhv - w_ind - r->tank_enthalpy_rate) * h;
        L.kind[AH_LOSS_ENGINE_FRICTION] += w_f * h;
        enth += r->tank_enthalpy_rate * h;
        newton += (r->force_engine - r->force_brake) * dx;
    }
    const ah_sim_row *a = &rs->r[0], *b = &rs->r[rs->n - 1];
    if (c->charging_valve)
        L.du = cv * (b->tank_mass * b->tank_temperature - a->tank_mass * a->tank_temperature);
    L.dke = 0.5 * m * (b->speed * b->speed - a->speed * a->speed);
    L.kind[AH_LOSS_TANK_WALL] = enth - L.du;
    L.kind[AH_LOSS_DRIVELINE] = x.loss + x.slip;
    L.kind[AH_LOSS_FRICTION_BRAKES] = x.brake;
    L.kind[AH_LOSS_ROAD] = newton - L.dke;
    return L;
}

/* The summary's kinds against the rows' (1e-9 of the fuel: the round-off of sums over some
 * 10^3 steps, as check_categories), and the conservation of both: kinds + dU + dKE = fuel,
 * the summary's to its own residual (plus the round-off of a different order of addition). */
static void check_loss_kinds(const ah_sim_config *c, const rows *rs, const ah_sim_summary *s)
{
    double k[AH_LOSS_KIND_COUNT];
    ah_sim_loss_kinds(s, k);
    loss_rows L = losses_from_rows(c, rs);
    double tol = 1e-9 * s->fuel_energy;
    for (int i = 0; i < AH_LOSS_KIND_COUNT; i++)
        if (!(fabs(k[i] - L.kind[i]) <= tol))
            fail_msg("%s: the summary %.17g J, the rows %.17g J", ah_loss_kind_name(i), k[i],
                     L.kind[i]);
    near("the tank's internal energy", s->tank_energy_change, L.du, s->fuel_energy);
    near("the kinetic energy", s->kinetic_energy_change, L.dke, s->fuel_energy);
    near("the fuel", s->fuel_energy, L.fuel, s->fuel_energy);
    double sum = s->tank_energy_change + s->kinetic_energy_change, sum_rows = L.du + L.dke;
    for (int i = 0; i < AH_LOSS_KIND_COUNT; i++) {
        sum += k[i];
        sum_rows += L.kind[i];
    }
    double scale = fmax(s->fuel_energy, fmax(fabs(s->indicated_work), fabs(s->tank_energy_change)));
    double resid = fabs(s->energy_balance_residual) * scale + 1e-13 * scale;
    if (!(fabs(s->fuel_energy - sum) <= resid))
        fail_msg("the kinds and stores give %.17g J, the fuel %.17g J (residual %.3g)", sum,
                 s->fuel_energy, s->energy_balance_residual);
    if (!(fabs(L.fuel - sum_rows) <= tol))
        fail_msg("from the rows: kinds and stores %.17g J, fuel %.17g J", sum_rows, L.fuel);
}

static void test_power_flows_conventional(void **state)
{
    (void)state;
    ah_trace tr = city();
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.charging_valve = 0;
    c.trace = &tr;
    rows rs;
    ah_sim_summary s;
    run(&c, 0, &rs, &s);
    /* the run has every flow the columns carry: slip, engine braking, brakes */
    assert_true(s.clutch_slip_energy > 1e3 && s.engine_brake_work > 1e3 && s.brake_energy > 1e4);
    check_flows(&c, &rs, &s);
    check_loss_kinds(&c, &rs, &s); /* the driveline kind carries both its terms here */
    free(rs.r);
    ah_trace_free(&tr);
}

/* A hybrid with a tank that loses heat through its wall, so the enthalpy flow and the
 * internal energy's change differ by the wall's heat. */
static void test_power_flows_hybrid(void **state)
{
    (void)state;
    ah_trace tr = city();
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.tank_pressure = 1.2e6;
    c.tank.wall_conductance = 5.0; /* W/K */
    c.trace = &tr;
    rows rs;
    ah_sim_summary s;
    run(&c, 1, &rs, &s);
    assert_true(fabs(s.tank_wall_heat) > 1.0);
    assert_true(s.time_in_mode[AH_MODE_PUMP] > 1.0 && s.time_in_mode[AH_MODE_MOTOR] > 1.0);
    check_flows(&c, &rs, &s);
    /* every loss kind is booked, the wall's too */
    double k[AH_LOSS_KIND_COUNT];
    ah_sim_loss_kinds(&s, k);
    for (int i = 0; i < AH_LOSS_KIND_COUNT; i++)
        if (!(fabs(k[i]) > 1.0)) fail_msg("%s is %g J", ah_loss_kind_name(i), k[i]);
    check_loss_kinds(&c, &rs, &s);
    free(rs.r);
    ah_trace_free(&tr);
}

/* The by-mode split of a tiny case, derived by hand: 1 s at rest at 0.1 s steps, the engine
 * off for the first four steps and idling for the other six; then 10 s at a steady 10 m/s in
 * conventional mode. */
static ah_status off_then_idle(void *ud, const ah_sim_input *in, ah_decision *d, char *e,
                               size_t n)
{
    (void)ud, (void)e, (void)n;
    d->gear = 1;
    d->mode = in->step < 4 ? AH_MODE_OFF : AH_MODE_IDLE;
    return 0;
}

static ah_status cruise(void *ud, const ah_sim_input *in, ah_decision *d, char *e, size_t n)
{
    (void)ud, (void)in, (void)e, (void)n;
    d->gear = 3;
    d->mode = AH_MODE_CONVENTIONAL;
    return 0;
}

static void test_by_mode_by_hand(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(0.0, 1.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    ah_sim_summary s;
    rows rs = {0, 0, NULL};
    assert_int_equal(ah_sim_run(&c, off_then_idle, NULL, keep_row, &rs, &s, err, sizeof err),
                     AH_OK);
    assert_int_equal(s.steps, 10);
    assert_int_equal(rs.n, 11); /* t = 0, 0.1, ..., 1 */
    assert_int_equal(s.steps_in_mode[AH_MODE_OFF], 4);
    assert_int_equal(s.steps_in_mode[AH_MODE_IDLE], 6);
    assert_close(s.time_in_mode[AH_MODE_OFF], 0.4, 1e-12);
    assert_close(s.time_in_mode[AH_MODE_IDLE], 0.6, 1e-12);
    /* an engine that is off burns nothing: the idle steps burn all of it */
    assert_true(s.fuel_energy_in_mode[AH_MODE_OFF] == 0.0);
    assert_true(s.fuel_energy > 0.0);
    assert_close(s.fuel_energy_in_mode[AH_MODE_IDLE], s.fuel_energy, 1e-12 * s.fuel_energy);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        assert_true(s.distance_in_mode[m] == 0.0);
        if (m != AH_MODE_OFF && m != AH_MODE_IDLE)
            assert_true(s.time_in_mode[m] == 0.0 && s.steps_in_mode[m] == 0 &&
                        s.fuel_energy_in_mode[m] == 0.0);
    }
    /* the rows: the initial state off, four rows off ending at 0.1 ... 0.4 s, six idle */
    assert_true(rs.r[0].t == 0.0);
    assert_int_equal(rs.r[0].mode, AH_MODE_OFF);
    for (int i = 1; i <= 10; i++) {
        assert_close(rs.r[i].t, 0.1 * i, 1e-12);
        assert_int_equal(rs.r[i].mode, i <= 4 ? AH_MODE_OFF : AH_MODE_IDLE);
    }
    free(rs.r);

    /* 10 m/s for 10 s: 100 m, 10 s, 100 steps, all the fuel, all in conventional mode */
    tr.t[1] = 10.0;
    tr.v[0] = tr.v[1] = 10.0;
    c.charging_valve = 0;
    assert_int_equal(ah_sim_run(&c, cruise, NULL, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_int_equal(s.steps_in_mode[AH_MODE_CONVENTIONAL], 100);
    assert_close(s.time_in_mode[AH_MODE_CONVENTIONAL], 10.0, 1e-12);
    assert_close(s.distance_in_mode[AH_MODE_CONVENTIONAL], 100.0, 1e-6);
    assert_close(s.fuel_energy_in_mode[AH_MODE_CONVENTIONAL], s.fuel_energy,
                 1e-12 * s.fuel_energy);
    ah_trace_free(&tr);
}

/* By hand: 10 m/s for 10 s in third gear on the flat, a conventional engine.  No brakes, no
 * tank, no kinetic energy gained; the road takes (m g k_r + rho A C_x v^2 / 2) 100 m (eqs
 * 57-58), the driveline (1/eta - 1) of that (eq 56), the friction T_f w_e 10 s with T_f from
 * eq 51 at w_e = v G_3 / r_w, and the engine's heat the rest of the rows' fuel. */
static void test_loss_kinds_by_hand(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(10.0, 10.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.charging_valve = 0;
    c.trace = &tr;
    ah_sim_summary s;
    rows rs = {0, 0, NULL};
    assert_int_equal(ah_sim_run(&c, cruise, NULL, keep_row, &rs, &s, err, sizeof err), AH_OK);
    const ah_vehicle *v = &c.vehicle;
    const ah_engine *e = &c.engine;
    double road = (v->mass * v->gravity * v->rolling_coefficient +
                   0.5 * v->air_density * v->frontal_area * v->drag_coefficient * 100.0) *
                  100.0;
    double eta = v->driveline_efficiency;
    double we = 10.0 * v->gear_ratios[2] / v->wheel_radius, n = we / (1000 * AH_RPM);
    double tf = 1e5 * (e->fmep_a + e->fmep_b * n + e->fmep_c * n * n) * e->displacement /
                (4.0 * AH_PI);
    double fric = tf * we * 10.0;
    double fuel = 0.0;
    for (int i = 1; i < rs.n; i++) fuel += rs.r[i].fuel_rate * e->lhv * (rs.r[i].t - rs.r[i - 1].t);
    double k[AH_LOSS_KIND_COUNT];
    ah_sim_loss_kinds(&s, k);
    /* 1e-6 relative: the driver's dead-beat feedback holds the speed to round-off, and the
     * load solve meets the torque to 1e-10 of its span */
    assert_close(k[AH_LOSS_ROAD], road, 1e-6 * road);
    assert_close(k[AH_LOSS_DRIVELINE], road * (1.0 / eta - 1.0), 1e-6 * road);
    assert_close(k[AH_LOSS_ENGINE_FRICTION], fric, 1e-6 * fric);
    assert_close(k[AH_LOSS_ENGINE_THERMAL], fuel - road / eta - fric, 1e-6 * fuel);
    assert_true(k[AH_LOSS_FRICTION_BRAKES] == 0.0 && k[AH_LOSS_TANK_WALL] == 0.0);
    assert_true(fabs(s.kinetic_energy_change) < 1e-6);
    /* about 11 kJ of road work from about 120 kJ of fuel: a part-load engine */
    assert_true(road > 1.0e4 && road < 1.2e4 && fuel > 5 * road);
    check_loss_kinds(&c, &rs, &s);
    free(rs.r);
    ah_trace_free(&tr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_conventional_categories),
        cmocka_unit_test(test_hybrid_categories),
        cmocka_unit_test(test_uneven_step),
        cmocka_unit_test(test_charge_sustaining_edge),
        cmocka_unit_test(test_power_flows_conventional),
        cmocka_unit_test(test_power_flows_hybrid),
        cmocka_unit_test(test_by_mode_by_hand),
        cmocka_unit_test(test_loss_kinds_by_hand),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
