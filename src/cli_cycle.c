/* cli_cycle.c — `airhybrid cycle` (one ideal cycle of a mode: state points, per-process
 * ledger and results) and `airhybrid map` (a mode's characteristics against tank pressure).
 *
 * Both commands read one option set: the engine and tank options of cli_util.c, the valve
 * events and load variables of ah_controls (valve events as cylinder volumes, or as crank
 * angles turned into volumes by the slider-crank law), the engine speed for friction (eq 51)
 * and the output format.  Parsing (parse_args, opts_finish), the choice of controls for one
 * setting (setting_controls) and the evaluation (evaluate) are kept apart from the printing
 * so that the P-V command can reuse them unchanged, or move them to a shared file.
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "cli.h"
#include "cycle.h"
#include "friction.h"
#include "units.h"

/* ---- the controls the command line can set ------------------------------------------- */

enum {
    CTL_CHARGING_OPEN,
    CTL_CHARGING_CLOSE,
    CTL_CHARGING_CLOSE_PRESSURE,
    CTL_INTAKE_CLOSE,
    CTL_EXHAUST_OPEN,
    CTL_EXHAUST_CLOSE,
    CTL_INTAKE_PRESSURE,
    CTL_FUEL_MASS,
    CTL_COUNT
};

#define MODE_BIT(m) (1u << (unsigned)(m))
#define FIRED_MODES                                                                                \
    (MODE_BIT(AH_MODE_CONVENTIONAL) | MODE_BIT(AH_MODE_SUPERCHARGE) | MODE_BIT(AH_MODE_UNDERCHARGE))

typedef struct {
    const char *opt;   /* option name, without the dashes */
    const char *field; /* the ah_controls field, for messages */
    const char *json;  /* JSON key: the field with its SI unit */
    const char *unit;
    size_t off;     /* offsetof(ah_controls, field) */
    int valve;      /* a cylinder volume: also settable as a crank angle, --OPT-deg */
    unsigned modes; /* the modes whose cycle reads it; elsewhere it is refused, not ignored */
} control_def;

