/* cli_test.c — `airhybrid test [PATH ...]`: finds the scenario files under the paths, learns
 * what each holds (one forked probe per file), then runs every scenario in its own forked
 * process with its own Lua state (script_test.h), at most -j at a time, scenarios that others
 * compare with first, and prints one line per expectation in path order, whatever the
 * parallelism.  A worker that crashes, hangs past --timeout or fails to load costs its
 * scenario one failure, never the runner.  Results come back through a pipe as JSON; the
 * summaries of compared scenarios reach the workers that need them by fork's copy of memory.
 */
#define _XOPEN_SOURCE 700
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#include "text.h"
#include "cli.h"
#include "cli_options.h"
#include "report.h"
#include "script.h"
#include "script_test.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

static void help(void)
{
    printf("usage: airhybrid test [options] [PATH ...]\n\n"
           "Runs the scenarios under each PATH (a .lua file, or a directory searched\n"
           "recursively for *.lua; default ./scenarios, else the scenarios shipped next to\n"
           "the Lua library) and checks their `expect` tables (docs/scenarios.md).  Files and\n"
           "directories whose names start with '_' or '.' are helpers and are not loaded; a\n"
           "file that returns something other than a scenario table or a list of them is\n"
           "ignored.  Each scenario runs in its own process and Lua state.  Prints one line per\n"
           "expectation (PASS, FAIL or SKIP) in path order, then \"N passed, N failed\".\n"
           "Exit status 0 when every expectation passed, 1 when one failed or no scenario was\n"
           "found, 2 for a bad command line.\n\n");
    ah_args_help(stdout, AH_CMD_TEST);
}

typedef struct {
    ah_script_opts so;
    int jobs;
    const char *filter;
    const char *junit;
    double timeout; /* s */
    int verbose;
    int no_fork;
} test_opts;

/* ---- small helpers ----------------------------------------------------------------------- */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static char *xstrdup(const char *s)
{
    char *d = strdup(s ? s : "");
    if (!d) {
        fprintf(stderr, "airhybrid test: out of memory\n");
        exit(2);
    }
    return d;
}

/* A JSON string even from bytes that are not UTF-8 (file names, Lua messages). */
static json_t *jstr(const char *s)
{
    json_t *j = json_string(s ? s : "");
    if (j) return j;
    char *c = xstrdup(s);
    for (char *p = c; *p; p++)
        if ((unsigned char)*p >= 0x80) *p = '?';
    j = json_string(c);
    free(c);
    return j;
}

static const char *jget_str(const json_t *o, const char *key)
{
    const json_t *v = o ? json_object_get(o, key) : NULL;
    return v && json_is_string(v) ? json_string_value(v) : NULL;
}

typedef struct {
    char *p;
    size_t n, cap;
} buf;

static void buf_add(buf *b, const char *s, size_t n)
{
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n + 1) cap *= 2;
        char *p = realloc(b->p, cap);
        if (!p) {
            fprintf(stderr, "airhybrid test: out of memory\n");
            exit(2);
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = '\0';
}

/* The message without its Lua traceback (kept with --verbose). */
static void message_text(const char *msg, int verbose, buf *out)
{
    const char *tb = msg ? strstr(msg, "\nstack traceback:") : NULL;
    if (!msg) msg = "(no message)";
    size_t n = tb && !verbose ? (size_t)(tb - msg) : strlen(msg);
    buf_add(out, msg, n);
}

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

/* Every *.lua below dir, skipping names that start with '_' or '.'. */
static void walk(const char *dir, strv *out, int depth)
{
    if (depth > 32) return;
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.' || e->d_name[0] == '_') continue;
        size_t n = strlen(dir) + strlen(e->d_name) + 2;
        char *p = malloc(n);
        if (!p) continue;
        snprintf(p, n, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(p, &st) != 0) {
            free(p);
            continue;
        }
        if (S_ISDIR(st.st_mode)) {
            walk(p, out, depth + 1);
            free(p);
        } else if (S_ISREG(st.st_mode) && ah_ends_with(e->d_name, ".lua")) {
            strv_push(out, p);
        } else {
            free(p);
        }
    }
    closedir(d);
}

