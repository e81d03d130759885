/* cli_pv.c — `airhybrid pv MODE [options] --out FILE`: the P-V diagram of a mode's ideal
 * cycle (paper Figures 2-6), one or several valve settings on one diagram.
 *
 * The options are those of `cycle` and `map` (cli_engine.c), comma lists included; the
 * diagram is built by report_figures.c from the cycles' state points and process kinds.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_engine.h"
#include "report.h"
#include "report_figures.h"

typedef struct {
    const char *out;
    int log;
    int reference;
} pv_opts;

static int pv_extra(void *ctx, ah_cycle_opts *co, const ah_args *a)
{
    pv_opts *po = ctx;
    (void)co;
    switch (a->opt->id) {
    case AH_O_OUT: po->out = a->value; return 1;
    case AH_O_LOG: po->log = 1; return 1;
    case AH_O_REFERENCE: po->reference = 1; return 1;
    default: return 0;
    }
}

/* The title's name of the mode and the paper's figure of it. */
static const char *pv_name(ah_mode m)
{
    switch (m) {
    case AH_MODE_MOTOR:
        return "Pneumatic motor (paper Figure 2)";
    case AH_MODE_PUMP:
        return "Pneumatic pump (paper Figures 3-4)";
    case AH_MODE_SUPERCHARGE:
        return "Pneumatic supercharging (paper Figure 5)";
    case AH_MODE_UNDERCHARGE:
        return "Undercharging (paper Figure 6)";
    case AH_MODE_CONVENTIONAL:
        return "Conventional combustion";
    case AH_MODE_CUTOFF:
        return "Overrun fuel cut-off";
    default:
        return ah_mode_name(m);
    }
}

/* The legend of setting s in the units the diagram is drawn in: a valve event's volume in
 * cm^3 as the volume axis (or the crank angle as given), a pressure in MPa as the pressure
 * axis, a fuel mass in mg: "charging-close 250 cm³".  stdout keeps the SI setting name. */
static void legend_text(const ah_cycle_opts *co, long s, char *out, size_t sz)
{
    long stride = ah_cycle_opts_settings(co);
    out[0] = '\0';
    for (int i = 0; i < co->n_given; i++) {
        int k = co->order[i];
        const ah_control_arg *a = &co->ctl[k];
        const ah_control_def *d = &ah_control_defs[k];
        stride /= a->n;
        int j = (int)((s / stride) % a->n);
        size_t used = strlen(out);
        const char *sep = used ? ", " : "";
        if (a->given == 2)
            snprintf(out + used, sz - used, "%s%s %.6g°", sep, d->opt, a->v[j]);
        else if (d->valve)
            snprintf(out + used, sz - used, "%s%s %.4g cm³", sep, d->opt, a->x[j] * 1e6);
        else if (strcmp(d->unit, "Pa") == 0)
            snprintf(out + used, sz - used, "%s%s %.4g MPa", sep, d->opt, a->x[j] * 1e-6);
        else if (strcmp(d->unit, "kg") == 0)
            snprintf(out + used, sz - used, "%s%s %.4g mg", sep, d->opt, a->x[j] * 1e6);
        else
            snprintf(out + used, sz - used, "%s%s %.6g %s", sep, d->opt, a->x[j], d->unit);
    }
    if (!out[0]) snprintf(out, sz, "default");
}

