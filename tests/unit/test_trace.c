/* test_trace.c — driving-cycle traces: storage, validation, CSV reader, interpolation and
 * statistics (trace.h).
 *
 * Expected values are derived by hand in the comments (or by a brute-force integral written
 * here, independent of the closed form in trace.c); the reference cycles are checked against
 * the table in shared/cycles/SOURCES.md.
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
#include <time.h>

#include "trace.h"

#define ERRSZ 1024

/* cmocka 1.1.5 has no floating-point assertion. */
static void near_impl(double a, double b, double tol, const char *ea, const char *eb,
                      const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%s = %.17g, expected %s = %.17g within %g (difference %.3g)\n", ea, a, eb, b,
                    tol, a - b);
        _fail(file, line);
    }
}
#define assert_near(a, b, tol) near_impl((a), (b), (tol), #a, #b, __FILE__, __LINE__)

/* Default vehicle (Table III): m = 800 kg, k_r = 0.00863, g = 9.81, rho = 1.293, A_f = 2.06,
 * C_x = 0.312.  F_r = 800 * 9.81 * 0.00863 = 67.72824 N on the flat;
 * c = rho A_f C_x / 2 = 1.293 * 2.06 * 0.312 / 2 = 0.41551848 N s^2/m^2. */
#define FR_FLAT 67.72824
#define C_AERO 0.41551848

static void make_trace(ah_trace *tr, size_t n, const double *t, const double *v, const double *g)
{
    char err[ERRSZ];
    assert_int_equal(ah_trace_alloc(tr, n, g != NULL, err, sizeof err), AH_OK);
    for (size_t i = 0; i < n; i++) {
        tr->t[i] = t[i];
        tr->v[i] = v[i];
        if (g) tr->grade[i] = g[i];
    }
}

/* The text is copied into a buffer of exactly strlen bytes, with no NUL after it, so that a
 * read past len shows up under AddressSanitizer. */
static ah_status parse(const char *s, ah_trace *tr, char *err)
{
    size_t n = strlen(s);
    char *buf = malloc(n ? n : 1);
    assert_non_null(buf);
    memcpy(buf, s, n);
    err[0] = '\0';
    ah_status rc = ah_trace_parse_csv(buf, n, "cycle.csv", tr, err, ERRSZ);
    free(buf);
    return rc;
}

static void assert_contains(const char *haystack, const char *needle)
{
    if (!strstr(haystack, needle)) {
        print_error("expected \"%s\" in the message \"%s\"\n", needle, haystack);
        fail();
    }
}

/* Parses and expects a parse failure whose message holds each fragment, and an empty trace. */
static void expect_parse_error(const char *text, const char *frag1, const char *frag2)
{
    ah_trace tr = {5, (double *)1, (double *)1, (double *)1}; /* garbage: must be overwritten */
    char err[ERRSZ];
    ah_status rc = parse(text, &tr, err);
    if (rc == AH_OK) {
        print_error("accepted, but should fail: \"%s\"\n", text);
        ah_trace_free(&tr);
        fail();
    }
    assert_int_not_equal(rc, AH_ERR_NOMEM);
    assert_contains(err, frag1);
    if (frag2) assert_contains(err, frag2);
    assert_int_equal(tr.n, 0);
    assert_null(tr.t);
    assert_null(tr.v);
    assert_null(tr.grade);
}

/* ---------------------------------------------------------------------------------------- */
/* Storage and validation                                                                   */

static void test_alloc_free(void **state)
{
    (void)state;
    ah_trace tr;
    char err[ERRSZ];
    assert_int_equal(ah_trace_alloc(&tr, 3, 1, err, sizeof err), AH_OK);
    assert_int_equal(tr.n, 3);
    for (int i = 0; i < 3; i++) {
        assert_true(tr.t[i] == 0.0 && tr.v[i] == 0.0 && tr.grade[i] == 0.0);
    }
    ah_trace_free(&tr);
    assert_int_equal(tr.n, 0);
    assert_null(tr.t);
    ah_trace_free(&tr); /* twice is harmless */

    assert_int_equal(ah_trace_alloc(&tr, 4, 0, err, sizeof err), AH_OK);
    assert_null(tr.grade);
    ah_trace_free(&tr);

    assert_int_equal(ah_trace_alloc(&tr, SIZE_MAX, 1, err, sizeof err), AH_ERR_NOMEM);
    assert_null(tr.t);
    assert_int_equal(tr.n, 0);
    ah_trace_free(NULL);
}

