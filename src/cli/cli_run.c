/* cli_run.c — `airhybrid run [SCENARIO...]`: runs scenarios and prints their energy balance
 * (Tables IV and V); with no scenario, the paper's comparison of the conventional and the
 * hybrid car over the NEDC, also written as a report with its figures (report_figures.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "report.h"
#include "report_figures.h"
#include "report_run.h"
#include "script.h"
#include "script_override.h"

typedef struct {
    ah_script_opts so;
    double dt;        /* s, overrides the scenario's when > 0 */
    const char *csv;  /* time series of a single scenario */
    int json;
    int no_correct;
    const char *report; /* --report DIR */
    int no_report;
    const char *sets[AH_OVERRIDE_MAX]; /* --set PATH=VALUE */
    size_t nsets;
} run_opts;

static void help(void)
{
    printf("usage: airhybrid run [options] [SCENARIO.lua ...]\n\n"
           "Runs each scenario and prints its energy balance laid out like the paper's Tables\n"
           "IV and V.  With no scenario: the paper's comparison, scenarios/paper_conventional.lua\n"
           "against scenarios/paper_hybrid.lua over the NEDC, side by side with the fuel saving.\n"
           "A hybrid run that is not charge-sustaining (SAE J1711: tank energy change beyond 1 %%\n"
           "of the fuel energy) is repeated at two other initial tank pressures and its fuel is\n"
           "corrected by regression to zero net tank energy change.\n\n"
           "  --json              the summary as JSON on stdout (SI units)\n"
           "  --csv FILE          the time series of one scenario, one row per step (\"-\": stdout)\n"
           "  --report DIR        write a report of one scenario, or the comparison of two, into\n"
           "                      DIR (created if missing): summary.json, the time series, the\n"
           "                      paper's Figures 7-11 and the operating points as SVG and PNG,\n"
           "                      and report.html (default job: DIR is ./" AH_REPORT_DEFAULT_DIR ")\n"
           "  --no-report         the default job without its report\n"
           "  --dt S              override the scenarios' time step (s)\n"
           "  --set PATH=VALUE    set a scenario field or strategy parameter before validation\n"
           "                      (repeatable): tank.volume=0.08, strategy.fill_target=0.6\n"
           "  --no-correct        skip the charge-balance correction runs\n"
           "  --trust             lift the Lua sandbox (your own scenarios)\n"
           "  --cycles DIR        a data directory scenarios may read (NAME.csv cycles)\n"
           "  --memory-limit MIB  Lua memory ceiling (MiB, default 256)\n"
           "  --time-budget S     CPU seconds each scenario load and each strategy call may take\n"
           "                      (default 10 s per load, 1 s per call; 0: no budget)\n");
}

typedef struct {
    char name[128];
    int charging_valve;
    ah_tank_params tank;
    double tank_pressure;
    double tank_temperature;
    ah_engine engine;
} run_info;

#ifndef AH_VERSION
#define AH_VERSION "0.1.0"
#endif
#ifndef AH_GIT_REVISION
#define AH_GIT_REVISION ""
#endif

/* The command as typed, for the report's provenance: "airhybrid run ...", each argument that
 * holds anything but letters, digits and -_./=:,+ in single quotes. */
static const char *ah_join_command_line(char *out, size_t sz, int argc, char **argv)
{
    size_t n = (size_t)snprintf(out, sz, "airhybrid");
    for (int i = 0; i < argc && n + 4 < sz; i++) {
        const char *a = argv[i];
        int plain = *a != '\0';
        for (const char *p = a; *p && plain; p++)
            plain = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') ||
                    (*p >= '0' && *p <= '9') || strchr("-_./=:,+", *p);
        out[n++] = ' ';
        if (!plain) out[n++] = '\'';
        for (const char *p = a; *p && n + 6 < sz; p++) {
            if (*p == '\'') { /* 'it'\''s' */
                memcpy(out + n, "'\\''", 4);
                n += 4;
            } else {
                out[n++] = *p;
            }
        }
        if (!plain && n + 2 < sz) out[n++] = '\'';
        out[n] = '\0';
    }
    return out;
}

/* Now in UTC as ISO 8601 ("2026-12-17T02:50:00Z"). */
static const char *ah_utc_now(char *out, size_t sz)
{
    time_t t = time(NULL);
    struct tm tm;
    if (!gmtime_r(&t, &tm) || !strftime(out, sz, "%Y-%m-%dT%H:%M:%SZ", &tm)) return NULL;
    return out;
}

