/* script.c — the Lua state: the allocator with a ceiling, the sandbox (an allow-list of the
 * standard library, confined require/dofile/loadfile, text chunks only), the CPU-time budgets
 * (a watchdog thread, a signal and a hook), messages that say what was refused and where, and
 * running files (see script.h, docs/security.md). */
#define _XOPEN_SOURCE 700
#include "script_internal.h"
#include "script_override.h"

#include <errno.h>
#include <stdarg.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- where the shipped Lua library is ---------------------------------------------------- */

static char shipped_lua_dir[PATH_MAX];

static int has_library(const char *dir)
{
    char p[PATH_MAX + 32];
    snprintf(p, sizeof p, "%s/airhybrid/init.lua", dir);
    return access(p, R_OK) == 0;
}

/* Takes dir as the library if it holds airhybrid/init.lua (its real path goes into
 * shipped_lua_dir). */
static int take_library(const char *dir, size_t len)
{
    char cand[PATH_MAX];
    if (len == 0 || len >= sizeof cand) return 0;
    memcpy(cand, dir, len);
    cand[len] = '\0';
    if (has_library(cand) && realpath(cand, shipped_lua_dir)) return 1;
    shipped_lua_dir[0] = '\0'; /* realpath may have written part of a path */
    return 0;
}

/* The first directory of a ':'-separated list that holds the library. */
static int take_from_list(const char *list)
{
    for (const char *p = list; p && *p;) {
        const char *end = strchr(p, ':');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (take_library(p, len)) return 1;
        p = end ? end + 1 : NULL;
    }
    return 0;
}

/* LUA_PATH's templates ("DIR/?.lua;DIR/?/init.lua;;"): the first DIR of a template that ends
 * in "?.lua" or "?/init.lua" and holds the library. */
static int take_from_lua_path(const char *path)
{
    for (const char *p = path; p && *p;) {
        const char *end = strchr(p, ';');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        const char *q = memchr(p, '?', len);
        if (q && q > p && q[-1] == '/') {
            size_t tail = len - (size_t)(q - p);
            if ((tail == 5 && memcmp(q, "?.lua", 5) == 0) ||
                (tail == 10 && memcmp(q, "?/init.lua", 10) == 0))
                if (take_library(p, (size_t)(q - p - 1))) return 1;
        }
        p = end ? end + 1 : NULL;
    }
    return 0;
}

void ah_script_set_lua_dir(const char *dir)
{
    if (!dir || !take_library(dir, strlen(dir))) shipped_lua_dir[0] = '\0';
}

/* Where the library is, in this order (docs/scripting.md, "Where the library is found"):
 * AIRHYBRID_PATH; beside the program (PREFIX/bin/airhybrid -> PREFIX/share/airhybrid/lua);
 * the source tree, only for a program that runs from its build tree (an installed copy never
 * looks there, so a removed or changed checkout cannot change what it runs); LUA_PATH. */
const char *ah_script_lua_dir(void)
{
    if (shipped_lua_dir[0]) return shipped_lua_dir;
    if (take_from_list(getenv("AIRHYBRID_PATH"))) return shipped_lua_dir;
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) *slash = '\0';
        char cand[PATH_MAX + 32];
        snprintf(cand, sizeof cand, "%s/../share/airhybrid/lua", exe);
        if (take_library(cand, strlen(cand))) return shipped_lua_dir;
#if defined AH_SOURCE_LUA_DIR && defined AH_BUILD_DIR
        size_t b = strlen(AH_BUILD_DIR);
        if (strncmp(exe, AH_BUILD_DIR, b) == 0 && (exe[b] == '\0' || exe[b] == '/') &&
            take_library(AH_SOURCE_LUA_DIR, strlen(AH_SOURCE_LUA_DIR)))
            return shipped_lua_dir;
#endif
    }
    if (take_from_lua_path(getenv("LUA_PATH_5_4")) || take_from_lua_path(getenv("LUA_PATH")))
        return shipped_lua_dir;
    return NULL;
}

/* ---- describing values and locations in messages ----------------------------------------- */

const char *ah_lua_describe(lua_State *L, int idx, char *buf, size_t n)
{
    switch (lua_type(L, idx)) {
    case LUA_TNIL: snprintf(buf, n, "nil"); break;
    case LUA_TBOOLEAN: snprintf(buf, n, "%s", lua_toboolean(L, idx) ? "true" : "false"); break;
    case LUA_TNUMBER:
        if (lua_isinteger(L, idx)) snprintf(buf, n, "%lld", (long long)lua_tointeger(L, idx));
        else if (isnan(lua_tonumber(L, idx))) snprintf(buf, n, "nan"); /* not "-nan" */
        else snprintf(buf, n, "%.17g", lua_tonumber(L, idx));
        break;
    case LUA_TSTRING: {
        size_t len, k = 0;
        const char *s = lua_tolstring(L, idx, &len);
        const size_t show = 60; /* enough to recognise a typo, short enough for one line */
        if (n < 16) {
            snprintf(buf, n, "a string");
            break;
        }
        buf[k++] = '"';
        for (size_t i = 0; i < len && i < show && k + 6 < n; i++) {
            unsigned char c = (unsigned char)s[i];
            if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') buf[k++] = (char)c;
            else k += (size_t)snprintf(buf + k, n - k, "\\%u", c);
        }
        buf[k++] = '"';
        buf[k] = '\0';
        if (len > show && k + 32 < n) snprintf(buf + k, n - k, "... (%zu bytes)", len);
        break;
    }
    case LUA_TTABLE: snprintf(buf, n, "a table"); break;
    case LUA_TFUNCTION: snprintf(buf, n, "a function"); break;
    default: snprintf(buf, n, "a %s", luaL_typename(L, idx)); break;
    }
    return buf;
}

/* "file:line" of the innermost Lua function of L (a few levels at most), or "". */
static void script_location(lua_State *L, char *out, size_t n)
{
    lua_Debug ar;
    out[0] = '\0';
    for (int level = 0; level < 8 && lua_getstack(L, level, &ar); level++) {
        if (!lua_getinfo(L, "Sl", &ar)) break;
        if (ar.currentline > 0) {
            snprintf(out, n, "%s:%d", ar.short_src, ar.currentline);
            return;
        }
    }
}

/* ---- memory ceiling ---------------------------------------------------------------------- */

/* Bytes malloc spends on each block besides what was asked for (glibc: the size word, the
 * alignment to 16): counted too, so that a bomb of small objects stays under the ceiling in
 * resident memory and not only in Lua's own count. */
#define BLOCK_OVERHEAD 16

static void *l_alloc(void *ud, void *ptr, size_t osize, size_t nsize)
{
    ah_script *S = ud;
    size_t old = ptr ? osize + BLOCK_OVERHEAD : 0; /* with ptr == NULL, osize is a type tag */
    if (nsize == 0) {
        free(ptr);
        S->mem -= old;
        return NULL;
    }
    nsize += BLOCK_OVERHEAD;
    if (nsize > old && nsize - old > S->mem_limit - S->mem) {
        if (!S->mem_exceeded && S->L && atomic_load_explicit(&S->b_depth, memory_order_relaxed)) {
            /* where the script was: the innermost coroutine being resumed, else the main
             * thread (the call chain is consistent at every allocation point) */
            int k = S->nco;
            script_location(k > 0 ? S->co[k - 1] : S->L, S->mem_where, sizeof S->mem_where);
        }
        S->mem_exceeded = 1;
        return NULL;
    }
    void *p = realloc(ptr, nsize - BLOCK_OVERHEAD);
    if (!p) return NULL;
    S->mem = S->mem - old + nsize;
    if (S->mem > S->mem_peak) S->mem_peak = S->mem;
    return p;
}

