/* script_strategy.c — the strategy called every step.  Each step writes the state into one
 * reused table (raw sets of keys it holds: nothing allocated, no strategy code run; only the
 * fields the strategy has read so far, state_ctx below), calls the step function in one
 * protected call and checks the decision field by field (mode, gear, fallback, strict, valve
 * events).  Only the call can raise: the writing and the checking (and a refusal's message)
 * read values raw, convert no numbers to strings and allocate nothing, in the stack room made
 * at the start, so they need no protected call of their own and a longjmp never crosses the
 * physics.  Keep it so.  The step allocates nothing and reads no clock: its CPU-time budget
 * costs two stores (script_internal.h). */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

#include "report.h"
#include "script_internal.h"
#include "text.h"

/* ---- describing what the strategy returned ----------------------------------------------- */

static int is_alpha(char c)
{
    return c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

static int is_name(const char *s, size_t n)
{
    if (n == 0 || n > 40 || !is_alpha(s[0])) return 0;
    for (size_t i = 0; i < n; i++)
        if (!is_alpha(s[i]) && !(s[i] >= '0' && s[i] <= '9')) return 0;
    return 1;
}

/* Appends a description of the value at idx: tables one level deep, {k = v, ...}. */
static void describe_into(lua_State *L, int idx, char *buf, size_t n, int depth)
{
    size_t k = strlen(buf);
    if (k + 8 >= n) return;
    if (lua_type(L, idx) != LUA_TTABLE || depth > 0) {
        char d[120];
        if (lua_type(L, idx) == LUA_TTABLE) snprintf(d, sizeof d, "{...}");
        else ah_lua_describe(L, idx, d, sizeof d);
        snprintf(buf + k, n - k, "%s", d);
        return;
    }
    idx = lua_absindex(L, idx);
    snprintf(buf + k, n - k, "{");
    int count = 0;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        k = strlen(buf);
        if (count == 8 || k + 16 >= n) {
            snprintf(buf + k, n - k, ", ...");
            lua_pop(L, 2);
            break;
        }
        if (count++) snprintf(buf + k, n - k, ", ");
        size_t len;
        const char *key = lua_type(L, -2) == LUA_TSTRING ? lua_tolstring(L, -2, &len) : NULL;
        k = strlen(buf);
        if (key && is_name(key, len)) {
            snprintf(buf + k, n - k, "%s = ", key);
        } else {
            char d[80];
            snprintf(buf + k, n - k, "[%s] = ", ah_lua_describe(L, -2, d, sizeof d));
        }
        describe_into(L, -1, buf, n, depth + 1);
        lua_pop(L, 1);
    }
    k = strlen(buf);
    if (k + 2 < n) snprintf(buf + k, n - k, "}");
}

/* Formats the refusal: what is wrong, what the strategy returned, where it is defined. */
static int refuse(ah_lua_strategy *st, int base, int nres, const char *fmt, ...)
{
    lua_State *L = st->L;
    char msg[640], got[400] = "";
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    for (int i = 0; i < nres; i++) {
        if (i) strncat(got, ", ", sizeof got - strlen(got) - 1);
        describe_into(L, base + i, got, sizeof got, 0);
    }
    snprintf(st->err, st->errsz, "%s (the strategy defined at %s returned %s)", msg, st->where,
             got);
    st->refused = 1;
    return 1;
}

/* ---- checking the decision ----------------------------------------------------------------- */

#define AH_NAME_(id, name) #name,
static const char *const decision_key_name[AH_DK_COUNT] = {AH_DECISION_KEYS(AH_NAME_)};
static const char *const state_key_name[AH_SK_COUNT] = {AH_STATE_NUMBERS(AH_NAME_)
                                                            AH_STATE_OTHERS(AH_NAME_)};

/* "off, idle, ..., undercharge": the mode names, for messages. */
static const char *mode_list(char *buf, size_t n)
{
    buf[0] = '\0';
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        size_t k = strlen(buf);
        snprintf(buf + k, n - k, "%s%s", m ? ", " : "", ah_mode_name((ah_mode)m));
    }
    return buf;
}

/* A hint for a mode string that is not a mode: its case, or a near name; else "". */
static const char *mode_hint(lua_State *L, int idx, char *buf, size_t n)
{
    buf[0] = '\0';
    if (lua_type(L, idx) != LUA_TSTRING) return buf;
    const char *s = lua_tostring(L, idx);
    size_t best = SIZE_MAX;
    const char *name = NULL;
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        size_t d = ah_edit_distance(s, ah_mode_name((ah_mode)m));
        if (d < best) best = d, name = ah_mode_name((ah_mode)m);
    }
    if (name && best == 0) /* the distance ignores case: only the case differs */
        snprintf(buf, n, "; mode names are lower case: did you mean \"%s\"?", name);
    else if (name && best <= 2 && best < strlen(s))
        snprintf(buf, n, "; did you mean \"%s\"?", name);
    return buf;
}

static int parse_mode(lua_State *L, int idx, ah_mode *m)
{
    size_t len;
    if (lua_type(L, idx) != LUA_TSTRING) return -1;
    const char *s = lua_tolstring(L, idx, &len);
    if (strlen(s) != len) return -1; /* an embedded NUL is not a mode */
    return ah_mode_parse(s, m);
}

/* The mode names are kept interned for the run (the step's table): a mode returned as a
 * literal is the same string, so identity finds it without comparing characters. */
