/* test_edges.c — the engine model away from its defaults and at the edges of what it accepts:
 * the dual cycle at eps_v != 0.5 against its closed form (eqs 33-41), the envelope equal to
 * the solve at both ends for every mode (cut-off included, against its own closed form), the
 * thresholds of the validation at their edges, the driveline both ways (eq 56) and the road
 * loads (eqs 51, 57-58) against hand calculations. */
#include <string.h>

#include "ahtest.h"
#include "cycle.h"
#include "driveline.h"
#include "driver.h"
#include "trace.h"
#include "friction.h"
#include "load.h"
#include "units.h"
#include "vehicle.h"

static char err[512];

/* The ideal dual cycle at wide-open throttle, written out by hand: intake at p_i, T_i;
 * isentropic compression; eps_v Q at constant volume, (1 - eps_v) Q at constant pressure;
 * isentropic expansion to V_M; blowdown; exhaust at p_e, intake at p_i over V_M. */
static double dual_cycle_work(const ah_engine *e)
{
    const double r = 288.0, gam = 1.4, cv = r / (gam - 1.0), cp = gam * cv;
    const double Vm = e->displacement / (e->compression_ratio - 1.0), VM = Vm + e->displacement;
    const double p1 = e->intake_pressure, Ti = e->intake_temperature;
    double m = p1 * VM / (r * Ti);
    double T2 = Ti * pow(VM / Vm, gam - 1.0);
    double Q = e->combustion_efficiency * (m / e->afr_stoich) * e->lhv;
    double T3 = T2 + e->eps_v * Q / (m * cv);
    double p3 = m * r * T3 / Vm;
    double T4 = T3 + (1.0 - e->eps_v) * Q / (m * cp);
    double V4 = Vm * T4 / T3;
    double T5 = T4 * pow(V4 / VM, gam - 1.0);
    return -m * cv * (T2 - Ti) + p3 * (V4 - Vm) + m * cv * (T4 - T5) +
           (p1 - e->exhaust_pressure) * VM;
}

static void test_dual_cycle_eps_v(void **state)
{
    (void)state;
    const double eps[] = {0.3, 0.5, 0.8};
    for (int i = 0; i < 3; i++) {
        ah_engine e;
        ah_engine_defaults(&e);
        e.eps_v = eps[i];
        assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
        double W = dual_cycle_work(&e);
        /* the full process chain */
        ah_controls c;
        ah_controls_default(&c);
        ah_cycle cy;
        assert_int_equal(ah_cycle_conventional(&e, &c, &cy, err, sizeof err), AH_OK);
        assert_close(cy.work, W, 1e-9 * W);
        /* the closed-form kernel of the load model, at its wide-open end */
        ah_load_model lm;
        ah_load_model_init(&lm, &e);
        double w = 3000 * AH_RPM;
        ah_envelope env;
        assert_int_equal(ah_load_envelope(&lm, AH_MODE_CONVENTIONAL, w, (ah_reservoir){NAN, NAN},
                                          &env, err, sizeof err),
                         AH_OK);
        assert_close(env.torque_max, W / (4.0 * AH_PI) - ah_friction_torque(&e, w), 1e-9 * W);
    }
    /* eps_v moves the work: less heat at constant volume, a less efficient cycle */
    ah_engine a, b;
    ah_engine_defaults(&a);
    ah_engine_defaults(&b);
    a.eps_v = 0.3;
    b.eps_v = 0.7;
    ah_engine_init(&a, NULL, 0);
    ah_engine_init(&b, NULL, 0);
    assert_true(dual_cycle_work(&a) < dual_cycle_work(&b));
}

/* Motored with the throttle closed the closed part of the cycle is reversible: what is left is
 * the pumping loop (p_min - p_e) V_M per two revolutions (docs/model.md, gas exchange). */
static void test_cutoff_closed_form(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    double W = (e.throttle_min_pressure - e.exhaust_pressure) * e.v_max;
    ah_cycle cy;
    assert_int_equal(ah_cycle_cutoff(&e, &cy, err, sizeof err), AH_OK);
    assert_close(cy.work, W, 1e-9 * fabs(W));
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    double w = 2000 * AH_RPM;
    ah_envelope env;
    ah_operating_point op;
    ah_reservoir none = {NAN, NAN};
    assert_int_equal(ah_load_envelope(&lm, AH_MODE_CUTOFF, w, none, &env, err, sizeof err),
                     AH_OK);
    assert_int_equal(ah_load_solve(&lm, AH_MODE_CUTOFF, w, none, 0.0, &op, err, sizeof err),
                     AH_OK);
    double t = W / (4.0 * AH_PI) - ah_friction_torque(&e, w);
    assert_close(env.torque_min, t, 1e-9 * fabs(t));
    assert_close(env.torque_max, t, 1e-9 * fabs(t));
    assert_close(op.torque, t, 1e-9 * fabs(t));
}

