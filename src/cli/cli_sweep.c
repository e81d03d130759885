/* cli_sweep.c — `airhybrid sweep STUDY.lua`: a design study over any scenario field, strategy
 * parameter or cycle (docs/studies.md), on -j workers, one shard of it, or a Slurm job array;
 * `airhybrid sweep --merge OUT SHARD...` joins shards.  The study itself is src/study. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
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
           "2 when the sweep could not run.\n\n"
           "  -j N, --jobs N      worker processes (default: the number of CPUs)\n"
           "  --out FILE          the CSV (default results.csv; -: stdout, at the end); it\n"
           "                      must not exist, unless\n"
           "  --resume            continue FILE: the points it holds are kept, the rest run\n"
           "  --json FILE         also the rows as JSON\n"
           "  --report DIR        figures: main effects, heat map, Pareto front (index.html)\n"
           "  --shard K/N         only the points with (id - 1) mod N = K - 1\n"
           "  --merge OUT SHARDS  join shard files into OUT, exactly the single-run file\n"
           "  --slurm DIR         write DIR/sweep.sbatch (a job array, one task per shard) and\n"
           "                      DIR/merge.sbatch (the merge after it)\n"
           "  --shards N          array tasks for --slurm (default 8, at most the points)\n"
           "  --submit            with --slurm: submit both with sbatch, print the job ids\n"
           "  --partition P, --time T   #SBATCH --partition and --time of the array tasks\n"
           "  --quiet             no progress line and no final line on stderr\n"
           "  --set PATH=VALUE    an override of every point, applied before the factors\n"
           "                      (repeatable; docs/scripting.md)\n"
           "  --trust             lift the Lua sandbox (your own study and scenarios)\n"
           "  --cycles DIR        a data directory scenarios may read (NAME.csv cycles);\n"
           "                      default $AH_CYCLES_DIR when set\n"
           "  --memory-limit MIB  Lua memory ceiling per worker (MiB, default 256)\n"
           "  --time-budget S     CPU seconds each load and strategy call may take (0: none)\n");
}

int ah_cmd_sweep(int argc, char **argv)
{
    ah_sweep_opts so;
    ah_sweep_opts_defaults(&so);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    so.jobs = ncpu > 0 ? (int)(ncpu > 64 ? 64 : ncpu) : 1;
    ah_slurm_opts sl = {NULL, 8, 0, NULL, NULL};
    static const char *sets[AH_OVERRIDE_MAX];
    size_t nsets = 0;
    /* the options an array task must get too (sandbox, data, budgets, overrides) */
    static char *pass[2 * AH_OVERRIDE_MAX + 16];
    int npass = 0, nd = 0, merge = 0, out_given = 0;
    const char *merge_out = NULL;
    const char *pos[4096];
    size_t npos = 0;
    ah_opts o;
    ah_opts_init(&o, argc, argv, "airhybrid sweep");
    for (;;) {
        if (o.i < argc && strncmp(argv[o.i], "-j", 2) == 0) {
            const char *v = argv[o.i][2] ? argv[o.i] + 2 : o.i + 1 < argc ? argv[o.i + 1] : NULL;
            o.i += argv[o.i][2] ? 1 : 2;
            double j;
            if (!v || ah_parse_number(v, &j) || j < 1 || j > 256 || j != floor(j))
                return ah_usage_error(o.cmd, "-j needs a whole number of workers from 1 to 256");
            so.jobs = (int)j;
            continue;
        }
        int r = ah_opt_next(&o);
        if (r < 0) break;
        if (r == 0) {
            if (o.i < argc) {
                if (npos >= sizeof pos / sizeof pos[0])
                    return ah_usage_error(o.cmd, "too many files");
                pos[npos++] = argv[o.i++];
            }
            continue;
        }
        const char *v;
        if (strcmp(o.name, "help") == 0) {
            help();
            return 0;
        } else if (strcmp(o.name, "jobs") == 0) {
            double j;
            if (ah_opt_number(&o, "workers", &j)) return 2;
            if (j < 1 || j > 256 || j != floor(j))
                return ah_usage_error(o.cmd, "--jobs needs a whole number from 1 to 256");
            so.jobs = (int)j;
        } else if (strcmp(o.name, "out") == 0) {
            if (!(so.out = ah_opt_value(&o))) return 2;
            out_given = 1;
        } else if (strcmp(o.name, "json") == 0) {
            if (!(so.json = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "report") == 0) {
            if (!(so.report = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "resume") == 0) {
            so.resume = 1;
        } else if (strcmp(o.name, "quiet") == 0) {
            so.quiet = 1;
        } else if (strcmp(o.name, "shard") == 0) {
            char err[256];
            if (!(v = ah_opt_value(&o))) return 2;
            if (ah_shard_parse(v, &so.shard, err, sizeof err))
                return ah_usage_error(o.cmd, "%s", err);
        } else if (strcmp(o.name, "merge") == 0) {
            if (!(merge_out = ah_opt_value(&o))) return 2;
            merge = 1;
        } else if (strcmp(o.name, "slurm") == 0) {
            if (!(sl.dir = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "shards") == 0) {
            double n;
            if (ah_opt_number(&o, "shards", &n)) return 2;
            if (n < 1 || n > 100000 || n != floor(n))
                return ah_usage_error(o.cmd, "--shards needs a whole number from 1 to 100000");
            sl.shards = (unsigned)n;
        } else if (strcmp(o.name, "submit") == 0) {
            sl.submit = 1;
        } else if (strcmp(o.name, "partition") == 0) {
            if (!(sl.partition = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "time") == 0) {
            if (!(sl.time_limit = ah_opt_value(&o))) return 2;
        } else if (strcmp(o.name, "set") == 0) {
            if (ah_opt_override(&o, sets, &nsets, AH_OVERRIDE_MAX)) return 2;
            pass[npass++] = (char *)"--set";
            pass[npass++] = (char *)sets[nsets - 1];
        } else if (strcmp(o.name, "trust") == 0) {
            so.so.trusted = 1;
            pass[npass++] = (char *)"--trust";
        } else if (strcmp(o.name, "cycles") == 0) {
            if (!(v = ah_opt_value(&o))) return 2;
            if (nd >= 3) return ah_usage_error(o.cmd, "at most 3 --cycles directories");
            so.so.data_dirs[nd++] = v;
            pass[npass++] = (char *)"--cycles";
            pass[npass++] = (char *)v;
        } else if (strcmp(o.name, "time-budget") == 0) {
            double sec;
            v = o.inline_value ? o.inline_value : o.i < argc ? argv[o.i] : ""; /* to pass on */
            if (ah_opt_number(&o, "s", &sec)) return 2;
            if (!(sec >= 0)) return ah_usage_error(o.cmd, "--time-budget must be >= 0 (0: none)");
            so.so.time_budget = so.so.call_budget = sec > 0 ? sec : AH_SCRIPT_NO_BUDGET;
            pass[npass++] = (char *)"--time-budget";
            pass[npass++] = (char *)v;
        } else if (strcmp(o.name, "memory-limit") == 0) {
            double mib;
            v = o.inline_value ? o.inline_value : o.i < argc ? argv[o.i] : ""; /* to pass on */
            if (ah_opt_number(&o, "MiB", &mib)) return 2;
            if (!(mib > 0)) return ah_usage_error(o.cmd, "--memory-limit must be positive");
            so.so.memory_limit = (size_t)(mib * 1048576.0);
            pass[npass++] = (char *)"--memory-limit";
            pass[npass++] = (char *)v;
        } else {
            return ah_usage_error(o.cmd, "unknown option --%s (airhybrid sweep --help)", o.name);
        }
    }
    if (merge) {
        if (sl.dir || so.resume || so.report || so.json || out_given)
            return ah_usage_error(o.cmd, "--merge OUT.csv SHARD.csv ... takes no other options");
        return ah_sweep_merge(merge_out, pos, npos, o.cmd);
    }
    if (npos == 0) return ah_usage_error(o.cmd, "no study file given (airhybrid sweep --help)");
    if (npos > 1) return ah_usage_error(o.cmd, "one study file at a time (%zu given)", npos);
    if (nd == 0) {
        const char *env = getenv("AH_CYCLES_DIR");
        if (env && env[0]) {
            so.so.data_dirs[nd++] = env;
            pass[npass++] = (char *)"--cycles";
            pass[npass++] = (char *)env;
        }
    }
    so.study_path = pos[0];
    so.sets = sets;
    so.n_sets = nsets;
    if (sl.submit && !sl.dir) return ah_usage_error(o.cmd, "--submit goes with --slurm DIR");
    if (sl.dir) {
        if (so.resume || so.report || so.json || so.shard.n > 1)
            return ah_usage_error(o.cmd, "--slurm DIR takes the study's options (-j, --out, "
                                         "--set, --cycles, --trust, budgets); run --report "
                                         "on the merged file afterwards");
        return ah_sweep_slurm(&so, &sl, npass, pass, o.cmd);
    }
    return ah_sweep_run(&so, o.cmd);
}