static int parse_mode_fast(const ah_lua_strategy *st, int idx, ah_mode *m)
{
    lua_State *L = st->L;
    if (lua_type(L, idx) != LUA_TSTRING) return -1;
    const char *s = lua_tostring(L, idx);
    for (int k = 0; k < AH_MODE_COUNT; k++)
        if (s == st->mode_str[k]) {
            *m = (ah_mode)k;
            return 0;
        }
    return parse_mode(L, idx, m); /* a string built at run time: compare its characters */
}

/* Which decision key k is: by pointer (interned literals), else by characters; -1 if none. */
static int decision_key(const ah_lua_strategy *st, const char *k)
{
    for (int i = 0; i < AH_DK_COUNT; i++)
        if (k == st->decision_key[i]) return i;
    for (int i = 0; i < AH_DK_COUNT; i++)
        if (strcmp(k, decision_key_name[i]) == 0) return i;
    return -1;
}

/* A gear: a whole finite number from 1 to n. */
static int parse_gear(lua_State *L, int idx, int n, int *g)
{
    if (lua_type(L, idx) != LUA_TNUMBER) return -1;
    if (lua_isinteger(L, idx)) {
        lua_Integer i = lua_tointeger(L, idx);
        if (i < 1 || i > n) return -1;
        *g = (int)i;
        return 0;
    }
    double x = lua_tonumber(L, idx);
    if (!isfinite(x) || x != floor(x) || x < 1 || x > n) return -1;
    *g = (int)x;
    return 0;
}

typedef struct {
    int base, nres; /* the results, for messages */
} results;

/* The valve events a decision may set, read through their offsets. */
static const struct {
    const char *name;
    size_t off;
} control_field[] = {
    {"charging_open", offsetof(ah_controls, charging_open)},
    {"charging_close", offsetof(ah_controls, charging_close)},
    {"charging_close_pressure", offsetof(ah_controls, charging_close_pressure)},
    {"intake_close", offsetof(ah_controls, intake_close)},
    {"exhaust_open", offsetof(ah_controls, exhaust_open)},
    {"exhaust_close", offsetof(ah_controls, exhaust_close)},
    {"intake_pressure", offsetof(ah_controls, intake_pressure)},
    {"fuel_mass", offsetof(ah_controls, fuel_mass)},
};
#define NCONTROLS (sizeof control_field / sizeof control_field[0])

/* One valve event: the key at -2, the value at -1 (both stay).  0, or 1 when refused. */
static int read_control(ah_lua_strategy *st, const results *r, ah_decision *d)
{
    lua_State *L = st->L;
    size_t len = 0;
    const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tolstring(L, -2, &len) : NULL;
    size_t i;
    for (i = 0; k && i < NCONTROLS; i++)
        if (strlen(control_field[i].name) == len && strcmp(k, control_field[i].name) == 0) break;
    if (!k || i == NCONTROLS) {
        char kd[80], list[400] = "";
        for (size_t j = 0; j < NCONTROLS; j++) {
            size_t n = strlen(list);
            snprintf(list + n, sizeof list - n, "%s%s", j ? ", " : "", control_field[j].name);
        }
        return refuse(st, r->base, r->nres,
                      "the decision's controls has an unknown field %s; allowed: %s (SI units)",
                      ah_lua_describe(L, -2, kd, sizeof kd), list);
    }
    if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(lua_tonumber(L, -1))) {
        char vd[120];
        return refuse(st, r->base, r->nres,
                      "the decision's controls.%s = %s is not allowed: a finite number is",
                      control_field[i].name, ah_lua_describe(L, -1, vd, sizeof vd));
    }
    *(double *)(void *)((char *)&d->controls + control_field[i].off) = lua_tonumber(L, -1);
    return 0;
}

static int read_controls(ah_lua_strategy *st, const results *r, int idx, ah_decision *d)
{
    lua_State *L = st->L;
    ah_controls_default(&d->controls);
    d->has_controls = 1;
    int bad = 0;
    lua_pushnil(L); /* stack now: ..., key */
    while (!bad && lua_next(L, idx)) { /* stack now: ..., key, value */
        bad = read_control(st, r, d);
        lua_pop(L, bad ? 2 : 1);
    }
    return bad;
}

/* ---- logged signals ------------------------------------------------------------------ */

/* Names the series and its rows already use besides the CSV's columns. */
static const char *const reserved_signal[] = {"step", "n", "each"};

/* The names declared so far, "a, b, c", for messages. */
static const char *signal_list(const ah_sim_signals *sig, char *buf, size_t n)
{
    buf[0] = '\0';
    for (int i = 0; i < sig->n; i++) {
        size_t k = strlen(buf);
        snprintf(buf + k, n - k, "%s%s", i ? ", " : "", sig->name[i]);
    }
    if (!sig->n) snprintf(buf, n, "none");
    return buf;
}

/* One entry of the decision's log: the key at -2, the value at -1 (both stay).  The first
 * step declares the names; later steps may log any of them.  0, or 1 when refused. */
