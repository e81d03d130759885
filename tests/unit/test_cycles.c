/* test_cycles.c — the ideal cycles of every mode (eqs 1-49) against closed forms derived
 * here by hand, the first and second laws process by process, and the limiting cases. */
#include <string.h>

#include "ahtest.h"
#include "cycle.h"

static ah_engine E;
static char err[512];

static int setup(void **state)
{
    (void)state;
    ah_engine_defaults(&E);
    return 0;
}

static ah_controls ctl(void)
{
    ah_controls c;
    ah_controls_default(&c);
    return c;
}

/* --- closed forms written out from the paper's equations ------------------------------ */

/* Motor closing at V_3 >= V_m with p_3 = p_t, exhaust at BDC (eqs 7, 9, 10):
 * W = p_t (V_3 - V_m) + (p_t V_3 - p_4 V_M)/(gamma-1) - p_e (V_M - V_m), p_4 = p_t (V_3/V_M)^g */
static double motor_work(double pt, double V3)
{
    double g = 1.4, Vm = 2000e-6 / 9.0, VM = Vm + 2000e-6, pe = 0.11e6;
    double p4 = pt * pow(V3 / VM, g);
    return pt * (V3 - Vm) + (pt * V3 - p4 * VM) / (g - 1.0) - pe * (VM - Vm);
}

/* Tank air per motor cycle: constant-volume fill of V_m from p_e to p_t, m = V dp/(g r T_t)
 * (eq 3 with eq 2), then V_3 - V_m at p_t and T_t (eq 5). */
static double motor_air(double pt, double Tt, double V3)
{
    double g = 1.4, r = 288.0, Vm = 2000e-6 / 9.0, pe = 0.11e6;
    return (Vm * (pt - pe) / g + pt * (V3 - Vm)) / (r * Tt);
}

static void test_motor_closed_forms(void **state)
{
    (void)state;
    double Vm = E.v_min, VM = E.v_max;
    double pts[] = {0.5e6, 1.0e6, 2.0e6, 2.5e6};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
        double V3s[] = {Vm, 0.5 * (Vm + VM), VM, ah_motor_full_expansion_volume(&E, pts[i])};
        for (size_t j = 0; j < 4; j++) {
            ah_controls c = ctl();
            c.charging_close = V3s[j];
            ah_cycle cy;
            assert_int_equal(ah_cycle_motor(&E, (ah_reservoir){pts[i], 300.0}, &c, &cy, err,
                                            sizeof err),
                             AH_OK);
            assert_rel(cy.work, motor_work(pts[i], V3s[j]), 1e-12);
            assert_rel(-cy.tank_mass, motor_air(pts[i], 300.0, V3s[j]), 1e-12);
            assert_int_equal(cy.revolutions, 1);
            assert_true(cy.fuel == 0.0);
        }
    }
    /* the figure: closing at V_m alone leaves ~71 N m indicated at 2 MPa */
    ah_controls c = ctl();
    c.charging_close = Vm;
    ah_cycle cy;
    ah_cycle_motor(&E, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err);
    assert_close(cy.work / (2.0 * 3.14159265358979323846), 71.42, 0.01);
}

static void test_motor_full_expansion_and_low_load(void **state)
{
    (void)state;
    ah_cycle cy;
    ah_controls c = ctl();
    assert_int_equal(ah_cycle_motor(&E, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err),
                     AH_OK);
    /* full expansion: point 4 sits at the exhaust pressure */
    int found = 0;
    for (int i = 0; i < cy.n_points; i++)
        if (strcmp(cy.points[i].label, "4") == 0) {
            assert_rel(cy.points[i].p, 0.11e6, 1e-12);
            found = 1;
        }
    assert_true(found);

    /* low load: V_3 = V_m, p_3 < p_t; the work is linear in p_3 (eqs 8-10 with V_3 = V_m):
     * W = p_3 V_m (1 - eps^(1-g))/(g-1) - p_e V_d, zero at p_3* below */
    double g = 1.4, eps = 10.0, Vm = E.v_min, Vd = E.displacement, pe = 0.11e6;
    double k1 = Vm * (1.0 - pow(eps, 1.0 - g)) / (g - 1.0);
    double p0 = pe * Vd / k1;
    c = ctl();
    c.charging_close_pressure = p0;
    assert_int_equal(ah_cycle_motor(&E, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err),
                     AH_OK);
    assert_close(cy.work, 0.0, 1e-9);
    assert_rel(-cy.tank_mass, Vm * (p0 - pe) / (g * 288.0 * 300.0), 1e-12);
    c.charging_close_pressure = 1e6;
    ah_cycle_motor(&E, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err);
    assert_rel(cy.work, 1e6 * k1 - pe * Vd, 1e-12);
}

