/* cli_cycle.c — `airhybrid cycle` (one ideal cycle of a mode: state points, per-process
 * ledger and results) and `airhybrid map` (a mode's characteristics against tank pressure,
 * as CSV or JSON, and with --plot as a figure).
 *
 * Both commands read the option set of cli_engine.c (engine and tank, valve events as
 * cylinder volumes or crank angles, engine speed for friction eq 51, comma lists of
 * settings); this file only formats what it evaluates.
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "cli_engine.h"
#include "report.h"
#include "report_figures.h"

#define MAX_SETTINGS 256     /* combinations of the lists (map) */
#define MAX_POINTS 100000    /* tank pressures per setting (map) */
#define MAX_ROWS 1000000L    /* settings x points */
#define MAX_PLOT_SETTINGS 12 /* curves on one --plot figure */

/* ---- output ---------------------------------------------------------------------------- */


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

static void print_controls(const ah_cycle_opts *co, const ah_controls *c)
{
    const ah_engine *e = &co->eo.engine;
    int any = 0;
    for (int k = 0; k < AH_CTL_COUNT; k++) {
        const ah_control_def *d = &ah_control_defs[k];
        double x = *(const double *)((const char *)c + d->off);
        if (isnan(x)) continue;
        if (!any) printf("controls (the others at the mode's defaults):\n");
        any = 1;
        printf("  %-24s %.6g %s", d->field, x, d->unit);
        ah_stroke s;
        if (d->valve && ah_event_stroke(k, co->mode, &s))
            printf("  (crank angle %.2f deg)", ah_event_angle(e, co->rod_ratio, &s, x));
        printf("\n");
    }
    if (!any) printf("controls: the mode's defaults (%s)\n", ah_cli_mode_defaults(co->mode));
}

static void print_cycle_table(const ah_cycle_opts *co, const ah_controls *c,
                              const ah_cycle_result *r)
{
    const ah_engine *e = &co->eo.engine;
    const ah_cycle *cy = &r->cy;
    printf("%s cycle: %s, %d revolution%s per cycle\n", ah_mode_name(co->mode),
           ah_cli_mode_title(co->mode), cy->revolutions, cy->revolutions == 1 ? "" : "s");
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
               p->p * 1e-6, p->V * 1e6, p->T, p->m * 1e3, proc, ah_proc_kind_name(pr->kind),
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
    for (int k = 0; k < AH_CTL_COUNT; k++) {
        double x = *(const double *)((const char *)c + ah_control_defs[k].off);
        if (!isnan(x)) json_object_set_new(o, ah_control_defs[k].json, jnum(x));
    }
    return o;
}

static json_t *cycle_json(const ah_cycle_opts *co, const ah_controls *c, const ah_cycle_result *r)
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
    json_object_set_new(o, ah_cycle_merit_key(co->mode), jnum(r->merit));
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
        json_object_set_new(jr, "kind", json_string(ah_proc_kind_name(pr->kind)));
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

static void cycle_help(FILE *f)
{
    char list[128];
    ah_cli_mode_list(list, sizeof list);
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
    ah_cycle_opts_help(f, 0, 1);
}

static void map_help(FILE *f)
{
    char list[128];
    ah_cli_mode_list(list, sizeof list);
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
            "  --tank-temperature K       T_t (K, default 300)\n"
            "  --plot FILE                also draw the characteristic (xi, zeta or eta) and the\n"
            "                             IMEP against tank pressure, one curve per setting (at\n"
            "                             most %d): .svg, .png or .pdf\n",
            list, MAX_POINTS, MAX_PLOT_SETTINGS);
    ah_cycle_opts_help(f, 1, 1);
}

/* ---- airhybrid cycle ------------------------------------------------------------------- */

int ah_cmd_cycle(int argc, char **argv)
{
    ah_cycle_opts co;
    ah_cycle_opts_init(&co, "airhybrid cycle", AH_CMD_CYCLE);
    int rc = ah_cycle_opts_parse(&co, argc, argv, NULL, NULL);
    if (rc == AH_PARSE_HELP) {
        cycle_help(stdout);
        return ah_cli_flush_stdout(co.cmd);
    }
    if (rc || (rc = ah_cycle_opts_finish(&co))) return rc;

    ah_controls c;
    ah_cycle_opts_setting(&co, 0, &c, NULL, 0);
    ah_cycle_result r;
    char err[512] = "";
    ah_status st = ah_cycle_opts_evaluate(&co, co.eo.tank_pressure, &c, &r, err, sizeof err);
    if (st) {
        fprintf(stderr, "%s: %s: %s\n", co.cmd, ah_mode_name(co.mode), err);
        return ah_cli_status_exit(st);
    }
    if (co.json) {
        json_t *o = cycle_json(&co, &c, &r);
        json_dumpf(o, stdout, JSON_FLAGS | JSON_INDENT(2));
        fputc('\n', stdout);
        json_decref(o);
    } else {
        print_cycle_table(&co, &c, &r);
    }
    return ah_cli_flush_stdout(co.cmd);
}

