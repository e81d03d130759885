/* bench.c — the benchmark suite (not a test: timings, never pass/fail).
 *
 * Times in-process with CLOCK_MONOTONIC, several repetitions after a warm-up, and reports the
 * median and the spread (min-max) of each figure:
 *   - one cycle evaluation of each mode and one load solve of each mode (ns);
 *   - the paper's hybrid scenario over the NEDC at dt = 1, 0.1, 0.01 s with its Lua strategy,
 *     a trivial Lua strategy and a strategy written in C (ns per step, simulated s per wall s);
 *   - the whole process `airhybrid run scenarios/paper_hybrid.lua --json` (repeated runs);
 *   - peak memory of a run over the NEDC repeated 1x and 100x (time series streamed);
 *   - `airhybrid test -j 1` against `-j 2` on the catalogue, when the command exists;
 *   - SUMO's emissionsDrivingCycle on the same NEDC, when installed.
 * Usage: bench [--quick] [--only NAME]   (cmake --build build --target bench)
 */
#define _DEFAULT_SOURCE
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "load.h"
#include "script.h"
#include "units.h"

#ifndef AH_BENCH_SOURCE_DIR
#define AH_BENCH_SOURCE_DIR "."
#endif
#ifndef AH_BENCH_BINARY
#define AH_BENCH_BINARY "airhybrid"
#endif

static int quick;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

typedef struct {
    double med, lo, hi;
} stat3;

static stat3 stats(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp);
    stat3 s = {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v[0], v[n - 1]};
    return s;
}

static volatile double sink;

/* The figures issue 18 sets targets for, filled by the parts as they run and printed at the
 * end with each target and whether it is met (NAN: the part did not run). */
static struct {
    double lua_ns, trivial_ns, c_ns;    /* ns per step, paper_hybrid over the NEDC, dt 0.1 s */
    double super_solve_ns;              /* one supercharge load solve */
    double cycle_max_ns;                /* the slowest mode's full cycle evaluation */
    const char *cycle_max_mode;
    double process_ms;                  /* run scenarios/paper_hybrid.lua --json */
    double mem_ratio;                   /* peak RSS, 100x longer cycle / 1x */
    double sumo_ratio;                  /* SUMO / airhybrid wall time per simulated second */
} R = {NAN, NAN, NAN, NAN, NAN, NULL, NAN, NAN, NAN};

/* ---- cycles and load solves -------------------------------------------------------------- */

static void bench_cycles(void)
{
    ah_engine e;
    ah_engine_defaults(&e);
    ah_load_model lm;
    ah_load_model_init(&lm, &e);
    ah_reservoir tk = {1.5e6, 350.0};
    static const ah_mode modes[] = {AH_MODE_MOTOR, AH_MODE_PUMP, AH_MODE_CONVENTIONAL,
                                    AH_MODE_SUPERCHARGE, AH_MODE_UNDERCHARGE, AH_MODE_CUTOFF};
    printf("\n## one cycle evaluation and one load solve per mode (ns; median [min-max] of 9)\n\n");
    printf("| mode | cycle evaluation | load solve (mid-envelope torque) |\n| --- | ---: | ---: |\n");
    for (size_t k = 0; k < sizeof modes / sizeof modes[0]; k++) {
        ah_mode m = modes[k];
        ah_controls c;
        ah_controls_default(&c);
        if (m == AH_MODE_SUPERCHARGE) c.charging_open = 300e-6;
        if (m == AH_MODE_UNDERCHARGE) c.charging_close = 240e-6;
        ah_cycle cy;
        int n = quick ? 2000 : 20000;
        double t1[9], t2[9];
        for (int r = 0; r < 9; r++) {
            double t0 = now();
            for (int i = 0; i < n; i++) {
                ah_cycle_eval(&e, m, tk, &c, &cy, NULL, 0);
                sink += cy.work;
            }
            t1[r] = (now() - t0) / n * 1e9;
        }
        ah_envelope env;
        ah_load_envelope(&lm, m, 2000 * AH_RPM, tk, &env, NULL, 0);
        double tq = 0.5 * (env.torque_min + env.torque_max);
        ah_operating_point op;
        for (int r = 0; r < 9; r++) {
            double t0 = now();
            for (int i = 0; i < n; i++) {
                /* vary the torque a little so nothing is cached */
                double q = tq + 1e-3 * (i & 7) * (env.torque_max - env.torque_min) * 0.01;
                ah_load_solve(&lm, m, 2000 * AH_RPM, tk, q, &op, NULL, 0);
                sink += op.fuel;
            }
            t2[r] = (now() - t0) / n * 1e9;
        }
        stat3 a = stats(t1, 9), b = stats(t2, 9);
        if (!(a.med <= R.cycle_max_ns)) R.cycle_max_ns = a.med, R.cycle_max_mode = ah_mode_name(m);
        if (m == AH_MODE_SUPERCHARGE) R.super_solve_ns = b.med;
        printf("| %s | %.0f [%.0f-%.0f] | %.0f [%.0f-%.0f] |\n", ah_mode_name(m), a.med, a.lo,
               a.hi, b.med, b.lo, b.hi);
    }
}

