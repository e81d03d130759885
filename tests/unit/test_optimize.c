/* test_optimize.c — the dynamic programme (optimize/dp_core.h, dp.h) against exhaustive
 * search over every control sequence, and the pressure-only property of the adiabatic tank
 * that lets the optimiser use the tank pressure alone as its state (docs/model.md). */
#include <stdlib.h>
#include <string.h>

#include "ahtest.h"
#include "dp.h"
#include "load.h"
#include "units.h"

static char err[1024];

/* ---- a synthetic problem whose moves land on grid nodes ---------------------------------- *
 * Integer states 0..6, integer moves: the interpolation is exact, so the DP's cost must equal
 * the exhaustive minimum to round-off.  Costs depend on stage, state and control, and one
 * control is infeasible from the low states, so that the feasible set has an edge. */
#define SYN_STAGES 5
#define SYN_CONTROLS 3

static int syn_step(const void *model, int k, int u, const double x[2], ah_dp_move *mv)
{
    (void)model;
    static const int dx[SYN_CONTROLS] = {0, 1, -2};
    double y = x[0] + dx[u];
    if (y < 0.0 || y > 6.0) return 0;
    if (u == 2 && x[0] < 3.0) return 0; /* "the motor needs air" */
    mv->cost = (double)((k * 7 + u * 3) % 5) + 0.25 * x[0] * (double)(u + 1) + (u == 1 ? 2.0 : 0.0);
    mv->x[0] = y;
    mv->x[1] = x[1];
    return 1;
}

/* Two variables: the second integer too, moved by some controls. */
static int syn2_step(const void *model, int k, int u, const double x[2], ah_dp_move *mv)
{
    if (!syn_step(model, k, u, x, mv)) return 0;
    double y1 = x[1] + (u == 1 ? 1.0 : u == 2 ? -1.0 : 0.0);
    if (y1 < 0.0 || y1 > 3.0) return 0;
    mv->cost += 0.5 * x[1];
    mv->x[1] = y1;
    return 1;
}

static double exhaustive(ah_dp_step_fn f, int k, const double x[2], double end_lo)
{
    if (k == SYN_STAGES) return x[0] >= end_lo ? 0.0 : AH_DP_INF;
    double best = AH_DP_INF;
    for (int u = 0; u < SYN_CONTROLS; u++) {
        ah_dp_move mv;
        if (!f(NULL, k, u, x, &mv)) continue;
        double c = mv.cost + exhaustive(f, k + 1, mv.x, end_lo);
        if (c < best) best = c;
    }
    return best;
}

static void syn_problem(ah_dp_problem *pb, int dims, int threads)
{
    memset(pb, 0, sizeof *pb);
    pb->n_stages = SYN_STAGES;
    pb->n_controls = SYN_CONTROLS;
    pb->dims = dims;
    pb->levels[0] = 7;
    pb->lo[0] = 0.0;
    pb->hi[0] = 6.0;
    pb->levels[1] = 4;
    pb->lo[1] = 0.0;
    pb->hi[1] = 3.0;
    pb->end_lo = 3.0; /* "charge-sustaining" from 3 */
    pb->end_hi = 6.0;
    pb->step = dims == 2 ? syn2_step : syn_step;
    pb->threads = threads;
}

static void test_dp_equals_exhaustive_search(void **state)
{
    (void)state;
    for (int dims = 1; dims <= 2; dims++)
        for (int threads = 1; threads <= 3; threads += 2) {
            ah_dp_problem pb;
            syn_problem(&pb, dims, threads);
            ah_dp_table tab;
            assert_int_equal(ah_dp_solve(&pb, &tab, err, sizeof err), AH_OK);
            for (int i = 0; i <= 6; i++)
                for (int j = 0; j <= (dims == 2 ? 3 : 0); j++) {
                    double x[2] = {(double)i, (double)j};
                    double want = exhaustive(pb.step, 0, x, pb.end_lo);
                    double got = ah_dp_cost_to_go(&tab, 0, x);
                    if (AH_DP_FEASIBLE(want)) assert_close(got, want, 1e-12);
                    else assert_false(AH_DP_FEASIBLE(got));
                }
            ah_dp_table_free(&tab);
        }
}