static int cmp_path(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* ---- what the runner keeps --------------------------------------------------------------- */

typedef struct {
    char *path;          /* as found: the sort key and what messages show */
    char real[PATH_MAX]; /* resolved */
    json_t *probe;       /* the probe's answer, NULL when the file did not load */
    char *error;         /* why the file did not load */
    double seconds;
} tfile;

enum { E_REPORT_ONLY, E_TEST, E_SUMMARY };  /* what an entry needs */
enum { S_PENDING, S_RUNNING, S_DONE };

typedef struct {
    int file;          /* index into files, or -1 for a compared file found nowhere else */
    char *path;        /* the file (for summary-only entries: the resolved path) */
    int index;         /* the scenario in the file */
    char *name;
    int kind;          /* E_* */
    const json_t *deps; /* the probe's deps array (borrowed) */
    int state;
    json_t *result;    /* the worker's answer */
    char *error;       /* load or run failure, worker death */
    char *output;      /* what the worker printed */
    double seconds;
    int provides;      /* 1: a single-scenario file whose summary others compare with */
} tentry;

typedef struct {
    int passed, failed, skipped, scenarios;
} counts;

typedef struct {
    tfile *files;
    size_t nfiles;
    tentry *entries;
    size_t nentries, cap;
    json_t *others; /* resolved path -> {"summary": ...} | {"error": "..."} */
    const test_opts *to;
    size_t next_probe; /* the next file to probe */
    size_t next_print; /* entries before it have been reported, in order */
    counts c;
} runner;

static tentry *add_entry(runner *R)
{
    if (R->nentries == R->cap) {
        size_t cap = R->cap ? 2 * R->cap : 64;
        tentry *p = realloc(R->entries, cap * sizeof *p);
        if (!p) {
            fprintf(stderr, "airhybrid test: out of memory\n");
            exit(2);
        }
        R->entries = p;
        R->cap = cap;
    }
    tentry *e = &R->entries[R->nentries++];
    memset(e, 0, sizeof *e);
    e->file = -1;
    return e;
}

/* ---- the work of one process ------------------------------------------------------------- */

typedef struct {
    int probe;        /* 1: probe the file, 0: run entry `index` */
    const char *path;
    int index;
    int evaluate;
} job;

/* Does the job in a fresh Lua state and returns its answer: a probe {"probe": {...}} or
 * {"error": "..."}; a run, ah_script_test_run's object plus "error" when it failed. */
static json_t *do_job(const job *jb, const json_t *others, const test_opts *to)
{
    char err[8192];
    ah_script *S;
    json_t *res = json_object();
    ah_status rc = ah_script_new(&S, &to->so, err, sizeof err);
    if (rc) {
        json_object_set_new(res, "error", jstr(err));
        return res;
    }
    json_t *out = NULL;
    if (jb->probe) {
        rc = ah_script_test_probe(S, jb->path, &out, err, sizeof err);
        if (rc) json_object_set_new(res, "error", jstr(err));
        else json_object_set_new(res, "probe", out);
    } else {
        rc = ah_script_test_run(S, jb->path, jb->index, others, jb->evaluate, &out, err,
                                sizeof err);
        if (out) json_object_update(res, out);
        json_decref(out);
        if (rc) json_object_set_new(res, "error", jstr(err));
    }
    ah_script_free(S);
    return res;
}

static int write_all(int fd, const char *p, size_t n)
{
    while (n > 0) {
        ssize_t w = write(fd, p, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return -1;
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

/* ---- the pool of forked workers ---------------------------------------------------------- */

typedef struct {
    pid_t pid;
    int res_fd, out_fd; /* -1 once at end of file */
    buf res, out;
    double start;
    int killed;
    int is_probe;
    size_t target; /* file index (probe) or entry index (run) */
} worker;

/* Forks a worker for jb; the child answers on one pipe and prints on the other. */
static int spawn(worker *w, const job *jb, const runner *R)
{
    int rp[2], op[2];
    if (pipe(rp) != 0) return -1;
    if (pipe(op) != 0) {
        close(rp[0]);
        close(rp[1]);
        return -1;
    }
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) {
        close(rp[0]), close(rp[1]), close(op[0]), close(op[1]);
        return -1;
    }
    if (pid == 0) {
        close(rp[0]);
        close(op[0]);
        dup2(op[1], 1);
        dup2(op[1], 2);
        close(op[1]);
        json_t *res = do_job(jb, R->others, R->to);
        char *s = json_dumps(res, JSON_COMPACT | JSON_REAL_PRECISION(17));
        int bad = !s || write_all(rp[1], s, strlen(s)) != 0;
        free(s);
        json_decref(res);
        close(rp[1]);
        fflush(stdout);
        fflush(stderr);
        /* _exit: the parent's atexit handlers and its memory are not the child's to tear
         * down (a leak checker would report the parent's live allocations); the worker's own
         * code is leak-checked by --no-fork runs (ctest scenario_suite_no_fork) */
        _exit(bad ? 3 : 0);
    }
    close(rp[1]);
    close(op[1]);
    memset(w, 0, sizeof *w);
    w->pid = pid;
    w->res_fd = rp[0];
    w->out_fd = op[0];
    w->start = now_s();
    return 0;
}

/* The answer of a finished worker, or an error object saying how it died. */
static json_t *reap(worker *w, const test_opts *to)
{
    int status = 0;
    while (waitpid(w->pid, &status, 0) < 0 && errno == EINTR) {
    }
    json_t *res = NULL;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && w->res.p)
        res = json_loadb(w->res.p, w->res.n, 0, NULL);
    if (res && json_is_object(res)) return res;
    json_decref(res);
    char msg[256];
    if (w->killed)
        snprintf(msg, sizeof msg, "stopped after %g s of wall time (--timeout)", to->timeout);
    else if (WIFSIGNALED(status))
        snprintf(msg, sizeof msg, "the worker process died: signal %d (%s), no result",
                 WTERMSIG(status), strsignal(WTERMSIG(status)));
    else if (WIFEXITED(status))
        snprintf(msg, sizeof msg, "the worker process exited with status %d without a result",
                 WEXITSTATUS(status));
    else
        snprintf(msg, sizeof msg, "the worker process ended without a result");
    res = json_object();
    json_object_set_new(res, "error", jstr(msg));
    json_object_set_new(res, "died", json_true());
    return res;
}

/* Runs the pool until pick() has nothing more and every worker has been reaped.  pick
 * returns 1 and fills the job when one is ready; done() takes each answer (owning it). */
typedef int (*pick_fn)(runner *R, job *jb, size_t *target, int *is_probe);
typedef void (*done_fn)(runner *R, size_t target, int is_probe, json_t *res, const char *out,
                        double seconds);

static void run_pool(runner *R, pick_fn pick, done_fn done)
{
    const test_opts *to = R->to;
    if (to->no_fork) {
        job jb;
        size_t target;
        int is_probe;
        while (pick(R, &jb, &target, &is_probe)) {
            double t0 = now_s();
            json_t *res = do_job(&jb, R->others, to);
            done(R, target, is_probe, res, "", now_s() - t0);
        }
        return;
    }
    int nw = to->jobs;
    worker *ws = calloc((size_t)nw, sizeof *ws);
    int *busy = calloc((size_t)nw, sizeof *busy);
    struct pollfd *pf = calloc((size_t)nw * 2, sizeof *pf);
    int *slot_of = calloc((size_t)nw * 2, sizeof *slot_of); /* poll entry -> 2 slot + fd */
    if (!ws || !busy || !pf || !slot_of) {
        fprintf(stderr, "airhybrid test: out of memory\n");
        exit(2);
    }
    int running = 0;
    for (;;) {
        /* start what is ready; pick is asked again after every finished job */
        while (running < nw) {
            job jb;
            size_t target;
            int is_probe;
            if (!pick(R, &jb, &target, &is_probe)) break;
            int slot = 0;
            while (busy[slot]) slot++;
            if (spawn(&ws[slot], &jb, R) != 0) {
                json_t *res = json_object();
                char msg[256];
                snprintf(msg, sizeof msg, "cannot start a worker process: %s", strerror(errno));
                json_object_set_new(res, "error", jstr(msg));
                done(R, target, is_probe, res, "", 0.0);
                continue;
            }
            ws[slot].is_probe = is_probe;
            ws[slot].target = target;
            busy[slot] = 1;
            running++;
        }
        if (running == 0) break;
        int np = 0;
        for (int s = 0; s < nw; s++) {
            if (!busy[s]) continue;
            if (ws[s].res_fd >= 0) {
                pf[np].fd = ws[s].res_fd;
                pf[np].events = POLLIN;
                slot_of[np++] = 2 * s;
            }
            if (ws[s].out_fd >= 0) {
                pf[np].fd = ws[s].out_fd;
                pf[np].events = POLLIN;
                slot_of[np++] = 2 * s + 1;
            }
        }
        int pr = np ? poll(pf, (nfds_t)np, 200) : 0;
        if (pr < 0 && errno != EINTR) {
            perror("airhybrid test: poll");
            exit(2);
        }
        for (int k = 0; pr > 0 && k < np; k++) {
            if (!(pf[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            worker *w = &ws[slot_of[k] / 2];
            int is_out = slot_of[k] % 2;
            int *fd = is_out ? &w->out_fd : &w->res_fd;
            char tmp[65536];
            ssize_t n = read(*fd, tmp, sizeof tmp);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                close(*fd);
                *fd = -1;
            } else {
                buf_add(is_out ? &w->out : &w->res, tmp, (size_t)n);
            }
        }
        double t = now_s();
        for (int s = 0; s < nw; s++) {
            if (!busy[s]) continue;
            worker *w = &ws[s];
            if (!w->killed && to->timeout > 0 && t - w->start > to->timeout) {
                kill(w->pid, SIGKILL); /* its pipes close when it dies */
                w->killed = 1;
            }
            if (w->res_fd >= 0 || w->out_fd >= 0) continue;
            json_t *res = reap(w, to);
            busy[s] = 0;
            running--;
            done(R, w->target, w->is_probe, res, w->out.p ? w->out.p : "", t - w->start);
            free(w->res.p);
            free(w->out.p);
            memset(w, 0, sizeof *w);
        }
    }
    free(ws);
    free(busy);
    free(pf);
    free(slot_of);
}

/* ---- phase 1: probe every file ----------------------------------------------------------- */

static int pick_probe(runner *R, job *jb, size_t *target, int *is_probe)
{
    if (R->next_probe >= R->nfiles) return 0;
    jb->probe = 1;
    jb->path = R->files[R->next_probe].path;
    jb->index = 0;
    jb->evaluate = 0;
    *target = R->next_probe++;
    *is_probe = 1;
    return 1;
}

static void done_probe(runner *R, size_t target, int is_probe, json_t *res, const char *out,
                       double seconds)
{
    (void)is_probe;
    tfile *f = &R->files[target];
    f->seconds = seconds;
    json_t *p = json_object_get(res, "probe");
    if (p) {
        f->probe = json_incref(p);
    } else {
        buf b = {0};
        const char *e = jget_str(res, "error");
        buf_add(&b, e ? e : "the file could not be loaded", strlen(e ? e : "the file could "
                                                                         "not be loaded"));
        if (out && *out) {
            buf_add(&b, "\n", 1);
            buf_add(&b, out, strlen(out));
        }
        f->error = b.p ? b.p : xstrdup("?");
    }
    json_decref(res);
}

/* ---- phase 2: run the scenarios ---------------------------------------------------------- */

/* Is every compared file's summary (or its failure) known? */
static int deps_ready(const runner *R, const tentry *e)
{
    size_t i;
    const json_t *d;
    if (!e->deps) return 1;
    json_array_foreach(e->deps, i, d)
    {
        const char *p = jget_str(d, "path");
        if (p && !json_object_get(R->others, p)) return 0;
    }
    return 1;
}

static int pick_run(runner *R, job *jb, size_t *target, int *is_probe)
{
    /* summary-only runs first, then scenarios others wait for, then the rest, in order */
    for (int pass = 0; pass < 3; pass++)
        for (size_t i = 0; i < R->nentries; i++) {
            tentry *e = &R->entries[i];
            if (e->state != S_PENDING || e->kind == E_REPORT_ONLY) continue;
            if (pass == 0 && e->kind != E_SUMMARY) continue;
            if (pass == 1 && !e->provides) continue;
            if (e->kind == E_TEST && !deps_ready(R, e)) continue;
            e->state = S_RUNNING;
            jb->probe = 0;
            jb->path = e->path;
            jb->index = e->index;
            jb->evaluate = e->kind == E_TEST;
            *target = i;
            *is_probe = 0;
            return 1;
        }
    /* nothing ready: if scenarios wait on each other in a ring, give the files they wait
     * for a summary-only run of their own (those have no dependencies) */
    int waiting = 0, running = 0;
    for (size_t i = 0; i < R->nentries; i++) {
        if (R->entries[i].state == S_RUNNING) running = 1;
        if (R->entries[i].state == S_PENDING && R->entries[i].kind == E_TEST) waiting = 1;
    }
    if (!waiting || running) return 0;
    for (size_t i = 0; i < R->nentries; i++) {
        tentry *e = &R->entries[i];
        if (e->state != S_PENDING || e->kind != E_TEST) continue;
        size_t k;
        const json_t *d;
        json_array_foreach(e->deps, k, d)
        {
            const char *p = jget_str(d, "path");
            if (!p || json_object_get(R->others, p)) continue;
            int have = 0;
            for (size_t j = 0; j < R->nentries && !have; j++)
                have = R->entries[j].kind == E_SUMMARY && strcmp(R->entries[j].path, p) == 0;
            if (have) continue;
            tentry *s = add_entry(R); /* may move R->entries: restart from the top */
            s->path = xstrdup(p);
            s->name = xstrdup(p);
            s->kind = E_SUMMARY;
            return pick_run(R, jb, target, is_probe);
        }
    }
    return 0;
}

static void flush_reports(runner *R);

static const char *entry_real(const runner *R, const tentry *e)
{
    return e->file >= 0 ? R->files[e->file].real : e->path;
}

static void done_run(runner *R, size_t target, int is_probe, json_t *res, const char *out,
                     double seconds)
{
    (void)is_probe;
    tentry *e = &R->entries[target];
    e->state = S_DONE;
    e->seconds = seconds;
    e->result = res;
    e->output = xstrdup(out);
    const char *err = jget_str(res, "error");
    if (err) e->error = xstrdup(err);
    if (e->kind == E_SUMMARY || e->provides) {
        const char *real = entry_real(R, e);
        if (!json_object_get(R->others, real)) {
            json_t *o = json_object();
            json_t *s = json_object_get(res, "summary");
            const char *skip = jget_str(res, "skip");
            if (s && !err) {
                json_object_set(o, "summary", s);
            } else {
                buf b = {0};
                if (skip) buf_add(&b, "it was skipped: ", 16);
                message_text(skip ? skip : err ? err : "no summary", 0, &b);
                json_object_set_new(o, "error", jstr(b.p));
                free(b.p);
            }
            json_object_set_new(R->others, real, o);
        }
    }
    flush_reports(R);
}

/* ---- output ------------------------------------------------------------------------------ */

static void print_block(FILE *f, const char *prefix, const char *text)
{
    const char *p = text;
    while (*p) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        fprintf(f, "%s%.*s\n", prefix, (int)n, p);
        p += n + (nl ? 1 : 0);
    }
}

/* "FAIL name: first line" with the other lines indented. */
static void print_line(const char *tag, const char *name, const char *text)
{
    const char *nl = strchr(text, '\n');
    printf("%s %s: %.*s\n", tag, name, (int)(nl ? (size_t)(nl - text) : strlen(text)), text);
    if (nl) print_block(stdout, "    ", nl + 1);
}

static void report_entry(const runner *R, const tentry *e, counts *c)
{
    const test_opts *to = R->to;
    c->scenarios++;
    const char *skip = e->result ? jget_str(e->result, "skip") : NULL;
    buf m = {0};
    if (e->error) {
        message_text(e->error, to->verbose, &m);
        print_line("FAIL", e->name, m.p);
        c->failed++;
    } else if (skip) {
        print_line("SKIP", e->name, skip);
        c->skipped++;
    } else {
        const json_t *rs = e->result ? json_object_get(e->result, "results") : NULL;
        size_t i;
        const json_t *r;
        json_array_foreach(rs, i, r)
        {
            const char *st = jget_str(r, "status"), *text = jget_str(r, "text");
            const char *detail = jget_str(r, "detail");
            int pass = st && strcmp(st, "pass") == 0, sk = st && strcmp(st, "skip") == 0;
            print_line(pass ? "PASS" : sk ? "SKIP" : "FAIL", e->name, text ? text : "?");
            if (!pass && !sk && detail) print_block(stdout, "    why: ", detail);
            if (pass) c->passed++;
            else if (sk) c->skipped++;
            else c->failed++;
        }
        if (!rs || json_array_size(rs) == 0) {
            print_line("SKIP", e->name, "its expect table checks nothing");
            c->skipped++;
        }
    }
    free(m.p);
    if (e->output && *e->output) print_block(stdout, "    | ", e->output);
}

/* Reports every finished entry not reported yet, up to the first one still running: the
 * output streams in path order whatever the order the workers finish in. */
static void flush_reports(runner *R)
{
    while (R->next_print < R->nentries) {
        const tentry *e = &R->entries[R->next_print];
        if (e->kind != E_SUMMARY) {
            if (e->state != S_DONE) break;
            report_entry(R, e, &R->c);
        }
        R->next_print++;
    }
    fflush(stdout);
}

/* ---- JUnit ------------------------------------------------------------------------------- */

/* Length of the valid UTF-8 sequence at p (1-4), or 0. */
static int utf8_len(const unsigned char *p)
{
    int n = p[0] < 0x80 ? 1 : (p[0] & 0xE0) == 0xC0 ? 2 : (p[0] & 0xF0) == 0xE0 ? 3
          : (p[0] & 0xF8) == 0xF0 ? 4 : 0;
    if (n == 2 && p[0] < 0xC2) return 0; /* overlong */
    for (int i = 1; i < n; i++)
        if ((p[i] & 0xC0) != 0x80) return 0;
    return n;
}

static void xml_text(FILE *f, const char *s)
{
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        switch (*p) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs("&quot;", f); break;
        case '\'': fputs("&apos;", f); break;
        default:
            /* XML 1.0 allows no control characters but tab and newlines, and the file says
             * UTF-8: other control bytes and broken sequences become '?' */
            if (*p < 0x20 && *p != '\t' && *p != '\n' && *p != '\r') {
                fputc('?', f);
            } else if (*p >= 0x80) {
                int n = utf8_len(p);
                if (n == 0) {
                    fputc('?', f);
                } else {
                    fwrite(p, 1, (size_t)n, f);
                    p += n - 1;
                }
            } else {
                fputc(*p, f);
            }
        }
    }
}

static void junit_case(FILE *f, const char *suite, const char *name, const char *tag,
                       const char *msg)
{
    fputs("    <testcase classname=\"", f);
    xml_text(f, suite);
    fputs("\" name=\"", f);
    xml_text(f, name);
    if (!tag) {
        fputs("\"/>\n", f);
        return;
    }
    fprintf(f, "\">\n      <%s message=\"", tag);
    const char *nl = strchr(msg, '\n');
    char first[512];
    snprintf(first, sizeof first, "%.*s", (int)(nl ? (size_t)(nl - msg) : strlen(msg)), msg);
    xml_text(f, first);
    if (strcmp(tag, "skipped") == 0) {
        fputs("\"/>\n    </testcase>\n", f);
        return;
    }
    fputs("\">", f);
    xml_text(f, msg);
    fprintf(f, "</%s>\n    </testcase>\n", tag);
}

static int write_junit(const runner *R, const counts *c, double seconds, char *err,
                       size_t errsz)
{
    ah_out o;
    if (ah_out_open(&o, R->to->junit, err, errsz)) return -1;
    FILE *f = o.f;
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    int errors = 0;
    for (size_t i = 0; i < R->nentries; i++)
        errors += R->entries[i].kind != E_SUMMARY && R->entries[i].error != NULL;
    fprintf(f, "<testsuites name=\"airhybrid test\" tests=\"%d\" failures=\"%d\" "
               "errors=\"%d\" skipped=\"%d\" time=\"%.3f\">\n",
            c->passed + c->failed + c->skipped, c->failed - errors, errors, c->skipped, seconds);
    for (size_t i = 0; i < R->nentries; i++) {
        const tentry *e = &R->entries[i];
        if (e->kind == E_SUMMARY) continue;
        const json_t *rs = e->result ? json_object_get(e->result, "results") : NULL;
        const char *skip = e->result ? jget_str(e->result, "skip") : NULL;
        int n = 0, nf = 0, ns = 0;
        size_t k;
        const json_t *r;
        if (e->error) n = nf = 1;
        else if (skip) n = ns = 1;
        else
            json_array_foreach(rs, k, r)
            {
                const char *st = jget_str(r, "status");
                n++;
                if (st && strcmp(st, "fail") == 0) nf++;
                if (st && strcmp(st, "skip") == 0) ns++;
            }
        fputs("  <testsuite name=\"", f);
        xml_text(f, e->name);
        fputs("\" file=\"", f);
        xml_text(f, e->path);
        fprintf(f, "\" tests=\"%d\" failures=\"%d\" errors=\"%d\" skipped=\"%d\" "
                   "time=\"%.3f\">\n",
                n, e->error ? 0 : nf, e->error ? 1 : 0, ns, e->seconds);
        if (e->error) {
            buf m = {0};
            message_text(e->error, 1, &m);
            junit_case(f, e->name, "run", "error", m.p);
            free(m.p);
        } else if (skip) {
            junit_case(f, e->name, "scenario", "skipped", skip);
        } else {
            json_array_foreach(rs, k, r)
            {
                const char *st = jget_str(r, "status"), *text = jget_str(r, "text");
                const char *nm = jget_str(r, "name"), *detail = jget_str(r, "detail");
                int pass = st && strcmp(st, "pass") == 0;
                int sk = st && strcmp(st, "skip") == 0;
                buf m = {0};
                buf_add(&m, text ? text : "?", strlen(text ? text : "?"));
                if (detail) {
                    buf_add(&m, "\nwhy: ", 6);
                    buf_add(&m, detail, strlen(detail));
                }
                junit_case(f, e->name, nm ? nm : "?", pass ? NULL : sk ? "skipped" : "failure",
                           m.p);
                free(m.p);
            }
        }
        if (e->output && *e->output) {
            fputs("    <system-out>", f);
            xml_text(f, e->output);
            fputs("</system-out>\n", f);
        }
        fputs("  </testsuite>\n", f);
    }
    fputs("</testsuites>\n", f);
    return ah_out_commit(&o, err, errsz) ? -1 : 0;
}

/* ---- the command ------------------------------------------------------------------------- */

static int matches(const test_opts *to, const char *name, const char *path)
{
    return !to->filter || strstr(name, to->filter) || strstr(path, to->filter);
}

/* Builds the entries from the probes, in file order, and the summary-only runs. */
static void plan_entries(runner *R)
{
    const test_opts *to = R->to;
    for (size_t i = 0; i < R->nfiles; i++) {
        tfile *f = &R->files[i];
        if (f->error) {
            if (!matches(to, f->path, f->path)) continue;
            tentry *e = add_entry(R);
            e->file = (int)i;
            e->path = xstrdup(f->path);
            const char *base = strrchr(f->path, '/');
            e->name = xstrdup(base ? base + 1 : f->path);
            e->kind = E_REPORT_ONLY;
            e->state = S_DONE;
            e->error = xstrdup(f->error);
            continue;
        }
        const char *kind = jget_str(f->probe, "kind");
        if (!kind || strcmp(kind, "scenarios") != 0) {
            if (to->verbose)
                fprintf(stderr, "airhybrid test: ignored %s: %s\n", f->path,
                        jget_str(f->probe, "reason") ? jget_str(f->probe, "reason") : "?");
            continue;
        }
        const json_t *list = json_object_get(f->probe, "entries");
        size_t n = json_array_size(list);
        for (size_t k = 0; k < n; k++) {
            const json_t *pe = json_array_get(list, k);
            const char *name = jget_str(pe, "name");
            if (!name) name = "?";
            if (!matches(to, name, f->path)) continue;
            tentry *e = add_entry(R);
            e->file = (int)i;
            e->path = xstrdup(f->path);
            e->index = (int)k;
            e->name = xstrdup(name);
            e->deps = json_object_get(pe, "deps");
            e->provides = n == 1;
            const char *perr = jget_str(pe, "error"), *skip = jget_str(pe, "skip");
            if (perr || skip || json_is_true(json_object_get(pe, "no_expect"))) {
                e->kind = E_REPORT_ONLY;
                e->state = S_DONE;
                e->result = json_object();
                if (perr) e->error = xstrdup(perr);
                else if (skip) json_object_set_new(e->result, "skip", jstr(skip));
                else json_object_set_new(e->result, "skip", jstr("it has no expect table"));
                e->provides = 0;
            } else {
                e->kind = E_TEST;
            }
        }
    }
    /* what the tests compare with: their own runs, summary-only runs, or a known failure */
    size_t ntest = R->nentries;
    for (size_t i = 0; i < ntest; i++) {
        const json_t *deps = R->entries[i].deps;
        if (R->entries[i].kind != E_TEST || !deps) continue;
        size_t k;
        const json_t *d;
        json_array_foreach(deps, k, d)
        {
            const char *p = jget_str(d, "path");
            if (!p || json_object_get(R->others, p)) continue;
            int have = 0;
            for (size_t j = 0; j < R->nentries && !have; j++) {
                tentry *o = &R->entries[j];
                if (o->kind == E_SUMMARY && strcmp(o->path, p) == 0) have = 1;
                if (o->kind == E_TEST && o->provides && strcmp(entry_real(R, o), p) == 0)
                    have = 1;
            }
            for (size_t j = 0; j < R->nfiles && !have; j++) {
                tfile *f = &R->files[j];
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
                    json_object_set_new(o, "error", jstr(msg));
                    json_object_set_new(R->others, p, o);
                    have = 1;
                }
            }
            if (have) continue;
            tentry *s = add_entry(R);
            s->path = xstrdup(p);
            s->name = xstrdup(p);
            s->kind = E_SUMMARY;
        }
    }
}

