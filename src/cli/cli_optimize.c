/* cli_optimize.c — `airhybrid optimize SCENARIO.lua`: the fuel-optimal schedule of modes and
 * gears over the scenario's cycle by dynamic programming (optimize/dp.h), replayed through
 * the forward simulation, with both fuels and the replay's full summary. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "dp.h"
#include "report.h"
#include "report_figures.h"
#include "report_run.h"
#include "script.h"
#include "cli_options.h"
#include "text.h"

typedef struct {
    ah_script_opts so;
    ah_dp_options dp;
    double dt;
    int json;
    const char *schedule, *report, *compare, *csv;
} opt_opts;

static void help(void)
{
    printf("usage: airhybrid optimize [options] SCENARIO.lua\n\n"
           "The least fuel any strategy can burn on the scenario's cycle with its engine, tank\n"
           "and car: a dynamic programme (Bellman's backward recursion over time stages and a\n"
           "tank-pressure grid) chooses the mode and gear of every stage, the trace followed\n"
           "exactly.  The schedule is then replayed through the forward simulation (the replay\n"
           "strategy); both the predicted and the replayed fuel are printed, with the replay's\n"
           "summary.  A car without a tank gets its best gears and cut-off.\n\n");
    ah_args_help(stdout, AH_CMD_OPTIMIZE);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int parse_modes(const char *v, unsigned *out)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", v);
    unsigned m = 0;
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        ah_mode md;
        if (ah_mode_parse(tok, &md)) return -1;
        m |= 1u << md;
    }
    *out = m;
    return m ? 0 : -1;
}

static ah_status write_schedule(const char *path, const ah_dp_result *r, char *err,
                                size_t errsz)
{
    ah_out o;
    ah_status st = ah_out_open(&o, path, err, errsz);
    if (st) return st;
    fprintf(o.f, "# airhybrid optimize: %s state, %d x %d levels, %d stages of %g s, end %s\n",
            ah_dp_state_name(r->state), r->levels, r->temperature_levels, r->n_stages, r->stage,
            ah_dp_end_name(r->end));
    fprintf(o.f, "time_s,mode,gear,mode_run,fuel_energy_J,tank_pressure_Pa,tank_temperature_K,"
                 "equivalence_factor\n");
    for (int k = 0; k < r->n_stages; k++) {
        const ah_dp_stage *s = &r->stages[k];
        char a[32], b[32], c[32], d[32], e[32];
        ah_format_double(a, s->t);
        ah_format_double(b, s->fuel_energy);
        ah_format_double(c, s->tank_pressure);
        ah_format_double(d, s->tank_temperature);
        ah_format_double(e, s->equivalence_factor);
        fprintf(o.f, "%s,%s,%d,%s,%s,%s,%s,%s\n", a, ah_mode_name(s->mode), s->gear,
                ah_mode_name(s->mode_run), b, isnan(s->tank_pressure) ? "" : c,
                isnan(s->tank_temperature) ? "" : d, isnan(s->equivalence_factor) ? "" : e);
    }
    return ah_out_commit(&o, err, errsz);
}

static json_t *result_json(const ah_dp_result *r, const ah_sim_summary *rep, const char *name,
                           double wall, int threads, int guarded)
{
    json_t *j = json_object();
    json_object_set_new(j, "scenario", json_string(name));
    json_object_set_new(j, "predicted_fuel_energy_J", json_real(r->predicted_fuel_energy));
    json_object_set_new(j, "path_fuel_energy_J", json_real(r->path_fuel_energy));
    json_object_set_new(j, "replay_fuel_energy_J", json_real(rep->fuel_energy));
    json_object_set_new(j, "replay_difference",
                        json_real((rep->fuel_energy - r->predicted_fuel_energy) /
                                  (r->predicted_fuel_energy > 0 ? r->predicted_fuel_energy : 1)));
    json_object_set_new(j, "replay_guarded_steps", json_integer(guarded));
    json_object_set_new(j, "state", json_string(ah_dp_state_name(r->state)));
    json_t *g = json_object();
    json_object_set_new(g, "pressure_levels", json_integer(r->levels));
    json_object_set_new(g, "temperature_levels", json_integer(r->temperature_levels));
    json_object_set_new(g, "pressure_min_Pa", isnan(r->grid_lo) ? json_null() : json_real(r->grid_lo));
    json_object_set_new(g, "pressure_max_Pa", isnan(r->grid_hi) ? json_null() : json_real(r->grid_hi));
    json_object_set_new(g, "temperature_min_K",
                        isnan(r->tgrid_lo) ? json_null() : json_real(r->tgrid_lo));
    json_object_set_new(g, "temperature_max_K",
                        isnan(r->tgrid_hi) ? json_null() : json_real(r->tgrid_hi));
    json_object_set_new(j, "grid", g);
    json_t *s = json_object();
    json_object_set_new(s, "count", json_integer(r->n_stages));
    json_object_set_new(s, "length_s", json_real(r->stage));
    json_object_set_new(s, "steps_per_stage", json_integer(r->substeps));
    json_object_set_new(s, "dt_s", json_real(r->dt));
    json_object_set_new(j, "stages", s);
    json_t *e = json_object();
    json_object_set_new(e, "kind", json_string(ah_dp_end_name(r->end)));
    json_object_set_new(e, "pressure_min_Pa", isnan(r->end_lo) ? json_null() : json_real(r->end_lo));
    json_object_set_new(e, "pressure_max_Pa", isnan(r->end_hi) ? json_null() : json_real(r->end_hi));
    json_object_set_new(j, "end", e);
    json_t *m = json_array();
    for (int i = 0; i < AH_MODE_COUNT; i++)
        if (r->modes & (1u << i)) json_array_append_new(m, json_string(ah_mode_name((ah_mode)i)));
    json_object_set_new(j, "modes", m);
    json_object_set_new(j, "controls", json_integer(r->n_controls));
    json_object_set_new(j, "threads", json_integer(threads));
    json_object_set_new(j, "wall_time_s", json_real(wall));
    json_object_set_new(j, "replay", ah_summary_json(rep, name));
    return j;
}

static void print_result(const ah_dp_result *r, const ah_sim_summary *rep, const char *name,
                         double wall, int threads, int guarded)
{
    printf("The optimum of %s (dynamic programming)\n\n", name);
    printf("  state                 %s\n", ah_dp_state_name(r->state));
    if (r->state != AH_DP_STATE_NONE)
        printf("  grid                  %d pressure levels, %.4g to %.4g MPa%s\n", r->levels,
               r->grid_lo * 1e-6, r->grid_hi * 1e-6,
               r->state == AH_DP_STATE_FULL ? " (and temperature levels)" : "");
    if (r->state == AH_DP_STATE_FULL)
        printf("                        %d temperature levels, %.0f to %.0f K\n",
               r->temperature_levels, r->tgrid_lo, r->tgrid_hi);
    printf("  stages                %d of %g s (%d step%s of %g s each)\n", r->n_stages,
           r->stage, r->substeps, r->substeps == 1 ? "" : "s", r->dt);
    printf("  controls              %d (modes and gears)\n", r->n_controls);
    if (r->state != AH_DP_STATE_NONE)
        printf("  end                   %s: %.4g MPa%s at the end (reached: %.4g MPa)\n",
               ah_dp_end_name(r->end), r->end_lo * 1e-6,
               r->end == AH_DP_END_FIXED ? " (the band's lower end)" : " or more", r->final_tank_pressure * 1e-6);
    printf("  wall time             %.3f s on %d thread%s\n\n", wall, threads,
           threads == 1 ? "" : "s");
    printf("  predicted fuel        %.6g MJ (the cost-to-go at the start)\n",
           r->predicted_fuel_energy * 1e-6);
    printf("  replayed fuel         %.6g MJ (%+.3f %% of the prediction)%s\n",
           rep->fuel_energy * 1e-6,
           100.0 * (rep->fuel_energy - r->predicted_fuel_energy) / r->predicted_fuel_energy,
           guarded ? " [guard used]" : "");
    printf("\nThe replay (airhybrid.strategies.replay):\n\n");
    ah_summary_print(stdout, rep, name);
}

/* The scenario's run with its own strategy, rows kept, for the report's comparison. */
/* A rerun of the compared scenario's correction (ah_j1711_correct): from another initial
 * tank pressure, at the same step. */