static int read_log_entry(ah_lua_strategy *st, const results *r)
{
    lua_State *L = st->L;
    ah_sim_signals *sig = &st->sig;
    char kd[80], vd[120], list[AH_SIM_MAX_SIGNALS * (AH_SIM_SIGNAL_NAME + 2) + 8];
    size_t len = 0;
    const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tolstring(L, -2, &len) : NULL;
    if (!k || !is_name(k, len) || len > AH_SIM_SIGNAL_NAME - 1)
        return refuse(st, r->base, r->nres,
                      "the decision's log has the name %s, which is not allowed: a signal's name "
                      "is a letter or _ followed by letters, digits or _, at most %d characters",
                      ah_lua_describe(L, -2, kd, sizeof kd), AH_SIM_SIGNAL_NAME - 1);
    int i = 0;
    while (i < sig->n && strcmp(sig->name[i], k) != 0) i++;
    if (i == sig->n) {
        if (st->sig_fixed)
            return refuse(st, r->base, r->nres,
                          "the decision's log.%s is a new signal: the signals are the names the "
                          "first step logs (%s); log every signal from the first step on",
                          k, signal_list(sig, list, sizeof list));
        int clash = ah_timeseries_column_index(k) >= 0;
        for (size_t j = 0; j < sizeof reserved_signal / sizeof *reserved_signal; j++)
            clash = clash || strcmp(k, reserved_signal[j]) == 0;
        if (clash)
            return refuse(st, r->base, r->nres,
                          "the decision's log.%s is not allowed: the time series has a column "
                          "of that name (choose another name)",
                          k);
        if (sig->n == AH_SIM_MAX_SIGNALS)
            return refuse(st, r->base, r->nres,
                          "the decision's log.%s is one signal too many: at most %d signals may "
                          "be logged (%s)",
                          k, AH_SIM_MAX_SIGNALS, signal_list(sig, list, sizeof list));
        memcpy(sig->name[i], k, len + 1);
        sig->n++;
    }
    if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(lua_tonumber(L, -1)))
        return refuse(st, r->base, r->nres,
                      "the decision's log.%s = %s is not allowed: a finite number is", k,
                      ah_lua_describe(L, -1, vd, sizeof vd));
    sig->value[i] = lua_tonumber(L, -1);
    return 0;
}

static int read_log(ah_lua_strategy *st, const results *r, int idx)
{
    lua_State *L = st->L;
    int bad = 0;
    lua_pushnil(L); /* stack now: ..., key */
    while (!bad && lua_next(L, idx)) { /* stack now: ..., key, value */
        bad = read_log_entry(st, r);
        lua_pop(L, bad ? 2 : 1);
    }
    return bad;
}

/* After the first step: the names in sorted order (lua_next's order is the table's hash
 * order), so the columns do not depend on how the strategy built its table. */
static void fix_signals(ah_sim_signals *sig)
{
    for (int i = 1; i < sig->n; i++)
        for (int j = i; j > 0 && strcmp(sig->name[j - 1], sig->name[j]) > 0; j--) {
            char nm[AH_SIM_SIGNAL_NAME];
            memcpy(nm, sig->name[j], sizeof nm);
            memcpy(sig->name[j], sig->name[j - 1], sizeof nm);
            memcpy(sig->name[j - 1], nm, sizeof nm);
            double v = sig->value[j];
            sig->value[j] = sig->value[j - 1];
            sig->value[j - 1] = v;
        }
}

/* Appends this step's values to airhybrid.run's record: 0, or -1 past the memory ceiling. */
static int record_signals(ah_signal_rec *rec, double t, const ah_sim_signals *sig)
{
    if (rec->n == rec->cap) {
        size_t cap = rec->cap ? 2 * rec->cap : 1024;
        long long more = (long long)((cap - rec->cap) * sizeof(double) * (1 + AH_SIM_MAX_SIGNALS));
        if (ah_script_account(rec->S, more) != 0) return rec->overflow = 1, -1;
        double *t2 = realloc(rec->t, cap * sizeof *t2);
        if (t2) rec->t = t2;
        double *v2 = t2 ? realloc(rec->v, cap * AH_SIM_MAX_SIGNALS * sizeof *v2) : NULL;
        if (v2) rec->v = v2;
        if (!t2 || !v2) {
            ah_script_account(rec->S, -more);
            return rec->overflow = 1, -1;
        }
        rec->cap = cap;
    }
    if (!rec->n) rec->names = *sig;
    rec->t[rec->n] = t;
    memcpy(rec->v + rec->n * AH_SIM_MAX_SIGNALS, sig->value, sizeof sig->value);
    rec->n++;
    return 0;
}

void ah_signal_rec_free(ah_signal_rec *r)
{
    if (r->cap)
        ah_script_account(r->S, -(long long)(r->cap * sizeof(double) * (1 + AH_SIM_MAX_SIGNALS)));
    free(r->t);
    free(r->v);
    r->t = r->v = NULL;
    r->n = r->cap = 0;
}

/* One field of a decision table: the key at -2, the value at vi (both stay).  0, or 1 when
 * refused (st->err says why). */
