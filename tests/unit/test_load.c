/* test_load.c — torque envelopes and load solving: the solver inverts the envelope over
 * its whole range, and what it returns, replayed through the full cycle, gives back the
 * torque asked for (so the closed-form kernels agree with the process chain). */
#include <stdio.h>
#include <string.h>

#include "ahtest.h"
#include "friction.h"
#include "load.h"
#include "units.h"

static ah_engine E, Q;
static ah_load_model LM, LQ;
static char err[512];

static int setup(void **state)
{
    (void)state;
    ah_engine_defaults(&E);
    ah_load_model_init(&LM, &E);
    Q = E;
    Q.control = AH_CONTROL_QUALITY;
    ah_engine_init(&Q, NULL, 0);
    ah_load_model_init(&LQ, &Q);
    return 0;
}

static void round_trip(const ah_load_model *lm, ah_mode mode, double omega, ah_reservoir tk)
{
    ah_envelope env;
    ah_status rc = ah_load_envelope(lm, mode, omega, tk, &env, err, sizeof err);
    if (rc) fail_msg("%s envelope at p_t = %g: %s", ah_mode_name(mode), tk.p, err);
    assert_true(env.torque_max >= env.torque_min);
    for (int i = 0; i <= 20; i++) {
        double t = env.torque_min + (env.torque_max - env.torque_min) * i / 20.0;
        ah_operating_point op, back;
        rc = ah_load_solve(lm, mode, omega, tk, t, &op, err, sizeof err);
        if (rc) fail_msg("%s solve %g N m at p_t = %g: %s", ah_mode_name(mode), t, tk.p, err);
        double tol = 1e-7 * (fabs(env.torque_max) + fabs(env.torque_min)) + 1e-9;
        if (!(fabs(op.torque - t) <= tol))
            fail_msg("%s at p_t = %g: asked %.12g N m, solved %.12g N m", ah_mode_name(mode),
                     tk.p, t, op.torque);
        assert_int_equal(op.fit, AH_FIT_EXACT);
        rc = ah_load_apply(lm, mode, omega, tk, &op.controls, &back, err, sizeof err);
        if (rc && rc != AH_ERR_PEAK)
            fail_msg("%s replay at p_t = %g: %s", ah_mode_name(mode), tk.p, err);
        if (!(fabs(back.torque - t) <= tol + 1e-9 * fabs(back.work)))
            fail_msg("%s at p_t = %g: replay of the solved controls gives %.12g N m, not "
                     "%.12g",
                     ah_mode_name(mode), tk.p, back.torque, t);
        assert_rel(back.fuel, op.fuel, 1e-9);
        /* relative to the air the cycle moves: the tank's share can be zero to rounding */
        assert_close(back.tank_mass, op.tank_mass,
                     1e-9 * (fabs(op.tank_mass) + fabs(op.intake_mass)) + 1e-18);
        assert_close(back.tank_enthalpy, op.tank_enthalpy, 1e-7 * fabs(op.work) + 1e-9);
        assert_close(back.exhaust_enthalpy, op.exhaust_enthalpy,
                     1e-7 * (fabs(op.work) + fabs(op.heat)) + 1e-9);
    }
}

static void test_round_trips(void **state)
{
    (void)state;
    double speeds[] = {0.0, 1500.0 * AH_RPM, 4000.0 * AH_RPM};
    double pts[] = {0.3e6, 1.0e6, 1.5e6, 2.0e6, 2.45e6};
    for (int s = 0; s < 3; s++)
        for (int i = 0; i < 5; i++) {
            ah_reservoir tk = {pts[i], 300.0 + 100.0 * i};
            round_trip(&LM, AH_MODE_MOTOR, speeds[s], tk);
            round_trip(&LM, AH_MODE_PUMP, speeds[s], tk);
            round_trip(&LM, AH_MODE_CONVENTIONAL, speeds[s], tk);
            round_trip(&LQ, AH_MODE_CONVENTIONAL, speeds[s], tk);
            round_trip(&LM, AH_MODE_SUPERCHARGE, speeds[s], tk);
            round_trip(&LM, AH_MODE_UNDERCHARGE, speeds[s], tk);
            round_trip(&LQ, AH_MODE_UNDERCHARGE, speeds[s], tk);
        }
}