typedef struct {
    ah_script *S;
    const char *path;
    double dt;
} rerun_ctx;

static ah_status rerun(void *ud, double p, ah_sim_summary *out)
{
    const rerun_ctx *c = ud;
    ah_scenario sc;
    char err[1024];
    ah_status rc = ah_script_load_scenario(c->S, c->path, &sc, err, sizeof err);
    if (rc) return rc;
    if (c->dt > 0) sc.config.dt = c->dt;
    sc.config.tank_pressure = p;
    rc = ah_script_simulate(c->S, &sc, NULL, NULL, out, err, sizeof err);
    ah_scenario_free(c->S, &sc);
    return rc;
}

/* The strategy's run the optimum is compared with, its fuel corrected as `run` corrects it. */
static ah_status run_compare(const char *path, const opt_opts *oo, ah_report_rows *keep,
                             ah_sim_summary *sum, char *name, size_t namesz, ah_sim_config *cfg,
                             char *err, size_t errsz)
{
    ah_script *S;
    ah_status rc = ah_script_new(&S, &oo->so, err, errsz);
    if (rc) return rc;
    ah_scenario sc;
    rc = ah_script_load_scenario(S, path, &sc, err, errsz);
    if (!rc) {
        if (oo->dt > 0) sc.config.dt = oo->dt;
        snprintf(name, namesz, "%s", sc.name);
        *cfg = sc.config;
        rc = ah_script_simulate(S, &sc, ah_report_rows_add, keep, sum, err, errsz);
        ah_scenario_free(S, &sc);
    }
    rerun_ctx c = {S, path, oo->dt};
    if (!rc)
        ah_j1711_correct(sum, cfg->tank_pressure, cfg->tank.min_pressure, cfg->tank.max_pressure,
                         rerun, &c);
    ah_script_free(S);
    return rc;
}