int ah_script_account(ah_script *S, long long n)
{
    if (n < 0) {
        size_t r = (size_t)(-n);
        S->mem = r > S->mem ? 0 : S->mem - r;
        return 0;
    }
    if ((size_t)n > S->mem_limit - S->mem) {
        S->mem_exceeded = 1;
        return -1;
    }
    S->mem += (size_t)n;
    if (S->mem > S->mem_peak) S->mem_peak = S->mem;
    return 0;
}

/* ---- budgets: the watchdog, the signal and the hook -------------------------------------- */

static const char *const entry_what[AH_ENTRY_KINDS] = {
    "the scenario file", "the script", "the strategy's setup", "the strategy's init",
    "the strategy call", "the whole run", "closing the Lua state (its finalisers)"};
/* the option that changes each kind's budget */
static const char *const entry_option[AH_ENTRY_KINDS] = {
    "--time-budget S", "--time-budget S", "--time-budget S", "--time-budget S",
    "--time-budget S", "--run-budget S", "--time-budget S"};

/* The scripts of this thread, for the signal handler (which runs on this thread). */
static _Thread_local ah_script *tls_scripts;

static int budget_signal(void)
{
    return SIGRTMIN;
}

static void budget_hook(lua_State *L, lua_Debug *ar);

static void arm(lua_State *L)
{
    lua_sethook(L, budget_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKLINE | LUA_MASKCOUNT, 1);
}

static void on_budget_signal(int sig)
{
    (void)sig;
    int saved = errno;
    for (ah_script *S = tls_scripts; S; S = S->tnext) {
        if (!atomic_exchange(&S->fire_pending, 0) || S->closing) continue;
        arm(S->L);
        for (int i = 0; i < S->nco; i++)
            if (S->co[i]) arm(S->co[i]);
    }
    errno = saved;
}

static pthread_once_t signal_once = PTHREAD_ONCE_INIT, fork_once = PTHREAD_ONCE_INIT;

/* A forked child (the test runner's workers) has no watchdog threads: its copies of this
 * thread's scripts start theirs afresh when they next need one. */
static void after_fork_child(void)
{
    for (ah_script *S = tls_scripts; S; S = S->tnext) {
        if (S->watchdog_state == 1) {
            pthread_mutex_init(&S->wd_mu, NULL); /* the old thread may have held it */
            pthread_condattr_t ca;
            pthread_condattr_init(&ca);
            pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
            pthread_cond_init(&S->wd_cv, &ca);
            pthread_condattr_destroy(&ca);
            S->watchdog_state = 0;
        }
        S->owner = pthread_self();
        S->have_cpu_clock = pthread_getcpuclockid(S->owner, &S->owner_cpu) == 0;
    }
}

static void install_atfork(void)
{
    pthread_atfork(NULL, NULL, after_fork_child);
}

static void install_signal(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_budget_signal;
    sa.sa_flags = SA_RESTART;
    sigemptyset(&sa.sa_mask);
    sigaction(budget_signal(), &sa, NULL);
}

static void budget_hook(lua_State *L, lua_Debug *ar)
{
    (void)ar;
    ah_script *S = ah_script_of(L);
    int lvl = atomic_load(&S->fire_level);
    unsigned long id = atomic_load(&S->fire_id);
    int depth = atomic_load(&S->b_depth);
    if (lvl < 0 || lvl >= depth || lvl >= AH_BUDGET_DEPTH || atomic_load(&S->b_id[lvl]) != id) {
        lua_sethook(L, NULL, 0, 0); /* that entry is over: nothing to stop */
        return;
    }
    if (S->hit_id != id) {
        /* the first place it was caught names the loop; later raises (after a pcall caught
         * the error, or in the thread that resumed a coroutine) repeat the message */
        char where[300];
        script_location(L, where, sizeof where);
        int kind = (int)(id & ((1u << AH_ENTRY_BITS) - 1));
        snprintf(S->hit_msg, sizeof S->hit_msg,
                 "%s%s%s exceeded its time budget of %g s of CPU time (%s changes it)", where,
                 where[0] ? ": " : "", entry_what[kind], S->budget_us[kind] / 1e6,
                 entry_option[kind]);
        S->hit_id = id;
        S->budget_hits++;
    }
    lua_pushstring(L, S->hit_msg);
    ah_lua_tag_error(L, AH_ERR_BUDGET);
    lua_error(L);
}

/* 1 while a budget error is being raised for an entry that is still open.  Errors raised from
 * a hook run the message handlers with hooks off (ldo.c), so while it holds no script code
 * may run as a handler: it could loop where nothing stops it. */
static int budget_firing(ah_script *S)
{
    int lvl = atomic_load(&S->fire_level);
    unsigned long id = atomic_load(&S->fire_id);
    return lvl >= 0 && lvl < AH_BUDGET_DEPTH && lvl < atomic_load(&S->b_depth) &&
           S->hit_id == id && atomic_load(&S->b_id[lvl]) == id;
}

static double cpu_seconds(ah_script *S)
{
    struct timespec ts;
    if (!S->have_cpu_clock || clock_gettime(S->owner_cpu, &ts) != 0) return -1.0;
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The hook cannot run while the Lua thread is inside one long C function (a string pattern
 * that backtracks for minutes, say): past twice the budget plus this grace (the budget itself,
 * kept between 1 and 5 s) the process ends. */
static double hard_stop_after(double budget)
{
    return 2.0 * budget + fmin(5.0, fmax(1.0, budget));
}

static void hard_stop(ah_script *S, int kind)
{
    char msg[512];
    int n = snprintf(msg, sizeof msg,
                     "airhybrid: %s exceeded its time budget of %g s of CPU time and is stuck "
                     "inside %s, where it cannot be interrupted: stopping the program\n",
                     entry_what[kind], S->budget_us[kind] / 1e6,
                     kind == AH_ENTRY_CLOSE ? "a finaliser (__gc)"
                                            : "one library function (such as a string pattern "
                                              "that backtracks without end)");
    if (n > 0) {
        ssize_t w = write(STDERR_FILENO, msg, (size_t)n < sizeof msg ? (size_t)n : sizeof msg);
        (void)w;
    }
    _exit(1);
}

static void *watchdog_main(void *arg)
{
    ah_script *S = arg;
    unsigned long seen_id[AH_BUDGET_DEPTH] = {0};
    double seen_at[AH_BUDGET_DEPTH] = {0};
    int fired_level = -1;
    unsigned long fired_id = 0;
    double last_signal = 0.0;
    pthread_mutex_lock(&S->wd_mu);
    while (!S->wd_stop) {
        struct timespec ts;
        clock_gettime(CLOCK_MONOTONIC, &ts);
        ts.tv_nsec += 10 * 1000 * 1000; /* 10 ms: the budgets' resolution */
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&S->wd_cv, &S->wd_mu, &ts);
        if (S->wd_stop) break;
        int depth = atomic_load_explicit(&S->b_depth, memory_order_acquire);
        if (depth > AH_BUDGET_DEPTH) depth = AH_BUDGET_DEPTH;
        if (depth <= 0) continue;
        double now = cpu_seconds(S);
        if (now < 0) continue;
        for (int i = 0; i < depth; i++) {
            unsigned long id = atomic_load_explicit(&S->b_id[i], memory_order_relaxed);
            if (id != seen_id[i]) {
                seen_id[i] = id;
                seen_at[i] = now;
                continue;
            }
            int kind = (int)(id & ((1u << AH_ENTRY_BITS) - 1));
            long b = S->budget_us[kind];
            double el = now - seen_at[i];
            if (b <= 0 || el * 1e6 < (double)b) continue;
            if (fired_level == i && fired_id == id) {
                if (el > hard_stop_after((double)b / 1e6)) hard_stop(S, kind);
                if (now - last_signal < 0.1) break;
            }
            /* the outermost level past its budget: have the Lua thread arm the hook (again
             * every 0.1 s of CPU while it is still running) */
            fired_level = i;
            fired_id = id;
            last_signal = now;
            atomic_store(&S->fire_level, i);
            atomic_store(&S->fire_id, id);
            atomic_store(&S->fire_pending, 1);
            pthread_kill(S->owner, budget_signal());
            break;
        }
    }
    pthread_mutex_unlock(&S->wd_mu);
    return NULL;
}