static void test_check_messages(void **state)
{
    (void)state;
    char err[ERRSZ];
    ah_trace tr;
    const double t[] = {0, 0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5, 5, 6};
    const double v[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    make_trace(&tr, 13, t, v, NULL);
    /* Sample 12 (1-based) repeats t = 5 s. */
    assert_int_equal(ah_trace_check(&tr, "cycle.csv", err, sizeof err), AH_ERR_RANGE);
    assert_string_equal(err, "cycle.csv: sample 12: time 5 s is not after the previous sample "
                             "(5 s): time must increase strictly");
    tr.t[11] = 5.5;
    assert_int_equal(ah_trace_check(&tr, "cycle.csv", err, sizeof err), AH_OK);

    tr.t[3] = NAN;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "x: sample 4: time nan s");
    assert_contains(err, "must be finite");
    tr.t[3] = 1.5;

    tr.v[6] = -0.5;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "sample 7: speed -0.5 m/s is not allowed");
    assert_contains(err, ">= 0");
    tr.v[6] = INFINITY;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "sample 7: speed inf m/s");
    tr.v[6] = 1000.0; /* the largest allowed speed */
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_OK);
    tr.v[6] = 1000.5;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "sample 7: speed 1000.5 m/s is not allowed: speed must be at most "
                         "1000 m/s (3600 km/h)");
    tr.v[6] = 6.0;

    /* Beyond 1e9 s a trace is refused whichever end it is at. */
    tr.t[12] = 1e9;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_OK);
    tr.t[12] = 1.5e9;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "sample 13: time 1500000000 s is not allowed: time must be within +-1e+09 s");
    tr.t[12] = t[12];
    const double t0 = tr.t[0];
    tr.t[0] = -2e9;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "sample 1: time -2000000000 s");
    tr.t[0] = t0;

    /* Samples 1 us apart pass, 0.5 us apart do not. */
    tr.t[2] = tr.t[1] + 1e-6;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_OK);
    tr.t[2] = tr.t[1] + 5e-7;
    assert_int_equal(ah_trace_check(&tr, "x", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "sample 3: time ");
    assert_contains(err, "s after the previous sample: samples must be at least 1e-06 s apart");
    tr.t[2] = t[2];
    ah_trace_free(&tr);

    const double g[] = {0, 0, 0};
    make_trace(&tr, 3, t, v, g);
    tr.grade[2] = INFINITY;
    assert_int_equal(ah_trace_check(&tr, NULL, err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "trace: sample 3: grade inf");
    ah_trace_free(&tr);

    make_trace(&tr, 1, t, v, NULL);
    assert_int_equal(ah_trace_check(&tr, "one", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "one: 1 sample: a trace needs at least two samples");
    ah_trace_free(&tr);
    assert_int_equal(ah_trace_check(NULL, "none", err, sizeof err), AH_ERR_RANGE);
    assert_contains(err, "none: 0 samples");
}

/* ---------------------------------------------------------------------------------------- */
/* Interpolation                                                                            */

static void test_interp_values(void **state)
{
    (void)state;
    ah_trace tr;
    const double t[] = {0, 10, 20, 40};
    const double v[] = {0, 10, 10, 0};
    const double g[] = {0.0, 0.02, -0.04, 0.0};
    make_trace(&tr, 4, t, v, g);
    /* At samples: the sample values exactly. */
    for (int i = 0; i < 4; i++) {
        assert_true(ah_trace_speed(&tr, t[i], NULL) == v[i]);
        assert_true(ah_trace_grade(&tr, t[i], NULL) == g[i]);
    }
    /* Between: 0 -> 10 over 10 s is 1 m/s per s, so v(2.5) = 2.5; 10 -> 0 over 20 s, v(35) =
     * 10 - 0.5 * 15 = 2.5; grade 0.02 -> -0.04 over 10 s at t = 15 is -0.01. */
    assert_near(ah_trace_speed(&tr, 2.5, NULL), 2.5, 1e-15);
    assert_near(ah_trace_speed(&tr, 15.0, NULL), 10.0, 1e-15);
    assert_near(ah_trace_speed(&tr, 35.0, NULL), 2.5, 1e-14);
    assert_near(ah_trace_grade(&tr, 15.0, NULL), -0.01, 1e-16);
    assert_near(ah_trace_grade(&tr, 5.0, NULL), 0.01, 1e-16);
    /* Outside: held at the end values. */
    assert_true(ah_trace_speed(&tr, -5.0, NULL) == 0.0);
    assert_true(ah_trace_speed(&tr, 1e9, NULL) == 0.0);
    assert_true(ah_trace_grade(&tr, -1.0, NULL) == 0.0);
    tr.v[0] = 3.0;
    tr.v[3] = 4.0;
    assert_true(ah_trace_speed(&tr, -INFINITY, NULL) == 3.0);
    assert_true(ah_trace_speed(&tr, 41.0, NULL) == 4.0);
    assert_true(isnan(ah_trace_speed(&tr, NAN, NULL)));
    ah_trace_free(&tr);

    /* No grade column: a flat road. */
    make_trace(&tr, 4, t, v, NULL);
    assert_true(ah_trace_grade(&tr, 15.0, NULL) == 0.0);
    ah_trace_free(&tr);
}

/* Independent reference: a linear scan. */
static double scan_interp(const double *t, const double *y, size_t n, double x)
{
    if (x <= t[0]) return y[0];
    if (x >= t[n - 1]) return y[n - 1];
    size_t i = 0;
    while (!(x < t[i + 1]))
        i++;
    return y[i] + (y[i + 1] - y[i]) * (x - t[i]) / (t[i + 1] - t[i]);
}

static void test_interp_hint(void **state)
{
    (void)state;
    enum { N = 57 };
    double t[N], v[N];
    double acc = -3.0;
    for (int i = 0; i < N; i++) { /* irregular steps 0.5..2.5 s, speeds 0..20 */
        acc += 0.5 + (double)((i * 7) % 5) * 0.5;
        t[i] = acc;
        v[i] = (double)((i * 13) % 21);
    }
    ah_trace tr;
    make_trace(&tr, N, t, v, NULL);
    size_t hint = SIZE_MAX; /* an out-of-range hint must be tolerated */
    int calls = 0;
    /* Forward with small steps, then with steps larger than several samples. */
    const double steps[] = {0.1, 0.37, 3.3, 11.0};
    for (size_t s = 0; s < sizeof steps / sizeof steps[0]; s++) {
        for (double x = t[0] - 5.0; x < t[N - 1] + 5.0; x += steps[s], calls++) {
            double a = ah_trace_speed(&tr, x, &hint), b = ah_trace_speed(&tr, x, NULL);
            assert_true(a == b);
            assert_near(a, scan_interp(t, v, N, x), 1e-12);
        }
        /* Backward. */
        for (double x = t[N - 1] + 5.0; x > t[0] - 5.0; x -= steps[s], calls++) {
            double a = ah_trace_speed(&tr, x, &hint), b = ah_trace_speed(&tr, x, NULL);
            assert_true(a == b);
            assert_near(a, scan_interp(t, v, N, x), 1e-12);
        }
    }
    /* Random jumps, including exactly at the samples. */
    unsigned s = 12345u;
    for (int k = 0; k < 2000; k++, calls++) {
        s = s * 1103515245u + 12345u;
        double x = (k % 3 == 0)
                       ? t[(s >> 8) % N]
                       : t[0] - 2.0 + (double)(s >> 8) / 16777216.0 * (t[N - 1] - t[0] + 4.0);
        double a = ah_trace_speed(&tr, x, &hint), b = ah_trace_speed(&tr, x, NULL);
        assert_true(a == b);
        assert_near(a, scan_interp(t, v, N, x), 1e-12);
    }
    assert_true(calls > 1000);
    ah_trace_free(&tr);
}

/* ---------------------------------------------------------------------------------------- */
/* Statistics                                                                               */

static void test_stats_hand_trace(void **state)
{
    (void)state;
    /* idle 10 s, 0 -> 10 m/s in 10 s, cruise 20 s at 10 m/s, 10 -> 0 in 10 s. */
    const double t[] = {0, 10, 20, 40, 50};
    const double v[] = {0, 0, 10, 10, 0};
    ah_trace tr;
    make_trace(&tr, 5, t, v, NULL);
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, &veh, &st);
    /* Distance: 0 + 5*10 + 10*20 + 5*10 = 300 m; duration 50 s; mean 6 m/s. */
    assert_near(st.duration, 50.0, 1e-12);
    assert_near(st.distance, 300.0, 1e-12);
    assert_near(st.mean_speed, 6.0, 1e-12);
    assert_near(st.max_speed, 10.0, 0.0);
    assert_near(st.idle_time, 10.0, 1e-12);
    assert_int_equal(st.stops, 1);
    assert_near(st.max_accel, 1.0, 1e-12);
    assert_near(st.max_decel, 1.0, 1e-12);
    /* RPA: only the 0 -> 10 interval accelerates: v_mid a dt = 5 * 1 * 10 = 50; 50/300. */
    assert_near(st.rpa, 50.0 / 300.0, 1e-12);
    /* Traction work:
     *   acceleration 0 -> 10 m/s in 10 s: 1/2 m v^2 = 40000 J; rolling F_r * 50 m =
     *   3386.412 J; drag integral c (a t)^3 dt over 0..10 s = c a^3 T^4 / 4 = c * 1000 * 10/4
     *   = 1038.7962 J; total 44425.2082 J.
     *   cruise 10 m/s for 200 m: (F_r + c 10^2) * 200 = (67.72824 + 41.551848) * 200 =
     *   21856.0176 J.
     *   deceleration 10 -> 0 at -1 m/s^2: m a = -800 N outweighs F_r + F_a <= 109.3 N: 0 J.
     *   Sum 66281.2258 J over 0.3 km = 220937.419333 J/km. */
    assert_near(st.traction_energy_per_km, 66281.2258 / 0.3, 1e-6);
    ah_trace_stats_compute(&tr, NULL, &st);
    assert_true(isnan(st.traction_energy_per_km));
    assert_near(st.distance, 300.0, 1e-12);
    ah_trace_free(&tr);
}

static void test_stats_stops_and_signs(void **state)
{
    (void)state;
    /* Starts moving (not a stop), stops at t=1, idles 1 s, moves, stops again at t=4. */
    const double t[] = {0, 1, 2, 3, 4};
    const double v[] = {5, 0, 0, 4, 0};
    ah_trace tr;
    make_trace(&tr, 5, t, v, NULL);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, NULL, &st);
    assert_int_equal(st.stops, 2);
    assert_near(st.idle_time, 1.0, 0.0);
    assert_near(st.max_accel, 4.0, 1e-12);
    assert_near(st.max_decel, 5.0, 1e-12);
    /* distance 2.5 + 0 + 2 + 2 = 6.5 m; positive acceleration 0 -> 4: v_mid dv = 2 * 4 = 8. */
    assert_near(st.distance, 6.5, 1e-12);
    assert_near(st.rpa, 8.0 / 6.5, 1e-12);
    ah_trace_free(&tr);

    /* Only decelerating: max_accel is 0, not a negative slope. */
    const double t2[] = {0, 10};
    const double v2[] = {10, 5};
    make_trace(&tr, 2, t2, v2, NULL);
    ah_trace_stats_compute(&tr, NULL, &st);
    assert_near(st.max_accel, 0.0, 0.0);
    assert_near(st.max_decel, 0.5, 1e-12);
    assert_near(st.rpa, 0.0, 0.0);
    ah_trace_free(&tr);

    /* Standing still: no distance, so traction energy per km is NAN even with a vehicle. */
    const double v3[] = {0, 0};
    make_trace(&tr, 2, t2, v3, NULL);
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats_compute(&tr, &veh, &st);
    assert_near(st.distance, 0.0, 0.0);
    assert_near(st.idle_time, 10.0, 0.0);
    assert_near(st.mean_speed, 0.0, 0.0);
    assert_int_equal(st.stops, 0);
    assert_true(isnan(st.traction_energy_per_km));
    ah_trace_free(&tr);
}

