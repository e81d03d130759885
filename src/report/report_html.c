/* report_html.c — report.html, the run report's page (report_html.h): the energy balance
 * laid out like the paper's Tables IV and V, the paper's values beside ours for its
 * comparison, the SAE J1711 charge-balance verdict, the figures report_run.c lists and the
 * provenance, with links to the machine-readable files.
 *
 * One self-contained page: the style is inline, nothing is fetched from the network, and
 * every figure is embedded as its SVG in a data: URI (a data URI keeps each SVG's glyph and
 * clip ids to itself, which inline <svg> elements would share), so a copied or mailed page
 * shows everything; the links to the CSV, JSON and figure files work beside the directory.
 * The energy table is the text table of report.c (ah_summary_print /
 * ah_summary_print_compare) turned into HTML cell by cell, so the page and the terminal
 * always show the same numbers.
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report_html.h"

#include "report.h"
#include "text.h"

static void esc(FILE *f, const char *s)
{
    for (; s && *s; s++) {
        switch (*s) {
        case '&':
            fputs("&amp;", f);
            break;
        case '<':
            fputs("&lt;", f);
            break;
        case '>':
            fputs("&gt;", f);
            break;
        case '"':
            fputs("&quot;", f);
            break;
        default:
            fputc(*s, f);
        }
    }
}

/* ---- the energy table --------------------------------------------------------------------- */

#define MAX_CELLS 8

/* Splits a table line at runs of two or more spaces (single spaces stay inside a cell:
 * "21.3 MJ", "2.00 / 2.24").  A line that starts with more padding than the row indent has
 * an empty first cell (the header of the side-by-side table). */
static int split_cells(char *line, char **cell, int max)
{
    int n = 0;
    char *p = line;
    if (p[0] == ' ' && p[1] == ' ') p += 2;
    if (*p == ' ') cell[n++] = p + strlen(p); /* "" */
    while (*p && n < max) {
        while (*p == ' ')
            p++;
        if (!*p) break;
        cell[n++] = p;
        char *q = strstr(p, "  ");
        if (!q) break;
        *q = '\0';
        p = q + 2;
    }
    return n;
}

/* The text table as an HTML table: indented lines are rows, the others section headings;
 * the lines after the last row (the fuel saving, warnings) become paragraphs. */
static void table_html(FILE *f, char *text)
{
    char *lines[256];
    int n = 0;
    for (char *s = strtok(text, "\n"); s && n < 256; s = strtok(NULL, "\n"))
        lines[n++] = s;
    int last_row = -1, ncol = 1;
    for (int i = 0; i < n; i++) {
        if (strncmp(lines[i], "  ", 2) != 0) continue;
        last_row = i;
        char tmp[512], *cell[MAX_CELLS];
        snprintf(tmp, sizeof tmp, "%s", lines[i]);
        int c = split_cells(tmp, cell, MAX_CELLS);
        if (c > ncol) ncol = c;
    }
    fputs("<table class=\"balance\">\n", f);
    for (int i = 0; i <= last_row; i++) {
        if (strncmp(lines[i], "  ", 2) != 0) {
            fprintf(f, "<tr class=\"section\"><th colspan=\"%d\">", ncol);
            esc(f, lines[i]);
            fputs("</th></tr>\n", f);
            continue;
        }
        char *cell[MAX_CELLS];
        int c = split_cells(lines[i], cell, MAX_CELLS);
        int head = c > 0 && cell[0][0] == '\0';
        fputs(head ? "<tr class=\"head\">" : "<tr>", f);
        for (int k = 0; k < ncol; k++) {
            fputs(head ? "<th>" : "<td>", f);
            if (k < c) esc(f, cell[k]);
            fputs(head ? "</th>" : "</td>", f);
        }
        fputs("</tr>\n", f);
    }
    fputs("</table>\n", f);
    for (int i = last_row + 1; i < n; i++) {
        fputs("<p class=\"note\">", f);
        esc(f, lines[i]);
        fputs("</p>\n", f);
    }
}

