/* test_cli_test.c — `airhybrid cycle-info` run in-process, stdout and stderr captured, its
 * JSON read back and checked against figures stated elsewhere: the regulation cycles against
 * /work/shared/cycles/SOURCES.md (duration, distance to 1 m, idle time, maximum and mean
 * speed), hand-made CSVs in each accepted layout against their trapezoid integrals worked out
 * here, and the positive traction energy against an independent integration of eqs 55, 57
 * and 58 over nedc.csv (a 2000-sub-step midpoint sum, done outside this program). */
#define _XOPEN_SOURCE 700
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "ahtest.h"
#include "cli.h"

/* ---- running a command with its output captured ------------------------------------- */

#include "ahcapture.h"

static json_t *run_json(const char *const *args)
{
    run(ah_cmd_cycle_info, args);
    if (R.rc != 0) fail_msg("exit %d, stderr: %s", R.rc, R.err);
    json_error_t je;
    json_t *j = json_loads(R.out, 0, &je);
    if (!j) fail_msg("not JSON (%s): %s", je.text, R.out);
    return j;
}

static double num(const json_t *j, const char *key)
{
    const json_t *v = json_object_get(j, key);
    if (!json_is_number(v)) fail_msg("no number %s in the JSON", key);
    return json_number_value(v);
}

static const char *write_file(const char *name, const char *text)
{
    static char path[4][256];
    static int k;
    char *p = path[k++ % 4];
    snprintf(p, 256, "%s/ah_test_cli_test_%d_%s", P_tmpdir, (int)getpid(), name);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return p;
}

#define KMH (1.0 / 3.6)

/* ---- the regulation cycles (SOURCES.md, "Files and statistics") ---------------------- */

/* A shipped cycle: SOURCES.md gives 1180 s, 11.0132 km, max 120 km/h, mean 33.600 km/h, idle
 * 280 s; 13 stops (3 per ECE-15, 1 in the EUDC).  Distance to 1 m as the table rounds it. */
static void test_nedc(void **state)
{
    (void)state;
    json_t *j = run_json((const char *const[]){"cycle-info", "nedc", "--json", NULL});
    assert_close(num(j, "duration_s"), 1180.0, 1e-9);
    assert_close(num(j, "distance_m"), 11013.2, 1.0);
    assert_close(num(j, "idle_time_s"), 280.0, 1e-9);
    assert_close(num(j, "max_speed_mps"), 120.0 * KMH, 1e-9);
    assert_close(num(j, "mean_speed_mps") * 3.6, 33.600, 0.001);
    assert_close(num(j, "stops"), 13, 0);
    assert_close(num(j, "samples"), 1181, 0);
    /* positive traction energy of the Table III car: 3.0526 MJ by the independent sum; the
     * sum's own error is below 1e-5, so 1e-4 relative */
    assert_rel(num(j, "traction_energy_J"), 3.0526e6, 1e-4);
    assert_rel(num(j, "traction_energy_J_per_km"), 3.0526e6 / 11.0132, 1e-4);
    json_decref(j);
}

/* ECE-15: 195 s, 1.0146 km (the table integrates to 1014.58 m), max 50 km/h, idle 60 s. */
static void test_ece15(void **state)
{
    (void)state;
    json_t *j = run_json((const char *const[]){"cycle-info", "ece15", "--json", NULL});
    assert_close(num(j, "duration_s"), 195.0, 1e-9);
    assert_close(num(j, "distance_m"), 1014.6, 1.0);
    assert_close(num(j, "idle_time_s"), 60.0, 1e-9);
    assert_close(num(j, "max_speed_mps"), 50.0 * KMH, 1e-9);
    assert_close(num(j, "stops"), 3, 0);
    /* the steepest ramp is op 2, 0 -> 15 km/h in 4 s; the steepest fall op 4... 10 -> 0 in 3 s */
    assert_close(num(j, "max_accel_mps2"), 15.0 * KMH / 4.0, 1e-9);
    assert_close(num(j, "max_decel_mps2"), 10.0 * KMH / 3.0, 1e-9);
    json_decref(j);
}

/* EUDC: 400 s, 6.9549 km, max 120 km/h, idle 40 s; its steepest fall is op 20, 50 -> 0 in
 * 10 s. */
static void test_eudc(void **state)
{
    (void)state;
    json_t *j = run_json((const char *const[]){"cycle-info", "eudc", "--json", NULL});
    assert_close(num(j, "duration_s"), 400.0, 1e-9);
    assert_close(num(j, "distance_m"), 6954.9, 1.0);
    assert_close(num(j, "idle_time_s"), 40.0, 1e-9);
    assert_close(num(j, "max_speed_mps"), 120.0 * KMH, 1e-9);
    assert_close(num(j, "max_decel_mps2"), 50.0 * KMH / 10.0, 1e-9);
    json_decref(j);
}

/* The same figures from the reference CSV, when the data directory is there. */
static void test_nedc_csv(void **state)
{
    (void)state;
    const char *dir = getenv("AH_CYCLES_DIR");
    char path[1024];
    snprintf(path, sizeof path, "%s/nedc.csv", dir ? dir : "");
    if (!dir || access(path, R_OK) != 0) {
        printf("skipped: no %s (AH_CYCLES_DIR)\n", path);
        return;
    }
    json_t *j = run_json((const char *const[]){"cycle-info", path, "--json", NULL});
    assert_close(num(j, "duration_s"), 1180.0, 1e-9);
    assert_close(num(j, "distance_m"), 11013.2, 1.0);
    assert_close(num(j, "idle_time_s"), 280.0, 1e-9);
    assert_rel(num(j, "traction_energy_J"), 3.0526e6, 1e-4);
    json_decref(j);
    /* and by name from the data directory */
    j = run_json((const char *const[]){"cycle-info", "udds", "--cycles", dir, "--json", NULL});
    /* SOURCES.md: UDDS 1369 s, 11.9902 km, idle 241 s */
    assert_close(num(j, "duration_s"), 1369.0, 1e-9);
    assert_close(num(j, "distance_m"), 11990.2, 1.0);
    assert_close(num(j, "idle_time_s"), 241.0, 1e-9);
    json_decref(j);
}

