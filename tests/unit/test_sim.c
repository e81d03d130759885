/* test_sim.c — the drive simulation (eqs 55-61) against closed forms: road load at constant
 * speed, a coast-down, energy and mass conservation over whole runs, time-step convergence. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ahtest.h"
#include "ahtrace.h"
#include "sim.h"
#include "units.h"

static char err[1024];

/* Fixed mode and gear. */
typedef struct {
    ah_mode mode;
    int gear;
} fixed;

static ah_status fixed_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *e, size_t n)
{
    (void)in, (void)e, (void)n;
    const fixed *f = ud;
    d->mode = f->mode;
    d->gear = f->gear;
    return AH_OK;
}

/* The paper's gear rule with a conventional or simple hybrid mode choice. */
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
        return AH_OK;
    }
    d->has_fallback = 1;
    d->fallback = AH_MODE_CONVENTIONAL;
    if (!hybrid) d->mode = AH_MODE_CONVENTIONAL;
    else if (in->force < 0) d->mode = AH_MODE_PUMP;
    else if (in->engine_speed < 1200 * AH_RPM && in->tank_pressure > 0.6e6) d->mode = AH_MODE_MOTOR;
    else if (in->soc_pressure < 0.8) d->mode = AH_MODE_UNDERCHARGE;
    else d->mode = AH_MODE_CONVENTIONAL;
    return AH_OK;
}