/* ---- whole scenarios in process ---------------------------------------------------------- */

/* The paper's hybrid rules in C, for the benchmark only: what a strategy costs without Lua. */
typedef struct {
    int launching, charging;
} c_rules;

static ah_status c_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *err, size_t n)
{
    (void)err, (void)n;
    c_rules *st = ud;
    if (in->speed < 0.01 && in->target_speed < 0.01) {
        st->launching = 1;
        d->mode = AH_MODE_OFF;
        d->gear = 1;
        return 0;
    }
    int g = in->gear;
    if (in->engine_speed > 2500 * AH_RPM && g < 5) g++;
    else if (in->engine_speed < 1000 * AH_RPM && g > 1) g--;
    d->gear = g;
    d->has_fallback = 1;
    d->fallback = AH_MODE_CONVENTIONAL;
    if (in->force < 0) {
        st->launching = 0;
        d->mode = AH_MODE_PUMP;
        return 0;
    }
    if (st->launching && in->tank_pressure > 0.21e6) {
        d->mode = AH_MODE_MOTOR;
        return 0;
    }
    st->launching = 0;
    if (st->charging && in->soc_pressure >= 0.8) st->charging = 0;
    if (!st->charging && in->soc_pressure < 0.78) st->charging = 1;
    d->mode = st->charging ? AH_MODE_UNDERCHARGE
              : in->speed > 40 / 3.6 ? AH_MODE_CONVENTIONAL
                                     : AH_MODE_MOTOR;
    return 0;
}

typedef enum { S_LUA, S_TRIVIAL, S_C } strat_kind;

static int run_scenario(const char *file, strat_kind kind, double dt, double *ns_step,
                        double *rate)
{
    char path[4096], err[4096];
    snprintf(path, sizeof path, "%s/%s", AH_BENCH_SOURCE_DIR, file);
    int reps = quick ? 3 : (dt < 0.05 ? 5 : 11);
    double t[16];
    int steps = 0;
    double simtime = 0;
    for (int r = 0; r < reps + 1; r++) { /* the first is the warm-up */
        ah_script *S;
        ah_script_opts so;
        ah_script_opts_defaults(&so);
        so.trusted = 1; /* our own files, composed across directories */
        if (ah_script_new(&S, &so, err, sizeof err)) {
            fprintf(stderr, "bench: %s\n", err);
            return -1;
        }
        ah_scenario sc;
        if (ah_script_load_scenario(S, path, &sc, err, sizeof err)) {
            fprintf(stderr, "bench: %s\n", err);
            ah_script_free(S);
            return -1;
        }
        sc.config.dt = dt;
        ah_sim_summary sum;
        double t0 = now();
        ah_status rc;
        if (kind == S_C) {
            c_rules st = {0, 0};
            rc = ah_sim_run(&sc.config, c_strategy, &st, NULL, NULL, &sum, err, sizeof err);
        } else {
            rc = ah_script_simulate(S, &sc, NULL, NULL, &sum, err, sizeof err);
        }
        double el = now() - t0;
        ah_scenario_free(S, &sc);
        ah_script_free(S);
        if (rc) {
            fprintf(stderr, "bench: %s\n", err);
            return -1;
        }
        if (r > 0) t[r - 1] = el;
        steps = sum.steps;
        simtime = sum.duration;
    }
    stat3 s = stats(t, reps);
    *ns_step = s.med / steps * 1e9;
    *rate = simtime / s.med;
    printf("| %s | %g | %d | %.0f [%.0f-%.0f] | %.0f | %.2f |\n",
           kind == S_LUA ? "paper_hybrid, Lua rules" : kind == S_TRIVIAL ? "trivial Lua" : "C rules",
           dt, steps, *ns_step, s.lo / steps * 1e9, s.hi / steps * 1e9, *rate, s.med * 1e3);
    return 0;
}

