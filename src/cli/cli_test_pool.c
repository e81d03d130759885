/* cli_test_pool.c — the test runner's pool of forked workers (cli_test.h).  Each job runs in
 * a forked process with its own Lua state, in a process group of its own: at --timeout the
 * whole group is killed, and when a worker exits, whatever it left running (a trusted
 * scenario's `sleep 20 &`) is killed with the group after AH_TR_EXIT_GRACE, so no grandchild
 * holding a pipe keeps the runner waiting.  What a worker prints and answers is capped
 * (AH_TR_OUTPUT_CAP, AH_TR_TEXT_CAP, AH_TR_ANSWER_CAP).  SIGINT, SIGTERM and SIGHUP to the
 * runner are passed on to every worker's group; the workers are reaped before the runner
 * exits.  A worker that cannot be started (no descriptors, no processes left) waits for a
 * running one to finish; the job fails only when nothing is running.
 */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cli_test.h"
#include "script_test.h"

/* ---- the work of one process ------------------------------------------------------------- */

json_t *ah_tr_do_job(const ah_tr_job *jb, const json_t *others, const test_opts *to)
{
    char err[8192];
    ah_script *S;
    json_t *res = json_object();
    ah_status rc = ah_script_new(&S, &to->so, err, sizeof err);
    if (rc) {
        json_object_set_new(res, "error", ah_tr_jstr(err));
        return res;
    }
    json_t *out = NULL;
    if (jb->probe) {
        rc = ah_script_test_probe(S, jb->path, &out, err, sizeof err);
        if (rc) json_object_set_new(res, "error", ah_tr_jstr(err));
        else json_object_set_new(res, "probe", out);
    } else {
        ah_test_job tj = {jb->path, jb->index, others, jb->evaluate, jb->correct, &to->so};
        rc = ah_script_test_run(S, &tj, &out, err, sizeof err);
        if (out) json_object_update(res, out);
        json_decref(out);
        if (rc) json_object_set_new(res, "error", ah_tr_jstr(err));
    }
    ah_script_free(S);
    ah_tr_cap_strings(res, AH_TR_TEXT_CAP);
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

/* ---- signals ----------------------------------------------------------------------------- */

static volatile sig_atomic_t caught;     /* the signal that stops the runner, 0 until then */
static int wake[2] = {-1, -1};           /* the handler writes a byte: poll wakes at once */
static const int stop_signals[] = {SIGINT, SIGTERM, SIGHUP};
#define N_STOP_SIGNALS (sizeof stop_signals / sizeof stop_signals[0])

static void on_signal(int sig)
{
    int saved = errno;
    caught = sig;
    if (wake[1] >= 0) {
        ssize_t w = write(wake[1], "x", 1);
        (void)w; /* a full pipe already wakes poll */
    }
    errno = saved;
}

void ah_tr_catch_signals(void)
{
    if (wake[0] < 0 && pipe(wake) == 0)
        for (int k = 0; k < 2; k++) {
            fcntl(wake[k], F_SETFL, fcntl(wake[k], F_GETFL) | O_NONBLOCK);
            fcntl(wake[k], F_SETFD, FD_CLOEXEC);
        }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (size_t k = 0; k < N_STOP_SIGNALS; k++) {
        struct sigaction old;
        /* a signal ignored when the program started (nohup, a shell's background job) stays
         * ignored, as in `airhybrid run` */
        if (sigaction(stop_signals[k], NULL, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        sigaction(stop_signals[k], &sa, NULL);
    }
}

/* In a new worker: the default dispositions back where the runner catches them (its handler
 * would only set a flag in the child's copy), the runner's wake pipe closed. */
static void child_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = SIG_DFL;
    sigemptyset(&sa.sa_mask);
    for (size_t k = 0; k < N_STOP_SIGNALS; k++) {
        struct sigaction old;
        if (sigaction(stop_signals[k], NULL, &old) == 0 && old.sa_handler == on_signal)
            sigaction(stop_signals[k], &sa, NULL);
    }
    if (wake[0] >= 0) close(wake[0]), close(wake[1]);
}

/* ---- one worker -------------------------------------------------------------------------- */

typedef struct {
    pid_t pid;          /* and its process group */
    int res_fd, out_fd; /* -1 once closed */
    ah_tr_buf res, out;
    size_t out_cut;     /* bytes printed past AH_TR_OUTPUT_CAP, dropped */
    int too_big;        /* the answer passed AH_TR_ANSWER_CAP */
    double start, exited_at;
    int exited;         /* the process has ended (a zombie until reaped) */
    int killed;         /* by the timeout */
    size_t target;
} worker;

/* Forks a worker for jb in a process group of its own; the child answers on one pipe and
 * prints on the other.  -1 with errno when the pipes or the process cannot be made. */
static int spawn(worker *w, const ah_tr_job *jb, const ah_tr_runner *R)
{
    int rp[2], op[2];
    if (pipe(rp) != 0) return -1;
    if (pipe(op) != 0) {
        int e = errno;
        close(rp[0]), close(rp[1]);
        errno = e;
        return -1;
    }
    fflush(stdout);
    fflush(stderr);
    pid_t pid = fork();
    if (pid < 0) {
        int e = errno;
        close(rp[0]), close(rp[1]), close(op[0]), close(op[1]);
        errno = e;
        return -1;
    }
    if (pid == 0) {
        setpgid(0, 0);
        child_signals();
        close(rp[0]);
        close(op[0]);
        dup2(op[1], 1);
        dup2(op[1], 2);
        close(op[1]);
        json_t *res = ah_tr_do_job(jb, R->others, R->to);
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
    setpgid(pid, pid); /* as the child does: whichever runs first, the group exists */
    close(rp[1]);
    close(op[1]);
    memset(w, 0, sizeof *w);
    w->pid = pid;
    w->res_fd = rp[0];
    w->out_fd = op[0];
    w->start = ah_tr_now();
    return 0;
}

static void close_fd(int *fd)
{
    if (*fd >= 0) close(*fd);
    *fd = -1;
}

/* Reads what is there on one of w's pipes, keeping it within the caps. */
static void take_input(worker *w, int is_out)
{
    int *fd = is_out ? &w->out_fd : &w->res_fd;
    char tmp[65536];
    ssize_t n = read(*fd, tmp, sizeof tmp);
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) return;
    if (n <= 0) {
        close_fd(fd);
        return;
    }
    size_t len = (size_t)n;
    if (is_out) {
        size_t room = w->out.n < AH_TR_OUTPUT_CAP ? AH_TR_OUTPUT_CAP - w->out.n : 0;
        size_t keep = len < room ? len : room;
        if (keep) ah_tr_buf_add(&w->out, tmp, keep);
        w->out_cut += len - keep;
    } else if (w->res.n + len > AH_TR_ANSWER_CAP) {
        /* no answer that large is a real one: stop the worker rather than read it all */
        w->too_big = 1;
        kill(-w->pid, SIGKILL);
        close_fd(fd);
    } else {
        ah_tr_buf_add(&w->res, tmp, len);
    }
}

/* Has the worker ended?  WNOWAIT leaves it a zombie, so that its pid, and so its process
 * group's id, cannot be reused before the group is killed and the worker reaped. */
static int has_exited(const worker *w)
{
    siginfo_t si;
    memset(&si, 0, sizeof si);
    if (waitid(P_PID, (id_t)w->pid, &si, WEXITED | WNOHANG | WNOWAIT) != 0) return 0;
    return si.si_pid == w->pid;
}

/* The answer of a finished worker (reaped here), or an error object saying how it died. */
static json_t *finish(worker *w, const test_opts *to)
{
    kill(-w->pid, SIGKILL); /* whatever it left running */
    close_fd(&w->res_fd);
    close_fd(&w->out_fd);
    int status = 0;
    while (waitpid(w->pid, &status, 0) < 0 && errno == EINTR) {
    }
    json_t *res = NULL;
    if (!w->too_big && WIFEXITED(status) && WEXITSTATUS(status) == 0 && w->res.p)
        res = json_loadb(w->res.p, w->res.n, 0, NULL);
    if (res && json_is_object(res)) return res;
    json_decref(res);
    char msg[256];
    if (w->too_big)
        snprintf(msg, sizeof msg, "the worker's answer passed %d MiB and was dropped (a "
                                  "scenario's results are capped)",
                 AH_TR_ANSWER_CAP >> 20);
    else if (w->killed)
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
    json_object_set_new(res, "error", ah_tr_jstr(msg));
    json_object_set_new(res, "died", json_true());
    return res;
}

/* What the worker printed, with a marker when some was cut. */
static const char *output_text(worker *w)
{
    if (w->out_cut) {
        char marker[160];
        int m = snprintf(marker, sizeof marker,
                         "%s[... %zu bytes of output cut: the runner keeps the first %d KiB]",
                         w->out.n && w->out.p[w->out.n - 1] != '\n' ? "\n" : "", w->out_cut,
                         AH_TR_OUTPUT_CAP >> 10);
        ah_tr_buf_add(&w->out, marker, (size_t)m);
    }
    return w->out.p ? w->out.p : "";
}

/* ---- the pool ---------------------------------------------------------------------------- */

typedef struct {
    worker *ws;
    int *busy;
    struct pollfd *pf;
    int *slot_of; /* poll entry -> 2 slot + (0 answer, 1 output); -1 the wake pipe */
    int nw, running;
} pool;

static void pool_free(pool *P)
{
    free(P->ws);
    free(P->busy);
    free(P->pf);
    free(P->slot_of);
}

/* Starts jobs while slots are free.  A worker that cannot be started puts its job back and
 * waits for a running one to end; with nothing running it is tried three times (0.1 s
 * apart), then the job fails with the reason. */
static void start_jobs(ah_tr_runner *R, const ah_tr_phase *ph, pool *P)
{
    while (P->running < P->nw && !caught) {
        ah_tr_job jb;
        size_t target;
        if (!ph->pick(R, &jb, &target)) return;
        int slot = 0;
        while (P->busy[slot]) slot++;
        int rc = spawn(&P->ws[slot], &jb, R);
        for (int tries = 1; rc != 0 && P->running == 0 && tries < 3 && !caught; tries++) {
            nanosleep(&(struct timespec){0, 100000000L}, NULL);
            rc = spawn(&P->ws[slot], &jb, R);
        }
        if (rc != 0 && P->running > 0) {
            ph->unpick(R, target);
            return;
        }
        if (rc != 0) {
            json_t *res = json_object();
            char msg[256];
            snprintf(msg, sizeof msg, "cannot start a worker process: %s", strerror(errno));
            json_object_set_new(res, "error", ah_tr_jstr(msg));
            ph->done(R, target, res, "", 0.0);
            continue;
        }
        P->ws[slot].target = target;
        P->busy[slot] = 1;
        P->running++;
    }
}

/* Waits (at most timeout_ms) for input on any worker's pipes and the wake pipe, and reads it. */
static void wait_input(pool *P, int timeout_ms)
{
    int np = 0;
    if (wake[0] >= 0) {
        P->pf[np].fd = wake[0];
        P->pf[np].events = POLLIN;
        P->slot_of[np++] = -1;
    }
    for (int s = 0; s < P->nw; s++) {
        if (!P->busy[s]) continue;
        if (P->ws[s].res_fd >= 0) {
            P->pf[np].fd = P->ws[s].res_fd;
            P->pf[np].events = POLLIN;
            P->slot_of[np++] = 2 * s;
        }
        if (P->ws[s].out_fd >= 0) {
            P->pf[np].fd = P->ws[s].out_fd;
            P->pf[np].events = POLLIN;
            P->slot_of[np++] = 2 * s + 1;
        }
    }
    int pr = poll(P->pf, (nfds_t)np, timeout_ms);
    for (int k = 0; pr > 0 && k < np; k++) {
        if (!(P->pf[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
        if (P->slot_of[k] < 0) {
            char drain[64];
            while (read(wake[0], drain, sizeof drain) > 0) {
            }
            continue;
        }
        take_input(&P->ws[P->slot_of[k] / 2], P->slot_of[k] % 2);
    }
}

/* Timeouts, exits and the grace after an exit; hands every finished worker's answer on. */
static void check_workers(ah_tr_runner *R, const ah_tr_phase *ph, pool *P)
{
    double t = ah_tr_now();
    for (int s = 0; s < P->nw; s++) {
        if (!P->busy[s]) continue;
        worker *w = &P->ws[s];
        if (!w->exited && has_exited(w)) {
            w->exited = 1;
            w->exited_at = t;
        }
        if (!w->exited && !w->killed && R->to->timeout > 0 && t - w->start > R->to->timeout) {
            kill(-w->pid, SIGKILL); /* the group: the worker and all it started */
            w->killed = 1;
        }
        int open = w->res_fd >= 0 || w->out_fd >= 0;
        if (!w->exited || (open && t - w->exited_at < AH_TR_EXIT_GRACE)) continue;
        json_t *res = finish(w, R->to);
        P->busy[s] = 0;
        P->running--;
        ph->done(R, w->target, res, output_text(w), t - w->start);
        free(w->res.p);
        free(w->out.p);
        memset(w, 0, sizeof *w);
    }
}

/* The runner was told to stop: the signal goes to every worker's group; they get 2 s to end,
 * then SIGKILL; all are reaped. */
static void stop_workers(pool *P, int sig)
{
    for (int s = 0; s < P->nw; s++)
        if (P->busy[s]) kill(-P->ws[s].pid, sig);
    double until = ah_tr_now() + 2.0;
    for (;;) {
        int left = 0;
        for (int s = 0; s < P->nw; s++)
            if (P->busy[s] && !has_exited(&P->ws[s])) left = 1;
        if (!left || ah_tr_now() > until) break;
        nanosleep(&(struct timespec){0, 20000000L}, NULL);
    }
    for (int s = 0; s < P->nw; s++) {
        if (!P->busy[s]) continue;
        worker *w = &P->ws[s];
        kill(-w->pid, SIGKILL);
        close_fd(&w->res_fd);
        close_fd(&w->out_fd);
        while (waitpid(w->pid, NULL, 0) < 0 && errno == EINTR) {
        }
        free(w->res.p);
        free(w->out.p);
        P->busy[s] = 0;
    }
    P->running = 0;
}

int ah_tr_run_pool(ah_tr_runner *R, const ah_tr_phase *ph)
{
    const test_opts *to = R->to;
    if (to->no_fork) {
        ah_tr_job jb;
        size_t target;
        while (ph->pick(R, &jb, &target)) {
            double t0 = ah_tr_now();
            json_t *res = ah_tr_do_job(&jb, R->others, to);
            ph->done(R, target, res, "", ah_tr_now() - t0);
        }
        return 0;
    }
    pool P = {0};
    P.nw = to->jobs;
    P.ws = calloc((size_t)P.nw, sizeof *P.ws);
    P.busy = calloc((size_t)P.nw, sizeof *P.busy);
    P.pf = calloc((size_t)P.nw * 2 + 1, sizeof *P.pf);
    P.slot_of = calloc((size_t)P.nw * 2 + 1, sizeof *P.slot_of);
    if (!P.ws || !P.busy || !P.pf || !P.slot_of) {
        fprintf(stderr, "airhybrid test: out of memory\n");
        exit(2);
    }
    for (;;) {
        start_jobs(R, ph, &P);
        if (caught || P.running == 0) break;
        /* a worker that has exited or closed its pipes is looked at again soon */
        int grace = 0;
        for (int s = 0; s < P.nw; s++)
            grace |= P.busy[s] && (P.ws[s].exited || (P.ws[s].res_fd < 0 && P.ws[s].out_fd < 0));
        wait_input(&P, grace ? 5 : 200);
        check_workers(R, ph, &P);
    }
    int sig = caught;
    if (sig) stop_workers(&P, sig);
    pool_free(&P);
    return sig;
}
