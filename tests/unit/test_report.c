/* test_report.c — the outputs of a run: atomic files (commit, abort, a failing write, an
 * unwritable directory, stdout), the time-series CSV (exact header, bit-exact round trip
 * through the row callback and the reader, the reader's errors, cost per row), the summary
 * JSON (every field, bit-exact doubles, NaN as null) and the human tables (the numbers of
 * Tables IV/V, the saving line).
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "ahtest.h"
#include "report.h"
#include "report_run.h"
#include "units.h"

static char err[512];
static char dir[256]; /* a fresh directory per test */

static const char spec_header[] =
    "time_s,target_speed_mps,speed_mps,accel_mps2,force_demand_N,force_engine_N,force_brake_N,"
    "engine_speed_radps,engine_torque_Nm,friction_torque_Nm,gear,mode,requested_mode,clutch,"
    "fit,fuel_rate_kgps,fuel_mass_kg,tank_pressure_Pa,tank_temperature_K,tank_mass_kg,"
    "tank_flow_kgps,tank_soc_mass,distance_m,intake_pressure_Pa,charging_close_m3,"
    "peak_pressure_Pa,tank_soc_pressure,tank_soc_exergy,torque_demand_Nm,engine_power_W,"
    "wheel_power_W,brake_power_W,clutch_slip_power_W,driveline_loss_W,tank_enthalpy_rate_W,"
    "tank_exergy_rate_W";

/* ---- helpers ------------------------------------------------------------------------------ */

static int setup_dir(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/ah_test_report_XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static void remove_tree(const char *path)
{
    DIR *d = opendir(path);
    if (!d) return;
    struct dirent *de;
    char p[512];
    while ((de = readdir(d))) {
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, "..")) continue;
        snprintf(p, sizeof p, "%s/%s", path, de->d_name);
        struct stat st;
        if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode)) {
            chmod(p, 0700);
            remove_tree(p);
        } else {
            unlink(p);
        }
    }
    closedir(d);
    rmdir(path);
}

static int teardown_dir(void **state)
{
    (void)state;
    remove_tree(dir);
    return 0;
}

/* Entries of a directory other than . and .. */
static int count_entries(const char *path)
{
    DIR *d = opendir(path);
    if (!d) return -1;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d)))
        if (strcmp(de->d_name, ".") && strcmp(de->d_name, "..")) n++;
    closedir(d);
    return n;
}

