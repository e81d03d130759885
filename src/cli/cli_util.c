/* cli_util.c — option parsing and the shared engine options (see cli.h). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "report.h"
#include "text.h"
#include "units.h"

void ah_opts_init(ah_opts *o, int argc, char **argv, const char *cmd)
{
    o->argc = argc;
    o->argv = argv;
    o->i = 1;
    o->cmd = cmd;
    o->name = NULL;
    o->inline_value = NULL;
}

int ah_opt_next(ah_opts *o)
{
    static char buf[128];
    if (o->i >= o->argc) return -1;
    const char *w = o->argv[o->i];
    if (strcmp(w, "--") == 0) {
        o->i++;
        return 0;
    }
    if (strncmp(w, "--", 2) != 0 || w[2] == '\0') return 0;
    o->i++;
    const char *eq = strchr(w + 2, '=');
    if (eq) {
        size_t n = (size_t)(eq - (w + 2));
        if (n >= sizeof buf) n = sizeof buf - 1;
        memcpy(buf, w + 2, n);
        buf[n] = '\0';
        o->name = buf;
        o->inline_value = eq + 1;
    } else {
        o->name = w + 2;
        o->inline_value = NULL;
    }
    return 1;
}

const char *ah_opt_value(ah_opts *o)
{
    if (o->inline_value) return o->inline_value;
    if (o->i >= o->argc) {
        ah_usage_error(o->cmd, "--%s needs a value", o->name);
        return NULL;
    }
    return o->argv[o->i++];
}

int ah_parse_number(const char *s, double *out)
{
    return ah_parse_decimal(s, strlen(s), out) == AH_NUM_OK ? 0 : -1;
}

int ah_opt_number(ah_opts *o, const char *unit, double *out)
{
    const char *v = ah_opt_value(o);
    if (!v) return -1;
    if (ah_parse_number(v, out)) {
        ah_usage_error(o->cmd, "--%s '%s' is not a number (%s expected)", o->name, v, unit);
        return -1;
    }
    return 0;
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

int ah_engine_opts_parse(ah_engine_opts *eo, ah_opts *o)
{
    ah_engine *e = &eo->engine;
    static const struct {
        const char *name, *unit;
        size_t off;
    } nums[] = {
        {"displacement", "m^3", offsetof(ah_engine, displacement)},
        {"compression-ratio", "a ratio", offsetof(ah_engine, compression_ratio)},
        {"wot-intake-pressure", "Pa", offsetof(ah_engine, intake_pressure)},
        {"intake-temperature", "K", offsetof(ah_engine, intake_temperature)},
        {"exhaust-pressure", "Pa", offsetof(ah_engine, exhaust_pressure)},
        {"backflow-temperature", "K", offsetof(ah_engine, backflow_temperature)},
        {"lhv", "J/kg", offsetof(ah_engine, lhv)},
        {"combustion-efficiency", "a fraction", offsetof(ah_engine, combustion_efficiency)},
        {"eps-v", "a fraction", offsetof(ah_engine, eps_v)},
        {"afr", "a ratio", offsetof(ah_engine, afr_stoich)},
        {"afr-rich", "a ratio", offsetof(ah_engine, afr_rich)},
        {"throttle-min-pressure", "Pa", offsetof(ah_engine, throttle_min_pressure)},
        {"peak-pressure-limit", "Pa", offsetof(ah_engine, peak_pressure_limit)},
        {"friction-a", "bar", offsetof(ah_engine, fmep_a)},
        {"friction-b", "bar per 1000 rpm", offsetof(ah_engine, fmep_b)},
        {"friction-c", "bar per (1000 rpm)^2", offsetof(ah_engine, fmep_c)},
    };
    for (size_t k = 0; k < sizeof nums / sizeof nums[0]; k++)
        if (strcmp(o->name, nums[k].name) == 0) {
            double v;
            if (ah_opt_number(o, nums[k].unit, &v)) return 2;
            *(double *)((char *)e + nums[k].off) = v;
            return 1;
        }
    if (strcmp(o->name, "gas-constant") == 0) {
        if (ah_opt_number(o, "J/(kg K)", &e->gas.r)) return 2;
        return 1;
    }
    if (strcmp(o->name, "gamma") == 0) {
        if (ah_opt_number(o, "a ratio > 1", &e->gas.gamma)) return 2;
        return 1;
    }
    if (strcmp(o->name, "load-control") == 0) {
        const char *v = ah_opt_value(o);
        if (!v) return 2;
        if (strcmp(v, "throttle") == 0) e->control = AH_CONTROL_THROTTLE;
        else if (strcmp(v, "quality") == 0) e->control = AH_CONTROL_QUALITY;
        else {
            ah_usage_error(o->cmd, "--load-control '%s' is not allowed: throttle or quality", v);
            return 2;
        }
        return 1;
    }
    if (strcmp(o->name, "tank-pressure") == 0)
        return ah_opt_number(o, "Pa", &eo->tank_pressure) ? 2 : 1;
    if (strcmp(o->name, "tank-temperature") == 0)
        return ah_opt_number(o, "K", &eo->tank_temperature) ? 2 : 1;
    return 0;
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
