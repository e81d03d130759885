/* cli_test_junit.c — the test runner's JUnit XML (cli_test.h): a testsuite per scenario, a
 * testcase per expectation, a scenario that did not load or run an <error>, its captured
 * output as <system-out>.  Every text goes through ah_tr_put_xml, so only characters XML 1.0
 * allows reach the file (whatever bytes a scenario prints), and the file is written
 * atomically (report.h's ah_out). */
#include <string.h>

#include "cli_test.h"
#include "report.h"

static void junit_case(FILE *f, const char *suite, const char *name, const char *tag,
                       const char *msg)
{
    fputs("    <testcase classname=\"", f);
    ah_tr_put_xml(f, suite);
    fputs("\" name=\"", f);
    ah_tr_put_xml(f, name);
    if (!tag) {
        fputs("\"/>\n", f);
        return;
    }
    fprintf(f, "\">\n      <%s message=\"", tag);
    const char *nl = strchr(msg, '\n');
    char first[512];
    snprintf(first, sizeof first, "%.*s", (int)(nl ? (size_t)(nl - msg) : strlen(msg)), msg);
    ah_tr_put_xml(f, first);
    if (strcmp(tag, "skipped") == 0) {
        fputs("\"/>\n    </testcase>\n", f);
        return;
    }
    fputs("\">", f);
    ah_tr_put_xml(f, msg);
    fprintf(f, "</%s>\n    </testcase>\n", tag);
}

int ah_tr_write_junit(const ah_tr_runner *R, const ah_tr_counts *c, double seconds, char *err,
                      size_t errsz)
{
    ah_out o;
    if (ah_out_open(&o, R->to->junit, err, errsz)) return -1;
    FILE *f = o.f;
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    int errors = 0;
    for (size_t i = 0; i < R->nentries; i++)
        errors += R->entries[i].kind != AH_TR_SUMMARY && R->entries[i].error != NULL;
    fprintf(f, "<testsuites name=\"airhybrid test\" tests=\"%d\" failures=\"%d\" "
               "errors=\"%d\" skipped=\"%d\" time=\"%.3f\">\n",
            c->passed + c->failed + c->skipped, c->failed - errors, errors, c->skipped, seconds);
    for (size_t i = 0; i < R->nentries; i++) {
        const ah_tr_entry *e = &R->entries[i];
        if (e->kind == AH_TR_SUMMARY) continue;
        const json_t *rs = e->result ? json_object_get(e->result, "results") : NULL;
        const char *skip = e->result ? ah_tr_jget_str(e->result, "skip") : NULL;
        int n = 0, nf = 0, ns = 0;
        size_t k;
        const json_t *r;
        if (e->error) n = nf = 1;
        else if (skip) n = ns = 1;
        else
            json_array_foreach(rs, k, r)
            {
                const char *st = ah_tr_jget_str(r, "status");
                n++;
                if (st && strcmp(st, "fail") == 0) nf++;
                if (st && strcmp(st, "skip") == 0) ns++;
            }
        fputs("  <testsuite name=\"", f);
        ah_tr_put_xml(f, e->name);
        fputs("\" file=\"", f);
        ah_tr_put_xml(f, e->path);
        fprintf(f, "\" tests=\"%d\" failures=\"%d\" errors=\"%d\" skipped=\"%d\" "
                   "time=\"%.3f\">\n",
                n, e->error ? 0 : nf, e->error ? 1 : 0, ns, e->seconds);
        if (e->error) {
            ah_tr_buf m = {0};
            ah_tr_message_text(e->error, 1, &m);
            junit_case(f, e->name, "run", "error", m.p);
            free(m.p);
        } else if (skip) {
            junit_case(f, e->name, "scenario", "skipped", skip);
        } else {
            json_array_foreach(rs, k, r)
            {
                const char *st = ah_tr_jget_str(r, "status"), *text = ah_tr_jget_str(r, "text");
                const char *nm = ah_tr_jget_str(r, "name"), *detail = ah_tr_jget_str(r, "detail");
                int pass = st && strcmp(st, "pass") == 0;
                int sk = st && strcmp(st, "skip") == 0;
                ah_tr_buf m = {0};
                ah_tr_buf_add(&m, text ? text : "?", strlen(text ? text : "?"));
                if (detail) {
                    ah_tr_buf_add(&m, "\nwhy: ", 6);
                    ah_tr_buf_add(&m, detail, strlen(detail));
                }
                junit_case(f, e->name, nm ? nm : "?", pass ? NULL : sk ? "skipped" : "failure",
                           m.p);
                free(m.p);
            }
        }
        if (e->output && *e->output) {
            fputs("    <system-out>", f);
            ah_tr_put_xml(f, e->output);
            fputs("</system-out>\n", f);
        }
        fputs("  </testsuite>\n", f);
    }
    fputs("</testsuites>\n", f);
    return ah_out_commit(&o, err, errsz) ? -1 : 0;
}