/* keep: the rows are kept for the report (and passed on to the CSV); NULL: streamed only. */
static ah_status run_one(const char *path, const run_opts *ro, double tank_p, FILE *csv,
                         ah_report_rows *keep, ah_sim_summary *sum, run_info *info, char *err,
                         size_t errsz)
{
    ah_script *S;
    ah_status rc = ah_script_new(&S, &ro->so, err, errsz);
    if (rc) return rc;
    ah_scenario sc;
    rc = ah_script_load_scenario(S, path, &sc, err, errsz);
    if (!rc) {
        if (ro->dt > 0) sc.config.dt = ro->dt;
        if (tank_p > 0) sc.config.tank_pressure = tank_p;
        if (info) {
            snprintf(info->name, sizeof info->name, "%s", sc.name);
            info->charging_valve = sc.config.charging_valve;
            info->tank = sc.config.tank;
            info->tank_pressure = sc.config.tank_pressure;
            info->tank_temperature = sc.config.tank_temperature;
            info->engine = sc.config.engine;
        }
        ah_ts_writer w;
        if (csv) rc = ah_timeseries_begin(&w, csv, err, errsz);
        ah_row_fn row = csv ? ah_timeseries_row : NULL;
        void *rud = csv ? &w : NULL;
        if (keep) {
            keep->next = row;
            keep->next_ud = rud;
            row = ah_report_rows_add;
            rud = keep;
        }
        if (!rc) rc = ah_script_simulate(S, &sc, row, rud, sum, err, errsz);
        if (rc && keep && keep->nomem)
            snprintf(err, errsz, "out of memory keeping the time series for the report");
        ah_scenario_free(S, &sc);
    }
    ah_script_free(S);
    return rc;
}

/* SAE J1711-style correction: fuel energy regressed on the tank's net energy change over
 * runs from three initial pressures, read at zero change. */
static void correct(const char *path, const run_opts *ro, const run_info *info,
                    ah_sim_summary *sum)
{
    if (!info->charging_valve || sum->charge_sustaining || ro->no_correct) {
        if (!info->charging_valve || sum->charge_sustaining)
            sum->corrected_fuel_energy = sum->fuel_energy;
        return;
    }
    double p0 = info->tank_pressure, d = 0.1e6;
    double ps[2] = {p0 + d, p0 - d};
    double N[3] = {sum->tank_energy_change}, F[3] = {sum->fuel_energy};
    int n = 1;
    for (int k = 0; k < 2; k++) {
        double p = ps[k];
        if (p >= info->tank.max_pressure) p = 0.5 * (p0 + info->tank.max_pressure);
        if (p <= info->tank.min_pressure) p = 0.5 * (p0 + info->tank.min_pressure);
        ah_sim_summary s2;
        char err[1024];
        if (run_one(path, ro, p, NULL, NULL, &s2, NULL, err, sizeof err) == AH_OK) {
            N[n] = s2.tank_energy_change;
            F[n] = s2.fuel_energy;
            n++;
        }
    }
    double mn = 0, mf = 0;
    for (int i = 0; i < n; i++) mn += N[i] / n, mf += F[i] / n;
    double sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) sxx += (N[i] - mn) * (N[i] - mn), sxy += (N[i] - mn) * (F[i] - mf);
    if (n >= 2 && sxx > 1e-6 * (fabs(mn) + 1.0) * (fabs(mn) + 1.0))
        sum->corrected_fuel_energy = mf - sxy / sxx * mn;
}

static int find_default(const char *name, char *out, size_t n)
{
    const char *ld = ah_script_lua_dir();
    if (!ld) return -1;
    snprintf(out, n, "%s/../scenarios/%s", ld, name);
    FILE *f = fopen(out, "r");
    if (!f) return -1;
    fclose(f);
    return 0;
}