/* ---- airhybrid map --------------------------------------------------------------------- */

typedef struct {
    int given;
    double from, to;
    long n;
} pressure_sweep;

typedef struct {
    pressure_sweep sw;
    const char *plot; /* --plot FILE */
} map_args;

/* --tank-pressure FROM:TO:N (or one PA) replaces the shared single tank pressure. */
static int map_extra(void *ctx, ah_cycle_opts *co, const ah_args *a)
{
    map_args *ma = ctx;
    pressure_sweep *sw = &ma->sw;
    if (a->opt->id == AH_O_PLOT) {
        ma->plot = a->value;
        return 1;
    }
    if (a->opt->id != AH_O_TANK_PRESSURE) return 0;
    const char *v = a->value;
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

#ifdef AH_HAVE_PLOT
/* The characteristic of the mode as drawn: the quantity, its unit and the scale from SI. */
static ah_axis merit_axis(ah_mode m)
{
    switch (m) {
    case AH_MODE_MOTOR:
        return (ah_axis){.quantity = "specific work ξ", .unit = "kJ/kg", .scale = 1e-3};
    case AH_MODE_PUMP: /* kg/J to g/kJ */
        return (ah_axis){.quantity = "specific mass ζ", .unit = "g/kJ", .scale = 1e6};
    default:
        return (ah_axis){.quantity = "efficiency η", .unit = "%", .scale = 100.0};
    }
}

/* Series for one setting's curve on panel pa: each run of evaluated points is a line (a
 * lone point a marker), so that the pressures where the mode cannot run stay gaps. */
static int add_curve(ah_panel *pa, ah_series *se, const double *x, const double *y, long n,
                     const char *label, ah_style st)
{
    long i = 0;
    int first = 1;
    while (i < n) {
        while (i < n && !isfinite(y[i]))
            i++;
        long j = i;
        while (j < n && isfinite(y[j]))
            j++;
        if (j > i) {
            if (pa->n_series >= AH_PLOT_MAX_SERIES) return -1;
            ah_series *s = &se[pa->n_series++];
            *s = (ah_series){.kind = j - i >= 2 ? AH_SERIES_LINE : AH_SERIES_POINTS,
                             .label = first ? label : NULL,
                             .style = st,
                             .n = (size_t)(j - i),
                             .x = x + i,
                             .y = y + i};
            if (s->kind == AH_SERIES_POINTS && st.marker == AH_MARKER_NONE)
                s->style.marker = AH_MARKER_DISC;
            first = 0;
        }
        i = j;
    }
    return 0;
}

/* Splits the setting names into what they share ("charging-close=0.00023", for the title)
 * and what tells them apart (the legend): a word of the name is shared when every setting's
 * name has it.  labels[s] is "" when nothing does. */
static void split_names(char (*names)[512], long ns, char (*labels)[512], char *common,
                        size_t commonsz)
{
    common[0] = '\0';
    for (long s = 0; s < ns; s++)
        labels[s][0] = '\0';
    for (long s = 0; s < ns; s++) {
        char buf[512];
        snprintf(buf, sizeof buf, "%s", names[s]);
        char *save = NULL;
        for (char *w = strtok_r(buf, " ", &save); w; w = strtok_r(NULL, " ", &save)) {
            int shared = strcmp(w, "default") != 0;
            for (long o = 0; o < ns && shared; o++) {
                /* a whole word of the other name */
                const char *hit = names[o];
                size_t len = strlen(w);
                int found = 0;
                while (!found && (hit = strstr(hit, w))) {
                    found = (hit == names[o] || hit[-1] == ' ') && (hit[len] == ' ' || !hit[len]);
                    hit++;
                }
                shared = found;
            }
            char *dst = shared ? (s == 0 ? common : NULL) : labels[s];
            size_t dsz = shared ? commonsz : sizeof labels[s];
            if (!dst) continue;
            size_t used = strlen(dst);
            snprintf(dst + used, dsz - used, "%s%s", used ? " " : "", w);
        }
    }
}

/* The --plot figure: the characteristic over the IMEP, sharing the tank-pressure axis. */
static ah_status map_plot(const char *path, ah_mode mode, long ns, long n, const double *pt,
                          const double *merit, const double *imep, char (*names)[512], char *err,
                          size_t errsz)
{
    static const ah_dash dashes[] = {AH_DASH_SOLID,  AH_DASH_LONG,        AH_DASH_SHORT,
                                     AH_DASH_DOT,    AH_DASH_LONG_TIGHT,  AH_DASH_DOT_WIDE,
                                     AH_DASH_TRIPLE, AH_DASH_TRIPLE_TIGHT};
    static const ah_marker marks[] = {
        AH_MARKER_DISC,   AH_MARKER_SQUARE,      AH_MARKER_TRIANGLE,      AH_MARKER_DIAMOND,
        AH_MARKER_CIRCLE, AH_MARKER_OPEN_SQUARE, AH_MARKER_OPEN_TRIANGLE, AH_MARKER_CROSS};
    ah_series *se = calloc(2 * AH_PLOT_MAX_SERIES, sizeof *se);
    if (!se) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", path);
    ah_panel pa[2];
    memset(pa, 0, sizeof pa);
    /* the whole sweep asked for, so that pressures where the mode cannot run show as gaps */
    ah_axis x = {.quantity = "tank pressure", .unit = "MPa", .scale = 1e-6};
    double p0 = pt[0], p1 = pt[n - 1];
    if (fabs(p1 - p0) > 1e-6 * fmax(fabs(p0), fabs(p1))) {
        x.min = fmin(p0, p1) * 1e-6;
        x.max = fmax(p0, p1) * 1e-6;
    }
    pa[0] = (ah_panel){.x = x, .y = merit_axis(mode), .series = se};
    pa[1] = (ah_panel){.x = x,
                       .y = {.quantity = "IMEP", .unit = "bar", .scale = 1e-5},
                       .series = se + AH_PLOT_MAX_SERIES};
    /* the legend (in the right margin, never over a curve) names what differs between the
     * settings; what they share goes into the title */
    char(*labels)[512] = calloc((size_t)ns, sizeof *labels);
    char common[512];
    if (!labels) {
        free(se);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory drawing %s.", path);
    }
    split_names(names, ns, labels, common, sizeof common);
    pa[0].legend = ns > 1 ? AH_LEGEND_OUTSIDE_RIGHT : AH_LEGEND_NONE;
    int bad = 0;
    for (long s = 0; s < ns && !bad; s++) {
        /* one colour per mode; the settings differ by dash and, on short sweeps, marker */
        ah_style st = ah_plot_mode_style(mode);
        st.dash = dashes[s % (long)(sizeof dashes / sizeof dashes[0])];
        st.marker = n <= 25 ? marks[s % (long)(sizeof marks / sizeof marks[0])] : AH_MARKER_NONE;
        st.width = 2.0;
        const char *label = ns > 1 ? (labels[s][0] ? labels[s] : "default") : NULL;
        bad = add_curve(&pa[0], se, pt + s * n, merit + s * n, n, label, st) ||
              add_curve(&pa[1], se + AH_PLOT_MAX_SERIES, pt + s * n, imep + s * n, n, NULL, st);
    }
    if (bad) {
        free(se);
        free(labels);
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: the curves break into more than %d pieces where the mode cannot "
                       "run; plot fewer settings or a narrower pressure range.",
                       path, AH_PLOT_MAX_SERIES);
    }
    char title[AH_PLOT_MAX_TEXT + 1], what[64];
    static const char *const eqs[AH_MODE_COUNT] = {
        [AH_MODE_MOTOR] = "Pneumatic motor (eq 11)",
        [AH_MODE_PUMP] = "Pneumatic pump (eq 20)",
        [AH_MODE_SUPERCHARGE] = "Pneumatic supercharging (eq 42)",
        [AH_MODE_UNDERCHARGE] = "Undercharging (eq 45)",
        [AH_MODE_CONVENTIONAL] = "Conventional combustion (eq 49)",
        [AH_MODE_CUTOFF] = "Overrun fuel cut-off"};
    snprintf(what, sizeof what, "%s", eqs[mode] ? eqs[mode] : ah_mode_name(mode));
    if (common[0])
        snprintf(title, sizeof title, "%s against tank pressure, %.60s", what, common);
    else
        snprintf(title, sizeof title, "%s against tank pressure", what);
    ah_figure f = {.title = title, .panels = pa, .n_panels = 2, .share_x = 1, .height = 700};
    ah_status rc = ah_report_plot(&f, path, err, errsz);
    free(se);
    free(labels);
    return rc;
}
#endif

