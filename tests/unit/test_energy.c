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
#include <stdlib.h>
#include <string.h>

#include "ahtest.h"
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
    assert_int_equal(rs->n, s->steps);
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
    ah_trace tr;
    ah_trace_alloc(&tr, 2, 0, NULL, 0);
    tr.t[0] = 0.0;
    tr.t[1] = 100.0;
    tr.v[0] = tr.v[1] = 60 * AH_KMH;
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_conventional_categories),
        cmocka_unit_test(test_hybrid_categories),
        cmocka_unit_test(test_uneven_step),
        cmocka_unit_test(test_charge_sustaining_edge),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
