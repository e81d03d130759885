/* cli_info.c — `airhybrid cycle-info CYCLE`: the statistics of a driving cycle that the
 * regulations and the literature quote (duration, distance, speeds, idling, stops,
 * accelerations, relative positive acceleration) and the positive traction energy per km a
 * vehicle needs to follow it (eqs 55, 57, 58 with the Table III car by default). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "text.h"
#include "cli.h"
#include "cli_options.h"
#include "report.h"
#include "script.h"
#include "script_test.h"
#include "trace_formats.h"

static void help(void)
{
    printf("usage: airhybrid cycle-info CYCLE [options]\n\n"
           "Statistics of a driving cycle: duration, distance, maximum and mean speed (idling\n"
           "included), idle time (intervals with both ends at rest), stops, maximum\n"
           "acceleration and deceleration between samples, relative positive acceleration\n"
           "(RPA = sum of v a+ dt / distance) and the positive traction energy at the wheels\n"
           "per km for a vehicle (eqs 55, 57, 58; default the paper's Table III car).\n\n"
           "CYCLE is a shipped cycle (nedc, ece15, eudc), NAME for NAME.csv in a --cycles\n"
           "directory, a Lua file returning a cycle table (or a scenario: its cycle), or a\n"
           "cycle file (.csv, .vdri, .dri, .txt, .dat) in any of these formats, detected from\n"
           "its first line (docs/scenarios.md, \"Cycles from other tools\"):\n"
           "  airhybrid       time_s,speed_kmh | time_s,speed_mps[,grade] | t;v (m/s)\n"
           "  fastsim         time_s,mps[,grade[,road_type]]          (m/s, rise over run)\n"
           "  fastsim-legacy  cycSecs,cycMps[,cycGrade[,cycRoadType]]\n"
           "  vecto           <t>,<v>[,<grad>]  time-based .vdri      (km/h, %%)\n"
           "  sumo            t;v[;a[;slope]]   no header             (m/s, m/s^2, degrees)\n\n");
    ah_args_help(stdout, AH_CMD_CYCLE_INFO);
}

static ah_status read_csv(const char *path, ah_trace *tr, char *err, size_t errsz)
{
    FILE *f = fopen(path, "rb");
    if (!f) return ah_errf(AH_ERR_IO, err, errsz, "cannot open '%s': %s", path, strerror(errno));
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    for (;;) {
        if (!buf) {
            fclose(f);
            return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory reading '%s'", path);
        }
        n += fread(buf + n, 1, cap - n, f);
        if (n < cap) break;
        char *p = realloc(buf, cap * 2);
        if (!p) free(buf);
        buf = p;
        cap *= 2;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return ah_errf(AH_ERR_IO, err, errsz, "cannot read '%s'", path);
    }
    ah_status rc = ah_trace_parse(buf, n, path, tr, NULL, err, errsz);
    free(buf);
    return rc;
}

/* Writes the trace in a peer's format, atomically (nothing is left at the path on failure). */
static ah_status export_cycle(const ah_trace *tr, ah_trace_format f, const char *path, char *err,
                              size_t errsz)
{
    char *text;
    size_t len;
    ah_status rc = ah_trace_write(tr, f, &text, &len, err, errsz);
    if (rc) return rc;
    ah_out out;
    rc = ah_out_open(&out, path, err, errsz);
    if (!rc) {
        fwrite(text, 1, len, out.f);
        rc = ah_out_commit(&out, err, errsz);
    }
    free(text);
    return rc;
}

/* What cycle-info was asked for, and what it read: the stages of ah_cmd_cycle_info fill it in
 * turn. */
typedef struct {
    ah_script_opts so;
    ah_args args; /* holds the --cycles directories */
    const char *cycle, *vehicle_file, *export_file;
    ah_trace_format export_fmt;
    int json;
    char name[128];          /* the cycle's name, for the output */
    ah_trace tr;
    ah_vehicle veh;
    char vehicle_name[160];
} info_job;

