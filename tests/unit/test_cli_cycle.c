/* test_cli_cycle.c — `airhybrid cycle` and `airhybrid map` run in-process, their stdout and
 * stderr captured and their JSON / CSV read back and checked against closed forms written
 * out here from the paper's equations (motor eqs 1-11, pump eqs 12-20, conventional eqs
 * 46-49, friction eq 51) and the slider-crank law, independently of the physics code. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "ahtest.h"
#include "cli.h"

/* Table I, typed in again so that the expectations do not lean on the code under test. */
#define PI_ 3.14159265358979323846
#define G 1.4
#define R_ 288.0
#define CP (G * R_ / (G - 1.0))
#define CV (R_ / (G - 1.0))
#define VD 2000e-6
#define EPS 10.0
#define VMIN (VD / (EPS - 1.0))
#define VMAX (VMIN + VD)
#define P_I 0.1e6
#define P_E 0.11e6
#define T_I 300.0
#define LHV 42.5e6

/* ---- running a command with its output captured ------------------------------------- */

#include "ahcapture.h"

#define CYCLE(...) run(ah_cmd_cycle, (const char *const[]){"cycle", __VA_ARGS__, NULL})
#define MAP(...) run(ah_cmd_map, (const char *const[]){"map", __VA_ARGS__, NULL})

static const char *num(double x)
{
    static char buf[8][40];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%.17g", x);
    return buf[k];
}

static json_t *parse_json(void)
{
    json_error_t je;
    json_t *o = json_loads(R.out, 0, &je);
    if (!o)
        fail_msg("output is not JSON (%s, line %d): %s / stderr: %s", je.text, je.line, R.out,
                 R.err);
    return o;
}

/* A cycle run expected to succeed, its JSON object returned. */
static json_t *cycle_ok(void)
{
    if (R.rc != 0) fail_msg("exit %d, stderr: %s", R.rc, R.err);
    return parse_json();
}

static double jget(const json_t *o, const char *key)
{
    const json_t *v = json_object_get(o, key);
    if (!v) fail_msg("no key '%s'", key);
    if (json_is_null(v)) return NAN;
    if (!json_is_number(v)) fail_msg("'%s' is not a number", key);
    return json_number_value(v);
}

static double jctl(const json_t *o, const char *key)
{
    const json_t *c = json_object_get(o, "controls");
    assert_non_null(c);
    return jget(c, key);
}

static void expect_error(int rc, const char *needle)
{
    if (R.rc != rc) fail_msg("exit %d, expected %d; stderr: %s", R.rc, rc, R.err);
    if (!strstr(R.err, needle)) fail_msg("stderr lacks '%s': %s", needle, R.err);
}

/* ---- closed forms --------------------------------------------------------------------- */

/* Motor closing at V_3 with p_3 = p_t, exhaust at BDC (eqs 7, 9, 10). */
static double motor_work(double pt, double V3)
{
    double p4 = pt * pow(V3 / VMAX, G);
    return pt * (V3 - VMIN) + (pt * V3 - p4 * VMAX) / (G - 1.0) - P_E * VD;
}

/* Tank air per motor cycle (eqs 2-3, 5). */
static double motor_air(double pt, double V3)
{
    return (VMIN * (pt - P_E) / G + pt * (V3 - VMIN)) / (R_ * 300.0);
}

/* Pump with the natural valve timing: the air inducted between V_1 (eq 13) and V_M (eq 12). */
static double pump_air(double pt)
{
    double V1 = VMIN * pow(pt / P_I, 1.0 / G);
    return P_I * (VMAX - V1) / (R_ * T_I);
}

/* Friction torque of eq 51 (FMEP in bar, N in 1000 rpm), spread over 4 pi per cycle. */
static double friction_torque(double rpm)
{
    double n = rpm / 1000.0;
    return 1e5 * (0.776 + 0.189 * n + 0.0209 * n * n) * VD / (4.0 * PI_);
}

/* Slider-crank volume, written directly from the formula in the brief. */
static double slider_crank(double deg, double lam)
{
    double t = deg * PI_ / 180.0;
    return VMIN + VD / 2.0 * (1.0 - cos(t) + (1.0 - sqrt(1.0 - lam * lam * sin(t) * sin(t))) / lam);
}