/* For every mode with a load path: a request beyond either end of the envelope is clamped to
 * exactly that end, and flagged. */
static void test_envelope_is_solve_at_its_ends(void **state)
{
    (void)state;
    static const ah_mode modes[] = {AH_MODE_CONVENTIONAL, AH_MODE_MOTOR, AH_MODE_PUMP,
                                    AH_MODE_SUPERCHARGE, AH_MODE_UNDERCHARGE};
    const double speeds[] = {1200 * AH_RPM, 3000 * AH_RPM};
    const double tanks[] = {0.6e6, 1.5e6};
    int checked = 0;
    for (int q = 0; q < 2; q++) {
        ah_engine e;
        ah_engine_defaults(&e);
        if (q == 1) {
            e.control = AH_CONTROL_QUALITY;
            e.eps_v = 0.35;
            ah_engine_init(&e, NULL, 0);
        }
        ah_load_model lm;
        ah_load_model_init(&lm, &e);
        for (size_t i = 0; i < sizeof modes / sizeof modes[0]; i++)
            for (int j = 0; j < 2; j++)
                for (int k = 0; k < 2; k++) {
                    ah_reservoir tk = {tanks[k], 300.0};
                    ah_envelope env;
                    ah_status rc = ah_load_envelope(&lm, modes[i], speeds[j], tk, &env, err,
                                                    sizeof err);
                    if (rc == AH_ERR_UNREACHABLE || rc == AH_ERR_PEAK) continue;
                    assert_int_equal(rc, AH_OK);
                    assert_true(env.torque_min <= env.torque_max);
                    double span = env.torque_max - env.torque_min + 1.0;
                    ah_operating_point hi, lo;
                    assert_int_equal(ah_load_solve(&lm, modes[i], speeds[j], tk,
                                                   env.torque_max + span, &hi, err, sizeof err),
                                     AH_OK);
                    assert_int_equal(ah_load_solve(&lm, modes[i], speeds[j], tk,
                                                   env.torque_min - span, &lo, err, sizeof err),
                                     AH_OK);
                    assert_close(hi.torque, env.torque_max, 1e-7 * span);
                    assert_close(lo.torque, env.torque_min, 1e-7 * span);
                    assert_int_equal(hi.fit, AH_FIT_CLAMPED_MAX);
                    assert_int_equal(lo.fit, AH_FIT_CLAMPED_MIN);
                    checked++;
                }
    }
    assert_true(checked >= 30); /* of 40: a mode that cannot run at a tank state is skipped */
}

/* The pump with the charging valve opened early (Figure 4, 1-2-5-6-4-1): intake over V_1..V_M
 * at p_i, isentropic compression to V_o, tank air fills the cylinder to p_t, the stroke to V_m
 * at p_t, the clearance re-expands to p_i at V_1 = V_m (p_t/p_i)^(1/gamma) (eq 13).  Only
 * pressures and volumes enter the work, so it is exact whatever the mixed temperatures. */
static void test_pump_advanced_opening(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    const double g = 1.4, pi = e.intake_pressure, pt = 1.5e6, Vm = e.v_min, VM = e.v_max;
    const double fr[] = {0.2, 0.3, 0.45}; /* the natural opening is at 0.1446 V_M */
    for (int i = 0; i < 3; i++) {
        double Vo = fr[i] * VM;
        double V1 = Vm * pow(pt / pi, 1.0 / g), p5 = pi * pow(VM / Vo, g);
        double W = pi * (VM - V1) + (pi * VM - p5 * Vo) / (g - 1.0) - pt * (Vo - Vm) +
                   (pt * Vm - pi * V1) / (g - 1.0);
        ah_controls c;
        ah_controls_default(&c);
        c.charging_open = Vo;
        ah_cycle cy;
        assert_int_equal(ah_cycle_pump(&e, (ah_reservoir){pt, 300.0}, &c, &cy, err, sizeof err),
                         AH_OK);
        assert_close(cy.work, W, 1e-9 * fabs(W));
        /* it is the early opening (points 5, 6: tank air fills the cylinder), not the late
         * one (7, 8: blowdown into the tank), which gives the same work but other states; and
         * no process destroys entropy (second law) */
        int five = 0, six = 0, late = 0;
        for (int k = 0; k < cy.n_points; k++) {
            five += strcmp(cy.points[k].label, "5") == 0;
            six += strcmp(cy.points[k].label, "6") == 0;
            late += strcmp(cy.points[k].label, "7") == 0 || strcmp(cy.points[k].label, "8") == 0;
            assert_true(cy.procs[k].s_gen >= -1e-12);
        }
        assert_true(five == 1 && six == 1 && late == 0);
    }
}