/* The command line into J: -1 to go on, or the exit status (0 after --help, 2 on an error). */
static int parse_options(info_job *J, int argc, char **argv)
{
    ah_args *a = &J->args;
    ah_script_opts_defaults(&J->so);
    ah_args_init(a, AH_CMD_CYCLE_INFO, "airhybrid cycle-info", argc, argv);
    J->export_fmt = AH_TRACE_FMT_AIRHYBRID;
    int r;
    while ((r = ah_args_next(a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) return 2;
        if (r == AH_ARGS_WORD) {
            if (J->cycle)
                return ah_usage_error(a->cmd_name, "one cycle at a time ('%s' and '%s')",
                                      J->cycle, a->value);
            J->cycle = a->value;
            continue;
        }
        int s = ah_args_script(a, &J->so);
        if (s == AH_ARGS_ERROR) return 2;
        if (s) continue;
        switch (a->opt->id) {
        case AH_O_HELP: help(); return 0;
        case AH_O_JSON: J->json = 1; break;
        case AH_O_VEHICLE: J->vehicle_file = a->value; break;
        case AH_O_EXPORT:
            if (ah_trace_format_parse(a->value, &J->export_fmt))
                return ah_usage_error(a->cmd_name, "--export: unknown format '%s' (allowed: %s)",
                                      a->value, AH_TRACE_FORMAT_NAMES);
            if (a->i >= a->argc || a->argv[a->i][0] == '\0')
                return ah_usage_error(a->cmd_name,
                                      "--export %s: which file? (--export FMT FILE)", a->value);
            J->export_file = a->argv[a->i++];
            break;
        default: return ah_usage_error(a->cmd_name, "--%s is not handled", a->opt->name);
        }
    }
    if (!J->cycle)
        return ah_usage_error(a->cmd_name, "which cycle? (airhybrid cycle-info --help)");
    ah_args_cycles_env(a, &J->so);
    return -1;
}

/* The cycle: a file read directly, or a name or script through Lua.  0 or the exit status. */
static int read_cycle(info_job *J)
{
    char err[4096];
    ah_status rc;
    if (ah_trace_is_file_name(J->cycle)) {
        rc = read_csv(J->cycle, &J->tr, err, sizeof err);
        const char *base = strrchr(J->cycle, '/');
        snprintf(J->name, sizeof J->name, "%s", base ? base + 1 : J->cycle);
    } else {
        ah_script *S;
        rc = ah_script_new(&S, &J->so, err, sizeof err);
        if (!rc) {
            rc = ah_script_load_cycle(S, J->cycle, &J->tr, J->name, sizeof J->name, err,
                                      sizeof err);
            ah_script_free(S);
        }
    }
    if (rc) {
        fprintf(stderr, "airhybrid cycle-info: %s\n", err);
        return 2;
    }
    return 0;
}

/* The vehicle for the traction energy: Table III, or the --vehicle scenario's.  0 or the exit
 * status. */
static int read_vehicle(info_job *J)
{
    ah_vehicle_defaults(&J->veh);
    snprintf(J->vehicle_name, sizeof J->vehicle_name, "Table III");
    if (!J->vehicle_file) return 0;
    char err[4096];
    ah_script *S;
    ah_scenario sc;
    ah_status rc = ah_script_new(&S, &J->so, err, sizeof err);
    if (!rc) {
        rc = ah_script_load_scenario(S, J->vehicle_file, &sc, err, sizeof err);
        if (!rc) {
            J->veh = sc.config.vehicle;
            snprintf(J->vehicle_name, sizeof J->vehicle_name, "%s", sc.name);
            ah_scenario_free(S, &sc);
        }
        ah_script_free(S);
    }
    if (rc) {
        fprintf(stderr, "airhybrid cycle-info: --vehicle: %s\n", err);
        return 2;
    }
    return 0;
}

/* The statistics as one JSON object on stdout: 0, or 1 when it could not be written. */
static int print_json(const info_job *J, const ah_trace_stats *st, double energy)
{
    json_t *j = json_object(), *jv = json_object();
    json_object_set_new(j, "cycle", json_string(J->name));
    json_object_set_new(j, "samples", json_integer((json_int_t)J->tr.n));
    json_object_set_new(j, "duration_s", json_real(st->duration));
    json_object_set_new(j, "distance_m", json_real(st->distance));
    json_object_set_new(j, "max_speed_mps", json_real(st->max_speed));
    json_object_set_new(j, "mean_speed_mps", json_real(st->mean_speed));
    json_object_set_new(j, "idle_time_s", json_real(st->idle_time));
    json_object_set_new(j, "stops", json_integer(st->stops));
    json_object_set_new(j, "max_accel_mps2", json_real(st->max_accel));
    json_object_set_new(j, "max_decel_mps2", json_real(st->max_decel));
    json_object_set_new(j, "rpa_mps2", json_real(st->rpa));
    double per_km = st->traction_energy_per_km;
    json_object_set_new(j, "traction_energy_J_per_km",
                        isfinite(per_km) ? json_real(per_km) : json_null());
    json_object_set_new(j, "traction_energy_J", isfinite(energy) ? json_real(energy)
                                                                 : json_null());
    json_object_set_new(jv, "source", json_string(J->vehicle_name));
    json_object_set_new(jv, "mass_kg", json_real(J->veh.mass));
    json_object_set_new(j, "vehicle", jv);
    return ah_cli_json_stdout("airhybrid cycle-info", j);
}

/* The statistics as the table on stdout. */
static void print_table(const info_job *J, const ah_trace_stats *st, double energy)
{
    const ah_vehicle *veh = &J->veh;
    printf("Driving cycle %s (%zu samples%s)\n", J->name, J->tr.n,
           J->tr.grade ? ", with grade" : "");
    printf("  Duration (s)                          %10.1f\n", st->duration);
    printf("  Distance (km)                         %10.4f   (%.1f m)\n", st->distance / 1e3,
           st->distance);
    printf("  Maximum speed (km/h)                  %10.2f\n", st->max_speed * 3.6);
    printf("  Mean speed, idling included (km/h)    %10.3f\n", st->mean_speed * 3.6);
    printf("  Idle time (s)                         %10.1f   (%.1f %% of the duration)\n",
           st->idle_time, st->duration > 0 ? 100.0 * st->idle_time / st->duration : 0.0);
    printf("  Stops                                 %10d\n", st->stops);
    printf("  Maximum acceleration (m/s^2)          %10.3f\n", st->max_accel);
    printf("  Maximum deceleration (m/s^2)          %10.3f\n", st->max_decel);
    printf("  Relative positive acceleration (m/s^2)%10.4f\n", st->rpa);
    printf("  Positive traction energy (kJ/km)      %10.1f   (%.3f MJ over the cycle)\n",
           st->traction_energy_per_km / 1e3, energy / 1e6);
    printf("    for the vehicle of %s: %.0f kg, k_r %g, A_f C_x %.4g m^2\n", J->vehicle_name,
           veh->mass, veh->rolling_coefficient, veh->frontal_area * veh->drag_coefficient);
}

/* --export, then the statistics (eqs 55, 57, 58 in ah_trace_stats_compute).  The exit status. */
static int report_cycle(const info_job *J)
{
    char err[4096];
    if (J->export_file && export_cycle(&J->tr, J->export_fmt, J->export_file, err, sizeof err)) {
        fprintf(stderr, "airhybrid cycle-info: --export %s %s: %s\n",
                ah_trace_format_name(J->export_fmt), J->export_file, err);
        return 2;
    }
    if (J->export_file && strcmp(J->export_file, "-") == 0) return 0; /* stdout: the cycle alone */
    ah_trace_stats st;
    ah_trace_stats_compute(&J->tr, &J->veh, &st);
    double energy = st.traction_energy_per_km * st.distance / 1000.0;
    if (J->json) return print_json(J, &st, energy);
    print_table(J, &st, energy);
    return ah_cli_flush_stdout("airhybrid cycle-info") ? 1 : 0;
}

int ah_cmd_cycle_info(int argc, char **argv)
{
    info_job *J = calloc(1, sizeof *J);
    if (!J) {
        fprintf(stderr, "airhybrid cycle-info: out of memory\n");
        return 1;
    }
    int rc = parse_options(J, argc, argv);
    if (rc < 0 && !(rc = read_cycle(J))) {
        if (!(rc = read_vehicle(J))) rc = report_cycle(J);
        ah_trace_free(&J->tr);
    }
    free(J);
    return rc;
}