/* ---- cycle ------------------------------------------------------------------------------ */

static void test_motor_close_at_bdc(void **state)
{
    (void)state;
    /* no expansion: W = (p_t - p_e)(V_M - V_m) = 3780 J at 2 MPa */
    CYCLE("motor", "--json", "--tank-pressure", "2e6", "--charging-close", num(VMAX));
    json_t *o = cycle_ok();
    assert_rel(jget(o, "work_J"), 3780.0, 1e-12);
    assert_rel(jget(o, "tank_mass_kg"), -motor_air(2e6, VMAX), 1e-12);
    assert_rel(jctl(o, "charging_close_m3"), VMAX, 1e-15);
    assert_int_equal((int)jget(o, "revolutions"), 1);
    assert_true(jget(o, "fuel_kg") == 0.0);
    /* no air enters the tank: NaN comes out as null */
    assert_true(json_is_null(json_object_get(o, "tank_in_temperature_K")));
    /* eq 11 */
    assert_rel(jget(o, "specific_work_J_per_kg"), 3780.0 / motor_air(2e6, VMAX), 1e-12);
    assert_string_equal(json_string_value(json_object_get(o, "mode")), "motor");
    json_decref(o);
}

static void test_motor_close_at_tdc_torque(void **state)
{
    (void)state;
    CYCLE("motor", "--json", "--charging-close", num(VMIN));
    json_t *o = cycle_ok();
    double W = jget(o, "work_J");
    assert_rel(W, motor_work(2e6, VMIN), 1e-12);
    assert_close(jget(o, "indicated_torque_Nm"), 71.42, 0.01);
    assert_rel(jget(o, "indicated_torque_Nm"), W / (2.0 * PI_), 1e-13);
    assert_rel(jget(o, "imep_Pa"), W / VD, 1e-13);
    assert_rel(jget(o, "friction_torque_Nm"), friction_torque(2000.0), 1e-12);
    assert_rel(jget(o, "brake_torque_Nm"), W / (2.0 * PI_) - friction_torque(2000.0), 1e-12);
    assert_rel(jget(o, "speed_radps"), 2000.0 * 2.0 * PI_ / 60.0, 1e-14);
    json_decref(o);
}

static void test_motor_charging_close_follows_closed_form(void **state)
{
    (void)state;
    double pts[] = {0.6e6, 2e6, 3e6};
    double V3s[] = {300e-6, 600e-6, 1200e-6};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            CYCLE("motor", "--json", "--tank-pressure", num(pts[i]), "--charging-close",
                  num(V3s[j]));
            json_t *o = cycle_ok();
            assert_rel(jget(o, "work_J"), motor_work(pts[i], V3s[j]), 1e-12);
            assert_rel(jget(o, "tank_mass_kg"), -motor_air(pts[i], V3s[j]), 1e-12);
            json_decref(o);
        }
    /* low load: closing at V_m below tank pressure, p_3 = 1 MPa; the expansion ends below
     * p_e, so exhaust gas flows back at constant volume (no work): W = isentrope - p_e V_d */
    CYCLE("motor", "--json", "--charging-close-pressure", "1e6");
    json_t *o = cycle_ok();
    double p4 = 1e6 * pow(VMIN / VMAX, G);
    assert_rel(jget(o, "work_J"), (1e6 * VMIN - p4 * VMAX) / (G - 1.0) - P_E * VD, 1e-12);
    assert_rel(jctl(o, "charging_close_pressure_Pa"), 1e6, 1e-15);
    json_decref(o);
}

static void test_pump_closed_forms(void **state)
{
    (void)state;
    /* p_t = p_i: the whole swept mass for no work */
    CYCLE("pump", "--json", "--tank-pressure", num(P_I));
    json_t *o = cycle_ok();
    assert_close(jget(o, "work_J"), 0.0, 1e-9);
    assert_rel(jget(o, "tank_mass_kg"), P_I * VD / (R_ * T_I), 1e-12);
    json_decref(o);
    /* 2 MPa: an ideal compressor, W = -dm c_p (T_3 - T_i), zeta = 1/(c_p (T_3 - T_i)) */
    CYCLE("pump", "--json");
    o = cycle_ok();
    double T3 = T_I * pow(2e6 / P_I, (G - 1.0) / G), dm = pump_air(2e6);
    assert_rel(jget(o, "tank_mass_kg"), dm, 1e-12);
    assert_rel(jget(o, "work_J"), -dm * CP * (T3 - T_I), 1e-11);
    assert_rel(jget(o, "tank_in_temperature_K"), T3, 1e-12);
    assert_rel(jget(o, "specific_mass_kg_per_J"), 1.0 / (CP * (T3 - T_I)), 1e-11);
    assert_int_equal((int)jget(o, "revolutions"), 1);
    json_decref(o);
}