static int read_option(ah_lua_strategy *st, const results *r, int vi, ah_decision *d,
                       int *has_mode)
{
    lua_State *L = st->L;
    size_t len = 0;
    const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tolstring(L, -2, &len) : "";
    if (strlen(k) != len) k = "";
    char vd[120], list[200], hint[120];
    switch (decision_key(st, k)) {
    case AH_DK_MODE:
        *has_mode = 1;
        if (parse_mode_fast(st, vi, &d->mode) == 0) return 0;
        return refuse(st, r->base, r->nres, "the decision's mode %s is not allowed: the modes "
                                            "are %s%s",
                      ah_lua_describe(L, vi, vd, sizeof vd), mode_list(list, sizeof list),
                      mode_hint(L, vi, hint, sizeof hint));
    case AH_DK_GEAR:
        if (parse_gear(L, vi, st->vehicle->n_gears, &d->gear) == 0) return 0;
        return refuse(st, r->base, r->nres,
                      "the decision's gear %s is not allowed: a whole number from 1 to %d is",
                      ah_lua_describe(L, vi, vd, sizeof vd), st->vehicle->n_gears);
    case AH_DK_FALLBACK:
        d->has_fallback = 1;
        if (parse_mode_fast(st, vi, &d->fallback) == 0) return 0;
        return refuse(st, r->base, r->nres, "the decision's fallback %s is not allowed: the "
                                            "modes are %s%s",
                      ah_lua_describe(L, vi, vd, sizeof vd), mode_list(list, sizeof list),
                      mode_hint(L, vi, hint, sizeof hint));
    case AH_DK_STRICT:
        if (lua_type(L, vi) != LUA_TBOOLEAN)
            return refuse(st, r->base, r->nres,
                          "the decision's strict %s is not allowed: true or false is",
                          ah_lua_describe(L, vi, vd, sizeof vd));
        d->strict = lua_toboolean(L, vi);
        return 0;
    case AH_DK_CONTROLS:
        if (!lua_istable(L, vi))
            return refuse(st, r->base, r->nres,
                          "the decision's controls %s is not allowed: a table of valve events "
                          "is",
                          ah_lua_describe(L, vi, vd, sizeof vd));
        return read_controls(st, r, vi, d);
    case AH_DK_LOG:
        if (!lua_istable(L, vi))
            return refuse(st, r->base, r->nres,
                          "the decision's log %s is not allowed: a table {name = number, ...} "
                          "of the strategy's own signals is",
                          ah_lua_describe(L, vi, vd, sizeof vd));
        return read_log(st, r, vi);
    default: {
        list[0] = '\0';
        for (int i = 0; i < AH_DK_COUNT; i++) {
            size_t n = strlen(list);
            snprintf(list + n, sizeof list - n, "%s%s", i ? ", " : "", decision_key_name[i]);
        }
        return refuse(st, r->base, r->nres, "the decision has an unknown field %s; allowed: %s",
                      ah_lua_describe(L, -2, vd, sizeof vd), list);
    }
    }
}

/* The fields of the decision table at idx, in whatever order lua_next gives them: the first
 * refusal wins (a decision with two bad fields is refused either way). */
static int read_options(ah_lua_strategy *st, const results *r, int idx, ah_decision *d,
                        int *has_mode)
{
    lua_State *L = st->L;
    int bad = 0;
    lua_pushnil(L); /* stack now: ..., key */
    while (!bad && lua_next(L, idx)) { /* stack now: ..., key, value */
        bad = read_option(st, r, lua_gettop(L), d, has_mode);
        lua_pop(L, bad ? 2 : 1);
    }
    return bad;
}

/* The three results at base: (mode [, gear [, options]]) or ({mode = ..., ...}). */
static int read_decision(ah_lua_strategy *st, int base, ah_decision *d)
{
    lua_State *L = st->L;
    int nres = lua_isnil(L, base + 2) ? (lua_isnil(L, base + 1) ? 1 : 2) : 3;
    results r = {base, nres};
    char vd[120], list[200], hint[120];
    int has_mode = 0;
    if (lua_istable(L, base)) {
        if (read_options(st, &r, base, d, &has_mode)) return 1;
        if (!has_mode)
            return refuse(st, base, nres, "the decision table has no mode: the modes are %s",
                          mode_list(list, sizeof list));
        return 0;
    }
    if (parse_mode_fast(st, base, &d->mode)) {
        if (lua_isnil(L, base))
            return refuse(st, base, nres, "the strategy returned no mode: the modes are %s",
                          mode_list(list, sizeof list));
        return refuse(st, base, nres, "the strategy returned mode %s: the modes are %s%s",
                      ah_lua_describe(L, base, vd, sizeof vd), mode_list(list, sizeof list),
                      mode_hint(L, base, hint, sizeof hint));
    }
    if (!lua_isnil(L, base + 1) && parse_gear(L, base + 1, st->vehicle->n_gears, &d->gear))
        return refuse(st, base, nres,
                      "the strategy returned gear %s: a whole number from 1 to %d is allowed",
                      ah_lua_describe(L, base + 1, vd, sizeof vd), st->vehicle->n_gears);
    if (lua_istable(L, base + 2)) {
        if (read_options(st, &r, base + 2, d, &has_mode)) return 1;
        if (has_mode) /* the positional mode is the decision's; a second one is a mistake */
            return refuse(st, base, nres,
                          "the strategy returned a mode and an options table with another "
                          "mode: give it once");
        return 0;
    }
    if (!lua_isnil(L, base + 2))
        return refuse(st, base, nres,
                      "the strategy's third result %s is not allowed: an options table is",
                      ah_lua_describe(L, base + 2, vd, sizeof vd));
    return 0;
}

/* ---- the protected step ------------------------------------------------------------------ */

/* What a step needs, kept in a table for the run (ORDER UPVALUES: the indices), derived from
 * the key lists; the strings in it keep the interned names alive. */
