/* test_physics.c — gas and engine parameters, Bidan friction (eq 51), the tank (eqs 52-54)
 * and the road loads (eqs 57-58), against hand calculations and conservation laws. */
#include <string.h>

#include "ahtest.h"
#include "engine.h"
#include "friction.h"
#include "tank.h"
#include "units.h"
#include "vehicle.h"

static char err[512];

static void test_gas_and_geometry(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    /* c_v = r/(g-1) = 720, c_p = g r/(g-1) = 1008 J/(kg K) */
    assert_close(e.gas.cv, 720.0, 1e-9);
    assert_close(e.gas.cp, 1008.0, 1e-9);
    /* Table I: V_M - V_m = 2000 cm^3, V_M/V_m = 10 -> V_m = 222.2 cm^3 */
    assert_close(e.v_min, 2000e-6 / 9.0, 1e-15);
    assert_close(e.v_max / e.v_min, 10.0, 1e-12);
    /* the tank limit: p_i (V_M/V_m)^gamma = 0.1 MPa * 10^1.4 = 2.5119 MPa */
    assert_close(ah_engine_max_tank_pressure(&e), 2.5119e6, 0.0001e6);
    ah_gas g;
    assert_int_equal(ah_gas_init(&g, 288.0, 1.0, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "gamma = 1"));
    e.compression_ratio = 0.9;
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "engine.compression_ratio = 0.9"));
    ah_engine_defaults(&e);
    e.displacement = -1.0;
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "engine.displacement"));
}

static void test_friction(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    /* FMEP(2000 rpm) = 0.776 + 0.189*2 + 0.0209*4 = 1.2376 bar; torque = FMEP V_d / (4 pi) */
    double w = 2000.0 * AH_RPM;
    assert_close(ah_friction_fmep(&e, w), 1.2376e5, 1e-6);
    assert_close(ah_friction_torque(&e, w), 1.2376e5 * 2000e-6 / (4.0 * AH_PI), 1e-12);
    assert_close(ah_friction_torque(&e, w), 19.70, 0.005);
    /* standing still: the a term alone */
    assert_close(ah_friction_fmep(&e, 0.0), 0.776e5, 1e-9);
}

static ah_tank_params paper_tank(void)
{
    ah_tank_params tp = {0.05, 0.1e6 * pow(10.0, 1.4), 0.2e6, 0.0, 300.0};
    return tp;
}

static void test_tank_mass_conservation(void **state)
{
    (void)state;
    ah_gas g;
    ah_gas_init(&g, 288.0, 1.4, NULL, 0);
    ah_tank_params tp = paper_tank();
    ah_tank t;
    assert_int_equal(ah_tank_init(&t, &tp, &g, 2e6, 300.0, err, sizeof err), AH_OK);
    /* m = p V / (r T) = 2e6 * 0.05 / (288 * 300) */
    assert_close(t.m, 2e6 * 0.05 / (288.0 * 300.0), 1e-12);
    double m0 = t.m, sum = 0.0, mref = t.m, U0 = ah_tank_energy(&t, &g), H = 0.0;
    /* a long irregular charge/discharge sequence: mass is a plain sum, energy too */
    for (int i = 0; i < 100000; i++) {
        double dm = (i % 7 < 3) ? 1.3e-4 : -0.9e-4 * (1 + (i % 5) * 0.1);
        double dh = dm > 0 ? dm * g.cp * 650.0 : dm * g.cp * t.T;
        assert_int_equal(ah_tank_exchange(&t, &tp, &g, dm, dh, err, sizeof err), AH_OK);
        sum += dm;
        mref += dm;
        H += dh;
    }
    /* the tank's mass is the running sum itself, bit for bit (never re-derived from p, T) */
    assert_true(t.m == mref);
    /* and the net exchange agrees to the rounding of 1e5 additions, n eps m */
    assert_close(t.m, m0 + sum, 1e5 * 2.3e-16 * m0);
    assert_rel(ah_tank_energy(&t, &g), U0 + H, 1e-10);
    assert_close(t.p, t.m * 288.0 * t.T / 0.05, 1e-6);
}