/* Conventional at wide-open throttle: the dual cycle of eqs 46-49 (eps_v = 0.5), the Otto
 * cycle with all the heat at constant volume; the pumping loop (p_i - p_e) V_M as in
 * docs/model.md (the burned gas is expelled whole). */
static void test_conventional_closed_forms(void **state)
{
    (void)state;
    double m = P_I * VMAX / (R_ * T_I), mf = m / 14.6, Q = 0.8 * mf * LHV;
    double T2 = T_I * pow(EPS, G - 1.0);
    double T3 = T2 + 0.5 * Q / (m * CV), p3 = m * R_ * T3 / VMIN;
    double T4 = T3 + 0.5 * Q / (m * CP), V4 = m * R_ * T4 / p3;
    double T5 = T4 * pow(V4 / VMAX, G - 1.0);
    double pump = (P_I - P_E) * VMAX;
    double W = m * CV * (T_I - T2) + p3 * (V4 - VMIN) + m * CV * (T4 - T5) + pump;
    CYCLE("conventional", "--json");
    json_t *o = cycle_ok();
    assert_rel(jget(o, "work_J"), W, 1e-12);
    assert_rel(jget(o, "fuel_kg"), mf, 1e-13);
    assert_rel(jget(o, "heat_J"), Q, 1e-13);
    assert_rel(jget(o, "efficiency"), W / (mf * LHV), 1e-12);
    assert_rel(jget(o, "peak_pressure_Pa"), p3, 1e-12);
    assert_rel(jget(o, "indicated_torque_Nm"), W / (4.0 * PI_), 1e-12);
    assert_int_equal((int)jget(o, "revolutions"), 2);
    json_decref(o);

    /* Otto, throttled to 0.05 MPa; the engine options reach the cycle */
    double pi = 0.05e6;
    m = pi * VMAX / (R_ * T_I);
    mf = m / 14.6;
    Q = 0.8 * mf * LHV;
    CYCLE("conventional", "--json", "--eps-v", "1", "--peak-pressure-limit", "5e7",
          "--intake-pressure", num(pi));
    o = cycle_ok();
    assert_rel(jget(o, "work_J"), Q * (1.0 - pow(EPS, 1.0 - G)) + (pi - P_E) * VMAX, 1e-12);
    assert_rel(jctl(o, "intake_pressure_Pa"), pi, 1e-15);
    json_decref(o);

    /* quality control: the fuel mass given is the fuel burned */
    CYCLE("conventional", "--json", "--fuel-mass", "1e-4");
    o = cycle_ok();
    assert_rel(jget(o, "fuel_kg"), 1e-4, 1e-15);
    assert_rel(jctl(o, "fuel_mass_kg"), 1e-4, 1e-15);
    json_decref(o);
}

