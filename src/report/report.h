/* report.h — everything a run leaves behind: atomic output files, the streamed time-series CSV
 * (and its reader), the summary as JSON and the human energy-balance tables laid out like the
 * paper's Tables IV and V.
 *
 * Files are written to a temporary in the same directory and renamed onto their path only
 * when every byte made it to disk, so a failed or interrupted run never leaves a truncated
 * file that looks like a result.  Machine outputs (CSV, JSON) are SI and round-trip exactly;
 * only the human tables use MJ, kJ, km/h and MPa.
 */
#ifndef AH_REPORT_H
#define AH_REPORT_H

#include <stddef.h>
#include <stdio.h>

#include <jansson.h>

#include "sim.h"
#include "status.h"

/* ---- atomic output files ------------------------------------------------------------------ */

typedef struct {
    FILE *f;     /* write here between open and commit/abort */
    char *path;  /* the node written (owned): the path with its symbolic links followed */
    char *tmp;   /* the temporary (owned); NULL for stdout, a device or a FIFO */
    char *buf;   /* stdio buffer (owned) */
    int slot;    /* the temporary's entry in the signal-cleanup registry, -1: none */
} ah_out;

/* Opens `path` for writing.  "-" means stdout.  A symbolic link is followed to its target
 * (which is written, the link stays).  A device, FIFO or socket is written through as a
 * shell redirection would (never replaced, nothing renamed: `--csv /dev/null` is safe as
 * root).  Anything else - a regular file or nothing yet - is written through a temporary
 * `<target>.tmpXXXXXX` in the same directory, renamed onto the target at the commit.  Fails
 * with AH_ERR_IO naming the path and the system's reason (missing or unwritable directory,
 * path is a directory, a link loop). */
ah_status ah_out_open(ah_out *o, const char *path, char *err, size_t errsz);
/* Flushes, syncs and closes the temporary, checking every write, then renames it onto the
 * path.  On any failure the temporary is removed and nothing is left at the path that was not
 * there before.  Always releases o; calling ah_out_abort afterwards is harmless. */
ah_status ah_out_commit(ah_out *o, char *err, size_t errsz);
/* Discards the output: closes and removes the temporary.  Idempotent; stdout is left open
 * (what went to a device or FIFO is gone already). */
void ah_out_abort(ah_out *o);
/* Checks, by creating and removing a temporary beside it (a device or FIFO: by its write
 * permission), that `path` could be written, so a caller can fail before a long simulation
 * instead of after it.  "-" is always writable. */
ah_status ah_out_check_writable(const char *path, char *err, size_t errsz);

/* SIGINT, SIGTERM and SIGHUP remove every temporary still registered (the outputs' and a
 * report directory being built), then end the process by the same signal.  A signal that
 * is ignored (nohup) stays ignored.  Call once, early, in a command that writes outputs. */
void ah_out_cleanup_on_signals(void);
/* The registry itself, for other temporaries (report_run.c's directory and its files): a
 * slot number, or -1 when the registry is full (the temporary then has no signal cleanup);
 * is_dir: removed with rmdir after every file.  Unregister when it is committed or gone. */
int ah_out_register_temp(const char *path, int is_dir);
void ah_out_unregister_temp(int slot);

/* ---- time-series CSV ---------------------------------------------------------------------- */

/* Columns, in file order. */
typedef enum {
    AH_TS_TIME = 0,
    AH_TS_TARGET_SPEED,
    AH_TS_SPEED,
    AH_TS_ACCEL,
    AH_TS_FORCE_DEMAND,
    AH_TS_FORCE_ENGINE,
    AH_TS_FORCE_BRAKE,
    AH_TS_ENGINE_SPEED,
    AH_TS_ENGINE_TORQUE,
    AH_TS_FRICTION_TORQUE,
    AH_TS_GEAR,
    AH_TS_MODE,           /* read back as the ah_mode value */
    AH_TS_REQUESTED_MODE, /* ah_mode */
    AH_TS_CLUTCH,         /* ah_clutch */
    AH_TS_FIT,            /* ah_load_fit */
    AH_TS_FUEL_RATE,
    AH_TS_FUEL_MASS,
    AH_TS_TANK_PRESSURE,
    AH_TS_TANK_TEMPERATURE,
    AH_TS_TANK_MASS,
    AH_TS_TANK_FLOW,
    AH_TS_SOC_MASS,       /* "tank_soc_mass"; read as "soc" too (its name in 0.1.0) */
    AH_TS_DISTANCE,
    AH_TS_INTAKE_PRESSURE,
    AH_TS_CHARGING_CLOSE,
    AH_TS_PEAK_PRESSURE,
    AH_TS_SOC_PRESSURE,
    AH_TS_SOC_EXERGY,
    AH_TS_TORQUE_DEMAND,
    AH_TS_ENGINE_POWER,   /* the power flows (sim.h), W, averages over the step */
    AH_TS_WHEEL_POWER,
    AH_TS_BRAKE_POWER,
    AH_TS_CLUTCH_SLIP_POWER,
    AH_TS_DRIVELINE_LOSS,
    AH_TS_TANK_ENTHALPY_RATE,
    AH_TS_TANK_EXERGY_RATE,
    AH_TS_NCOLS
} ah_ts_column;