static void test_motor_envelope_closed_form(void **state)
{
    (void)state;
    /* greatest: admission over the whole stroke, W = (p_t - p_e) V_d per revolution;
     * least: the valve closed at V_m with no tank air, W = p_e V_m (1 - eps^(1-g))/(g-1)
     * - p_e V_d (negative: the motor reaches down through zero torque) */
    double w = 2000.0 * AH_RPM, pt = 2e6, pe = 0.11e6, g = 1.4;
    double Tf = ah_friction_torque(&E, w);
    ah_envelope env;
    assert_int_equal(ah_load_envelope(&LM, AH_MODE_MOTOR, w, (ah_reservoir){pt, 300}, &env, err,
                                      sizeof err),
                     AH_OK);
    assert_rel(env.torque_max, (pt - pe) * E.displacement / (2 * AH_PI) - Tf, 1e-12);
    double wmin = pe * E.v_min * (1 - pow(10.0, 1 - g)) / (g - 1) - pe * E.displacement;
    assert_rel(env.torque_min, wmin / (2 * AH_PI) - Tf, 1e-12);
    assert_true(env.torque_min < 0.0);
}

static void test_conventional_linear_in_throttle(void **state)
{
    (void)state;
    /* with stoichiometric fuel every temperature of the cycle is independent of p_i, so the
     * work is linear in p_i: W(p) = W(p_WOT) p/p_WOT + (p/p_WOT - 1) p_e V_M */
    double w = 2000.0 * AH_RPM, pe = 0.11e6, VM = E.v_max;
    ah_operating_point wot, half;
    ah_load_solve(&LM, AH_MODE_CONVENTIONAL, w, (ah_reservoir){0, 0}, 1e9, &wot, err,
                  sizeof err);
    assert_int_equal(wot.fit, AH_FIT_CLAMPED_MAX);
    assert_rel(wot.controls.intake_pressure, 0.1e6, 1e-15);
    ah_controls c;
    ah_controls_default(&c);
    c.intake_pressure = 0.05e6;
    ah_load_apply(&LM, AH_MODE_CONVENTIONAL, w, (ah_reservoir){0, 0}, &c, &half, err,
                  sizeof err);
    assert_rel(half.work, wot.work * 0.5 + (0.5 - 1.0) * pe * VM, 1e-12);
    /* idle: zero brake torque, indicated work = friction */
    ah_operating_point idle;
    assert_int_equal(ah_load_solve(&LM, AH_MODE_IDLE, E.idle_speed, (ah_reservoir){0, 0}, 55.0,
                                   &idle, err, sizeof err),
                     AH_OK);
    assert_close(idle.torque, 0.0, 1e-9);
    assert_rel(idle.work, ah_friction_fmep(&E, E.idle_speed) * E.displacement, 1e-9);
}

static void test_cutoff_and_off(void **state)
{
    (void)state;
    /* engine braking in overrun: friction plus the closed-throttle pumping loop */
    double w = 2000.0 * AH_RPM;
    ah_operating_point op;
    assert_int_equal(ah_load_solve(&LM, AH_MODE_CUTOFF, w, (ah_reservoir){0, 0}, 0.0, &op, err,
                                   sizeof err),
                     AH_OK);
    double expect = (0.01e6 - 0.11e6) * E.v_max / (4 * AH_PI) - 19.70;
    assert_close(op.torque, expect, 0.01);
    assert_true(op.fuel == 0.0);
    assert_int_equal(
        ah_load_solve(&LM, AH_MODE_OFF, w, (ah_reservoir){0, 0}, 10.0, &op, err, sizeof err),
        AH_OK);
    assert_true(op.torque == 0.0 && op.fuel == 0.0 && op.revolutions == 0);
    /* off's only torque is zero: 10 N m asked is clamped, not met (it said exact: issue 13) */
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MAX);
    assert_int_equal(
        ah_load_solve(&LM, AH_MODE_OFF, w, (ah_reservoir){0, 0}, -10.0, &op, err, sizeof err),
        AH_OK);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MIN);
    assert_int_equal(
        ah_load_solve(&LM, AH_MODE_OFF, w, (ah_reservoir){0, 0}, 0.0, &op, err, sizeof err),
        AH_OK);
    assert_int_equal(op.fit, AH_FIT_EXACT);
}