static void bench_scenarios(void)
{
    printf("\n## the paper's hybrid scenario over the NEDC, in process (median [min-max])\n\n");
    printf("| strategy | dt s | steps | ns per step | simulated s per wall s | ms per run |\n");
    printf("| --- | ---: | ---: | ---: | ---: | ---: |\n");
    double dts[] = {1.0, 0.1, 0.01};
    double ns, rate;
    for (int k = 0; k < 3; k++) {
        int target = dts[k] == 0.1; /* the rows are at dt = 0.1 s */
        if (run_scenario("scenarios/paper_hybrid.lua", S_LUA, dts[k], &ns, &rate) == 0 && target)
            R.lua_ns = ns;
        if (run_scenario("tests/bench/trivial_strategy.lua", S_TRIVIAL, dts[k], &ns, &rate) == 0 &&
            target)
            R.trivial_ns = ns;
        if (run_scenario("scenarios/paper_hybrid.lua", S_C, dts[k], &ns, &rate) == 0 && target)
            R.c_ns = ns;
    }
}

/* ---- whole processes --------------------------------------------------------------------- */

/* Runs argv with stdout to /dev/null; returns wall seconds, sets *maxrss_kb. */
static double spawn(char *const argv[], long *maxrss_kb, int *status)
{
    fflush(stdout); /* the child must not inherit (and flush again) what is buffered */
    double t0 = now();
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        FILE *dn = freopen("/dev/null", "w", stdout);
        (void)dn;
        execv(argv[0], argv);
        _exit(127);
    }
    int st;
    struct rusage ru;
    if (wait4(pid, &st, 0, &ru) < 0) return -1;
    if (maxrss_kb) *maxrss_kb = ru.ru_maxrss;
    if (status) *status = st;
    return now() - t0;
}

static void bench_process(void)
{
    char scen[4096];
    snprintf(scen, sizeof scen, "%s/scenarios/paper_hybrid.lua", AH_BENCH_SOURCE_DIR);
    char *argv[] = {(char *)AH_BENCH_BINARY, (char *)"run", scen, (char *)"--json", NULL};
    int n = quick ? 5 : 21;
    double t[32];
    spawn(argv, NULL, NULL);
    for (int i = 0; i < n; i++) t[i] = spawn(argv, NULL, NULL);
    stat3 s = stats(t, n);
    printf("\n## the whole process: airhybrid run scenarios/paper_hybrid.lua --json (%d runs)\n\n",
           n);
    printf("median %.1f ms [%.1f-%.1f]\n", s.med * 1e3, s.lo * 1e3, s.hi * 1e3);
    R.process_ms = s.med * 1e3;
    char *argv2[] = {(char *)AH_BENCH_BINARY, (char *)"--version", NULL};
    for (int i = 0; i < n; i++) t[i] = spawn(argv2, NULL, NULL);
    s = stats(t, n);
    printf("process start alone (airhybrid --version): median %.2f ms\n", s.med * 1e3);
}

