/* test_trace_formats.c — the cycle formats of FASTSim, VECTO and SUMO (trace_formats.h):
 * detection, reading, writing, and the refusals.
 *
 * The samples in tests/formats were written by tests/formats/make_samples.lua with plain Lua
 * formatting from the shipped ECE-15 with a road grade added (3 % sin(2 pi t / 60 s)); each
 * must give the original's duration (195 s), distance (3652.5 km/h s / 3.6 = 1014.5833 m, the
 * hand sum of tests/lua/test_cycles.lua) and positive wheel energy (which the grade changes,
 * so a grade read in the wrong unit shows).  Writing a trace in each format and reading it
 * back must give the same numbers too.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "trace_formats.h"

#define ERRSZ 2048

static void near_impl(double a, double b, double rel, const char *ea, const char *eb,
                      const char *file, int line)
{
    if (!(fabs(a - b) <= rel * fabs(b))) {
        print_error("%s = %.17g, expected %s = %.17g within %g relative\n", ea, a, eb, b, rel);
        _fail(file, line);
    }
}
#define assert_rel(a, b, rel) near_impl((a), (b), (rel), #a, #b, __FILE__, __LINE__)

static char *slurp(const char *name, size_t *len)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/tests/formats/%s", AH_TEST_SOURCE_DIR, name);
    FILE *f = fopen(path, "rb");
    if (!f) fail_msg("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *len = (size_t)n;
    return buf;
}

/* Parses a sample file, checking the detected format. */
static void load(const char *name, ah_trace_format want, ah_trace *tr)
{
    size_t len;
    char *text = slurp(name, &len);
    char err[ERRSZ] = "";
    ah_trace_format got = AH_TRACE_FMT_COUNT;
    ah_status rc = ah_trace_parse(text, len, name, tr, &got, err, sizeof err);
    free(text);
    if (rc != AH_OK) fail_msg("%s: %s", name, err);
    assert_string_equal(ah_trace_format_name(got), ah_trace_format_name(want));
}

static void stats(const ah_trace *tr, ah_trace_stats *st)
{
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats_compute(tr, &veh, st);
}

/* Duration, distance and positive wheel energy equal the original's. */
static void same_as_original(const ah_trace *tr, double rel)
{
    ah_trace orig;
    load("ece15_grade.csv", AH_TRACE_FMT_AIRHYBRID, &orig);
    ah_trace_stats a, b;
    stats(tr, &a);
    stats(&orig, &b);
    assert_int_equal(tr->n, 196);
    assert_non_null(tr->grade);
    assert_rel(a.duration, 195.0, 1e-15);
    assert_rel(a.distance, 3652.5 / 3.6, 1e-12);
    assert_rel(a.distance, b.distance, rel);
    assert_rel(a.traction_energy_per_km, b.traction_energy_per_km, rel);
    /* the grade matters: the same trace on the flat needs a different energy */
    ah_trace flat = orig;
    flat.grade = NULL;
    ah_trace_stats c;
    stats(&flat, &c);
    assert_true(fabs(c.traction_energy_per_km - b.traction_energy_per_km) >
                1e-3 * b.traction_energy_per_km);
    ah_trace_free(&orig);
}

static void test_fastsim(void **state)
{
    (void)state;
    ah_trace tr;
    load("ece15_fastsim.csv", AH_TRACE_FMT_FASTSIM, &tr);
    same_as_original(&tr, 0.0); /* the same numbers in the same units: identical */
    ah_trace_free(&tr);
}

static void test_fastsim_legacy(void **state)
{
    (void)state;
    ah_trace tr;
    load("ece15_fastsim_legacy.csv", AH_TRACE_FMT_FASTSIM_LEGACY, &tr);
    same_as_original(&tr, 0.0);
    ah_trace_free(&tr);
}

static void test_vecto(void **state)
{
    (void)state;
    ah_trace tr;
    load("ece15.vdri", AH_TRACE_FMT_VECTO, &tr);
    same_as_original(&tr, 1e-14); /* km/h and % back to SI: an ulp here and there */
    ah_trace_free(&tr);
}

static void test_sumo(void **state)
{
    (void)state;
    ah_trace tr;
    load("ece15_sumo.txt", AH_TRACE_FMT_SUMO, &tr);
    same_as_original(&tr, 1e-14); /* degrees back to rise over run */
    ah_trace_free(&tr);
}

static void test_vecto_distance_refused(void **state)
{
    (void)state;
    size_t len;
    char *text = slurp("ece15_distance.vdri", &len);
    char err[ERRSZ];
    ah_trace tr;
    assert_int_equal(ah_trace_parse(text, len, "d.vdri", &tr, NULL, err, sizeof err),
                     AH_ERR_PARSE);
    free(text);
    assert_non_null(strstr(err, "d.vdri:1: a distance-based VECTO cycle (<s>, <v>, <stop>)"));
    assert_non_null(strstr(err, "give the time-based cycle <t>, <v>, <grad> instead"));
    assert_null(tr.t);
}