static const control_def ctl_defs[CTL_COUNT] = {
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

typedef struct {
    double lo, hi;    /* degrees */
    const char *what; /* for messages */
} stroke;

/* The stroke in which a valve event of mode m happens (the way the cycle functions build
 * the process chain), or 0 when the control is not a valve event of m. */
static int event_stroke(int ctl, ah_mode m, stroke *s)
{
    if (m == AH_MODE_MOTOR && ctl == CTL_CHARGING_CLOSE) {
        *s = (stroke){0.0, 180.0, "the downstroke (admission and expansion)"};
        return 1;
    }
    if (m == AH_MODE_PUMP) {
        switch (ctl) {
        case CTL_INTAKE_CLOSE:
        case CTL_CHARGING_OPEN:
            *s = (stroke){180.0, 360.0, "the upstroke (compression and tank charging)"};
            return 1;
        case CTL_CHARGING_CLOSE:
        case CTL_EXHAUST_OPEN:
        case CTL_EXHAUST_CLOSE:
            *s = (stroke){0.0, 180.0, "the downstroke (expansion and intake)"};
            return 1;
        default:
            return 0;
        }
    }
    if ((m == AH_MODE_SUPERCHARGE || m == AH_MODE_UNDERCHARGE) &&
        (ctl == CTL_CHARGING_OPEN || ctl == CTL_CHARGING_CLOSE)) {
        *s = (stroke){180.0, 360.0, "the compression stroke"};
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
static double event_angle(const ah_engine *e, double lambda, const stroke *s, double V)
{
    double th = crank_angle(e, lambda, V);
    return fmod(s->lo, 360.0) == 0.0 ? s->lo + th : s->hi - th;
}

/* ---- options ---------------------------------------------------------------------------- */

#define MAX_VALUES 32     /* comma-list items per option (map) */
#define MAX_SETTINGS 256  /* combinations of the lists (map) */
#define MAX_POINTS 100000 /* tank pressures per setting (map) */
#define MAX_ROWS 1000000L /* settings x points */

typedef struct {
    int given;            /* 0 not given, 1 in the control's unit, 2 as a crank angle */
    int n;                /* values (1 unless a comma list) */
    double v[MAX_VALUES]; /* as given */
    double x[MAX_VALUES]; /* in the control's unit, angles converted by opts_finish */
} control_arg;

typedef struct {
    const char *cmd; /* "airhybrid cycle", for messages */
    int lists;       /* comma lists allowed (map) */
    ah_engine_opts eo;
    int have_mode;
    ah_mode mode;
    double rpm;       /* friction and brake torque */
    double rod_ratio; /* crank radius / rod length */
    int json;
    control_arg ctl[CTL_COUNT];
    int n_given;          /* controls given, in command-line order: the settings and their */
    int order[CTL_COUNT]; /* names follow the order the user wrote them in */
} cycle_opts;

static void opts_init(cycle_opts *co, const char *cmd, int lists)
{
    memset(co, 0, sizeof *co);
    co->cmd = cmd;
    co->lists = lists;
    ah_engine_opts_defaults(&co->eo);
    co->rpm = 2000.0;
    co->rod_ratio = 0.3;
}

/* Optimal-string-alignment distance (Levenshtein plus adjacent transpositions, the commonest
 * typing slip), for the "did you mean" of unknown options and modes. */
static size_t edit_distance(const char *a, const char *b)
{
    enum { L = 64 };
    size_t na = strlen(a), nb = strlen(b);
    if (na >= L || nb >= L) return (size_t)-1;
    size_t d[L + 1][L + 1];
    for (size_t i = 0; i <= na; i++)
        d[i][0] = i;
    for (size_t j = 0; j <= nb; j++)
        d[0][j] = j;
    for (size_t i = 1; i <= na; i++)
        for (size_t j = 1; j <= nb; j++) {
            size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            size_t v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v) v = d[i][j - 1] + 1;
            if (d[i - 1][j - 1] + cost < v) v = d[i - 1][j - 1] + cost;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[na][nb];
}

typedef struct {
    const char *word;
    size_t best;
    char name[64];
} suggestion;

static void suggest_consider(suggestion *sg, const char *cand, size_t len)
{
    char buf[64];
    if (len == 0 || len >= sizeof buf) return;
    memcpy(buf, cand, len);
    buf[len] = '\0';
    size_t d = edit_distance(sg->word, buf);
    /* a word the user cut short is as good as one slip */
    size_t wl = strlen(sg->word);
    if (wl >= 3 && wl < len && strncmp(buf, sg->word, wl) == 0 && d > 1) d = 1;
    if (d < sg->best) {
        sg->best = d;
        memcpy(sg->name, buf, len + 1);
    }
}

/* The shared engine options are named only in cli_util.c; reading them off its help text
 * keeps the suggestions in step with it ("--friction-a/-b/-c" names three). */
static void suggest_engine_options(suggestion *sg)
{
    char *text = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&text, &len);
    if (!f) return;
    ah_engine_opts_help(f);
    if (fclose(f) != 0 || !text) {
        free(text);
        return;
    }
    for (const char *p = strstr(text, "--"); p; p = strstr(p, "--")) {
        p += 2;
        size_t n = strspn(p, "abcdefghijklmnopqrstuvwxyz0123456789-");
        char base[64];
        if (n == 0 || n >= sizeof base) continue;
        memcpy(base, p, n);
        base[n] = '\0';
        suggest_consider(sg, base, n);
        const char *q = p + n;
        const char *dash = strrchr(base, '-');
        while (dash && q[0] == '/' && q[1] == '-') {
            size_t m = strspn(q + 2, "abcdefghijklmnopqrstuvwxyz0123456789");
            size_t keep = (size_t)(dash - base) + 1;
            char alt[64];
            if (m == 0 || keep + m >= sizeof alt) break;
            memcpy(alt, base, keep);
            memcpy(alt + keep, q + 2, m);
            suggest_consider(sg, alt, keep + m);
            q += 2 + m;
        }
        p = q;
    }
    free(text);
}

/* Finds the known option nearest to `word`; returns it, or NULL when none is near. */
static const char *closest_option(suggestion *sg, const char *word, const char *const *extra)
{
    static const char *const own[] = {"help", "json", "rpm", "rod-ratio"};
    sg->word = word;
    sg->best = (size_t)-1;
    sg->name[0] = '\0';
    for (size_t i = 0; i < sizeof own / sizeof own[0]; i++)
        suggest_consider(sg, own[i], strlen(own[i]));
    for (int k = 0; k < CTL_COUNT; k++) {
        char buf[64];
        suggest_consider(sg, ctl_defs[k].opt, strlen(ctl_defs[k].opt));
        if (ctl_defs[k].valve) {
            int n = snprintf(buf, sizeof buf, "%s-deg", ctl_defs[k].opt);
            if (n > 0) suggest_consider(sg, buf, (size_t)n);
        }
    }
    for (; extra && *extra; extra++)
        suggest_consider(sg, *extra, strlen(*extra));
    suggest_engine_options(sg);
    size_t wl = strlen(word), limit = wl / 2 > 2 ? wl / 2 : 2;
    return sg->best <= limit ? sg->name : NULL;
}

static int unknown_option(const cycle_opts *co, const char *dashes, const char *name,
                          const char *const *extra)
{
    suggestion sg;
    const char *near = closest_option(&sg, name, extra);
    if (near)
        return ah_usage_error(co->cmd, "unknown option %s%s; did you mean --%s? (%s --help)",
                              dashes, name, near, co->cmd);
    return ah_usage_error(co->cmd, "unknown option %s%s (%s --help lists the options)", dashes,
                          name, co->cmd);
}

static void mode_list(char *buf, size_t n)
{
    buf[0] = '\0';
    for (size_t i = 0; i < N_CLI_MODES; i++) {
        size_t used = strlen(buf);
        snprintf(buf + used, n - used, "%s%s", i ? ", " : "", ah_mode_name(cli_modes[i]));
    }
}

static int parse_mode(cycle_opts *co, const char *word)
{
    char list[128];
    mode_list(list, sizeof list);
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
        size_t d = edit_distance(word, ah_mode_name(cli_modes[i]));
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
static int parse_control(cycle_opts *co, ah_opts *o, int k, int deg)
{
    control_arg *a = &co->ctl[k];
    const control_def *d = &ctl_defs[k];
    const char *unit = deg ? "crank degrees" : d->unit;
    if (a->given == (deg ? 2 : 1))
        return ah_usage_error(co->cmd, "--%s is given twice (%s)", o->name,
                              co->lists ? "give several settings as one comma list"
                                        : "one value per option");
    if (a->given)
        return ah_usage_error(co->cmd, "--%s and --%s%s both set %s: give one of them", o->name,
                              d->opt, deg ? "" : "-deg", d->field);
    const char *v = ah_opt_value(o);
    if (!v) return 2;
    a->n = 0;
    const char *p = v;
    for (;;) {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        char item[64];
        double x;
        if (len >= sizeof item)
            return ah_usage_error(co->cmd, "--%s '%s' is not a number (%s expected)", o->name, v,
                                  unit);
        memcpy(item, p, len);
        item[len] = '\0';
        if (ah_parse_number(item, &x))
            return ah_usage_error(co->cmd, "--%s '%s' is not a number (%s expected)", o->name, item,
                                  unit);
        if (a->n >= MAX_VALUES)
            return ah_usage_error(co->cmd, "--%s has more than %d values", o->name, MAX_VALUES);
        a->v[a->n++] = x;
        if (!comma) break;
        p = comma + 1;
    }
    if (a->n > 1 && !co->lists)
        return ah_usage_error(
            co->cmd, "--%s takes one value here (comma lists are for airhybrid map)", o->name);
    a->given = deg ? 2 : 1;
    co->order[co->n_given++] = k;
    return 1;
}

/* One option of the shared set: 1 consumed, 0 not ours, 2 bad value. */
static int opts_parse_one(cycle_opts *co, ah_opts *o)
{
    if (strcmp(o->name, "json") == 0) {
        if (o->inline_value) return ah_usage_error(co->cmd, "--json takes no value");
        co->json = 1;
        return 1;
    }
    if (strcmp(o->name, "rpm") == 0) return ah_opt_number(o, "rpm", &co->rpm) ? 2 : 1;
    if (strcmp(o->name, "rod-ratio") == 0)
        return ah_opt_number(o, "crank radius / rod length", &co->rod_ratio) ? 2 : 1;
    size_t n = strlen(o->name);
    int deg = n > 4 && strcmp(o->name + n - 4, "-deg") == 0;
    for (int k = 0; k < CTL_COUNT; k++) {
        const char *opt = ctl_defs[k].opt;
        if (!deg && strcmp(o->name, opt) == 0) return parse_control(co, o, k, 0);
        if (deg && ctl_defs[k].valve && strlen(opt) == n - 4 && strncmp(o->name, opt, n - 4) == 0)
            return parse_control(co, o, k, 1);
    }
    return ah_engine_opts_parse(&co->eo, o);
}

/* A command's own options, tried before the shared ones: 1 consumed, 0 not ours, 2 bad. */
typedef int (*extra_parser)(void *ctx, cycle_opts *co, ah_opts *o);

#define PARSE_HELP (-1)

/* Walks argv: the MODE word (anywhere), --help / -h (PARSE_HELP), the command's own options
 * (extra, named in extra_names for the suggestions), then the shared ones.  Returns 0, 2 on
 * a command-line error (already reported) or PARSE_HELP. */
static int parse_args(cycle_opts *co, int argc, char **argv, extra_parser extra, void *ctx,
                      const char *const *extra_names)
{
    ah_opts o;
    ah_opts_init(&o, argc, argv, co->cmd);
    int rest = 0; /* after "--" every word is positional */
    while (o.i < argc) {
        const char *w = argv[o.i];
        if (!rest && strcmp(w, "--") == 0) {
            rest = 1;
            o.i++;
            continue;
        }
        if (rest || strncmp(w, "--", 2) != 0) {
            o.i++;
            if (!rest && strcmp(w, "-h") == 0) return PARSE_HELP;
            if (!rest && w[0] == '-' && w[1] != '\0')
                return unknown_option(co, "-", w + 1, extra_names);
            if (parse_mode(co, w)) return 2;
            continue;
        }
        ah_opt_next(&o);
        if (strcmp(o.name, "help") == 0) return PARSE_HELP;
        int r = extra ? extra(ctx, co, &o) : 0;
        if (r == 0) r = opts_parse_one(co, &o);
        if (r == 2) return 2;
        if (r == 0) return unknown_option(co, "--", o.name, extra_names);
    }
    return 0;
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
static int opts_finish(cycle_opts *co)
{
    char err[512], list[128];
    if (!co->have_mode) {
        mode_list(list, sizeof list);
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
    for (int k = 0; k < CTL_COUNT; k++) {
        control_arg *a = &co->ctl[k];
        const control_def *d = &ctl_defs[k];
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
        stroke s;
        event_stroke(k, co->mode, &s); /* every valve control that applies has a stroke */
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
static long settings_count(const cycle_opts *co)
{
    long n = 1;
    for (int i = 0; i < co->n_given; i++)
        n *= co->ctl[co->order[i]].n;
    return n;
}

/* The controls of setting s (the first list on the command line varies slowest) and its name,
 * "default" or "charging-close=0.00025 intake-close-deg=240". */
static void setting_controls(const cycle_opts *co, long s, ah_controls *c, char *name,
                             size_t namesz)
{
    ah_controls_default(c);
    long stride = settings_count(co);
    if (name && namesz) name[0] = '\0';
    for (int i = 0; i < co->n_given; i++) {
        int k = co->order[i];
        const control_arg *a = &co->ctl[k];
        stride /= a->n;
        int j = (int)((s / stride) % a->n);
        *(double *)((char *)c + ctl_defs[k].off) = a->x[j];
        if (name && namesz) {
            size_t used = strlen(name);
            snprintf(name + used, namesz - used, "%s%s%s=%.6g", used ? " " : "", ctl_defs[k].opt,
                     a->given == 2 ? "-deg" : "", a->v[j]);
        }
    }
    if (name && namesz && !name[0]) snprintf(name, namesz, "default");
}

/* ---- evaluation ------------------------------------------------------------------------ */

typedef struct {
    ah_cycle cy;
    double omega;            /* rad/s */
    double imep;             /* Pa */
    double indicated_torque; /* N m */
    double friction_torque;  /* N m, eq 51 */
    double brake_torque;     /* N m */
    double merit;            /* eq 11, 20 or 42/45/49 by mode; NAN where undefined */
} cycle_result;

/* The mode's characteristic: the motor's specific work, the pump's specific mass, the
 * combustion modes' efficiency. */
static const char *merit_key(ah_mode m)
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

static ah_status evaluate(const cycle_opts *co, double tank_pressure, const ah_controls *c,
                          cycle_result *r, char *err, size_t errsz)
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
static int status_exit(ah_status rc)
{
    return rc == AH_ERR_RANGE ? 2 : 1;
}

/* ---- output ---------------------------------------------------------------------------- */

static const char *kind_name(ah_proc_kind k)
{
    switch (k) {
    case AH_PROC_ISENTROPE:
        return "isentrope";
    case AH_PROC_ISOBAR:
        return "isobar";
    case AH_PROC_ISOCHORE:
        return "isochore";
    }
    return "?";
}

static const char *port_name(ah_port p)
{
    switch (p) {
    case AH_PORT_NONE:
        return "none";
    case AH_PORT_INTAKE:
        return "intake";
    case AH_PORT_EXHAUST:
        return "exhaust";
    case AH_PORT_TANK:
        return "tank";
    }
    return "?";
}

static const char *mode_title(ah_mode m)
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

static const char *mode_defaults(ah_mode m)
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

static int flush_stdout(const char *cmd)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "%s: cannot write the output: %s\n", cmd, strerror(errno));
        return 1;
    }
    return 0;
}

static void print_controls(const cycle_opts *co, const ah_controls *c)
{
    const ah_engine *e = &co->eo.engine;
    int any = 0;
    for (int k = 0; k < CTL_COUNT; k++) {
        const control_def *d = &ctl_defs[k];
        double x = *(const double *)((const char *)c + d->off);
        if (isnan(x)) continue;
        if (!any) printf("controls (the others at the mode's defaults):\n");
        any = 1;
        printf("  %-24s %.6g %s", d->field, x, d->unit);
        stroke s;
        if (d->valve && event_stroke(k, co->mode, &s))
            printf("  (crank angle %.2f deg)", event_angle(e, co->rod_ratio, &s, x));
        printf("\n");
    }
    if (!any) printf("controls: the mode's defaults (%s)\n", mode_defaults(co->mode));
}

static void print_cycle_table(const cycle_opts *co, const ah_controls *c, const cycle_result *r)
{
    const ah_engine *e = &co->eo.engine;
    const ah_cycle *cy = &r->cy;
    printf("%s cycle: %s, %d revolution%s per cycle\n", ah_mode_name(co->mode),
           mode_title(co->mode), cy->revolutions, cy->revolutions == 1 ? "" : "s");
    printf("engine V_d = %.6g cm^3, V_M/V_m = %.6g, V_m = %.6g cm^3; tank p_t = %.6g MPa, "
           "T_t = %.6g K\n",
           e->displacement * 1e6, e->compression_ratio, e->v_min * 1e6, co->eo.tank_pressure * 1e-6,
           co->eo.tank_temperature);
    print_controls(co, c);
    printf("\n%-5s %10s %10s %9s %9s | %-10s %-9s %-8s %10s %10s\n", "point", "p MPa", "V cm^3",
           "T K", "m g", "process", "kind", "port", "work J", "heat J");
    for (int i = 0; i < cy->n_points; i++) {
        const ah_point *p = &cy->points[i];
        const ah_process *pr = &cy->procs[i];
        char proc[16];
        snprintf(proc, sizeof proc, "%s -> %s", p->label, cy->points[(i + 1) % cy->n_points].label);
        printf("%-5s %10.5f %10.3f %9.2f %9.5f | %-10s %-9s %-8s %10.3f %10.3f\n", p->label,
               p->p * 1e-6, p->V * 1e6, p->T, p->m * 1e3, proc, kind_name(pr->kind),
               port_name(pr->port), pr->work, pr->heat);
    }
    /* the ledger sums to round-off where the cycle is reversible: show that as zero */
    double sgen = fabs(cy->entropy_generated) < 1e-12 ? 0.0 : cy->entropy_generated;
    const char *merit = co->mode == AH_MODE_MOTOR  ? "specific work xi (eq 11)"
                        : co->mode == AH_MODE_PUMP ? "specific mass zeta (eq 20)"
                                                   : "efficiency (eqs 42/45/49)";
    const char *unit = co->mode == AH_MODE_MOTOR  ? " J/kg"
                       : co->mode == AH_MODE_PUMP ? " kg/J"
                                                  : "";
    printf("\n");
    printf("%-27s %12.4f J over %d revolution%s\n", "work per cycle", cy->work, cy->revolutions,
           cy->revolutions == 1 ? "" : "s");
    printf("%-27s %12.4f N m   IMEP %.4f bar\n", "indicated torque", r->indicated_torque,
           r->imep * 1e-5);
    printf("%-27s %12.4f N m   at %g rpm (eq 51)\n", "friction torque", r->friction_torque,
           co->rpm);
    printf("%-27s %12.4f N m\n", "brake torque", r->brake_torque);
    printf("%-27s %12.4f mg\n", "fuel", cy->fuel * 1e6);
    if (cy->heat > 0.0) printf("%-27s %12.4f J (eq 33)\n", "heat released", cy->heat);
    printf("%-27s %12.6f g     (+ into the tank)\n", "tank air", cy->tank_mass * 1e3);
    if (isnan(cy->tank_in_temperature))
        printf("%-27s %12s\n", "air entering the tank", "none");
    else
        printf("%-27s %12.2f K\n", "air entering the tank", cy->tank_in_temperature);
    printf("%-27s %12.6f g\n", "intake air", cy->intake_mass * 1e3);
    printf("%-27s %12.6f g\n", "exhaust", cy->exhaust_mass * 1e3);
    printf("%-27s %12.5f MPa\n", "peak pressure", cy->peak_pressure * 1e-6);
    printf("%-27s %12.2f K\n", "peak temperature", cy->peak_temperature);
    printf("%-27s %12.6f J/K\n", "entropy generated", sgen);
    if (isnan(r->merit))
        printf("%-27s %12s\n", merit, "none");
    else
        printf("%-27s %12.6g%s\n", merit, r->merit, unit);
}

/* A JSON number, or null for NaN (json_real refuses non-finite values). */
static json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

static json_t *controls_json(const ah_controls *c)
{
    json_t *o = json_object();
    for (int k = 0; k < CTL_COUNT; k++) {
        double x = *(const double *)((const char *)c + ctl_defs[k].off);
        if (!isnan(x)) json_object_set_new(o, ctl_defs[k].json, jnum(x));
    }
    return o;
}

static json_t *cycle_json(const cycle_opts *co, const ah_controls *c, const cycle_result *r)
{
    const ah_cycle *cy = &r->cy;
    json_t *o = json_object();
    json_object_set_new(o, "mode", json_string(ah_mode_name(co->mode)));
    json_object_set_new(o, "tank_pressure_Pa", jnum(co->eo.tank_pressure));
    json_object_set_new(o, "tank_temperature_K", jnum(co->eo.tank_temperature));
    json_object_set_new(o, "work_J", jnum(cy->work));
    json_object_set_new(o, "revolutions", json_integer(cy->revolutions));
    json_object_set_new(o, "fuel_kg", jnum(cy->fuel));
    json_object_set_new(o, "tank_mass_kg", jnum(cy->tank_mass));
    json_object_set_new(o, "tank_enthalpy_J", jnum(cy->tank_enthalpy));
    json_object_set_new(o, "tank_in_temperature_K", jnum(cy->tank_in_temperature));
    json_object_set_new(o, "heat_J", jnum(cy->heat));
    json_object_set_new(o, "intake_mass_kg", jnum(cy->intake_mass));
    json_object_set_new(o, "exhaust_mass_kg", jnum(cy->exhaust_mass));
    json_object_set_new(o, "peak_pressure_Pa", jnum(cy->peak_pressure));
    json_object_set_new(o, "peak_temperature_K", jnum(cy->peak_temperature));
    json_object_set_new(o, "entropy_generated_J_per_K", jnum(cy->entropy_generated));
    json_object_set_new(o, "imep_Pa", jnum(r->imep));
    json_object_set_new(o, "indicated_torque_Nm", jnum(r->indicated_torque));
    json_object_set_new(o, "friction_torque_Nm", jnum(r->friction_torque));
    json_object_set_new(o, "brake_torque_Nm", jnum(r->brake_torque));
    json_object_set_new(o, "speed_radps", jnum(r->omega));
    json_object_set_new(o, merit_key(co->mode), jnum(r->merit));
    json_object_set_new(o, "controls", controls_json(c));
    json_t *pts = json_array();
    for (int i = 0; i < cy->n_points; i++) {
        const ah_point *p = &cy->points[i];
        const ah_process *pr = &cy->procs[i];
        json_t *jp = json_object(), *jr = json_object();
        json_object_set_new(jp, "label", json_string(p->label));
        json_object_set_new(jp, "p_Pa", jnum(p->p));
        json_object_set_new(jp, "V_m3", jnum(p->V));
        json_object_set_new(jp, "T_K", jnum(p->T));
        json_object_set_new(jp, "m_kg", jnum(p->m));
        json_object_set_new(jr, "kind", json_string(kind_name(pr->kind)));
        json_object_set_new(jr, "port", json_string(port_name(pr->port)));
        json_object_set_new(jr, "work_J", jnum(pr->work));
        json_object_set_new(jr, "heat_J", jnum(pr->heat));
        json_object_set_new(jr, "m_in_kg", jnum(pr->m_in));
        json_object_set_new(jr, "h_in_J", jnum(pr->h_in));
        json_object_set_new(jr, "m_out_kg", jnum(pr->m_out));
        json_object_set_new(jr, "h_out_J", jnum(pr->h_out));
        json_object_set_new(jr, "s_gen_J_per_K", jnum(pr->s_gen));
        json_object_set_new(jp, "process", jr);
        json_array_append_new(pts, jp);
    }
    json_object_set_new(o, "points", pts);
    return o;
}

#define JSON_FLAGS (JSON_REAL_PRECISION(17) | JSON_PRESERVE_ORDER)

/* ---- help ------------------------------------------------------------------------------ */

static void help_options(FILE *f, int map)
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
            "  --json                     JSON (SI units, NaN as null) instead of %s\n\n",
            list, map ? ", comma lists too" : "", map ? "CSV" : "the table");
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

static void cycle_help(FILE *f)
{
    char list[128];
    mode_list(list, sizeof list);
    fprintf(f,
            "usage: airhybrid cycle MODE [options]\n\n"
            "Evaluates one ideal cycle of MODE (paper section 3) and prints its state points\n"
            "(p, V, T, m), the process from each point to the next (kind, open valve, work,\n"
            "heat) and the results: work, torques, IMEP, fuel, tank air, peak pressure and\n"
            "temperature, entropy generated and the mode's characteristic (motor: specific\n"
            "work, eq 11; pump: specific mass, eq 20; combustion modes: efficiency, eqs\n"
            "42/45/49).  Options take SI units.\n\n"
            "Modes: %s\n\n"
            "Exit status: 0 success; 1 the mode cannot run there (unreachable, peak-pressure\n"
            "limit); 2 a bad command line or a control out of its range.\n\n",
            list);
    help_options(f, 0);
}

static void map_help(FILE *f)
{
    char list[128];
    mode_list(list, sizeof list);
    fprintf(f,
            "usage: airhybrid map MODE --tank-pressure FROM:TO:N [options]\n\n"
            "Tabulates MODE's characteristics at N tank pressures from FROM to TO Pa\n"
            "(inclusive; a single PA gives one row).  CSV to stdout, one header line:\n"
            "  setting,tank_pressure_Pa,work_J,imep_Pa,tank_mass_kg,fuel_kg,MERIT,"
            "brake_torque_Nm,note\n"
            "MERIT is specific_work_J_per_kg (motor, eq 11), specific_mass_kg_per_J (pump,\n"
            "eq 20) or efficiency (combustion modes, eqs 42/45/49).  `setting` names the valve\n"
            "setting of the row (one block per combination of comma-list values).  Where the\n"
            "mode cannot run the values are empty and `note` says why (JSON: \"error\").\n\n"
            "Modes: %s\n\n"
            "Exit status: 0 at least one row evaluated; 1 none did; 2 a bad command line (or\n"
            "every row out of range).\n\n"
            "  --tank-pressure FROM:TO:N  the tank pressures, Pa (N from 1 to %d)\n"
            "  --tank-temperature K       T_t (K, default 300)\n",
            list, MAX_POINTS);
    help_options(f, 1);
}

/* ---- airhybrid cycle ------------------------------------------------------------------- */

int ah_cmd_cycle(int argc, char **argv)
{
    cycle_opts co;
    opts_init(&co, "airhybrid cycle", 0);
    int rc = parse_args(&co, argc, argv, NULL, NULL, NULL);
    if (rc == PARSE_HELP) {
        cycle_help(stdout);
        return flush_stdout(co.cmd);
    }
    if (rc || (rc = opts_finish(&co))) return rc;

    ah_controls c;
    setting_controls(&co, 0, &c, NULL, 0);
    cycle_result r;
    char err[512] = "";
    ah_status st = evaluate(&co, co.eo.tank_pressure, &c, &r, err, sizeof err);
    if (st) {
        fprintf(stderr, "%s: %s: %s\n", co.cmd, ah_mode_name(co.mode), err);
        return status_exit(st);
    }
    if (co.json) {
        json_t *o = cycle_json(&co, &c, &r);
        json_dumpf(o, stdout, JSON_FLAGS | JSON_INDENT(2));
        fputc('\n', stdout);
        json_decref(o);
    } else {
        print_cycle_table(&co, &c, &r);
    }
    return flush_stdout(co.cmd);
}

/* ---- airhybrid map --------------------------------------------------------------------- */

typedef struct {
    int given;
    double from, to;
    long n;
} pressure_sweep;

/* --tank-pressure FROM:TO:N (or one PA) replaces the shared single tank pressure. */
static int map_extra(void *ctx, cycle_opts *co, ah_opts *o)
{
    pressure_sweep *sw = ctx;
    if (strcmp(o->name, "tank-pressure") != 0) return 0;
    const char *v = ah_opt_value(o);
    if (!v) return 2;
    char buf[128];
    if (strlen(v) >= sizeof buf)
        return ah_usage_error(co->cmd, "--tank-pressure '%s' is not FROM:TO:N", v);
    strcpy(buf, v);
    char *c1 = strchr(buf, ':');
    char *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c1) {
        if (ah_parse_number(buf, &sw->from))
            return ah_usage_error(co->cmd, "--tank-pressure '%s' is not FROM:TO:N (Pa)", v);
        sw->to = sw->from;
        sw->n = 1;
    } else {
        if (!c2 || strchr(c2 + 1, ':'))
            return ah_usage_error(co->cmd, "--tank-pressure '%s' is not FROM:TO:N (Pa)", v);
        *c1 = *c2 = '\0';
        char *end;
        errno = 0;
        long n = strtol(c2 + 1, &end, 10);
        if (ah_parse_number(buf, &sw->from) || ah_parse_number(c1 + 1, &sw->to))
            return ah_usage_error(co->cmd, "--tank-pressure '%s': FROM and TO must be numbers (Pa)",
                                  v);
        if (end == c2 + 1 || *end != '\0' || errno == ERANGE || n < 1 || n > MAX_POINTS)
            return ah_usage_error(co->cmd,
                                  "--tank-pressure '%s': N must be a whole number from 1 to %d", v,
                                  MAX_POINTS);
        sw->n = n;
    }
    if (!(sw->from > 0.0 && sw->to > 0.0))
        return ah_usage_error(co->cmd, "--tank-pressure '%s': pressures must be positive (Pa)", v);
    sw->given = 1;
    return 1;
}

/* CSV text field: quoted when it holds a separator, a quote or a line break (RFC 4180). */
static void csv_text(const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        fputs(s, stdout);
        return;
    }
    fputc('"', stdout);
    for (; *s; s++) {
        if (*s == '"') fputc('"', stdout);
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, stdout);
    }
    fputc('"', stdout);
}