static void pv_help(FILE *f)
{
    char list[128];
    ah_cli_mode_list(list, sizeof list);
    fprintf(f,
            "usage: airhybrid pv MODE [options] --out FILE\n\n"
            "Draws the P-V diagram of one ideal cycle of MODE (paper Figures 2-6): the state\n"
            "points, numbered as in the paper, joined by the processes between them\n"
            "(isentropes p V^gamma = const as curves, isobars and isochores as straight\n"
            "lines), so that the enclosed area is the cycle work.  Any valve or load option\n"
            "may be a comma list: one cycle per value (every combination of the lists, at most\n"
            "%d) on the same diagram.  Examples:\n"
            "  Figure 2: airhybrid pv motor --charging-close 2.5e-4,4e-4,1e-3 --out fig2.png\n"
            "  Figure 3: airhybrid pv pump --tank-pressure 1e6 --intake-close 2.2222e-3,1.6e-3 "
            "--out fig3.svg\n"
            "  Figure 5: airhybrid pv supercharge --charging-open 3e-4 --reference --log "
            "--out fig5.png\n\n"
            "Modes: %s\n\n"
            "  --out FILE                 the figure: .svg, .png or .pdf (required)\n"
            "  --log                      log-log axes.  The four-stroke gas exchange passes\n"
            "                             through V = 0 (points 7' and 8': the model expels\n"
            "                             the burned gas whole), which log axes cannot show:\n"
            "                             those points are left out and the title says so\n"
            "  --reference                supercharge, undercharge: also draw the atmospheric\n"
            "                             cycle (conventional, wide open), the solid line of\n"
            "                             Figures 5 and 6\n\n"
            "Exit status: 0 written; 1 a cycle cannot run there (unreachable, peak-pressure\n"
            "limit) or the file could not be written; 2 a bad command line.\n\n",
            AH_REPORT_PV_MAX_CURVES, list);
    ah_cycle_opts_help(f, 1, 0); /* a figure: no --json */
}

/* The command line into co and po, checked against what a diagram can show, the PLplot
 * build and the output file: -1 to go on, or the exit status. */
