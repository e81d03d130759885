/* cli_engine.c — the option set of the cycle-evaluating commands (cycle, map, pv; see
 * cli_engine.h): the controls table, crank angles by the slider-crank law, the options read
 * through the shared option table (cli_options.c), the settings of comma lists, and one
 * cycle's evaluation with
 * its torques (friction eq 51) and characteristic (eqs 11, 20, 42/45/49).
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "text.h"
#include "cli_engine.h"
#include "friction.h"
#include "units.h"

/* ---- the controls the command line can set ------------------------------------------- */

#define MODE_BIT(m) (1u << (unsigned)(m))
#define FIRED_MODES                                                                                \
    (MODE_BIT(AH_MODE_CONVENTIONAL) | MODE_BIT(AH_MODE_SUPERCHARGE) | MODE_BIT(AH_MODE_UNDERCHARGE))

const ah_control_def ah_control_defs[AH_CTL_COUNT] = {
    {"charging-open", "charging_open", "charging_open_m3", "m^3",
     offsetof(ah_controls, charging_open), 1,
     MODE_BIT(AH_MODE_PUMP) | MODE_BIT(AH_MODE_SUPERCHARGE) | MODE_BIT(AH_MODE_UNDERCHARGE)},
    {"charging-close", "charging_close", "charging_close_m3", "m^3",
     offsetof(ah_controls, charging_close), 1,
     MODE_BIT(AH_MODE_MOTOR) | MODE_BIT(AH_MODE_PUMP) | MODE_BIT(AH_MODE_SUPERCHARGE) |
         MODE_BIT(AH_MODE_UNDERCHARGE)},
    {"charging-close-pressure", "charging_close_pressure", "charging_close_pressure_Pa", "Pa",
     offsetof(ah_controls, charging_close_pressure), 0, MODE_BIT(AH_MODE_MOTOR)},
    {"intake-close", "intake_close", "intake_close_m3", "m^3", offsetof(ah_controls, intake_close),
     1, MODE_BIT(AH_MODE_PUMP)},
    {"exhaust-open", "exhaust_open", "exhaust_open_m3", "m^3", offsetof(ah_controls, exhaust_open),
     1, MODE_BIT(AH_MODE_PUMP)},
    {"exhaust-close", "exhaust_close", "exhaust_close_m3", "m^3",
     offsetof(ah_controls, exhaust_close), 1, MODE_BIT(AH_MODE_PUMP)},
    {"intake-pressure", "intake_pressure", "intake_pressure_Pa", "Pa",
     offsetof(ah_controls, intake_pressure), 0, FIRED_MODES},
    {"fuel-mass", "fuel_mass", "fuel_mass_kg", "kg", offsetof(ah_controls, fuel_mass), 0,
     FIRED_MODES},
};

/* The modes the commands evaluate, in the order the messages list them (off and idle have no
 * cycle of their own). */
static const ah_mode cli_modes[] = {AH_MODE_MOTOR,       AH_MODE_PUMP,         AH_MODE_SUPERCHARGE,
                                    AH_MODE_UNDERCHARGE, AH_MODE_CONVENTIONAL, AH_MODE_CUTOFF};
#define N_CLI_MODES (sizeof cli_modes / sizeof cli_modes[0])

static int two_stroke(ah_mode m)
{
    return m == AH_MODE_MOTOR || m == AH_MODE_PUMP;
}

/* ---- crank angles ---------------------------------------------------------------------- *
 * theta is the crank angle after the TDC that starts the cycle: two-stroke modes (motor,
 * pump) 0-360 deg, 0-180 the downstroke and 180-360 the upstroke (one revolution has one
 * TDC); four-stroke modes 0-720 deg from the gas-exchange TDC that starts the intake stroke,
 * so that the compression stroke is 180-360 and the firing TDC is 360. */

/* The stroke in which a valve event of mode m happens (the way the cycle functions build
 * the process chain), or 0 when the control is not a valve event of m. */