/* The mode characteristics of eqs 11, 20, 42: the motor's work per kg drawn from the tank, the
 * pump's kg stored per J of braking, the imep per displacement (not per V_M). */
static void test_mode_characteristics(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    ah_controls c;
    ah_controls_default(&c);
    ah_reservoir tk = {1.5e6, 300.0};
    ah_cycle m, p;
    assert_int_equal(ah_cycle_motor(&e, tk, &c, &m, err, sizeof err), AH_OK);
    assert_int_equal(ah_cycle_pump(&e, tk, &c, &p, err, sizeof err), AH_OK);
    assert_true(m.work > 0.0 && m.tank_mass < 0.0 && p.work < 0.0 && p.tank_mass > 0.0);
    assert_close(ah_cycle_specific_work(&m), m.work / -m.tank_mass, 1e-9 * m.work / -m.tank_mass);
    assert_true(isnan(ah_cycle_specific_work(&p))); /* the pump draws nothing */
    assert_close(ah_cycle_specific_mass(&p), p.tank_mass / -p.work, 1e-12);
    assert_true(isnan(ah_cycle_specific_mass(&m)));
    assert_close(ah_cycle_imep(&e, &m), m.work / 2000e-6, 1e-9 * m.work / 2000e-6);
}

/* The richest mixture bounds the fuel: with afr_rich = 12.5 below afr_stoich = 14.6, fuel up
 * to m_trapped / 12.5 is accepted and a little more refused (m_trapped = p_i V_M / (r T_i)). */
static void test_rich_limit(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    e.afr_rich = 12.5;
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
    double m = e.intake_pressure * e.v_max / (288.0 * e.intake_temperature);
    ah_controls c;
    ah_controls_default(&c);
    ah_cycle cy;
    c.fuel_mass = 0.999 * m / 12.5;
    assert_int_equal(ah_cycle_conventional(&e, &c, &cy, err, sizeof err), AH_OK);
    assert_close(cy.fuel, c.fuel_mass, 1e-18);
    c.fuel_mass = 1.001 * m / 12.5;
    assert_int_equal(ah_cycle_conventional(&e, &c, &cy, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "fuel_mass"));
}

static void test_engine_speed_edge(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    e.idle_speed = e.max_speed;
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "idle_speed"));
    e.idle_speed = e.max_speed * (1.0 - 1e-12);
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
    /* the greatest tank pressure: p_i eps^gamma */
    assert_close(ah_engine_max_tank_pressure(&e), 0.1e6 * pow(10.0, 1.4), 1e-6);
}

static void test_vehicle_edges(void **state)
{
    (void)state;
    ah_vehicle v;
    ah_vehicle_defaults(&v);
    v.driveline_efficiency = 1.0; /* lossless: allowed */
    assert_int_equal(ah_vehicle_check(&v, err, sizeof err), AH_OK);
    v.driveline_efficiency = 1.0 + 1e-12;
    assert_int_equal(ah_vehicle_check(&v, err, sizeof err), AH_ERR_RANGE);
    ah_vehicle_defaults(&v);
    v.gear_ratios[2] = v.gear_ratios[1]; /* equal ratios: refused */
    assert_int_equal(ah_vehicle_check(&v, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "gear_ratios[3]"));
}

/* eq 56 both ways: driving, the wheels get eta of the engine's power; braking, the engine gets
 * eta of the wheels' power, so F = k T / eta; force and torque are inverses of each other. */
static void test_driveline_both_directions(void **state)
{
    (void)state;
    ah_vehicle v;
    ah_vehicle_defaults(&v);
    v.driveline_efficiency = 0.85;
    for (int g = 1; g <= 5; g++) {
        double k = v.gear_ratios[g - 1] / v.wheel_radius;
        assert_close(ah_driveline_speed(&v, g, 10.0), 10.0 * k, 1e-12 * k);
        const double T[] = {-120.0, -3.0, 2.0, 150.0};
        for (int i = 0; i < 4; i++) {
            double f = ah_driveline_force(&v, g, T[i]);
            double want = T[i] >= 0 ? k * 0.85 * T[i] : k * T[i] / 0.85;
            assert_close(f, want, 1e-12 * fabs(want));
            assert_close(ah_driveline_torque(&v, g, f), T[i], 1e-12 * fabs(T[i]));
            /* power: the engine side gives more than the wheels get driving, less braking */
            double pe = T[i] * k, pw = f;
            if (T[i] > 0) assert_true(pw < pe);
            else assert_true(-pw > -pe);
        }
    }
}