static void test_every_mode_runs_with_defaults(void **state)
{
    (void)state;
    static const struct {
        const char *mode, *merit;
        int revs;
    } modes[] = {
        {"motor", "specific_work_J_per_kg", 1}, {"pump", "specific_mass_kg_per_J", 1},
        {"supercharge", "efficiency", 2},       {"undercharge", "efficiency", 2},
        {"conventional", "efficiency", 2},      {"cutoff", "efficiency", 2},
    };
    for (size_t i = 0; i < sizeof modes / sizeof modes[0]; i++) {
        CYCLE(modes[i].mode, "--json");
        json_t *o = cycle_ok();
        assert_string_equal(json_string_value(json_object_get(o, "mode")), modes[i].mode);
        assert_int_equal((int)jget(o, "revolutions"), modes[i].revs);
        assert_non_null(json_object_get(o, modes[i].merit));
        assert_int_equal(json_object_size(json_object_get(o, "controls")), 0);
        const json_t *pts = json_object_get(o, "points");
        assert_true(json_array_size(pts) >= 4);
        /* the processes' work sums to the cycle's */
        double sum = 0.0;
        for (size_t k = 0; k < json_array_size(pts); k++) {
            const json_t *p = json_array_get(pts, k);
            assert_non_null(json_object_get(p, "label"));
            jget(p, "p_Pa");
            jget(p, "V_m3");
            jget(p, "T_K");
            jget(p, "m_kg");
            const json_t *pr = json_object_get(p, "process");
            assert_non_null(pr);
            assert_non_null(json_string_value(json_object_get(pr, "kind")));
            assert_non_null(json_string_value(json_object_get(pr, "port")));
            sum += jget(pr, "work_J");
            jget(pr, "s_gen_J_per_K");
        }
        assert_close(sum, jget(o, "work_J"), 1e-9);
        json_decref(o);
        /* and as a table */
        CYCLE(modes[i].mode);
        assert_int_equal(R.rc, 0);
        assert_non_null(strstr(R.out, "work per cycle"));
        assert_non_null(strstr(R.out, "brake torque"));
        assert_non_null(strstr(R.out, "point"));
    }
}

static void test_valve_options_reach_their_fields(void **state)
{
    (void)state;
    json_t *base, *o;
    /* pump: retarded intake closing V_2' keeps V_2' - V_1 of air (eq 12) */
    CYCLE("pump", "--json");
    base = cycle_ok();
    double V2 = 2000e-6, V1 = VMIN * pow(2e6 / P_I, 1.0 / G);
    CYCLE("pump", "--json", "--intake-close", num(V2));
    o = cycle_ok();
    assert_rel(jctl(o, "intake_close_m3"), V2, 1e-15);
    assert_rel(jget(o, "tank_mass_kg"), P_I * (V2 - V1) / (R_ * T_I), 1e-12);
    json_decref(o);
    /* pump: advanced charging opening brakes harder with the same mass (Figure 4) */
    CYCLE("pump", "--json", "--charging-open", "1e-3");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_open_m3"), 1e-3, 1e-15);
    assert_true(jget(o, "work_J") < jget(base, "work_J"));
    assert_rel(jget(o, "tank_mass_kg"), jget(base, "tank_mass_kg"), 1e-9);
    json_decref(o);
    /* pump: retarded charging closing sweeps tank air back, less is pumped */
    CYCLE("pump", "--json", "--charging-close", "2.3e-4");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_close_m3"), 2.3e-4, 1e-15);
    assert_true(jget(o, "tank_mass_kg") < jget(base, "tank_mass_kg"));
    json_decref(o);
    /* pump: exhaust opened at TDC removes the expansion, more braking */
    CYCLE("pump", "--json", "--exhaust-open", num(VMIN), "--exhaust-close", "5e-4");
    o = cycle_ok();
    assert_rel(jctl(o, "exhaust_open_m3"), VMIN, 1e-15);
    assert_rel(jctl(o, "exhaust_close_m3"), 5e-4, 1e-15);
    assert_true(jget(o, "work_J") < jget(base, "work_J"));
    json_decref(o);
    json_decref(base);

    /* supercharge: the tank air of eq 25, a constant-volume fill of V_10 from p_10 to p_t */
    double V10 = 400e-6, p10 = P_I * pow(VMAX / V10, G);
    CYCLE("supercharge", "--json", "--peak-pressure-limit", "5e7", "--charging-open", num(V10));
    o = cycle_ok();
    assert_rel(jctl(o, "charging_open_m3"), V10, 1e-15);
    assert_rel(jget(o, "tank_mass_kg"), -V10 * (2e6 - p10) / (G * R_ * 300.0), 1e-12);
    json_decref(o);
    CYCLE("supercharge", "--json", "--peak-pressure-limit", "5e7", "--charging-open", num(V10),
          "--charging-close", "3e-4");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_close_m3"), 3e-4, 1e-15);
    json_decref(o);

    /* undercharge closing at V_m: the air between V_10 (eq 43) and V_m goes to the tank */
    CYCLE("undercharge", "--json", "--charging-close", num(VMIN));
    o = cycle_ok();
    double V10u = VMAX * pow(P_I / 2e6, 1.0 / G), m1 = P_I * VMAX / (R_ * T_I);
    assert_rel(jget(o, "tank_mass_kg"), m1 * (1.0 - VMIN / V10u), 1e-12);
    assert_rel(jget(o, "tank_in_temperature_K"), T_I * pow(2e6 / P_I, (G - 1.0) / G), 1e-12);
    json_decref(o);
}