static void test_traction_cruise(void **state)
{
    (void)state;
    /* 20 m/s for 100 s: E = (F_r + c v^2) d = (67.72824 + 0.41551848 * 400) * 2000 m
     * = (67.72824 + 166.207392) * 2000 = 233.935632 * 2000 = 467871.264 J over 2 km
     * = 233935.632 J/km. */
    const double t[] = {0, 100};
    const double v[] = {20, 20};
    ah_trace tr;
    make_trace(&tr, 2, t, v, NULL);
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, &veh, &st);
    assert_near(st.traction_energy_per_km, (FR_FLAT + C_AERO * 400.0) * 1000.0, 1e-6);
    assert_near(st.traction_energy_per_km, 233935.632, 1e-6);
    ah_trace_free(&tr);

    /* On a 5 % grade at 15 m/s for 100 s (1.5 km): s = sqrt(1 + 0.05^2) = 1.00124922;
     * F_r = 67.72824 / s = 67.64375, F_g = 800 * 9.81 * 0.05 / s = 391.91042,
     * F_a = c 225 = 93.49166; E = 553.04581 N * 1500 m, i.e. 553045.81 J/km. */
    const double v2[] = {15, 15};
    const double g2[] = {0.05, 0.05};
    make_trace(&tr, 2, t, v2, g2);
    ah_trace_stats_compute(&tr, &veh, &st);
    double s = sqrt(1.0 + 0.05 * 0.05);
    double f = FR_FLAT / s + 800.0 * 9.81 * 0.05 / s + C_AERO * 225.0;
    assert_near(st.traction_energy_per_km, f * 1000.0, 1e-6);
    assert_near(st.traction_energy_per_km, 553045.8138837, 1e-4);
    ah_trace_free(&tr);

    /* Downhill 20 %: F_g = -1538.8 N dominates, the wheels never drive: 0 J/km. */
    const double g3[] = {-0.2, -0.2};
    const double v3[] = {10, 10};
    make_trace(&tr, 2, t, v3, g3);
    ah_trace_stats_compute(&tr, &veh, &st);
    assert_near(st.traction_energy_per_km, 0.0, 0.0);
    ah_trace_free(&tr);
}