int ah_event_stroke(int ctl, ah_mode m, ah_stroke *s)
{
    if (m == AH_MODE_MOTOR && ctl == AH_CTL_CHARGING_CLOSE) {
        *s = (ah_stroke){0.0, 180.0, "the downstroke (admission and expansion)"};
        return 1;
    }
    if (m == AH_MODE_PUMP) {
        switch (ctl) {
        case AH_CTL_INTAKE_CLOSE:
        case AH_CTL_CHARGING_OPEN:
            *s = (ah_stroke){180.0, 360.0, "the upstroke (compression and tank charging)"};
            return 1;
        case AH_CTL_CHARGING_CLOSE:
        case AH_CTL_EXHAUST_OPEN:
        case AH_CTL_EXHAUST_CLOSE:
            *s = (ah_stroke){0.0, 180.0, "the downstroke (expansion and intake)"};
            return 1;
        default:
            return 0;
        }
    }
    if ((m == AH_MODE_SUPERCHARGE || m == AH_MODE_UNDERCHARGE) &&
        (ctl == AH_CTL_CHARGING_OPEN || ctl == AH_CTL_CHARGING_CLOSE)) {
        *s = (ah_stroke){180.0, 360.0, "the compression stroke"};
        return 1;
    }
    return 0;
}

/* Names the stroke an angle of mode m falls in, for the message when it is the wrong one. */
static const char *stroke_name(ah_mode m, double theta)
{
    if (two_stroke(m))
        return theta <= 180.0 ? "the downstroke (0-180 deg)" : "the upstroke (180-360 deg)";
    if (theta <= 180.0) return "the intake stroke (0-180 deg)";
    if (theta <= 360.0) return "the compression stroke (180-360 deg)";
    if (theta <= 540.0) return "the expansion stroke (360-540 deg)";
    return "the exhaust stroke (540-720 deg)";
}

/* Slider-crank cylinder volume at crank angle theta (deg from TDC), lambda = crank radius /
 * rod length: V_m + V_d/2 [1 - cos t + (1 - sqrt(1 - lambda^2 sin^2 t))/lambda].  Written
 * as 2 sin^2(t/2) and lambda s^2/(1 + sqrt(...)) so that TDC and BDC land exactly on V_m
 * and V_M and lambda = 0 (an infinite rod) is the harmonic limit. */
static double crank_volume(const ah_engine *e, double lambda, double theta_deg)
{
    double t = theta_deg * AH_PI / 180.0, s = sin(t), h = sin(0.5 * t);
    double rod = lambda * s * s / (1.0 + sqrt(1.0 - lambda * lambda * s * s));
    return e->v_min + 0.5 * e->displacement * (2.0 * h * h + rod);
}