int ah_cmd_test(int argc, char **argv)
{
    test_opts to;
    memset(&to, 0, sizeof to);
    ah_script_opts_defaults(&to.so);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    to.jobs = ncpu > 0 ? (int)(ncpu > 64 ? 64 : ncpu) : 1;
    to.timeout = 300.0;
    ah_args args, *a = &args; /* holds the --cycles directories the workers read */
    ah_args_init(a, AH_CMD_TEST, "airhybrid test", argc, argv);
    const char *paths[256];
    int np = 0, r;
    while ((r = ah_args_next(a)) != AH_ARGS_END) {
        if (r == AH_ARGS_ERROR) return 2;
        if (r == AH_ARGS_WORD) {
            if (np >= 256) return ah_usage_error(a->cmd_name, "at most 256 paths at a time");
            paths[np++] = a->value;
            continue;
        }
        int s = ah_args_script(a, &to.so);
        if (s == AH_ARGS_ERROR) return 2;
        if (s) continue;
        switch (a->opt->id) {
        case AH_O_HELP: help(); return 0;
        case AH_O_JOBS: to.jobs = (int)a->number; break;
        case AH_O_FILTER: to.filter = a->value; break;
        case AH_O_JUNIT: to.junit = a->value; break;
        case AH_O_TIMEOUT: to.timeout = a->number; break;
        case AH_O_VERBOSE: to.verbose = 1; break;
        case AH_O_NO_FORK: to.no_fork = 1; break;
        default: return ah_usage_error(a->cmd_name, "--%s is not handled", a->opt->name);
        }
    }
    ah_args_cycles_env(a, &to.so);
    const char *cmd = a->cmd_name;
    char err[4096];
    if (to.junit && ah_out_check_writable(to.junit, err, sizeof err)) {
        fprintf(stderr, "airhybrid test: --junit: %s\n", err);
        return 2;
    }

    /* the files */
    static char dflt[PATH_MAX];
    struct stat st;
    if (np == 0) {
        if (stat("scenarios", &st) == 0 && S_ISDIR(st.st_mode)) {
            paths[np++] = "scenarios";
        } else if (ah_script_lua_dir()) {
            snprintf(dflt, sizeof dflt, "%s/../scenarios", ah_script_lua_dir());
            paths[np++] = dflt;
        } else {
            return ah_usage_error(cmd, "no ./scenarios directory and no Lua library to find "
                                         "the shipped scenarios by: give a PATH");
        }
    }
    strv found = {0};
    for (int i = 0; i < np; i++) {
        char p[PATH_MAX];
        snprintf(p, sizeof p, "%s", paths[i]);
        size_t n = strlen(p);
        while (n > 1 && p[n - 1] == '/') p[--n] = '\0';
        if (stat(p, &st) != 0)
            return ah_usage_error(cmd, "cannot open '%s': %s", paths[i], strerror(errno));
        if (S_ISDIR(st.st_mode)) walk(p, &found, 0);
        else strv_push(&found, xstrdup(p));
    }
    if (found.n > 1) qsort(found.v, found.n, sizeof *found.v, cmp_path);

    runner R;
    memset(&R, 0, sizeof R);
    R.to = &to;
    R.others = json_object();
    R.files = calloc(found.n ? found.n : 1, sizeof *R.files);
    if (!R.files || !R.others) return ah_usage_error(cmd, "out of memory");
    for (size_t i = 0; i < found.n; i++) {
        char real[PATH_MAX];
        if (!realpath(found.v[i], real)) snprintf(real, sizeof real, "%s", found.v[i]);
        int dup = 0;
        for (size_t k = 0; k < R.nfiles && !dup; k++) dup = strcmp(R.files[k].real, real) == 0;
        if (dup) {
            free(found.v[i]);
            continue;
        }
        R.files[R.nfiles].path = found.v[i];
        memcpy(R.files[R.nfiles].real, real, sizeof real);
        R.nfiles++;
    }
    free(found.v);

    double t0 = now_s();
    run_pool(&R, pick_probe, done_probe);
    plan_entries(&R);
    flush_reports(&R); /* files that did not load, skipped scenarios, before the first run */
    run_pool(&R, pick_run, done_run);

    flush_reports(&R); /* what is left (and all of it when nothing had to run) */
    counts c = R.c;
    if (c.scenarios == 0)
        printf("no scenarios found under the given paths%s\n", to.filter ? " (--filter)" : "");
    printf("%d scenarios, %d skipped\n", c.scenarios, c.skipped);
    printf("%d passed, %d failed\n", c.passed, c.failed);
    /* nothing found is a failure too: a mistyped path or --filter must not pass a CI job; a
     * report that could not be written (a full disk) must not either */
    int rc = c.failed || c.scenarios == 0 ? 1 : 0;
    if (ah_cli_flush_stdout(cmd)) rc = 1;
    if (to.junit && write_junit(&R, &c, now_s() - t0, err, sizeof err)) {
        fprintf(stderr, "airhybrid test: --junit: %s\n", err);
        rc = 2;
    }

    for (size_t i = 0; i < R.nfiles; i++) {
        free(R.files[i].path);
        free(R.files[i].error);
        json_decref(R.files[i].probe);
    }
    for (size_t i = 0; i < R.nentries; i++) {
        tentry *e = &R.entries[i];
        free(e->path);
        free(e->name);
        free(e->error);
        free(e->output);
        json_decref(e->result);
    }
    free(R.files);
    free(R.entries);
    json_decref(R.others);
    return rc;
}
