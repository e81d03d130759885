/* study_run.c — `airhybrid sweep`: the points of a shard run by -j forked workers, each keeping
 * one Lua state (a fresh one every `recycle` points, so that what a run leaves in the state
 * stays bounded), so a point costs no process start and no library load.  Each finished row is
 * appended to the output at once (fsync'd at most once a second: sync_due), in whatever order
 * the workers finish; at the end the file is rewritten in point order.  A kill -9 therefore
 * loses only the points that were running, and --resume skips every point already in the
 * file.  A point that fails (a bad value, a strategy error, a crashed worker) gets its message
 * in the status column; the others go on. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#include "report.h"
#include "script_override.h"
#include "study_internal.h"

#define ROW_MAX 65536

void ah_sweep_opts_defaults(ah_sweep_opts *o)
{
    memset(o, 0, sizeof *o);
    ah_script_opts_defaults(&o->so);
    o->jobs = 1;
    o->out = "results.csv";
    o->shard.k = o->shard.n = 1;
    o->recycle = 200;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int read_full(int fd, void *buf, size_t n)
{
    char *p = buf;
    while (n) {
        ssize_t r = read(fd, p, n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return -1;
        p += r;
        n -= (size_t)r;
    }
    return 0;
}

static int write_full(int fd, const void *buf, size_t n)
{
    const char *p = buf;
    while (n) {
        ssize_t r = write(fd, p, n);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return -1;
        p += r;
        n -= (size_t)r;
    }
    return 0;
}

/* The text a CSV cell shows for an override value: a quoted string without its quotes. */
static const char *display(const char *v, char *buf, size_t n)
{
    if (!v) return "";
    ah_override_value pv;
    ah_override_value_parse(v, &pv);
    if (pv.kind != AH_VALUE_STRING || pv.text == v) return v;
    snprintf(buf, n, "%.*s", (int)pv.len, pv.text);
    return buf;
}

/* ---- one point, in a worker ---------------------------------------------------------------- */

typedef struct {
    const ah_sweep_opts *o;
    const ah_design *d;
    ah_study st; /* the study loaded in S (its functions) */
    ah_script *S;
    size_t used;
} worker;

static ah_status worker_state(worker *w, char *err, size_t errsz)
{
    if (w->S && w->used < w->o->recycle) return AH_OK;
    if (w->S) {
        ah_study_free(w->S, &w->st);
        ah_script_free(w->S);
        w->S = NULL;
    }
    w->used = 0;
    ah_status rc = ah_script_new(&w->S, &w->o->so, err, errsz);
    if (rc) return rc;
    rc = ah_study_load(w->S, w->o->study_path, &w->st, err, errsz);
    if (rc) {
        ah_script_free(w->S);
        w->S = NULL;
    }
    return rc;
}

static void first_line(char *s)
{
    char *nl = strchr(s, '\n');
    if (nl) *nl = '\0';
}

/* The reruns of a strategy point's correction (ah_j1711_correct): its scenario, with the
 * point's overrides still set, from another initial tank pressure. */
typedef struct {
    worker *w;
    const char *path;
} rerun_ctx;

static ah_status rerun(void *ud, double p, ah_sim_summary *out)
{
    const rerun_ctx *c = ud;
    ah_scenario sc;
    char err[1024];
    ah_status rc = ah_script_load_scenario(c->w->S, c->path, &sc, err, sizeof err);
    if (rc) return rc;
    sc.config.tank_pressure = p;
    rc = ah_script_simulate(c->w->S, &sc, NULL, NULL, out, err, sizeof err);
    ah_scenario_free(c->w->S, &sc);
    return rc;
}

/* The corrected fuel energy as `airhybrid run` gives it; the optimum's is its fuel when it ends
 * charge-sustaining (its default end constraint), and it is not rerun otherwise. */