/* The inverse on the downstroke, 0-180 deg (V grows monotonically there). */
static double crank_angle(const ah_engine *e, double lambda, double V)
{
    double lo = 0.0, hi = 180.0;
    if (!(V > e->v_min)) return 0.0;
    if (!(V < e->v_max)) return 180.0;
    for (int i = 0; i < 200 && hi - lo > 1e-12; i++) {
        double mid = 0.5 * (lo + hi);
        if (crank_volume(e, lambda, mid) < V)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* The crank angle of a valve event at volume V in stroke s (the rising or the falling half). */
double ah_event_angle(const ah_engine *e, double lambda, const ah_stroke *s, double V)
{
    double th = crank_angle(e, lambda, V);
    return fmod(s->lo, 360.0) == 0.0 ? s->lo + th : s->hi - th;
}

/* ---- options ---------------------------------------------------------------------------- */

void ah_cycle_opts_init(ah_cycle_opts *co, const char *cmd, unsigned cmd_bit)
{
    memset(co, 0, sizeof *co);
    co->cmd = cmd;
    co->cmd_bit = cmd_bit;
    co->lists = cmd_bit != AH_CMD_CYCLE;
    ah_engine_opts_defaults(&co->eo);
    co->rpm = 2000.0;
    co->rod_ratio = 0.3;
}


void ah_cli_mode_list(char *buf, size_t n)
{
    buf[0] = '\0';
    for (size_t i = 0; i < N_CLI_MODES; i++) {
        size_t used = strlen(buf);
        snprintf(buf + used, n - used, "%s%s", i ? ", " : "", ah_mode_name(cli_modes[i]));
    }
}

static int parse_mode(ah_cycle_opts *co, const char *word)
{
    char list[128];
    ah_cli_mode_list(list, sizeof list);
    if (co->have_mode)
        return ah_usage_error(co->cmd, "unexpected argument '%s': the mode is already %s", word,
                              ah_mode_name(co->mode));
    for (size_t i = 0; i < N_CLI_MODES; i++)
        if (strcmp(word, ah_mode_name(cli_modes[i])) == 0) {
            co->mode = cli_modes[i];
            co->have_mode = 1;
            return 0;
        }
    size_t best = (size_t)-1;
    const char *near = NULL;
    for (size_t i = 0; i < N_CLI_MODES; i++) {
        size_t d = ah_edit_distance(word, ah_mode_name(cli_modes[i]));
        if (d < best) {
            best = d;
            near = ah_mode_name(cli_modes[i]);
        }
    }
    if (near && best <= 2)
        return ah_usage_error(co->cmd, "unknown mode '%s'; did you mean '%s'? Modes: %s", word,
                              near, list);
    return ah_usage_error(co->cmd, "unknown mode '%s'. Modes: %s", word, list);
}

/* A control's value: one number, or (map) a comma list. */
/* ah_args' before_value: a control given a second time, or with its -deg row, is refused
 * before its value is read (the order these commands always had). */
static int control_given(void *ud, const ah_option *r)
{
    ah_cycle_opts *co = ud;
    if (r->id != AH_O_CONTROL && r->id != AH_O_CONTROL_DEG) return 0;
    int deg = r->id == AH_O_CONTROL_DEG;
    const ah_control_arg *a = &co->ctl[r->data];
    const ah_control_def *d = &ah_control_defs[r->data];
    if (a->given == (deg ? 2 : 1))
        return ah_usage_error(co->cmd, "--%s is given twice (%s)", r->name,
                              co->lists ? "give several settings as one comma list"
                                        : "one value per option");
    if (a->given)
        return ah_usage_error(co->cmd, "--%s and --%s%s both set %s: give one of them",
                              r->name, d->opt, deg ? "" : "-deg", d->field);
    return 0;
}

/* A control's values (control_given has refused a repeat). */
static int parse_control(ah_cycle_opts *co, const ah_args *args, int k, int deg)
{
    ah_control_arg *a = &co->ctl[k];
    const char *name = args->opt->name;
    a->n = args->n_list;
    memcpy(a->v, args->list, (size_t)args->n_list * sizeof a->v[0]);
    if (a->n > 1 && !co->lists)
        return ah_usage_error(
            co->cmd, "--%s takes one value here (comma lists are for airhybrid map)", name);
    a->given = deg ? 2 : 1;
    co->order[co->n_given++] = k;
    return 1;
}

/* One option of the shared set: 1 consumed, 0 not ours, 2 bad value. */
static int opts_parse_one(ah_cycle_opts *co, const ah_args *a)
{
    switch (a->opt->id) {
    case AH_O_JSON: co->json = 1; return 1;
    case AH_O_RPM: co->rpm = a->number; return 1;
    case AH_O_ROD_RATIO: co->rod_ratio = a->number; return 1;
    case AH_O_ENGINE_FIELD: /* the row's data: where in ah_engine_opts */
        *(double *)((char *)&co->eo + a->opt->data) = a->number;
        return 1;
    case AH_O_LOAD_CONTROL:
        if (strcmp(a->value, "throttle") == 0) co->eo.engine.control = AH_CONTROL_THROTTLE;
        else if (strcmp(a->value, "quality") == 0) co->eo.engine.control = AH_CONTROL_QUALITY;
        else
            return ah_usage_error(co->cmd,
                                  "--load-control '%s' is not allowed: throttle or quality",
                                  a->value);
        return 1;
    case AH_O_CONTROL: return parse_control(co, a, (int)a->opt->data, 0);
    case AH_O_CONTROL_DEG: return parse_control(co, a, (int)a->opt->data, 1);
    default: return 0;
    }
}

int ah_cycle_opts_parse(ah_cycle_opts *co, int argc, char **argv, ah_cycle_opts_extra extra,
                        void *ctx)
{
    ah_args *a = malloc(sizeof *a);
    if (!a) return ah_usage_error(co->cmd, "out of memory");
    ah_args_init(a, co->cmd_bit, co->cmd, argc, argv);
    a->before_value = control_given;
    a->before_ud = co;
    int r, rc = 0;
    while (!rc && (r = ah_args_next(a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) {
            rc = 2;
        } else if (r == AH_ARGS_WORD) {
            if (parse_mode(co, a->value)) rc = 2;
        } else if (a->opt->id == AH_O_HELP) {
            rc = AH_PARSE_HELP;
        } else {
            int x = extra ? extra(ctx, co, a) : 0;
            if (x == 0) x = opts_parse_one(co, a);
            if (x == 0) x = ah_usage_error(co->cmd, "--%s is not handled", a->opt->name);
            if (x == 2) rc = 2;
        }
    }
    free(a);
    return rc;
}

static void controls_list_modes(unsigned modes, char *buf, size_t n)
{
    buf[0] = '\0';
    for (size_t i = 0; i < N_CLI_MODES; i++)
        if (modes & MODE_BIT(cli_modes[i])) {
            size_t used = strlen(buf);
            snprintf(buf + used, n - used, "%s%s", used ? ", " : "", ah_mode_name(cli_modes[i]));
        }
}

/* After parsing: the mode is there, the engine is valid and derived, every control applies
 * to the mode and every crank angle lies in the stroke of its event (then becomes a volume).
 * Returns 0 or 2 (reported). */
int ah_cycle_opts_finish(ah_cycle_opts *co)
{
    char err[512], list[128];
    if (!co->have_mode) {
        ah_cli_mode_list(list, sizeof list);
        return ah_usage_error(co->cmd, "needs a MODE: %s (%s --help)", list, co->cmd);
    }
    ah_engine *e = &co->eo.engine;
    if (ah_engine_init(e, err, sizeof err)) return ah_usage_error(co->cmd, "%s", err);
    if (!(co->rpm >= 0.0))
        return ah_usage_error(co->cmd, "--rpm %g is not allowed: it must be >= 0", co->rpm);
    if (!(co->rod_ratio >= 0.0 && co->rod_ratio < 1.0))
        return ah_usage_error(co->cmd,
                              "--rod-ratio %g is not allowed: crank radius / rod length must lie "
                              "in [0, 1)",
                              co->rod_ratio);
    for (int k = 0; k < AH_CTL_COUNT; k++) {
        ah_control_arg *a = &co->ctl[k];
        const ah_control_def *d = &ah_control_defs[k];
        if (!a->given) continue;
        if (!(d->modes & MODE_BIT(co->mode))) {
            controls_list_modes(d->modes, list, sizeof list);
            return ah_usage_error(
                co->cmd, "--%s%s does not apply to the %s mode (it is read by: %s)", d->opt,
                a->given == 2 ? "-deg" : "", ah_mode_name(co->mode), list);
        }
        if (a->given == 1) {
            memcpy(a->x, a->v, sizeof a->x);
            continue;
        }
        ah_stroke s;
        ah_event_stroke(k, co->mode, &s); /* every valve control that applies has a stroke */
        double period = two_stroke(co->mode) ? 360.0 : 720.0;
        for (int j = 0; j < a->n; j++) {
            double th = a->v[j];
            if (!(th >= 0.0 && th <= period))
                return ah_usage_error(co->cmd,
                                      "--%s-deg %g is not allowed: crank angles of the %s cycle "
                                      "run from 0 to %g deg after TDC",
                                      d->opt, th, ah_mode_name(co->mode), period);
            if (!(th >= s.lo - 1e-9 && th <= s.hi + 1e-9))
                return ah_usage_error(co->cmd,
                                      "--%s-deg %g is in %s, but the %s event of the %s mode "
                                      "happens in %s, %g-%g deg",
                                      d->opt, th, stroke_name(co->mode, th), d->field,
                                      ah_mode_name(co->mode), s.what, s.lo, s.hi);
            a->x[j] = crank_volume(e, co->rod_ratio, th);
        }
    }
    return 0;
}

/* Combinations of the comma lists (1 without lists). */
long ah_cycle_opts_settings(const ah_cycle_opts *co)
{
    long n = 1;
    for (int i = 0; i < co->n_given; i++)
        n *= co->ctl[co->order[i]].n;
    return n;
}

/* The controls of setting s (the first list on the command line varies slowest) and its name,
 * "default" or "charging-close=0.00025 intake-close-deg=240". */
void ah_cycle_opts_setting(const ah_cycle_opts *co, long s, ah_controls *c, char *name,
                           size_t namesz)
{
    ah_controls_default(c);
    long stride = ah_cycle_opts_settings(co);
    if (name && namesz) name[0] = '\0';
    for (int i = 0; i < co->n_given; i++) {
        int k = co->order[i];
        const ah_control_arg *a = &co->ctl[k];
        stride /= a->n;
        int j = (int)((s / stride) % a->n);
        *(double *)((char *)c + ah_control_defs[k].off) = a->x[j];
        if (name && namesz) {
            size_t used = strlen(name);
            snprintf(name + used, namesz - used, "%s%s%s=%.6g", used ? " " : "",
                     ah_control_defs[k].opt, a->given == 2 ? "-deg" : "", a->v[j]);
        }
    }
    if (name && namesz && !name[0]) snprintf(name, namesz, "default");
}

/* ---- evaluation ------------------------------------------------------------------------ */

/* The mode's characteristic: the motor's specific work, the pump's specific mass, the
 * combustion modes' efficiency. */
const char *ah_cycle_merit_key(ah_mode m)
{
    switch (m) {
    case AH_MODE_MOTOR:
        return "specific_work_J_per_kg";
    case AH_MODE_PUMP:
        return "specific_mass_kg_per_J";
    default:
        return "efficiency";
    }
}

ah_status ah_cycle_opts_evaluate(const ah_cycle_opts *co, double tank_pressure,
                                 const ah_controls *c, ah_cycle_result *r, char *err, size_t errsz)
{
    const ah_engine *e = &co->eo.engine;
    ah_reservoir tank = {tank_pressure, co->eo.tank_temperature};
    memset(r, 0, sizeof *r);
    ah_status rc = ah_cycle_eval(e, co->mode, tank, c, &r->cy, err, errsz);
    if (rc) return rc;
    const ah_cycle *cy = &r->cy;
    r->omega = co->rpm * AH_RPM;
    r->imep = ah_cycle_imep(e, cy);
    /* per revolution: a two-stroke cycle delivers its work in one, a four-stroke in two */
    r->indicated_torque = cy->work / (2.0 * AH_PI * cy->revolutions);
    r->friction_torque = ah_friction_torque(e, r->omega);
    r->brake_torque = r->indicated_torque - r->friction_torque;
    switch (co->mode) {
    case AH_MODE_MOTOR:
        r->merit = ah_cycle_specific_work(cy);
        break;
    case AH_MODE_PUMP:
        r->merit = ah_cycle_specific_mass(cy);
        break;
    default:
        r->merit = ah_cycle_efficiency(e, cy);
        break;
    }
    return AH_OK;
}

/* Range errors are the user's inputs (exit 2); an unreachable state, the peak-pressure limit
 * or a solver failure is a run that failed (exit 1). */
int ah_cli_status_exit(ah_status rc)
{
    return rc == AH_ERR_RANGE ? 2 : 1;
}

const char *ah_cli_mode_title(ah_mode m)
{
    switch (m) {
    case AH_MODE_MOTOR:
        return "pneumatic motor, two-stroke (eqs 1-11, Figure 2)";
    case AH_MODE_PUMP:
        return "pneumatic pump, two-stroke (eqs 12-20, Figures 3-4)";
    case AH_MODE_SUPERCHARGE:
        return "pneumatic supercharging, four-stroke (eqs 21-42, Figure 5)";
    case AH_MODE_UNDERCHARGE:
        return "undercharging, four-stroke (eqs 43-45, Figure 6)";
    case AH_MODE_CONVENTIONAL:
        return "conventional combustion, four-stroke (eqs 46-49)";
    case AH_MODE_CUTOFF:
        return "overrun fuel cut-off, motored with the throttle closed";
    default:
        return "";
    }
}

const char *ah_cli_mode_defaults(ah_mode m)
{
    switch (m) {
    case AH_MODE_MOTOR:
        return "full expansion, p_4 = p_e";
    case AH_MODE_PUMP:
        return "greatest braking mass: intake closes at V_M, charging valve opens at p_t";
    case AH_MODE_SUPERCHARGE:
        return "no tank air";
    case AH_MODE_UNDERCHARGE:
        return "no tank charging, V_12 = V_10";
    case AH_MODE_CONVENTIONAL:
        return "wide-open throttle, fuel by --load-control";
    case AH_MODE_CUTOFF:
        return "throttle closed, no fuel";
    default:
        return "";
    }
}

int ah_cli_flush_stdout(const char *cmd)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "%s: cannot write the output: %s\n", cmd, strerror(errno));
        return 1;
    }
    return 0;
}