static void test_traction_acceleration(void **state)
{
    (void)state;
    /* 0 -> 5 m/s in 5 s (a = 1 m/s^2), flat, 12.5 m:
     *   kinetic 1/2 * 800 * 25 = 10000 J
     *   rolling F_r * 12.5 = 846.603 J
     *   drag integral_0^5 c t^3 dt = c * 625 / 4 = 64.924763 J
     *   total 10911.527763 J over 0.0125 km = 872922.221 J/km. */
    const double t[] = {0, 5};
    const double v[] = {0, 5};
    ah_trace tr;
    make_trace(&tr, 2, t, v, NULL);
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, &veh, &st);
    double e = 0.5 * 800.0 * 25.0 + FR_FLAT * 12.5 + C_AERO * 625.0 / 4.0;
    assert_near(e, 10911.527763, 1e-6);
    assert_near(st.traction_energy_per_km, e / 0.0125, 1e-5);
    assert_near(st.rpa, 2.5 * 5.0 / 12.5, 1e-12);
    ah_trace_free(&tr);
}

/* Brute-force midpoint integral of max(0, P) with P = (m a + F_r + F_g + F_a) v, written from
 * eq 55-58 directly (no closed form), for comparison. */
static double brute_work(const ah_trace *tr, const ah_vehicle *veh, int steps)
{
    double e = 0.0;
    for (size_t i = 0; i + 1 < tr->n; i++) {
        double dt = tr->t[i + 1] - tr->t[i], a = (tr->v[i + 1] - tr->v[i]) / dt;
        for (int k = 0; k < steps; k++) {
            double f = (k + 0.5) / steps;
            double vv = tr->v[i] + (tr->v[i + 1] - tr->v[i]) * f;
            double g = tr->grade ? tr->grade[i] + (tr->grade[i + 1] - tr->grade[i]) * f : 0.0;
            double s = sqrt(1.0 + g * g);
            double force =
                veh->mass * a + veh->mass * veh->gravity * g / s +
                (vv > 0.0 ? veh->mass * veh->gravity * veh->rolling_coefficient / s : 0.0) +
                0.5 * veh->air_density * veh->frontal_area * veh->drag_coefficient * vv * vv;
            double p = force * vv;
            if (p > 0.0) e += p * dt / steps;
        }
    }
    return e;
}