static void csv_num(double x)
{
    fputc(',', stdout);
    if (isfinite(x)) printf("%.12g", x);
}

int ah_cmd_map(int argc, char **argv)
{
    cycle_opts co;
    pressure_sweep sw = {0, 0.0, 0.0, 0};
    opts_init(&co, "airhybrid map", 1);
    int rc = parse_args(&co, argc, argv, map_extra, &sw, NULL);
    if (rc == PARSE_HELP) {
        map_help(stdout);
        return flush_stdout(co.cmd);
    }
    if (rc || (rc = opts_finish(&co))) return rc;
    if (!sw.given)
        return ah_usage_error(co.cmd, "needs --tank-pressure FROM:TO:N (Pa) (%s --help)", co.cmd);
    long ns = settings_count(&co);
    if (ns > MAX_SETTINGS || ns * sw.n > MAX_ROWS)
        return ah_usage_error(co.cmd,
                              "%ld settings x %ld pressures is too many rows (at most %d "
                              "settings and %ld rows)",
                              ns, sw.n, MAX_SETTINGS, MAX_ROWS);

    const char *merit = merit_key(co.mode);
    if (co.json)
        fputs("[", stdout);
    else
        printf("setting,tank_pressure_Pa,work_J,imep_Pa,tank_mass_kg,fuel_kg,%s,brake_torque_Nm,"
               "note\n",
               merit);
    long ok = 0, range_errors = 0, rows = 0;
    for (long s = 0; s < ns; s++) {
        ah_controls c;
        char name[512];
        setting_controls(&co, s, &c, name, sizeof name);
        for (long k = 0; k < sw.n; k++) {
            double pt =
                sw.n == 1 ? sw.from : sw.from + (sw.to - sw.from) * (double)k / (double)(sw.n - 1);
            if (k == sw.n - 1) pt = sw.to; /* the end exactly as given */
            cycle_result r;
            char err[512] = "";
            ah_status st = evaluate(&co, pt, &c, &r, err, sizeof err);
            if (st == AH_OK)
                ok++;
            else if (st == AH_ERR_RANGE)
                range_errors++;
            if (co.json) {
                json_t *o = json_object();
                json_object_set_new(o, "setting", json_string(name));
                json_object_set_new(o, "tank_pressure_Pa", jnum(pt));
                json_object_set_new(o, "work_J", jnum(st ? NAN : r.cy.work));
                json_object_set_new(o, "imep_Pa", jnum(st ? NAN : r.imep));
                json_object_set_new(o, "tank_mass_kg", jnum(st ? NAN : r.cy.tank_mass));
                json_object_set_new(o, "fuel_kg", jnum(st ? NAN : r.cy.fuel));
                json_object_set_new(o, merit, jnum(st ? NAN : r.merit));
                json_object_set_new(o, "brake_torque_Nm", jnum(st ? NAN : r.brake_torque));
                json_object_set_new(o, "controls", controls_json(&c));
                if (st) json_object_set_new(o, "error", json_string(err));
                fputs(rows ? ",\n  " : "\n  ", stdout);
                json_dumpf(o, stdout, JSON_FLAGS | JSON_COMPACT);
                json_decref(o);
            } else {
                csv_text(name);
                csv_num(pt);
                if (st) {
                    fputs(",,,,,,,", stdout);
                    csv_text(err);
                } else {
                    csv_num(r.cy.work);
                    csv_num(r.imep);
                    csv_num(r.cy.tank_mass);
                    csv_num(r.cy.fuel);
                    csv_num(r.merit);
                    csv_num(r.brake_torque);
                    fputc(',', stdout);
                }
                fputc('\n', stdout);
            }
            rows++;
        }
    }
    if (co.json) fputs(rows ? "\n]\n" : "]\n", stdout);
    if ((rc = flush_stdout(co.cmd))) return rc;
    if (ok > 0) return 0;
    fprintf(stderr, "%s: the %s mode could not run at any of the tank pressures (see the notes)\n",
            co.cmd, ah_mode_name(co.mode));
    return range_errors == rows ? 2 : 1;
}