void ah_cycle_opts_help(FILE *f, int map, int json)
{
    const char *list = map ? "Every value may be a comma list (e.g. --charging-close "
                             "2.5e-4,4e-4,1e-3):\none setting per value, every combination of "
                             "the lists.\n"
                           : "";
    fprintf(f,
            "Valve events: cylinder volumes in m^3 between V_m and V_M.  No option: the\n"
            "mode's natural default.\n%s"
            "  --charging-close M3        motor: V_3, end of admission (default: full "
            "expansion,\n"
            "                             p_4 = p_e); pump: V_4', retarded closing (default "
            "V_m);\n"
            "                             supercharge/undercharge: V_12 (default V_10)\n"
            "  --charging-close-pressure PA  motor at low load: the valve closes at V_m with\n"
            "                             p_2 = p_3 < p_t (Pa, between p_e and p_t)\n"
            "  --charging-open M3         pump: opening (default where compression reaches "
            "p_t;\n"
            "                             larger advances, smaller retards, Figure 4);\n"
            "                             supercharge: V_10 (default: no tank air);\n"
            "                             undercharge: V_10 (default eq 43)\n"
            "  --intake-close M3          pump: V_2', retarded intake closing (default V_M)\n"
            "  --exhaust-open M3          pump: exhaust opened at V_m or V_4', removing the\n"
            "                             expansion (default: the exhaust stays shut)\n"
            "  --exhaust-close M3         pump with --exhaust-open (default V_1, eq 13)\n"
            "  --EVENT-deg DEG            any of the volume events above as a crank angle:\n"
            "                             --charging-open-deg, --charging-close-deg,\n"
            "                             --intake-close-deg, --exhaust-open-deg, "
            "--exhaust-close-deg\n"
            "  --rod-ratio L              crank radius / rod length for the angles (default "
            "0.3)\n"
            "Load of the combustion modes (conventional, supercharge, undercharge)%s:\n"
            "  --intake-pressure PA       throttle: intake pressure (Pa, default wide open,\n"
            "                             --wot-intake-pressure)\n"
            "  --fuel-mass KG             fuel per cycle (kg, default: stoichiometric, or the\n"
            "                             richest mixture with --load-control quality)\n"
            "Output:\n"
            "  --rpm RPM                  engine speed for friction (eq 51) and brake torque\n"
            "                             (rpm, default 2000)\n"
            "%s%s",
            list, map ? ", comma lists too" : "",
            json ? "  --json                     JSON (SI units, NaN as null) instead of " : "",
            json ? (map ? "CSV\n\n" : "the table\n\n") : "\n");
    fprintf(f,
            "Crank angles: DEG is the crank angle after the TDC that starts the cycle, and\n"
            "V(DEG) = V_m + V_d/2 [1 - cos t + (1 - sqrt(1 - L^2 sin^2 t))/L], L = --rod-ratio.\n"
            "  motor, pump (two-stroke): 0-360 deg; 0-180 the downstroke, 180-360 the upstroke.\n"
            "    motor charging-close: downstroke.  pump intake-close, charging-open:\n"
            "    upstroke (e.g. 240 = 60 deg after BDC); pump charging-close, exhaust-open,\n"
            "    exhaust-close: downstroke.\n"
            "  supercharge, undercharge (four-stroke): 0-720 deg from the TDC that starts\n"
            "    the intake stroke; charging-open and charging-close happen in the compression\n"
            "    stroke, 180-360 (e.g. 300 = 60 deg before the firing TDC at 360).\n"
            "  An angle outside the cycle or in another stroke than its event's is an error.\n\n");
    ah_engine_opts_help(f);
}