static void correct_fuel(worker *w, const char *path, const ah_sim_config *cfg, int strategy,
                         ah_sim_summary *sum)
{
    rerun_ctx c = {w, path};
    ah_j1711_correct(sum, cfg->tank_pressure, cfg->tank.min_pressure, cfg->tank.max_pressure,
                     strategy ? rerun : NULL, &c);
}

/* Runs point id and formats its row into row; returns 1 if the point ran ok. */
static int eval_point(worker *w, size_t id, char *row, size_t rowsz)
{
    const ah_design *d = w->d;
    const ah_study *st = d->st;
    ah_study_point p;
    ah_design_point(d, id, &p);
    char *vals[AH_STUDY_MAX_FACTORS] = {0};
    char outs[AH_STUDY_MAX_OUTPUTS][128];
    memset(outs, 0, sizeof outs);
    char err[4096] = "";
    for (size_t f = 0; f < st->n_factors; f++) {
        const char *v = d->values[p.design * st->n_factors + f];
        vals[f] = v ? strcpy(malloc(strlen(v) + 1), v) : NULL;
    }
    ah_status rc = worker_state(w, err, sizeof err);
    const char *sname = st->scenario_name[p.scenario];
    if (!rc) rc = ah_study_derive(w->S, &w->st, sname, vals, err, sizeof err);
    /* the overrides: the study's set, the command line's --set, then the factors */
    const char *ov[AH_OVERRIDE_MAX];
    char *made[AH_STUDY_MAX_FACTORS] = {0};
    size_t nov = 0;
    for (size_t i = 0; i < st->n_sets && nov < AH_OVERRIDE_MAX; i++) ov[nov++] = st->sets[i];
    for (size_t i = 0; i < w->o->n_sets && nov < AH_OVERRIDE_MAX; i++) ov[nov++] = w->o->sets[i];
    for (size_t f = 0; !rc && f < st->n_factors && nov < AH_OVERRIDE_MAX; f++) {
        size_t n = strlen(st->factors[f].path) + strlen(vals[f]) + 2;
        made[f] = malloc(n);
        snprintf(made[f], n, "%s=%s", st->factors[f].path, vals[f]);
        ov[nov++] = made[f];
    }
    if (!rc) rc = ah_script_set_overrides(w->S, ov, nov, err, sizeof err);
    ah_sim_summary sum;
    ah_dp_outcome dp;
    memset(&dp, 0, sizeof dp);
    if (!rc) {
        ah_scenario sc;
        w->used++;
        rc = ah_script_load_scenario(w->S, st->scenario_path[p.scenario], &sc, err, sizeof err);
        if (!rc) {
            if (p.run == AH_RUN_STRATEGY)
                rc = ah_script_simulate(w->S, &sc, NULL, NULL, &sum, err, sizeof err);
            else
                rc = ah_script_optimum(w->S, &sc.config, &w->st.optimum, &sum, &dp, err,
                                       sizeof err);
            ah_sim_config cfg = sc.config;
            ah_scenario_free(w->S, &sc);
            if (!rc)
                correct_fuel(w, st->scenario_path[p.scenario], &cfg, p.run == AH_RUN_STRATEGY,
                             &sum);
        }
    }
    if (!rc) {
        json_t *sj = ah_study_summary_json(&w->st, &sum, p.run == AH_RUN_OPTIMUM ? &dp : NULL,
                                           sname);
        if (!sj) rc = ah_errf(AH_ERR_NOMEM, err, sizeof err, "out of memory");
        for (size_t k = 0; !rc && k < st->n_outputs; k++)
            rc = ah_study_output_value(w->S, &w->st, k, sj, sname, vals, outs[k],
                                       sizeof outs[k], err, sizeof err);
        json_decref(sj);
    }
    row[0] = '\0';
    char buf[64], vb[256];
    snprintf(buf, sizeof buf, "%zu", id);
    ah_csv_append(row, rowsz, buf, 1);
    ah_csv_append(row, rowsz, sname, 0);
    for (size_t f = 0; f < st->n_factors; f++)
        ah_csv_append(row, rowsz, display(vals[f], vb, sizeof vb), 0);
    ah_csv_append(row, rowsz, p.run == AH_RUN_STRATEGY ? "strategy" : "optimum", 0);
    for (size_t k = 0; k < st->n_outputs; k++) ah_csv_append(row, rowsz, rc ? "" : outs[k], 0);
    first_line(err);
    ah_csv_append(row, rowsz, rc ? (err[0] ? err : "failed") : "ok", 0);
    for (size_t f = 0; f < st->n_factors; f++) free(vals[f]), free(made[f]);
    return rc == AH_OK;
}