static void bench_memory(void)
{
    char scen1[4096], scen100[4096];
    snprintf(scen1, sizeof scen1, "%s/scenarios/paper_hybrid.lua", AH_BENCH_SOURCE_DIR);
    snprintf(scen100, sizeof scen100, "%s/tests/bench/nedc_x100.lua", AH_BENCH_SOURCE_DIR);
    /* --trust: the x100 file composes the paper's scenario from another directory */
    char *a1[] = {(char *)AH_BENCH_BINARY, (char *)"run", scen1, (char *)"--json",
                  (char *)"--no-correct", (char *)"--trust", (char *)"--csv", (char *)"-",
                  NULL};
    char *a100[] = {(char *)AH_BENCH_BINARY, (char *)"run", scen100, (char *)"--json",
                    (char *)"--no-correct", (char *)"--trust", (char *)"--csv",
                    (char *)"-", NULL};
    /* the time series goes to stdout ("-"), which spawn points at /dev/null: the program is
     * never asked to write a device path itself */
    /* 100 times the steps over the same cycle: what the run itself keeps per step */
    char *afine[] = {(char *)AH_BENCH_BINARY, (char *)"run", scen1, (char *)"--json",
                     (char *)"--no-correct", (char *)"--trust", (char *)"--dt", (char *)"0.001",
                     (char *)"--csv", (char *)"-", NULL};
    long m1, m100, mfine;
    int st1, st100, stfine;
    double t1 = spawn(a1, &m1, &st1), t100 = spawn(a100, &m100, &st100);
    double tfine = spawn(afine, &mfine, &stfine);
    printf("\n## peak memory (maxrss), time series streamed to /dev/null\n\n");
    printf("| run | wall s | peak RSS KiB | exit |\n| --- | ---: | ---: | ---: |\n");
    printf("| NEDC x1 | %.3f | %ld | %d |\n", t1, m1, WEXITSTATUS(st1));
    printf("| NEDC x100 (a 100x longer cycle: 118 000 samples) | %.3f | %ld | %d |\n", t100,
           m100, WEXITSTATUS(st100));
    printf("| NEDC x1 at dt = 0.001 s (100x the steps) | %.3f | %ld | %d |\n", tfine, mfine,
           WEXITSTATUS(stfine));
    printf("ratio x100 cycle / x1: %.3f; ratio 100x steps / x1: %.3f\n", (double)m100 / (double)m1,
           (double)mfine / (double)m1);
    if (WIFEXITED(st1) && WEXITSTATUS(st1) == 0 && WIFEXITED(st100) && WEXITSTATUS(st100) == 0)
        R.mem_ratio = (double)m100 / (double)m1;
}

static void bench_test_runner(void)
{
    char dir[4096], cyc[4096];
    snprintf(dir, sizeof dir, "%s/scenarios", AH_BENCH_SOURCE_DIR);
    /* the whole catalogue, with the reference cycles when they are there (52 scenarios) */
    const char *env = getenv("AH_CYCLES_DIR");
    snprintf(cyc, sizeof cyc, "%s", env ? env : AH_BENCH_SOURCE_DIR "/../shared/cycles");
    char *a1[] = {(char *)AH_BENCH_BINARY, (char *)"test", (char *)"-j", (char *)"1",
                  (char *)"--cycles", cyc, dir, NULL};
    char *a2[] = {(char *)AH_BENCH_BINARY, (char *)"test", (char *)"-j", (char *)"2",
                  (char *)"--cycles", cyc, dir, NULL};
    int st;
    double t = spawn(a1, NULL, &st);
    if (WIFEXITED(st) && WEXITSTATUS(st) == 2) {
        printf("\n## airhybrid test: not available\n");
        return;
    }
    int n = quick ? 1 : 3;
    double t1[8], t2[8];
    for (int i = 0; i < n; i++) t1[i] = spawn(a1, NULL, NULL), t2[i] = spawn(a2, NULL, NULL);
    (void)t;
    stat3 s1 = stats(t1, n), s2 = stats(t2, n);
    printf("\n## airhybrid test scenarios/ (median of %d)\n\n-j 1: %.2f s, -j 2: %.2f s, "
           "speed-up %.2f\n",
           n, s1.med, s2.med, s1.med / s2.med);
}

static void bench_sumo(void)
{
    const char *sumo = "/usr/bin/emissionsDrivingCycle";
    printf("\n## SUMO emissionsDrivingCycle on the NEDC (1 Hz, t;v in m/s)\n\n");
    if (access(sumo, X_OK) != 0) {
        printf("not installed (tests/bench/install_sumo.sh installs Debian's sumo)\n");
        return;
    }
    /* the NEDC from the shipped Lua library, written as SUMO's t;v file */
    char nedc[] = "/tmp/ah_bench_nedc_XXXXXX";
    int fd = mkstemp(nedc);
    if (fd < 0) return;
    close(fd);
    char script[4096], out[] = "/tmp/ah_bench_sumo_out.csv";
    snprintf(script, sizeof script, "%s/tests/bench/nedc_sumo.lua", AH_BENCH_SOURCE_DIR);
    char *wr[] = {(char *)AH_BENCH_BINARY, (char *)"lua", (char *)"--trust", script, nedc, NULL};
    spawn(wr, NULL, NULL);
    /* -a: the acceleration from the speed trace, as our driver does */
    char *args[] = {(char *)sumo, (char *)"-t", nedc, (char *)"-o", out, (char *)"-a", NULL};
    int n = quick ? 3 : 11;
    double t[16];
    spawn(args, NULL, NULL);
    for (int i = 0; i < n; i++) t[i] = spawn(args, NULL, NULL);
    stat3 s = stats(t, n);
    char scen[4096];
    snprintf(scen, sizeof scen, "%s/scenarios/paper_hybrid.lua", AH_BENCH_SOURCE_DIR);
    char *ours[] = {(char *)AH_BENCH_BINARY, (char *)"run", scen, (char *)"--json",
                    (char *)"--no-correct", NULL};
    double u[16];
    spawn(ours, NULL, NULL);
    for (int i = 0; i < n; i++) u[i] = spawn(ours, NULL, NULL);
    stat3 s2 = stats(u, n);
    printf("SUMO whole process: median %.1f ms for 1180 simulated s at 1 s (%.2f us per "
           "simulated s)\n",
           s.med * 1e3, s.med / 1180 * 1e6);
    printf("airhybrid whole process: median %.1f ms for 1180 simulated s at 0.1 s with the Lua "
           "strategy (%.2f us per simulated s)\n",
           s2.med * 1e3, s2.med / 1180 * 1e6);
    printf("ratio of wall time per simulated second, SUMO / airhybrid: %.2f\n", s.med / s2.med);
    R.sumo_ratio = s.med / s2.med;
    unlink(nedc);
    unlink(out);
}

