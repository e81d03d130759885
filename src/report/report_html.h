/* report_html.h — report.html, the run report's page (report_html.c): the energy balance
 * laid out like the paper's Tables IV and V (with the paper's values beside ours in the
 * comparison), the SAE J1711 charge-balance verdict, every figure embedded, the provenance.
 */
#ifndef AH_REPORT_HTML_H
#define AH_REPORT_HTML_H

#include <stddef.h>

#include "report_run.h"
#include "status.h"

/* Writes dir/report.html for the runs, embedding the figures figs already written into dir
 * (their SVG, as data: URIs) so that the page alone shows everything. */
ah_status ah_report_write_html(const char *dir, const ah_report_run *runs, size_t n_runs,
                               const ah_report_fig *figs, size_t n_figs,
                               const ah_report_provenance *prov, char *err, size_t errsz);

#endif