static int energy_table(FILE *f, const ah_report_run *runs, size_t n)
{
    char *text = NULL;
    size_t len = 0;
    FILE *m = open_memstream(&text, &len);
    if (!m) return -1;
    if (n == 1) {
        ah_summary_print(m, runs[0].sum, runs[0].name);
    } else if (n == 2) {
        ah_summary_print_compare(m, runs[0].sum, runs[0].name, runs[1].sum, runs[1].name);
    } else {
        const ah_sim_summary *S[AH_REPORT_MAX_RUNS];
        const char *names[AH_REPORT_MAX_RUNS];
        for (size_t k = 0; k < n && k < AH_REPORT_MAX_RUNS; k++) {
            S[k] = runs[k].sum;
            names[k] = runs[k].name;
        }
        ah_summary_print_compare_n(m, S, names, n);
    }
    if (fclose(m) != 0 || !text) {
        free(text);
        return -1;
    }
    table_html(f, text);
    free(text);
    return 0;
}

/* ---- the charge balance ------------------------------------------------------------------ */

static void verdict(FILE *f, const ah_report_run *r)
{
    const ah_sim_summary *s = r->sum;
    fputs("<li><b>", f);
    esc(f, r->name);
    fputs("</b>: ", f);
    if (!s->has_tank) {
        fputs("no air tank (conventional engine): nothing is stored, the fuel energy needs no "
              "correction.</li>\n",
              f);
        return;
    }
    fprintf(f,
            "tank pressure %.3g MPa at the start, %.3g MPa at the end; net tank energy change "
            "%+.3g %% of the fuel energy: ",
            s->tank_initial_pressure * 1e-6, s->tank_final_pressure * 1e-6,
            s->charge_balance * 100.0);
    if (s->charge_sustaining) {
        fputs("<span class=\"ok\">charge-sustaining</span> (within the &plusmn;1 % of SAE J1711), "
              "so the fuel figures stand uncorrected.</li>\n",
              f);
        return;
    }
    fputs("<span class=\"bad\">NOT charge-sustaining</span> (beyond the &plusmn;1 % of SAE "
          "J1711); ",
          f);
    if (isfinite(s->corrected_fuel_energy))
        fprintf(f,
                "the fuel energy corrected to zero net tank energy change by regression over "
                "runs from three initial tank pressures is %.3g MJ (uncorrected %.3g MJ).</li>\n",
                s->corrected_fuel_energy * 1e-6, s->fuel_energy * 1e-6);
    else
        fputs("no corrected figure (the correction runs were skipped or failed).</li>\n", f);
}

/* ---- the paper's values beside ours --------------------------------------------------- */

/* Tables IV and V of the paper, as printed (NAN: the table has no such row). */
typedef struct {
    const char *label, *unit;
    double scale;     /* ours (SI) times scale gives the table's unit */
    size_t offset;    /* the summary field */
    double paper[2];  /* Table IV (conventional), Table V (hybrid) */
} paper_row;

#define SUM_FIELD(f) offsetof(ah_sim_summary, f)
static const paper_row paper_rows[] = {
    {"Total energy consumed", "MJ", 1e-6, SUM_FIELD(fuel_energy), {26.4, 22.4}},
    {"Total mechanical energy provided", "MJ", 1e-6, SUM_FIELD(effective_work), {2.10, 2.10}},
    {"Total braking energy", "kJ", 1e-3, SUM_FIELD(brake_energy), {0.92, NAN}},
    {"Total clutch slipping energy", "kJ", 1e-3, SUM_FIELD(clutch_slip_energy), {4.19, NAN}},
    {"Braking energy recovered", "kJ", 1e-3, SUM_FIELD(recovered_braking_energy), {NAN, 0.46}},
    {"Global driving cycle efficiency", "%", 100.0, SUM_FIELD(efficiency), {7.96, 9.38}},
};

