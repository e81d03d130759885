/* bench_dp.c — the optimiser's benchmark (not a test: timings, never pass/fail).
 *
 * The paper's hybrid car over the NEDC at 1 s stages (dt = 1 s), 101 tank-pressure levels:
 *   - every mode and gear the optimiser considers by default (supercharging is dominated on
 *     this cycle and left out: the pressure state), on 1 and 2 threads;
 *   - all eight modes forced, so the full (pressure, temperature) state, 13 temperature levels;
 *   - the conventional car (no state: gears and cut-off).
 * Reports the median of several repetitions of wall time and process CPU time, whole and per
 * stage.  Usage: bench_dp [--quick]   (cmake --build build --target bench_dp)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dp.h"
#include "script.h"

#ifndef AH_BENCH_SOURCE_DIR
#define AH_BENCH_SOURCE_DIR "."
#endif

static double clk(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void bench(const char *label, const ah_sim_config *cfg, const ah_dp_options *o, int reps)
{
    double wall[16], cpu[16];
    ah_dp_result r;
    char err[1024];
    for (int i = 0; i < reps; i++) {
        double w0 = clk(CLOCK_MONOTONIC), c0 = clk(CLOCK_PROCESS_CPUTIME_ID);
        if (ah_dp_optimize(cfg, o, &r, err, sizeof err)) {
            fprintf(stderr, "bench_dp: %s: %s\n", label, err);
            exit(1);
        }
        wall[i] = clk(CLOCK_MONOTONIC) - w0;
        cpu[i] = clk(CLOCK_PROCESS_CPUTIME_ID) - c0;
        if (i + 1 < reps) ah_dp_result_free(&r);
    }
    qsort(wall, (size_t)reps, sizeof(double), cmp);
    qsort(cpu, (size_t)reps, sizeof(double), cmp);
    double w = wall[reps / 2], c = cpu[reps / 2];
    printf("%-44s %-21s %4d %3d  %7.3f s %7.3f s  %7.3f ms  %.6g MJ\n", label,
           ah_dp_state_name(r.state), r.n_controls, o->threads, w, c, 1e3 * w / r.n_stages,
           r.predicted_fuel_energy * 1e-6);
    ah_dp_result_free(&r);
}

int main(int argc, char **argv)
{
    int quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    int reps = quick ? 1 : 5;
    char err[4096];
    ah_script_opts so;
    ah_script_opts_defaults(&so);
    ah_script *S;
    if (ah_script_new(&S, &so, err, sizeof err)) {
        fprintf(stderr, "bench_dp: %s\n", err);
        return 1;
    }
    const char *names[2] = {"paper_hybrid.lua", "paper_conventional.lua"};
    ah_scenario sc[2];
    for (int i = 0; i < 2; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/scenarios/%s", AH_BENCH_SOURCE_DIR, names[i]);
        if (ah_script_load_scenario(S, path, &sc[i], err, sizeof err)) {
            fprintf(stderr, "bench_dp: %s: %s\n", path, err);
            return 1;
        }
        sc[i].config.dt = 1.0;
    }
    printf("The optimiser over the NEDC (1180 stages of 1 s, 101 pressure levels), median of "
           "%d\n\n",
           reps);
    printf("%-44s %-21s %4s %3s  %9s %9s  %10s  %s\n", "problem", "state", "ctl", "-j", "wall",
           "cpu", "wall/stage", "optimum");
    ah_dp_options o;
    ah_dp_options_defaults(&o);
    bench("hybrid, default modes", &sc[0].config, &o, reps);
    o.threads = 2;
    bench("hybrid, default modes", &sc[0].config, &o, reps);
    o.threads = 1;
    o.modes = (1u << AH_MODE_COUNT) - 1u;
    bench("hybrid, all 8 modes (full state)", &sc[0].config, &o, quick ? 1 : 3);
    o.threads = 2;
    bench("hybrid, all 8 modes (full state)", &sc[0].config, &o, quick ? 1 : 3);
    ah_dp_options_defaults(&o);
    bench("conventional (gears and cut-off)", &sc[1].config, &o, reps);
    for (int i = 0; i < 2; i++) ah_scenario_free(S, &sc[i]);
    ah_script_free(S);
    return 0;
}
