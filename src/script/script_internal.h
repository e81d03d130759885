/* script_internal.h — shared between the script_*.c files (the Lua boundary) only: the state
 * behind an ah_script (memory ceiling, sandbox roots, CPU-time budgets) and the helpers the
 * scenario loader, the strategy call and the airhybrid.core module use. */
#ifndef AH_SCRIPT_INTERNAL_H
#define AH_SCRIPT_INTERNAL_H

#include <assert.h>
#include <limits.h>
#include <pthread.h>
#include <stdatomic.h>
#include <time.h>

#include <lauxlib.h>
#include <lua.h>
#include <lualib.h>

#include "script.h"
#include "script_override.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define AH_MAX_ROOTS 12
#define AH_MAX_LOADED 32

/* ---- budgets ----------------------------------------------------------------------------- *
 * Every entry into Lua (a file load, a script, a strategy's setup, init and each call) is a
 * level on a small stack.  The Lua thread only stores an id per level and the depth (no clock
 * read, no syscall: the strategy call is the hot path); a watchdog thread polls every 10 ms,
 * reads the Lua thread's CPU clock and, when one level has run past its budget, signals the
 * Lua thread, whose handler arms a hook (lua_sethook is safe from a signal handler, as lua.c's
 * SIGINT handler relies on; it is not safe from another thread).  The hook raises the error. */
#define AH_BUDGET_DEPTH 16       /* levels tracked; deeper ones are covered by the outer ones */
#define AH_MAX_COROUTINES 64     /* coroutines resumed inside one another */

typedef enum {
    AH_ENTRY_LOAD = 0, /* a scenario file */
    AH_ENTRY_SCRIPT,   /* `airhybrid lua FILE` */
    AH_ENTRY_SETUP,    /* the strategy's state table and engine model */
    AH_ENTRY_INIT,     /* strategy:init(scenario) */
    AH_ENTRY_CALL,     /* one strategy call */
    AH_ENTRY_RUN,      /* a whole run (untrusted scripts only) */
    AH_ENTRY_CLOSE,    /* closing the state (finalisers) */
    AH_ENTRY_KINDS
} ah_entry_kind;

/* For ah_script_pcall: a call that is no budget level of its own. */
#define AH_ENTRY_NONE AH_ENTRY_KINDS

/* An id carries its kind in the low bits. */
#define AH_ENTRY_BITS 3

struct ah_script {
    lua_State *L;
    ah_script_opts opts;
    size_t mem, mem_peak, mem_limit; /* bytes counted by the allocator (and trace arrays) */
    int mem_exceeded;                /* the ceiling refused an allocation since the entry */
    char mem_where[256];             /* "file:line" of the first refusal, or "" */
    int nroots;
    char roots[AH_MAX_ROOTS][PATH_MAX]; /* readable directories, resolved */
    int nloaded;
    char loaded[AH_MAX_LOADED][PATH_MAX]; /* files run so far (to locate fields by line) */
    int print_stderr;                /* print() goes to stderr (scenario runs keep stdout) */
    volatile int closing;            /* lua_close is running: the signal arms no hook */
    char data_dir[4][PATH_MAX];      /* opts.data_dirs made absolute (the cwd's, not lua/'s) */
    char plain_msg[512];             /* an input error raised without a traceback (one line) */

    /* budgets, in CPU microseconds (<= 0: none), by entry kind */
    long budget_us[AH_ENTRY_KINDS];
    atomic_int b_depth;                      /* written by the Lua thread only */
    atomic_ulong b_id[AH_BUDGET_DEPTH];      /* written by the Lua thread only */
    unsigned long b_counter;                 /* Lua thread only */
    atomic_int fire_level;                   /* written by the watchdog */
    atomic_ulong fire_id;
    atomic_int fire_pending;                 /* the signal handler should arm the hook */
    unsigned long hit_id;                    /* Lua thread: the id whose budget error was raised */
    unsigned budget_hits;                    /* Lua thread: budget errors raised so far */
    char hit_msg[512];
    /* the last error object raised with a status of its own (ah_lua_tag_error): found again
     * by identity, so that no code decides a status by reading message text */
    const void *tag_obj;
    ah_status tag_status;
    const void *memerr_obj;                  /* Lua's preallocated "not enough memory" */
    /* the watchdog */
    pthread_t owner;
    clockid_t owner_cpu;
    int have_cpu_clock;
    int watchdog_state;                      /* 0 not started, 1 running, -1 could not start */
    pthread_t watchdog;
    pthread_mutex_t wd_mu;
    pthread_cond_t wd_cv;
    int wd_stop;
    int sync_init;
    ah_script *tnext;                        /* the owner thread's scripts (signal handler) */
    /* coroutines being resumed, innermost last, so that the hook reaches them too */
    lua_State *volatile co[AH_MAX_COROUTINES];
    volatile int nco;
    /* PATH=VALUE overrides given to every scenario loaded (script_override.c) */
    size_t n_overrides;
    char *overrides[64];
    /* the field name the last scenario load refused as naming nothing (check_known), in
     * full, and the hint its message gave, with the nearest name in full: for a caller that
     * names the field its own way (ah_script_unknown_field); "" when that load refused none */
    char unknown_field[200];
    char unknown_hint[1280];
};