static void cell_num(FILE *f, double x)
{
    if (isfinite(x))
        fprintf(f, "<td>%.3g</td>", x);
    else
        fputs("<td>&ndash;</td>", f);
}

/* The paper's comparison: Table IV and V's values and ours in four columns, as
 * docs/validation.md sets them side by side. */
static void paper_table(FILE *f, const ah_report_run *runs, size_t n)
{
    int col[2] = {-1, -1}; /* run shown as Table IV, as Table V */
    for (size_t k = 0; k < n; k++)
        if (runs[k].paper_table == 4 || runs[k].paper_table == 5)
            col[runs[k].paper_table - 4] = (int)k;
    if (col[0] < 0 && col[1] < 0) return;
    fputs("<h2>Beside the paper (Tables IV and V)</h2>\n<table class=\"balance\">\n"
          "<tr class=\"head\"><th></th><th>unit</th><th>paper, Table IV</th><th>ours, "
          "conventional</th><th>paper, Table V</th><th>ours, hybrid</th></tr>\n",
          f);
    for (size_t i = 0; i < sizeof paper_rows / sizeof paper_rows[0]; i++) {
        const paper_row *r = &paper_rows[i];
        fprintf(f, "<tr><td>%s</td><td>%s</td>", r->label, r->unit);
        for (int t = 0; t < 2; t++) {
            cell_num(f, r->paper[t]);
            double ours = NAN;
            if (col[t] >= 0) {
                const char *base = (const char *)runs[col[t]].sum;
                memcpy(&ours, base + r->offset, sizeof ours);
                ours *= r->scale;
            }
            cell_num(f, ours);
        }
        fputs("</tr>\n", f);
    }
    fputs("</table>\n", f);
    if (col[0] >= 0 && col[1] >= 0) {
        double a = runs[col[0]].sum->fuel_energy, b = runs[col[1]].sum->fuel_energy;
        fprintf(f,
                "<p class=\"note\">Fuel saving: the paper more than 15 %%, ours %.1f %%.  "
                "docs/validation.md explains each difference (the paper's mechanical energy is "
                "less than the wheels of its Table III car need over the NEDC).</p>\n",
                (a - b) / a * 100.0);
    }
}

/* ---- figures ------------------------------------------------------------------------------- */

static const char b64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* The file's bytes as base64 onto f; -1 when it cannot be read. */
static int put_base64_file(FILE *f, const char *path)
{
    FILE *in = fopen(path, "rb");
    if (!in) return -1;
    unsigned char buf[3 * 4096];
    char out[4 * 4096];
    size_t n;
    int bad = 0;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) {
        size_t o = 0;
        for (size_t i = 0; i < n; i += 3) {
            unsigned v = (unsigned)buf[i] << 16;
            if (i + 1 < n) v |= (unsigned)buf[i + 1] << 8;
            if (i + 2 < n) v |= buf[i + 2];
            out[o++] = b64[(v >> 18) & 63];
            out[o++] = b64[(v >> 12) & 63];
            out[o++] = i + 1 < n ? b64[(v >> 6) & 63] : '=';
            out[o++] = i + 2 < n ? b64[v & 63] : '=';
        }
        fwrite(out, 1, o, f);
        if (n < sizeof buf) break; /* the last, short read (sizeof buf is a multiple of 3) */
    }
    bad = ferror(in);
    fclose(in);
    return bad ? -1 : 0;
}

/* The signals figure's caption: the signals chosen (--signals, report.signals) or the first
 * three in column order. */