static void start_watchdog(ah_script *S)
{
    int any = 0;
    for (int k = 0; k < AH_ENTRY_KINDS; k++) any |= S->budget_us[k] > 0;
    if (!any || !S->have_cpu_clock) {
        S->watchdog_state = -1;
        return;
    }
    pthread_once(&signal_once, install_signal);
    /* the watchdog never takes the signal itself */
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, budget_signal());
    pthread_sigmask(SIG_BLOCK, &block, &old);
    int rc = pthread_create(&S->watchdog, NULL, watchdog_main, S);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    S->watchdog_state = rc == 0 ? 1 : -1;
    if (rc != 0)
        fprintf(stderr, "airhybrid: warning: no watchdog thread (%s): scripts run without a "
                        "time budget\n",
                strerror(rc));
}

int ah_budget_enter(ah_script *S, ah_entry_kind kind)
{
    if (S->watchdog_state == 0) start_watchdog(S);
    int d = atomic_load_explicit(&S->b_depth, memory_order_relaxed);
    if (d < AH_BUDGET_DEPTH)
        atomic_store_explicit(&S->b_id[d], (++S->b_counter << AH_ENTRY_BITS) | (unsigned)kind,
                              memory_order_relaxed);
    S->mem_exceeded = 0;
    S->mem_where[0] = '\0';
    atomic_store_explicit(&S->b_depth, d + 1, memory_order_release);
    return d;
}

/* ---- error messages ---------------------------------------------------------------------- */

/* A registry key: the last tagged error object, kept alive while it is the tagged one. */
static const char tag_anchor = 0;

void ah_lua_tag_error(lua_State *L, ah_status st)
{
    ah_script *S = ah_script_of(L);
    S->tag_obj = lua_topointer(L, -1);
    S->tag_status = st;
    lua_pushvalue(L, -1);
    lua_rawsetp(L, LUA_REGISTRYINDEX, &tag_anchor);
}

ah_status ah_lua_error_status(lua_State *L, int idx)
{
    ah_script *S = ah_script_of(L);
    const void *p = lua_topointer(L, idx);
    if (p && p == S->tag_obj) return S->tag_status;
    /* Lua's own memory error is one preallocated string, whatever the allocation was */
    if (p && p == S->memerr_obj && S->mem_exceeded) return AH_ERR_NOMEM;
    return AH_ERR_SCRIPT;
}

int ah_lua_status_error(lua_State *L, ah_status st, const char *msg)
{
    luaL_where(L, 1); /* as luaL_error: the caller's position */
    lua_pushstring(L, msg);
    lua_concat(L, 2);
    ah_lua_tag_error(L, st);
    return lua_error(L);
}

ah_status ah_script_error(lua_State *L, int status, unsigned hits, char *err, size_t errsz)
{
    ah_script *S = ah_script_of(L);
    const char *m = lua_tostring(L, -1);
    ah_status tag = ah_lua_error_status(L, -1);
    if (status == LUA_ERRMEM || (tag == AH_ERR_NOMEM && lua_topointer(L, -1) == S->memerr_obj)) {
        return ah_errf(AH_ERR_NOMEM, err, errsz,
                       "%s%sthe script reached its memory ceiling of %g MiB (--memory-limit MIB "
                       "changes it)",
                       S->mem_where, S->mem_where[0] ? ": " : "",
                       (double)S->mem_limit / 1048576.0);
    }
    ah_errf(AH_ERR_SCRIPT, err, errsz, "%s", m ? m : "(an error without a message)");
    if (tag == AH_ERR_BUDGET) return S->budget_hits != hits ? AH_ERR_BUDGET : AH_ERR_SCRIPT;
    if (tag != AH_ERR_SCRIPT) return tag;
    return S->mem_exceeded ? AH_ERR_NOMEM : AH_ERR_SCRIPT;
}

ah_status ah_script_pcall(ah_script *S, int nargs, int nres, ah_entry_kind kind, char *err,
                          size_t errsz)
{
    lua_State *L = S->L;
    const int fn = lua_gettop(L) - nargs;
    lua_pushcfunction(L, ah_lua_msgh);
    lua_insert(L, fn);
    unsigned hits = S->budget_hits;
    int level = kind < AH_ENTRY_KINDS ? ah_budget_enter(S, kind) : -1;
    int rc = ah_lua_pcall(L, nargs, nres, fn);
    ah_status st = AH_OK;
    if (rc != LUA_OK) {
        st = ah_script_error(L, rc, hits, err, errsz);
        lua_settop(L, fn - 1);
    } else {
        lua_remove(L, fn);
    }
    if (level >= 0) ah_budget_leave(S, level);
    assert(lua_gettop(L) == fn - 1 + (st ? 0 : nres));
    return st;
}

/* Error texts longer than MSG_MAX are cut to their first MSG_CUT bytes (a script can raise a
 * 100 MB string; the cut must leave room for the traceback in a step's 512-byte message). */
#define MSG_MAX 2000
#define MSG_CUT 200

/* The message handler proper; ah_lua_msgh marks its result with the status the error object
 * carried. */