int ah_cmd_run(int argc, char **argv)
{
    run_opts ro;
    memset(&ro, 0, sizeof ro);
    ah_script_opts_defaults(&ro.so);
    ah_opts o;
    ah_opts_init(&o, argc, argv, "airhybrid run");
    int nd = 0, r;
    const char *paths[64];
    int np = 0;
    for (;;) {
        r = ah_opt_next(&o);
        if (r < 0) break;
        if (r == 0) {
            if (o.i < argc) {
                if (np >= 64) return ah_usage_error(o.cmd, "at most 64 scenarios at a time");
                paths[np++] = argv[o.i++];
            }
            continue;
        }
        if (strcmp(o.name, "help") == 0) {
            help();
            return 0;
        } else if (strcmp(o.name, "json") == 0) {
            ro.json = 1;
        } else if (strcmp(o.name, "csv") == 0) {
            if (!(ro.csv = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "dt") == 0) {
            if (ah_opt_number(&o, "s", &ro.dt)) return 2;
            if (!(ro.dt > 0)) return ah_usage_error(o.cmd, "--dt must be positive");
        } else if (strcmp(o.name, "report") == 0) {
            if (!(ro.report = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "no-report") == 0) {
            ro.no_report = 1;
        } else if (strcmp(o.name, "set") == 0) {
            if (ah_opt_override(&o, ro.sets, &ro.nsets, AH_OVERRIDE_MAX)) return 2;
            ro.so.overrides = ro.sets;
            ro.so.n_overrides = ro.nsets;
        } else if (strcmp(o.name, "no-correct") == 0) {
            ro.no_correct = 1;
        } else if (strcmp(o.name, "trust") == 0) {
            ro.so.trusted = 1;
        } else if (strcmp(o.name, "cycles") == 0) {
            const char *v = ah_opt_value(&o);
            if (!v) return 2;
            if (nd < 3) ro.so.data_dirs[nd++] = v;
        } else if (strcmp(o.name, "time-budget") == 0) {
            double sec;
            if (ah_opt_number(&o, "s", &sec)) return 2;
            if (!(sec >= 0)) return ah_usage_error(o.cmd, "--time-budget must be >= 0 (0: none)");
            ro.so.time_budget = ro.so.call_budget = sec > 0 ? sec : AH_SCRIPT_NO_BUDGET;
        } else if (strcmp(o.name, "memory-limit") == 0) {
            double mib;
            if (ah_opt_number(&o, "MiB", &mib)) return 2;
            if (!(mib > 0)) return ah_usage_error(o.cmd, "--memory-limit must be positive");
            ro.so.memory_limit = (size_t)(mib * 1048576.0);
        } else {
            return ah_usage_error(o.cmd, "unknown option --%s (airhybrid run --help)", o.name);
        }
    }
    static char dflt[2][4096];
    int compare = 0;
    if (np == 0) {
        if (find_default("paper_conventional.lua", dflt[0], sizeof dflt[0]) ||
            find_default("paper_hybrid.lua", dflt[1], sizeof dflt[1]))
            return ah_usage_error(o.cmd, "the paper's scenarios were not found next to the Lua "
                                         "library (scenarios/paper_*.lua)");
        paths[0] = dflt[0];
        paths[1] = dflt[1];
        np = 2;
        compare = 1;
    }
    if (ro.csv && np != 1)
        return ah_usage_error(o.cmd, "--csv writes the time series of one scenario; %d given", np);
    if (ro.report && ro.no_report)
        return ah_usage_error(o.cmd, "--report and --no-report exclude each other");
    if (ro.report && np > 2)
        return ah_usage_error(o.cmd,
                              "--report shows one scenario or compares two; %d given", np);

    char err[4096];
    /* an interrupted run leaves no FILE.tmpXXXXXX and no half-built report behind */
    ah_out_cleanup_on_signals();
    /* The report's directory is made and checked before any simulation runs.  The default
     * job writes one unless told not to (or unless this build cannot draw). */
    const char *report = ro.report;
    if (!report && compare && !ro.no_report && ah_report_available())
        report = AH_REPORT_DEFAULT_DIR;
    ah_report_dest dest;
    memset(&dest, 0, sizeof dest);
    if (report && ah_report_begin(&dest, report, err, sizeof err)) {
        fprintf(stderr, "airhybrid run: %s%s\n", err,
                ro.report ? "" : " (--report DIR writes it elsewhere, --no-report skips it)");
        return 2;
    }
    ah_out csv_out;
    if (ro.csv && ah_out_open(&csv_out, ro.csv, err, sizeof err)) {
        fprintf(stderr, "airhybrid run: %s\n", err);
        ah_report_abort(&dest);
        return 2;
    }
    ah_sim_summary *sums = calloc((size_t)np, sizeof *sums);
    run_info *infos = calloc((size_t)np, sizeof *infos);
    ah_report_rows *kept = report ? calloc((size_t)np, sizeof *kept) : NULL;
    if (!sums || !infos || (report && !kept)) {
        fprintf(stderr, "airhybrid run: out of memory\n");
        if (ro.csv) ah_out_abort(&csv_out);
        ah_report_abort(&dest);
        return 1;
    }
    int failed = 0;
    for (int i = 0; i < np; i++) {
        ah_status rc = run_one(paths[i], &ro, 0.0, ro.csv ? csv_out.f : NULL,
                               kept ? &kept[i] : NULL, &sums[i], &infos[i], err, sizeof err);
        if (rc) {
            fprintf(stderr, "airhybrid run: %s: %s\n", paths[i], err);
            failed = 1;
            continue;
        }
        correct(paths[i], &ro, &infos[i], &sums[i]);
    }
    if (ro.csv) {
        if (failed) ah_out_abort(&csv_out);
        else if (ah_out_commit(&csv_out, err, sizeof err)) {
            fprintf(stderr, "airhybrid run: %s\n", err);
            failed = 1;
        }
    }
    if (!failed) {
        if (ro.json) {
            json_t *j;
            if (np == 1) {
                j = ah_summary_json(&sums[0], infos[0].name);
            } else {
                j = json_object();
                json_t *arr = json_array();
                for (int i = 0; i < np; i++)
                    json_array_append_new(arr, ah_summary_json(&sums[i], infos[i].name));
                json_object_set_new(j, "scenarios", arr);
                if (compare) {
                    double a = sums[0].fuel_energy, b = sums[1].fuel_energy;
                    json_object_set_new(j, "fuel_saving", json_real((a - b) / a));
                    double ca = ah_summary_corrected_fuel(&sums[0]);
                    double cb = ah_summary_corrected_fuel(&sums[1]);
                    json_object_set_new(j, "fuel_saving_corrected",
                                        isfinite(ca) && isfinite(cb) ? json_real((ca - cb) / ca)
                                                                     : json_null());
                }
            }
            ah_out so;
            if (ah_out_open(&so, "-", err, sizeof err) || ah_json_dump(&so, j, err, sizeof err) ||
                ah_out_commit(&so, err, sizeof err)) {
                fprintf(stderr, "airhybrid run: %s\n", err);
                failed = 1;
            }
            json_decref(j);
        } else if (compare) {
            printf("The paper's comparison over the NEDC (Tables IV and V)\n\n");
            ah_summary_print_compare(stdout, &sums[0], infos[0].name, &sums[1], infos[1].name);
            printf("The paper reports 26.4 MJ and 22.4 MJ (Tables IV and V), a saving of more "
                   "than 15 %%;\ndocs/validation.md sets our figures beside them and explains "
                   "the differences.\n");
        } else {
            for (int i = 0; i < np; i++) {
                if (i) printf("\n");
                ah_summary_print(stdout, &sums[i], infos[i].name);
            }
        }
    }
    if (!failed && report) {
        ah_report_run runs[2];
        for (int i = 0; i < np; i++)
            runs[i] = (ah_report_run){.name = infos[i].name,
                                      .scenario_file = paths[i],
                                      .sum = &sums[i],
                                      .rows = kept[i].rows,
                                      .n_rows = kept[i].n,
                                      .engine = infos[i].engine,
                                      .charging_valve = infos[i].charging_valve,
                                      .tank_min_pressure = infos[i].tank.min_pressure,
                                      .tank_max_pressure = infos[i].tank.max_pressure,
                                      .tank_temperature = infos[i].tank_temperature,
                                      .paper_table = compare ? 4 + i : 0};
        char cmdline[4096], date[32];
        ah_report_provenance prov = {.version = AH_VERSION,
                                     .git_revision = AH_GIT_REVISION[0] ? AH_GIT_REVISION : NULL,
                                     .command_line = ah_join_command_line(cmdline, sizeof cmdline,
                                                                          argc, argv),
                                     .date = ah_utc_now(date, sizeof date)};
        ah_report_track(&dest, runs, (size_t)np);
        if (ah_report_write(dest.tmp, runs, (size_t)np, &prov, err, sizeof err) ||
            ah_report_commit(&dest, err, sizeof err)) {
            fprintf(stderr, "airhybrid run: the report: %s\n", err);
            failed = 1;
        } else {
            /* last line of the output; on stderr when stdout carries JSON or CSV */
            int quiet = ro.json || (ro.csv && strcmp(ro.csv, "-") == 0);
            fprintf(quiet ? stderr : stdout, "%sReport written to %s/report.html\n",
                    quiet ? "" : "\n", report);
        }
    }
    ah_report_abort(&dest); /* an unfinished report (a failed run) goes; a committed one stays */
    for (int i = 0; kept && i < np; i++) ah_report_rows_free(&kept[i]);
    free(kept);
    free(sums);
    free(infos);
    fflush(stdout);
    return failed ? 1 : 0;
}