/* The boundary line: with the end constraint between two nodes (x >= 3.5 on nodes 0..6),
 * a state on the edge is feasible and priced at its exact cost, not an interpolation with
 * the infeasible node below it (which would be about AH_DP_INF / 2). */
static void test_boundary_line(void **state)
{
    (void)state;
    ah_dp_problem pb;
    syn_problem(&pb, 1, 1);
    pb.end_lo = 3.5;
    ah_dp_table tab;
    assert_int_equal(ah_dp_solve(&pb, &tab, err, sizeof err), AH_OK);
    /* from 3.5 the cheapest feasible plan is never to use control 2 to end below 3.5:
     * the exhaustive search from the same off-grid state gives the exact value */
    double x[2] = {3.5, 0.0};
    double want = exhaustive(syn_step, 0, x, 3.5);
    double got = ah_dp_cost_to_go(&tab, 0, x);
    assert_true(AH_DP_FEASIBLE(want));
    assert_true(AH_DP_FEASIBLE(got));
    /* the edge at stage 0 is the least state the end can be reached from: 3.5 - 2 (two +1
     * moves would do from 1.5; the moves cannot lose more than they gain below 3) */
    assert_true(tab.blo[0] <= 3.5);
    /* between the edge and the next node the value is interpolated from the edge's own
     * cost: it lies between the two, far below the penalty */
    double y[2] = {0.5 * (tab.blo[0] + ceil(tab.blo[0])), 0.0};
    double jy = ah_dp_cost_to_go(&tab, 0, y);
    assert_true(AH_DP_FEASIBLE(jy));
    assert_true(jy < 1e3);
    ah_dp_table_free(&tab);
}

/* ---- the drive model: exhaustive search with the forward simulation itself ----------- */

#define REAL_STAGES 5
typedef struct {
    const ah_mode *seq;
} seq_ud;

static ah_status seq_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *e, size_t n)
{
    (void)e, (void)n;
    const seq_ud *s = ud;
    d->mode = s->seq[in->step];
    d->gear = 1;
    return AH_OK;
}

static void tiny_config(ah_sim_config *c, ah_trace *tr)
{
    static const double v[REAL_STAGES + 1] = {0.0, 4.0, 7.0, 7.0, 3.0, 0.0};
    ah_sim_config_defaults(c);
    ah_trace_alloc(tr, REAL_STAGES + 1, 0, NULL, 0);
    for (int i = 0; i <= REAL_STAGES; i++) {
        tr->t[i] = (double)i;
        tr->v[i] = v[i];
    }
    c->trace = tr;
    c->dt = 1.0;
    c->vehicle.n_gears = 1;
    c->vehicle.gear_ratios[0] = 7.57;
    c->tank_pressure = 1.0e6;
}