static int msgh_text(lua_State *L, ah_script *S, ah_status kind)
{
    size_t len = 0;
    const char *msg = NULL;
    if (lua_type(L, 1) == LUA_TSTRING || lua_type(L, 1) == LUA_TNUMBER) {
        msg = lua_tolstring(L, 1, &len);
    } else if (!budget_firing(S) && luaL_getmetafield(L, 1, "__tostring") == LUA_TFUNCTION) {
        /* run it protected: an error object whose __tostring fails again must not turn the
         * report into "error in error handling" */
        lua_pushvalue(L, 1);
        if (ah_lua_pcall(L, 1, 1, 0) == LUA_OK && lua_type(L, -1) == LUA_TSTRING)
            msg = lua_tolstring(L, -1, &len);
    }
    if (msg == NULL) {
        char d[80];
        msg = lua_pushfstring(L, "(error object is %s)", ah_lua_describe(L, 1, d, sizeof d));
        len = strlen(msg);
    }
    if (strstr(msg, "\nstack traceback:") || (S && S->plain_msg[0] && strcmp(msg, S->plain_msg) == 0)) {
        /* raised again by an inner entry, or an input error that is one line: keep it */
        lua_pushstring(L, msg);
        return 1;
    }
    /* control characters (terminal escapes) become '?'; the text is shortened */
    char buf[MSG_MAX + 64];
    size_t k = 0, keep = len > MSG_MAX ? MSG_CUT : len;
    for (size_t i = 0; i < keep; i++) {
        unsigned char c = (unsigned char)msg[i];
        buf[k++] = (c < 0x20 && c != '\n' && c != '\t') || c == 0x7f ? '?' : (char)c;
    }
    buf[k] = '\0';
    if (len > MSG_MAX) snprintf(buf + k, sizeof buf - k, "... (%zu bytes in all)", len);
    if (S && S->mem_exceeded && kind != AH_ERR_NOMEM) {
        size_t b = strlen(buf);
        snprintf(buf + b, sizeof buf - b, " (memory ceiling of %g MiB reached)",
                 (double)S->mem_limit / 1048576.0);
    }
    /* the traceback without the anonymous C frames (our own protected calls), and none at
     * all when nothing else is left (a refused field, a memory error) */
    luaL_traceback(L, L, "", 1);
    const char *tb = lua_tostring(L, -1);
    luaL_Buffer out;
    luaL_buffinit(L, &out);
    luaL_addstring(&out, buf);
    static const char anon[] = "\n\t[C]: in ?", tail[] = "\n\t(...tail calls...)";
    int lines = 0;
    const char *p = strstr(tb, "stack traceback:");
    for (p = p ? strchr(p, '\n') : NULL; p && *p;) {
        const char *e = strchr(p + 1, '\n');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (!(n == sizeof anon - 1 && memcmp(p, anon, n) == 0) &&
            !(n == sizeof tail - 1 && memcmp(p, tail, n) == 0)) {
            if (lines++ == 0) luaL_addstring(&out, "\nstack traceback:");
            luaL_addlstring(&out, p, n);
        }
        p = e;
    }
    luaL_pushresult(&out);
    return 1;
}

int ah_lua_msgh(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    ah_status kind = ah_lua_error_status(L, 1);
    msgh_text(L, S, kind);
    if (kind != AH_ERR_SCRIPT) ah_lua_tag_error(L, kind);
    return 1;
}

/* ---- paths ------------------------------------------------------------------------------- */

int ah_script_add_root(ah_script *S, const char *dir)
{
    char r[PATH_MAX];
    if (!realpath(dir, r)) return -1;
    for (int i = 0; i < S->nroots; i++)
        if (strcmp(S->roots[i], r) == 0) return 0;
    if (S->nroots >= AH_MAX_ROOTS) return -1;
    memcpy(S->roots[S->nroots++], r, sizeof r);
    return 0;
}

static int below(const char *path, const char *root)
{
    size_t n = strlen(root);
    if (n == 1 && root[0] == '/') return 1;
    return strncmp(path, root, n) == 0 && (path[n] == '/' || path[n] == '\0');
}

int ah_script_path_allowed(ah_script *S, const char *path, char *resolved, char *err,
                           size_t errsz)
{
    if (!realpath(path, resolved)) {
        snprintf(err, errsz, "cannot open '%s': %s", path, strerror(errno));
        return -1;
    }
    if (S->opts.trusted) return 0;
    for (int i = 0; i < S->nroots; i++)
        if (below(resolved, S->roots[i])) return 0;
    char roots[1024] = "";
    for (int i = 0; i < S->nroots; i++) {
        size_t k = strlen(roots);
        snprintf(roots + k, sizeof roots - k, "%s%s", i ? ", " : "", S->roots[i]);
    }
    int link = strcmp(resolved, path) != 0;
    snprintf(err, errsz,
             "refused to read '%s'%s%s%s: the sandbox reads only below %s (the scenario's "
             "directory, the shipped Lua library and --cycles directories; --trust lifts it)",
             path, link ? " (it resolves to '" : "", link ? resolved : "", link ? "')" : "",
             roots);
    return -1;
}

int ah_script_read(ah_script *S, const char *path, char **buf, size_t *len, char *resolved,
                   char *err, size_t errsz)
{
    if (ah_script_path_allowed(S, path, resolved, err, errsz)) return -1;
    struct stat st;
    if (stat(resolved, &st) != 0 || !S_ISREG(st.st_mode)) {
        snprintf(err, errsz, "cannot read '%s': not a regular file", path);
        return -1;
    }
    if ((unsigned long long)st.st_size >= S->mem_limit) {
        snprintf(err, errsz,
                 "refused to read '%s': it is %.1f MiB, more than the memory ceiling of %g MiB",
                 path, (double)st.st_size / 1048576.0, (double)S->mem_limit / 1048576.0);
        return -1;
    }
    FILE *f = fopen(resolved, "rb");
    if (!f) {
        snprintf(err, errsz, "cannot open '%s': %s", path, strerror(errno));
        return -1;
    }
    size_t cap = (size_t)st.st_size + 1, n = 0;
    char *b = malloc(cap);
    if (!b) {
        fclose(f);
        snprintf(err, errsz, "out of memory reading '%s'", path);
        return -1;
    }
    n = fread(b, 1, cap - 1, f);
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(b);
        snprintf(err, errsz, "cannot read '%s'", path);
        return -1;
    }
    b[n] = '\0';
    *buf = b;
    *len = n;
    return 0;
}

/* A loaded file's chunk, run as a budget level of its own: every file a script loads (the
 * scenario, require, dofile, loadfile, whoever calls ah_script_loadfile) is stopped when it
 * runs past the load budget.  Upvalue 1: the chunk; 2: the entry kind. */
static int budgeted_chunk(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    int nargs = lua_gettop(L);
    lua_pushcfunction(L, ah_lua_msgh);
    lua_insert(L, 1);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 2); /* msgh, chunk, args... */
    int level = ah_budget_enter(S, (ah_entry_kind)lua_tointeger(L, lua_upvalueindex(2)));
    int rc = ah_lua_pcall(L, nargs, LUA_MULTRET, 1);
    if (rc == LUA_ERRMEM) {
        char m[512];
        ah_script_error(L, rc, S->budget_hits, m, sizeof m);
        ah_budget_leave(S, level);
        S->mem_exceeded = 1; /* still true for the caller's classification */
        lua_pushstring(L, m);
        ah_lua_tag_error(L, AH_ERR_NOMEM);
        return lua_error(L);
    }
    ah_budget_leave(S, level);
    if (rc != LUA_OK) return lua_error(L);
    return lua_gettop(L) - 1;
}

/* Pushes the budgeted chunk of the file onto L (the calling thread, maybe a coroutine). */
static int loadfile_kind(ah_script *S, lua_State *L, const char *path, ah_entry_kind kind)
{
    char resolved[PATH_MAX], err[PATH_MAX + 1024];
    char *buf;
    size_t len;
    if (ah_script_read(S, path, &buf, &len, resolved, err, sizeof err)) {
        lua_pushstring(L, err);
        return LUA_ERRFILE;
    }
    if (len > 0 && buf[0] == LUA_SIGNATURE[0]) {
        free(buf);
        lua_pushfstring(L, "refused to load '%s': precompiled (binary) chunks are not allowed, "
                           "only Lua source text",
                        path);
        return LUA_ERRSYNTAX;
    }
    const char *b = buf;
    if (len >= 1 && buf[0] == '#') { /* skip a #! line as lua.c does */
        while (len > 0 && *b != '\n') b++, len--;
    }
    char chunk[PATH_MAX + 1];
    snprintf(chunk, sizeof chunk, "@%s", path);
    int rc = luaL_loadbufferx(L, b, len, chunk, "t");
    free(buf);
    if (rc != LUA_OK) return rc;
    if (S->nloaded < AH_MAX_LOADED) snprintf(S->loaded[S->nloaded++], PATH_MAX, "%s", resolved);
    lua_pushinteger(L, kind);
    lua_pushcclosure(L, budgeted_chunk, 2);
    return LUA_OK;
}