/* "time_s", "target_speed_mps", ...; NULL out of range. */
const char *ah_timeseries_column_name(int col);
/* The column with that header name, or -1.  The old name "soc" gives AH_TS_SOC_MASS. */
int ah_timeseries_column_index(const char *name);
/* The full header line, without the newline. */
const char *ah_timeseries_header(void);
/* "exact", "clamped_max", "clamped_min" (the CSV's spelling of ah_load_fit). */
const char *ah_fit_name(ah_load_fit fit);

/* Streams rows to f.  Numbers are written with ah_format_double (exact round trip); NAN is an
 * empty field. */
typedef struct {
    FILE *f;
    long rows;   /* rows written so far */
    int err_no;  /* errno of the first failed write, 0 while all is well */
    int pending; /* 1: the header is written with the first row (ah_timeseries_begin_lazy) */
    int n_signals; /* the strategy's logged signals: columns after the built-in ones */
} ah_ts_writer;

/* Writes the header (the built-in columns; a row's signals are not written).  AH_ERR_IO if
 * the stream is already in error or the write fails. */
ah_status ah_timeseries_begin(ah_ts_writer *w, FILE *f, char *err, size_t errsz);
/* The same with the columns of sig's names after the built-in ones (sig NULL: none). */
ah_status ah_timeseries_begin_signals(ah_ts_writer *w, FILE *f, const ah_sim_signals *sig,
                                      char *err, size_t errsz);
/* Writes the header with the first row, whose signals (a strategy names them at its first
 * step) give the extra columns; ah_timeseries_end writes it when no row came. */
void ah_timeseries_begin_lazy(ah_ts_writer *w, FILE *f);
ah_status ah_timeseries_end(ah_ts_writer *w, char *err, size_t errsz);
/* An ah_row_fn: ud is an ah_ts_writer.  Returns AH_ERR_IO once a write has failed (w->err_no
 * then says why).  Allocates nothing. */
ah_status ah_timeseries_row(void *ud, const ah_sim_row *r);

/* The output interval of --csv and --report: a row is passed on when it is the first, when
 * `every_steps` steps have passed since the last one passed (>= 1), or when `every_s` seconds
 * have (> 0; the row whose time reaches the next multiple of every_s).  Both 0: every row. */
typedef struct {
    long every_steps;
    double every_s;
    long seen;       /* rows offered so far */
    double next_t;   /* the time the next row passes at (every_s) */
    ah_row_fn next;  /* the writer(s) behind the filter */
    void *next_ud;
} ah_row_thin;

/* An ah_row_fn: ud is an ah_row_thin. */
ah_status ah_row_thin_row(void *ud, const ah_sim_row *r);
/* Parses "N" (every N steps, a whole number >= 1) or "Ts" (every T seconds, T > 0), e.g.
 * "10", "1s", "0.5s"; -1 with a message naming the value and the two forms. */
int ah_row_thin_parse(ah_row_thin *t, const char *text, char *err, size_t errsz);

/* Passes every row to both writers (the --csv stream and the report's). */
typedef struct {
    ah_row_fn fn[2];
    void *ud[2];
} ah_row_tee;
ah_status ah_row_tee_row(void *ud, const ah_sim_row *r);

/* A time series read back: col[c][i] is column c of row i.  Enum columns hold the enum value,
 * empty fields NAN. */
typedef struct {
    size_t n;
    double *col[AH_TS_NCOLS];
} ah_timeseries;

/* Parses CSV text (need not be NUL-terminated).  Columns are found by header name, so extra
 * columns are ignored and order does not matter, but every known column must be present
 * (a file of an older version, without the power flows, is refused with the column's name).
 * Accepts LF or CRLF and a missing final newline.  On error *out is empty and err names the
 * line and column. */