static void test_motor_limit_no_work(void **state)
{
    (void)state;
    /* p_t -> p_e: full expansion closes at BDC and the cycle does no work */
    ah_cycle cy;
    ah_controls c = ctl();
    assert_int_equal(
        ah_cycle_motor(&E, (ah_reservoir){0.11e6 * (1 + 1e-9), 300.0}, &c, &cy, err, sizeof err),
        AH_OK);
    assert_close(cy.work, 0.0, 1e-5);
    assert_int_equal(ah_cycle_motor(&E, (ah_reservoir){0.11e6, 300.0}, &c, &cy, err, sizeof err),
                     AH_ERR_UNREACHABLE);
    assert_non_null(strstr(err, "exhaust pressure"));
}

/* Pump (eqs 12-19): all the inducted air p_i (V_2 - V_1)/(r T_i) goes to the tank at
 * T_3 = T_i (p_t/p_i)^((g-1)/g), and the work absorbed is that of an ideal compressor,
 * dm c_p (T_3 - T_i): the clearance air gives back its compression work. */
static void test_pump_closed_forms(void **state)
{
    (void)state;
    double g = 1.4, r = 288.0, cp = g * r / (g - 1.0), pi = 0.1e6, Ti = 300.0;
    double pts[] = {0.3e6, 1.0e6, 2.0e6, 2.4e6};
    for (size_t i = 0; i < 4; i++) {
        double pt = pts[i];
        double V1 = E.v_min * pow(pt / pi, 1.0 / g);
        double T3 = Ti * pow(pt / pi, (g - 1.0) / g);
        double V2s[] = {E.v_max, 0.5 * (V1 + E.v_max)};
        for (int j = 0; j < 2; j++) {
            ah_controls c = ctl();
            if (j) c.intake_close = V2s[j];
            ah_cycle cy;
            assert_int_equal(
                ah_cycle_pump(&E, (ah_reservoir){pt, 300.0}, &c, &cy, err, sizeof err), AH_OK);
            double dm = pi * (V2s[j] - V1) / (r * Ti);
            assert_rel(cy.tank_mass, dm, 1e-12);
            assert_rel(cy.work, -dm * cp * (T3 - Ti), 1e-11);
            assert_rel(cy.tank_in_temperature, T3, 1e-12);
            /* eq 20 */
            assert_rel(ah_cycle_specific_mass(&cy), 1.0 / (cp * (T3 - Ti)), 1e-11);
        }
    }
}

static void test_pump_limits(void **state)
{
    (void)state;
    /* p_t = p_i: the full swept mass for no work */
    ah_cycle cy;
    ah_controls c = ctl();
    assert_int_equal(ah_cycle_pump(&E, (ah_reservoir){0.1e6, 300.0}, &c, &cy, err, sizeof err),
                     AH_OK);
    assert_rel(cy.tank_mass, 0.1e6 * E.displacement / (288.0 * 300.0), 1e-12);
    assert_close(cy.work, 0.0, 1e-9);
    /* above the compression end pressure p_i eps^g the pump cannot reach the tank */
    double pmax = 0.1e6 * pow(10.0, 1.4);
    assert_int_equal(
        ah_cycle_pump(&E, (ah_reservoir){pmax * 1.01, 300.0}, &c, &cy, err, sizeof err),
        AH_ERR_UNREACHABLE);
    /* Figure 4 variants brake harder than the natural opening with the same mass */
    ah_cycle base, adv, noexp;
    ah_cycle_pump(&E, (ah_reservoir){2e6, 300.0}, &c, &base, err, sizeof err);
    c.charging_open = 1000e-6;
    assert_int_equal(ah_cycle_pump(&E, (ah_reservoir){2e6, 300.0}, &c, &adv, err, sizeof err),
                     AH_OK);
    assert_true(adv.work < base.work);
    assert_rel(adv.tank_mass, base.tank_mass, 1e-9);
    c = ctl();
    c.exhaust_open = E.v_min;
    assert_int_equal(ah_cycle_pump(&E, (ah_reservoir){2e6, 300.0}, &c, &noexp, err, sizeof err),
                     AH_OK);
    assert_true(noexp.work < base.work);
    c = ctl();
    c.charging_open = 240e-6; /* retarded: over-compression above p_t */
    ah_cycle ret;
    assert_int_equal(ah_cycle_pump(&E, (ah_reservoir){2e6, 300.0}, &c, &ret, err, sizeof err),
                     AH_OK);
    assert_true(ret.work < base.work && ret.peak_pressure > 2e6);
}