static void test_crank_angles(void **state)
{
    (void)state;
    json_t *o;
    CYCLE("motor", "--json", "--charging-close-deg", "0");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_close_m3"), VMIN, 1e-15);
    json_decref(o);
    CYCLE("motor", "--json", "--charging-close-deg", "180");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_close_m3"), VMAX, 1e-15);
    assert_rel(jget(o, "work_J"), 3780.0, 1e-12);
    json_decref(o);
    /* 90 deg: V_m + V_d/2 (1 + (1 - sqrt(1 - lambda^2))/lambda) */
    double lams[] = {0.3, 0.25};
    for (int i = 0; i < 2; i++) {
        double lam = lams[i];
        double V90 = VMIN + VD / 2.0 * (1.0 + (1.0 - sqrt(1.0 - lam * lam)) / lam);
        CYCLE("motor", "--json", "--charging-close-deg", "90", "--rod-ratio", num(lam));
        o = cycle_ok();
        assert_rel(jctl(o, "charging_close_m3"), V90, 1e-14);
        assert_rel(jget(o, "work_J"), motor_work(2e6, V90), 1e-12);
        json_decref(o);
    }
    CYCLE("motor", "--json", "--charging-close-deg", "37.5");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_close_m3"), slider_crank(37.5, 0.3), 1e-14);
    json_decref(o);
    /* pump intake closing in the upstroke: 240 deg = 120 deg before TDC */
    CYCLE("pump", "--json", "--tank-pressure", "0.5e6", "--intake-close-deg", "240");
    o = cycle_ok();
    assert_rel(jctl(o, "intake_close_m3"), slider_crank(120.0, 0.3), 1e-14);
    json_decref(o);
    /* four-stroke: compression is 180-360 deg; 270 is 90 deg before the firing TDC */
    CYCLE("supercharge", "--json", "--peak-pressure-limit", "1e9", "--charging-open-deg", "270");
    o = cycle_ok();
    assert_rel(jctl(o, "charging_open_m3"), slider_crank(90.0, 0.3), 1e-14);
    json_decref(o);

    /* the wrong stroke, or outside the cycle */
    CYCLE("motor", "--charging-close-deg", "200");
    expect_error(2, "downstroke");
    CYCLE("motor", "--charging-close-deg", "400");
    expect_error(2, "0 to 360");
    CYCLE("motor", "--charging-close-deg", "-5");
    expect_error(2, "0 to 360");
    CYCLE("pump", "--intake-close-deg", "90");
    expect_error(2, "upstroke");
    CYCLE("supercharge", "--charging-open-deg", "450");
    expect_error(2, "compression stroke");
    CYCLE("motor", "--charging-close-deg", "30", "--charging-close", "1e-3");
    expect_error(2, "give one of them");
    /* the repetition is named before anything about the second value (the shared option
     * table takes the value only after its before_value hook) */
    CYCLE("motor", "--charging-close-deg", "30", "--charging-close", "x");
    expect_error(2, "--charging-close and --charging-close-deg both set charging_close");
    CYCLE("motor", "--charging-close", "1e-3", "--charging-close");
    expect_error(2, "--charging-close is given twice (one value per option)");
    CYCLE("motor", "--rod-ratio", "1.2");
    expect_error(2, "--rod-ratio");
    assert_string_equal(R.out, "");
}

static void test_rpm_sets_friction(void **state)
{
    (void)state;
    CYCLE("motor", "--json", "--rpm", "3000");
    json_t *o = cycle_ok();
    assert_rel(jget(o, "friction_torque_Nm"), friction_torque(3000.0), 1e-12);
    assert_rel(jget(o, "speed_radps"), 3000.0 * 2.0 * PI_ / 60.0, 1e-14);
    assert_rel(jget(o, "brake_torque_Nm"), jget(o, "indicated_torque_Nm") - friction_torque(3000.0),
               1e-12);
    json_decref(o);
}