static void signals_caption(char *cap, size_t sz, const ah_report_run *r, const char *nm)
{
    int logged = r->signal_names ? r->signal_names->n : 0;
    if (r->n_signal_pick > 0)
        snprintf(cap, sz,
                 "Signals the strategy of %s logged (its decision's log field), against the "
                 "end of each step; the %zu chosen (--signals or the scenario's report.signals) "
                 "of %d, in the order given (all are in the time series); gaps are steps that "
                 "logged none.",
                 nm, r->n_signal_pick, logged);
    else
        snprintf(cap, sz,
                 "Signals the strategy of %s logged (its decision's log field), against the "
                 "end of each step; the first %d of %d in column order (all are in the time "
                 "series); gaps are steps that logged none.",
                 nm, logged < 3 ? logged : 3, logged);
}

static void caption(char *cap, size_t sz, const ah_report_fig *fg, const ah_report_run *runs,
                    size_t n_runs)
{
    const ah_report_run *r = &runs[fg->run];
    char nm[128]; /* the run's name cut to 100 characters, on a character boundary */
    ah_utf8_shorten(nm, sizeof nm, r->name, 100);
    switch (fg->kind) {
    case AH_FIG_SPEED:
        snprintf(cap, sz, "Figure 7: vehicle speed against the target of the driving cycle (the "
                          "target is the wide pale line under the vehicle's).");
        return;
    case AH_FIG_MODES:
        snprintf(cap, sz,
                 "%s: the operating mode of every time step under the speed trace; the rows above "
                 "the modes mark clutch slip and friction braking (an event shorter than 2 pixels "
                 "is widened to 2).",
                 n_runs == 2 ? "Figures 8 and 9" : runs[0].charging_valve ? "Figure 9" : "Figure 8");
        return;
    case AH_FIG_TANK:
        snprintf(cap, sz, "Figure 10: air tank pressure; the dashed lines are the tank's limits "
                          "(below the lower one it counts as empty, no mode fills it past the "
                          "upper one).");
        return;
    case AH_FIG_FUEL:
        snprintf(cap, sz, "Figure 11: fuel mass consumed since the start.");
        return;
    case AH_FIG_POINTS:
        if (r->charging_valve)
            snprintf(cap, sz,
                     "Engine operating points of %s (one marker per five-pixel cell, by mode) "
                     "over the brake-torque envelopes of the modes it used.  Each pneumatic "
                     "envelope is the band the mode covers over the tank pressures its points "
                     "were taken at (the range is in the legend), at the initial tank "
                     "temperature %.0f K; the frame holds the points and the combustion "
                     "envelopes, so the far edges of a pneumatic band at high pressure may lie "
                     "outside it.  Cut-off steps above the cut-off line cut the fuel in part of "
                     "the cycles only.",
                     nm, r->tank_temperature);
        else
            snprintf(cap, sz,
                     "Engine operating points of %s (one marker per five-pixel cell, by mode) "
                     "over the brake-torque envelopes of the modes it used (no tank).  Cut-off "
                     "steps above the cut-off line cut the fuel in part of the cycles only.",
                     nm);
        return;
    case AH_FIG_SIGNALS:
        signals_caption(cap, sz, r, nm);
        return;
    case AH_FIG_TANK_STATE:
        snprintf(cap, sz,
                 "The air tank's temperature and its exergy (the closed-system exergy of its "
                 "contents against the dead state of the intake pressure and the ambient "
                 "temperature); the adiabatic tank warms as it fills, so its pressure can rise "
                 "while its exergy falls.");
        return;
    case AH_FIG_ENERGY:
        snprintf(cap, sz,
                 "Energy audit of %s: for each run the fuel energy (left bar) and the sinks of "
                 "the energy balance stacked (right bar): the engine's losses (combustion, "
                 "exhaust, friction), the tank's internal energy change and wall heat, the "
                 "clutch, the driveline, the friction brakes and the road loads; a negative "
                 "term (energy given back) is stacked below zero.  The segments sum to the "
                 "fuel energy to the run's balance residual.",
                 n_runs == 1 ? "the run" : "the runs");
        return;
    case AH_FIG_HISTOGRAM:
        snprintf(cap, sz,
                 "Time spent by %s in each cell of engine speed (250 rpm) and brake torque "
                 "(time-weighted: each step counts its duration), darker is longer; the cells "
                 "and the time with the engine off sum to the cycle's duration.",
                 nm);
        return;
    case AH_FIG_EFFICIENCY_MAP:
        snprintf(cap, sz,
                 "Brake efficiency of the engine in conventional mode (the ideal cycle, eqs "
                 "33-51: brake work over the fuel's heat), contours every 5 %%, up to the "
                 "full-load torque; over it the operating points of %s at which the engine "
                 "burnt fuel, by mode (one marker per five-pixel cell).  Supercharged and "
                 "undercharged points run other cycles than the one mapped.",
                 nm);
        return;
    case AH_FIG_MODES_WINDOW:
        snprintf(cap, sz,
                 "The operating modes of %s over the window %g-%g s (--window): the rows "
                 "with %g s <= t <= %g s.",
                 n_runs == 2                ? "Figures 8 and 9"
                 : runs[0].charging_valve ? "Figure 9"
                                          : "Figure 8",
                 r->window_t0,
                 r->window_t1, r->window_t0, r->window_t1);
        return;
    case AH_FIG_KIND_COUNT:
        break;
    }
    snprintf(cap, sz, "%s", fg->stem);
}