typedef struct {
    uint32_t id, len, ok;
} reply;

static void worker_main(worker *w, int in, int out)
{
    signal(SIGPIPE, SIG_DFL);
    static char row[ROW_MAX];
    for (;;) {
        uint32_t id;
        if (read_full(in, &id, sizeof id)) break;
        reply r = {id, 0, 0};
        r.ok = (uint32_t)eval_point(w, id, row, sizeof row);
        r.len = (uint32_t)strlen(row);
        if (write_full(out, &r, sizeof r) || write_full(out, row, r.len)) break;
    }
    if (w->S) {
        ah_study_free(w->S, &w->st);
        ah_script_free(w->S);
    }
    _exit(0);
}

/* ---- the parent ---------------------------------------------------------------------------- */

typedef struct {
    pid_t pid;
    int to, from;
    size_t busy; /* the id it runs, or 0 */
} slot;

static int spawn(slot *s, worker *w, slot *all, int nall)
{
    int a[2], b[2];
    if (pipe(a)) return -1;
    if (pipe(b)) {
        close(a[0]), close(a[1]);
        return -1;
    }
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        close(a[0]), close(a[1]), close(b[0]), close(b[1]);
        return -1;
    }
    if (pid == 0) {
        for (int i = 0; i < nall; i++)
            if (all[i].pid > 0) close(all[i].to), close(all[i].from);
        close(a[1]);
        close(b[0]);
        worker_main(w, a[0], b[1]);
    }
    close(a[0]);
    close(b[1]);
    s->pid = pid;
    s->to = a[1];
    s->from = b[0];
    s->busy = 0;
    return 0;
}

static void retire(slot *s, int *status)
{
    close(s->to);
    close(s->from);
    waitpid(s->pid, status, 0);
    s->pid = 0;
    s->busy = 0;
}

static void progress(int on, size_t done, size_t total, size_t failed, double t0, size_t ran)
{
    if (!on) return;
    double el = now_s() - t0;
    char eta[64] = "";
    if (ran > 0 && done < total) {
        double left = el / (double)ran * (double)(total - done);
        if (left >= 3600) snprintf(eta, sizeof eta, ", %.1f h left", left / 3600);
        else if (left >= 60) snprintf(eta, sizeof eta, ", %.0f min %02.0f s left",
                                      floor(left / 60), fmod(left, 60));
        else snprintf(eta, sizeof eta, ", %.0f s left", ceil(left));
    }
    fprintf(stderr, "\rairhybrid sweep: %zu/%zu points, %zu failed%s   ", done, total, failed,
            eta);
    fflush(stderr);
}