static void test_cycle_errors(void **state)
{
    (void)state;
    CYCLE("motr");
    expect_error(2, "motor, pump, supercharge, undercharge, conventional");
    assert_non_null(strstr(R.err, "did you mean 'motor'"));
    CYCLE("motor", "--charging-clse", "3e-4");
    expect_error(2, "--charging-clse");
    assert_non_null(strstr(R.err, "did you mean --charging-close?"));
    CYCLE("motor", "--rmp", "3000");
    expect_error(2, "did you mean --rpm?");
    CYCLE("motor", "--frction-b", "0.1");
    expect_error(2, "did you mean --friction-b?");
    CYCLE("motor", "--charging-close", "abc");
    expect_error(2, "not a number");
    CYCLE("motor", "--charging-close", "1e-3,2e-3");
    expect_error(2, "comma lists are for airhybrid map");
    CYCLE("motor", "--fuel-mass", "1e-5");
    expect_error(2, "does not apply to the motor mode");
    CYCLE("pump", "--intake-pressure", "5e4");
    expect_error(2, "does not apply to the pump mode");
    CYCLE("--json");
    expect_error(2, "needs a MODE");
    CYCLE("motor", "pump");
    expect_error(2, "unexpected argument 'pump'");
    /* the physics' own messages: range (2), unreachable and peak (1) */
    CYCLE("motor", "--charging-close", "1");
    expect_error(2, "charging_close = 1 m^3 is not allowed");
    CYCLE("motor", "--tank-pressure", "1e5");
    expect_error(1, "exhaust pressure");
    CYCLE("undercharge", "--tank-pressure", "3e6");
    expect_error(1, "undercharging is not possible");
    CYCLE("supercharge", "--charging-open", "1500e-6");
    expect_error(1, "peak_pressure_limit");
    assert_string_equal(R.out, "");
    CYCLE("motor", "--displacement", "-1");
    expect_error(2, "displacement");
    CYCLE("motor", "--help");
    assert_int_equal(R.rc, 0);
    assert_non_null(strstr(R.out, "usage: airhybrid cycle MODE"));
    assert_non_null(strstr(R.out, "--charging-close-deg"));
    assert_non_null(strstr(R.out, "--rod-ratio"));
    assert_non_null(strstr(R.out, "--displacement"));
    assert_non_null(strstr(R.out, "after the TDC"));
}

/* ---- map ------------------------------------------------------------------------------ */

/* Splits one CSV line into fields (RFC 4180 quotes); returns the count. */
static int csv_split(const char *line, char fields[][512], int max)
{
    int n = 0;
    const char *p = line;
    for (;;) {
        char *f = fields[n];
        size_t k = 0;
        if (*p == '"') {
            for (p++; *p; p++) {
                if (*p == '"' && p[1] == '"')
                    p++;
                else if (*p == '"') {
                    p++;
                    break;
                }
                if (k < 511) f[k++] = *p;
            }
        } else {
            while (*p && *p != ',' && *p != '\n')
                if (k < 511)
                    f[k++] = *p++;
                else
                    p++;
        }
        f[k] = '\0';
        n++;
        if (*p != ',' || n == max) break;
        p++;
    }
    return n;
}

static void test_map_pump_json(void **state)
{
    (void)state;
    MAP("pump", "--tank-pressure", "1e5:2.4e6:7", "--json");
    assert_int_equal(R.rc, 0);
    json_t *a = parse_json();
    assert_true(json_is_array(a));
    assert_int_equal(json_array_size(a), 7);
    double prev_m = INFINITY, prev_z = INFINITY;
    for (size_t i = 0; i < 7; i++) {
        const json_t *o = json_array_get(a, i);
        double pt = 1e5 + (2.4e6 - 1e5) * (double)i / 6.0;
        assert_rel(jget(o, "tank_pressure_Pa"), pt, 1e-14);
        assert_null(json_object_get(o, "error"));
        /* eq 13: the clearance air re-expands to V_1, so less is inducted as p_t rises */
        double m = jget(o, "tank_mass_kg");
        assert_rel(m, pump_air(pt), 1e-11);
        assert_true(m < prev_m);
        prev_m = m;
        assert_rel(jget(o, "imep_Pa"), jget(o, "work_J") / VD, 1e-12);
        if (i == 0) continue; /* p_t = p_i: no work, zeta undefined */
        double z = jget(o, "specific_mass_kg_per_J");
        double T3 = T_I * pow(pt / P_I, (G - 1.0) / G);
        assert_rel(z, 1.0 / (CP * (T3 - T_I)), 1e-10);
        assert_true(z < prev_z);
        prev_z = z;
        assert_string_equal(json_string_value(json_object_get(o, "setting")), "default");
    }
    json_decref(a);
}