int ah_script_loadfile(ah_script *S, const char *path)
{
    return loadfile_kind(S, S->L, path, AH_ENTRY_LOAD);
}

/* ---- the confined library functions ------------------------------------------------------ */

/* The directory of the innermost Lua function loaded from a file, for relative paths. */
static void caller_dir(lua_State *L, char *dir, size_t n)
{
    lua_Debug ar;
    snprintf(dir, n, ".");
    for (int level = 1; lua_getstack(L, level, &ar); level++) {
        lua_getinfo(L, "S", &ar);
        if (ar.source[0] == '@') {
            snprintf(dir, n, "%s", ar.source + 1);
            char *slash = strrchr(dir, '/');
            if (slash) *slash = '\0';
            else snprintf(dir, n, ".");
            return;
        }
    }
}

static void resolve_relative(lua_State *L, const char *name, char *out, size_t n)
{
    if (name[0] == '/') {
        snprintf(out, n, "%s", name);
        return;
    }
    char dir[PATH_MAX];
    caller_dir(L, dir, sizeof dir);
    snprintf(out, n, "%s/%s", dir, name);
}

int ah_lua_error_as(lua_State *L, ah_status rc, const char *fmt, ...)
{
    char msg[4096]; /* a --set error lists a strategy's parameters */
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return ah_lua_status_error(L, rc, msg);
}

int ah_lua_plain_error(lua_State *L, const char *fmt, ...)
{
    ah_script *S = ah_script_of(L);
    char msg[sizeof S->plain_msg];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    luaL_where(L, 1);
    lua_pushstring(L, msg);
    lua_concat(L, 2);
    snprintf(S->plain_msg, sizeof S->plain_msg, "%s", lua_tostring(L, -1));
    return lua_error(L);
}

const char *ah_lua_check_name(lua_State *L, int idx, const char *what)
{
    size_t len;
    const char *name = luaL_checklstring(L, idx, &len);
    if (strlen(name) != len) {
        char d[120];
        luaL_error(L, "%s: refused the name %s: it holds a NUL byte, which would cut it short",
                   what, ah_lua_describe(L, idx, d, sizeof d));
    }
    return name;
}

static int l_dofile(lua_State *L)
{
    const char *name = ah_lua_check_name(L, 1, "dofile");
    char path[2 * PATH_MAX];
    resolve_relative(L, name, path, sizeof path);
    lua_settop(L, 1);
    if (loadfile_kind(ah_script_of(L), L, path, AH_ENTRY_LOAD) != LUA_OK)
        return luaL_error(L, "%s", lua_tostring(L, -1)); /* with the caller's file:line */
    lua_call(L, 0, LUA_MULTRET);
    if (lua_gettop(L) >= 2) ah_lua_anchor_cycle(L, 2, path); /* cycle = "x.csv" of a base */
    return lua_gettop(L) - 1;
}

static int l_loadfile(lua_State *L)
{
    const char *name = ah_lua_check_name(L, 1, "loadfile");
    char path[2 * PATH_MAX];
    resolve_relative(L, name, path, sizeof path);
    int env = !lua_isnone(L, 3);
    if (loadfile_kind(ah_script_of(L), L, path, AH_ENTRY_LOAD) != LUA_OK) {
        luaL_where(L, 1);
        lua_insert(L, -2);
        lua_concat(L, 2);
        luaL_pushfail(L);
        lua_insert(L, -2);
        return 2;
    }
    if (env) { /* the chunk is upvalue 1 of the budget closure; its _ENV is the chunk's 1st */
        lua_getupvalue(L, -1, 1);
        lua_pushvalue(L, 3);
        if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
        lua_pop(L, 1);
    }
    return 1;
}

/* load() for text chunks only, whatever mode the caller asks for. */
static int l_load(lua_State *L)
{
    size_t len;
    const char *s;
    int env = !lua_isnone(L, 4);
    int reader = lua_type(L, 1) == LUA_TFUNCTION;
    if (reader) {
        /* a reader function: collect the pieces (bounded by the memory ceiling) */
        luaL_Buffer b;
        lua_settop(L, 4);
        luaL_buffinit(L, &b);
        for (;;) {
            lua_pushvalue(L, 1);
            lua_call(L, 0, 1);
            if (lua_isnil(L, -1)) {
                lua_pop(L, 1);
                break;
            }
            if (lua_type(L, -1) != LUA_TSTRING)
                return luaL_error(L, "load: the reader function must return a string");
            if (lua_rawlen(L, -1) == 0) {
                lua_pop(L, 1);
                break;
            }
            luaL_addvalue(&b);
        }
        luaL_pushresult(&b);
        lua_replace(L, 1);
    }
    s = lua_tolstring(L, 1, &len);
    if (!s) return luaL_error(L, "load: a string or a reader function is expected");
    if (len > 0 && s[0] == LUA_SIGNATURE[0])
        return luaL_error(L, "load: refused a precompiled (binary) chunk: the sandbox loads "
                             "only Lua source text");
    const char *chunk = luaL_optstring(L, 2, lua_type(L, 1) == LUA_TSTRING && !reader ? s
                                                                                   : "=(load)");
    char name[128];
    if (chunk[0] == '@') { /* a string chunk does not get to claim it is a file */
        snprintf(name, sizeof name, "=%s", chunk + 1);
        chunk = name;
    }
    int rc = luaL_loadbufferx(L, s, len, chunk, "t");
    if (rc != LUA_OK) {
        luaL_pushfail(L);
        lua_insert(L, -2);
        return 2;
    }
    if (env) {
        lua_pushvalue(L, 4);
        if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
    }
    return 1;
}

/* package.searchers[2]: modules from the shipped library and the roots, text only. */
static int l_searcher(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    const char *name = ah_lua_check_name(L, 1, "require");
    char rel[PATH_MAX], path[2 * PATH_MAX];
    size_t n = strlen(name);
    if (n == 0 || n >= sizeof rel - 16) return 0;
    for (size_t i = 0; i <= n; i++) rel[i] = name[i] == '.' ? '/' : name[i];
    if (strstr(rel, "//") || rel[0] == '/' || strstr(name, "..")) {
        lua_pushfstring(L, "\n\tmodule name '%s' is refused: a name is words joined by dots, "
                           "below the scenario's directory or the shipped library",
                        name);
        return 1;
    }
    luaL_Buffer tried;
    luaL_buffinit(L, &tried);
    for (int r = -1; r < S->nroots; r++) {
        const char *root = r < 0 ? ah_script_lua_dir() : S->roots[r];
        if (!root) continue;
        const char *fmt[] = {"%s/%s.lua", "%s/%s/init.lua"};
        for (int k = 0; k < 2; k++) {
            snprintf(path, sizeof path, fmt[k], root, rel);
            if (access(path, R_OK) != 0) {
                lua_pushfstring(L, "\n\tno file '%s'", path);
                luaL_addvalue(&tried);
                continue;
            }
            if (loadfile_kind(S, L, path, AH_ENTRY_LOAD) != LUA_OK)
                return luaL_error(L, "error loading module '%s' from '%s':\n\t%s", name, path,
                                  lua_tostring(L, -1));
            lua_pushstring(L, path);
            return 2;
        }
    }
    luaL_pushresult(&tried);
    return 1;
}