static void test_cruise_road_load(void **state)
{
    (void)state;
    /* at a constant 20 m/s the wheels deliver (F_r + F_a) per metre (eqs 57, 58) */
    ah_trace tr = ah_test_flat(20.0, 100.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    c.dt = 0.1;
    fixed f = {AH_MODE_CONVENTIONAL, 4};
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    double fr = 800 * 9.81 * 0.00863, fa = 0.5 * 1.293 * 2.06 * 0.312 * 400.0;
    assert_rel(s.distance, 2000.0, 1e-12);
    assert_rel(s.wheel_positive_energy, (fr + fa) * 2000.0, 1e-9);
    /* and the engine gave that through eta_d = 0.8 */
    assert_rel(s.effective_work, (fr + fa) * 2000.0 / 0.8, 1e-9);
    assert_close(s.max_speed_error, 0.0, 1e-9);
    assert_close(s.energy_balance_residual, 0.0, 1e-9);
    ah_trace_free(&tr);
}

static void test_coast_down_closed_form(void **state)
{
    (void)state;
    /* engine off, the trace held at 100 km/h: nothing drives the car and the brakes never
     * act, so m dv/dt = -(F_r + c v^2), whose solution is
     * v(t) = sqrt(F_r/c) tan(atan(v0 sqrt(c/F_r)) - sqrt(F_r c) t / m). */
    double v0 = 100.0 / 3.6, m = 800.0;
    ah_trace tr = ah_test_flat(v0, 60.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    c.dt = 0.01;
    fixed f = {AH_MODE_OFF, 5};
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    double fr = m * 9.81 * 0.00863, cc = 0.5 * 1.293 * 2.06 * 0.312;
    double a = sqrt(fr / cc), b = sqrt(fr * cc) / m;
    double t = 60.0;
    double vexp = a * tan(atan(v0 / a) - b * t);
    /* the final speed, from the speed error against the flat trace */
    double vend = v0 - s.max_speed_error;
    /* forward Euler at dt = 0.01 s: error ~ dt/2 * |dv/dt| ~ 2e-3 m/s at most */
    assert_close(vend, vexp, 5e-3);
    /* distance: the integral of v, ln(cos(...)) closed form */
    double dexp = (m / cc) * log(cos(atan(v0 / a) - b * t) / cos(atan(v0 / a)));
    assert_rel(s.distance, dexp, 1e-3);
    assert_true(s.brake_energy == 0.0);
    assert_true(s.fuel_mass == 0.0);
    /* the kinetic energy lost is all road load */
    assert_rel(-s.kinetic_energy_change, s.rolling_energy + s.aero_energy, 1e-9);
    /* every step the wheels got nothing of the positive demand: all 6000 are misses (issue
     * 13: a mode that cannot drive is a miss whoever chose it) */
    assert_int_equal(s.trace_miss_steps, 6000);
    assert_false(s.trace_followed);
    ah_trace_free(&tr);
}

static ah_trace nedc_like(void)
{
    /* a hand-made urban trip with a grade: 0 -> 50 km/h, cruise uphill, brake hard */
    static const double t[] = {0, 5, 15, 40, 45, 60, 70, 75};
    static const double v[] = {0, 0, 13.9, 13.9, 13.9, 13.9, 0, 0};
    static const double gr[] = {0, 0, 0.03, 0.03, -0.04, -0.04, 0, 0};
    ah_trace tr;
    ah_trace_alloc(&tr, 8, 1, NULL, 0);
    for (int i = 0; i < 8; i++) {
        tr.t[i] = t[i];
        tr.v[i] = v[i];
        tr.grade[i] = gr[i];
    }
    return tr;
}

static void test_energy_and_mass_conservation(void **state)
{
    (void)state;
    ah_trace tr = nedc_like();
    for (int hybrid = 0; hybrid < 2; hybrid++)
        for (int k = 0; k < 3; k++) {
            ah_sim_config c;
            ah_sim_config_defaults(&c);
            c.trace = &tr;
            c.charging_valve = hybrid;
            c.dt = k == 0 ? 0.5 : k == 1 ? 0.1 : 0.01;
            c.tank.wall_conductance = k == 2 ? 3.0 : 0.0;
            ah_sim_summary s;
            ah_status rc = ah_sim_run(&c, rule_strategy, &hybrid, NULL, NULL, &s, err, sizeof err);
            if (rc) fail_msg("%s", err);
            if (!(fabs(s.energy_balance_residual) < 1e-9))
                fail_msg("hybrid %d dt %g: energy residual %g", hybrid, c.dt,
                         s.energy_balance_residual);
            /* the tank's mass is what went in minus what came out */
            assert_close(s.tank_final_mass, s.tank_initial_mass + s.tank_mass_in - s.tank_mass_out,
                         1e-12 * s.tank_initial_mass);
            if (hybrid) assert_true(s.tank_mass_in > 0 && s.tank_mass_out > 0);
        }
    ah_trace_free(&tr);
}

static void test_grade_potential_energy(void **state)
{
    (void)state;
    /* climbing h = grade/sqrt(1+grade^2) * distance at constant speed stores m g h */
    ah_trace tr = ah_test_flat(10.0, 50.0);
    tr.grade = calloc(2, sizeof(double));
    tr.grade[0] = tr.grade[1] = 0.05;
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    fixed f = {AH_MODE_CONVENTIONAL, 3};
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_rel(s.grade_energy, 800 * 9.81 * 0.05 / sqrt(1.0025) * 500.0, 1e-9);
    ah_trace_free(&tr);
}

static void test_idle_and_clutch_slip(void **state)
{
    (void)state;
    /* a conventional start from rest: below 1000 rpm in first the clutch slips, the slip
     * power of eq 61 is T (w_e - w_d); standing still the engine idles on fuel */
    static const double t[] = {0, 10, 14, 20};
    static const double v[] = {0, 0, 15 / 3.6, 15 / 3.6};
    ah_trace tr;
    ah_trace_alloc(&tr, 4, 0, NULL, 0);
    memcpy(tr.t, t, sizeof t);
    memcpy(tr.v, v, sizeof v);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.charging_valve = 0;
    c.trace = &tr;
    int hybrid = 0;
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, rule_strategy, &hybrid, NULL, NULL, &s, err, sizeof err),
                     AH_OK);
    assert_close(s.time_in_mode[AH_MODE_IDLE], 10.0, 1e-9);
    assert_true(s.clutch_slip_time > 0.5 && s.clutch_slip_energy > 0.0);
    assert_true(s.fuel_mass > 0.0);
    assert_close(s.max_speed_error, 0.0, 1e-9);
    ah_trace_free(&tr);
}

static void test_errors_name_time(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(10.0, 10.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    fixed f = {AH_MODE_CONVENTIONAL, 9};
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err),
                     AH_ERR_RANGE);
    assert_non_null(strstr(err, "gear 9"));
    assert_non_null(strstr(err, "at t = 0.000 s"));
    c.charging_valve = 0;
    f.mode = AH_MODE_MOTOR;
    f.gear = 2;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err),
                     AH_ERR_RANGE);
    assert_non_null(strstr(err, "charging valve"));
    /* an empty tank without a fallback is an error that says so */
    c.charging_valve = 1;
    c.tank_pressure = 0.21e6;
    c.tank.min_pressure = 0.22e6;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err),
                     AH_ERR_UNREACHABLE);
    assert_non_null(strstr(err, "the tank is empty"));
    assert_non_null(strstr(err, "give the decision a fallback mode"));
    ah_trace_free(&tr);
}