static void test_unreachable_and_clamping(void **state)
{
    (void)state;
    double w = 1500.0 * AH_RPM;
    ah_envelope env;
    ah_operating_point op;
    assert_int_equal(ah_load_envelope(&LM, AH_MODE_MOTOR, w, (ah_reservoir){0.1e6, 300}, &env,
                                      err, sizeof err),
                     AH_ERR_UNREACHABLE);
    assert_non_null(strstr(err, "exhaust pressure"));
    double pmax = 0.1e6 * pow(10.0, 1.4);
    assert_int_equal(ah_load_envelope(&LM, AH_MODE_PUMP, w, (ah_reservoir){pmax, 300}, &env, err,
                                      sizeof err),
                     AH_ERR_UNREACHABLE);
    assert_int_equal(ah_load_envelope(&LM, AH_MODE_UNDERCHARGE, w,
                                      (ah_reservoir){pmax * 1.001, 300}, &env, err, sizeof err),
                     AH_ERR_UNREACHABLE);
    assert_int_equal(ah_load_solve(&LM, AH_MODE_MOTOR, w, (ah_reservoir){2e6, 300}, 1e4, &op,
                                   err, sizeof err),
                     AH_OK);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MAX);
    assert_int_equal(ah_load_solve(&LM, AH_MODE_PUMP, w, (ah_reservoir){2e6, 300}, -1e5, &op,
                                   err, sizeof err),
                     AH_OK);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MIN);
    /* supercharging stops at the peak-pressure limit */
    assert_int_equal(ah_load_solve(&LM, AH_MODE_SUPERCHARGE, w, (ah_reservoir){2e6, 300}, 1e5,
                                   &op, err, sizeof err),
                     AH_OK);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MAX);
    assert_close(op.peak_pressure, E.peak_pressure_limit, 1e-6 * E.peak_pressure_limit);
}

/* The supercharge path ends where the peak pressure reaches engine.peak_pressure_limit
 * (load.c searches it on the cycle's peak alone): the opening at full load, replayed through
 * the full process chain (cycle_fourstroke.c), peaks at the limit to the search's 1e-9, and
 * an opening 1e-6 later is refused by that chain for its peak. */
static void test_super_limit_full_chain(void **state)
{
    (void)state;
    const ah_load_model *lms[] = {&LM, &LQ};
    const double pts[] = {0.5e6, 1.0e6, 1.5e6, 2.0e6, 2.45e6};
    int at_limit = 0;
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < 5; i++)
            for (int j = 0; j < 2; j++) {
                const ah_engine *e = lms[k]->e;
                double limit = e->peak_pressure_limit, w = (1500.0 + 2000.0 * j) * AH_RPM;
                ah_reservoir tk = {pts[i], 300.0 + 50.0 * j};
                ah_operating_point op, back;
                if (ah_load_solve(lms[k], AH_MODE_SUPERCHARGE, w, tk, 1e5, &op, err,
                                  sizeof err))
                    fail_msg("supercharge at p_t = %g: %s", tk.p, err);
                assert_int_equal(op.fit, AH_FIT_CLAMPED_MAX);
                ah_status rc = ah_load_apply(lms[k], AH_MODE_SUPERCHARGE, w, tk, &op.controls,
                                             &back, err, sizeof err);
                if (rc) fail_msg("replay at p_t = %g: %s", tk.p, err);
                assert_true(back.peak_pressure <= limit);
                double vo = op.controls.charging_open;
                if (vo >= e->v_max) continue; /* the limit is not reached on this path */
                at_limit++;
                if (!(back.peak_pressure >= limit * (1.0 - 1e-9)))
                    fail_msg("p_t = %g: the full-load opening peaks at %.12g Pa, limit %.12g",
                             tk.p, back.peak_pressure, limit);
                ah_controls later = op.controls;
                later.charging_open = vo * (1.0 + 1e-6);
                assert_int_equal(ah_load_apply(lms[k], AH_MODE_SUPERCHARGE, w, tk, &later,
                                               &back, err, sizeof err),
                                 AH_ERR_PEAK);
            }
    assert_true(at_limit >= 4); /* the search ran, not only the path's open end */
}

static void test_undercharge_envelope(void **state)
{
    (void)state;
    /* throttled: the least undercharge torque is the conventional cycle at the intake
     * pressure whose compression just reaches p_t, p_t / eps^g (79.6 kPa at 2 MPa);
     * with quality control the envelope reaches down through zero (unfired pumping). */
    double w = 2000.0 * AH_RPM;
    ah_envelope env, envq;
    ah_reservoir tk = {2e6, 300};
    ah_load_envelope(&LM, AH_MODE_UNDERCHARGE, w, tk, &env, err, sizeof err);
    ah_controls c;
    ah_controls_default(&c);
    c.intake_pressure = 2e6 / pow(10.0, 1.4);
    ah_operating_point conv;
    ah_load_apply(&LM, AH_MODE_CONVENTIONAL, w, tk, &c, &conv, err, sizeof err);
    assert_rel(env.torque_min, conv.torque, 1e-9);
    ah_load_envelope(&LQ, AH_MODE_UNDERCHARGE, w, tk, &envq, err, sizeof err);
    assert_true(envq.torque_min < 0.0);
    assert_rel(envq.torque_max, env.torque_max, 1e-9); /* both end at the WOT cycle */
}