/* Conventional cycle with all heat at constant volume (eps_v = 1) is the Otto cycle, whose
 * closed part converts 1 - eps^(1-g) of the heat; all at constant pressure (eps_v = 0) is
 * the Diesel cycle, 1 - eps^(1-g) (rho^g - 1)/(g (rho - 1)) with cut-off ratio rho.  The
 * pumping loop adds (p_i - p_e) V_M (docs/model.md, gas exchange). */
static void test_conventional_otto_diesel(void **state)
{
    (void)state;
    double g = 1.4, r = 288.0, cp = g * r / (g - 1.0), eps = 10.0;
    double pis[] = {0.1e6, 0.04e6};
    for (int k = 0; k < 2; k++) {
        double pi = pis[k];
        double m = pi * E.v_max / (r * 300.0);
        double mf = m / 14.6;
        double Q = 0.8 * mf * 42.5e6;
        ah_engine e2 = E;
        e2.eps_v = 1.0;
        e2.peak_pressure_limit = 50e6; /* constant-volume heat release peaks near 14 MPa */
        ah_controls c = ctl();
        c.intake_pressure = pi;
        ah_cycle cy;
        assert_int_equal(ah_cycle_conventional(&e2, &c, &cy, err, sizeof err), AH_OK);
        double pump = (pi - 0.11e6) * E.v_max;
        assert_rel(cy.work, Q * (1.0 - pow(eps, 1.0 - g)) + pump, 1e-12);
        assert_rel(cy.fuel, mf, 1e-14);
        e2.eps_v = 0.0;
        assert_int_equal(ah_cycle_conventional(&e2, &c, &cy, err, sizeof err), AH_OK);
        double T2 = 300.0 * pow(eps, g - 1.0);
        double rho = 1.0 + Q / (m * cp * T2);
        double eta = 1.0 - pow(eps, 1.0 - g) * (pow(rho, g) - 1.0) / (g * (rho - 1.0));
        assert_rel(cy.work, Q * eta + pump, 1e-12);
    }
}

static void test_conventional_table_i_point(void **state)
{
    (void)state;
    /* Table I at wide-open throttle, hand-computed: m_1 = p_i V_M/(r T_i) = 2.572016e-3 kg,
     * T_2 = 300 * 10^0.4 = 753.57 K, T_3 = T_2 + Q_v/(m c_v) = 2370.77 K, p_3 = 7.9026 MPa */
    ah_cycle cy;
    ah_controls c = ctl();
    assert_int_equal(ah_cycle_conventional(&E, &c, &cy, err, sizeof err), AH_OK);
    assert_close(cy.peak_pressure, 7.9026e6, 0.0001e6);
    assert_close(cy.intake_mass, 2.572016e-3, 1e-9);
    assert_close(cy.peak_temperature, 3525.9, 0.1);
    assert_int_equal(cy.revolutions, 2);
    /* efficiency of eq 49: work over m_f Q_LHV */
    assert_rel(ah_cycle_efficiency(&E, &cy), cy.work / (cy.fuel * 42.5e6), 1e-15);
}