/* eq 51 and eqs 57-58 by hand. */
static void test_road_and_friction(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    double n = 3.0; /* 3000 rpm in 1000 rpm */
    double fmep = 1e5 * (0.776 + 0.189 * n + 0.0209 * n * n);
    assert_close(ah_friction_torque(&e, 3000 * AH_RPM), fmep * 2000e-6 / (4.0 * AH_PI), 1e-9);
    ah_vehicle v;
    ah_vehicle_defaults(&v);
    assert_close(ah_vehicle_aero_force(&v, 20.0), 0.5 * 1.293 * 2.06 * 0.312 * 400.0, 1e-9);
    double th = atan(0.1);
    assert_close(ah_vehicle_rolling_force(&v, 0.1), 800 * 9.81 * 0.00863 * cos(th), 1e-9);
    assert_close(ah_vehicle_grade_force(&v, 0.1), 800 * 9.81 * sin(th), 1e-9);
}

/* A hand trace: 10 s at rest, 0 -> 10 m/s in 10 s, 10 s at 10 m/s, 10 -> 0 in 10 s. */
static void test_trace_statistics(void **state)
{
    (void)state;
    static const double t[] = {0, 10, 20, 30, 40}, v[] = {0, 0, 10, 10, 0};
    ah_trace tr;
    ah_trace_alloc(&tr, 5, 0, NULL, 0);
    memcpy(tr.t, t, sizeof t);
    memcpy(tr.v, v, sizeof v);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, NULL, &st);
    assert_close(st.distance, 50.0 + 100.0 + 50.0, 1e-12);
    assert_close(st.idle_time, 10.0, 1e-12); /* only the first interval is at rest at both ends */
    assert_int_equal(st.stops, 1);
    assert_close(st.max_accel, 1.0, 1e-12);
    assert_close(st.max_decel, 1.0, 1e-12);
    /* RPA: the accelerating interval only, v_mid dv = 5 x 10, over 200 m */
    assert_close(st.rpa, 50.0 / 200.0, 1e-12);
    /* linear interpolation inside a segment, at a quarter of it */
    assert_close(ah_trace_speed(&tr, 12.5, NULL), 2.5, 1e-12);
    assert_close(ah_trace_speed(&tr, 37.5, NULL), 2.5, 1e-12);
    ah_trace_free(&tr);
}

/* The driver's force: feed-forward of the trace's own acceleration and road loads (rolling
 * resistance as soon as the car moves or is asked to), feedback on the speed error now, and
 * with integral_time > 0 the integral of the error (driver.h). */
static void test_driver_force(void **state)
{
    (void)state;
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_driver_params p;
    ah_driver_defaults(&p);
    ah_driver d = {0.0};
    double roll = 800 * 9.81 * 0.00863, dt = 0.1;
    /* starting from rest towards 0.2 m/s */
    assert_close(ah_driver_force(&p, &d, &veh, dt, 0.0, 0.0, 0.2, 0.0), 800 * 2.0 + roll, 1e-9);
    /* standing and staying: nothing */
    assert_close(ah_driver_force(&p, &d, &veh, dt, 0.0, 0.0, 0.0, 0.0), 0.0, 1e-12);
    /* 0.5 m/s behind a steady 10 m/s, response time 2 s, integral time 4 s, two steps */
    p.response_time = 2.0;
    p.integral_time = 4.0;
    double aero = ah_vehicle_aero_force(&veh, 9.5);
    double f1 = ah_driver_force(&p, &d, &veh, dt, 9.5, 10.0, 10.0, 0.0);
    assert_close(f1, aero + roll + 800 * 0.5 / 2.0 + 800 * (0.5 * dt) / (2.0 * 4.0), 1e-9);
    double f2 = ah_driver_force(&p, &d, &veh, dt, 9.5, 10.0, 10.0, 0.0);
    assert_close(f2, aero + roll + 800 * 0.5 / 2.0 + 800 * (1.0 * dt) / (2.0 * 4.0), 1e-9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dual_cycle_eps_v),
        cmocka_unit_test(test_cutoff_closed_form),
        cmocka_unit_test(test_envelope_is_solve_at_its_ends),
        cmocka_unit_test(test_rich_limit),
        cmocka_unit_test(test_mode_characteristics),
        cmocka_unit_test(test_pump_advanced_opening),
        cmocka_unit_test(test_engine_speed_edge),
        cmocka_unit_test(test_vehicle_edges),
        cmocka_unit_test(test_driveline_both_directions),
        cmocka_unit_test(test_road_and_friction),
        cmocka_unit_test(test_trace_statistics),
        cmocka_unit_test(test_driver_force),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