/* The whole file, NUL-terminated (malloc'ed), or NULL. */
static char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    size_t k;
    while (buf && (k = fread(buf + n, 1, cap - n - 1, f)) > 0) {
        n += k;
        if (cap - n - 1 == 0) {
            char *nb = realloc(buf, cap *= 2);
            if (!nb) free(buf);
            buf = nb;
        }
    }
    fclose(f);
    if (!buf) return NULL;
    buf[n] = '\0';
    if (len) *len = n;
    return buf;
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint64_t next_u64(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* A finite double with random bits: every exponent, subnormals included. */
static double random_double(void)
{
    for (;;) {
        uint64_t u = next_u64();
        double x;
        memcpy(&x, &u, sizeof x);
        if (isfinite(x)) return x;
    }
}

/* ---- the double formatter ----------------------------------------------------------------- */

static void test_format_double(void **state)
{
    (void)state;
    char b[AH_FMT_DOUBLE_SIZE];
    struct {
        double x;
        const char *text;
    } exact[] = {
        {0.0, "0"},        {-0.0, "-0"},         {1.0, "1"},
        {0.1, "0.1"},      {2e6, "2000000"},     {293.15, "293.15"},
        {-12.5, "-12.5"},  {0.00001, "0.00001"}, {1e-6, "1e-6"},
        {1e17, "1e17"},    {5e-324, "5e-324"},   {NAN, "nan"},
        {INFINITY, "inf"}, {-INFINITY, "-inf"},  {1.7976931348623157e308, "1.7976931348623157e308"},
        {1e23, "9.999999999999999e22"}, /* Grisu2 is not always shortest, but it round-trips */
    };
    for (size_t i = 0; i < sizeof exact / sizeof exact[0]; i++) {
        size_t n = ah_format_double(b, exact[i].x);
        assert_string_equal(b, exact[i].text);
        assert_int_equal(n, strlen(exact[i].text));
    }
    /* the round trip, over random bit patterns, decimal-looking values and the edges of every
     * binade: strtod must give back the very same double */
    for (int i = 0; i < 300000; i++) {
        double x = i % 3 == 0   ? random_double()
                   : i % 3 == 1 ? (double)(int64_t)(next_u64() % 20000001u - 10000000) / 1000.0
                                : ldexp(1.0, i % 2098 - 1074);
        if (i % 3 == 2 && i % 2 == 0) x = nextafter(x, 0.0);
        size_t n = ah_format_double(b, x);
        assert_true(n < AH_FMT_DOUBLE_SIZE);
        double y = strtod(b, NULL);
        if (!same_bits(x, y)) fail_msg("%a formatted as '%s' reads back as %a", x, b, y);
    }
}

/* ---- time-series CSV ---------------------------------------------------------------------- */

static double row_value(const ah_sim_row *r, int c)
{
    switch ((ah_ts_column)c) {
    case AH_TS_TIME: return r->t;
    case AH_TS_TARGET_SPEED: return r->target_speed;
    case AH_TS_SPEED: return r->speed;
    case AH_TS_ACCEL: return r->accel;
    case AH_TS_FORCE_DEMAND: return r->force_demand;
    case AH_TS_FORCE_ENGINE: return r->force_engine;
    case AH_TS_FORCE_BRAKE: return r->force_brake;
    case AH_TS_ENGINE_SPEED: return r->engine_speed;
    case AH_TS_ENGINE_TORQUE: return r->engine_torque;
    case AH_TS_FRICTION_TORQUE: return r->friction_torque;
    case AH_TS_GEAR: return r->gear;
    case AH_TS_MODE: return r->mode;
    case AH_TS_REQUESTED_MODE: return r->requested;
    case AH_TS_CLUTCH: return r->clutch;
    case AH_TS_FIT: return r->fit;
    case AH_TS_FUEL_RATE: return r->fuel_rate;
    case AH_TS_FUEL_MASS: return r->fuel_mass;
    case AH_TS_TANK_PRESSURE: return r->tank_pressure;
    case AH_TS_TANK_TEMPERATURE: return r->tank_temperature;
    case AH_TS_TANK_MASS: return r->tank_mass;
    case AH_TS_TANK_FLOW: return r->tank_flow;
    case AH_TS_SOC_MASS: return r->soc_mass;
    case AH_TS_DISTANCE: return r->distance;
    case AH_TS_INTAKE_PRESSURE: return r->intake_pressure;
    case AH_TS_CHARGING_CLOSE: return r->charging_close;
    case AH_TS_PEAK_PRESSURE: return r->peak_pressure;
    case AH_TS_SOC_PRESSURE: return r->soc_pressure;
    case AH_TS_SOC_EXERGY: return r->soc_exergy;
    case AH_TS_TORQUE_DEMAND: return r->torque_demand;
    case AH_TS_ENGINE_POWER: return r->engine_power;
    case AH_TS_WHEEL_POWER: return r->wheel_power;
    case AH_TS_BRAKE_POWER: return r->brake_power;
    case AH_TS_CLUTCH_SLIP_POWER: return r->clutch_slip_power;
    case AH_TS_DRIVELINE_LOSS: return r->driveline_loss_power;
    case AH_TS_TANK_ENTHALPY_RATE: return r->tank_enthalpy_rate;
    case AH_TS_TANK_EXERGY_RATE: return r->tank_exergy_rate;
    case AH_TS_NCOLS: break;
    }
    return NAN;
}

/* Rows like a drive (t accumulated in steps of 0.1 so that it is not a short decimal), with
 * every mode, clutch state and fit, NAN fields, and random bit patterns in some columns. */
static void make_row(ah_sim_row *r, int k, double *t)
{
    *t += 0.1;
    double v = 10.0 + 5.0 * sin(*t * 0.05);
    r->step = k;
    r->t = *t;
    r->target_speed = v + 1e-3;
    r->speed = v;
    r->accel = 0.25 * cos(*t);
    r->force_demand = k % 7 == 0 ? -0.0 : 350.0 * cos(*t * 0.3);
    r->force_engine = random_double();
    r->force_brake = k % 11 ? 0.0 : 1234.5678;
    r->engine_speed = 2000.0 * AH_RPM * (1.0 + 0.1 * sin(*t));
    r->engine_torque = 42.0 / 3.0 * sin(*t);
    r->friction_torque = 19.7 + 1e-9 * k;
    r->gear = 1 + k % 5;
    r->mode = (ah_mode)(k % AH_MODE_COUNT);
    r->requested = (ah_mode)((k / 3) % AH_MODE_COUNT);
    r->clutch = (ah_clutch)(k % 3);
    r->fit = (ah_load_fit)((k / 2) % 3);
    r->fuel_rate = k % 4 ? 3.1e-4 * (1.0 + sin(*t)) : 0.0;
    r->fuel_mass = 1e-5 * k;
    r->tank_pressure = 2e6 + 1e3 * sin(*t);
    r->tank_temperature = 300.0 + 1.0 / (k + 1.0);
    r->tank_mass = 1.16 + 1e-7 * k;
    r->tank_flow = k % 5 ? 0.0 : -2.5e-3 / (k + 1.0);
    r->soc_mass = 0.5 + 1e-6 * k;
    r->soc_pressure = 0.8 - 1e-6 * k;
    r->soc_exergy = k % 17 ? 0.3 : -0.0;
    r->torque_demand = -12.5 + 0.01 * k;
    r->engine_power = random_double();
    r->wheel_power = k % 3 ? -1.5e4 / (k + 1.0) : 2.2e4;
    r->brake_power = k % 11 ? 0.0 : 1234.5678 * 9.5;
    r->clutch_slip_power = k % 9 ? 0.0 : 1.0 / 3.0;
    r->driveline_loss_power = 1e3 * cos(*t);
    r->tank_enthalpy_rate = k % 5 ? 0.0 : -8.1e4;
    r->tank_exergy_rate = random_double();
    r->distance = v * *t;
    r->intake_pressure = k % 2 ? NAN : 0.3e5 + k;
    r->charging_close = k % 3 ? NAN : 2.2e-4 + 1e-9 * k;
    r->peak_pressure = k % 13 == 0 ? 5e-324 : 4.5e6 * (1.0 + 0.01 * k);
}

static void test_csv_header(void **state)
{
    (void)state;
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    assert_non_null(f);
    ah_ts_writer w;
    assert_int_equal(ah_timeseries_begin(&w, f, err, sizeof err), AH_OK);
    fclose(f);
    char expected[sizeof spec_header + 1];
    snprintf(expected, sizeof expected, "%s\n", spec_header);
    assert_string_equal(text, expected);
    assert_string_equal(ah_timeseries_header(), spec_header);
    free(text);

    /* names and indexes agree with the header, in order */
    char copy[sizeof spec_header];
    memcpy(copy, spec_header, sizeof spec_header);
    int c = 0;
    for (char *save = NULL, *tok = strtok_r(copy, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save), c++) {
        assert_string_equal(ah_timeseries_column_name(c), tok);
        assert_int_equal(ah_timeseries_column_index(tok), c);
    }
    assert_int_equal(c, AH_TS_NCOLS);
    assert_null(ah_timeseries_column_name(AH_TS_NCOLS));
    assert_int_equal(ah_timeseries_column_index("speed"), -1);
    /* the old name of the mass-based state of charge, readable for one release */
    assert_int_equal(ah_timeseries_column_index("soc"), AH_TS_SOC_MASS);
}

/* Tolerance: none.  The writer's numbers are the shortest (or nearly) decimals that strtod
 * reads back to the very same double, so the comparison is bit for bit, -0 and subnormals
 * included, NAN for NAN. */
static void test_csv_roundtrip(void **state)
{
    (void)state;
    enum { N = 3000 };
    static ah_sim_row rows[N];
    double t = 0.0;
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    assert_non_null(f);
    ah_ts_writer w;
    assert_int_equal(ah_timeseries_begin(&w, f, err, sizeof err), AH_OK);
    for (int k = 0; k < N; k++) {
        make_row(&rows[k], k, &t);
        assert_int_equal(ah_timeseries_row(&w, &rows[k]), 0);
    }
    assert_int_equal(w.rows, N);
    assert_int_equal(w.err_no, 0);
    fclose(f);

    /* the text itself: names for the enums, empty fields for NAN */
    const char *line1 = strchr(text, '\n') + 1;
    assert_int_equal(strncmp(line1, "0.1,", 4), 0);
    const char *eol = strchr(line1, '\n');
    char first[1024];
    memcpy(first, line1, (size_t)(eol - line1));
    first[eol - line1] = '\0';
    assert_non_null(strstr(first, ",1,off,off,open,exact,"));
    assert_non_null(strstr(first, ",30000,0.00022,")); /* intake 0.3e5, charging close */

    ah_timeseries ts;
    assert_int_equal(ah_timeseries_read(text, len, &ts, err, sizeof err), AH_OK);
    assert_int_equal(ts.n, N);
    for (int k = 0; k < N; k++)
        for (int c = 0; c < AH_TS_NCOLS; c++) {
            double want = row_value(&rows[k], c), got = ts.col[c][k];
            if (isnan(want) ? !isnan(got) : !same_bits(want, got))
                fail_msg("row %d column %s: wrote %.17g, read %.17g", k,
                         ah_timeseries_column_name(c), want, got);
        }
    ah_timeseries_free(&ts);
    free(text);
}

static void test_csv_reader(void **state)
{
    (void)state;
    ah_timeseries ts;
    /* columns reordered, an extra one, CRLF, no final newline: all fine */
    char good[4096];
    int n = snprintf(good, sizeof good, "extra,%s\r\n", spec_header);
    const char *row = "x,1.5,2,3,4,5,6,7,8,9,10,3,motor,pump,slipping,clamped_min,1,2,3,4,5,6,"
                      "7,8,,,9,10,11,12,13,14,15,16,17,18,19";
    n += snprintf(good + n, sizeof good - (size_t)n, "%s\r\n\r\n%s", row, row);
    assert_int_equal(ah_timeseries_read(good, (size_t)n, &ts, err, sizeof err), AH_OK);
    assert_int_equal(ts.n, 2);
    assert_close(ts.col[AH_TS_TIME][1], 1.5, 0.0);
    assert_close(ts.col[AH_TS_GEAR][0], 3.0, 0.0);
    assert_close(ts.col[AH_TS_MODE][0], AH_MODE_MOTOR, 0.0);
    assert_close(ts.col[AH_TS_REQUESTED_MODE][0], AH_MODE_PUMP, 0.0);
    assert_close(ts.col[AH_TS_CLUTCH][0], AH_CLUTCH_SLIPPING, 0.0);
    assert_close(ts.col[AH_TS_FIT][0], AH_FIT_CLAMPED_MIN, 0.0);
    assert_true(isnan(ts.col[AH_TS_INTAKE_PRESSURE][1]));
    assert_true(isnan(ts.col[AH_TS_CHARGING_CLOSE][1]));
    assert_close(ts.col[AH_TS_PEAK_PRESSURE][1], 9.0, 0.0);
    assert_close(ts.col[AH_TS_TANK_EXERGY_RATE][1], 19.0, 0.0);
    ah_timeseries_free(&ts);

    /* a missing column, named */
    const char *bad = "time_s,speed_mps\n0,1\n";
    assert_int_equal(ah_timeseries_read(bad, strlen(bad), &ts, err, sizeof err), AH_ERR_PARSE);
    assert_string_equal(err, "the time-series header has no column 'target_speed_mps'");
    assert_int_equal(ts.n, 0);
    assert_null(ts.col[0]);

    /* a bad number: line and column named */
    char text[4096];
    n = snprintf(text, sizeof text, "%s\n", spec_header);
    n += snprintf(text + n, sizeof text - (size_t)n,
                  "0.1,0,0,0,0,0,0,0,0,0,1,idle,idle,open,exact,0,0,0,0,0,0,0,0,,,0,0,0,0,0,0,0,0,0,0,0\n"
                  "0.2,0,0,0,0,0,0,0,0,0,1,idle,idle,open,exact,0,0,0,0,0,0,0,0,,,1.2.3,0,0,0,0,0,0,0,0,0,0\n");
    assert_int_equal(ah_timeseries_read(text, (size_t)n, &ts, err, sizeof err), AH_ERR_PARSE);
    assert_string_equal(err, "line 3 of the time series: column 'peak_pressure_Pa' has '1.2.3', "
                             "which is not a number");

    /* an unknown mode, and a short line */
    n = snprintf(text, sizeof text, "%s\n", spec_header);
    n += snprintf(text + n, sizeof text - (size_t)n,
                  "0.1,0,0,0,0,0,0,0,0,0,1,hover,idle,open,exact,0,0,0,0,0,0,0,0,,,0,0,0,0,0,0,0,0,0,0,0\n");
    assert_int_equal(ah_timeseries_read(text, (size_t)n, &ts, err, sizeof err), AH_ERR_PARSE);
    assert_non_null(strstr(err, "'hover'"));
    n = snprintf(text, sizeof text, "%s\n0.1,0,0\n", spec_header);
    assert_int_equal(ah_timeseries_read(text, (size_t)n, &ts, err, sizeof err), AH_ERR_PARSE);
    assert_string_equal(err, "line 2 of the time series has 3 fields, the header has 36");
    n = snprintf(text, sizeof text, "%s\n%s,7\n", spec_header,
                 "0.1,0,0,0,0,0,0,0,0,0,1,idle,idle,open,exact,0,0,0,0,0,0,0,0,,,0,0,0,0,0,0,0,0,0,0,0");
    assert_int_equal(ah_timeseries_read(text, (size_t)n, &ts, err, sizeof err), AH_ERR_PARSE);
    /* a line with an extra field used to be accepted silently: the field loop stopped at the
     * header's count instead of counting them all */
    assert_string_equal(err, "line 2 of the time series has 37 fields, the header has 36");
    assert_int_equal(ah_timeseries_read("", 0, &ts, err, sizeof err), AH_ERR_PARSE);

    /* header only: zero rows, not an error */
    assert_int_equal(ah_timeseries_read(spec_header, strlen(spec_header), &ts, err, sizeof err),
                     AH_OK);
    assert_int_equal(ts.n, 0);
    ah_timeseries_free(&ts);
}

/* The writer must notice a failing stream and say so through the callback's return value. */
static void test_csv_write_failure(void **state)
{
    (void)state;
    FILE *f = fopen("/dev/full", "w");
    if (!f) skip();
    setvbuf(f, NULL, _IONBF, 0);
    ah_ts_writer w;
    assert_int_equal(ah_timeseries_begin(&w, f, err, sizeof err), AH_ERR_IO);
    assert_int_equal(w.err_no, ENOSPC);
    ah_sim_row r;
    double t = 0.0;
    make_row(&r, 1, &t);
    assert_int_not_equal(ah_timeseries_row(&w, &r), 0);
    fclose(f);

    /* buffered: the failure shows up at the latest when the buffer is flushed */
    f = fopen("/dev/full", "w");
    assert_non_null(f);
    assert_int_equal(ah_timeseries_begin(&w, f, err, sizeof err), AH_OK);
    int failed = 0;
    for (int k = 0; k < 10000 && !failed; k++) failed = ah_timeseries_row(&w, &r) != 0;
    assert_true(failed);
    assert_int_equal(w.err_no, ENOSPC);
    fclose(f);
}

/* 12 000 realistic rows stream into one file of one header and 12 000 lines (the writer's cost
 * per row is measured by the benchmark, tests/bench, never asserted here). */
static void test_csv_rows(void **state)
{
    (void)state;
    enum { N = 12000 };
    static ah_sim_row rows[N];
    double t = 0.0;
    for (int k = 0; k < N; k++) make_row(&rows[k], k, &t);
    for (int k = 0; k < N; k++) rows[k].force_engine = 300.0 * sin(0.01 * k); /* realistic */
    char path[512];
    snprintf(path, sizeof path, "%s/ts.csv", dir);
    ah_out o;
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_OK);
    ah_ts_writer w;
    assert_int_equal(ah_timeseries_begin(&w, o.f, err, sizeof err), AH_OK);
    for (int k = 0; k < N; k++) assert_int_equal(ah_timeseries_row(&w, &rows[k]), 0);
    assert_int_equal(ah_out_commit(&o, err, sizeof err), AH_OK);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    int lines = 0, c;
    while ((c = fgetc(f)) != EOF) lines += c == '\n';
    fclose(f);
    assert_int_equal(lines, N + 1);
}