/* One figure: its SVG embedded, the caption, links to the files beside the page. */
static int figure(FILE *f, const char *dir, const char *stem, const char *cap)
{
    char path[4400];
    snprintf(path, sizeof path, "%s/%s.svg", dir, stem);
    /* div and p rather than HTML5's figure, so that old browsers and HTML 4 parsers agree */
    fputs("<div class=\"figure\">\n<img src=\"data:image/svg+xml;base64,", f);
    if (put_base64_file(f, path)) return -1;
    fputs("\" alt=\"", f);
    esc(f, cap);
    fputs("\">\n<p class=\"caption\">", f);
    esc(f, cap);
    fprintf(f, " <a href=\"%s.svg\">SVG</a> <a href=\"%s.png\">PNG</a></p>\n</div>\n", stem, stem);
    return 0;
}

static void provenance(FILE *f, const ah_report_run *runs, size_t n,
                       const ah_report_provenance *p)
{
    fputs("<h2>Provenance</h2>\n<ul class=\"prov\">\n", f);
    if (p && p->version) {
        fputs("<li>airhybrid ", f);
        esc(f, p->version);
        if (p->git_revision) {
            fputs(" (git ", f);
            esc(f, p->git_revision);
            fputs(")", f);
        }
        fputs("</li>\n", f);
    }
    for (size_t k = 0; k < n; k++) {
        fputs("<li>scenario <b>", f);
        esc(f, runs[k].name);
        fputs("</b>", f);
        if (runs[k].scenario_file) {
            fputs(": <code>", f);
            esc(f, runs[k].scenario_file);
            fputs("</code>", f);
        }
        fputs(" (its SHA-256 is in summary.json)</li>\n", f);
    }
    if (p && p->command_line) {
        fputs("<li>command: <code>", f);
        esc(f, p->command_line);
        fputs("</code></li>\n", f);
    }
    if (p && p->date) {
        fputs("<li>written ", f);
        esc(f, p->date);
        fputs("</li>\n", f);
    }
    fputs("</ul>\n", f);
}

/* "a and b", "a, b and c": the runs' names, escaped. */
static void run_names(FILE *f, const ah_report_run *runs, size_t n)
{
    for (size_t k = 0; k < n; k++) {
        if (k) fputs(k + 1 == n ? " and " : ", ", f);
        esc(f, runs[k].name);
    }
}