/* The most steps a run may take (the option, or AH_SCRIPT_MAX_STEPS). */
static inline double ah_script_max_steps(const ah_script *S)
{
    return S->opts.max_steps > 0.0 ? S->opts.max_steps : AH_SCRIPT_MAX_STEPS;
}

/* The script that owns a Lua state (coroutines share the main thread's extra space). */
static inline ah_script *ah_script_of(lua_State *L)
{
    return *(ah_script **)lua_getextraspace(L);
}

/* Opens a budget level (not for the hot path: may start the watchdog).  Returns the level to
 * give to ah_budget_leave. */
int ah_budget_enter(ah_script *S, ah_entry_kind kind);

/* The same for one strategy call: two relaxed stores and a release store. */
static inline int ah_budget_enter_call(ah_script *S)
{
    int d = atomic_load_explicit(&S->b_depth, memory_order_relaxed);
    if (d < AH_BUDGET_DEPTH)
        atomic_store_explicit(&S->b_id[d], (++S->b_counter << AH_ENTRY_BITS) | AH_ENTRY_CALL,
                              memory_order_relaxed);
    S->mem_exceeded = 0;
    atomic_store_explicit(&S->b_depth, d + 1, memory_order_release);
    return d;
}

static inline void ah_budget_leave(ah_script *S, int level)
{
    atomic_store_explicit(&S->b_depth, level, memory_order_release);
}

/* The status and message of a failed protected call whose error object is on the top of the
 * stack: the status the object was raised with (ah_lua_tag_error: AH_ERR_BUDGET when a budget
 * error was raised since S->budget_hits was `hits`, AH_ERR_NOMEM, AH_ERR_UNKNOWN_FIELD, ...),
 * AH_ERR_NOMEM for Lua's own memory error (naming the ceiling and where it was reached), else
 * AH_ERR_SCRIPT. */
ah_status ah_script_error(lua_State *L, int status, unsigned hits, char *err, size_t errsz);

/* Marks the value on the top of the stack (an error about to be raised) as carrying status st,
 * which ah_script_error and the message handler pass on; the value is kept alive until the
 * next one is marked, so its identity cannot be reused. */
void ah_lua_tag_error(lua_State *L, ah_status st);

/* The status the value at idx was raised with (AH_ERR_SCRIPT when it carries none). */
ah_status ah_lua_error_status(lua_State *L, int idx);

/* Raises msg as an error that carries st (a failed C call under a Lua function), with the
 * caller's position in front as luaL_error gives it. */
int ah_lua_status_error(lua_State *L, ah_status st, const char *msg);

/* lua_pcall with, in debug builds, the stack height checked: nargs arguments and the function
 * are replaced by nres results (any number for LUA_MULTRET) or by the error object. */
static inline int ah_lua_pcall(lua_State *L, int nargs, int nres, int msgh)
{
#ifndef NDEBUG
    const int below = lua_gettop(L) - nargs - 1;
#endif
    int rc = lua_pcall(L, nargs, nres, msgh);
#ifndef NDEBUG
    if (rc != LUA_OK) assert(lua_gettop(L) == below + 1);
    else if (nres != LUA_MULTRET) assert(lua_gettop(L) == below + nres);
    else assert(lua_gettop(L) >= below);
#endif
    return rc;
}

