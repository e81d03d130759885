/* cli_lua.c — `airhybrid lua FILE [ARGS]`: a Lua script with the airhybrid module loaded. */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "script.h"

static void help(void)
{
    printf("usage: airhybrid lua [--trust] [--cycles DIR] [--memory-limit MIB] [--time-budget S]\n"
           "                    FILE [ARGS...]\n\n"
           "Runs FILE with `require \"airhybrid\"` available (arg[1..] = ARGS).  The script is\n"
           "sandboxed unless --trust: no io, os (but the clocks), debug or C modules; require\n"
           "and dofile only below FILE's directory, the shipped lua/ library and --cycles DIR.\n\n"
           "  --trust             lift the sandbox (your own studies)\n"
           "  --cycles DIR        a data directory readable by the script (CSV cycles)\n"
           "  --memory-limit MIB  Lua memory ceiling (MiB, default 256)\n"
           "  --time-budget S     CPU seconds the script (and each strategy call) may take\n"
           "                      (default 60 s for the script, 1 s per call; 0: no budget)\n");
}

int ah_cmd_lua(int argc, char **argv)
{
    ah_script_opts so;
    ah_script_opts_defaults(&so);
    so.time_budget = 60.0; /* a script is a program (a study may run many simulations) */
    ah_opts o;
    ah_opts_init(&o, argc, argv, "airhybrid lua");
    int nd = 0, r;
    while ((r = ah_opt_next(&o)) == 1) {
        if (strcmp(o.name, "help") == 0) {
            help();
            return 0;
        } else if (strcmp(o.name, "trust") == 0) {
            so.trusted = 1;
        } else if (strcmp(o.name, "cycles") == 0) {
            const char *v = ah_opt_value(&o);
            if (!v) return 2;
            if (nd < 3) so.data_dirs[nd++] = v;
        } else if (strcmp(o.name, "time-budget") == 0) {
            double sec;
            if (ah_opt_number(&o, "s", &sec)) return 2;
            if (!(sec >= 0)) return ah_usage_error(o.cmd, "--time-budget must be >= 0 (0: none)");
            so.time_budget = so.call_budget = sec > 0 ? sec : AH_SCRIPT_NO_BUDGET;
        } else if (strcmp(o.name, "memory-limit") == 0) {
            double mib;
            if (ah_opt_number(&o, "MiB", &mib)) return 2;
            if (!(mib > 0)) return ah_usage_error(o.cmd, "--memory-limit must be positive");
            so.memory_limit = (size_t)(mib * 1048576.0);
        } else {
            return ah_usage_error(o.cmd, "unknown option --%s (airhybrid lua --help)", o.name);
        }
    }
    if (o.i >= argc) return ah_usage_error(o.cmd, "no script given (airhybrid lua FILE)");
    const char *file = argv[o.i];
    ah_script *S;
    char err[4096];
    if (ah_script_new(&S, &so, err, sizeof err)) {
        fprintf(stderr, "airhybrid lua: %s\n", err);
        return 2;
    }
    ah_status rc = ah_script_run_file(S, file, argc - o.i - 1, argv + o.i + 1, err, sizeof err);
    ah_script_free(S);
    fflush(stdout);
    if (rc) {
        fprintf(stderr, "airhybrid lua: %s\n", err);
        return 1;
    }
    return 0;
}