/* A map run: the options, the sweep, the --plot curves (NAN where the mode cannot run, drawn
 * at the end) and the counts the exit status is made of; the stages of ah_cmd_map fill it in
 * turn. */
typedef struct {
    ah_cycle_opts co;
    map_args ma;
    long ns;                 /* settings: the combinations of the lists */
    double *plot_x, *plot_merit, *plot_imep;
    char (*plot_names)[512];
    long ok, range_errors, rows;
} map_job;

/* The command line into J, checked: -1 to go on, or the exit status. */
static int map_parse(map_job *J, int argc, char **argv)
{
    ah_cycle_opts *co = &J->co;
    ah_cycle_opts_init(co, "airhybrid map", AH_CMD_MAP);
    int rc = ah_cycle_opts_parse(co, argc, argv, map_extra, &J->ma);
    const pressure_sweep *sw = &J->ma.sw;
    if (rc == AH_PARSE_HELP) {
        map_help(stdout);
        return ah_cli_flush_stdout(co->cmd);
    }
    if (rc || (rc = ah_cycle_opts_finish(co))) return rc;
    if (!sw->given)
        return ah_usage_error(co->cmd, "needs --tank-pressure FROM:TO:N (Pa) (%s --help)",
                              co->cmd);
    J->ns = ah_cycle_opts_settings(co);
    if (J->ns > MAX_SETTINGS || J->ns * sw->n > MAX_ROWS)
        return ah_usage_error(co->cmd,
                              "%ld settings x %ld pressures is too many rows (at most %d "
                              "settings and %ld rows)",
                              J->ns, sw->n, MAX_SETTINGS, MAX_ROWS);
    return -1;
}