/* print() to stdout, or to stderr in scenario runs, where stdout carries JSON or CSV that a
 * strategy must not be able to write into. */
static int l_print(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    FILE *f = S && S->print_stderr ? stderr : stdout;
    int n = lua_gettop(L);
    for (int i = 1; i <= n; i++) {
        size_t len;
        const char *s = luaL_tolstring(L, i, &len);
        if (i > 1) fputc('\t', f);
        fwrite(s, 1, len, f);
        lua_pop(L, 1);
    }
    fputc('\n', f);
    fflush(f);
    return 0;
}

/* setmetatable() without __gc: finalizers run with hooks off (lgc.c), so no budget could stop
 * one, and they would run again at lua_close. */
static int l_setmetatable(lua_State *L)
{
    int t = lua_type(L, 2);
    luaL_checktype(L, 1, LUA_TTABLE);
    luaL_argexpected(L, t == LUA_TNIL || t == LUA_TTABLE, 2, "nil or table");
    if (t == LUA_TTABLE) {
        lua_pushliteral(L, "__gc");
        if (lua_rawget(L, 2) != LUA_TNIL)
            return luaL_error(L, "setmetatable: refused a metatable with __gc: finalizers run "
                                 "where the time budget cannot stop them (--trust lifts it)");
        lua_pop(L, 1);
    }
    if (luaL_getmetafield(L, 1, "__metatable") != LUA_TNIL)
        return luaL_error(L, "cannot change a protected metatable");
    lua_settop(L, 2);
    lua_setmetatable(L, 1);
    return 1;
}

/* table.move over a bounded range: its loop runs in C, where no hook can stop it. */
#define MOVE_MAX ((lua_Integer)1 << 24)

static int l_table_move(lua_State *L)
{
    lua_Integer f = luaL_checkinteger(L, 2), e = luaL_checkinteger(L, 3);
    if (e >= f && (f <= 0 ? e >= MOVE_MAX + f : e - f >= MOVE_MAX))
        return luaL_error(L, "table.move: refused to move more than %d elements in the sandbox",
                          (int)MOVE_MAX);
    int n = lua_gettop(L);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 1);
    lua_call(L, n, 1);
    return 1;
}

/* ---- coroutines the budget can reach --------------------------------------------------- *
 * A hook belongs to one Lua thread: the signal handler arms the main thread and every
 * coroutine being resumed, so resume, wrap and close (which runs __close handlers in the
 * coroutine) keep a stack of them.  The rest follows lcorolib.c. */

static int co_push(ah_script *S, lua_State *co)
{
    if (S->nco >= AH_MAX_COROUTINES) return -1;
    S->co[S->nco] = co;
    atomic_signal_fence(memory_order_seq_cst);
    S->nco++;
    return 0;
}

static void co_pop(ah_script *S)
{
    S->nco--;
    atomic_signal_fence(memory_order_seq_cst);
    S->co[S->nco] = NULL;
}

static int auxresume(lua_State *L, lua_State *co, int narg)
{
    ah_script *S = ah_script_of(L);
    int status, nres;
    if (!lua_checkstack(co, narg)) {
        lua_pushliteral(L, "too many arguments to resume");
        return -1;
    }
    if (co_push(S, co)) {
        lua_pushfstring(L, "coroutines resumed more than %d deep", AH_MAX_COROUTINES);
        return -1;
    }
    lua_xmove(L, co, narg);
    status = lua_resume(co, L, narg, &nres);
    co_pop(S);
    if (status == LUA_OK || status == LUA_YIELD) {
        if (!lua_checkstack(L, nres + 1)) {
            lua_pop(co, nres);
            lua_pushliteral(L, "too many results to resume");
            return -1;
        }
        lua_xmove(co, L, nres);
        return nres;
    }
    lua_xmove(co, L, 1);
    return -1;
}

static lua_State *getco(lua_State *L)
{
    lua_State *co = lua_tothread(L, 1);
    luaL_argexpected(L, co, 1, "coroutine");
    return co;
}

static int l_coresume(lua_State *L)
{
    lua_State *co = getco(L);
    int r = auxresume(L, co, lua_gettop(L) - 1);
    if (r < 0) {
        lua_pushboolean(L, 0);
        lua_insert(L, -2);
        return 2;
    }
    lua_pushboolean(L, 1);
    lua_insert(L, -(r + 1));
    return r + 1;
}

static int auxwrap(lua_State *L)
{
    lua_State *co = lua_tothread(L, lua_upvalueindex(1));
    int r = auxresume(L, co, lua_gettop(L));
    if (r < 0) {
        int stat = lua_status(co);
        if (stat != LUA_OK && stat != LUA_YIELD) {
            ah_script *S = ah_script_of(L);
            if (co_push(S, co) == 0) {
                stat = lua_resetthread(co); /* runs its __close handlers */
                co_pop(S);
            }
            lua_xmove(co, L, 1);
        }
        if (stat != LUA_ERRMEM && lua_type(L, -1) == LUA_TSTRING) {
            luaL_where(L, 1);
            lua_insert(L, -2);
            lua_concat(L, 2);
        }
        return lua_error(L);
    }
    return r;
}

static int l_cowrap(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TFUNCTION);
    lua_State *NL = lua_newthread(L);
    lua_pushvalue(L, 1);
    lua_xmove(L, NL, 1);
    lua_pushcclosure(L, auxwrap, 1);
    return 1;
}

/* coroutine.close: the original, with the coroutine on the stack of reachable threads. */
static int l_coclose(lua_State *L)
{
    lua_State *co = getco(L);
    ah_script *S = ah_script_of(L);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushvalue(L, 1);
    if (co_push(S, co)) return luaL_error(L, "coroutines nested too deeply");
    int rc = ah_lua_pcall(L, 1, LUA_MULTRET, 0);
    co_pop(S);
    if (rc != LUA_OK) return lua_error(L);
    return lua_gettop(L) - 1;
}

/* xpcall's handler runs the script's own only when no budget error is on its way up. */
static int xpcall_handler(lua_State *L)
{
    if (budget_firing(ah_script_of(L))) return 1;
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 1);
    lua_call(L, lua_gettop(L) - 1, 1);
    return 1;
}

static int l_xpcall(lua_State *L)
{
    int n = lua_gettop(L);
    luaL_checktype(L, 2, LUA_TFUNCTION);
    lua_pushvalue(L, lua_upvalueindex(1)); /* the original xpcall */
    lua_pushvalue(L, 1);
    lua_pushvalue(L, 2);
    lua_pushcclosure(L, xpcall_handler, 1);
    for (int i = 3; i <= n; i++) lua_pushvalue(L, i);
    lua_call(L, n, LUA_MULTRET);
    return lua_gettop(L) - n;
}

static void wrap_coroutines(lua_State *L)
{
    lua_getglobal(L, "xpcall");
    lua_pushcclosure(L, l_xpcall, 1);
    lua_setglobal(L, "xpcall");
    lua_getglobal(L, LUA_COLIBNAME);
    lua_pushcfunction(L, l_coresume);
    lua_setfield(L, -2, "resume");
    lua_pushcfunction(L, l_cowrap);
    lua_setfield(L, -2, "wrap");
    lua_getfield(L, -1, "close");
    lua_pushcclosure(L, l_coclose, 1);
    lua_setfield(L, -2, "close");
    lua_pop(L, 1);
}