enum {
    UV_STEP_FN = 1,                                   /* the strategy's step function */
    UV_STATE,                                         /* the state table (hidden) */
    UV_CONTEXT,                                       /* the ah_lua_strategy (light, unused) */
    UV_PROXY,                                         /* the read-only view of the state */
    UV_STATE_KEY,                                     /* AH_SK_COUNT key strings */
    UV_MODE_NAME = UV_STATE_KEY + AH_SK_COUNT,        /* AH_MODE_COUNT mode names */
    UV_CLUTCH_NAME = UV_MODE_NAME + AH_MODE_COUNT,    /* AH_CLUTCH_COUNT clutch names */
    UV_DECISION_KEY = UV_CLUTCH_NAME + AH_CLUTCH_COUNT, /* AH_DK_COUNT decision keys */
    UV_END = UV_DECISION_KEY + AH_DK_COUNT
};
#define UV_COUNT (UV_END - 1)

/* The step's input as last stored (all of it, every step) and which of its fields the state
 * table holds.  A field enters the table when the strategy first reads it (the table's
 * __index, state_missing), or all of them when it lists them (pairs, a name it does not
 * have); from then on it is written whenever it changes.  Fields a strategy never reads are
 * never written: most strategies read a few of the 21, and strategy.reads passes its fields
 * as arguments instead. */
struct ah_lua_state_ctx {
    int valid;        /* a step has stored its input */
    uint32_t sub;     /* bit k: field k (ah_state_key) is in the table and kept current */
    ah_sim_input cur; /* the input as last stored */
};
typedef struct ah_lua_state_ctx state_ctx;
_Static_assert(AH_SK_COUNT <= 32, "the state's fields fit the subscription mask");

#define AH_OFFSET_(id, name) offsetof(ah_sim_input, name),
static const size_t number_offset[AH_SK_NUMBERS] = {AH_STATE_NUMBERS(AH_OFFSET_)};
#undef AH_OFFSET_

/* Field k of an input: a number (k < AH_SK_NUMBERS), or step, gear, mode, clutch. */
static double input_number(const ah_sim_input *in, int k)
{
    return *(const double *)(const void *)((const char *)in + number_offset[k]);
}

static lua_Integer input_other(const ah_sim_input *in, int k)
{
    switch (k) {
    case AH_SK_STEP: return in->step;
    case AH_SK_GEAR: return in->gear;
    case AH_SK_MODE: return (lua_Integer)in->mode;
    default: return (lua_Integer)in->clutch;
    }
}

/* Pushes field k's stored value. */
static void push_field(lua_State *L, const state_ctx *c, int k)
{
    switch (k) {
    case AH_SK_MODE: lua_pushstring(L, ah_mode_name(c->cur.mode)); break;
    case AH_SK_CLUTCH: lua_pushstring(L, ah_clutch_name(c->cur.clutch)); break;
    case AH_SK_STEP:
    case AH_SK_GEAR: lua_pushinteger(L, input_other(&c->cur, k)); break;
    default: lua_pushnumber(L, input_number(&c->cur, k)); break;
    }
}

/* Puts field k into the state table at t (raw) and keeps it current from now on. */
static void subscribe(lua_State *L, int t, state_ctx *c, int k)
{
    t = lua_absindex(L, t);
    lua_pushstring(L, state_key_name[k]);
    push_field(L, c, k);
    lua_rawset(L, t);
    c->sub |= UINT32_C(1) << k;
}

/* Every field into the state table at t (what pairs and the did-you-mean list see). */
static void subscribe_all(lua_State *L, int t, state_ctx *c)
{
    for (int k = 0; c->valid && k < AH_SK_COUNT; k++)
        if (!(c->sub >> k & 1u)) subscribe(L, t, c, k);
}

/* Pushes field k of in, the names those interned in the table at uv (UV_*). */
static void push_input(lua_State *L, int uv, const ah_sim_input *in, int k)
{
    if (k < AH_SK_NUMBERS) lua_pushnumber(L, input_number(in, k));
    else if (k == AH_SK_MODE) lua_rawgeti(L, uv, UV_MODE_NAME + (int)in->mode);
    else if (k == AH_SK_CLUTCH)
        lua_rawgeti(L, uv, UV_CLUTCH_NAME + (int)in->clutch);
    else lua_pushinteger(L, input_other(in, k));
}

/* Stores the step's input; writes into the state table (raw sets, so a strategy cannot run
 * code there; keys it already holds, so nothing is allocated and nothing can raise) the fields
 * it holds that changed since the last step. */
static void write_state(lua_State *L, ah_lua_strategy *st, const ah_sim_input *in)
{
    state_ctx *c = st->state_ctx;
    int uv = st->uv_idx;
    uint32_t m = c->sub;
    for (int k = 0; m; k++, m >>= 1) {
        if (!(m & 1u)) continue;
        if (c->valid) {
            if (k < AH_SK_NUMBERS) {
                double now = input_number(in, k), was = input_number(&c->cur, k);
                if (memcmp(&now, &was, sizeof now) == 0) continue;
            } else if (input_other(in, k) == input_other(&c->cur, k)) {
                continue;
            }
        }
        lua_rawgeti(L, uv, UV_STATE_KEY + k);
        push_input(L, uv, in, k);
        lua_rawset(L, st->state_idx);
    }
    c->cur = *in;
    c->valid = 1;
}