static void test_map_csv_and_unreachable_rows(void **state)
{
    (void)state;
    MAP("pump", "--tank-pressure", "1e6:3e6:5");
    assert_int_equal(R.rc, 0);
    char *save = NULL, *line;
    char fields[12][512];
    line = strtok_r(R.out, "\n", &save);
    assert_string_equal(line, "setting,tank_pressure_Pa,work_J,imep_Pa,tank_mass_kg,fuel_kg,"
                              "specific_mass_kg_per_J,brake_torque_Nm,note");
    int rows = 0;
    while ((line = strtok_r(NULL, "\n", &save))) {
        assert_int_equal(csv_split(line, fields, 12), 9);
        double pt = strtod(fields[1], NULL);
        assert_rel(pt, 1e6 + 0.5e6 * rows, 1e-12);
        if (pt <= P_I * pow(EPS, G)) {
            assert_rel(strtod(fields[4], NULL), pump_air(pt), 1e-10);
            assert_string_equal(fields[8], "");
        } else {
            /* above p_i eps^gamma the pump cannot reach the tank: empty values, a note */
            for (int k = 2; k <= 7; k++)
                assert_string_equal(fields[k], "");
            assert_non_null(strstr(fields[8], "cannot reach the tank"));
        }
        rows++;
    }
    assert_int_equal(rows, 5);

    /* undercharge: the last row is above the compression end pressure */
    MAP("undercharge", "--tank-pressure", "2e6:3e6:2", "--json");
    assert_int_equal(R.rc, 0);
    json_t *a = parse_json();
    assert_int_equal(json_array_size(a), 2);
    assert_null(json_object_get(json_array_get(a, 0), "error"));
    assert_true(isfinite(jget(json_array_get(a, 0), "efficiency")));
    const json_t *bad = json_array_get(a, 1);
    assert_non_null(
        strstr(json_string_value(json_object_get(bad, "error")), "undercharging is not possible"));
    assert_true(isnan(jget(bad, "work_J")));
    json_decref(a);

    /* a note with commas is quoted; the motor below p_e cannot run */
    MAP("motor", "--tank-pressure", "1e5:2e6:2");
    assert_int_equal(R.rc, 0);
    line = strtok_r(R.out, "\n", &save);
    line = strtok_r(NULL, "\n", &save);
    assert_int_equal(csv_split(line, fields, 12), 9);
    assert_non_null(strstr(fields[8], "exhaust pressure"));
}

static void test_map_settings(void **state)
{
    (void)state;
    double V3[] = {2.5e-4, 4e-4, 1e-3};
    MAP("motor", "--tank-pressure", "1e6:3e6:3", "--charging-close", "2.5e-4,4e-4,1e-3", "--json");
    assert_int_equal(R.rc, 0);
    json_t *a = parse_json();
    assert_int_equal(json_array_size(a), 9);
    for (int s = 0; s < 3; s++)
        for (int k = 0; k < 3; k++) {
            const json_t *o = json_array_get(a, (size_t)(3 * s + k));
            double pt = 1e6 + 1e6 * k;
            char name[64];
            snprintf(name, sizeof name, "charging-close=%g", V3[s]);
            assert_string_equal(json_string_value(json_object_get(o, "setting")), name);
            assert_rel(jget(o, "work_J"), motor_work(pt, V3[s]), 1e-12);
            assert_rel(jget(o, "specific_work_J_per_kg"),
                       motor_work(pt, V3[s]) / motor_air(pt, V3[s]), 1e-12);
            assert_rel(jget(o, "brake_torque_Nm"),
                       motor_work(pt, V3[s]) / (2.0 * PI_) - friction_torque(2000.0), 1e-12);
        }
    json_decref(a);
    /* two lists: every combination, the first list varying slowest */
    MAP("pump", "--tank-pressure", "1e6", "--intake-close", "1.5e-3,2e-3", "--charging-open-deg",
        "300,320,340");
    assert_int_equal(R.rc, 0);
    int lines = 0;
    for (const char *p = R.out; (p = strchr(p, '\n')); p++)
        lines++;
    assert_int_equal(lines, 1 + 6);
    assert_non_null(strstr(R.out, "\nintake-close=0.0015 charging-open-deg=300,1000000,"));
    assert_non_null(strstr(R.out, "\nintake-close=0.002 charging-open-deg=340,1000000,"));
}