/* __index of the sandbox's os table: os.execute, os.getenv, os.remove... are refused by name
 * (other names are simply absent). */
static int l_os_refused(lua_State *L)
{
    static const char *const refused[] = {"execute", "exit",      "getenv", "remove",
                                          "rename",  "setlocale", "tmpname"};
    const char *k = lua_tostring(L, 2);
    for (size_t i = 0; k && i < sizeof refused / sizeof refused[0]; i++)
        if (strcmp(k, refused[i]) == 0)
            return luaL_error(L, "os.%s is refused in the sandbox: only os.clock, os.time, "
                                 "os.date and os.difftime are available (--trust lifts it)",
                              k);
    return 0;
}

/* ---- opening the libraries --------------------------------------------------------------- */

/* __index of the sandbox's globals: the libraries the sandbox removed say so by name (any
 * other missing global is nil, as in plain Lua). */
static int l_global_removed(lua_State *L)
{
    static const char *const removed[] = {"io", "debug"};
    const char *k = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : NULL;
    for (size_t i = 0; k && i < sizeof removed / sizeof removed[0]; i++)
        if (strcmp(k, removed[i]) == 0)
            return luaL_error(L, "%s was removed by the sandbox: untrusted scripts cannot touch "
                                 "files or the interpreter (--trust lifts it)",
                              k);
    return 0;
}

/* Every metatable made in C carries __metatable, so getmetatable hands out no table a script
 * could add a __gc (or anything else) to; here the shared one of strings and the globals'. */
static void protect_shared_metatables(lua_State *L)
{
    lua_pushliteral(L, "");
    if (lua_getmetatable(L, -1)) {
        lua_pushliteral(L, "the strings' metatable (protected)");
        lua_setfield(L, -2, "__metatable");
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    lua_pushglobaltable(L);
    lua_createtable(L, 0, 2);
    lua_pushcfunction(L, l_global_removed);
    lua_setfield(L, -2, "__index");
    lua_pushliteral(L, "the sandbox's globals (protected)");
    lua_setfield(L, -2, "__metatable");
    lua_setmetatable(L, -2);
    lua_pop(L, 1);
}

static void open_sandboxed(lua_State *L)
{
    static const luaL_Reg libs[] = {
        {LUA_GNAME, luaopen_base},       {LUA_LOADLIBNAME, luaopen_package},
        {LUA_COLIBNAME, luaopen_coroutine}, {LUA_TABLIBNAME, luaopen_table},
        {LUA_STRLIBNAME, luaopen_string}, {LUA_MATHLIBNAME, luaopen_math},
        {LUA_UTF8LIBNAME, luaopen_utf8},  {NULL, NULL},
    };
    for (const luaL_Reg *l = libs; l->func; l++) {
        luaL_requiref(L, l->name, l->func, 1);
        lua_pop(L, 1);
    }
    /* base without raw file access; load for text only; no finalizers; print kept off a
     * scenario run's stdout */
    lua_pushcfunction(L, l_dofile);
    lua_setglobal(L, "dofile");
    lua_pushcfunction(L, l_loadfile);
    lua_setglobal(L, "loadfile");
    lua_pushcfunction(L, l_load);
    lua_setglobal(L, "load");
    lua_pushcfunction(L, l_print);
    lua_setglobal(L, "print");
    lua_pushcfunction(L, l_setmetatable);
    lua_setglobal(L, "setmetatable");
    lua_getglobal(L, LUA_TABLIBNAME);
    lua_getfield(L, -1, "move");
    lua_pushcclosure(L, l_table_move, 1);
    lua_setfield(L, -2, "move");
    lua_pop(L, 1);
    /* os: the clocks only (the full library is opened unregistered and dropped); the rest
     * says why it is missing */
    lua_pushcfunction(L, luaopen_os);
    lua_call(L, 0, 1);
    lua_createtable(L, 0, 4);
    static const char *const keep[] = {"clock", "time", "date", "difftime"};
    for (int i = 0; i < 4; i++) {
        lua_getfield(L, -2, keep[i]);
        lua_setfield(L, -2, keep[i]);
    }
    lua_createtable(L, 0, 2);
    lua_pushcfunction(L, l_os_refused);
    lua_setfield(L, -2, "__index");
    lua_pushliteral(L, "the sandbox's os (protected)");
    lua_setfield(L, -2, "__metatable");
    lua_setmetatable(L, -2);
    lua_setglobal(L, "os");
    lua_pop(L, 1);
    /* package: no C loaders, no search path outside the roots */
    lua_getglobal(L, "package");
    lua_pushnil(L);
    lua_setfield(L, -2, "loadlib");
    lua_pushstring(L, "");
    lua_setfield(L, -2, "cpath");
    lua_pushstring(L, "");
    lua_setfield(L, -2, "path");
    lua_pushnil(L);
    lua_setfield(L, -2, "searchpath");
    lua_getfield(L, -1, "searchers"); /* package, searchers */
    lua_createtable(L, 2, 0);         /* package, searchers, new */
    lua_rawgeti(L, -2, 1);            /* the preload searcher */
    lua_rawseti(L, -2, 1);
    lua_pushcfunction(L, l_searcher);
    lua_rawseti(L, -2, 2);
    lua_setfield(L, -3, "searchers"); /* package.searchers = {preload, confined} */
    lua_pop(L, 2);
    protect_shared_metatables(L);
}

static void open_trusted(lua_State *L)
{
    luaL_openlibs(L);
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "searchers");
    lua_pushcfunction(L, l_searcher); /* the shipped library first, then the usual path */
    for (lua_Integer i = (lua_Integer)luaL_len(L, -2); i >= 2; i--) {
        lua_rawgeti(L, -2, i);
        lua_rawseti(L, -3, i + 1);
    }
    lua_rawseti(L, -2, 2);
    lua_pop(L, 2);
    /* dofile/loadfile resolve relative paths against the calling file, as in the sandbox, so
     * that composed scenarios (dofile("base.lua")) behave the same trusted or not */
    lua_pushcfunction(L, l_dofile);
    lua_setglobal(L, "dofile");
    lua_pushcfunction(L, l_loadfile);
    lua_setglobal(L, "loadfile");
}

#define REQUIRE_KEY "airhybrid.require"

static int l_require(lua_State *L)
{
    ah_lua_check_name(L, 1, "require");
    lua_settop(L, 1);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_insert(L, 1);
    lua_call(L, 1, LUA_MULTRET);
    return lua_gettop(L);
}

void ah_lua_push_require(lua_State *L)
{
    lua_getfield(L, LUA_REGISTRYINDEX, REQUIRE_KEY);
}

static int open_protected(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    if (S->opts.trusted) open_trusted(L);
    else open_sandboxed(L);
    wrap_coroutines(L);
    /* math.random starts from the same seed every run, so outputs are reproducible */
    lua_getglobal(L, LUA_MATHLIBNAME);
    lua_getfield(L, -1, "randomseed");
    lua_pushinteger(L, 0);
    lua_call(L, 1, 0);
    lua_pop(L, 1);
    lua_getglobal(L, "require");
    lua_pushvalue(L, -1);
    lua_setfield(L, LUA_REGISTRYINDEX, REQUIRE_KEY);
    /* the script's require refuses a name with a NUL first: Lua's own looks the name up in
     * package.loaded as a C string, cut at the NUL */
    lua_pushcclosure(L, l_require, 1);
    lua_setglobal(L, "require");
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_PRELOAD_TABLE);
    lua_pushcfunction(L, ah_luaopen_core);
    lua_setfield(L, -2, "airhybrid.core");
    lua_pop(L, 1);
    return 0;
}