static void test_fourstroke_limits(void **state)
{
    (void)state;
    ah_cycle conv, sup, und;
    ah_controls c = ctl();
    ah_cycle_conventional(&E, &c, &conv, err, sizeof err);
    /* supercharging with no tank air is the conventional cycle at wide-open throttle */
    assert_int_equal(ah_cycle_supercharge(&E, (ah_reservoir){2e6, 300.0}, &c, &sup, err,
                                          sizeof err),
                     AH_OK);
    assert_rel(sup.work, conv.work, 1e-13);
    assert_rel(sup.fuel, conv.fuel, 1e-13);
    assert_true(sup.tank_mass == 0.0);
    /* undercharging with V_12 = V_10 (the default) likewise */
    assert_int_equal(ah_cycle_undercharge(&E, (ah_reservoir){2e6, 300.0}, &c, &und, err,
                                          sizeof err),
                     AH_OK);
    assert_rel(und.work, conv.work, 1e-12);
    assert_close(und.tank_mass, 0.0, 1e-18);
    /* undercharging that closes at V_m: the air between V_10 (eq 43) and V_m goes to the
     * tank at T_10 = T_i (p_t/p_i)^((g-1)/g) (eq 44 with T_12 = T_10), and the least work is
     * about 80 % of full load at 2 MPa (the figure) */
    c.charging_close = E.v_min;
    assert_int_equal(ah_cycle_undercharge(&E, (ah_reservoir){2e6, 300.0}, &c, &und, err,
                                          sizeof err),
                     AH_OK);
    double g = 1.4, V10 = E.v_max * pow(0.1e6 / 2e6, 1.0 / g);
    double m1 = 0.1e6 * E.v_max / (288.0 * 300.0);
    assert_rel(und.tank_mass, m1 * (1.0 - E.v_min / V10), 1e-12);
    assert_rel(und.tank_in_temperature, 300.0 * pow(20.0, (g - 1.0) / g), 1e-12);
    assert_close(und.work / conv.work, 0.80, 0.01);
    /* undercharging cannot run where compression does not reach the tank */
    c = ctl();
    c.intake_pressure = 0.05e6;
    assert_int_equal(ah_cycle_undercharge(&E, (ah_reservoir){2e6, 300.0}, &c, &und, err,
                                          sizeof err),
                     AH_ERR_UNREACHABLE);
    assert_non_null(strstr(err, "undercharging is not possible"));
}

static void test_supercharge_tank_air_and_peak(void **state)
{
    (void)state;
    /* the tank air of eq 25: constant-volume fill of V_10 from p_10 to p_t, m = V dp/(g r T_t) */
    double g = 1.4, r = 288.0, V10 = 400e-6;
    double p10 = 0.1e6 * pow(E.v_max / V10, g);
    ah_controls c = ctl();
    c.charging_open = V10;
    ah_cycle cy;
    ah_engine e2 = E;
    e2.peak_pressure_limit = 50e6;
    assert_int_equal(
        ah_cycle_supercharge(&e2, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err), AH_OK);
    assert_rel(-cy.tank_mass, V10 * (2e6 - p10) / (g * r * 300.0), 1e-12);
    /* more air, more fuel (stoichiometric), more work than conventional */
    ah_cycle conv;
    ah_controls d = ctl();
    ah_cycle_conventional(&E, &d, &conv, err, sizeof err);
    assert_true(cy.work > conv.work && cy.fuel > conv.fuel);
    /* closing after the cylinder reached p_t pushes cylinder air back into the tank: it carries
     * the cylinder's state, so T_12 = T_11 and m_12 = m_11 V_12 / V_10 (the consistent form of
     * eqs 26-28; the paper's eq 27 with the tank's enthalpy would give 3.22 g at 646 K here) */
    c.charging_close = 300e-6;
    assert_int_equal(
        ah_cycle_supercharge(&e2, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err), AH_OK);
    const ah_point *p11 = NULL, *p12 = NULL;
    for (int i = 0; i < cy.n_points; i++) {
        if (strcmp(cy.points[i].label, "11") == 0) p11 = &cy.points[i];
        if (strcmp(cy.points[i].label, "12") == 0) p12 = &cy.points[i];
    }
    assert_non_null(p11);
    assert_non_null(p12);
    assert_rel(p12->T, p11->T, 1e-13);
    assert_rel(p12->m, p11->m * 300e-6 / V10, 1e-13);
    assert_close(p12->m * 1e3, 4.153, 0.001); /* hand value, docs/model.md 3.4 */
    assert_close(p11->T, 501.6, 0.1);
    c.charging_close = NAN;
    /* opening early in compression exceeds the peak-pressure limit and says so */
    c.charging_open = 1500e-6;
    assert_int_equal(
        ah_cycle_supercharge(&E, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err),
        AH_ERR_PEAK);
    assert_non_null(strstr(err, "peak_pressure_limit"));
}

/* --- first and second law, process by process, over a grid -------------------------- */

static double U(const ah_point *p)
{
    return p->p * p->V / (1.4 - 1.0); /* c_v m T = p V / (gamma - 1) */
}