/* ---- atomic output files ------------------------------------------------------------------ */

static void test_out_commit(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/a.txt", dir);
    ah_out o;
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_OK);
    assert_non_null(o.f);
    fputs("hello\n", o.f);
    /* nothing at the path until the commit, only the temporary */
    assert_int_equal(access(path, F_OK), -1);
    assert_int_equal(count_entries(dir), 1);
    assert_int_equal(ah_out_commit(&o, err, sizeof err), AH_OK);
    assert_null(o.f);
    ah_out_abort(&o); /* harmless after a commit */
    char *s = slurp(path, NULL);
    assert_non_null(s);
    assert_string_equal(s, "hello\n");
    free(s);
    assert_int_equal(count_entries(dir), 1); /* no temporary left */
    /* an ordinary file's mode, not mkstemp's 0600 */
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    mode_t mask = umask(0);
    umask(mask);
    assert_int_equal(st.st_mode & 0777, 0666 & ~mask);

    /* replacing: the new content wins, atomically */
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_OK);
    fputs("second\n", o.f);
    s = slurp(path, NULL);
    assert_string_equal(s, "hello\n"); /* the old file is intact while writing */
    free(s);
    assert_int_equal(ah_out_commit(&o, err, sizeof err), AH_OK);
    s = slurp(path, NULL);
    assert_string_equal(s, "second\n");
    free(s);
    assert_int_equal(count_entries(dir), 1);
}

static void test_out_abort(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/b.csv", dir);
    ah_out o;
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_OK);
    for (int i = 0; i < 10000; i++) fprintf(o.f, "%d,half a result\n", i);
    ah_out_abort(&o);
    ah_out_abort(&o); /* idempotent */
    assert_int_equal(access(path, F_OK), -1);
    assert_int_equal(count_entries(dir), 0);
}

/* A write that fails half-way (file size limit: EFBIG) must leave neither a file nor a
 * temporary, and must not touch the file that was there before. */
