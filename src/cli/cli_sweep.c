/* cli_sweep.c — `airhybrid sweep STUDY.lua`: a design study over any scenario field, strategy
 * parameter or cycle (docs/studies.md), on -j workers, one shard of it, or a Slurm job array;
 * `airhybrid sweep --merge OUT SHARD...` joins shards.  The study itself is src/study. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cli_options.h"
#include "script_override.h"
#include "study.h"

static void help(void)
{
    printf("usage: airhybrid sweep STUDY.lua [options]\n"
           "       airhybrid sweep --merge OUT.csv SHARD.csv ...\n\n"
           "Runs every point of a design study (a Lua file: base scenarios, factors, design,\n"
           "outputs; docs/studies.md) and writes one CSV row per point: id, scenario, the factor\n"
           "values, run, the outputs and status (\"ok\" or the point's error message; a failing\n"
           "point never stops the others).  The rows are in point order and the same bytes for\n"
           "any -j, sharding or resume.  Exit status 0 when every point ran, 1 when some failed,\n"
           "2 when the sweep could not run.\n\n");
    ah_args_help(stdout, AH_CMD_SWEEP);
}

int ah_cmd_sweep(int argc, char **argv)
{
    ah_sweep_opts so;
    ah_sweep_opts_defaults(&so);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    so.jobs = ncpu > 0 ? (int)(ncpu > 256 ? 256 : ncpu) : 1;
    ah_slurm_opts sl = {NULL, 8, 0, NULL, NULL};
    /* the options an array task must get too (sandbox, data, budgets, overrides) */
    static char *pass[2 * AH_OVERRIDE_MAX + 16];
    int npass = 0, merge = 0, out_given = 0;
    const char *merge_out = NULL;
    static const char *pos[4096];
    size_t npos = 0;
    static ah_args a; /* holds the --cycles directories and --set texts the workers read */
    ah_args_init(&a, AH_CMD_SWEEP, "airhybrid sweep", argc, argv);
    int r;
    while ((r = ah_args_next(&a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) return 2;
        if (r == AH_ARGS_WORD) {
            if (npos >= sizeof pos / sizeof pos[0])
                return ah_usage_error(a.cmd_name, "too many files");
            pos[npos++] = a.value;
            continue;
        }
        ah_option_id id = a.opt->id;
        const char *value = a.value;
        int s = ah_args_script(&a, &so.so);
        if (s == AH_ARGS_ERROR) return 2;
        if (s) {
            if (npass + 2 > (int)(sizeof pass / sizeof pass[0]))
                return ah_usage_error(a.cmd_name, "too many options");
            pass[npass++] = (char *)(id == AH_O_TRUST      ? "--trust"
                                     : id == AH_O_CYCLES   ? "--cycles"
                                     : id == AH_O_SET      ? "--set"
                                     : id == AH_O_MEMORY_LIMIT ? "--memory-limit"
                                                               : "--time-budget");
            if (id == AH_O_CYCLES) pass[npass++] = a.dirs[a.n_dirs - 1];
            else if (id != AH_O_TRUST) pass[npass++] = (char *)value;
            continue;
        }
        switch (id) {
        case AH_O_HELP: help(); return 0;
        case AH_O_JOBS: so.jobs = (int)a.number; break;
        case AH_O_OUT: so.out = value, out_given = 1; break;
        case AH_O_JSON_FILE: so.json = value; break;
        case AH_O_REPORT: so.report = value; break;
        case AH_O_RESUME: so.resume = 1; break;
        case AH_O_QUIET: so.quiet = 1; break;
        case AH_O_SHARD: {
            char err[256];
            if (ah_shard_parse(value, &so.shard, err, sizeof err))
                return ah_usage_error(a.cmd_name, "%s", err);
            break;
        }
        case AH_O_MERGE: merge_out = value, merge = 1; break;
        case AH_O_SLURM: sl.dir = value; break;
        case AH_O_SHARDS: sl.shards = (unsigned)a.number; break;
        case AH_O_SUBMIT: sl.submit = 1; break;
        case AH_O_PARTITION: sl.partition = value; break;
        case AH_O_TIME_LIMIT: sl.time_limit = value; break;
        default: return ah_usage_error(a.cmd_name, "--%s is not handled", a.opt->name);
        }
    }
    if (merge) {
        if (sl.dir || so.resume || so.report || so.json || out_given)
            return ah_usage_error(a.cmd_name,
                                  "--merge OUT.csv SHARD.csv ... takes no other options");
        return ah_sweep_merge(merge_out, pos, npos, a.cmd_name);
    }
    if (npos == 0) return ah_usage_error(a.cmd_name, "no study file given (airhybrid sweep --help)");
    if (npos > 1) return ah_usage_error(a.cmd_name, "one study file at a time (%zu given)", npos);
    int had_dirs = a.n_dirs;
    ah_args_cycles_env(&a, &so.so);
    if (!had_dirs && a.n_dirs) {
        pass[npass++] = (char *)"--cycles";
        pass[npass++] = a.dirs[0];
    }
    so.study_path = pos[0];
    so.sets = a.sets;
    so.n_sets = a.n_sets;
    /* the scenarios' overrides are the sweep's to apply per point, after the study's set */
    so.so.overrides = NULL;
    so.so.n_overrides = 0;
    if (sl.submit && !sl.dir) return ah_usage_error(a.cmd_name, "--submit goes with --slurm DIR");
    if (sl.dir) {
        if (so.resume || so.report || so.json || so.shard.n > 1)
            return ah_usage_error(a.cmd_name, "--slurm DIR takes the study's options (-j, --out, "
                                              "--set, --cycles, --trust, budgets); run --report "
                                              "on the merged file afterwards");
        return ah_sweep_slurm(&so, &sl, npass, pass, a.cmd_name);
    }
    return ah_sweep_run(&so, a.cmd_name);
}