static int pv_parse(ah_cycle_opts *co, pv_opts *po, int argc, char **argv)
{
    ah_cycle_opts_init(co, "airhybrid pv", AH_CMD_PV);
    int rc = ah_cycle_opts_parse(co, argc, argv, pv_extra, po);
    if (rc == AH_PARSE_HELP) {
        pv_help(stdout);
        return ah_cli_flush_stdout(co->cmd);
    }
    if (rc || (rc = ah_cycle_opts_finish(co))) return rc;
    if (co->json)
        return ah_usage_error(co->cmd, "--json: pv draws a figure; `airhybrid cycle MODE --json` "
                                       "gives the state points as numbers");
    if (!po->out) return ah_usage_error(co->cmd, "needs --out FILE (.svg, .png or .pdf)");
    int four = co->mode == AH_MODE_SUPERCHARGE || co->mode == AH_MODE_UNDERCHARGE;
    if (po->reference && !four)
        return ah_usage_error(co->cmd,
                              "--reference draws the atmospheric cycle beside a supercharged or "
                              "undercharged one, not beside the %s mode",
                              ah_mode_name(co->mode));
    /* with no valve event the mode exchanges no air with the tank: its cycle is the
     * atmospheric one, and the diagram would show one curve twice */
    int event = co->mode == AH_MODE_SUPERCHARGE ? AH_CTL_CHARGING_OPEN : AH_CTL_CHARGING_CLOSE;
    if (po->reference && four && !co->ctl[event].given)
        return ah_usage_error(co->cmd,
                              "--reference: without --%s the %s cycle exchanges no air with the "
                              "tank and is the atmospheric cycle itself; give --%s (e.g. %s)",
                              ah_control_defs[event].opt, ah_mode_name(co->mode),
                              ah_control_defs[event].opt,
                              co->mode == AH_MODE_SUPERCHARGE ? "--charging-open 3e-4"
                                                              : "--charging-close 2.4e-4");
    long ns = ah_cycle_opts_settings(co);
    if (ns + po->reference > AH_REPORT_PV_MAX_CURVES)
        return ah_usage_error(co->cmd, "%ld cycles on one diagram is too many to read (at most %d)",
                              ns + po->reference, AH_REPORT_PV_MAX_CURVES);
    if (!ah_report_available())
        return ah_usage_error(co->cmd, "this airhybrid was built without PLplot (AH_PLOT=OFF)");

    char err[1024] = "";
    if (ah_out_check_writable(po->out, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", co->cmd, err);
        return 1;
    }
    return -1;
}

#ifdef AH_HAVE_PLOT
/* The cycles evaluated (the atmospheric reference first, with --reference) and drawn into
 * po->out, their work and peak pressure listed on stdout: the exit status. */
static int pv_draw(const ah_cycle_opts *co, const pv_opts *po)
{
    long ns = ah_cycle_opts_settings(co);
    char err[1024] = "";
    ah_cycle_result *res = calloc(AH_REPORT_PV_MAX_CURVES, sizeof *res);
    char(*label)[512] = calloc(AH_REPORT_PV_MAX_CURVES, sizeof *label);
    char(*legend)[512] = calloc(AH_REPORT_PV_MAX_CURVES, sizeof *legend);
    ah_report_pv_curve curves[AH_REPORT_PV_MAX_CURVES];
    if (!res || !label || !legend) {
        free(res);
        free(label);
        free(legend);
        fprintf(stderr, "%s: out of memory\n", co->cmd);
        return 1;
    }
    size_t n = 0;
    ah_status st = AH_OK;
    const char *failed = "the atmospheric reference"; /* the cycle that could not run */
    if (po->reference) {
        ah_controls c;
        ah_controls_default(&c);
        ah_reservoir none = {co->eo.tank_pressure, co->eo.tank_temperature};
        st = ah_cycle_eval(&co->eo.engine, AH_MODE_CONVENTIONAL, none, &c, &res[0].cy, err,
                           sizeof err);
        snprintf(label[0], sizeof label[0], "atmospheric (conventional, wide open)");
        curves[n++] = (ah_report_pv_curve){&res[0].cy, label[0], NULL, 1};
    }
    for (long s = 0; s < ns && !st; s++) {
        ah_controls c;
        ah_cycle_opts_setting(co, s, &c, label[n], sizeof label[n]);
        st = ah_cycle_opts_evaluate(co, co->eo.tank_pressure, &c, &res[n], err, sizeof err);
        if (st) {
            failed = label[n];
            break;
        }
        curves[n] = (ah_report_pv_curve){&res[n].cy, label[n], legend[n], 0};
        legend_text(co, s, legend[n], sizeof legend[n]);
        n++;
    }
    if (st) {
        fprintf(stderr, "%s: %s (%s): %s\n", co->cmd, ah_mode_name(co->mode), failed, err);
        free(res);
        free(label);
        free(legend);
        return ah_cli_status_exit(st);
    }
    char title[AH_PLOT_MAX_TEXT + 1];
    int tank = co->mode != AH_MODE_CONVENTIONAL && co->mode != AH_MODE_CUTOFF;
    if (tank)
        snprintf(title, sizeof title, "%s, p_t = %.4g MPa", pv_name(co->mode),
                 co->eo.tank_pressure * 1e-6);
    else
        snprintf(title, sizeof title, "%s", pv_name(co->mode));
    ah_report_pv pv;
    st = ah_report_pv_build(&pv, curves, n, po->log, title, err, sizeof err);
    if (!st) st = ah_report_plot(&pv.fig, po->out, err, sizeof err);
    if (!st) {
        printf("%s: %zu cycle%s of the %s mode drawn%s\n", po->out, n, n == 1 ? "" : "s",
               ah_mode_name(co->mode), pv.dropped_zero ? " (V = 0 points left out)" : "");
        for (size_t k = 0; k < n; k++)
            printf("  %-40s work %10.3f J, peak %.4g MPa\n", curves[k].label, curves[k].cy->work,
                   curves[k].cy->peak_pressure * 1e-6);
    }
    ah_report_pv_free(&pv);
    free(res);
    free(label);
    free(legend);
    if (st) {
        fprintf(stderr, "%s: %s\n", co->cmd, err);
        return st == AH_ERR_RANGE ? 2 : 1;
    }
    return ah_cli_flush_stdout(co->cmd);
}
#endif

int ah_cmd_pv(int argc, char **argv)
{
    ah_cycle_opts co;
    pv_opts po = {NULL, 0, 0};
    int rc = pv_parse(&co, &po, argc, argv);
    if (rc >= 0) return rc;
#ifdef AH_HAVE_PLOT
    return pv_draw(&co, &po);
#else
    return 1;
#endif
}