/* One row of the targets' table: the figure, the target, met or missed. */
static void target_row(const char *what, double now, const char *unit, double target, int at_most,
                       const char *note)
{
    int dec = strcmp(unit, "ns") == 0 ? 0 : strcmp(unit, "ms") == 0 ? 1 : 2;
    char fig[64], tgt[64];
    if (isnan(now)) snprintf(fig, sizeof fig, "not measured");
    else snprintf(fig, sizeof fig, "%.*f %s", dec, now, unit);
    snprintf(tgt, sizeof tgt, "%s %.*f %s", at_most ? "<=" : ">=", dec, target, unit);
    const char *verdict = isnan(now)                     ? "-"
                          : (at_most ? now <= target : now >= target) ? "met"
                                                                      : "missed";
    printf("| %s | %s | %s | %s%s%s |\n", what, fig, tgt, verdict, note ? " " : "",
           note ? note : "");
}

static void print_targets(void)
{
    printf("\n## issue 18: each figure against its target (medians of this run)\n\n");
    printf("| measure | now | target | verdict |\n| --- | ---: | ---: | --- |\n");
    target_row("paper's hybrid, Lua strategy, dt 0.1 s, per step", R.lua_ns, "ns", 300, 1, NULL);
    target_row("trivial Lua strategy, dt 0.1 s, per step", R.trivial_ns, "ns", 150, 1, NULL);
    target_row("C rules (benchmark only), dt 0.1 s, per step", R.c_ns, "ns", 120, 1, NULL);
    target_row("supercharge load solve", R.super_solve_ns, "ns", 1000, 1, NULL);
    char note[64] = "";
    if (R.cycle_max_mode) snprintf(note, sizeof note, "(slowest: %s)", R.cycle_max_mode);
    target_row("one full cycle evaluation with state points, every mode", R.cycle_max_ns, "ns",
               150, 1, R.cycle_max_mode ? note : NULL);
    target_row("whole process `run scenarios/paper_hybrid.lua --json`", R.process_ms, "ms", 6, 1,
               NULL);
    target_row("peak memory, a 100x longer cycle against 1x", R.mem_ratio, "x", 1.2, 1, NULL);
    target_row("SUMO / airhybrid, wall time per simulated second", R.sumo_ratio, "x", 5, 0,
               isnan(R.sumo_ratio) ? "(SUMO: tests/bench/install_sumo.sh)" : NULL);
}

int main(int argc, char **argv)
{
    const char *only = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--quick") == 0) quick = 1;
        else if (strcmp(argv[i], "--only") == 0 && i + 1 < argc) only = argv[++i];
    }
    printf("# airhybrid benchmark (%s)\n", quick ? "quick" : "full");
#define RUN(name, fn)                                                                       \
    if (!only || strcmp(only, name) == 0) fn()
    RUN("cycles", bench_cycles);
    RUN("scenarios", bench_scenarios);
    RUN("process", bench_process);
    RUN("memory", bench_memory);
    RUN("test", bench_test_runner);
    RUN("sumo", bench_sumo);
    print_targets();
    return 0;
}