static void check_laws(const ah_cycle *cy, const char *what)
{
    double scale = 0.0;
    for (int i = 0; i < cy->n_points; i++) {
        scale = fmax(scale, fabs(U(&cy->points[i])));
        scale = fmax(scale, fabs(cy->procs[i].h_in) + fabs(cy->procs[i].h_out));
    }
    double sgen = 0.0, min_mass = 0.0;
    for (int i = 0; i < cy->n_points; i++) {
        const ah_point *a = &cy->points[i], *b = &cy->points[(i + 1) % cy->n_points];
        const ah_process *pr = &cy->procs[i];
        double dU = U(b) - U(a);
        double rhs = pr->heat - pr->work + pr->h_in - pr->h_out;
        if (!(fabs(dU - rhs) <= 1e-9 * scale))
            fail_msg("%s: first law fails on %s -> %s: dU = %.12g J, Q - W + H_in - H_out = "
                     "%.12g J",
                     what, a->label, b->label, dU, rhs);
        /* mass balance of the process */
        double dm = b->m - a->m - (pr->m_in - pr->m_out);
        if (!(fabs(dm) <= 1e-12 * (a->m + b->m + 1e-9)))
            fail_msg("%s: mass balance fails on %s -> %s (%g kg)", what, a->label, b->label, dm);
        /* isentropes keep p V^g fixed */
        if (pr->kind == AH_PROC_ISENTROPE) {
            double q = a->p * pow(a->V, 1.4), s = b->p * pow(b->V, 1.4);
            if (!(fabs(q - s) <= 1e-11 * q))
                fail_msg("%s: %s -> %s is not an isentrope", what, a->label, b->label);
        }
        if (!(pr->s_gen >= -1e-12 * (a->m + b->m) * 1000.0))
            fail_msg("%s: entropy destroyed on %s -> %s: %g J/K", what, a->label, b->label,
                     pr->s_gen);
        sgen += pr->s_gen;
        if (b->m < min_mass) min_mass = b->m;
    }
    assert_true(min_mass >= 0.0);
    if (!(sgen >= -1e-12)) fail_msg("%s: cycle entropy generated %g J/K < 0", what, sgen);
    /* over the whole cycle: mass in = mass out */
    double in = cy->intake_mass, out = cy->exhaust_mass + cy->tank_mass;
    if (!(fabs(in - out) <= 1e-12 * (fabs(in) + fabs(out)) + 1e-16))
        fail_msg("%s: cycle mass balance %g in, %g out", what, in, out);
    /* over the whole cycle: W = Q + H_intake + (-H_exhaust) - H_tank */
    double W = cy->heat + cy->intake_enthalpy - cy->exhaust_enthalpy - cy->tank_enthalpy;
    if (!(fabs(W - cy->work) <= 1e-9 * scale))
        fail_msg("%s: cycle first law: W = %.12g J, enthalpy + heat give %.12g J", what,
                 cy->work, W);
}