static void test_traction_partial_interval(void **state)
{
    (void)state;
    /* 30 -> 10 m/s in 100 s: a = -0.2, A = m a + F_r = -160 + 67.72824 = -92.27176 N.
     * P = v (A + c v^2) > 0 only above v* = sqrt(92.27176 / 0.41551848) = 14.9018 m/s, so
     * E = (1/0.2) [A v^2/2 + c v^4/4] from v* to 30 = 238713.814 J (and a midpoint brute-force
     * integral agrees); distance 2000 m. */
    const double t[] = {0, 100};
    const double v[] = {30, 10};
    ah_trace tr;
    make_trace(&tr, 2, t, v, NULL);
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, &veh, &st);
    double A = -160.0 + FR_FLAT, vs = sqrt(-A / C_AERO);
    double e =
        ((A * 900.0 / 2 + C_AERO * 810000.0 / 4) - (A * vs * vs / 2 + C_AERO * pow(vs, 4) / 4)) /
        0.2;
    assert_near(e, 238713.814, 1e-3);
    assert_near(st.traction_energy_per_km, e / 2.0, 1e-6);
    assert_near(brute_work(&tr, &veh, 200000), e, 1e-2);
    ah_trace_free(&tr);
}

static void test_traction_varying_grade(void **state)
{
    (void)state;
    /* 10 m/s for 100 s while the grade rises linearly 0 -> 0.04 (g = G t / T):
     * integral of m g0 (k_r + x)/sqrt(1 + x^2) dt = (T/G) m g0 [k_r asinh G + sqrt(1 + G^2) - 1]
     * plus c v^2 T, times v:  266159.3063 J over 1 km. */
    const double t[] = {0, 100};
    const double v[] = {10, 10};
    const double g[] = {0.0, 0.04};
    ah_trace tr;
    make_trace(&tr, 2, t, v, g);
    ah_vehicle veh;
    ah_vehicle_defaults(&veh);
    ah_trace_stats st;
    ah_trace_stats_compute(&tr, &veh, &st);
    double G = 0.04;
    double e = 10.0 * ((100.0 / G) * 800.0 * 9.81 * (0.00863 * asinh(G) + sqrt(1 + G * G) - 1.0) +
                       C_AERO * 100.0 * 100.0);
    assert_near(e, 266159.3063, 1e-3);
    /* trace.c integrates varying-grade intervals by sign-split Gauss-Legendre: near exact. */
    assert_near(st.traction_energy_per_km, e, 1e-8 * e);
    ah_trace_free(&tr);

    /* A mixed hilly trace against the brute-force integral.  On 20..31 s the grade turns
     * downhill and P changes sign because of it: freezing the grade per sub-step missed
     * that by 60 J. */
    const double t2[] = {0, 7, 20, 31, 45, 60, 61, 80};
    const double v2[] = {0, 4, 17, 17.5, 9, 0, 0, 12};
    const double g2[] = {0.0, 0.03, 0.03, -0.06, -0.02, 0.01, 0.01, 0.08};
    make_trace(&tr, 8, t2, v2, g2);
    ah_trace_stats_compute(&tr, &veh, &st);
    double eb = brute_work(&tr, &veh, 100000);
    assert_near(st.traction_energy_per_km * st.distance / 1000.0, eb, 1e-7 * eb);
    ah_trace_free(&tr);
}

/* ---------------------------------------------------------------------------------------- */
/* CSV reader                                                                               */

