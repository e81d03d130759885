/* report_html.c — report.html, the run report's page: the energy balance laid out like the
 * paper's Tables IV and V, the SAE J1711 charge-balance verdict and the figures of
 * report_figures.c, with links to the machine-readable files.
 *
 * One self-contained page: the style is inline, nothing is fetched from the network, and
 * every link or image is a plain file name inside the report's directory.  The energy table
 * is the text table of report.c (ah_summary_print / ah_summary_print_compare) turned into
 * HTML cell by cell, so the page and the terminal always show the same numbers.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report.h"
#include "report_figures.h"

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
    if (n == 1)
        ah_summary_print(m, runs[0].sum, runs[0].name);
    else
        ah_summary_print_compare(m, runs[0].sum, runs[0].name, runs[1].sum, runs[1].name);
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

/* ---- figures ------------------------------------------------------------------------------- */

static int listed(const char *const *files, const char *name)
{
    for (; *files; files++)
        if (strcmp(*files, name) == 0) return 1;
    return 0;
}

static void figure(FILE *f, const char *stem, const char *caption)
{
    /* div and p rather than HTML5's figure, so that old browsers and HTML 4 parsers agree */
    fprintf(f, "<div class=\"figure\">\n<a href=\"%s.svg\"><img src=\"%s.png\" alt=\"", stem, stem);
    esc(f, caption);
    fprintf(f, "\"></a>\n<p class=\"caption\">");
    esc(f, caption);
    fprintf(f, " <a href=\"%s.svg\">SVG</a></p>\n</div>\n", stem);
}

ah_status ah_report_write_html(const char *dir, const ah_report_run *runs, size_t n_runs, char *err,
                               size_t errsz)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/report.html", dir);
    const char *const *files = ah_report_files(runs, n_runs);
    ah_out o;
    ah_status rc = ah_out_open(&o, path, err, errsz);
    if (rc) return rc;
    FILE *f = o.f;
    fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>", f);
    if (n_runs == 1) {
        fputs("airhybrid report: ", f);
        esc(f, runs[0].name);
    } else {
        fputs("airhybrid comparison: ", f);
        esc(f, runs[0].name);
        fputs(" and ", f);
        esc(f, runs[1].name);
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
    if (n_runs == 1) {
        fputs("<h1>Run report: ", f);
        esc(f, runs[0].name);
        fputs("</h1>\n", f);
    } else {
        fputs("<h1>Comparison: ", f);
        esc(f, runs[0].name);
        fputs(" and ", f);
        esc(f, runs[1].name);
        fputs("</h1>\n", f);
    }
    fputs("<p>Written by <code>airhybrid run</code> (the simulator of Higelin, Charlet and "
          "Chamaillard's hybrid pneumatic-combustion engine).  Machine-readable results, SI "
          "units: <a href=\"summary.json\">summary.json</a>",
          f);
    for (const char *const *p = files; *p; p++)
        if (strncmp(*p, "timeseries", 10) == 0) {
            fprintf(f, ", <a href=\"%s\">", *p);
            esc(f, *p);
            fputs("</a>", f);
        }
    fputs(" (one row per time step).</p>\n", f);

    fputs("<h2>Energy balance (paper Tables IV and V)</h2>\n", f);
    if (energy_table(f, runs, n_runs)) {
        ah_out_abort(&o);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory writing %s.", path);
    }
    fputs("<h2>Charge balance (SAE J1711)</h2>\n<p>A hybrid's fuel figures compare with a "
          "conventional engine's only when the energy stored in the tank is the same at the "
          "end as at the start: within 1 % of the fuel energy the run counts as "
          "charge-sustaining.</p>\n<ul>\n",
          f);
    for (size_t k = 0; k < n_runs; k++)
        verdict(f, &runs[k]);
    fputs("</ul>\n<h2>Figures</h2>\n<p>Each image links to its SVG.</p>\n", f);

    figure(f, "speed",
           "Figure 7: vehicle speed against the target of the driving cycle (the target is "
           "the wide pale line under the vehicle's).");
    char cap[640];
    snprintf(cap, sizeof cap,
             "%s: the operating mode of every time step under the speed trace; the rows above "
             "the modes mark clutch slip and friction braking (an event shorter than 2 pixels is "
             "widened to 2).",
             n_runs == 2              ? "Figures 8 and 9"
             : runs[0].charging_valve ? "Figure 9"
                                      : "Figure 8");
    figure(f, "modes", cap);
    if (listed(files, "tank.png"))
        figure(f, "tank",
               "Figure 10: air tank pressure; the dashed lines are the tank's limits (below the "
               "lower one it counts as empty, no mode fills it past the upper one).");
    figure(f, "fuel", "Figure 11: fuel mass consumed since the start.");
    for (size_t k = 0; k < n_runs; k++) {
        char stem[200];
        ah_report_file_name(stem, sizeof stem, runs, n_runs, k, "operating_points", NULL);
        double pt = ah_report_envelope_pressure(&runs[k]);
        if (isfinite(pt))
            snprintf(cap, sizeof cap,
                     "Engine operating points of %.100s (one marker per two-pixel cell, by mode) "
                     "over the brake-torque envelopes of the modes it used, computed at the "
                     "run's mean tank pressure %.3g MPa (time average) and its initial tank "
                     "temperature %.0f K; at other tank pressures the pneumatic envelopes move, "
                     "so some points lie outside.  Cut-off steps above the cut-off line cut the "
                     "fuel in part of the cycles only.",
                     runs[k].name, pt * 1e-6, runs[k].tank_temperature);
        else
            snprintf(cap, sizeof cap,
                     "Engine operating points of %.100s (one marker per two-pixel cell, by mode) "
                     "over the brake-torque envelopes of the modes it used (no tank).  Cut-off "
                     "steps above the cut-off line cut the fuel in part of the cycles only.",
                     runs[k].name);
        figure(f, stem, cap);
    }
    fputs("</body>\n</html>\n", f);
    return ah_out_commit(&o, err, errsz);
}