static void test_out_failed_write(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/c.json", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("old\n", f);
    fclose(f);

    struct rlimit old, lim;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    lim = old;
    lim.rlim_cur = 4096;
    void (*old_handler)(int) = signal(SIGXFSZ, SIG_IGN);
    ah_out o;
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_OK);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    for (int i = 0; i < 20000; i++) fputs("0123456789012345678901234567890123456789\n", o.f);
    ah_status st = ah_out_commit(&o, err, sizeof err);
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, old_handler);

    assert_int_equal(st, AH_ERR_IO);
    assert_non_null(strstr(err, path));
    assert_null(o.f);
    char *s = slurp(path, NULL);
    assert_non_null(s);
    assert_string_equal(s, "old\n");
    free(s);
    assert_int_equal(count_entries(dir), 1);

    /* the same through the JSON writer, to a path that did not exist */
    snprintf(path, sizeof path, "%s/d.json", dir);
    ah_sim_summary sum;
    memset(&sum, 0, sizeof sum);
    lim.rlim_cur = 16;
    old_handler = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    st = ah_summary_write_json(&sum, "x", path, err, sizeof err);
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, old_handler);
    assert_int_equal(st, AH_ERR_IO);
    assert_int_equal(access(path, F_OK), -1);
    assert_int_equal(count_entries(dir), 1);
}

static void test_out_unwritable(void **state)
{
    (void)state;
    char path[512];
    ah_out o;
    snprintf(path, sizeof path, "%s/no/such/dir/x.csv", dir);
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_ERR_IO);
    assert_null(o.f);
    char want[1024];
    snprintf(want, sizeof want,
             "cannot write '%s': creating a temporary file beside it failed: %s", path,
             strerror(ENOENT));
    assert_string_equal(err, want);
    err[0] = '\0';
    assert_int_equal(ah_out_check_writable(path, err, sizeof err), AH_ERR_IO);
    assert_string_equal(err, want);

    /* a directory where the file should go */
    assert_int_equal(ah_out_open(&o, dir, err, sizeof err), AH_ERR_IO);
    snprintf(want, sizeof want, "cannot write '%s': it is a directory", dir);
    assert_string_equal(err, want);
    assert_int_equal(ah_out_check_writable(dir, err, sizeof err), AH_ERR_IO);
    assert_int_equal(ah_out_open(&o, "", err, sizeof err), AH_ERR_IO);

    /* a read-only directory (root writes anyway, so only for other users) */
    char ro[300];
    snprintf(ro, sizeof ro, "%s/ro", dir);
    assert_int_equal(mkdir(ro, 0500), 0);
    snprintf(path, sizeof path, "%s/x.csv", ro);
    if (geteuid() != 0) {
        assert_int_equal(ah_out_check_writable(path, err, sizeof err), AH_ERR_IO);
        assert_non_null(strstr(err, path));
        assert_non_null(strstr(err, strerror(EACCES)));
        assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_ERR_IO);
        assert_non_null(strstr(err, strerror(EACCES)));
    }
    assert_int_equal(count_entries(ro), 0);

    /* the check itself leaves nothing behind */
    snprintf(path, sizeof path, "%s/ok.csv", dir);
    assert_int_equal(ah_out_check_writable(path, err, sizeof err), AH_OK);
    assert_int_equal(ah_out_check_writable("-", err, sizeof err), AH_OK);
    assert_int_equal(count_entries(dir), 1); /* only ro/ */
}

/* "-" is stdout: no temporary, no rename.  fd 1 is pointed at a file for the test. */
static void test_out_stdout(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/stdout.txt", dir);
    fflush(stdout);
    int saved = dup(STDOUT_FILENO);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(saved >= 0 && fd >= 0);
    dup2(fd, STDOUT_FILENO);
    close(fd);

    ah_out o;
    ah_status st1 = ah_out_open(&o, "-", err, sizeof err);
    int is_stdout = o.f == stdout && o.tmp == NULL;
    if (st1 == AH_OK) fputs("to stdout\n", o.f);
    ah_status st2 = st1 == AH_OK ? ah_out_commit(&o, err, sizeof err) : st1;
    ah_sim_summary sum;
    memset(&sum, 0, sizeof sum);
    sum.fuel_energy = 26.4e6;
    ah_status st3 = ah_summary_write_json(&sum, "nedc", "-", err, sizeof err);
    fflush(stdout);
    dup2(saved, STDOUT_FILENO);
    close(saved);

    assert_int_equal(st1, AH_OK);
    assert_true(is_stdout);
    assert_int_equal(st2, AH_OK);
    assert_int_equal(st3, AH_OK);
    size_t len;
    char *s = slurp(path, &len);
    assert_non_null(s);
    assert_int_equal(strncmp(s, "to stdout\n", 10), 0);
    json_error_t je;
    json_t *j = json_loads(s + 10, 0, &je);
    assert_non_null(j);
    assert_close(json_number_value(json_object_get(j, "fuel_energy_J")), 26.4e6, 0.0);
    assert_string_equal(json_string_value(json_object_get(j, "scenario")), "nedc");
    json_decref(j);
    free(s);
    assert_int_equal(count_entries(dir), 1); /* no temporary beside anything */
}

/* ---- output nodes that are not regular files (issue 11 item 6) ---------------------------- */

static void write_through(const char *path, const char *text)
{
    ah_out o;
    assert_int_equal(ah_out_check_writable(path, err, sizeof err), AH_OK);
    assert_int_equal(ah_out_open(&o, path, err, sizeof err), AH_OK);
    fputs(text, o.f);
    assert_int_equal(ah_out_commit(&o, err, sizeof err), AH_OK);
}

/* A symbolic link is followed: its target gets the bytes and the link stays a link, also
 * when the target does not exist yet (relative link contents are the link's directory's). */