static void test_csv_layouts(void **state)
{
    (void)state;
    ah_trace tr;
    char err[ERRSZ];

    /* The reference layout, CRLF, comments, blank lines, no final newline. */
    assert_int_equal(parse("time_s,speed_kmh\r\n# comment\r\n\r\n0,0\r\n  # indented\r\n"
                           "10,36\r\n20,3",
                           &tr, err),
                     AH_OK);
    assert_int_equal(tr.n, 3);
    assert_null(tr.grade);
    assert_true(tr.t[2] == 20.0);
    assert_true(tr.v[1] == 36.0 / 3.6); /* divided by 3.6, not multiplied by a rounded 1/3.6 */
    assert_near(tr.v[1], 10.0, 1e-14);
    assert_true(tr.v[2] == 3.0 / 3.6); /* 3 * (1 / 3.6) is one ulp away from 3 / 3.6 */
    assert_true(tr.v[2] != 3.0 * (1.0 / 3.6));
    ah_trace_free(&tr);

    /* m/s with a grade column (rise over run). */
    assert_int_equal(parse("time_s,speed_mps,grade\n0,0,0\n1,2.5,0.05\n2,3,-0.02\n", &tr, err),
                     AH_OK);
    assert_int_equal(tr.n, 3);
    assert_non_null(tr.grade);
    assert_true(tr.v[1] == 2.5);
    assert_true(tr.grade[1] == 0.05);
    assert_true(tr.grade[2] == -0.02);
    ah_trace_free(&tr);

    /* grade_percent: 5 % -> 0.05. */
    assert_int_equal(parse("time_s,speed_mps,grade_percent\n0,0,5\n1,1,-2.5\n", &tr, err), AH_OK);
    assert_near(tr.grade[0], 0.05, 1e-17);
    assert_near(tr.grade[1], -0.025, 1e-17);
    ah_trace_free(&tr);

    /* Semicolon t;v in m/s. */
    assert_int_equal(parse("t;v\n0;0\n1.5;2.25\n3;1e1\n", &tr, err), AH_OK);
    assert_int_equal(tr.n, 3);
    assert_true(tr.t[1] == 1.5 && tr.v[1] == 2.25 && tr.v[2] == 10.0);
    ah_trace_free(&tr);

    /* mph: 10 mph = 4.4704 m/s exactly by definition. */
    assert_int_equal(parse("time_s,speed_mph\n0,0\n1,10\n", &tr, err), AH_OK);
    assert_near(tr.v[1], 4.4704, 1e-15);
    ah_trace_free(&tr);

    /* Header names with units, case and blanks. */
    const char *const ok_headers[] = {
        "time [s],speed [km/h]\n",
        "Time [s] , Speed [km/h]\n",
        "TIME_S,SPEED_KMH\n",
        "time [s],speed [m/s]\n",
        "\t t ; v \n",
        "t,v\n",
        "time (s),speed (m/s)\n",
        "time_s;speed_kmh\n",
        "Time_s,Speed_MPH\n",
        "\xEF\xBB\xBFtime_s,speed_kmh\n",
    };
    const double scale[] = {1 / 3.6, 1 / 3.6, 1 / 3.6, 1, 1, 1, 1, 1 / 3.6, 0.44704, 1 / 3.6};
    for (size_t i = 0; i < sizeof ok_headers / sizeof ok_headers[0]; i++) {
        char text[128];
        char sep = strchr(ok_headers[i], ';') ? ';' : ',';
        snprintf(text, sizeof text, "%s0%c0\n 2 %c 7.2 \n", ok_headers[i], sep, sep);
        ah_status rc = parse(text, &tr, err);
        if (rc != AH_OK) print_error("header %zu: %s\n", i, err);
        assert_int_equal(rc, AH_OK);
        assert_near(tr.v[1], 7.2 * scale[i], 1e-14);
        assert_true(tr.t[1] == 2.0);
        ah_trace_free(&tr);
    }

    /* "-0" is accepted and stored as +0; ".5" and "5." are plain decimals. */
    assert_int_equal(parse("t,v\n0,-0\n.5,5.\n", &tr, err), AH_OK);
    assert_true(tr.v[0] == 0.0 && !signbit(tr.v[0]));
    assert_true(tr.t[1] == 0.5 && tr.v[1] == 5.0);
    ah_trace_free(&tr);
}