ah_status ah_lua_strategy_step(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                               size_t errsz)
{
    ah_lua_strategy *st = ud;
    lua_State *L = st->L;
    ah_script *S = st->S;
    AH_STACK_MARK(L);
    st->in = in;
    st->d = d;
    st->err = err;
    st->errsz = errsz;
    st->refused = 0;
    for (int i = 0; i < st->sig.n; i++) st->sig.value[i] = NAN; /* none: no cost */
    ah_lua_preview_set(st->preview_ctx, in);
    /* the state and the arguments, outside any protected call: nothing here can raise (the
     * stack's room was made at the start) */
    write_state(L, st, in);
    lua_pushvalue(L, st->fn_idx);
    lua_pushvalue(L, st->proxy_idx);
    for (int i = 0; i < st->nreads; i++) push_input(L, st->uv_idx, in, st->reads[i]);
    unsigned hits = S->budget_hits;
    int level = ah_budget_enter_call(S);
    int rc = ah_lua_pcall(L, 1 + st->nreads, 3, st->msgh_idx);
    if (rc == LUA_OK) { /* the decision, read in place (nothing in that can raise) */
        read_decision(st, lua_gettop(L) - 2, d);
        lua_pop(L, 3);
    }
    ah_budget_leave(S, level);
    ah_status why = AH_OK;
    if (rc != LUA_OK) {
        why = ah_script_error(L, rc, hits, err, errsz); /* BUDGET, NOMEM or SCRIPT */
        lua_pop(L, 1);
    } else if (st->refused) {
        why = AH_ERR_SCRIPT;
    } else if (!st->sig_fixed || st->sig.n) {
        if (!st->sig_fixed) fix_signals(&st->sig);
        st->sig_fixed = 1;
        if (st->rec && st->sig.n && record_signals(st->rec, in->t + in->dt, &st->sig))
            why = ah_errf(AH_ERR_NOMEM, err, errsz,
                          "the logged signals of %zu steps do not fit in the memory ceiling of "
                          "%zu MiB (--memory-limit MIB changes it)",
                          st->rec->n, S->mem_limit >> 20);
    }
    AH_STACK_CHECK(L, 0);
    /* nothing of the caller's frame stays behind */
    ah_lua_preview_set(st->preview_ctx, NULL);
    st->in = NULL;
    st->d = NULL;
    st->err = NULL;
    st->errsz = 0;
    return why;
}

/* ---- the read-only view of the state ---------------------------------------------------- *
 * The strategy gets a userdata whose metatable (protected) reads through to the state table:
 * a userdata has no fields of its own, so neither an assignment, rawset nor pairs reaches the
 * table behind it.  Tables inside the state (gear_ratios) are such views too. */

static int view_newindex(lua_State *L)
{
    char k[64];
    ah_lua_describe(L, 2, k, sizeof k);
    return luaL_error(L, "the strategy's state is read-only: it assigned to s[%s] (keep your own "
                         "values in local variables of the strategy)",
                      k);
}

/* The iterator pairs() gives: next over the hidden table (upvalue 1), which it never hands
 * out. */
static int view_next(lua_State *L)
{
    lua_settop(L, 2);
    if (lua_next(L, lua_upvalueindex(1))) return 2; /* stack now: view, key, value */
    lua_pushnil(L);
    return 1;
}

static int view_pairs(lua_State *L)
{
    state_ctx *c = lua_touserdata(L, lua_upvalueindex(2)); /* the state's view: every field */
    if (c) subscribe_all(L, lua_upvalueindex(1), c);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushcclosure(L, view_next, 1);
    lua_pushnil(L);
    lua_pushnil(L);
    return 3;
}