ah_status ah_timeseries_read(const char *text, size_t len, ah_timeseries *out, char *err,
                             size_t errsz);
void ah_timeseries_free(ah_timeseries *ts);

/* Writes the shortest-or-nearly-shortest decimal that reads back (strtod) to exactly x (Grisu2:
 * always round-trips, shortest in >99 % of cases).  "nan", "inf", "-inf" for non-finite
 * values.  buf needs AH_FMT_DOUBLE_SIZE bytes; returns the length, the text is NUL-terminated. */
#define AH_FMT_DOUBLE_SIZE 32
size_t ah_format_double(char *buf, double x);

/* ---- summary JSON ------------------------------------------------------------------------- */

/* One object with every summary field, SI, names suffixed with their unit; non-finite numbers
 * become null.  NULL on allocation failure.  The caller owns the reference. */
json_t *ah_summary_json(const ah_sim_summary *s, const char *scenario_name);
/* Dumps j (indented, doubles at 17 digits so they round-trip) plus a newline to o->f. */
ah_status ah_json_dump(ah_out *o, const json_t *j, char *err, size_t errsz);
/* ah_summary_json written atomically to path ("-": stdout). */
ah_status ah_summary_write_json(const ah_sim_summary *s, const char *scenario_name,
                                const char *path, char *err, size_t errsz);
/* The flags ah_json_dump uses, for callers that dump to a string. */
#define AH_JSON_FLAGS (JSON_INDENT(2) | JSON_REAL_PRECISION(17))

/* ---- human tables ------------------------------------------------------------------------- */

/* The energy balance of one run, as in Tables IV/V, plus mode times, the tank and the trace. */
void ah_summary_print(FILE *f, const ah_sim_summary *s, const char *name);
/* Two runs side by side with their difference (b - a) and, last, the fuel saving of b against
 * a, (E_a - E_b) / E_a, also corrected for the tank when both corrected figures exist. */
void ah_summary_print_compare(FILE *f, const ah_sim_summary *a, const char *name_a,
                              const ah_sim_summary *b, const char *name_b);

/* Up to AH_COMPARE_MAX runs side by side, one column each (the first the reference): the
 * rows of ah_summary_print_compare without the difference column, with the time and the fuel
 * by mode, then each later run's fuel saving against the first (corrected too when a tank
 * changed) and a warning per run that is not charge-sustaining. */
#define AH_COMPARE_MAX 8
void ah_summary_print_compare_n(FILE *f, const ah_sim_summary *const *S,
                                const char *const *names, size_t n);
/* Sets o.fuel_saving_vs_first and o.fuel_saving_corrected_vs_first: each run's (E_1 - E_k) /
 * E_1 against the first, plain and corrected for the tank (0 for the first; null where it has
 * no meaning).  The JSON of three runs or more (run --json, a report's summary.json). */
void ah_savings_json(json_t *o, const ah_sim_summary *const *S, size_t n);

/* The fuel energy corrected for the tank: the summary's figure when finite, the plain fuel
 * energy when the tank did not change (a conventional engine), NAN otherwise. */
double ah_summary_corrected_fuel(const ah_sim_summary *s);

/* SAE J1711-style correction: the fuel energies F[i] of n runs of one scenario from different
 * initial tank pressures regressed on their tanks' net energy changes N[i], read at zero
 * change (least squares).  NAN with fewer than two runs or changes too alike to fit. */
double ah_j1711_fit(const double *N, const double *F, int n);

/* One more run of the scenario being corrected, from the initial tank pressure p (Pa). */
typedef ah_status (*ah_rerun_fn)(void *ud, double p, ah_sim_summary *out);

/* Sets sum's corrected fuel energy the one way `run`, `airhybrid.run`, `optimize` and `sweep`
 * give it: a run without a tank, or a charge-sustaining one, is its own; otherwise, when rerun
 * is given, the scenario runs again from 0.1 MPa above and below p0 (halfway to a tank limit
 * nearer than that: [p_min, p_max] are the tank's) and ah_j1711_fit reads the three runs at
 * zero change.  It stays as it was (NAN) when there is no rerun or no fit. */
void ah_j1711_correct(ah_sim_summary *sum, double p0, double p_min, double p_max,
                      ah_rerun_fn rerun, void *ud);

#endif