/* Idle at a throttle floor above what idling needs (30 kPa; idling at 800 rpm needs about
 * 11.6 kPa): the fuel is cut in the fraction f of the cycles that brings the mean brake torque
 * to zero, f = T_floor / (T_floor - T_cut), so the indicated work per cycle equals the friction
 * work (zero brake work), and the fuel is (1 - f) times the floor's. */
static void test_idle_at_throttle_floor(void **state)
{
    (void)state;
    ah_engine e = E;
    e.throttle_min_pressure = 30e3;
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    ah_reservoir none = {0.1e6, 300.0};
    double w = e.idle_speed;
    ah_operating_point op, floor_op, cut;
    assert_int_equal(ah_load_solve(&lm, AH_MODE_IDLE, w, none, 0.0, &op, err, sizeof err), AH_OK);
    assert_int_equal(op.fit, AH_FIT_EXACT);
    assert_true(op.torque == 0.0);
    /* zero brake work per cycle: W_ind = T_f 4 pi */
    assert_close(op.work, op.friction_torque * 4.0 * AH_PI, 1e-9 * fabs(op.work));
    /* the floor's cycle (conventional at the floor, clamped) and the cut-off cycle */
    assert_int_equal(ah_load_solve(&lm, AH_MODE_CONVENTIONAL, w, none, -1e3, &floor_op, err,
                                   sizeof err),
                     AH_OK);
    assert_int_equal(floor_op.fit, AH_FIT_CLAMPED_MIN);
    assert_true(floor_op.torque > 0.0); /* the floor gives more than idling needs */
    assert_int_equal(ah_load_solve(&lm, AH_MODE_CUTOFF, w, none, 0.0, &cut, err, sizeof err),
                     AH_OK);
    double f = floor_op.torque / (floor_op.torque - cut.torque);
    assert_true(f > 0.0 && f < 1.0);
    assert_close(op.fuel, (1.0 - f) * floor_op.fuel, 1e-12 * floor_op.fuel);
    /* at the default floor (10 kPa) idle is solved on the throttle, no cut-off */
    assert_int_equal(ah_load_solve(&LM, AH_MODE_IDLE, w, none, 0.0, &op, err, sizeof err), AH_OK);
    assert_true(op.controls.intake_pressure > E.throttle_min_pressure);
}

/* fit tells the truth for the modes with one torque: cut-off's is fixed, idle's is zero. */
static void test_fixed_torque_modes_fit(void **state)
{
    (void)state;
    ah_reservoir tk = {2e6, 300.0};
    double w = 1000 * AH_RPM;
    ah_operating_point op;
    assert_int_equal(ah_load_solve(&LM, AH_MODE_CUTOFF, w, tk, 100.0, &op, err, sizeof err), AH_OK);
    assert_true(op.torque < 0.0);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MAX);
    assert_int_equal(ah_load_solve(&LM, AH_MODE_CUTOFF, w, tk, -1e3, &op, err, sizeof err), AH_OK);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MIN);
    double tcut = op.torque;
    assert_int_equal(ah_load_solve(&LM, AH_MODE_CUTOFF, w, tk, tcut, &op, err, sizeof err), AH_OK);
    assert_int_equal(op.fit, AH_FIT_EXACT);
    assert_int_equal(ah_load_solve(&LM, AH_MODE_IDLE, w, tk, 100.0, &op, err, sizeof err), AH_OK);
    assert_true(op.torque == 0.0);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MAX);
    assert_int_equal(ah_load_solve(&LM, AH_MODE_IDLE, w, tk, -100.0, &op, err, sizeof err), AH_OK);
    assert_int_equal(op.fit, AH_FIT_CLAMPED_MIN);
    ah_envelope env;
    assert_int_equal(ah_load_envelope(&LM, AH_MODE_IDLE, w, tk, &env, err, sizeof err), AH_OK);
    assert_true(env.torque_min == 0.0 && env.torque_max == 0.0);
}