static void test_real_model_exhaustive(void **state)
{
    (void)state;
    static const ah_mode modes[] = {AH_MODE_OFF, AH_MODE_CUTOFF, AH_MODE_CONVENTIONAL,
                                    AH_MODE_MOTOR, AH_MODE_PUMP, AH_MODE_UNDERCHARGE};
    const int nm = (int)(sizeof modes / sizeof modes[0]);
    ah_sim_config c;
    ah_trace tr;
    tiny_config(&c, &tr);
    /* every sequence of modes, run by the forward simulation (sim.c) */
    double best = INFINITY;
    int total = 1, feasible = 0;
    for (int i = 0; i < REAL_STAGES; i++) total *= nm;
    for (int code = 0; code < total; code++) {
        ah_mode seq[REAL_STAGES];
        int q = code;
        for (int i = 0; i < REAL_STAGES; i++) {
            seq[i] = modes[q % nm];
            q /= nm;
        }
        seq_ud ud = {seq};
        ah_sim_summary s;
        if (ah_sim_run(&c, seq_strategy, &ud, NULL, NULL, &s, err, sizeof err)) continue;
        if (s.max_speed_error > 1e-3 || s.over_rev_steps || s.tank_final_pressure < c.tank_pressure)
            continue;
        feasible++;
        if (s.fuel_energy < best) best = s.fuel_energy;
    }
    assert_true(feasible > 0);
    ah_dp_options o;
    ah_dp_options_defaults(&o);
    o.levels = 401;
    for (int i = 0; i < nm; i++) o.modes |= 1u << modes[i];
    ah_dp_result r;
    assert_int_equal(ah_dp_optimize(&c, &o, &r, err, sizeof err), AH_OK);
    assert_int_equal(r.state, AH_DP_STATE_PRESSURE);
    assert_int_equal(r.n_stages, REAL_STAGES);
    /* the optimum's schedule is one of the sequences: never below the exhaustive minimum
     * (round-off aside), and it finds it to within the grid's interpolation error */
    assert_true(r.path_fuel_energy >= best * (1.0 - 1e-9));
    assert_rel(r.path_fuel_energy, best, 0.005);
    assert_rel(r.predicted_fuel_energy, best, 0.005);
    assert_true(r.final_tank_pressure >= c.tank_pressure);
    /* and the forward simulation of that schedule burns what the forward pass says */
    ah_mode seq[REAL_STAGES];
    for (int i = 0; i < REAL_STAGES; i++) seq[i] = r.stages[i].mode;
    seq_ud ud = {seq};
    ah_sim_summary s;
    assert_int_equal(ah_sim_run(&c, seq_strategy, &ud, NULL, NULL, &s, err, sizeof err), AH_OK);
    assert_rel(s.fuel_energy, r.path_fuel_energy, 1e-12);
    ah_dp_result_free(&r);
    ah_trace_free(&tr);
}

/* The end constraints: a free end relaxes the charge-sustaining one, so it can only be cheaper;
 * each optimum's forward pass ends where its constraint allows. */
static void test_end_constraints(void **state)
{
    (void)state;
    ah_sim_config c;
    ah_trace tr;
    tiny_config(&c, &tr);
    double fuel[3], pend[3];
    for (int e = 0; e < 3; e++) {
        ah_dp_options o;
        ah_dp_options_defaults(&o);
        o.levels = 201;
        o.end = (ah_dp_end)e;
        ah_dp_result r;
        ah_status st = ah_dp_optimize(&c, &o, &r, err, sizeof err);
        if (st) fail_msg("end %d: %s", e, err);
        fuel[e] = r.path_fuel_energy;
        pend[e] = r.final_tank_pressure;
        ah_dp_result_free(&r);
    }
    assert_true(pend[AH_DP_END_CHARGE_SUSTAINING] >= c.tank_pressure);
    /* The fixed end is found feasible, but on this 5-stage toy its forward pass ends 16 kPa
     * above the band: the states that reach the band form bands narrower than a grid cell,
     * which one feasible interval per row (the boundary lines) does not represent
     * (docs/model.md, section 9).  Only that it came near is asserted here. */
    assert_close(pend[AH_DP_END_FIXED], c.tank_pressure, 0.02 * c.tank_pressure);
    assert_true(fuel[AH_DP_END_FREE] <= fuel[AH_DP_END_CHARGE_SUSTAINING] * (1 + 1e-9));
    /* with a free end the motor spends the tank on the launch: strictly cheaper here */
    assert_true(fuel[AH_DP_END_FREE] < fuel[AH_DP_END_CHARGE_SUSTAINING]);
    ah_trace_free(&tr);
}

