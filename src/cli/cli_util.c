/* cli_util.c — the helpers the commands share: numbers, usage errors, JSON on stdout, and
 * the engine options' defaults and help (their rows are in cli_options.c) (see cli.h). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>

#include "cli.h"
#include "report.h"
#include "text.h"
#include "units.h"

int ah_parse_number(const char *s, double *out)
{
    return ah_parse_decimal(s, strlen(s), out) == AH_NUM_OK ? 0 : -1;
}

int ah_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return 2;
}

void ah_engine_opts_defaults(ah_engine_opts *eo)
{
    ah_engine_defaults(&eo->engine);
    eo->tank_pressure = 2e6;
    eo->tank_temperature = 300.0;
}

void ah_engine_opts_help(FILE *f)
{
    ah_engine e;
    ah_engine_defaults(&e);
    fprintf(f,
            "Engine (defaults: the paper's Table I) and tank state (Table II):\n"
            "  --displacement M3          V_M - V_m (m^3, default %g)\n"
            "  --compression-ratio R      V_M / V_m (default %g)\n"
            "  --gas-constant R           r (J/(kg K), default %g)\n"
            "  --gamma G                  c_p / c_v (default %g)\n"
            "  --wot-intake-pressure PA   intake pressure at wide-open throttle p_i (Pa, default "
            "%g)\n"
            "  --intake-temperature K     T_i (K, default %g)\n"
            "  --exhaust-pressure PA      p_e (Pa, default %g)\n"
            "  --backflow-temperature K   exhaust gas drawn back when over-expanded (K, default "
            "%g)\n"
            "  --lhv J_KG                 Q_LHV (J/kg, default %g)\n"
            "  --combustion-efficiency F  eta_c of eq 33 (default %g)\n"
            "  --eps-v F                  heat fraction at constant volume (default %g)\n"
            "  --afr R                    stoichiometric air-fuel ratio (default %g)\n"
            "  --afr-rich R               richest air-fuel ratio, quality control (default %g)\n"
            "  --load-control MODEL       throttle (stoichiometric SI) or quality (default "
            "throttle)\n"
            "  --throttle-min-pressure PA intake pressure with the throttle closed (Pa, default "
            "%g)\n"
            "  --peak-pressure-limit PA   greatest cylinder pressure (Pa, default %g)\n"
            "  --friction-a/-b/-c X       Bidan eq 51, bar with N in 1000 rpm (default %g, %g, "
            "%g)\n"
            "  --tank-pressure PA         p_t (Pa, default 2e6)\n"
            "  --tank-temperature K       T_t (K, default 300)\n",
            e.displacement, e.compression_ratio, e.gas.r, e.gas.gamma, e.intake_pressure,
            e.intake_temperature, e.exhaust_pressure, e.backflow_temperature, e.lhv,
            e.combustion_efficiency, e.eps_v, e.afr_stoich, e.afr_rich, e.throttle_min_pressure,
            e.peak_pressure_limit, e.fmep_a, e.fmep_b, e.fmep_c);
}

int ah_cli_json_stdout(const char *cmd, json_t *j)
{
    char err[4096];
    int failed = 0;
    ah_out so;
    if (ah_out_open(&so, "-", err, sizeof err) || ah_json_dump(&so, j, err, sizeof err) ||
        ah_out_commit(&so, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        failed = 1;
    }
    json_decref(j);
    return failed;
}

static void walk_lua(const char *dir, void (*push)(void *ud, char *path), void *ud, int depth)
{
    if (depth > 32) return;
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.' || e->d_name[0] == '_') continue;
        size_t n = strlen(dir) + strlen(e->d_name) + 2;
        char *p = malloc(n);
        if (!p) continue;
        snprintf(p, n, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(p, &st) != 0) {
            free(p);
            continue;
        }
        if (S_ISDIR(st.st_mode)) {
            walk_lua(p, push, ud, depth + 1);
            free(p);
        } else if (S_ISREG(st.st_mode) && ah_ends_with(e->d_name, ".lua")) {
            push(ud, p);
        } else {
            free(p);
        }
    }
    closedir(d);
}

void ah_cli_walk_lua(const char *dir, void (*push)(void *ud, char *path), void *ud)
{
    walk_lua(dir, push, ud, 0);
}