static int view_len(lua_State *L)
{
    lua_pushinteger(L, (lua_Integer)lua_rawlen(L, lua_upvalueindex(1)));
    return 1;
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* __index of the hidden state table: a field it does not have is a mistake ("s.tank_pressur"
 * would give nil and a wrong decision), so it is refused with the nearest name (the fields
 * sorted, so the message does not depend on the table's hash order). */
static int state_missing(lua_State *L)
{
    state_ctx *c = lua_touserdata(L, lua_upvalueindex(1));
    if (lua_type(L, 2) == LUA_TSTRING && c->valid) {
        const char *key = lua_tostring(L, 2);
        for (int k = 0; k < AH_SK_COUNT; k++)
            if (strcmp(key, state_key_name[k]) == 0) { /* a field not read before */
                subscribe(L, 1, c, k);
                push_field(L, c, k);
                return 1;
            }
    }
    subscribe_all(L, 1, c); /* the list below names every field */
    const char *names[64];
    int n = 0;
    lua_pushnil(L);
    while (n < 64 && lua_next(L, 1)) { /* stack now: state, key, [key, value] */
        lua_pop(L, 1);
        if (lua_type(L, -1) == LUA_TSTRING) names[n++] = lua_tostring(L, -1);
    }
    qsort(names, (size_t)n, sizeof names[0], cmp_name);
    char kd[80];
    ah_lua_describe(L, 2, kd, sizeof kd);
    const char *key = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : NULL;
    size_t best = SIZE_MAX;
    const char *near = NULL;
    for (int i = 0; key && i < n; i++) {
        size_t d = ah_edit_distance(key, names[i]);
        if (d < best) best = d, near = names[i];
    }
    if (near && best <= 3 && best < strlen(key))
        return luaL_error(L, "the strategy's state has no field %s (did you mean %s?)", kd, near);
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (int i = 0; i < n; i++) {
        if (i) luaL_addstring(&b, ", ");
        luaL_addstring(&b, names[i]);
    }
    luaL_pushresult(&b);
    return luaL_error(L, "the strategy's state has no field %s; its fields are: %s", kd,
                      lua_tostring(L, -1));
}

/* Pushes a read-only view of the table at idx; ctx (0: none) the index of the state's
 * state_ctx, for the state's own view. */
static void push_view(lua_State *L, int idx, int ctx, const char *what)
{
    idx = lua_absindex(L, idx);
    if (ctx) ctx = lua_absindex(L, ctx);
    lua_newuserdatauv(L, 0, 0);
    lua_createtable(L, 0, 5);
    lua_pushvalue(L, idx);
    lua_setfield(L, -2, "__index");
    lua_pushcfunction(L, view_newindex);
    lua_setfield(L, -2, "__newindex");
    lua_pushvalue(L, idx);
    if (ctx) lua_pushvalue(L, ctx);
    else lua_pushnil(L);
    lua_pushcclosure(L, view_pairs, 2);
    lua_setfield(L, -2, "__pairs");
    lua_pushvalue(L, idx);
    lua_pushcclosure(L, view_len, 1);
    lua_setfield(L, -2, "__len");
    lua_pushstring(L, what);
    lua_setfield(L, -2, "__metatable");
    lua_setmetatable(L, -2);
}

/* ---- setting up -------------------------------------------------------------------------- */

/* The fields of the state that never change during a run (set once at index 2). */
static void write_constants(lua_State *L, const ah_sim_config *c)
{
    lua_pushinteger(L, c->vehicle.n_gears);
    lua_setfield(L, 2, "n_gears");
    lua_createtable(L, c->vehicle.n_gears, 0);
    for (int i = 0; i < c->vehicle.n_gears; i++) {
        lua_pushnumber(L, c->vehicle.gear_ratios[i]);
        lua_rawseti(L, -2, i + 1);
    }
    push_view(L, -1, 0, "the strategy's state (read-only)");
    lua_setfield(L, 2, "gear_ratios");
    lua_pop(L, 1);
    static const struct {
        const char *key;
        size_t off;
    } constant[] = {
        {"wheel_radius", offsetof(ah_sim_config, vehicle.wheel_radius)},
        {"mass", offsetof(ah_sim_config, vehicle.mass)},
        {"driveline_efficiency", offsetof(ah_sim_config, vehicle.driveline_efficiency)},
        {"idle_speed", offsetof(ah_sim_config, engine.idle_speed)},
        {"max_speed", offsetof(ah_sim_config, engine.max_speed)},
        {"clutch_slip_speed", offsetof(ah_sim_config, driveline.clutch_slip_speed)},
        {"tank_max_pressure", offsetof(ah_sim_config, tank.max_pressure)},
        {"tank_min_pressure", offsetof(ah_sim_config, tank.min_pressure)},
    };
    for (size_t i = 0; i < sizeof constant / sizeof constant[0]; i++) {
        lua_pushnumber(L, *(const double *)(const void *)((const char *)c + constant[i].off));
        lua_setfield(L, 2, constant[i].key);
    }
    lua_pushboolean(L, c->charging_valve);
    lua_setfield(L, 2, "charging_valve");
}

/* strategy.reads = {"speed", "force", ...}: the step's fields the step function takes as
 * arguments after s, each a field that changes from step to step, each once.  Reads the
 * strategy table at idx into st. */
static void read_reads(lua_State *L, int idx, ah_lua_strategy *st)
{
    lua_getfield(L, idx, "reads");
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    char d[120], list[AH_SK_COUNT * 24];
    list[0] = '\0';
    for (int k = 0; k < AH_SK_COUNT; k++) {
        size_t n = strlen(list);
        snprintf(list + n, sizeof list - n, "%s%s", k ? ", " : "", state_key_name[k]);
    }
    if (!lua_istable(L, -1))
        luaL_error(L, "strategy.reads = %s is not allowed: a list of the state's fields is "
                      "(of %s)",
                   ah_lua_describe(L, -1, d, sizeof d), list);
    lua_Integer n = (lua_Integer)lua_rawlen(L, -1);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        const char *name = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : NULL;
        int k = 0, near = -1;
        size_t best = SIZE_MAX;
        while (name && k < AH_SK_COUNT && strcmp(name, state_key_name[k]) != 0) {
            size_t dd = ah_edit_distance(name, state_key_name[k]);
            if (dd < best) best = dd, near = k;
            k++;
        }
        if (!name || k == AH_SK_COUNT) {
            char hint[64] = "";
            if (name && near >= 0 && best <= 3 && best < strlen(name))
                snprintf(hint, sizeof hint, " (did you mean %s?)", state_key_name[near]);
            luaL_error(L, "strategy.reads[%d] = %s is not allowed%s: the fields a step function "
                          "may take as arguments are %s",
                       (int)i, ah_lua_describe(L, -1, d, sizeof d), hint, list);
        }
        for (int j = 0; j < st->nreads; j++)
            if (st->reads[j] == k)
                luaL_error(L, "strategy.reads lists %s twice (at %d and %d): list each field "
                              "once",
                           name, j + 1, (int)i);
        st->reads[st->nreads++] = (unsigned char)k; /* at most AH_SK_COUNT: each once */
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

/* Builds the state table and the table of what a step needs (UV_*): pushes the latter.
 * Arguments: the scenario and the strategy (light userdata). */
static int setup_protected(lua_State *L)
{
    ah_scenario *sc = lua_touserdata(L, 1);
    ah_lua_strategy *st = lua_touserdata(L, 2);
    lua_settop(L, 2);
    ah_lua_push_cycle_view(L, sc);                       /* 3: the cycle view */
    lua_rawgeti(L, LUA_REGISTRYINDEX, sc->strategy_ref); /* 1: the step function */
    lua_replace(L, 1);
    lua_pushnil(L);
    lua_replace(L, 2); /* 2: free for the state table */
    if (!lua_isfunction(L, 1))
        return luaL_error(L, "the scenario's strategy is not loaded (no step function)");
    lua_Debug ar;
    lua_pushvalue(L, 1);
    lua_getinfo(L, ">S", &ar);
    snprintf(st->where, sizeof st->where, "%s:%d", ar.short_src, ar.linedefined);
    if (sc->strategy_obj != LUA_NOREF) {
        lua_rawgeti(L, LUA_REGISTRYINDEX, sc->strategy_obj);
        read_reads(L, -1, st);
        lua_pop(L, 1);
    }

    lua_createtable(L, 0, 40); /* 2: the state table */
    lua_replace(L, 2);
    write_constants(L, &sc->config);
    /* the look-ahead: the resolved cycle and s:preview (script_strategy_cycle.c) */
    lua_pushvalue(L, 3);
    lua_setfield(L, 2, "cycle");
    ah_lua_push_preview(L, sc, st);
    lua_setfield(L, 2, "preview");
    lua_settop(L, 2);
    /* the engine model, for strategies that ask what a torque costs; the module is opened
     * afresh, not found through package.loaded, which the script can change */
    lua_pushcfunction(L, ah_luaopen_core);
    lua_call(L, 0, 1);
    lua_getfield(L, -1, "engine_model");
    lua_rawgeti(L, LUA_REGISTRYINDEX, sc->table_ref);
    lua_getfield(L, -1, "engine");
    lua_remove(L, -2);
    lua_call(L, 1, 1);
    lua_setfield(L, 2, "engine");
    lua_settop(L, 2);
    /* a field the state does not have is refused by name */
    lua_createtable(L, 0, 2);                                     /* 3: the metatable */
    st->state_ctx = lua_newuserdatauv(L, sizeof(state_ctx), 0); /* 4 */
    memset(st->state_ctx, 0, sizeof(state_ctx));
    lua_pushvalue(L, 4);
    lua_pushcclosure(L, state_missing, 1);
    lua_setfield(L, 3, "__index");
    lua_pushliteral(L, "the strategy's state (read-only)");
    lua_setfield(L, 3, "__metatable");
    lua_pushvalue(L, 3);
    lua_setmetatable(L, 2);
    push_view(L, 2, 4, "the strategy's state (read-only)");
    lua_replace(L, 3);
    lua_settop(L, 3); /* 3: the view */

    /* the upvalues, in ORDER UPVALUES */
    luaL_checkstack(L, UV_COUNT + 8, "the strategy's state keys");
    lua_pushlightuserdata(L, st); /* UV_CONTEXT */
    lua_insert(L, 3);             /* 4: the view, UV_PROXY */
    for (int i = 0; i < AH_SK_COUNT; i++) lua_pushstring(L, state_key_name[i]);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        lua_pushstring(L, ah_mode_name((ah_mode)m));
        st->mode_str[m] = lua_tostring(L, -1);
    }
    for (int k = 0; k < AH_CLUTCH_COUNT; k++) lua_pushstring(L, ah_clutch_name((ah_clutch)k));
    for (int k = 0; k < AH_DK_COUNT; k++) {
        lua_pushstring(L, decision_key_name[k]);
        st->decision_key[k] = lua_tostring(L, -1);
    }
    /* the values a step needs, in a table at UV_* (ah_lua_strategy.uv_idx) */
    int t = lua_gettop(L) - UV_COUNT + 1;
    lua_createtable(L, UV_COUNT, 0);
    lua_insert(L, t);
    for (int i = UV_COUNT; i >= 1; i--) lua_rawseti(L, t, i);
    return 1;
}

void ah_lua_strategy_begin(lua_State *L, ah_scenario *sc, ah_lua_strategy *st)
{
    memset(st, 0, sizeof *st);
    st->S = ah_script_of(L);
    st->L = L;
    st->vehicle = &sc->config.vehicle;
    AH_STACK_MARK(L);
    lua_pushcfunction(L, ah_lua_msgh);
    st->msgh_idx = lua_gettop(L);
    lua_pushcfunction(L, setup_protected);
    lua_pushlightuserdata(L, sc);
    lua_pushlightuserdata(L, st);
    int level = ah_budget_enter(st->S, AH_ENTRY_SETUP);
    int rc = ah_lua_pcall(L, 2, 1, st->msgh_idx);
    if (rc == LUA_ERRMEM) {
        char m[512];
        ah_script_error(L, rc, st->S->budget_hits, m, sizeof m);
        lua_pushstring(L, m);
    }
    ah_budget_leave(st->S, level);
    if (rc != LUA_OK) lua_error(L); /* the caller's protected call reports it */
    st->uv_idx = lua_gettop(L);
    lua_rawgeti(L, st->uv_idx, UV_STEP_FN);
    st->fn_idx = lua_gettop(L);
    lua_rawgeti(L, st->uv_idx, UV_PROXY);
    st->proxy_idx = lua_gettop(L);
    lua_rawgeti(L, st->uv_idx, UV_STATE);
    st->state_idx = lua_gettop(L);
    /* the room a step takes (the function, s, the arguments, a key and a value, the
     * decision's reading), made once: the steps push nothing that could fail */
    luaL_checkstack(L, AH_SK_COUNT + 16, "the strategy's step");
    AH_STACK_CHECK(L, 5); /* the message handler, the table, the function, s, the state */
}