static void test_csv_rejections(void **state)
{
    (void)state;
    /* Header problems. */
    expect_parse_error("foo,bar\n0,0\n1,1\n", "cycle.csv:1: header \"foo,bar\" is not recognised",
                       "\"time_s,speed_kmh\"");
    expect_parse_error("time_s,speed_kmh,slope\n0,0,0\n1,1,0\n", "not recognised", "grade_percent");
    expect_parse_error("time_s\n0\n1\n", "cycle.csv:1: header", "t;v");
    expect_parse_error("# only a comment\n\ntime_s speed_kmh\n", "cycle.csv:3: header", NULL);
    expect_parse_error("0,0\n1,1\n", "cycle.csv:1: no header", "time_s,speed_kmh");
    expect_parse_error("", "cycle.csv: no header line", NULL);
    expect_parse_error("# nothing\n\n", "no header line", NULL);
    expect_parse_error("time_s,speed_kmh\n", "0 data lines after the header", NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n", "1 data line after the header", NULL);

    /* Data lines: the line number counts comments and blank lines. */
    expect_parse_error("time_s,speed_kmh\n0,0\n# c\nhello\n2,3\n", "cycle.csv:4: \"hello\"",
                       "1 field where 2 are expected");
    expect_parse_error("time_s,speed_mps,grade\n0,0,0\n1,2\n",
                       "cycle.csv:3: \"1,2\" has 2 fields where 3 are expected", NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n1,2,3\n", "cycle.csv:3: \"1,2,3\" has 3 fields",
                       NULL);
    /* A decimal comma in a comma-separated file. */
    expect_parse_error("time_s,speed_kmh\r\n0,0\r\n1,1,5\r\n",
                       "cycle.csv:3:", "if ',' is meant as a decimal point, use '.'");
    /* A decimal comma in a semicolon-separated file. */
    expect_parse_error("t;v\n0;0\n1;1,5\n",
                       "cycle.csv:3: speed \"1,5\" in \"1;1,5\" is not a number",
                       "'.' as the decimal point");
    expect_parse_error("time_s,speed_kmh\n0,0\n1,abc\n", "cycle.csv:3: speed \"abc\"",
                       "not a number");
    expect_parse_error("time_s,speed_kmh\n0,0\nx1,1\n", "cycle.csv:3: time \"x1\"", NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n1,0x10\n", "speed \"0x10\"", "not a number");
    expect_parse_error("time_s,speed_kmh\n0,0\n1,12abc\n", "speed \"12abc\"", NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n1,1e\n", "speed \"1e\"", NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n1,\n",
                       "cycle.csv:3: the speed field of \"1,\" is empty", NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n1,nan\n", "cycle.csv:3: speed \"nan\"",
                       "not finite");
    expect_parse_error("time_s,speed_kmh\n0,0\n1,-Infinity\n", "speed \"-Infinity\"", "not finite");
    expect_parse_error("time_s,speed_kmh\n0,0\nINF,1\n", "time \"INF\"", "not finite");
    expect_parse_error("time_s,speed_kmh\n0,0\n1,1e999\n", "speed \"1e999\"", "not finite");
    expect_parse_error("time_s,speed_mps,grade\n0,0,0\n1,1,nan\n", "cycle.csv:3: grade \"nan\"",
                       NULL);
    expect_parse_error("time_s,speed_kmh\n0,0\n1,-3\n",
                       "cycle.csv:3: speed -3 in \"1,-3\" is negative", "must be >= 0");
    expect_parse_error("time_s,speed_kmh\n# c\n0,0\n5,1\n5,2\n",
                       "cycle.csv:5: time 5 s is not after the previous sample (5 s, line 4)",
                       "increase strictly");
    expect_parse_error("time_s,speed_kmh\n0,0\n5,1\n4,2\n", "cycle.csv:4: time 4 s", NULL);
    /* Classic Mac CR-only line endings are one long line of junk. */
    expect_parse_error("time_s,speed_kmh\r0,0\r1,1\r", "cycle.csv:1: header", NULL);

    /* Offending text is truncated to 40 characters and control bytes are masked. */
    char text[256];
    snprintf(text, sizeof text, "t,v\n0,0\n%s\n",
             "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx");
    expect_parse_error(text, "\"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...\"", NULL);
    expect_parse_error("t,v\n0,0\n1,\x1b[31m\n", "\"?[31m\"", NULL);

    /* NULL text. */
    ah_trace tr;
    char err[ERRSZ];
    assert_int_equal(ah_trace_parse_csv(NULL, 0, "n.csv", &tr, err, sizeof err), AH_ERR_PARSE);
    assert_contains(err, "n.csv: no header line");
    assert_null(tr.t);
    assert_int_not_equal(ah_trace_parse_csv(NULL, 5, "n.csv", &tr, err, sizeof err), AH_OK);
    /* A NUL byte inside the buffer is just a bad character, not an end of text. */
    static const char nul[] = "t,v\n0,0\n1,\0\n";
    assert_int_equal(ah_trace_parse_csv(nul, sizeof nul - 1, "z.csv", &tr, err, sizeof err),
                     AH_ERR_PARSE);
    assert_contains(err, "z.csv:3: speed \"?\"");
    /* No error buffer at all. */
    assert_int_equal(ah_trace_parse_csv("x", 1, NULL, &tr, NULL, 0), AH_ERR_PARSE);
}

/* A small deterministic fuzz.  Run under ASan/UBSan it catches out-of-bounds reads; here it
 * checks the contract: either a valid trace or an error message and nothing allocated. */
static void check_contract(const char *buf, size_t n, int *accepted)
{
    char *exact = malloc(n ? n : 1); /* exactly n bytes: no NUL to lean on */
    assert_non_null(exact);
    memcpy(exact, buf, n);
    ah_trace tr;
    char err[ERRSZ];
    err[0] = '\0';
    ah_status rc = ah_trace_parse_csv(exact, n, "f", &tr, err, sizeof err);
    free(exact);
    if (rc == AH_OK) {
        (*accepted)++;
        assert_true(tr.n >= 2);
        assert_int_equal(ah_trace_check(&tr, "f", err, sizeof err), AH_OK);
        ah_trace_free(&tr);
    } else {
        assert_true(err[0] != '\0');
        assert_null(tr.t);
        assert_int_equal(tr.n, 0);
    }
}

static void test_csv_random(void **state)
{
    (void)state;
    static const char alphabet[] = "0123456789.,;-+eE \t\r\n#nafix";
    static const char *const heads[] = {"", "t,v\n", "t;v\n", "time_s,speed_mps,grade\n"};
    static const char seed[] =
        "time_s,speed_mps,grade\r\n# c\n0,0,0\n1.5,2.5,0.01\n3,1e1,-2\n4,0,0";
    unsigned s = 2024u;
    int accepted = 0;
    /* Random text after a random header: mostly rejected. */
    for (int k = 0; k < 20000; k++) {
        char buf[96];
        s = s * 1103515245u + 12345u;
        const char *h = heads[(s >> 16) % 4];
        size_t hl = strlen(h), n = hl + (s >> 20) % 64;
        memcpy(buf, h, hl);
        for (size_t i = hl; i < n; i++) {
            s = s * 1103515245u + 12345u;
            buf[i] = alphabet[(s >> 16) % (sizeof alphabet - 1)];
        }
        check_contract(buf, n, &accepted);
    }
    /* A valid text with 1-3 bytes replaced, and cut at a random length: often accepted. */
    int before = accepted;
    for (int k = 0; k < 20000; k++) {
        char buf[sizeof seed];
        size_t n = sizeof seed - 1;
        memcpy(buf, seed, n);
        s = s * 1103515245u + 12345u;
        int edits = 1 + (int)((s >> 16) % 3);
        for (int e = 0; e < edits; e++) {
            s = s * 1103515245u + 12345u;
            size_t at = (s >> 8) % n;
            s = s * 1103515245u + 12345u;
            buf[at] =
                (s >> 20) % 8 == 0 ? (char)(s >> 12) : alphabet[(s >> 16) % (sizeof alphabet - 1)];
        }
        s = s * 1103515245u + 12345u;
        if ((s >> 16) % 4 == 0) n = (s >> 4) % (n + 1);
        check_contract(buf, n, &accepted);
    }
    assert_true(accepted > before);
}

/* Linear time: 200000 lines must parse in well under a second (quadratic work would take
 * minutes). */
static void test_csv_large(void **state)
{
    (void)state;
    enum { N = 200000 };
    size_t cap = 32 + (size_t)N * 24, len = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    len += (size_t)snprintf(text, cap, "time_s,speed_kmh\n");
    for (int i = 0; i < N; i++)
        len += (size_t)snprintf(text + len, cap - len, "%d,%d.%d\n", i, i % 120, i % 10);
    ah_trace tr;
    char err[ERRSZ];
    clock_t c0 = clock();
    assert_int_equal(ah_trace_parse_csv(text, len, "big", &tr, err, sizeof err), AH_OK);
    double secs = (double)(clock() - c0) / CLOCKS_PER_SEC;
    assert_int_equal(tr.n, N);
    assert_true(secs < 10.0);
    size_t hint = 0;
    double sum = 0.0;
    for (double x = 0.0; x < N; x += 0.25)
        sum += ah_trace_speed(&tr, x, &hint);
    assert_true(sum > 0.0);
    ah_trace_free(&tr);
    free(text);
}

/* ---------------------------------------------------------------------------------------- */
/* Reference cycles                                                                         */

static char *read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (!buf) break;
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap) break;
        char *nb = realloc(buf, cap * 2);
        if (!nb) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = nb;
        cap *= 2;
    }
    fclose(f);
    *len = n;
    return buf;
}