/* The protected call most entries into Lua make: the function and its nargs arguments are on
 * the top of the stack; the message handler is put below them and, when kind < AH_ENTRY_KINDS,
 * the call is a budget level of that kind.  On success the nres results (not LUA_MULTRET) are
 * left where the function was; on failure nothing is left and err holds the message.  Debug
 * builds check the height on both paths. */
ah_status ah_script_pcall(ah_script *S, int nargs, int nres, ah_entry_kind kind, char *err,
                          size_t errsz);

/* Message handler for lua_pcall: appends a traceback (once), cleans and shortens the text. */
int ah_lua_msgh(lua_State *L);

/* Describes the value at idx for a message without running any Lua code: strings quoted,
 * escaped and shortened, numbers in full, other types by name.  Returns buf. */
const char *ah_lua_describe(lua_State *L, int idx, char *buf, size_t n);

/* Raises "file:line: message" as an input error: the message handler gives it no traceback
 * (a missing cycle file is one line, not a Lua stack). */
int ah_lua_plain_error(lua_State *L, const char *fmt, ...);
/* ah_lua_status_error with a format: luaL_error whose error object carries its own status
 * (AH_ERR_UNKNOWN_FIELD: a name that does not exist), which ah_script_error returns instead of
 * AH_ERR_SCRIPT, so callers decide by the code, not by the wording. */