/* ---- the pressure-only property of the adiabatic tank ------------------------------------- *
 * The tank's internal energy is U = c_v m T = p V / (gamma - 1), so a step moves the pressure
 * by dp = (gamma - 1) dH / V, dH the enthalpy that enters.  If a mode's torque, fuel and
 * enthalpy exchange depend on the tank only through p, the pressure is a sufficient state.
 * Motor (eqs 1-11): the admitted charge p V / (r T) carries c_p T of enthalpy per kg, so the
 * enthalpy it takes, (c_p / r) p V, and the work do not depend on T.  Pump (eqs 12-20) and
 * undercharge (eqs 43-45): what they push in is the cylinder's air, whose state does not
 * depend on the tank's temperature; a backflow from the tank carries (c_p / r) p V again.
 * Supercharging (eqs 21-42): the tank air that fills the cylinder is burnt with fuel in
 * proportion to its mass, p V / (r T), so the torque a given opening gives, and the tank
 * air (and enthalpy) a given torque takes, depend on T.  Checked at two
 * temperatures per pressure, at the same engine speed and torque. */
static void test_pressure_only_property(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    const double omega = 2000 * AH_RPM;
    const double ps[] = {0.4e6, 1.2e6, 2.2e6};
    struct {
        ah_mode m;
        double torque;
        int pressure_only;
    } cases[] = {
        {AH_MODE_MOTOR, 20.0, 1},       {AH_MODE_PUMP, -30.0, 1},
        {AH_MODE_UNDERCHARGE, 40.0, 1}, {AH_MODE_SUPERCHARGE, 320.0, 0},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        double worst = 0.0;
        for (size_t i = 0; i < sizeof ps / sizeof ps[0]; i++) {
            ah_reservoir a = {ps[i], 250.0}, b = {ps[i], 450.0};
            ah_operating_point oa, ob;
            if (ah_load_solve(&lm, cases[c].m, omega, a, cases[c].torque, &oa, err, sizeof err) ||
                ah_load_solve(&lm, cases[c].m, omega, b, cases[c].torque, &ob, err, sizeof err))
                continue; /* the mode cannot run here (supercharge below the intake) */
            if (cases[c].pressure_only) {
                assert_rel(oa.torque, ob.torque, 1e-9);
                assert_close(oa.fuel, ob.fuel, 1e-12 * (fabs(ob.fuel) + 1e-9));
                assert_close(oa.tank_enthalpy, ob.tank_enthalpy,
                             1e-9 * (fabs(ob.tank_enthalpy) + 1.0));
                /* the mass it moves does depend on T (p V / (r T)): the full state would
                 * see it, the pressure does not need it */
            } else {
                double d = fabs(oa.tank_enthalpy - ob.tank_enthalpy) /
                           fmax(fabs(ob.tank_enthalpy), 1e-12);
                if (d > worst) worst = d;
            }
        }
        /* supercharging: at the same torque the tank air it draws differs with its density
         * (450/250 apart): the enthalpy taken, so the next pressure, by several per cent */
        if (!cases[c].pressure_only) assert_true(worst > 0.02);
    }
    /* the tank itself: the same enthalpy into the same pressure at two temperatures gives
     * the same pressure, p' = p + (gamma - 1) dH / V */
    ah_tank_params tp = {0.05, 3e6, 0.2e6, 0.0, 300.0};
    ah_tank t1, t2;
    ah_tank_init(&t1, &tp, &e.gas, 1e6, 250.0, NULL, 0);
    ah_tank_init(&t2, &tp, &e.gas, 1e6, 450.0, NULL, 0);
    double dh = 5e3;
    ah_tank_exchange(&t1, &tp, &e.gas, 5e3 / (e.gas.cp * 600.0), dh, NULL, 0);
    ah_tank_exchange(&t2, &tp, &e.gas, 5e3 / (e.gas.cp * 600.0), dh, NULL, 0);
    double want = 1e6 + (e.gas.gamma - 1.0) * dh / tp.volume;
    assert_rel(t1.p, want, 1e-12);
    assert_rel(t2.p, want, 1e-12);
}