static void test_map_errors(void **state)
{
    (void)state;
    MAP("pump");
    expect_error(2, "--tank-pressure FROM:TO:N");
    MAP("pump", "--tank-pressure", "1e6:2e6:0");
    expect_error(2, "N must be");
    MAP("pump", "--tank-pressure", "1e6:2e6:x");
    expect_error(2, "N must be");
    MAP("pump", "--tank-pressure", "1e6:2e6");
    expect_error(2, "FROM:TO:N");
    MAP("pump", "--tank-pressure", "1e6:2e6:3", "--intake-clos", "1e-3");
    expect_error(2, "did you mean --intake-close?");
    MAP("pump", "--tank-pressure", "1e6:2e6:3", "--charging-open", "1e-3,x");
    expect_error(2, "not a number");
    /* every row out of range: exit 2, with the notes printed */
    MAP("motor", "--tank-pressure", "1e6:2e6:2", "--charging-close", "5");
    expect_error(2, "could not run");
    assert_non_null(strstr(R.out, "is not allowed"));
    MAP("--help");
    assert_int_equal(R.rc, 0);
    assert_non_null(strstr(R.out, "usage: airhybrid map MODE --tank-pressure FROM:TO:N"));
}

/* Issue: V_m typed to ten digits (2.2222222222e-4 m^3, 1e-11 below 2/9 * 1e-3) was refused
 * as below V_m.  A bound copied to ten digits is the bound (numeric.h, 1e-9); a value 1e-6
 * off is still an error, and a hexadecimal number is not a number (text.h's grammar). */
static void test_rounded_bounds(void **state)
{
    (void)state;
    CYCLE("undercharge", "--charging-close", "2.2222222222e-4", "--json");
    json_t *o = cycle_ok();
    assert_close(jctl(o, "charging_close_m3"), VMIN, 1e-9 * VMIN);
    json_decref(o);
    CYCLE("motor", "--charging-close", "2.2222222222e-4", "--json");
    json_decref(cycle_ok());
    CYCLE("pump", "--charging-close", "2.2222222222e-4", "--json");
    json_decref(cycle_ok());
    CYCLE("undercharge", "--charging-close", "2.2222e-4");
    expect_error(2, "charging_close = 0.00022222 m^3 is not allowed");
    CYCLE("motor", "--rpm", "0x10");
    expect_error(2, "--rpm '0x10' is not a number (rpm expected)");
}

static int teardown(void **state)
{
    (void)state;
    free(R.out);
    free(R.err);
    R.out = R.err = NULL;
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_motor_close_at_bdc),
        cmocka_unit_test(test_motor_close_at_tdc_torque),
        cmocka_unit_test(test_motor_charging_close_follows_closed_form),
        cmocka_unit_test(test_pump_closed_forms),
        cmocka_unit_test(test_conventional_closed_forms),
        cmocka_unit_test(test_every_mode_runs_with_defaults),
        cmocka_unit_test(test_valve_options_reach_their_fields),
        cmocka_unit_test(test_crank_angles),
        cmocka_unit_test(test_rpm_sets_friction),
        cmocka_unit_test(test_cycle_errors),
        cmocka_unit_test(test_map_pump_json),
        cmocka_unit_test(test_map_csv_and_unreachable_rows),
        cmocka_unit_test(test_map_settings),
        cmocka_unit_test(test_map_errors),
        cmocka_unit_test(test_rounded_bounds),
    };
    return cmocka_run_group_tests(tests, NULL, teardown);
}
