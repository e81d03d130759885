/* cli_test_plan.c — the test runner's planner (cli_test.h): the files under the paths, one
 * probe per file (what it holds, what its scenarios compare with), then the entries in path
 * order and the order they run in: summary-only runs of compared files first, then the
 * scenarios others wait for, then the rest; scenarios that wait on each other in a ring get
 * summary-only runs of the files they wait for. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "cli_test.h"
#include "text.h"

/* ---- finding the files ------------------------------------------------------------------- */

typedef struct {
    char **v;
    size_t n, cap;
} strv;

static void strv_push(strv *s, char *x)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 64;
        char **p = realloc(s->v, cap * sizeof *p);
        if (!p) {
            fprintf(stderr, "airhybrid test: out of memory\n");
            exit(2);
        }
        s->v = p;
        s->cap = cap;
    }
    s->v[s->n++] = x;
}

static void push_found(void *ud, char *path)
{
    strv_push(ud, path);
}

static int cmp_path(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int ah_tr_find_files(ah_tr_runner *R, const char *const *paths, int np, const char *cmd)
{
    strv found = {0};
    struct stat st;
    for (int i = 0; i < np; i++) {
        char p[PATH_MAX];
        snprintf(p, sizeof p, "%s", paths[i]);
        size_t n = strlen(p);
        while (n > 1 && p[n - 1] == '/') p[--n] = '\0';
        if (stat(p, &st) != 0) {
            for (size_t k = 0; k < found.n; k++) free(found.v[k]);
            free(found.v);
            return ah_usage_error(cmd, "cannot open '%s': %s", paths[i], strerror(errno));
        }
        if (S_ISDIR(st.st_mode)) ah_cli_walk_lua(p, push_found, &found);
        else strv_push(&found, ah_tr_strdup(p));
    }
    if (found.n > 1) qsort(found.v, found.n, sizeof *found.v, cmp_path);
    R->files = calloc(found.n ? found.n : 1, sizeof *R->files);
    if (!R->files) return ah_usage_error(cmd, "out of memory");
    for (size_t i = 0; i < found.n; i++) {
        char real[PATH_MAX];
        if (!realpath(found.v[i], real)) snprintf(real, sizeof real, "%s", found.v[i]);
        int dup = 0;
        for (size_t k = 0; k < R->nfiles && !dup; k++) dup = strcmp(R->files[k].real, real) == 0;
        if (dup) {
            free(found.v[i]);
            continue;
        }
        R->files[R->nfiles].path = found.v[i];
        memcpy(R->files[R->nfiles].real, real, sizeof real);
        R->nfiles++;
    }
    free(found.v);
    return 0;
}

/* ---- the entries ------------------------------------------------------------------------- */

ah_tr_entry *ah_tr_add_entry(ah_tr_runner *R)
{
    if (R->nentries == R->cap) {
        size_t cap = R->cap ? 2 * R->cap : 64;
        ah_tr_entry *p = realloc(R->entries, cap * sizeof *p);
        if (!p) {
            fprintf(stderr, "airhybrid test: out of memory\n");
            exit(2);
        }
        R->entries = p;
        R->cap = cap;
    }
    ah_tr_entry *e = &R->entries[R->nentries++];
    memset(e, 0, sizeof *e);
    e->file = -1;
    return e;
}

/* ---- phase 1: probe every file ----------------------------------------------------------- */

static int pick_probe(ah_tr_runner *R, ah_tr_job *jb, size_t *target)
{
    if (R->next_probe >= R->nfiles) return 0;
    jb->probe = 1;
    jb->path = R->files[R->next_probe].path;
    jb->index = 0;
    jb->evaluate = 0;
    jb->correct = 0;
    *target = R->next_probe++;
    return 1;
}

static void unpick_probe(ah_tr_runner *R, size_t target)
{
    (void)target; /* probes are picked in order: the last one picked is the one returned */
    R->next_probe--;
}

static void done_probe(ah_tr_runner *R, size_t target, json_t *res, const char *out,
                       double seconds)
{
    ah_tr_file *f = &R->files[target];
    f->seconds = seconds;
    json_t *p = json_object_get(res, "probe");
    if (p) {
        f->probe = json_incref(p);
    } else {
        ah_tr_buf b = {0};
        const char *e = ah_tr_jget_str(res, "error");
        ah_tr_buf_add(&b, e ? e : "the file could not be loaded", strlen(e ? e : "the file could "
                                                                         "not be loaded"));
        if (out && *out) {
            ah_tr_buf_add(&b, "\n", 1);
            ah_tr_buf_add(&b, out, strlen(out));
        }
        f->error = b.p ? b.p : ah_tr_strdup("?");
    }
    json_decref(res);
}

const ah_tr_phase ah_tr_probe_phase = {pick_probe, unpick_probe, done_probe};

/* ---- phase 2: run the scenarios ---------------------------------------------------------- */

/* Is every compared file's summary (or its failure) known? */
static int deps_ready(const ah_tr_runner *R, const ah_tr_entry *e)
{
    size_t i;
    const json_t *d;
    if (!e->deps) return 1;
    json_array_foreach(e->deps, i, d)
    {
        const char *p = ah_tr_jget_str(d, "path");
        if (p && !json_object_get(R->others, p)) return 0;
    }
    return 1;
}

/* Does a test compare with the corrected fuel energy of the file real?  Then its run computes
 * it (the correction's reruns are made only where something reads the figure). */
static int corrected_wanted(const ah_tr_runner *R, const char *real)
{
    for (size_t i = 0; i < R->nentries; i++) {
        const ah_tr_entry *e = &R->entries[i];
        if (e->kind != AH_TR_TEST || !e->deps) continue;
        size_t k;
        const json_t *d;
        json_array_foreach(e->deps, k, d)
        {
            const char *p = ah_tr_jget_str(d, "path");
            if (p && strcmp(p, real) == 0 && json_is_true(json_object_get(d, "corrected")))
                return 1;
        }
    }
    return 0;
}

static int pick_run(ah_tr_runner *R, ah_tr_job *jb, size_t *target)
{
    /* summary-only runs first, then scenarios others wait for, then the rest, in order */
    for (int pass = 0; pass < 3; pass++)
        for (size_t i = 0; i < R->nentries; i++) {
            ah_tr_entry *e = &R->entries[i];
            if (e->state != AH_TR_PENDING || e->kind == AH_TR_REPORT_ONLY) continue;
            if (pass == 0 && e->kind != AH_TR_SUMMARY) continue;
            if (pass == 1 && !e->provides) continue;
            if (e->kind == AH_TR_TEST && !deps_ready(R, e)) continue;
            e->state = AH_TR_RUNNING;
            jb->probe = 0;
            jb->path = e->path;
            jb->index = e->index;
            jb->evaluate = e->kind == AH_TR_TEST && !e->no_expect;
            jb->correct = (e->kind == AH_TR_SUMMARY || e->provides) &&
                          corrected_wanted(R, ah_tr_entry_real(R, e));
            *target = i;
            return 1;
        }
    /* nothing ready: if scenarios wait on each other in a ring, give the files they wait
     * for a summary-only run of their own (those have no dependencies) */
    int waiting = 0, running = 0;
    for (size_t i = 0; i < R->nentries; i++) {
        if (R->entries[i].state == AH_TR_RUNNING) running = 1;
        if (R->entries[i].state == AH_TR_PENDING && R->entries[i].kind == AH_TR_TEST) waiting = 1;
    }
    if (!waiting || running) return 0;
    for (size_t i = 0; i < R->nentries; i++) {
        ah_tr_entry *e = &R->entries[i];
        if (e->state != AH_TR_PENDING || e->kind != AH_TR_TEST) continue;
        size_t k;
        const json_t *d;
        json_array_foreach(e->deps, k, d)
        {
            const char *p = ah_tr_jget_str(d, "path");
            if (!p || json_object_get(R->others, p)) continue;
            int have = 0;
            for (size_t j = 0; j < R->nentries && !have; j++)
                have = R->entries[j].kind == AH_TR_SUMMARY && strcmp(R->entries[j].path, p) == 0;
            if (have) continue;
            ah_tr_entry *s = ah_tr_add_entry(R); /* may move R->entries: restart from the top */
            s->path = ah_tr_strdup(p);
            s->name = ah_tr_strdup(p);
            s->kind = AH_TR_SUMMARY;
            return pick_run(R, jb, target);
        }
    }
    return 0;
}

const char *ah_tr_entry_real(const ah_tr_runner *R, const ah_tr_entry *e)
{
    return e->file >= 0 ? R->files[e->file].real : e->path;
}

static void unpick_run(ah_tr_runner *R, size_t target)
{
    R->entries[target].state = AH_TR_PENDING;
}

static void done_run(ah_tr_runner *R, size_t target, json_t *res, const char *out,
                     double seconds)
{
    ah_tr_entry *e = &R->entries[target];
    e->state = AH_TR_DONE;
    e->seconds = seconds;
    e->result = res;
    e->output = ah_tr_strdup(out);
    const char *err = ah_tr_jget_str(res, "error");
    if (err) e->error = ah_tr_strdup(err);
    /* it loaded and ran: a scenario without expectations is a skip (one that did not load
     * or run is a failure, with the loader's file:line) */
    if (e->no_expect && !err && !json_object_get(res, "skip"))
        json_object_set_new(res, "skip", ah_tr_jstr("it has no expect table"));
    if (e->kind == AH_TR_SUMMARY || e->provides) {
        const char *real = ah_tr_entry_real(R, e);
        if (!json_object_get(R->others, real)) {
            json_t *o = json_object();
            json_t *s = json_object_get(res, "summary");
            const char *skip = ah_tr_jget_str(res, "skip");
            if (s && !err) {
                json_object_set(o, "summary", s);
            } else {
                ah_tr_buf b = {0};
                if (skip) ah_tr_buf_add(&b, "it was skipped: ", 16);
                ah_tr_message_text(skip ? skip : err ? err : "no summary", 0, &b);
                json_object_set_new(o, "error", ah_tr_jstr(b.p));
                free(b.p);
            }
            json_object_set_new(R->others, real, o);
        }
    }
    R->report(R);
}

const ah_tr_phase ah_tr_run_phase = {pick_run, unpick_run, done_run};

/* ---- the plan ---------------------------------------------------------------------------- */

static int matches(const test_opts *to, const char *name, const char *path)
{
    return !to->filter || strstr(name, to->filter) || strstr(path, to->filter);
}

/* Builds the entries from the probes, in file order, and the summary-only runs. */
void ah_tr_plan(ah_tr_runner *R)
{
    const test_opts *to = R->to;
    for (size_t i = 0; i < R->nfiles; i++) {
        ah_tr_file *f = &R->files[i];
        if (f->error) {
            if (!matches(to, f->path, f->path)) continue;
            ah_tr_entry *e = ah_tr_add_entry(R);
            e->file = (int)i;
            e->path = ah_tr_strdup(f->path);
            const char *base = strrchr(f->path, '/');
            e->name = ah_tr_strdup(base ? base + 1 : f->path);
            e->kind = AH_TR_REPORT_ONLY;
            e->state = AH_TR_DONE;
            e->error = ah_tr_strdup(f->error);
            continue;
        }
        const char *kind = ah_tr_jget_str(f->probe, "kind");
        if (!kind || strcmp(kind, "scenarios") != 0) {
            if (to->verbose)
                fprintf(stderr, "airhybrid test: ignored %s: %s\n", f->path,
                        ah_tr_jget_str(f->probe, "reason") ? ah_tr_jget_str(f->probe, "reason") : "?");
            continue;
        }
        const json_t *list = json_object_get(f->probe, "entries");
        size_t n = json_array_size(list);
        for (size_t k = 0; k < n; k++) {
            const json_t *pe = json_array_get(list, k);
            const char *name = ah_tr_jget_str(pe, "name");
            if (!name) name = "?";
            if (!matches(to, name, f->path)) continue;
            ah_tr_entry *e = ah_tr_add_entry(R);
            e->file = (int)i;
            e->path = ah_tr_strdup(f->path);
            e->index = (int)k;
            e->name = ah_tr_strdup(name);
            e->deps = json_object_get(pe, "deps");
            e->provides = n == 1;
            const char *perr = ah_tr_jget_str(pe, "error"), *skip = ah_tr_jget_str(pe, "skip");
            if (perr || skip) {
                e->kind = AH_TR_REPORT_ONLY;
                e->state = AH_TR_DONE;
                e->result = json_object();
                if (perr) e->error = ah_tr_strdup(perr);
                else json_object_set_new(e->result, "skip", ah_tr_jstr(skip));
                e->provides = 0;
            } else {
                /* without expectations it still runs: a misspelt field must fail, not skip */
                e->kind = AH_TR_TEST;
                e->no_expect = json_is_true(json_object_get(pe, "no_expect"));
            }
        }
    }
    /* what the tests compare with: their own runs, summary-only runs, or a known failure */
    size_t ntest = R->nentries;
    for (size_t i = 0; i < ntest; i++) {
        const json_t *deps = R->entries[i].deps;
        if (R->entries[i].kind != AH_TR_TEST || !deps) continue;
        size_t k;
        const json_t *d;
        json_array_foreach(deps, k, d)
        {
            const char *p = ah_tr_jget_str(d, "path");
            if (!p || json_object_get(R->others, p)) continue;
            int have = 0;
            for (size_t j = 0; j < R->nentries && !have; j++) {
                ah_tr_entry *o = &R->entries[j];
                if (o->kind == AH_TR_SUMMARY && strcmp(o->path, p) == 0) have = 1;
                if (o->kind == AH_TR_TEST && o->provides && strcmp(ah_tr_entry_real(R, o), p) == 0)
                    have = 1;
            }
            for (size_t j = 0; j < R->nfiles && !have; j++) {
                ah_tr_file *f = &R->files[j];
                if (strcmp(f->real, p) != 0) continue;
                /* a file found and probed: tell why it cannot give a summary, if so */
                const json_t *list = f->probe ? json_object_get(f->probe, "entries") : NULL;
                if (f->error || json_array_size(list) != 1) {
                    char msg[512];
                    if (f->error)
                        snprintf(msg, sizeof msg, "%s did not load", f->path);
                    else
                        snprintf(msg, sizeof msg, "%s holds %zu scenarios, not one", f->path,
                                 json_array_size(list));
                    json_t *o = json_object();
                    json_object_set_new(o, "error", ah_tr_jstr(msg));
                    json_object_set_new(R->others, p, o);
                    have = 1;
                }
            }
            if (have) continue;
            ah_tr_entry *s = ah_tr_add_entry(R);
            s->path = ah_tr_strdup(p);
            s->name = ah_tr_strdup(p);
            s->kind = AH_TR_SUMMARY;
        }
    }
}