static void page_head(FILE *f, const ah_report_run *runs, size_t n_runs)
{
    fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>", f);
    if (n_runs == 1) {
        fputs("airhybrid report: ", f);
        esc(f, runs[0].name);
    } else {
        fputs("airhybrid comparison: ", f);
        run_names(f, runs, n_runs);
    }
    fputs("</title>\n<style>\n"
          "body { font-family: sans-serif; max-width: 1080px; margin: 1.5em auto; padding: 0 1em;"
          " color: #111; line-height: 1.4; }\n"
          "table.balance { border-collapse: collapse; font-variant-numeric: tabular-nums; }\n"
          "table.balance td, table.balance th { padding: 1px 12px; text-align: right; }\n"
          "table.balance td:first-child { text-align: left; }\n"
          "table.balance tr.section th { text-align: left; padding-top: 0.7em;"
          " border-bottom: 1px solid #bbb; }\n"
          "table.balance tr.head th { border-bottom: 1px solid #bbb; }\n"
          "table.balance tr:nth-child(even) td { background: #f4f4f4; }\n"
          "div.figure { margin: 1.5em 0; }\n"
          "p.caption { margin-top: 0.3em; font-size: 0.95em; }\n"
          "img { max-width: 100%; height: auto; border: 1px solid #ddd; }\n"
          ".ok { color: #05650d; font-weight: bold; }\n"
          ".bad { color: #a30000; font-weight: bold; }\n"
          "</style>\n</head>\n<body>\n",
          f);
    fputs(n_runs == 1 ? "<h1>Run report: " : "<h1>Comparison: ", f);
    if (n_runs == 1) esc(f, runs[0].name);
    else run_names(f, runs, n_runs);
    fputs("</h1>\n", f);
}

ah_status ah_report_write_html(const char *dir, const ah_report_run *runs, size_t n_runs,
                               const ah_report_fig *figs, size_t n_figs,
                               const ah_report_provenance *prov, char *err, size_t errsz)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/report.html", dir);
    ah_out o;
    ah_status rc = ah_out_open(&o, path, err, errsz);
    if (rc) return rc;
    FILE *f = o.f;
    page_head(f, runs, n_runs);
    fputs("<p>Written by <code>airhybrid run</code> (the simulator of Higelin, Charlet and "
          "Chamaillard's hybrid pneumatic-combustion engine).  Machine-readable results, SI "
          "units, beside this page: <a href=\"summary.json\">summary.json</a>",
          f);
    for (size_t k = 0; k < n_runs; k++) {
        char name[200];
        ah_report_file_name(name, sizeof name, runs, n_runs, k, "timeseries", "csv");
        fprintf(f, ", <a href=\"%s\">", name);
        esc(f, name);
        fputs("</a>", f);
    }
    fputs(" (one row per output step).</p>\n", f);

    fputs("<h2>Energy balance (paper Tables IV and V)</h2>\n", f);
    if (energy_table(f, runs, n_runs)) {
        ah_out_abort(&o);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory writing %s.", path);
    }
    paper_table(f, runs, n_runs);
    fputs("<h2>Charge balance (SAE J1711)</h2>\n<p>A hybrid's fuel figures compare with a "
          "conventional engine's only when the energy stored in the tank is the same at the "
          "end as at the start: within 1 % of the fuel energy the run counts as "
          "charge-sustaining.</p>\n<ul>\n",
          f);
    for (size_t k = 0; k < n_runs; k++)
        verdict(f, &runs[k]);
    fputs("</ul>\n<h2>Figures</h2>\n", f);
    for (size_t i = 0; i < n_figs; i++) {
        char cap[900];
        caption(cap, sizeof cap, &figs[i], runs, n_runs);
        if (figure(f, dir, figs[i].stem, cap)) {
            int e = errno;
            ah_out_abort(&o);
            return ah_errf(AH_ERR_IO, err, errsz, "cannot embed %s/%s.svg in the page: %s.", dir,
                           figs[i].stem, strerror(e));
        }
    }
    provenance(f, runs, n_runs, prov);
    fputs("</body>\n</html>\n", f);
    return ah_out_commit(&o, err, errsz);
}