/* A conventional car idling at rest with the throttle floor at 30 kPa (above the ~11.6 kPa idling
 * needs): the surplus is cut, not booked as work that goes nowhere, so the balance closes. */
static void test_idle_throttle_floor_balance(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(0.0, 20.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.charging_valve = 0;
    c.engine.throttle_min_pressure = 30e3;
    c.trace = &tr;
    fixed f = {AH_MODE_IDLE, 1};
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_true(fabs(s.energy_balance_residual) <= 1e-9);
    assert_true(s.fuel_energy > 0.0);
    assert_true(s.effective_work <= 1e-9 * s.fuel_energy);
    assert_true(s.engine_brake_work <= 1e-9 * s.fuel_energy);
    ah_trace_free(&tr);
}

/* A car held in cut-off on a 10 m/s cruise cannot drive: every one of its 200 steps is short
 * of the driver's (positive) demand, and the speed error soon passes 2 km/h.  The same cruise
 * in conventional mode follows the trace with no miss and no warning. */
static void test_trace_misses_every_shortfall(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(10.0, 20.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    fixed f = {AH_MODE_CUTOFF, 3};
    ah_sim_summary s;
    char w[512];
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_int_equal(s.trace_miss_steps, 200);
    assert_close(s.trace_miss_time, 20.0, 1e-9);
    assert_false(s.trace_followed);
    assert_true(s.max_speed_error > AH_TRACE_TOLERANCE);
    assert_non_null(ah_sim_warning(&s, 0, w, sizeof w));
    assert_non_null(strstr(w, "did not follow its trace"));
    c.expect_trace_misses = 1; /* declared: no warning, the summary still says */
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_false(s.trace_followed);
    assert_null(ah_sim_warning(&s, 0, w, sizeof w));
    c.expect_trace_misses = 0;
    f.mode = AH_MODE_CONVENTIONAL;
    assert_int_equal(ah_sim_run(&c, fixed_strategy, &f, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_int_equal(s.trace_miss_steps, 0);
    assert_true(s.trace_followed);
    assert_null(ah_sim_warning(&s, 0, w, sizeof w));
    ah_trace_free(&tr);
}

/* Every 10th step in "off" (clutch open), the others in conventional mode (which follows the
 * trace exactly), on a flat cruise: each "off" step is short of the driver's demand by the whole
 * road load, F_r + F_a = m g C_r + rho C_d A v^2 / 2 (eqs 57, 58; nothing else is asked at a
 * constant target speed on the trace).  At 5 m/s that is 800 * 9.81 * 0.00863 + 0.5 * 1.293 *
 * 2.06 * 0.312 * 25 = 67.73 + 10.39 = 78.1 N, between the 1 N a miss needs and 100 N: all 100
 * "off" steps of the 1000 are misses, none of the conventional ones (their catch-up demand, about
 * 2 x 78 N, is within the engine's envelope).  At 15 m/s the shortfall is 67.73 + 93.5 = 161 N:
 * 100 misses again. */
static ah_status off_every_tenth(void *ud, const ah_sim_input *in, ah_decision *d, char *e,
                                 size_t n)
{
    (void)e, (void)n;
    d->mode = in->step % 10 == 5 ? AH_MODE_OFF : AH_MODE_CONVENTIONAL;
    d->gear = *(const int *)ud;
    return AH_OK;
}

static void test_trace_miss_small_shortfall(void **state)
{
    (void)state;
    const double m = 800.0, fr = m * 9.81 * 0.00863, cc = 0.5 * 1.293 * 2.06 * 0.312;
    const double speeds[] = {5.0, 15.0};
    int gears[] = {1, 3}; /* 2277 and 2545 rpm */
    for (int k = 0; k < 2; k++) {
        double v = speeds[k], shortfall = fr + cc * v * v;
        if (k == 0) assert_true(shortfall > 1.0 && shortfall < 100.0);
        else assert_true(shortfall > 100.0);
        ah_trace tr = ah_test_flat(v, 100.0);
        ah_sim_config c;
        ah_sim_config_defaults(&c);
        c.trace = &tr;
        c.dt = 0.1;
        ah_sim_summary s;
        assert_int_equal(ah_sim_run(&c, off_every_tenth, &gears[k], NULL, NULL, &s, err, sizeof err),
                         AH_OK);
        assert_int_equal(s.steps, 1000);
        assert_close(s.time_in_mode[AH_MODE_OFF], 10.0, 1e-9);
        assert_int_equal(s.trace_miss_steps, 100);
        assert_close(s.trace_miss_time, 10.0, 1e-9);
        /* one "off" step loses shortfall / m * dt of speed, which the next step makes up */
        assert_close(s.max_speed_error, shortfall / m * 0.1, 1e-6);
        assert_true(s.trace_followed);
        assert_int_equal(s.over_rev_steps, 0);
        ah_trace_free(&tr);
    }
}

/* The tank's exergy at ambient temperature has the closed form p V [ln(p/p0) - 1 + p0/p]
 * (isothermal: no thermal part); the exergy the motor's and the pump's cycles bring a tank,
 * op.tank_exergy, is the change of that state function to first order: at T_t = T_0 the
 * isothermal flow exergy dm r T_0 ln(p/p_0), at 600 K the difference of the closed form
 * before and after a small exchange. */
static void test_tank_exergy_closed_forms(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    const ah_gas *g = &e.gas;
    ah_tank_params tp = {0.05, 2.5e6, 0.2e6, 0.0, 300.0};
    double p0 = e.intake_pressure, T0 = e.intake_temperature;
    const double ps[] = {0.3e6, 1e6, 2e6};
    for (int i = 0; i < 3; i++) {
        ah_tank t;
        assert_int_equal(ah_tank_init(&t, &tp, g, ps[i], T0, err, sizeof err), AH_OK);
        double p = ps[i], V = tp.volume;
        assert_rel(ah_tank_exergy(&t, g, p0, T0), p * V * (log(p / p0) - 1.0 + p0 / p), 1e-12);
    }
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    ah_operating_point op;
    ah_reservoir cold = {0.5e6, T0};
    double w = 2000 * AH_RPM;
    assert_int_equal(ah_load_solve(&lm, AH_MODE_MOTOR, w, cold, 90.0, &op, err, sizeof err), AH_OK);
    assert_true(op.tank_mass < 0.0);
    assert_rel(op.tank_exergy, op.tank_mass * g->r * T0 * log(cold.p / p0), 1e-12);
    /* the exergy rate is far below the enthalpy flow referred to 0 K (issue 13: -81 kW) */
    double rate = w / (2.0 * AH_PI);
    assert_true(fabs(op.tank_exergy * rate) < 0.5 * fabs(op.tank_enthalpy * rate));
    assert_true(fabs(op.tank_exergy * rate) > op.torque * w); /* more than the shaft gets */
    /* a hot tank, each direction: a 1e-4 share of the tank's mass exchanged */
    const ah_mode modes[] = {AH_MODE_MOTOR, AH_MODE_PUMP};
    const double torques[] = {60.0, -40.0};
    for (int i = 0; i < 2; i++) {
        ah_tank t;
        assert_int_equal(ah_tank_init(&t, &tp, g, 1.2e6, 600.0, err, sizeof err), AH_OK);
        ah_reservoir hot = {t.p, t.T};
        assert_int_equal(ah_load_solve(&lm, modes[i], w, hot, torques[i], &op, err, sizeof err),
                         AH_OK);
        double k = 1e-4 * t.m / fabs(op.tank_mass);
        double x0 = ah_tank_exergy(&t, g, p0, T0);
        assert_int_equal(ah_tank_exchange(&t, &tp, g, k * op.tank_mass, k * op.tank_enthalpy, err,
                                          sizeof err),
                         AH_OK);
        double dx = ah_tank_exergy(&t, g, p0, T0) - x0;
        assert_rel(dx, k * op.tank_exergy, 1e-3); /* first order in the exchanged share */
    }
}

/* A strategy that fails with a given status at a given step. */
typedef struct {
    int at;
    ah_status st;
} failing;

static ah_status failing_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *e,
                                  size_t n)
{
    const failing *f = ud;
    d->mode = AH_MODE_CONVENTIONAL;
    d->gear = 1;
    if (in->step == f->at) return ah_errf(f->st, e, n, "gave up");
    return AH_OK;
}

static ah_status failing_row(void *ud, const ah_sim_row *r)
{
    const failing *f = ud;
    return r->step == f->at ? f->st : AH_OK;
}

/* The callbacks' statuses pass through unchanged (a budget error is not turned into a script
 * error), with the time of the step added once. */
static void test_callback_status_passes_through(void **state)
{
    (void)state;
    ah_trace tr = ah_test_flat(10.0, 10.0);
    ah_sim_config c;
    ah_sim_config_defaults(&c);
    c.trace = &tr;
    ah_sim_summary s;
    const ah_status sts[] = {AH_ERR_BUDGET, AH_ERR_NOMEM, AH_ERR_SCRIPT, AH_ERR_RANGE};
    for (int i = 0; i < 4; i++) {
        failing f = {3, sts[i]};
        assert_int_equal(ah_sim_run(&c, failing_strategy, &f, NULL, NULL, &s, err, sizeof err),
                         sts[i]);
        assert_string_equal(err, "at t = 0.300 s the strategy failed: gave up");
        failing ok = {-1, AH_OK};
        assert_int_equal(ah_sim_run(&c, failing_strategy, &ok, failing_row, &f, &s, err,
                                    sizeof err),
                         sts[i]);
        /* the row with 3 steps done ends the third step (row 0 is the initial state) */
        assert_string_equal(err, "at t = 0.300 s the time series could not be written");
    }
    ah_trace_free(&tr);
}

/* The summary's field table: unique keys, every double field of the struct listed once at its
 * own offset, and the names the JSON has always used for a few of them. */
static void test_summary_field_table(void **state)
{
    (void)state;
    int n = ah_summary_field_count;
    assert_true(n > 40);
    for (int i = 0; i < n; i++) {
        const ah_sum_field *a = &ah_summary_fields[i];
        assert_true(a->offset < sizeof(ah_sim_summary));
        for (int j = i + 1; j < n; j++) {
            assert_true(strcmp(a->key, ah_summary_fields[j].key) != 0);
            assert_true(a->offset != ah_summary_fields[j].offset);
        }
    }
    ah_sim_summary z;
    memset(&z, 0, sizeof z);
    z.fuel_energy = 1.5;
    z.tank_final_exergy = 2.5;
    z.trace_miss_steps = 7;
    z.time_in_mode[AH_MODE_PUMP] = 3.5;
    int seen = 0;
    for (int i = 0; i < n; i++) {
        const ah_sum_field *f = &ah_summary_fields[i];
        if (!strcmp(f->key, "fuel_energy_J")) seen += *ah_sum_real(&z, f) == 1.5;
        if (!strcmp(f->key, "tank_final_exergy_J")) seen += *ah_sum_real(&z, f) == 2.5;
        if (!strcmp(f->key, "trace_miss_steps")) seen += ah_sum_int(&z, f) == 7;
        if (!strcmp(f->key, "time_in_mode_s")) seen += ah_sum_real(&z, f)[AH_MODE_PUMP] == 3.5;
    }
    assert_int_equal(seen, 4);
}

/* The engine's field table points at the fields its names say. */
static void test_engine_field_table(void **state)
{
    (void)state;
    ah_engine e;
    memset(&e, 0, sizeof e);
    for (int i = 0; i < ah_engine_field_count; i++)
        *ah_engine_field_ptr(&e, &ah_engine_fields[i]) = (double)(i + 1);
    int k = 0;
    assert_true(e.displacement == ++k);
    assert_true(e.compression_ratio == ++k);
    assert_true(e.gas.r == ++k);
    assert_true(e.gas.gamma == ++k);
    assert_true(e.intake_pressure == ++k);
    assert_true(e.intake_temperature == ++k);
    assert_true(e.exhaust_pressure == ++k);
    assert_true(e.backflow_temperature == ++k);
    assert_true(e.lhv == ++k);
    assert_true(e.combustion_efficiency == ++k);
    assert_true(e.eps_v == ++k);
    assert_true(e.afr_stoich == ++k);
    assert_true(e.afr_rich == ++k);
    assert_true(e.throttle_min_pressure == ++k);
    assert_true(e.peak_pressure_limit == ++k);
    assert_true(e.idle_speed == ++k);
    assert_true(e.max_speed == ++k);
    assert_true(e.fmep_a == ++k);
    assert_true(e.fmep_b == ++k);
    assert_true(e.fmep_c == ++k);
    assert_int_equal(ah_engine_field_count, k);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cruise_road_load),
        cmocka_unit_test(test_coast_down_closed_form),
        cmocka_unit_test(test_energy_and_mass_conservation),
        cmocka_unit_test(test_grade_potential_energy),
        cmocka_unit_test(test_idle_and_clutch_slip),
        cmocka_unit_test(test_errors_name_time),
        cmocka_unit_test(test_callback_status_passes_through),
        cmocka_unit_test(test_idle_throttle_floor_balance),
        cmocka_unit_test(test_trace_misses_every_shortfall),
        cmocka_unit_test(test_trace_miss_small_shortfall),
        cmocka_unit_test(test_tank_exergy_closed_forms),
        cmocka_unit_test(test_summary_field_table),
        cmocka_unit_test(test_engine_field_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