/* Writing each format and reading it back. */
static void test_write_round_trip(void **state)
{
    (void)state;
    ah_trace orig;
    load("ece15_grade.csv", AH_TRACE_FMT_AIRHYBRID, &orig);
    for (int f = 0; f < AH_TRACE_FMT_COUNT; f++) {
        char *text, err[ERRSZ];
        size_t len;
        assert_int_equal(ah_trace_write(&orig, (ah_trace_format)f, &text, &len, err, sizeof err),
                         AH_OK);
        assert_int_equal(strlen(text), len);
        ah_trace back;
        ah_trace_format got;
        if (ah_trace_parse(text, len, "written", &back, &got, err, sizeof err))
            fail_msg("%s: %s", ah_trace_format_name((ah_trace_format)f), err);
        free(text);
        assert_int_equal(got, f);
        assert_int_equal(back.n, orig.n);
        int si = f != AH_TRACE_FMT_VECTO && f != AH_TRACE_FMT_SUMO;
        for (size_t i = 0; i < orig.n; i++) {
            assert_true(back.t[i] == orig.t[i]);
            if (si) {
                assert_true(back.v[i] == orig.v[i]);
                assert_true(back.grade[i] == orig.grade[i]);
            } else {
                assert_rel(back.v[i], orig.v[i], 1e-15);
                assert_true(fabs(back.grade[i] - orig.grade[i]) <= 1e-17);
            }
        }
        same_as_original(&back, si ? 0.0 : 1e-14);
        ah_trace_free(&back);
    }
    /* a flat trace: SUMO writes t;v only, the others a zero grade */
    ah_trace flat = orig;
    flat.grade = NULL;
    char *text, err[ERRSZ];
    size_t len;
    assert_int_equal(ah_trace_write(&flat, AH_TRACE_FMT_SUMO, &text, &len, err, sizeof err),
                     AH_OK);
    assert_memory_equal(text, "0;0\n1;0\n", 8);
    free(text);
    assert_int_equal(ah_trace_write(&flat, AH_TRACE_FMT_VECTO, &text, &len, err, sizeof err),
                     AH_OK);
    assert_memory_equal(text, "<t>,<v>,<grad>\n0,0,0\n", 21);
    free(text);
    ah_trace_free(&orig);
}

/* Bad inputs: each message names the line, the value and what is allowed. */
static void refused(const char *text, const char *want)
{
    char err[ERRSZ] = "";
    ah_trace tr;
    size_t n = strlen(text);
    char *buf = malloc(n ? n : 1); /* no NUL after the text: a read past it shows under ASan */
    assert_non_null(buf);
    memcpy(buf, text, n);
    ah_status rc = ah_trace_parse(buf, n, "c", &tr, NULL, err, sizeof err);
    free(buf);
    if (rc == AH_OK) {
        ah_trace_free(&tr);
        fail_msg("accepted: %s", text);
    }
    if (!strstr(err, want)) fail_msg("message \"%s\" lacks \"%s\"", err, want);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    refused("time_s,mps,grade\n0,0,0\n1,-1,0\n", "c:3: speed -1 in \"1,-1,0\" is negative");
    refused("time_s,mps,slope\n0,0,0\n1,1,0\n",
            "c:1: fastsim column \"slope\" is not one airhybrid reads: the columns are time_s, "
            "mps and optionally grade");
    refused("time_s,mps,mps\n0,0,0\n1,1,1\n", "c:1: fastsim column \"mps\" appears twice");
    refused("cycSecs,cycGrade\n0,0\n1,0\n",
            "c:1: fastsim-legacy header \"cycSecs,cycGrade\" has no speed column");
    refused("cycSecs,cycMps\n0,0\n0,1\n", "c:3: time 0 s is not after the previous sample");
    refused("<t>,<v>,<Padd>\n0,0,0\n1,1,0\n",
            "c:1: vecto column \"<Padd>\" is not one airhybrid reads: the columns are <t> (s), "
            "<v> (km/h) and optionally <grad> (%) (the model has no input for auxiliary power");
    refused("<t>,<v>\n0,0\n1,abc\n", "c:3: speed \"abc\" in \"1,abc\" is not a number");
    refused("<t>,<v>\n0,0\n", "c: 1 data line after the header: a trace needs at least two");
    refused("0;0\n1;2;0.5\n", "c:2: \"1;2;0.5\" has 3 fields but the first line has 2");
    refused("0;0;0;0\n1;1;0;95\n", "c:2: slope 95 in \"1;1;0;95\" is not between -90 and 90");
    refused("0;0;0;0\n1;1;nan;0\n", "c:2: acceleration \"nan\" in \"1;1;nan;0\" is not a number");
    refused("0;0\n1;2;3;4;5\n", "c:2: \"1;2;3;4;5\" has 5 fields where sumo expects t;v");
    /* the detection leaves anything else to the airhybrid reader and its messages */
    refused("0,0\n1,1\n", "no header");
    /* file names that are cycle files, and names that are not */
    assert_true(ah_trace_is_file_name("a/b.VDRI"));
    assert_true(ah_trace_is_file_name("x.csv"));
    assert_true(ah_trace_is_file_name("cycle.txt"));
    assert_false(ah_trace_is_file_name("nedc"));
    assert_false(ah_trace_is_file_name(".csv"));
    ah_trace_format f;
    assert_int_equal(ah_trace_format_parse("fastsim-legacy", &f), 0);
    assert_int_equal(f, AH_TRACE_FMT_FASTSIM_LEGACY);
    assert_int_equal(ah_trace_format_parse("FASTSim", &f), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fastsim),
        cmocka_unit_test(test_fastsim_legacy),
        cmocka_unit_test(test_vecto),
        cmocka_unit_test(test_sumo),
        cmocka_unit_test(test_vecto_distance_refused),
        cmocka_unit_test(test_write_round_trip),
        cmocka_unit_test(test_bad_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