/* ---- the CSV layouts (trace.h) ---------------------------------------------------------- */

/* 0 -> 10 m/s in 10 s, 10 s at 10 m/s, 10 -> 0 in 10 s: 50 + 100 + 50 = 200 m, one stop,
 * accelerations 1 m/s^2, RPA = (10^2 / 2) / 200 = 0.25 m/s^2. */
static void check_trapezoid(const char *path)
{
    json_t *j = run_json((const char *const[]){"cycle-info", path, "--json", NULL});
    assert_close(num(j, "duration_s"), 30.0, 1e-12);
    assert_close(num(j, "distance_m"), 200.0, 1e-9);
    assert_close(num(j, "max_speed_mps"), 10.0, 1e-12);
    assert_close(num(j, "idle_time_s"), 0.0, 0);
    assert_close(num(j, "stops"), 1, 0);
    assert_close(num(j, "max_accel_mps2"), 1.0, 1e-12);
    assert_close(num(j, "max_decel_mps2"), 1.0, 1e-12);
    assert_close(num(j, "rpa_mps2"), 0.25, 1e-12);
    json_decref(j);
}

static void test_csv_layouts(void **state)
{
    (void)state;
    check_trapezoid(write_file("kmh.csv", "time_s,speed_kmh\n0,0\n10,36\n20,36\n30,0\n"));
    check_trapezoid(write_file("mps.csv", "time_s,speed_mps,grade\n0,0,0\n10,10,0.01\n"
                                          "20,10,0.01\n30,0,0\n"));
    check_trapezoid(write_file("semi.csv", "t;v\n0;0\n10;10\n20;10\n30;0\n"));
    /* a Lua file returning a cycle table */
    check_trapezoid(write_file("c.lua", "return require('airhybrid').cycles.points("
                                        "{{0, 0}, {10, 10}, {20, 10}, {30, 0}})\n"));
}

/* What could not be read, and where. */
static void test_csv_errors(void **state)
{
    (void)state;
    const char *p = write_file("bad.csv", "time_s,speed_kmh\n0,0\n1,abc\n");
    run(ah_cmd_cycle_info, (const char *const[]){"cycle-info", p, NULL});
    assert_int_equal(R.rc, 2);
    char want[512];
    snprintf(want, sizeof want, "%s:3: speed \"abc\" in \"1,abc\" is not a number", p);
    if (!strstr(R.err, want)) fail_msg("expected '%s' in: %s", want, R.err);
    p = write_file("hdr.csv", "seconds,velocity\n0,0\n1,1\n");
    run(ah_cmd_cycle_info, (const char *const[]){"cycle-info", p, NULL});
    assert_int_equal(R.rc, 2);
    snprintf(want, sizeof want, "%s:1: header \"seconds,velocity\" is not recognised", p);
    if (!strstr(R.err, want)) fail_msg("expected '%s' in: %s", want, R.err);
    run(ah_cmd_cycle_info, (const char *const[]){"cycle-info", "no_such_cycle", NULL});
    assert_int_equal(R.rc, 2);
    if (!strstr(R.err, "unknown cycle 'no_such_cycle'")) fail_msg("stderr: %s", R.err);
}

/* --vehicle: the 1500 kg car of heavy_1500kg_conventional.lua needs 4.4649 MJ over the NEDC
 * (the same independent sum with m = 1500 kg). */
static void test_vehicle(void **state)
{
    (void)state;
    const char *veh = AH_SOURCE_DIR "/scenarios/heavy_1500kg_conventional.lua";
    json_t *j = run_json((const char *const[]){"cycle-info", "nedc", "--vehicle", veh, "--json",
                                               NULL});
    assert_rel(num(j, "traction_energy_J"), 4.4649e6, 1e-4);
    assert_close(json_number_value(json_object_get(json_object_get(j, "vehicle"), "mass_kg")),
                 1500.0, 0);
    json_decref(j);
}

/* The human table names its units. */
static void test_human(void **state)
{
    (void)state;
    run(ah_cmd_cycle_info, (const char *const[]){"cycle-info", "nedc", NULL});
    assert_int_equal(R.rc, 0);
    const char *want[] = {"Duration (s)", "1180.0", "Distance (km)", "11.0132   (11013.2 m)",
                          "Idle time (s)", "280.0   (23.7 % of the duration)", "Stops",
                          "Positive traction energy (kJ/km)", "277.2   (3.053 MJ over the cycle)"};
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
        if (!strstr(R.out, want[i])) fail_msg("no '%s' in: %s", want[i], R.out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nedc),        cmocka_unit_test(test_ece15),
        cmocka_unit_test(test_eudc),        cmocka_unit_test(test_nedc_csv),
        cmocka_unit_test(test_csv_layouts), cmocka_unit_test(test_csv_errors),
        cmocka_unit_test(test_vehicle),     cmocka_unit_test(test_human),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    free(R.out);
    free(R.err);
    return rc;
}
