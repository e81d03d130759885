/* fuzz_scenario.c — libFuzzer target (b): the scenario loader.  The input is a Lua text, loaded
 * as a scenario in a fresh sandboxed state with a small memory ceiling and small time budgets;
 * a scenario that loads and is short is also run.  Whatever the text, the result is a status
 * with a message, never a crash, a leak or a hang.  The library functions that can run
 * unbounded inside C, where no budget can stop them (pattern matching, the parser behind
 * `load`, `table.sort`), are removed from the state first, and `string.rep` of an empty string
 * is capped: the watchdog would end the process on purpose (test_sandbox.c, test_hard_stop),
 * which would end the fuzzing too, and they are Lua's, not ours.  Build with -DAH_FUZZ=ON. */
#define _XOPEN_SOURCE 700
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "script.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char dir[64] = "/tmp/ah_fuzz_scenario_XXXXXX";
static char path[128], prelude[128];

static const char prelude_text[] =
    "string.find, string.match, string.gmatch, string.gsub = nil, nil, nil, nil\n"
    "load, table.sort = nil, nil\n"
    /* an empty string repeated 2^60 times is a loop of 2^60 empty copies in C */
    "do\n"
    "    local rep = string.rep\n"
    "    string.rep = function(s, n, sep)\n"
    "        if type(n) == 'number' and n > 1048576 and tostring(s) == ''\n"
    "            and (sep == nil or tostring(sep) == '') then n = 1 end\n"
    "        return rep(s, n, sep)\n"
    "    end\n"
    "end\n";

/* The bad corpus's helpers, so that its cases load as they do in tests/bad/cases. */
static void copy_helper(const char *name)
{
    char from[4096], to[256];
    snprintf(from, sizeof from, "%s/tests/bad/cases/%s", AH_SOURCE_DIR, name);
    snprintf(to, sizeof to, "%s/%s", dir, name);
    FILE *in = fopen(from, "rb"), *out = in ? fopen(to, "wb") : NULL;
    char buf[4096];
    size_t n;
    while (in && out && (n = fread(buf, 1, sizeof buf, in)) > 0) fwrite(buf, 1, n, out);
    if (in) fclose(in);
    if (out) fclose(out);
}

static void cleanup(void)
{
    static const char *const names[] = {"fuzz.lua", "_base.lua", "junk.csv", "noheader.csv",
                                        "_prelude.lua"};
    char p[256];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, names[i]);
        unlink(p);
    }
    rmdir(dir);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    if (!mkdtemp(dir)) abort();
    atexit(cleanup);
    snprintf(path, sizeof path, "%s/fuzz.lua", dir);
    snprintf(prelude, sizeof prelude, "%s/_prelude.lua", dir);
    FILE *pf = fopen(prelude, "wb");
    if (!pf || fwrite(prelude_text, 1, sizeof prelude_text - 1, pf) != sizeof prelude_text - 1)
        abort();
    fclose(pf);
    copy_helper("_base.lua");
    copy_helper("junk.csv");
    copy_helper("noheader.csv");
    /* the hard stop ends the process with _exit, before libFuzzer can save the input: say
     * where the last one stays (.ci/run keeps it) */
    fprintf(stderr, "fuzz_scenario: each input is written to %s before it runs\n", path);
    return 0;
}


int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 1 << 16) return 0;
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    if (size && fwrite(data, 1, size, f) != size) abort();
    fclose(f);

    ah_script_opts o;
    ah_script_opts_defaults(&o);
    /* every shipped scenario loads and runs in 4 MiB; a small ceiling also keeps the C work of
     * a runaway input (Lua's stack and call list growing for a deep recursion) short */
    o.memory_limit = (size_t)8 << 20;
    o.time_budget = 0.5;
    o.call_budget = 0.05;
    ah_script *S;
    char err[4096];
    if (ah_script_new(&S, &o, err, sizeof err)) abort();
    if (ah_script_run_file(S, prelude, 0, NULL, err, sizeof err)) abort();
    ah_scenario sc;
    err[0] = '\0';
    ah_status rc = ah_script_load_scenario(S, path, &sc, err, sizeof err);
    if (rc == AH_OK) {
        const ah_trace *tr = &sc.trace;
        double steps = (tr->t[tr->n - 1] - tr->t[0]) / sc.config.dt;
        if (steps <= 400) {
            ah_sim_summary sum;
            err[0] = '\0';
            rc = ah_script_simulate(S, &sc, NULL, NULL, &sum, err, sizeof err);
            if (rc != AH_OK && err[0] == '\0') abort(); /* a failure says why */
        }
        ah_scenario_free(S, &sc);
    } else if (err[0] == '\0') {
        abort();
    }
    ah_script_free(S);
    return 0;
}