void ah_script_opts_defaults(ah_script_opts *o)
{
    memset(o, 0, sizeof *o);
    o->memory_limit = (size_t)256 << 20;
    o->time_budget = 10.0;
    o->call_budget = 1.0;
}

static long budget_us(double s, double dflt)
{
    if (s == 0.0) s = dflt;
    if (!(s > 0.0)) return 0; /* negative or NaN: none */
    if (s > 1e9) return 0;    /* effectively none */
    long us = (long)(s * 1e6);
    return us > 0 ? us : 1;
}

ah_status ah_script_new(ah_script **out, const ah_script_opts *o, char *err, size_t errsz)
{
    ah_script *S = calloc(1, sizeof *S);
    if (!S) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory creating the Lua state");
    if (o) S->opts = *o;
    else ah_script_opts_defaults(&S->opts);
    S->mem_limit = S->opts.memory_limit ? S->opts.memory_limit : ((size_t)256 << 20);
    long load = budget_us(S->opts.time_budget, 10.0);
    S->budget_us[AH_ENTRY_LOAD] = S->budget_us[AH_ENTRY_SCRIPT] = load;
    S->budget_us[AH_ENTRY_SETUP] = S->budget_us[AH_ENTRY_INIT] = load;
    S->budget_us[AH_ENTRY_CALL] = budget_us(S->opts.call_budget, 1.0);
    S->budget_us[AH_ENTRY_RUN] = S->opts.trusted ? 0 : budget_us(S->opts.run_budget, 600.0);
    S->budget_us[AH_ENTRY_CLOSE] = load;
    atomic_init(&S->b_depth, 0);
    atomic_init(&S->fire_level, -1);
    atomic_init(&S->fire_id, 0);
    atomic_init(&S->fire_pending, 0);
    for (int i = 0; i < AH_BUDGET_DEPTH; i++) atomic_init(&S->b_id[i], 0);
    pthread_once(&fork_once, install_atfork);
    S->owner = pthread_self();
    S->have_cpu_clock = pthread_getcpuclockid(S->owner, &S->owner_cpu) == 0;
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    if (pthread_mutex_init(&S->wd_mu, NULL) || pthread_cond_init(&S->wd_cv, &ca)) {
        pthread_condattr_destroy(&ca);
        free(S);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "cannot create the watchdog's lock");
    }
    pthread_condattr_destroy(&ca);
    S->sync_init = 1;
    S->tnext = tls_scripts;
    atomic_signal_fence(memory_order_seq_cst);
    tls_scripts = S;

    S->L = lua_newstate(l_alloc, S);
    if (!S->L) {
        ah_script_free(S);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory creating the Lua state");
    }
    *(ah_script **)lua_getextraspace(S->L) = S;
    lua_pushliteral(S->L, "not enough memory"); /* interned: the same object as Lua's own */
    S->memerr_obj = lua_topointer(S->L, -1);
    lua_pop(S->L, 1);
    const char *ld = ah_script_lua_dir();
    if (!ld) {
        ah_script_free(S);
        return ah_errf(AH_ERR_IO, err, errsz,
                       "the airhybrid Lua library (airhybrid/init.lua) was not found beside "
                       "the program (../share/airhybrid/lua): set AIRHYBRID_PATH to the "
                       "directory that holds airhybrid/init.lua");
    }
    ah_script_add_root(S, ld);
    /* a relative data directory is the working directory's (not that of the Lua file that
     * reads it): made absolute once, here */
    for (int i = 0; i < 4 && S->opts.data_dirs[i]; i++) {
        const char *d = S->opts.data_dirs[i];
        char cwd[PATH_MAX];
        if (!realpath(d, S->data_dir[i])) {
            if (d[0] != '/' && getcwd(cwd, sizeof cwd))
                snprintf(S->data_dir[i], sizeof S->data_dir[i], "%.2000s/%.2000s", cwd, d);
            else
                snprintf(S->data_dir[i], sizeof S->data_dir[i], "%s", d);
        }
        S->opts.data_dirs[i] = S->data_dir[i];
        ah_script_add_root(S, S->data_dir[i]);
    }
    lua_pushcfunction(S->L, open_protected);
    if (ah_lua_pcall(S->L, 0, 0, 0) != LUA_OK) {
        ah_script_free(S);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory opening the Lua libraries");
    }
    ah_status rc = ah_script_set_overrides(S, S->opts.overrides, S->opts.n_overrides, err, errsz);
    S->opts.overrides = NULL; /* the copies in S are what count */
    S->opts.n_overrides = 0;
    if (rc) {
        ah_script_free(S);
        return rc;
    }
    *out = S;
    return AH_OK;
}

void ah_script_free(ah_script *S)
{
    if (!S) return;
    if (S->L) {
        /* finalisers run with hooks off (lgc.c): the budget can only stop a stuck one by
         * ending the process (hard_stop) */
        int level = ah_budget_enter(S, AH_ENTRY_CLOSE);
        S->closing = 1;
        lua_close(S->L);
        S->L = NULL;
        ah_budget_leave(S, level);
    }
    if (S->watchdog_state == 1) {
        pthread_mutex_lock(&S->wd_mu);
        S->wd_stop = 1;
        pthread_cond_signal(&S->wd_cv);
        pthread_mutex_unlock(&S->wd_mu);
        pthread_join(S->watchdog, NULL);
    }
    /* unlink from this thread's list (the handler runs on this thread, so it never sees a
     * half-done unlink) */
    for (ah_script **pp = &tls_scripts; *pp; pp = &(*pp)->tnext)
        if (*pp == S) {
            *pp = S->tnext;
            break;
        }
    if (S->sync_init) {
        pthread_cond_destroy(&S->wd_cv);
        pthread_mutex_destroy(&S->wd_mu);
    }
    for (size_t i = 0; i < S->n_overrides; i++) free(S->overrides[i]);
    free(S);
}

static void add_dir_of(ah_script *S, const char *path)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    ah_script_add_root(S, dir);
}

typedef struct {
    const char *path;
    int argc;
    char **argv;
} run_args;

static int run_protected(lua_State *L)
{
    run_args *a = lua_touserdata(L, 1);
    lua_createtable(L, a->argc, 1);
    lua_pushstring(L, a->path);
    lua_rawseti(L, -2, 0);
    for (int i = 0; i < a->argc; i++) {
        lua_pushstring(L, a->argv[i]);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setglobal(L, "arg");
    if (loadfile_kind(ah_script_of(L), L, a->path, AH_ENTRY_SCRIPT) != LUA_OK)
        return lua_error(L);
    for (int i = 0; i < a->argc; i++) lua_pushstring(L, a->argv[i]);
    lua_call(L, a->argc, 0);
    return 0;
}

ah_status ah_script_run_file(ah_script *S, const char *path, int argc, char **argv, char *err,
                             size_t errsz)
{
    lua_State *L = S->L;
    add_dir_of(S, path);
    run_args a = {path, argc, argv};
    lua_pushcfunction(L, run_protected);
    lua_pushlightuserdata(L, &a);
    return ah_script_pcall(S, 1, 0, AH_ENTRY_NONE, err, errsz);
}