int ah_lua_error_as(lua_State *L, ah_status rc, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The string at idx as a file or module name; raises when it holds a NUL byte (the C side
 * would read a shorter name than the script gave).  what names the function. */
const char *ah_lua_check_name(lua_State *L, int idx, const char *what);

/* Pushes the original `require` (saved at start-up, so a script that replaces the global
 * cannot redirect the loader's own requires). */
void ah_lua_push_require(lua_State *L);

/* Counts bytes held outside Lua (trace arrays) against the memory ceiling: 0, or -1 when
 * they do not fit.  Negative n releases. */
int ah_script_account(ah_script *S, long long n);

/* Allows reading below dir (resolved).  Returns 0, or -1 if the directory does not exist. */
int ah_script_add_root(ah_script *S, const char *dir);

/* Resolves path and checks it lies below a root (always true when trusted).  resolved gets
 * the real path.  Returns 0 if allowed; otherwise pushes nothing and writes why into err. */
int ah_script_path_allowed(ah_script *S, const char *path, char *resolved, char *err,
                           size_t errsz);

/* Reads a whole file (allowed paths only, at most the memory ceiling).  Caller frees *buf. */
int ah_script_read(ah_script *S, const char *path, char **buf, size_t *len, char *resolved,
                   char *err, size_t errsz);

/* Loads a Lua text chunk from an allowed file and pushes it onto S->L (0), or pushes an error
 * message (non-zero).  The chunk runs as a budget level of its own (AH_ENTRY_LOAD). */
int ah_script_loadfile(ah_script *S, const char *path);

/* The airhybrid.core module (script_module.c). */
int ah_luaopen_core(lua_State *L);

/* Engine table -> ah_engine, validating every field (script_scenario.c).  The table is at
 * index idx; path names it in messages ("engine").  Returns 0 or raises a Lua error. */
void ah_lua_engine(lua_State *L, int idx, const char *path, ah_engine *e, int *charging_valve);

/* A cycle value (table, shipped name or CSV path) at idx -> trace (script_scenario.c). */
void ah_lua_trace(lua_State *L, int idx, const char *path, double dt, ah_trace *tr);

/* Scenario table at idx -> scenario (script_scenario.c); raises Lua errors. */
void ah_lua_scenario(lua_State *L, int idx, ah_scenario *sc);
/* A table (or a list of tables) that dofile(file) returned: a relative file name in its
 * `cycle` field becomes the absolute path from file's directory, so that a cycle file is
 * relative to the file that names it also when a scenario is built on a base file of another
 * directory (a cycle the caller sets afterwards stays relative to the caller). */
void ah_lua_anchor_cycle(lua_State *L, int idx, const char *file);

/* Applies S's PATH=VALUE overrides to the scenario table at idx, before it is validated
 * (script_override.c); raises Lua errors naming the override. */
void ah_lua_apply_overrides(lua_State *L, int idx);
/* "--set PATH=VALUE" into out when the field path (or a field above it) was set by an
 * override, for the validation's messages; 1 if so, 0 if not. */
int ah_override_locate(ah_script *S, const char *path, char *out, size_t n);
/* Pushes a parsed override value (script_override.h) as the Lua value it stands for. */
void ah_lua_push_override_value(lua_State *L, const ah_override_value *v);


/* A JSON value -> the equivalent Lua value (objects and arrays as tables, null as nil). */
struct json_t;
void ah_lua_push_json(lua_State *L, const struct json_t *j);

/* A path named by a script, relative to the directory of the calling Lua file (script_module.c). */
void ah_lua_script_relative(lua_State *L, const char *name, char *path, size_t n);

/* core.edit_distance(a, b) and core.shipped_strategies() (script_module.c): the program's
 * module and the host module (script_rock.c) offer both. */
int ah_lua_edit_distance(lua_State *L);
int ah_lua_shipped_strategies(lua_State *L);

/* airhybrid.optimize(scenario, options) and core.schedule_csv(path) (script_optimize.c). */
int ah_lua_optimize(lua_State *L);
/* The DP options table at idx (nil: the defaults) into o; errors (luaL_error) name the table
 * as who ("airhybrid.optimize: options", a study's "FILE: optimum"), the key and the range. */
void ah_lua_dp_options(lua_State *L, int idx, ah_dp_options *o, const char *who);
int ah_lua_schedule_csv(lua_State *L);
/* Pushes a schedule's columns as schedule_csv returns them (the host module's reader too). */
void ah_lua_push_schedule(lua_State *L, const ah_schedule *s);

/* Summary -> Lua table with the JSON field names (script_module.c). */
void ah_lua_push_summary(lua_State *L, const ah_sim_summary *s, const char *name);

/* ---- the strategy call (script_strategy.c) ------------------------------------------------ */

/* The state's per-step fields (ORDER STATE KEYS).  The numbers come first; each key is the
 * ah_sim_input field of the same name.  The integers and names follow.  The enum, the key
 * strings, the step's table of names (script_strategy.c, UV_*) and the input's offsets all
 * derive from these lists, so a field is added in one place. */
#define AH_STATE_NUMBERS(X)                                                                 \
    X(T, t) X(DT, dt) X(SPEED, speed) X(TARGET_SPEED, target_speed)                        \
    X(TARGET_ACCEL, target_accel) X(GRADE, grade) X(FORCE, force) X(POWER, power)          \
    X(ENGINE_SPEED, engine_speed) X(TANK_PRESSURE, tank_pressure)                          \
    X(TANK_TEMPERATURE, tank_temperature) X(TANK_MASS, tank_mass) X(SOC, soc)              \
    X(SOC_PRESSURE, soc_pressure) X(SOC_EXERGY, soc_exergy) X(DISTANCE, distance)          \
    X(FUEL_MASS, fuel_mass)
#define AH_STATE_OTHERS(X) X(STEP, step) X(GEAR, gear) X(MODE, mode) X(CLUTCH, clutch)

#define AH_SK_ENUM_(id, name) AH_SK_##id,
typedef enum {
    AH_STATE_NUMBERS(AH_SK_ENUM_) AH_SK_NUMBERS_END, /* the numeric fields end here */
    AH_SK_OTHERS_BEFORE_ = AH_SK_NUMBERS_END - 1,
    AH_STATE_OTHERS(AH_SK_ENUM_) AH_SK_COUNT
} ah_state_key;
#define AH_SK_NUMBERS ((int)AH_SK_NUMBERS_END)

/* The fields of the strategy's decision (ORDER DECISION KEYS): the enum and the key strings
 * derive from this list. */
#define AH_DECISION_KEYS(X)                                                                 \
    X(MODE, mode) X(GEAR, gear) X(FALLBACK, fallback) X(STRICT, strict) X(CONTROLS, controls) \
    X(LOG, log)
#define AH_DK_ENUM_(id, name) AH_DK_##id,
typedef enum { AH_DECISION_KEYS(AH_DK_ENUM_) AH_DK_COUNT } ah_decision_key;

#define AH_CLUTCH_COUNT (AH_CLUTCH_SLIPPING + 1)

typedef struct {
    ah_script *S;
    lua_State *L;
    /* absolute stack indices, kept for the run: the message handler, the table of what a
     * step needs (script_strategy.c, UV_*), the step function, the view s, the state table */
    int msgh_idx, uv_idx, fn_idx, proxy_idx, state_idx;
    const ah_vehicle *vehicle;
    char where[256]; /* "file.lua:42" where the step function is defined */
    /* the step in progress (read by the protected closure); set before each call and cleared
     * after it, so that nothing points into the simulation's frame between calls */
    const ah_sim_input *in;
    ah_decision *d;
    char *err;
    size_t errsz;
    int refused;     /* the decision was refused; err says why */
    /* the step's fields as last stored, and which of them the state table holds (a field
     * enters it when the strategy first reads it, and is then written when it changes): a
     * userdata kept alive by the state table's metatable and its view (script_strategy.c) */
    struct ah_lua_state_ctx *state_ctx;
    /* strategy.reads: the fields passed as arguments after s, in the listed order */
    int nreads;
    unsigned char reads[AH_SK_COUNT];
    /* the interned mode names and decision keys (kept alive in the step's table at uv_idx):
     * a literal returned by the strategy is the same string, found by pointer */
    const char *mode_str[AH_MODE_COUNT];
    const char *decision_key[AH_DK_COUNT];
    /* s:preview's context (a userdata kept alive by the state table): the step in progress is
     * stored into it for the call and cleared after, so it never points into a dead frame */
    struct ah_lua_preview_ctx *preview_ctx;
    /* the signals the strategy logs (`log = {name = value}` in its decision): the names are
     * those of the first step's log, in sorted order; each step's values, NAN where a step
     * logged none (reset only when there are names: nothing to do for other strategies) */
    ah_sim_signals sig;
    int sig_fixed;             /* 1 once the first step was decided: no new names */
    struct ah_signal_rec *rec; /* airhybrid.run's record of them (NULL: none) */
} ah_lua_strategy;

/* The logged signals of a run as airhybrid.run returns them: the step ends and the values,
 * growing, counted against the memory ceiling (script_strategy.c). */
typedef struct ah_signal_rec {
    ah_script *S;
    size_t n, cap;
    double *t;     /* s, the end of each step (the rows' time_s) */
    double *v;     /* n x AH_SIM_MAX_SIGNALS */
    int overflow;  /* the memory ceiling refused a row */
    ah_sim_signals names; /* the names (copied at the first step; the values unused) */
} ah_signal_rec;
void ah_signal_rec_free(ah_signal_rec *r);

/* ah_script_simulate with airhybrid.run's record of the logged signals (rec may be NULL). */
ah_status ah_script_simulate_rec(ah_script *S, ah_scenario *sc, ah_row_fn row, void *rud,
                                 ah_signal_rec *rec, ah_sim_summary *sum, char *err,
                                 size_t errsz);

/* Pushes the message handler and what the steps need for the run (the table of names, the
 * step function, the view s, the state table); fills st (s.cycle and s:preview included).
 * Raises on error. */
void ah_lua_strategy_begin(lua_State *L, ah_scenario *sc, ah_lua_strategy *st);
ah_status ah_lua_strategy_step(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                               size_t errsz);

/* ---- the look-ahead (script_strategy_cycle.c) ---------------------------------------------- */

/* Pushes the read-only view of the scenario's resolved cycle: `s.cycle` and init's third
 * argument (arrays time, speed, grade over the C arrays; n, duration, speed_at(t), ...). */
void ah_lua_push_cycle_view(lua_State *L, const ah_scenario *sc);
/* Pushes s:preview (a closure) and sets st->preview_ctx. */
void ah_lua_push_preview(lua_State *L, const ah_scenario *sc, ah_lua_strategy *st);
/* The step in progress for s:preview (NULL after the call). */
void ah_lua_preview_set(struct ah_lua_preview_ctx *c, const ah_sim_input *in);

/* ---- stack discipline -------------------------------------------------------------------- *
 * In debug builds every entry into Lua checks that it leaves the stack as it found it (plus
 * what it returns): AH_STACK_MARK(L) at the start, AH_STACK_CHECK(L, n) where the stack must
 * hold n more values than at the mark. */
#ifndef NDEBUG
#define AH_STACK_MARK(L) const int ah_stack_mark_ = lua_gettop(L)
#define AH_STACK_CHECK(L, n) assert(lua_gettop(L) == ah_stack_mark_ + (n))
#else
#define AH_STACK_MARK(L) ((void)0)
#define AH_STACK_CHECK(L, n) ((void)0)
#endif

#endif