/* Every number of two operating points, bit for bit (a memo must change nothing). */
static void same_point(const ah_operating_point *a, const ah_operating_point *b,
                       const char *what)
{
    const double x[] = {a->torque, a->indicated_torque, a->friction_torque, a->work, a->fuel,
                        a->heat, a->tank_mass, a->tank_enthalpy, a->tank_exergy,
                        a->intake_mass, a->intake_enthalpy, a->exhaust_mass,
                        a->exhaust_enthalpy, a->peak_pressure, a->controls.charging_open,
                        a->controls.charging_close, a->controls.intake_pressure,
                        a->controls.fuel_mass};
    const double y[] = {b->torque, b->indicated_torque, b->friction_torque, b->work, b->fuel,
                        b->heat, b->tank_mass, b->tank_enthalpy, b->tank_exergy,
                        b->intake_mass, b->intake_enthalpy, b->exhaust_mass,
                        b->exhaust_enthalpy, b->peak_pressure, b->controls.charging_open,
                        b->controls.charging_close, b->controls.intake_pressure,
                        b->controls.fuel_mass};
    for (size_t i = 0; i < sizeof x / sizeof x[0]; i++)
        if (memcmp(&x[i], &y[i], sizeof x[i]) != 0)
            fail_msg("%s: number %zu is %.17g with the memo, %.17g without", what, i, x[i],
                     y[i]);
    assert_int_equal(a->mode, b->mode);
    assert_int_equal(a->fit, b->fit);
    assert_int_equal(a->revolutions, b->revolutions);
}

/* A solve with a memo (load.h) gives exactly what one without gives: over tank states that
 * repeat, change, come back, share a pressure with another temperature, or cannot run the
 * mode, at several speeds and torques below, inside and above the envelope.  The memo is
 * matched on the whole tank state: keyed on the pressure alone, the 320 K state would reuse
 * the 350 K ends and differ. */
static void test_memo_exact(void **state)
{
    (void)state;
    const ah_reservoir tanks[] = {{1.5e6, 350.0}, {1.5e6, 350.0}, {1.5e6, 320.0},
                                  {1.2e6, 320.0}, {1.5e6, 350.0}, {2.4e6, 300.0},
                                  {0.05e6, 300.0}, {3.0e6, 300.0}, {0.9e6, 300.0}};
    const double rpm[] = {1500.0, 2500.0, 4000.0};
    const ah_mode modes[] = {AH_MODE_SUPERCHARGE, AH_MODE_UNDERCHARGE};
    const ah_load_model *lms[] = {&LM, &LQ};
    int compared = 0;
    for (size_t l = 0; l < 2; l++)
        for (size_t m = 0; m < 2; m++) {
            ah_load_memo memo;
            memset(&memo, 0, sizeof memo);
            for (size_t k = 0; k < sizeof tanks / sizeof tanks[0]; k++)
                for (size_t w = 0; w < 3; w++)
                    for (int q = -1; q <= 18; q++) {
                        double omega = rpm[w] * AH_RPM, t = 25.0 * q; /* N m */
                        ah_operating_point a, b;
                        char e1[512], e2[512];
                        ah_status r1 = ah_load_solve_memo(lms[l], &memo, modes[m], omega,
                                                          tanks[k], t, &a, e1, sizeof e1);
                        ah_status r2 = ah_load_solve(lms[l], modes[m], omega, tanks[k], t, &b,
                                                     e2, sizeof e2);
                        assert_int_equal(r1, r2);
                        if (r1) {
                            assert_string_equal(e1, e2);
                            continue;
                        }
                        char what[160];
                        snprintf(what, sizeof what, "%s, %s control, p_t = %g Pa, T_t = %g K, "
                                 "%g rpm, %g N m", ah_mode_name(modes[m]), l ? "quality" :
                                 "throttle", tanks[k].p, tanks[k].T, rpm[w], t);
                        same_point(&a, &b, what);
                        compared++;
                    }
        }
    assert_true(compared > 200); /* most states can run the modes */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trips),
        cmocka_unit_test(test_motor_envelope_closed_form),
        cmocka_unit_test(test_conventional_linear_in_throttle),
        cmocka_unit_test(test_cutoff_and_off),
        cmocka_unit_test(test_unreachable_and_clamping),
        cmocka_unit_test(test_undercharge_envelope),
        cmocka_unit_test(test_idle_at_throttle_floor),
        cmocka_unit_test(test_fixed_torque_modes_fit),
        cmocka_unit_test(test_memo_exact),
        cmocka_unit_test(test_super_limit_full_chain),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