static void map_plot_free(map_job *J)
{
    free(J->plot_x);
    free(J->plot_merit);
    free(J->plot_imep);
    free(J->plot_names);
    J->plot_x = J->plot_merit = J->plot_imep = NULL;
    J->plot_names = NULL;
}

/* --plot: checks it can be drawn and written, and takes the arrays for the curves.  -1 to go
 * on, or the exit status. */
static int map_plot_open(map_job *J)
{
    const char *cmd = J->co.cmd;
    if (!J->ma.plot) return -1;
    if (J->ns > MAX_PLOT_SETTINGS)
        return ah_usage_error(cmd, "--plot draws at most %d settings; %ld given",
                              MAX_PLOT_SETTINGS, J->ns);
    if (!ah_report_available())
        return ah_usage_error(cmd, "--plot: this airhybrid was built without PLplot");
    char err[1024];
    if (ah_out_check_writable(J->ma.plot, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        return 1;
    }
    size_t cells = (size_t)(J->ns * J->ma.sw.n);
    J->plot_x = malloc(cells * sizeof *J->plot_x);
    J->plot_merit = malloc(cells * sizeof *J->plot_merit);
    J->plot_imep = malloc(cells * sizeof *J->plot_imep);
    J->plot_names = calloc((size_t)J->ns, sizeof *J->plot_names);
    if (!J->plot_x || !J->plot_merit || !J->plot_imep || !J->plot_names) {
        map_plot_free(J);
        fprintf(stderr, "%s: out of memory\n", cmd);
        return 1;
    }
    return -1;
}

/* One row of the output: setting name at tank pressure pt, evaluated (st, r) or not (err). */
static void map_row(const map_job *J, const char *name, double pt, const ah_controls *c,
                    ah_status st, const ah_cycle_result *r, const char *err)
{
    if (J->co.json) {
        json_t *o = json_object();
        json_object_set_new(o, "setting", json_string(name));
        json_object_set_new(o, "tank_pressure_Pa", jnum(pt));
        json_object_set_new(o, "work_J", jnum(st ? NAN : r->cy.work));
        json_object_set_new(o, "imep_Pa", jnum(st ? NAN : r->imep));
        json_object_set_new(o, "tank_mass_kg", jnum(st ? NAN : r->cy.tank_mass));
        json_object_set_new(o, "fuel_kg", jnum(st ? NAN : r->cy.fuel));
        json_object_set_new(o, ah_cycle_merit_key(J->co.mode), jnum(st ? NAN : r->merit));
        json_object_set_new(o, "brake_torque_Nm", jnum(st ? NAN : r->brake_torque));
        json_object_set_new(o, "controls", controls_json(c));
        if (st) json_object_set_new(o, "error", json_string(err));
        fputs(J->rows ? ",\n  " : "\n  ", stdout);
        json_dumpf(o, stdout, JSON_FLAGS | JSON_COMPACT);
        json_decref(o);
        return;
    }
    csv_text(name);
    csv_num(pt);
    if (st) {
        fputs(",,,,,,,", stdout);
        csv_text(err);
    } else {
        csv_num(r->cy.work);
        csv_num(r->imep);
        csv_num(r->cy.tank_mass);
        csv_num(r->cy.fuel);
        csv_num(r->merit);
        csv_num(r->brake_torque);
        fputc(',', stdout);
    }
    fputc('\n', stdout);
}

/* Every setting at every tank pressure of the sweep, as CSV or a JSON array on stdout; the
 * --plot curves kept. */
static void map_sweep(map_job *J)
{
    const ah_cycle_opts *co = &J->co;
    const pressure_sweep sw = J->ma.sw;
    if (co->json)
        fputs("[", stdout);
    else
        printf("setting,tank_pressure_Pa,work_J,imep_Pa,tank_mass_kg,fuel_kg,%s,brake_torque_Nm,"
               "note\n",
               ah_cycle_merit_key(co->mode));
    for (long s = 0; s < J->ns; s++) {
        ah_controls c;
        char name[512];
        ah_cycle_opts_setting(co, s, &c, name, sizeof name);
        if (J->plot_names) snprintf(J->plot_names[s], sizeof J->plot_names[s], "%s", name);
        for (long k = 0; k < sw.n; k++) {
            double pt =
                sw.n == 1 ? sw.from : sw.from + (sw.to - sw.from) * (double)k / (double)(sw.n - 1);
            if (k == sw.n - 1) pt = sw.to; /* the end exactly as given */
            ah_cycle_result r;
            char err[512] = "";
            ah_status st = ah_cycle_opts_evaluate(co, pt, &c, &r, err, sizeof err);
            if (st == AH_OK)
                J->ok++;
            else if (st == AH_ERR_RANGE)
                J->range_errors++;
            if (J->plot_x) {
                J->plot_x[s * sw.n + k] = pt;
                J->plot_merit[s * sw.n + k] = st ? NAN : r.merit;
                J->plot_imep[s * sw.n + k] = st ? NAN : r.imep;
            }
            map_row(J, name, pt, &c, st, &r, err);
            J->rows++;
        }
    }
    if (co->json) fputs(J->rows ? "\n]\n" : "]\n", stdout);
}

/* After the sweep: stdout flushed, the figure drawn; the exit status (2 when every point was
 * out of range: the user's inputs). */
static int map_finish(map_job *J)
{
    const char *cmd = J->co.cmd;
    int rc = ah_cli_flush_stdout(cmd);
#ifdef AH_HAVE_PLOT
    if (J->plot_x && J->ok > 0) {
        char err[1024];
        if (map_plot(J->ma.plot, J->co.mode, J->ns, J->ma.sw.n, J->plot_x, J->plot_merit,
                     J->plot_imep, J->plot_names, err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", cmd, err);
            rc = 1;
        }
    }
#endif
    if (rc) return rc;
    if (J->ok > 0) return 0;
    fprintf(stderr, "%s: the %s mode could not run at any of the tank pressures (see the notes)\n",
            cmd, ah_mode_name(J->co.mode));
    return J->range_errors == J->rows ? 2 : 1;
}

int ah_cmd_map(int argc, char **argv)
{
    map_job *J = calloc(1, sizeof *J);
    if (!J) {
        fprintf(stderr, "airhybrid map: out of memory\n");
        return 1;
    }
    int rc = map_parse(J, argc, argv);
    if (rc < 0) rc = map_plot_open(J);
    if (rc < 0) {
        map_sweep(J);
        rc = map_finish(J);
    }
    map_plot_free(J);
    free(J);
    return rc;
}