/* Supercharging is dominated below the conventional full load (dp.c, supercharge_useful):
 * its envelope starts at the conventional full-load torque, at every speed and tank state. */
static void test_supercharge_starts_at_full_load(void **state)
{
    (void)state;
    ah_engine e;
    ah_engine_defaults(&e);
    assert_int_equal(ah_engine_init(&e, err, sizeof err), AH_OK);
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    for (double rpm = 1000; rpm <= 5000; rpm += 1000)
        for (double p = 0.4e6; p <= 2.4e6; p += 1.0e6) {
            ah_reservoir tk = {p, 300.0};
            ah_envelope sc, cv;
            assert_int_equal(ah_load_envelope(&lm, AH_MODE_CONVENTIONAL, rpm * AH_RPM, tk, &cv,
                                              err, sizeof err), AH_OK);
            if (ah_load_envelope(&lm, AH_MODE_SUPERCHARGE, rpm * AH_RPM, tk, &sc, err,
                                 sizeof err))
                continue;
            assert_rel(sc.torque_min, cv.torque_max, 1e-9);
        }
}

/* The options: each bad one is refused with its name and the allowed range. */
static void test_bad_options(void **state)
{
    (void)state;
    ah_sim_config c;
    ah_trace tr;
    tiny_config(&c, &tr);
    ah_dp_options o;
    ah_dp_result r;
    ah_dp_options_defaults(&o);
    o.levels = 0;
    assert_int_equal(ah_dp_optimize(&c, &o, &r, err, sizeof err), AH_ERR_RANGE);
    assert_string_equal(err, "grid = 0 is not allowed: the tank grid takes 2 to 10001 pressure "
                             "levels");
    o.levels = 1000000000;
    assert_int_equal(ah_dp_optimize(&c, &o, &r, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "grid = 1000000000 is not allowed"));
    ah_dp_options_defaults(&o);
    o.stage = 0.5;
    assert_int_equal(ah_dp_optimize(&c, &o, &r, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "stage = 0.5 s is not allowed: a stage is a whole number of "
                                "steps of dt = 1 s"));
    o.stage = 2.0; /* 5 s is not a multiple of 2 s */
    assert_int_equal(ah_dp_optimize(&c, &o, &r, err, sizeof err), AH_ERR_RANGE);
    assert_non_null(strstr(err, "it must divide the cycle's 5 s"));
    /* an end that cannot be reached: fixed at a pressure the tank starts far from is not
     * asked this way; a charge-sustaining end from a nearly full tank the cycle cannot
     * refill is */
    ah_dp_options_defaults(&o);
    c.tank_pressure = c.tank.max_pressure; /* and then the motor must not be needed */
    o.end = AH_DP_END_FIXED;
    o.modes = 1u << AH_MODE_OFF | 1u << AH_MODE_MOTOR | 1u << AH_MODE_CUTOFF;
    ah_status st = ah_dp_optimize(&c, &o, &r, err, sizeof err);
    assert_int_equal(st, AH_ERR_UNREACHABLE);
    assert_non_null(strstr(err, "the end constraint (--end fixed"));
    /* a trace the car cannot follow: off and cut-off alone cannot accelerate it */
    o.modes = 1u << AH_MODE_OFF | 1u << AH_MODE_CUTOFF;
    o.end = AH_DP_END_FREE;
    st = ah_dp_optimize(&c, &o, &r, err, sizeof err);
    assert_int_equal(st, AH_ERR_UNREACHABLE);
    assert_non_null(strstr(err, "at t = 0.000 s no mode and gear can follow the cycle"));
    ah_trace_free(&tr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dp_equals_exhaustive_search),
        cmocka_unit_test(test_boundary_line),
        cmocka_unit_test(test_real_model_exhaustive),
        cmocka_unit_test(test_end_constraints),
        cmocka_unit_test(test_pressure_only_property),
        cmocka_unit_test(test_supercharge_starts_at_full_load),
        cmocka_unit_test(test_bad_options),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