static void test_out_symlink(void **state)
{
    (void)state;
    char link[512], target[512];
    snprintf(target, sizeof target, "%s/target.csv", dir);
    snprintf(link, sizeof link, "%s/link.csv", dir);
    FILE *f = fopen(target, "w");
    fputs("old\n", f);
    fclose(f);
    assert_int_equal(symlink("target.csv", link), 0);
    write_through(link, "new\n");
    struct stat st;
    assert_int_equal(lstat(link, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    char *s = slurp(target, NULL);
    assert_string_equal(s, "new\n");
    free(s);
    assert_int_equal(count_entries(dir), 2); /* no temporary left */

    /* dangling: the file the link names is created */
    char dl[512], dt[512];
    snprintf(dl, sizeof dl, "%s/dangling", dir);
    snprintf(dt, sizeof dt, "%s/created.txt", dir);
    assert_int_equal(symlink("created.txt", dl), 0);
    write_through(dl, "made\n");
    assert_int_equal(lstat(dl, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    s = slurp(dt, NULL);
    assert_non_null(s);
    assert_string_equal(s, "made\n");
    free(s);

    /* a loop is an error naming the path */
    char l1[512], l2[512];
    snprintf(l1, sizeof l1, "%s/loop1", dir);
    snprintf(l2, sizeof l2, "%s/loop2", dir);
    assert_int_equal(symlink("loop2", l1), 0);
    assert_int_equal(symlink("loop1", l2), 0);
    ah_out o;
    assert_int_equal(ah_out_open(&o, l1, err, sizeof err), AH_ERR_IO);
    assert_non_null(strstr(err, l1));
    assert_int_equal(count_entries(dir), 6);
}

/* A character device is written through, never replaced: a link in the test's directory to
 * /dev/null (writing to /dev/null is harmless; the test never renames or creates in /dev). */
static void test_out_device(void **state)
{
    (void)state;
    char link[512];
    snprintf(link, sizeof link, "%s/null", dir);
    assert_int_equal(symlink("/dev/null", link), 0);
    struct stat before, after;
    assert_int_equal(stat("/dev/null", &before), 0);
    assert_true(S_ISCHR(before.st_mode));
    write_through(link, "discarded\n");
    assert_int_equal(lstat(link, &after), 0);
    assert_true(S_ISLNK(after.st_mode)); /* the link was not replaced by a file */
    assert_int_equal(stat("/dev/null", &after), 0);
    assert_true(S_ISCHR(after.st_mode));
    assert_int_equal(after.st_rdev, before.st_rdev);
    assert_int_equal(after.st_ino, before.st_ino);
    assert_int_equal(count_entries(dir), 1);
    /* and the abort of a device output leaves it alone */
    ah_out o;
    assert_int_equal(ah_out_open(&o, link, err, sizeof err), AH_OK);
    assert_null(o.tmp);
    ah_out_abort(&o);
    assert_int_equal(stat("/dev/null", &after), 0);
    assert_true(S_ISCHR(after.st_mode));
}

/* A FIFO gets the bytes in order and stays a FIFO. */
static void test_out_fifo(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/fifo", dir);
    assert_int_equal(mkfifo(path, 0600), 0);
    /* the reader first (non-blocking), so that the writer's open does not wait */
    int rd = open(path, O_RDONLY | O_NONBLOCK);
    assert_true(rd >= 0);
    write_through(path, "through the pipe\n");
    char buf[64] = {0};
    ssize_t n = read(rd, buf, sizeof buf - 1);
    close(rd);
    assert_int_equal(n, 17);
    assert_string_equal(buf, "through the pipe\n");
    struct stat st;
    assert_int_equal(lstat(path, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(count_entries(dir), 1);
}

/* SIGTERM or SIGINT while an output is open removes its temporary (and a registered
 * directory after its files), and the process still dies of the signal. */
static void test_out_signal_cleanup(void **state)
{
    (void)state;
    const int sigs[2] = {SIGTERM, SIGINT};
    for (int k = 0; k < 2; k++) {
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            ah_out_cleanup_on_signals();
            char p[512], sub[512], inner[600];
            snprintf(p, sizeof p, "%s/result.csv", dir);
            snprintf(sub, sizeof sub, "%s/report.tmpdir", dir);
            snprintf(inner, sizeof inner, "%s/summary.json", sub);
            ah_out o;
            if (ah_out_open(&o, p, err, sizeof err)) _exit(3);
            fputs("half a result\n", o.f);
            fflush(o.f);
            if (mkdir(sub, 0700) != 0) _exit(4);
            int ds = ah_out_register_temp(sub, 1);
            FILE *f = fopen(inner, "w");
            if (!f || ds < 0) _exit(5);
            fclose(f);
            ah_out_register_temp(inner, 0);
            raise(sigs[k]);
            _exit(6); /* not reached */
        }
        int status;
        assert_int_equal(waitpid(pid, &status, 0), pid);
        assert_true(WIFSIGNALED(status));
        assert_int_equal(WTERMSIG(status), sigs[k]);
        assert_int_equal(count_entries(dir), 0);
    }
}

/* ---- SHA-256 (the report's scenario fingerprint) against FIPS 180-4's examples ------------ */

static void test_sha256(void **state)
{
    (void)state;
    char hex[65];
    ah_sha256_hex("abc", 3, hex);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    ah_sha256_hex("", 0, hex);
    assert_string_equal(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    /* 56 bytes: the padding needs a second block */
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    ah_sha256_hex(two, strlen(two), hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    char *a = malloc(1000000);
    assert_non_null(a);
    memset(a, 'a', 1000000);
    ah_sha256_hex(a, 1000000, hex);
    free(a);
    assert_string_equal(hex, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

/* ---- summary JSON ------------------------------------------------------------------------- */

/* Every double field of the summary with its JSON name. */
#define F(name, field) {name, offsetof(ah_sim_summary, field)}
static const struct {
    const char *name;
    size_t off;
} json_doubles[] = {
    F("fuel_energy_J", fuel_energy),
    F("fuel_mass_kg", fuel_mass),
    F("effective_work_J", effective_work),
    F("wheel_positive_energy_J", wheel_positive_energy),
    F("brake_energy_J", brake_energy),
    F("clutch_slip_energy_J", clutch_slip_energy),
    F("recovered_braking_energy_J", recovered_braking_energy),
    F("efficiency", efficiency),
    F("distance_m", distance),
    F("duration_s", duration),
    F("tank_initial_pressure_Pa", tank_initial_pressure),
    F("tank_final_pressure_Pa", tank_final_pressure),
    F("max_speed_error_mps", max_speed_error),
    F("energy_balance_residual", energy_balance_residual),
    F("engine_brake_work_J", engine_brake_work),
    F("indicated_work_J", indicated_work),
    F("friction_work_J", friction_work),
    F("wheel_negative_energy_J", wheel_negative_energy),
    F("driveline_loss_J", driveline_loss),
    F("rolling_energy_J", rolling_energy),
    F("aero_energy_J", aero_energy),
    F("grade_energy_J", grade_energy),
    F("kinetic_energy_change_J", kinetic_energy_change),
    F("exhaust_energy_J", exhaust_energy),
    F("combustion_loss_J", combustion_loss),
    F("tank_energy_change_J", tank_energy_change),
    F("tank_wall_heat_J", tank_wall_heat),
    F("pump_wheel_energy_J", pump_wheel_energy),
    F("clutch_slip_time_s", clutch_slip_time),
    F("brake_time_s", brake_time),
    F("trace_miss_time_s", trace_miss_time),
    F("tank_initial_temperature_K", tank_initial_temperature),
    F("tank_final_temperature_K", tank_final_temperature),
    F("tank_initial_mass_kg", tank_initial_mass),
    F("tank_final_mass_kg", tank_final_mass),
    F("tank_min_pressure_Pa", tank_min_pressure),
    F("tank_max_pressure_Pa", tank_max_pressure),
    F("tank_initial_exergy_J", tank_initial_exergy),
    F("tank_final_exergy_J", tank_final_exergy),
    F("tank_mass_in_kg", tank_mass_in),
    F("tank_mass_out_kg", tank_mass_out),
    F("charge_balance", charge_balance),
    F("exergy_charge_balance", exergy_charge_balance),
    F("corrected_fuel_energy_J", corrected_fuel_energy),
    F("fuel_consumption_l_per_100km", fuel_consumption_l100km),
};
static const struct {
    const char *name;
    size_t off;
} json_ints[] = {
    F("steps", steps),
    F("brake_events", brake_events),
    F("trace_miss_steps", trace_miss_steps),
    F("clamped_steps", clamped_steps),
    F("fallback_steps", fallback_steps),
    F("over_rev_steps", over_rev_steps),
};
#undef F

#define NDOUBLES (sizeof json_doubles / sizeof json_doubles[0])
#define NINTS (sizeof json_ints / sizeof json_ints[0])

static double *dfield(ah_sim_summary *s, size_t i)
{
    return (double *)(void *)((char *)s + json_doubles[i].off);
}

static int *ifield(ah_sim_summary *s, size_t i)
{
    return (int *)(void *)((char *)s + json_ints[i].off);
}

/* Ugly doubles (random bits, thirds, extremes) in every field, so a 15- or 16-digit dump
 * would fail the comparison. */
static void fill_summary(ah_sim_summary *s)
{
    memset(s, 0, sizeof *s);
    const double special[] = {1.0 / 3.0, 26.4e6, 0.1, 5e-324, 1.7976931348623157e308,
                              -2.0 / 7.0, 2.2250738585072014e-308, 123456789.12345679};
    for (size_t i = 0; i < NDOUBLES; i++)
        *dfield(s, i) = i < sizeof special / sizeof special[0] ? special[i] : random_double();
    for (size_t i = 0; i < NINTS; i++) *ifield(s, i) = (int)(i * 1000 + 7);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        s->time_in_mode[m] = 0.1 * (m + 1) + 1.0 / 3.0;
        s->fuel_energy_in_mode[m] = random_double();
        s->distance_in_mode[m] = 1e3 * (m + 1) / 7.0;
        s->steps_in_mode[m] = 100 * m + 3;
    }
    s->charge_sustaining = 1;
    s->has_tank = 1; /* the tank fields are numbers only with a tank (test_json_no_tank) */
}

static json_t *dump_and_load(const ah_sim_summary *s, const char *name)
{
    json_t *j = ah_summary_json(s, name);
    assert_non_null(j);
    char *text = json_dumps(j, AH_JSON_FLAGS);
    assert_non_null(text);
    json_decref(j);
    json_error_t je;
    json_t *back = json_loads(text, 0, &je);
    if (!back) fail_msg("the summary JSON does not parse: %s (line %d)", je.text, je.line);
    free(text);
    return back;
}

static void test_json_fields(void **state)
{
    (void)state;
    ah_sim_summary s;
    fill_summary(&s);
    json_t *j = dump_and_load(&s, "NEDC hybrid");
    assert_true(json_is_object(j));
    const char *required[] = {
        "fuel_energy_J", "fuel_mass_kg", "effective_work_J", "wheel_positive_energy_J",
        "brake_energy_J", "clutch_slip_energy_J", "recovered_braking_energy_J", "efficiency",
        "distance_m", "duration_s", "time_in_mode_s", "tank_initial_pressure_Pa",
        "tank_final_pressure_Pa", "max_speed_error_mps", "energy_balance_residual",
        "charge_sustaining", "scenario", "steps",
    };
    for (size_t i = 0; i < sizeof required / sizeof required[0]; i++)
        if (!json_object_get(j, required[i])) fail_msg("no '%s' in the summary", required[i]);
    for (size_t i = 0; i < NDOUBLES; i++)
        if (!json_is_real(json_object_get(j, json_doubles[i].name)))
            fail_msg("'%s' is missing or not a real", json_doubles[i].name);
    for (size_t i = 0; i < NINTS; i++) {
        json_t *v = json_object_get(j, json_ints[i].name);
        if (!json_is_integer(v)) fail_msg("'%s' is missing or not an integer", json_ints[i].name);
        assert_int_equal(json_integer_value(v), *ifield(&s, i));
    }
    assert_true(json_is_true(json_object_get(j, "charge_sustaining")));
    assert_true(json_is_boolean(json_object_get(j, "has_tank")));
    assert_true(json_is_boolean(json_object_get(j, "trace_followed")));
    assert_string_equal(json_string_value(json_object_get(j, "scenario")), "NEDC hybrid");
    json_t *tm = json_object_get(j, "time_in_mode_s");
    assert_true(json_is_object(tm));
    assert_int_equal(json_object_size(tm), AH_MODE_COUNT);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        json_t *v = json_object_get(tm, ah_mode_name((ah_mode)m));
        if (!v) fail_msg("time_in_mode_s has no '%s'", ah_mode_name((ah_mode)m));
        assert_true(same_bits(json_real_value(v), s.time_in_mode[m]));
    }
    /* the by-mode splits: one object each, every mode named, the same numbers */
    json_t *fm = json_object_get(j, "fuel_energy_in_mode_J");
    json_t *dm = json_object_get(j, "distance_in_mode_m");
    json_t *sm = json_object_get(j, "steps_in_mode");
    assert_true(json_is_object(fm) && json_is_object(dm) && json_is_object(sm));
    assert_int_equal(json_object_size(fm), AH_MODE_COUNT);
    assert_int_equal(json_object_size(dm), AH_MODE_COUNT);
    assert_int_equal(json_object_size(sm), AH_MODE_COUNT);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        const char *mn = ah_mode_name((ah_mode)m);
        assert_true(same_bits(json_real_value(json_object_get(fm, mn)), s.fuel_energy_in_mode[m]));
        assert_true(same_bits(json_real_value(json_object_get(dm, mn)), s.distance_in_mode[m]));
        json_t *k = json_object_get(sm, mn);
        assert_true(json_is_integer(k));
        assert_int_equal(json_integer_value(k), s.steps_in_mode[m]);
    }
    /* the losses by kind: six named groups, each the sum of its flat fields (the grouping
     * written out here, not read from the program) */
    json_t *lk = json_object_get(j, "energy_by_loss_kind_J");
    assert_true(json_is_object(lk));
    assert_int_equal(json_object_size(lk), 6);
    const struct {
        const char *key;
        double want;
    } kinds[] = {
        {"engine_thermal", s.combustion_loss + s.exhaust_energy},
        {"engine_friction", s.friction_work},
        {"tank_wall_heat", s.tank_wall_heat},
        {"driveline", s.driveline_loss + s.clutch_slip_energy},
        {"friction_brakes", s.brake_energy},
        {"road", s.rolling_energy + s.aero_energy + s.grade_energy},
    };
    for (size_t i = 0; i < sizeof kinds / sizeof kinds[0]; i++) {
        json_t *v = json_object_get(lk, kinds[i].key);
        if (!json_is_real(v)) fail_msg("energy_by_loss_kind_J has no real '%s'", kinds[i].key);
        assert_true(same_bits(json_real_value(v), kinds[i].want));
    }
    /* nothing unexpected: every key is one of the above */
    assert_int_equal(json_object_size(j), NDOUBLES + NINTS + 9);
    json_decref(j);

    /* an unnamed run, a name that is not UTF-8, and charge_sustaining false */
    s.charge_sustaining = 0;
    j = dump_and_load(&s, NULL);
    assert_true(json_is_null(json_object_get(j, "scenario")));
    assert_true(json_is_false(json_object_get(j, "charge_sustaining")));
    json_decref(j);
    j = dump_and_load(&s, "caf\xe9");
    assert_string_equal(json_string_value(json_object_get(j, "scenario")), "caf?");
    json_decref(j);
}

static void test_json_roundtrip(void **state)
{
    (void)state;
    for (int rep = 0; rep < 50; rep++) {
        ah_sim_summary s;
        fill_summary(&s);
        json_t *j = dump_and_load(&s, "rt");
        for (size_t i = 0; i < NDOUBLES; i++) {
            double got = json_real_value(json_object_get(j, json_doubles[i].name));
            double want = *dfield(&s, i);
            if (!same_bits(got, want))
                fail_msg("'%s': wrote %a, read back %a", json_doubles[i].name, want, got);
        }
        json_decref(j);
    }
}

static void test_json_nan_null(void **state)
{
    (void)state;
    ah_sim_summary s;
    fill_summary(&s);
    s.corrected_fuel_energy = NAN;
    s.efficiency = INFINITY;
    s.charge_balance = -INFINITY;
    s.time_in_mode[AH_MODE_PUMP] = NAN;
    json_t *j = ah_summary_json(&s, "non-finite");
    assert_non_null(j);
    char *text = json_dumps(j, AH_JSON_FLAGS);
    assert_non_null(text);
    /* jansson would refuse NaN; no 'nan' or 'inf' token may reach the text */
    assert_null(strstr(text, "nan"));
    assert_null(strstr(text, "NaN"));
    assert_null(strstr(text, "inf"));
    json_decref(j);
    json_error_t je;
    j = json_loads(text, 0, &je);
    assert_non_null(j);
    free(text);
    assert_true(json_is_null(json_object_get(j, "corrected_fuel_energy_J")));
    assert_true(json_is_null(json_object_get(j, "efficiency")));
    assert_true(json_is_null(json_object_get(j, "charge_balance")));
    assert_true(json_is_null(json_object_get(json_object_get(j, "time_in_mode_s"), "pump")));
    assert_true(json_is_real(json_object_get(j, "fuel_energy_J")));
    json_decref(j);
}

static void test_json_write_file(void **state)
{
    (void)state;
    ah_sim_summary s;
    fill_summary(&s);
    char path[512];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    assert_int_equal(ah_summary_write_json(&s, "file", path, err, sizeof err), AH_OK);
    json_error_t je;
    json_t *j = json_load_file(path, 0, &je);
    assert_non_null(j);
    assert_true(same_bits(json_real_value(json_object_get(j, "fuel_energy_J")), s.fuel_energy));
    json_decref(j);
    assert_int_equal(count_entries(dir), 1);
    size_t len;
    char *text = slurp(path, &len);
    assert_true(len > 0 && text[len - 1] == '\n');
    free(text);

    /* the error names the path */
    snprintf(path, sizeof path, "%s/missing/summary.json", dir);
    assert_int_equal(ah_summary_write_json(&s, "file", path, err, sizeof err), AH_ERR_IO);
    assert_non_null(strstr(err, path));
}

/* ---- human tables ------------------------------------------------------------------------- */

/* Table IV of the paper, plus the other figures the table prints. */
static void conventional_summary(ah_sim_summary *s)
{
    memset(s, 0, sizeof *s);
    s->has_tank = 1; /* the table tests read the tank rows */
    s->steps = 11800;
    s->duration = 1180.0;
    s->distance = 11007.0;
    s->fuel_energy = 26.4e6;
    s->fuel_mass = 26.4e6 / 43e6;
    s->fuel_consumption_l100km = s->fuel_mass / AH_FUEL_DENSITY * 1e3 / (s->distance / 1e5);
    s->effective_work = 2.10e6;
    s->brake_energy = 920.0;
    s->brake_events = 1;
    s->clutch_slip_energy = 4190.0;
    s->efficiency = 0.0796;
    s->time_in_mode[AH_MODE_IDLE] = 373.8;
    s->time_in_mode[AH_MODE_CONVENTIONAL] = 700.2;
    s->time_in_mode[AH_MODE_CUTOFF] = 106.0;
    s->clutch_slip_time = 12.5;
    s->brake_time = 2.3;
    s->tank_initial_pressure = 2e6;
    s->tank_final_pressure = 2e6;
    s->tank_initial_temperature = 300.0;
    s->tank_final_temperature = 300.0;
    s->charge_balance = 0.0;
    s->charge_sustaining = 1;
    s->corrected_fuel_energy = NAN;
    s->max_speed_error = 0.5 * AH_KMH;
    s->energy_balance_residual = 1.5e-9;
    /* a 50 L tank from 2 MPa at the dead state's 300 K: X = p V [ln(p/p0) - 1 + p0/p] with
     * p0 = 0.1 MPa, = 1e5 J x (ln 20 - 0.95) = 204.573 kJ; it ends at 125.549 kJ, so the
     * exergy balance is -79.024 kJ / 26.4 MJ = -0.29933 % */
    s->tank_initial_exergy = 2e6 * 0.05 * (log(20.0) - 1.0 + 0.05);
    s->tank_final_exergy = 125549.4;
    s->exergy_charge_balance = (125549.4 - s->tank_initial_exergy) / 26.4e6;
}

/* The line of text that contains `key`, copied into buf (or fails). */
static const char *line_with(const char *text, const char *key, char *buf, size_t bufsz)
{
    const char *p = strstr(text, key);
    if (!p) fail_msg("no line with '%s' in:\n%s", key, text);
    const char *b = p, *e = strchr(p, '\n');
    while (b > text && b[-1] != '\n') b--;
    if (!e) e = p + strlen(p);
    size_t n = (size_t)(e - b) < bufsz - 1 ? (size_t)(e - b) : bufsz - 1;
    memcpy(buf, b, n);
    buf[n] = '\0';
    return buf;
}

static char *print_to_string(const ah_sim_summary *a, const ah_sim_summary *b)
{
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    assert_non_null(f);
    if (b)
        ah_summary_print_compare(f, a, "conventional", b, "hybrid");
    else
        ah_summary_print(f, a, "NEDC conventional");
    fclose(f);
    return text;
}

static void test_table(void **state)
{
    (void)state;
    ah_sim_summary s;
    conventional_summary(&s);
    char *text = print_to_string(&s, NULL);
    char l[256];
    assert_non_null(strstr(text, "NEDC conventional"));
    line_with(text, "Total energy consumed", l, sizeof l);
    assert_non_null(strstr(l, " 26.4 MJ"));
    line_with(text, "Total mechanical energy provided", l, sizeof l);
    assert_non_null(strstr(l, " 2.10 MJ"));
    line_with(text, "Total braking energy", l, sizeof l);
    assert_non_null(strstr(l, " 0.920 kJ"));
    assert_non_null(strstr(l, "1 brake event"));
    line_with(text, "Total clutch slipping energy", l, sizeof l);
    assert_non_null(strstr(l, " 4.19 kJ"));
    line_with(text, "Global driving cycle efficiency", l, sizeof l);
    assert_non_null(strstr(l, " 7.96 %"));
    line_with(text, "Fuel mass", l, sizeof l);
    assert_non_null(strstr(l, " 0.614 kg")); /* 26.4 MJ / 43 MJ/kg */
    assert_non_null(strstr(l, "7.49 L/100 km"));
    line_with(text, "  idle", l, sizeof l);
    assert_non_null(strstr(l, " 373.8 s"));
    line_with(text, "  conventional", l, sizeof l);
    assert_non_null(strstr(l, " 700.2 s"));
    line_with(text, "  clutch slipping", l, sizeof l);
    assert_non_null(strstr(l, " 12.5 s"));
    line_with(text, "friction brakes", l, sizeof l);
    assert_non_null(strstr(l, " 2.3 s"));
    /* only modes that ran */
    assert_null(strstr(text, "  motor"));
    assert_null(strstr(text, "  pump"));
    line_with(text, "Pressure at start / end", l, sizeof l);
    {
        /* without a tank the rows say so instead of printing a nominal one */
        ah_sim_summary n = s;
        n.has_tank = 0;
        char *t2 = print_to_string(&n, NULL);
        assert_non_null(strstr(t2, "Air tank: none"));
        assert_null(strstr(t2, "Pressure at start / end"));
        assert_null(strstr(t2, "Exergy")); /* no tank, no tank exergy rows */
        free(t2);
    }
    assert_non_null(strstr(l, "2.00 / 2.00 MPa"));
    line_with(text, "Exergy at start / end", l, sizeof l);
    assert_non_null(strstr(l, " 0.205 / 0.126 MJ"));
    line_with(text, "Exergy charge balance", l, sizeof l);
    assert_non_null(strstr(l, " -0.299 %"));
    assert_non_null(strstr(l, "of fuel energy"));
    line_with(text, "Charge balance", l, sizeof l);
    assert_non_null(strstr(l, "charge-sustaining"));
    assert_null(strstr(l, "NOT"));
    line_with(text, "Largest speed error", l, sizeof l);
    assert_non_null(strstr(l, " 0.500 km/h"));
    line_with(text, "Energy balance residual", l, sizeof l);
    assert_non_null(strstr(l, "1.5e-09"));
    line_with(text, "Fallback steps", l, sizeof l);
    assert_non_null(strstr(l, " 0 steps"));
    assert_non_null(strstr(l, "of 11800"));
    /* aligned: every value ends in the same column */
    const char *keys[] = {"Total energy consumed", "Total braking energy", "  idle",
                          "Trace misses", "Exergy at start / end", "Exergy charge balance"};
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++) {
        line_with(text, keys[i], l, sizeof l);
        assert_true(strlen(l) > 53);
        assert_true(l[52] != ' ' && l[53] == ' ');
    }
    free(text);

    /* rounding noise of terms that cancel is 0, never an exponent (issue 11 item 21) */
    {
        ah_sim_summary z = s;
        z.distance = -3.32e-13 * 1e3;
        z.brake_energy = 5.50e-14 * 1e3;
        z.energy_balance_residual = 5.1e-14;
        z.fallback_steps = 5964;
        char *t3 = print_to_string(&z, NULL);
        line_with(t3, "Distance", l, sizeof l);
        assert_non_null(strstr(l, " 0.00 km"));
        assert_null(strstr(l, "e-"));
        assert_null(strstr(l, "-0"));
        line_with(t3, "Total braking energy", l, sizeof l);
        assert_non_null(strstr(l, " 0.00 kJ"));
        line_with(t3, "Energy balance residual", l, sizeof l);
        assert_non_null(strstr(l, "< 1e-12"));
        line_with(t3, "Fallback steps", l, sizeof l);
        assert_non_null(strstr(l, " 5964 steps"));
        free(t3);
    }

    /* not charge-sustaining: said so, with the corrected figure */
    s.charge_balance = -0.05;
    s.charge_sustaining = 0;
    s.corrected_fuel_energy = 27.72e6;
    text = print_to_string(&s, NULL);
    line_with(text, "Charge balance", l, sizeof l);
    assert_non_null(strstr(l, "-5.00 %"));
    assert_non_null(strstr(l, "NOT charge-sustaining"));
    line_with(text, "Corrected fuel energy", l, sizeof l);
    assert_non_null(strstr(l, " 27.7 MJ"));
    free(text);
}

static void test_table_compare(void **state)
{
    (void)state;
    ah_sim_summary a, b;
    conventional_summary(&a);
    conventional_summary(&b);
    /* Table V */
    b.fuel_energy = 22.4e6;
    b.fuel_mass = 22.4e6 / 43e6;
    b.efficiency = 0.0938;
    b.brake_energy = 0.0;
    b.brake_events = 0;
    b.recovered_braking_energy = 460.0;
    b.time_in_mode[AH_MODE_IDLE] = 0.0;
    b.time_in_mode[AH_MODE_OFF] = 373.8;
    b.time_in_mode[AH_MODE_MOTOR] = 50.0;
    b.tank_energy_change = 1e5;
    b.corrected_fuel_energy = 22.6e6;
    b.distance = a.distance - 3.32e-10; /* km: a -3.32e-13 difference of round-off */
    b.fallback_steps = 5964;
    char *text = print_to_string(&a, &b);
    char l[256];
    line_with(text, "difference", l, sizeof l);
    assert_non_null(strstr(l, "conventional"));
    assert_non_null(strstr(l, "hybrid"));
    line_with(text, "Total energy consumed (MJ)", l, sizeof l);
    assert_non_null(strstr(l, " 26.4 "));
    assert_non_null(strstr(l, " 22.4 "));
    assert_non_null(strstr(l, " -4.00"));
    line_with(text, "efficiency", l, sizeof l);
    assert_non_null(strstr(l, " 7.96 "));
    assert_non_null(strstr(l, " 9.38 "));
    assert_non_null(strstr(l, " +1.42"));
    line_with(text, "Brake events", l, sizeof l);
    assert_non_null(strstr(l, " -1"));
    line_with(text, "Time in motor (s)", l, sizeof l);
    assert_non_null(strstr(l, " 50.0 "));
    line_with(text, "Time in off (s)", l, sizeof l);
    assert_non_null(strstr(l, " +373.8"));
    assert_null(strstr(text, "Time in pump"));
    /* (a - b) / a = 4.0 / 26.4 = 15.1515 %; corrected (26.4 - 22.6) / 26.4 = 14.3939 % (a had
     * no tank change, so its corrected figure is its fuel energy) */
    line_with(text, "Fuel saving of hybrid against conventional", l, sizeof l);
    assert_non_null(strstr(l, ": 15.15 %"));
    assert_non_null(strstr(l, "corrected for the tank: 14.39 %"));
    line_with(text, "Fallback steps", l, sizeof l);
    assert_non_null(strstr(l, " +5964"));
    line_with(text, "Distance (km)", l, sizeof l);
    assert_null(strstr(l, "e-")); /* equal distances: a 0.00 difference, not noise */
    free(text);
    /* a conventional car (no tank) beside a hybrid: its tank rows are "-", not 0.1 MPa or n/a */
    a.has_tank = 0;
    b.tank_final_pressure = 2.24e6;
    text = print_to_string(&a, &b);
    line_with(text, "Tank pressure at end (MPa)", l, sizeof l);
    assert_string_equal(l + strlen(l) - 2, " -");
    assert_non_null(strstr(l, " 2.24 "));
    assert_null(strstr(l, "n/a"));
    char *dash = strstr(l, " - ");
    assert_non_null(dash); /* the conventional column */
    /* the tank's exergy likewise: "-" for the car without a tank, the hybrid's own value */
    line_with(text, "Tank exergy at start (MJ)", l, sizeof l);
    assert_non_null(strstr(l, " -  "));
    assert_non_null(strstr(l, " 0.205 "));
    line_with(text, "Exergy charge balance (% fuel energy)", l, sizeof l);
    assert_non_null(strstr(l, " -  "));
    assert_non_null(strstr(l, " -0.299 "));
    /* aligned: every table line has the same width */
    size_t width = 0;
    for (char *p = text; *p;) {
        char *e = strchr(p, '\n');
        if (!e) break;
        if (strncmp(p, "  ", 2) == 0) {
            size_t n = (size_t)(e - p);
            if (!width) width = n;
            if (n != width) fail_msg("table line of width %zu, not %zu: %.*s", n, width,
                                     (int)n, p);
        }
        p = e + 1;
    }
    assert_true(width > 0);
    free(text);

    /* nothing to correct: no corrected saving; a zero reference: n/a */
    b.corrected_fuel_energy = NAN;
    b.tank_energy_change = 0.0;
    text = print_to_string(&a, &b);
    line_with(text, "Fuel saving", l, sizeof l);
    assert_non_null(strstr(l, "15.15 %"));
    assert_null(strstr(l, "corrected"));
    free(text);
    a.fuel_energy = 0.0;
    text = print_to_string(&a, &b);
    line_with(text, "Fuel saving", l, sizeof l);
    assert_non_null(strstr(l, "n/a"));
    free(text);
}

/* A conventional car (no tank) has no tank state to report: those fields are null, the rest
 * (and the tank's zero energy change) stay numbers. */
static void test_json_no_tank(void **state)
{
    (void)state;
    ah_sim_summary s;
    memset(&s, 0, sizeof s);
    s.fuel_energy = 1e6;
    s.tank_final_pressure = 0.1e6; /* the nominal tank's, meaningless */
    s.tank_initial_exergy = 0.0;
    s.efficiency = s.charge_balance = s.exergy_charge_balance = 0.0;
    s.corrected_fuel_energy = s.fuel_consumption_l100km = 0.0;
    json_t *j = ah_summary_json(&s, "conventional");
    assert_non_null(j);
    assert_true(json_is_false(json_object_get(j, "has_tank")));
    assert_true(json_is_null(json_object_get(j, "tank_final_pressure_Pa")));
    assert_true(json_is_null(json_object_get(j, "tank_initial_exergy_J")));
    assert_true(json_is_null(json_object_get(j, "tank_mass_in_kg")));
    assert_true(json_is_real(json_object_get(j, "tank_energy_change_J")));
    assert_true(json_is_real(json_object_get(j, "fuel_energy_J")));
    json_decref(j);
    s.has_tank = 1;
    j = ah_summary_json(&s, "hybrid");
    assert_true(json_is_real(json_object_get(j, "tank_final_pressure_Pa")));
    json_decref(j);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format_double),
        cmocka_unit_test(test_csv_header),
        cmocka_unit_test(test_csv_roundtrip),
        cmocka_unit_test(test_csv_reader),
        cmocka_unit_test(test_csv_write_failure),
        cmocka_unit_test_setup_teardown(test_csv_rows, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_commit, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_abort, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_failed_write, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_unwritable, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_stdout, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_symlink, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_device, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_fifo, setup_dir, teardown_dir),
        cmocka_unit_test_setup_teardown(test_out_signal_cleanup, setup_dir, teardown_dir),
        cmocka_unit_test(test_sha256),
        cmocka_unit_test(test_json_fields),
        cmocka_unit_test(test_json_no_tank),
        cmocka_unit_test(test_json_roundtrip),
        cmocka_unit_test(test_json_nan_null),
        cmocka_unit_test_setup_teardown(test_json_write_file, setup_dir, teardown_dir),
        cmocka_unit_test(test_table),
        cmocka_unit_test(test_table_compare),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