static void test_laws_over_grid(void **state)
{
    (void)state;
    char what[160];
    int n = 0;
    for (double pt = 0.2e6; pt <= 2.5e6 + 1; pt += 0.1e6) {
        ah_reservoir tk = {pt, 300.0 + 400.0 * (pt - 0.2e6) / 2.3e6}; /* hot tanks too */
        ah_cycle cy;
        ah_controls c;
        /* motor: low branch and high branch */
        for (int j = 0; j <= 10; j++) {
            c = ctl();
            if (j < 5)
                c.charging_close_pressure = 0.11e6 + (pt - 0.11e6) * j / 5.0;
            else
                c.charging_close = E.v_min + (E.v_max - E.v_min) * (j - 5) / 5.0;
            if (ah_cycle_motor(&E, tk, &c, &cy, err, sizeof err) == AH_OK) {
                snprintf(what, sizeof what, "motor p_t=%g j=%d", pt, j);
                check_laws(&cy, what);
                n++;
            }
        }
        /* pump: intake closing, opening advance/retard, closing retard, no expansion */
        double V3n = ah_pump_natural_opening_volume(&E, pt);
        for (int j = 0; j < 8; j++) {
            c = ctl();
            switch (j) {
            case 1: c.intake_close = 0.5 * (E.v_max + E.v_min * pow(pt / 0.1e6, 1 / 1.4)); break;
            case 2: c.charging_open = V3n + 0.5 * (E.v_max - V3n); break;
            case 3: c.charging_open = E.v_max; break;
            case 4: c.charging_open = 0.5 * (V3n + E.v_min); break;
            case 5: c.charging_close = E.v_min + 0.3 * (V3n - E.v_min); break;
            case 6: c.exhaust_open = E.v_min; break;
            case 7: c.exhaust_open = E.v_min * 1.2; break;
            default: break;
            }
            ah_status rc = ah_cycle_pump(&E, tk, &c, &cy, err, sizeof err);
            if (rc == AH_OK || rc == AH_ERR_PEAK) {
                snprintf(what, sizeof what, "pump p_t=%g j=%d", pt, j);
                check_laws(&cy, what);
                n++;
            }
        }
        /* four-stroke modes */
        for (int j = 0; j < 6; j++) {
            c = ctl();
            c.intake_pressure = 0.02e6 + 0.016e6 * j;
            if (ah_cycle_conventional(&E, &c, &cy, err, sizeof err) == AH_OK) {
                snprintf(what, sizeof what, "conventional p_i=%g", c.intake_pressure);
                check_laws(&cy, what);
                n++;
            }
            c = ctl();
            c.charging_close = E.v_min + 0.2 * j * (E.v_max * pow(0.1e6 / pt, 1 / 1.4) - E.v_min);
            if (ah_cycle_undercharge(&E, tk, &c, &cy, err, sizeof err) == AH_OK) {
                snprintf(what, sizeof what, "undercharge p_t=%g j=%d", pt, j);
                check_laws(&cy, what);
                n++;
            }
            c = ctl();
            double v10 = fmax(E.v_min, E.v_max * pow(0.1e6 / pt, 1 / 1.4));
            c.charging_open = v10 + 0.1 * j * (E.v_max - v10);
            c.charging_close = c.charging_open - 0.1 * (c.charging_open - E.v_min);
            ah_status rc = ah_cycle_supercharge(&E, tk, &c, &cy, err, sizeof err);
            if (rc == AH_OK || rc == AH_ERR_PEAK) {
                snprintf(what, sizeof what, "supercharge p_t=%g j=%d", pt, j);
                check_laws(&cy, what);
                n++;
            }
        }
        assert_int_equal(ah_cycle_cutoff(&E, &cy, err, sizeof err), AH_OK);
        check_laws(&cy, "cutoff");
    }
    assert_true(n > 600); /* the grid really ran */
}

static void test_quality_control_fuel(void **state)
{
    (void)state;
    ah_engine q = E;
    q.control = AH_CONTROL_QUALITY;
    ah_engine_init(&q, err, sizeof err);
    ah_controls c = ctl();
    c.fuel_mass = 5e-5;
    ah_cycle cy;
    assert_int_equal(ah_cycle_conventional(&q, &c, &cy, err, sizeof err), AH_OK);
    assert_rel(cy.fuel, 5e-5, 1e-15);
    assert_rel(cy.intake_mass, 0.1e6 * q.v_max / (288.0 * 300.0), 1e-12); /* unthrottled */
    c.fuel_mass = 1.0; /* far richer than afr_rich */
    assert_int_equal(ah_cycle_conventional(&q, &c, &cy, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "fuel_mass"));
}

static void test_range_errors(void **state)
{
    (void)state;
    ah_cycle cy;
    ah_controls c = ctl();
    c.charging_close = 1.0;
    assert_int_equal(ah_cycle_motor(&E, (ah_reservoir){2e6, 300.0}, &c, &cy, err, sizeof err),
                     AH_ERR_RANGE);
    assert_non_null(strstr(err, "charging_close = 1 m^3"));
    c = ctl();
    c.intake_pressure = 0.2e6;
    assert_int_equal(ah_cycle_conventional(&E, &c, &cy, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "intake_pressure"));
    c = ctl();
    assert_int_equal(ah_cycle_motor(&E, (ah_reservoir){NAN, 300.0}, &c, &cy, err, sizeof err),
                     AH_ERR_RANGE);
    ah_mode m;
    assert_int_equal(ah_mode_parse("undercharge", &m), 0);
    assert_int_equal(m, AH_MODE_UNDERCHARGE);
    assert_int_equal(ah_mode_parse("turbo", &m), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_motor_closed_forms),
        cmocka_unit_test(test_motor_full_expansion_and_low_load),
        cmocka_unit_test(test_motor_limit_no_work),
        cmocka_unit_test(test_pump_closed_forms),
        cmocka_unit_test(test_pump_limits),
        cmocka_unit_test(test_conventional_otto_diesel),
        cmocka_unit_test(test_conventional_table_i_point),
        cmocka_unit_test(test_fourstroke_limits),
        cmocka_unit_test(test_supercharge_tank_air_and_peak),
        cmocka_unit_test(test_laws_over_grid),
        cmocka_unit_test(test_quality_control_fuel),
        cmocka_unit_test(test_range_errors),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