static void test_tank_eqs_53_54(void **state)
{
    (void)state;
    ah_gas g;
    ah_gas_init(&g, 288.0, 1.4, NULL, 0);
    ah_tank_params tp = paper_tank();
    ah_tank t;
    /* charging: eq 53, dT = (g T_c - T) dm/m, integrates exactly to m' T' = m T + g T_c dm */
    ah_tank_init(&t, &tp, &g, 1e6, 300.0, NULL, 0);
    double m = t.m, T = t.T, Tc = 700.0, dm = 0.1;
    ah_tank_exchange(&t, &tp, &g, dm, dm * g.cp * Tc, NULL, 0);
    assert_rel(t.T, (m * T + 1.4 * Tc * dm) / (m + dm), 1e-13);
    /* discharging in many small steps follows eq 54's isentrope T ~ m^(g-1) to first order */
    ah_tank_init(&t, &tp, &g, 2e6, 300.0, NULL, 0);
    m = t.m;
    int n = 10000;
    double step = 0.5 * m / n;
    for (int i = 0; i < n; i++)
        ah_tank_exchange(&t, &tp, &g, -step, -step * g.cp * t.T, NULL, 0);
    double Tis = 300.0 * pow(0.5, 0.4);
    /* first-order scheme: error ~ (g-1) g/2 * sum (dm/m)^2 ~ 1e-4 relative here */
    assert_rel(t.T, Tis, 2e-4);
    assert_rel(t.p, 2e6 * pow(0.5, 1.4), 2e-4);
    /* emptying is refused, not silently done */
    assert_int_equal(ah_tank_exchange(&t, &tp, &g, -10.0, -1e6, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "emptied"));
}

static void test_tank_wall_and_soc(void **state)
{
    (void)state;
    ah_gas g;
    ah_gas_init(&g, 288.0, 1.4, NULL, 0);
    ah_tank_params tp = paper_tank();
    tp.wall_conductance = 5.0;
    ah_tank t;
    ah_tank_init(&t, &tp, &g, 2e6, 500.0, NULL, 0);
    double U0 = ah_tank_energy(&t, &g);
    /* exact relaxation: T = Ta + (T0 - Ta) exp(-hA t / (m c_v)) */
    double q = ah_tank_wall_heat(&t, &tp, &g, 100.0);
    double Texp = 300.0 + 200.0 * exp(-5.0 * 100.0 / (t.m * 720.0));
    assert_rel(t.T, Texp, 1e-13);
    assert_rel(q, U0 - ah_tank_energy(&t, &g), 1e-12);
    /* state of charge at the paper's initial 2 MPa, 300 K: 2 / 2.5119 = 0.796 on mass and on
     * pressure; on exergy r T0 [ln(p/p0) + p0/p - 1] per kg, 0.720 of the full tank */
    tp.wall_conductance = 0.0;
    ah_tank_init(&t, &tp, &g, 2e6, 300.0, NULL, 0);
    double pmax = tp.max_pressure;
    assert_rel(ah_tank_soc_mass(&t, &tp, &g), 2e6 / pmax, 1e-13);
    assert_rel(ah_tank_soc_pressure(&t, &tp), 2e6 / pmax, 1e-15);
    double x = 2e6 * (log(2e6 / 0.1e6) + 0.1e6 / 2e6 - 1.0);
    double xf = pmax * (log(pmax / 0.1e6) + 0.1e6 / pmax - 1.0);
    assert_rel(ah_tank_soc_exergy(&t, &tp, &g, 0.1e6), x / xf, 1e-12);
    /* a hot tank at the same pressure holds less mass */
    ah_tank_init(&t, &tp, &g, 2e6, 450.0, NULL, 0);
    assert_rel(ah_tank_soc_mass(&t, &tp, &g), 2e6 / pmax * 300.0 / 450.0, 1e-13);
    tp.min_pressure = 3e6;
    assert_int_equal(ah_tank_params_check(&tp, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "tank.min_pressure"));
}

static void test_road_loads(void **state)
{
    (void)state;
    ah_vehicle v;
    ah_vehicle_defaults(&v);
    assert_int_equal(ah_vehicle_check(&v, err, sizeof err), AH_OK);
    /* eq 57: 800 * 9.81 * 0.00863 = 67.728 N; eq 58 at 100 km/h: 0.5*1.293*2.06*0.312*27.78^2 */
    assert_close(ah_vehicle_rolling_force(&v, 0.0), 67.72824, 1e-5);
    double s = 100.0 / 3.6;
    assert_close(ah_vehicle_aero_force(&v, s), 0.5 * 1.293 * 2.06 * 0.312 * s * s, 1e-9);
    assert_close(ah_vehicle_grade_force(&v, 0.1), 800 * 9.81 * 0.1 / sqrt(1.01), 1e-9);
    v.gear_ratios[2] = 8.0;
    assert_int_equal(ah_vehicle_check(&v, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "gear_ratios[3] = 8"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gas_and_geometry),   cmocka_unit_test(test_friction),
        cmocka_unit_test(test_tank_mass_conservation), cmocka_unit_test(test_tank_eqs_53_54),
        cmocka_unit_test(test_tank_wall_and_soc),  cmocka_unit_test(test_road_loads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