static void cycles_dir(char *out, size_t outsz)
{
    const char *env = getenv("AH_CYCLES_DIR");
    if (env && *env) {
        snprintf(out, outsz, "%s", env);
        return;
    }
    const char *file = __FILE__, *slash = strrchr(file, '/');
    int dirlen = slash ? (int)(slash - file) : 1;
    snprintf(out, outsz, "%.*s/../../../shared/cycles", dirlen, slash ? file : ".");
}

static void test_reference_cycles(void **state)
{
    (void)state;
    /* From shared/cycles/SOURCES.md (distance km to 4 decimals, max km/h, idle s); "exact_m"
     * and "stops" from an independent exact-rational Python integration of the same files. */
    static const struct {
        const char *name;
        size_t n;
        double duration, km, exact_m, max_kmh, idle;
        int stops;
    } ref[] = {
        {"nedc", 1181, 1180, 11.0132, 11013.1926, 120.0000, 280, 13},
        {"ece15", 196, 195, 1.0146, 1014.5830, 50.0000, 60, 3},
        {"eudc", 401, 400, 6.9549, 6954.8606, 120.0000, 40, 1},
        {"udds", 1370, 1369, 11.9902, 11990.2387, 91.2498, 241, 17},
        {"wltc_class3b", 1801, 1800, 23.2663, 23266.2778, 131.3000, 226, 8},
        {"hwfet", 766, 765, 16.5065, 16506.5497, 96.3997, 4, 1},
    };
    char dir[512], path[600];
    cycles_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/nedc.csv", dir);
    FILE *probe = fopen(path, "rb");
    if (!probe) {
        print_message("skipped: reference cycles not found at %s (set AH_CYCLES_DIR)\n", dir);
        skip();
    }
    fclose(probe);
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; i++) {
        snprintf(path, sizeof path, "%s/%s.csv", dir, ref[i].name);
        size_t len = 0;
        char *text = read_file(path, &len);
        if (!text) {
            print_error("cannot read %s\n", path);
            fail();
        }
        ah_trace tr;
        char err[ERRSZ];
        ah_status rc = ah_trace_parse_csv(text, len, path, &tr, err, sizeof err);
        free(text);
        if (rc != AH_OK) print_error("%s\n", err);
        assert_int_equal(rc, AH_OK);
        ah_trace_stats st;
        ah_trace_stats_compute(&tr, NULL, &st);
        print_message("%-13s n %zu, %.0f s, %.4f m, max %.4f km/h, idle %.0f s, stops %d\n",
                      ref[i].name, tr.n, st.duration, st.distance, st.max_speed * 3.6, st.idle_time,
                      st.stops);
        assert_int_equal(tr.n, ref[i].n);
        assert_near(st.duration, ref[i].duration, 1e-9);
        /* The table rounds to 0.1 m, so |d - table| <= 0.05 m plus float noise. */
        assert_near(st.distance, ref[i].km * 1000.0, 0.06);
        assert_near(st.distance, ref[i].exact_m, 1e-3);
        assert_near(st.max_speed * 3.6, ref[i].max_kmh, 1e-4);
        assert_near(st.idle_time, ref[i].idle, 1e-9);
        assert_int_equal(st.stops, ref[i].stops);
        assert_near(st.mean_speed, st.distance / st.duration, 1e-12);
        ah_trace_free(&tr);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_alloc_free),
        cmocka_unit_test(test_check_messages),
        cmocka_unit_test(test_interp_values),
        cmocka_unit_test(test_interp_hint),
        cmocka_unit_test(test_stats_hand_trace),
        cmocka_unit_test(test_stats_stops_and_signs),
        cmocka_unit_test(test_traction_cruise),
        cmocka_unit_test(test_traction_acceleration),
        cmocka_unit_test(test_traction_partial_interval),
        cmocka_unit_test(test_traction_varying_grade),
        cmocka_unit_test(test_csv_layouts),
        cmocka_unit_test(test_csv_rejections),
        cmocka_unit_test(test_csv_random),
        cmocka_unit_test(test_csv_large),
        cmocka_unit_test(test_reference_cycles),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