/* The existing output for --resume: checked against the study, the partial last line cut. */
static int open_output(const ah_sweep_opts *o, const char *line, const char *shard_line,
                       const char *header, char **rows, const ah_design *d, size_t *done,
                       size_t *failed, const char *cmd)
{
    char err[4096];
    struct stat sb;
    int exists = stat(o->out, &sb) == 0;
    if (exists && !o->resume) {
        fprintf(stderr, "%s: %s exists: --resume continues it (the points it holds are kept), "
                        "or give another --out\n",
                cmd, o->out);
        return -1;
    }
    if (exists) {
        ah_study_file f;
        if (ah_study_file_read(o->out, &f, err, sizeof err)) {
            fprintf(stderr, "%s: --resume: %s\n", cmd, err);
            return -1;
        }
        int bad = 0;
        if (strcmp(f.study_line, line) != 0) {
            fprintf(stderr,
                    "%s: --resume: %s was written by another study, or the study or its "
                    "scenarios changed since:\n  it has: %s\n  this is: %s\n",
                    cmd, o->out, f.study_line, line);
            bad = 1;
        } else if ((shard_line != NULL) != (f.shard_n != 0) ||
                   (shard_line && (f.shard_k != o->shard.k || f.shard_n != o->shard.n))) {
            fprintf(stderr, "%s: --resume: %s holds %s, not %s %u/%u\n", cmd, o->out,
                    f.shard_n ? "another shard" : "the whole study", "shard", o->shard.k,
                    o->shard.n);
            bad = 1;
        } else if (!f.header || strcmp(f.header, header) != 0) {
            fprintf(stderr, "%s: --resume: %s has another header line\n", cmd, o->out);
            bad = 1;
        }
        for (size_t i = 0; !bad && i < d->n; i++) {
            if (!f.rows[i]) continue;
            if (!ah_shard_has(&o->shard, i + 1)) continue;
            rows[i] = f.rows[i];
            f.rows[i] = NULL;
            (*done)++;
            size_t l = strlen(rows[i]);
            if (!(l >= 3 && strcmp(rows[i] + l - 3, ",ok") == 0)) (*failed)++;
        }
        size_t good = f.good_bytes;
        ah_study_file_free(&f);
        if (bad) return -1;
        if (truncate(o->out, (off_t)good) != 0) {
            fprintf(stderr, "%s: %s: %s\n", cmd, o->out, strerror(errno));
            return -1;
        }
        int fd = open(o->out, O_WRONLY | O_APPEND);
        if (fd < 0) fprintf(stderr, "%s: %s: %s\n", cmd, o->out, strerror(errno));
        return fd;
    }
    int fd = open(o->out, O_WRONLY | O_CREAT | O_EXCL | O_APPEND, 0644);
    if (fd < 0) {
        fprintf(stderr, "%s: %s: %s\n", cmd, o->out, strerror(errno));
        return -1;
    }
    char head[8192];
    snprintf(head, sizeof head, "%s\n%s%s%s\n", line, shard_line ? shard_line : "",
             shard_line ? "\n" : "", header);
    if (write_full(fd, head, strlen(head)) || fsync(fd)) {
        fprintf(stderr, "%s: %s: %s\n", cmd, o->out, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

static json_t *cell_json(const char *s)
{
    if (!s[0]) return json_null();
    if (strcmp(s, "true") == 0) return json_true();
    if (strcmp(s, "false") == 0) return json_false();
    char *end;
    long long i = strtoll(s, &end, 10);
    if (*end == '\0' && i > -(1LL << 53) && i < (1LL << 53)) return json_integer(i);
    double v = strtod(s, &end);
    if (*end == '\0' && isfinite(v)) return json_real(v);
    return json_string(s);
}

static int write_json(const ah_sweep_opts *o, const ah_design *d, const char *header,
                      char *const *rows, const char *cmd)
{
    char *cols[AH_STUDY_MAX_FACTORS + AH_STUDY_MAX_OUTPUTS + 4];
    int nc = ah_csv_split(header, strlen(header), cols, (int)(sizeof cols / sizeof cols[0]));
    json_t *j = json_object();
    json_object_set_new(j, "study", json_string(d->st->name));
    char h[32];
    snprintf(h, sizeof h, "%016llx", (unsigned long long)d->hash);
    json_object_set_new(j, "hash", json_string(h));
    json_object_set_new(j, "points", json_integer((json_int_t)d->n));
    json_t *arr = json_array();
    for (size_t i = 0; i < d->n; i++) {
        if (!rows[i]) continue;
        char *f[AH_STUDY_MAX_FACTORS + AH_STUDY_MAX_OUTPUTS + 4];
        int nf = ah_csv_split(rows[i], strlen(rows[i]), f, (int)(sizeof f / sizeof f[0]));
        json_t *r = json_object();
        for (int k = 0; k < nf && k < nc; k++) {
            int text = strcmp(cols[k], "status") == 0 || strcmp(cols[k], "scenario") == 0 ||
                       strcmp(cols[k], "run") == 0;
            json_object_set_new(r, cols[k], text ? json_string(f[k]) : cell_json(f[k]));
        }
        for (int k = 0; k < nf; k++) free(f[k]);
        json_array_append_new(arr, r);
    }
    for (int k = 0; k < nc; k++) free(cols[k]);
    json_object_set_new(j, "rows", arr);
    char err[1024];
    ah_out out;
    int rc = 0;
    if (ah_out_open(&out, o->json, err, sizeof err) || ah_json_dump(&out, j, err, sizeof err) ||
        ah_out_commit(&out, err, sizeof err)) {
        fprintf(stderr, "%s: --json: %s\n", cmd, err);
        rc = 2;
    }
    json_decref(j);
    return rc;
}

/* A row is in the kernel's cache as soon as write() returns, which is all a kill -9 of the
 * sweep needs; fsync guards only against the machine stopping.  It costs milliseconds on a
 * virtual disk (3 ms here against the 2.5 ms of a NEDC point at dt 1 s), and the parent's
 * fsync after every row made it the bottleneck of -j 2, so it runs at most once a second:
 * a power cut loses at most the last second's rows, which --resume runs again. */
static int sync_due(int fd, double *synced)
{
    double t = now_s();
    if (t - *synced < 1.0) return 0;
    *synced = t;
    return fsync(fd);
}

/* The row of point id whose worker died (status: its wait status) running it: id, scenario,
 * factor values and run, empty outputs, and a status that says why. */
static void died_row(const worker *w, size_t id, int status, char *row)
{
    char why[128];
    if (WIFSIGNALED(status))
        snprintf(why, sizeof why, "the worker process was killed by signal %d "
                                  "while running this point",
                 WTERMSIG(status));
    else
        snprintf(why, sizeof why, "the worker process ended (exit status %d) while "
                                  "running this point",
                 WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    const ah_study *st = w->d->st;
    ah_study_point p;
    ah_design_point(w->d, id, &p);
    char b[64], vb[256];
    row[0] = '\0';
    snprintf(b, sizeof b, "%zu", id);
    ah_csv_append(row, ROW_MAX, b, 1);
    ah_csv_append(row, ROW_MAX, st->scenario_name[p.scenario], 0);
    for (size_t f = 0; f < st->n_factors; f++)
        ah_csv_append(row, ROW_MAX,
                      display(w->d->values[p.design * st->n_factors + f], vb, sizeof vb), 0);
    ah_csv_append(row, ROW_MAX, p.run == AH_RUN_STRATEGY ? "strategy" : "optimum", 0);
    for (size_t k = 0; k < st->n_outputs; k++) ah_csv_append(row, ROW_MAX, "", 0);
    ah_csv_append(row, ROW_MAX, why, 0);
}

/* The parent's loop: hands out ids, books rows, restarts workers that die. */
static size_t run_points(const ah_sweep_opts *o, worker *w, const size_t *todo, size_t ntodo,
                         int fd, char **rows, size_t *done, size_t *failed, size_t total,
                         const char *cmd)
{
    int nw = o->jobs < (int)ntodo ? o->jobs : (int)ntodo;
    slot *sl = calloc((size_t)(nw > 0 ? nw : 1), sizeof *sl);
    size_t next = 0, ran = 0, live = 0;
    int tty = !o->quiet && isatty(2);
    double t0 = now_s(), synced = t0;
    static char row[ROW_MAX];
    for (int i = 0; i < nw; i++) {
        if (spawn(&sl[i], w, sl, nw)) {
            fprintf(stderr, "%s: cannot start a worker: %s\n", cmd, strerror(errno));
            break;
        }
        live++;
    }
    /* hand each worker its first id */
    for (int i = 0; i < nw; i++)
        if (sl[i].pid > 0 && next < ntodo) {
            uint32_t id = (uint32_t)todo[next];
            if (write_full(sl[i].to, &id, sizeof id) == 0) sl[i].busy = todo[next++];
        }
    progress(tty, *done, total, *failed, t0, ran);
    struct pollfd *pf = calloc((size_t)(nw > 0 ? nw : 1), sizeof *pf);
    while (live > 0) {
        int np = 0;
        int map[256];
        for (int i = 0; i < nw && np < 256; i++)
            if (sl[i].pid > 0 && sl[i].busy) {
                pf[np].fd = sl[i].from;
                pf[np].events = POLLIN;
                map[np++] = i;
            }
        if (np == 0) break;
        if (poll(pf, (nfds_t)np, -1) < 0) {
            if (errno == EINTR) continue;
            break;
        }
        for (int q = 0; q < np; q++) {
            if (!pf[q].revents) continue;
            slot *s = &sl[map[q]];
            reply r;
            int ok = read_full(s->from, &r, sizeof r) == 0 && r.len < ROW_MAX &&
                     r.id == s->busy && read_full(s->from, row, r.len) == 0;
            size_t id = s->busy;
            if (ok) {
                row[r.len] = '\0';
            } else {
                /* the worker died running this point: the point fails, a new worker goes on */
                int status = 0;
                retire(s, &status);
                live--;
                died_row(w, id, status, row);
                r.ok = 0;
                if (next < ntodo && spawn(s, w, sl, nw) == 0) live++;
            }
            /* the worker gets its next id before this row is booked, so that it computes
             * while the parent writes */
            s->busy = 0;
            if (s->pid > 0) {
                if (next < ntodo) {
                    uint32_t nid = (uint32_t)todo[next];
                    if (write_full(s->to, &nid, sizeof nid) == 0) s->busy = todo[next++];
                }
                if (!s->busy) {
                    int status;
                    retire(s, &status);
                    live--;
                }
            }
            size_t l = strlen(row);
            row[l] = '\n';
            if (fd >= 0 && (write_full(fd, row, l + 1) || sync_due(fd, &synced)))
                fprintf(stderr, "%s: writing %s: %s\n", cmd, o->out, strerror(errno));
            row[l] = '\0';
            rows[id - 1] = strcpy(malloc(l + 1), row);
            (*done)++;
            ran++;
            if (!r.ok) (*failed)++;
            progress(tty, *done, total, *failed, t0, ran);
        }
    }
    for (int i = 0; i < nw; i++)
        if (sl[i].pid > 0) {
            int status;
            retire(&sl[i], &status);
        }
    if (fd >= 0 && fsync(fd)) fprintf(stderr, "%s: writing %s: %s\n", cmd, o->out, strerror(errno));
    if (tty) fprintf(stderr, "\n");
    free(pf);
    free(sl);
    return ran;
}

/* The rows of a finished sweep: to stdout (--out -) or the CSV file, then --json and
 * --report.  0 or 2 (reported). */
static int write_results(const ah_sweep_opts *o, const ah_design *d, const ah_study *st,
                         const char *line, const char *shard_line, const char *header,
                         char *const *rows, const char *cmd)
{
    char err[4096];
    int rc = 0;
    if (strcmp(o->out, "-") == 0) {
        printf("%s\n%s%s%s\n", line, shard_line ? shard_line : "", shard_line ? "\n" : "",
               header);
        for (size_t i = 0; i < d->n; i++)
            if (rows[i]) printf("%s\n", rows[i]);
        if (fflush(stdout) != 0) rc = 2;
    } else if (ah_study_file_write(o->out, line, shard_line, header, rows, d->n, err,
                                   sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        rc = 2;
    }
    if (!rc && o->json) rc = write_json(o, d, header, rows, cmd);
    if (!rc && o->report) rc = ah_study_report(st, d, rows, o->report, cmd);
    return rc;
}

int ah_sweep_run(const ah_sweep_opts *o, const char *cmd)
{
    char err[4096];
    ah_script *S;
    ah_study st;
    if (ah_script_new(&S, &o->so, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        return 2;
    }
    if (ah_study_load(S, o->study_path, &st, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        ah_script_free(S);
        return 2;
    }
    ah_design d;
    if (ah_design_build(&st, o->sets, o->n_sets, &d, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        ah_study_free(S, &st);
        ah_script_free(S);
        return 2;
    }
    if (ah_study_check_overrides(S, &st, &d, o->sets, o->n_sets, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        ah_design_free(&d);
        ah_study_free(S, &st);
        ah_script_free(S);
        return 2;
    }
    /* the parent keeps only the plain data: each worker loads the study in its own state */
    ah_script_free(S);
    for (size_t f = 0; f < st.n_factors; f++) st.factors[f].fn_ref = -1;
    for (size_t k = 0; k < st.n_outputs; k++) st.outputs[k].fn_ref = -1;
    st.table_ref = -1;
    int rc = 0;
    char *line = ah_study_line(&d), *header = ah_study_header(&d);
    char shard_line[64];
    int sharded = o->shard.n > 1;
    snprintf(shard_line, sizeof shard_line, "# shard %u/%u", o->shard.k, o->shard.n);
    char **rows = calloc(d.n, sizeof *rows);
    size_t done = 0, failed = 0, in_shard = 0;
    for (size_t id = 1; id <= d.n; id++) in_shard += ah_shard_has(&o->shard, id);
    double t0 = now_s();
    signal(SIGPIPE, SIG_IGN);
    /* "-": the rows go to stdout at the end (nothing to resume from) */
    int to_stdout = strcmp(o->out, "-") == 0;
    if (to_stdout && o->resume) {
        fprintf(stderr, "%s: --resume needs an output file, not --out -\n", cmd);
        rc = 2;
    }
    int fd = rc || to_stdout ? -1
             : rows && line && header
                 ? open_output(o, line, sharded ? shard_line : NULL, header, rows, &d, &done,
                               &failed, cmd)
                 : -1;
    if (fd < 0 && !to_stdout) rc = 2;
    size_t ran = 0;
    if (!rc) {
        size_t *todo = malloc((in_shard ? in_shard : 1) * sizeof *todo), nt = 0;
        for (size_t id = 1; id <= d.n; id++)
            if (ah_shard_has(&o->shard, id) && !rows[id - 1]) todo[nt++] = id;
        worker w;
        memset(&w, 0, sizeof w);
        w.o = o;
        w.d = &d;
        ran = run_points(o, &w, todo, nt, fd, rows, &done, &failed, in_shard, cmd);
        free(todo);
        if (fd >= 0) close(fd);
        if (done < in_shard) {
            fprintf(stderr, "%s: %zu of %zu points did not run (--resume continues)\n", cmd,
                    in_shard - done, in_shard);
            rc = 2;
        }
    }
    if (!rc)
        rc = write_results(o, &d, &st, line, sharded ? shard_line : NULL, header, rows, cmd);
    if (!rc) {
        if (!o->quiet)
            fprintf(stderr, "%s: %zu points (%zu run now, %zu failed) in %.1f s with %d "
                            "worker%s: %s\n",
                    cmd, in_shard, ran, failed, now_s() - t0, o->jobs, o->jobs == 1 ? "" : "s",
                    o->out);
        rc = failed ? 1 : 0;
    }
    for (size_t i = 0; rows && i < d.n; i++) free(rows[i]);
    free(rows);
    free(line);
    free(header);
    ah_design_free(&d);
    ah_study_free(NULL, &st);
    return rc;
}