static int fail(const char *what, const char *err)
{
    fprintf(stderr, "airhybrid optimize: %s%s%s\n", what ? what : "", what ? ": " : "", err);
    return 1;
}

/* The command line into oo and *path: -1 to go on, or the exit status (0 after --help). */
static int parse_options(opt_opts *oo, ah_args *a, const char **path)
{
    int r, bad = 0;
    while (!bad && (r = ah_args_next(a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) {
            bad = 2;
            break;
        }
        if (r == AH_ARGS_WORD) {
            if (*path)
                bad = ah_usage_error(a->cmd_name, "one scenario at a time (%s and %s given)",
                                     *path, a->value);
            *path = a->value;
            continue;
        }
        int sc = ah_args_script(a, &oo->so);
        if (sc == AH_ARGS_ERROR) bad = 2;
        if (sc) continue;
        const char *v = a->value;
        switch (a->opt->id) {
        case AH_O_HELP: help(); return 0;
        case AH_O_JSON: oo->json = 1; break;
        case AH_O_SCHEDULE: oo->schedule = v; break;
        case AH_O_CSV: oo->csv = v; break;
        case AH_O_REPORT: oo->report = v; break;
        case AH_O_COMPARE: oo->compare = v; break;
        case AH_O_GRID: oo->dp.levels = (int)a->number; break;
        case AH_O_TEMPERATURE_GRID: oo->dp.temperature_levels = (int)a->number; break;
        case AH_O_STAGE: oo->dp.stage = a->number; break;
        case AH_O_DT: oo->dt = a->number; break;
        case AH_O_JOBS: oo->dp.threads = (int)a->number; break;
        case AH_O_END:
            if (ah_dp_end_parse(v, &oo->dp.end))
                bad = ah_usage_error(a->cmd_name, "--end %s is not allowed: charge-sustaining, "
                                                  "free or fixed", v);
            break;
        case AH_O_MODES:
            if (parse_modes(v, &oo->dp.modes))
                bad = ah_usage_error(a->cmd_name, "--modes %s is not allowed: a comma-separated "
                                                  "list of off, idle, cutoff, conventional, "
                                                  "motor, pump, supercharge, undercharge", v);
            break;
        case AH_O_STATE:
            if (strcmp(v, "auto") == 0) oo->dp.state = AH_DP_STATE_AUTO;
            else if (strcmp(v, "pressure") == 0) oo->dp.state = AH_DP_STATE_PRESSURE;
            else if (strcmp(v, "full") == 0) oo->dp.state = AH_DP_STATE_FULL;
            else
                bad = ah_usage_error(a->cmd_name, "--state %s is not allowed: auto, pressure or "
                                                  "full", v);
            break;
        default: bad = ah_usage_error(a->cmd_name, "--%s is not handled", a->opt->name);
        }
    }
    if (bad) return bad;
    ah_args_cycles_env(a, &oo->so);
    return -1;
}

/* The report's run for a scenario's configuration (its engine derived). */
static ah_report_run report_run_of(const char *name, const ah_sim_summary *sum,
                                   const ah_report_rows *kept, const ah_sim_config *cfg)
{
    ah_engine e = cfg->engine;
    ah_engine_init(&e, NULL, 0);
    return (ah_report_run){.name = name,
                           .sum = sum,
                           .rows = kept->rows,
                           .n_rows = kept->n,
                           .engine = e,
                           .charging_valve = cfg->charging_valve,
                           .tank_min_pressure = cfg->tank.min_pressure,
                           .tank_max_pressure = cfg->tank.max_pressure,
                           .tank_temperature = cfg->tank_temperature,
                           /* the exergy's dead state, as the run's (sim.c) */
                           .tank_ambient_temperature = cfg->tank.ambient_temperature,
                           .ambient_pressure = cfg->ambient_pressure};
}

/* Before the optimisation: a scenario given, --compare with --report, and every output
 * checked, so that a run is not lost to an output that cannot be written (they are written
 * only after the optimisation and its replay succeeded: nothing half-written).  -1 to go on,
 * or the exit status. */
static int check_outputs(const opt_opts *oo, const char *path)
{
    const char *cmd = "airhybrid optimize";
    if (!path) return ah_usage_error(cmd, "give a scenario (airhybrid optimize SCENARIO.lua)");
    if (oo->compare && !oo->report)
        return ah_usage_error(cmd, "--compare sets a strategy beside the optimum in the "
                                   "report: give --report DIR too");
    char err[4096];
    if (oo->schedule && ah_out_check_writable(oo->schedule, err, sizeof err))
        return fail("--schedule", err), 2;
    if (oo->csv && ah_out_check_writable(oo->csv, err, sizeof err)) return fail("--csv", err), 2;
    if (oo->report && ah_report_prepare_dir(oo->report, err, sizeof err))
        return fail("--report", err), 2;
    return -1;
}

/* The result on stdout (JSON or the table) and where the report went: 0, or 1 when the JSON
 * could not be written. */
static int print_optimum(const opt_opts *oo, const ah_dp_result *res, const ah_sim_summary *rep,
                         const char *name, double wall, int guarded)
{
    int rc = 0;
    if (oo->json)
        rc = ah_cli_json_stdout("airhybrid optimize",
                                result_json(res, rep, name, wall, oo->dp.threads, guarded));
    else
        print_result(res, rep, name, wall, oo->dp.threads, guarded);
    if (oo->report)
        fprintf(oo->json ? stderr : stdout, "%sReport written to %s/report.html\n",
                oo->json ? "" : "\n", oo->report);
    return rc;
}

/* The scenario loaded (with --dt) and optimised: -1 to go on with *S, *sc and *res to free,
 * or the exit status (nothing left to free). */
static int optimise(const opt_opts *oo, const char *path, ah_script **S, ah_scenario *sc,
                    ah_dp_result *res, double *wall)
{
    char err[4096];
    if (ah_script_new(S, &oo->so, err, sizeof err)) return fail(NULL, err);
    if (ah_script_load_scenario(*S, path, sc, err, sizeof err)) {
        ah_script_free(*S);
        return fail(path, err);
    }
    if (oo->dt > 0) sc->config.dt = oo->dt;
    double t0 = now();
    ah_status st = ah_dp_optimize(&sc->config, &oo->dp, res, err, sizeof err);
    *wall = now() - t0;
    if (st) {
        ah_scenario_free(*S, sc);
        ah_script_free(*S);
        return fail(path, err);
    }
    return -1;
}

int ah_cmd_optimize(int argc, char **argv)
{
    opt_opts oo;
    memset(&oo, 0, sizeof oo);
    ah_script_opts_defaults(&oo.so);
    ah_dp_options_defaults(&oo.dp);
    ah_args args; /* holds the --cycles directories the runs read: lives to the end */
    ah_args *a = &args;
    ah_args_init(a, AH_CMD_OPTIMIZE, "airhybrid optimize", argc, argv);
    const char *path = NULL;
    int bad = parse_options(&oo, a, &path);
    if (bad >= 0) return bad;
    if ((bad = check_outputs(&oo, path)) >= 0) return bad;
    char err[4096];
    ah_script *S;
    ah_scenario sc;
    ah_dp_result res;
    double wall;
    if ((bad = optimise(&oo, path, &S, &sc, &res, &wall)) >= 0) return bad;
    int rc = 0;
    ah_status st;
    ah_schedule sch;
    ah_sim_summary rep, cmp;
    ah_report_rows kept, kept_cmp;
    memset(&kept, 0, sizeof kept);
    memset(&kept_cmp, 0, sizeof kept_cmp);
    char cmp_name[128] = "";
    ah_sim_config cmp_cfg;
    memset(&cmp_cfg, 0, sizeof cmp_cfg);
    ah_out csv_out;
    ah_ts_writer w;
    int csv_open = 0;
    ah_schedule_player ru = {&sch, &sc.config.tank, 0, 0};
    if (ah_schedule_from_result(&res, &sch, err, sizeof err)) {
        rc = fail(path, err);
        goto done_res;
    }
    if (oo.csv) {
        if (ah_out_open(&csv_out, oo.csv, err, sizeof err) ||
            ah_timeseries_begin(&w, csv_out.f, err, sizeof err)) {
            rc = fail("--csv", err);
            goto done;
        }
        csv_open = 1;
    }
    kept.next = oo.csv ? ah_timeseries_row : NULL;
    kept.next_ud = oo.csv ? &w : NULL;
    st = ah_sim_run(&sc.config, ah_schedule_strategy, &ru, oo.report || oo.csv ? ah_report_rows_add : NULL,
                    &kept, &rep, err, sizeof err);
    if (st) {
        rc = fail("the replay", err);
        goto done;
    }
    /* the replay's own fuel when it ends charge-sustaining (the DP's default end); an optimum
     * with a free end is not rerun from other pressures: each would be another optimum */
    ah_j1711_correct(&rep, sc.config.tank_pressure, sc.config.tank.min_pressure,
                     sc.config.tank.max_pressure, NULL, NULL);
    if (oo.compare && run_compare(oo.compare, &oo, &kept_cmp, &cmp, cmp_name, sizeof cmp_name,
                                  &cmp_cfg, err, sizeof err)) {
        rc = fail(oo.compare, err);
        goto done;
    }
    if (oo.schedule && write_schedule(oo.schedule, &res, err, sizeof err)) {
        rc = fail("--schedule", err);
        goto done;
    }
    if (csv_open) {
        csv_open = 0;
        if (ah_out_commit(&csv_out, err, sizeof err)) {
            rc = fail("--csv", err);
            goto done;
        }
    }
    char name[160];
    snprintf(name, sizeof name, "%s_optimum", sc.name);
    if (oo.report) {
        ah_report_run runs[2];
        runs[0] = report_run_of(name, &rep, &kept, &sc.config);
        size_t nr = 1;
        if (oo.compare) runs[nr++] = report_run_of(cmp_name, &cmp, &kept_cmp, &cmp_cfg);
        if (ah_report_write_atomic(oo.report, runs, nr, NULL, err, sizeof err)) {
            rc = fail("--report", err);
            goto done;
        }
    }
    if (print_optimum(&oo, &res, &rep, sc.name, wall, ru.guarded)) rc = 1;
done:
    if (csv_open) ah_out_abort(&csv_out);
    ah_schedule_free(&sch);
done_res:
    ah_report_rows_free(&kept);
    ah_report_rows_free(&kept_cmp);
    ah_dp_result_free(&res);
    ah_scenario_free(S, &sc);
    ah_script_free(S);
    if (ah_cli_flush_stdout("airhybrid optimize") && !rc) rc = 1;
    return rc;
}
