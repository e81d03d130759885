/* script_strategy.c — the strategy called every step.  One protected call per step runs a C
 * closure that writes the state into one reused table (raw sets: a strategy's metatable on
 * the state cannot run code there), calls the step function and checks the decision field by
 * field (mode, gear, fallback, strict, valve events) without running any Lua code of the
 * script's, so a longjmp never crosses the physics.  The step allocates nothing and reads no
 * clock: its CPU-time budget costs two stores (script_internal.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "script_internal.h"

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

static const char *const mode_list = "off, idle, cutoff, conventional, motor, pump, supercharge, "
                                     "undercharge";

static int parse_mode(lua_State *L, int idx, ah_mode *m)
{
    size_t len;
    if (lua_type(L, idx) != LUA_TSTRING) return -1;
    const char *s = lua_tolstring(L, idx, &len);
    if (strlen(s) != len) return -1; /* an embedded NUL is not a mode */
    return ah_mode_parse(s, m);
}

/* Inside the step closure the mode names are upvalues: a mode returned as a literal is the
 * same interned string, so identity finds it without comparing characters. */
static int parse_mode_fast(lua_State *L, int idx, ah_mode *m);
static int option_key(const ah_lua_strategy *st, const char *k);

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

static int read_controls(ah_lua_strategy *st, const results *r, int idx, ah_decision *d)
{
    lua_State *L = st->L;
    static const struct {
        const char *name;
        size_t off;
    } f[] = {
        {"charging_open", offsetof(ah_controls, charging_open)},
        {"charging_close", offsetof(ah_controls, charging_close)},
        {"charging_close_pressure", offsetof(ah_controls, charging_close_pressure)},
        {"intake_close", offsetof(ah_controls, intake_close)},
        {"exhaust_open", offsetof(ah_controls, exhaust_open)},
        {"exhaust_close", offsetof(ah_controls, exhaust_close)},
        {"intake_pressure", offsetof(ah_controls, intake_pressure)},
        {"fuel_mass", offsetof(ah_controls, fuel_mass)},
    };
    ah_controls_default(&d->controls);
    d->has_controls = 1;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        size_t len = 0;
        const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tolstring(L, -2, &len) : NULL;
        size_t i;
        for (i = 0; k && i < sizeof f / sizeof f[0]; i++)
            if (strlen(f[i].name) == len && strcmp(k, f[i].name) == 0) break;
        if (!k || i == sizeof f / sizeof f[0]) {
            char kd[80];
            ah_lua_describe(L, -2, kd, sizeof kd);
            lua_pop(L, 2);
            return refuse(st, r->base, r->nres,
                          "the decision's controls has an unknown field %s; allowed: "
                          "charging_open, charging_close, charging_close_pressure, "
                          "intake_close, exhaust_open, exhaust_close, intake_pressure, "
                          "fuel_mass (SI units)",
                          kd);
        }
        if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(lua_tonumber(L, -1))) {
            char vd[120];
            ah_lua_describe(L, -1, vd, sizeof vd);
            lua_pop(L, 2);
            return refuse(st, r->base, r->nres,
                          "the decision's controls.%s = %s is not allowed: a finite number is",
                          f[i].name, vd);
        }
        *(double *)((char *)&d->controls + f[i].off) = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    return 0;
}

static int read_options(ah_lua_strategy *st, const results *r, int idx, ah_decision *d,
                        int *has_mode)
{
    lua_State *L = st->L;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        size_t len = 0;
        const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tolstring(L, -2, &len) : "";
        if (strlen(k) != len) k = "";
        int vi = lua_gettop(L);
        char vd[120];
        int which = option_key(st, k);
        if (which == 0) {
            *has_mode = 1;
            if (parse_mode_fast(L, vi, &d->mode)) {
                ah_lua_describe(L, vi, vd, sizeof vd);
                lua_pop(L, 2);
                return refuse(st, r->base, r->nres,
                              "the decision's mode %s is not allowed: the modes are %s", vd,
                              mode_list);
            }
        } else if (which == 1) {
            if (parse_gear(L, vi, st->vehicle->n_gears, &d->gear)) {
                ah_lua_describe(L, vi, vd, sizeof vd);
                lua_pop(L, 2);
                return refuse(st, r->base, r->nres,
                              "the decision's gear %s is not allowed: a whole number from 1 to "
                              "%d is",
                              vd, st->vehicle->n_gears);
            }
        } else if (which == 2) {
            if (parse_mode_fast(L, vi, &d->fallback)) {
                ah_lua_describe(L, vi, vd, sizeof vd);
                lua_pop(L, 2);
                return refuse(st, r->base, r->nres,
                              "the decision's fallback %s is not allowed: the modes are %s", vd,
                              mode_list);
            }
            d->has_fallback = 1;
        } else if (which == 3) {
            if (lua_type(L, vi) != LUA_TBOOLEAN) {
                ah_lua_describe(L, vi, vd, sizeof vd);
                lua_pop(L, 2);
                return refuse(st, r->base, r->nres,
                              "the decision's strict %s is not allowed: true or false is", vd);
            }
            d->strict = lua_toboolean(L, vi);
        } else if (which == 4) {
            if (!lua_istable(L, vi)) {
                ah_lua_describe(L, vi, vd, sizeof vd);
                lua_pop(L, 2);
                return refuse(st, r->base, r->nres,
                              "the decision's controls %s is not allowed: a table of valve "
                              "events is",
                              vd);
            }
            if (read_controls(st, r, vi, d)) {
                lua_pop(L, 2);
                return 1;
            }
        } else {
            ah_lua_describe(L, -2, vd, sizeof vd);
            lua_pop(L, 2);
            return refuse(st, r->base, r->nres,
                          "the decision has an unknown field %s; allowed: mode, gear, fallback, "
                          "strict, controls",
                          vd);
        }
        lua_pop(L, 1);
    }
    return 0;
}

/* The three results at base: (mode [, gear [, options]]) or ({mode = ..., ...}). */
static int read_decision(ah_lua_strategy *st, int base, ah_decision *d)
{
    lua_State *L = st->L;
    int nres = lua_isnil(L, base + 2) ? (lua_isnil(L, base + 1) ? 1 : 2) : 3;
    results r = {base, nres};
    char vd[120];
    int has_mode = 0;
    if (lua_istable(L, base)) {
        if (read_options(st, &r, base, d, &has_mode)) return 1;
        if (!has_mode)
            return refuse(st, base, nres, "the decision table has no mode: the modes are %s",
                          mode_list);
        return 0;
    }
    if (parse_mode_fast(L, base, &d->mode)) {
        if (lua_isnil(L, base))
            return refuse(st, base, nres, "the strategy returned no mode: the modes are %s",
                          mode_list);
        ah_lua_describe(L, base, vd, sizeof vd);
        return refuse(st, base, nres, "the strategy returned mode %s: the modes are %s", vd,
                      mode_list);
    }
    if (!lua_isnil(L, base + 1) && parse_gear(L, base + 1, st->vehicle->n_gears, &d->gear)) {
        ah_lua_describe(L, base + 1, vd, sizeof vd);
        return refuse(st, base, nres,
                      "the strategy returned gear %s: a whole number from 1 to %d is allowed",
                      vd, st->vehicle->n_gears);
    }
    if (lua_istable(L, base + 2)) {
        if (read_options(st, &r, base + 2, d, &has_mode)) return 1;
        if (has_mode) /* the positional mode is the decision's; a second one is a mistake */
            return refuse(st, base, nres,
                          "the strategy returned a mode and an options table with another "
                          "mode: give it once");
        return 0;
    }
    if (!lua_isnil(L, base + 2)) {
        ah_lua_describe(L, base + 2, vd, sizeof vd);
        return refuse(st, base, nres,
                      "the strategy's third result %s is not allowed: an options table is", vd);
    }
    return 0;
}

/* ---- the protected step ------------------------------------------------------------------ */

/* The state's per-step fields, in the order step_closure writes them.  Their key strings are
 * upvalues of the closure, so a write hashes nothing. */
static const char *const step_keys[] = {
    "t", "dt", "speed", "target_speed", "target_accel", "grade", "force", "power",
    "engine_speed", "tank_pressure", "tank_temperature", "tank_mass", "soc", "soc_pressure",
    "soc_exergy", "distance", "fuel_mass", "step", "gear", "mode", "clutch"};
#define NKEYS ((int)(sizeof step_keys / sizeof step_keys[0]))
#define NNUM 17 /* the numeric fields, first in step_keys */
#define KEY(i) lua_upvalueindex(4 + (i))
#define MODE_NAME(m) lua_upvalueindex(4 + NKEYS + (m))
#define CLUTCH_NAME(c) lua_upvalueindex(4 + NKEYS + AH_MODE_COUNT + (c))
#define NCLUTCH 3
#define PROXY lua_upvalueindex(4 + NKEYS + AH_MODE_COUNT + NCLUTCH + 5)

static int parse_mode_fast(lua_State *L, int idx, ah_mode *m)
{
    if (lua_type(L, idx) != LUA_TSTRING) return -1;
    const ah_lua_strategy *st = lua_touserdata(L, lua_upvalueindex(3));
    const char *s = lua_tostring(L, idx);
    for (int k = 0; k < AH_MODE_COUNT; k++)
        if (s == st->mode_str[k]) {
            *m = (ah_mode)k;
            return 0;
        }
    return parse_mode(L, idx, m); /* a string built at run time: compare its characters */
}

/* Which decision key k is: 0..4 by pointer (interned literals), else by characters, -1. */
static int option_key(const ah_lua_strategy *st, const char *k)
{
    static const char *const names[5] = {"mode", "gear", "fallback", "strict", "controls"};
    for (int i = 0; i < 5; i++)
        if (k == st->opt_key[i]) return i;
    for (int i = 0; i < 5; i++)
        if (strcmp(k, names[i]) == 0) return i;
    return -1;
}

/* Upvalues: 1 the step function, 2 the state table, 3 the ah_lua_strategy (light), 4... the
 * keys, then the mode names and the clutch names. */
static int step_closure(lua_State *L)
{
    ah_lua_strategy *st = lua_touserdata(L, lua_upvalueindex(3));
    const ah_sim_input *in = st->in;
    lua_pushvalue(L, lua_upvalueindex(2)); /* 1: the state */
    const double num[NNUM] = {in->t, in->dt, in->speed, in->target_speed, in->target_accel,
                              in->grade, in->force, in->power, in->engine_speed,
                              in->tank_pressure, in->tank_temperature, in->tank_mass, in->soc,
                              in->soc_pressure, in->soc_exergy, in->distance, in->fuel_mass};
    /* only what changed since the last step is written (a strategy must not assign to the
     * state: docs/scripting.md) */
    int all = !st->written;
    for (int k = 0; k < NNUM; k++) {
        if (!all && memcmp(&num[k], &st->last_num[k], sizeof num[k]) == 0) continue;
        st->last_num[k] = num[k];
        lua_pushvalue(L, KEY(k));
        lua_pushnumber(L, num[k]);
        lua_rawset(L, 1);
    }
    int k = NNUM;
    if (all || in->step != st->last_step) {
        st->last_step = in->step;
        lua_pushvalue(L, KEY(k));
        lua_pushinteger(L, in->step);
        lua_rawset(L, 1);
    }
    k++;
    if (all || in->gear != st->last_gear) {
        st->last_gear = in->gear;
        lua_pushvalue(L, KEY(k));
        lua_pushinteger(L, in->gear);
        lua_rawset(L, 1);
    }
    k++;
    if (all || (int)in->mode != st->last_mode) {
        st->last_mode = (int)in->mode;
        lua_pushvalue(L, KEY(k));
        lua_pushvalue(L, MODE_NAME(in->mode));
        lua_rawset(L, 1);
    }
    k++;
    if (all || (int)in->clutch != st->last_clutch) {
        st->last_clutch = (int)in->clutch;
        lua_pushvalue(L, KEY(k));
        lua_pushvalue(L, CLUTCH_NAME(in->clutch));
        lua_rawset(L, 1);
    }
    st->written = 1;
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushvalue(L, PROXY);
    lua_call(L, 1, 3); /* 2, 3, 4: the decision */
    read_decision(st, 2, st->d);
    return 0;
}

int ah_lua_strategy_step(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                         size_t errsz)
{
    ah_lua_strategy *st = ud;
    lua_State *L = st->L;
    ah_script *S = st->S;
    st->in = in;
    st->d = d;
    st->err = err;
    st->errsz = errsz;
    st->refused = 0;
    lua_pushvalue(L, st->call_idx);
    unsigned hits = S->budget_hits;
    int level = ah_budget_enter_call(S);
    int rc = lua_pcall(L, 0, 0, st->msgh_idx);
    ah_budget_leave(S, level);
    if (rc != LUA_OK) {
        ah_script_error(L, rc, hits, err, errsz);
        lua_pop(L, 1);
        return 1;
    }
    return st->refused;
}

/* ---- setting up -------------------------------------------------------------------------- */

/* Builds the state table and the step closure: pushes the closure.  Arguments: the scenario
 * and the strategy (light userdata). */
/* The strategy's view of the state is read-only: a write is refused (so the program can skip
 * writing fields that did not change, and a strategy cannot corrupt its next input). */
static int state_newindex(lua_State *L)
{
    char k[64];
    ah_lua_describe(L, 2, k, sizeof k);
    return luaL_error(L, "the strategy's state is read-only: it assigned to s[%s] (keep your own "
                         "values in local variables of the strategy)",
                      k);
}

static int luaB_next_compat(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    lua_settop(L, 2);
    if (lua_next(L, 1)) return 2;
    lua_pushnil(L);
    return 1;
}

static int state_pairs(lua_State *L)
{
    lua_pushcfunction(L, luaB_next_compat);
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_pushnil(L);
    return 3;
}

static int setup_protected(lua_State *L)
{
    ah_scenario *sc = lua_touserdata(L, 1);
    ah_lua_strategy *st = lua_touserdata(L, 2);
    lua_settop(L, 0);
    lua_rawgeti(L, LUA_REGISTRYINDEX, sc->strategy_ref); /* 1: the step function */
    if (!lua_isfunction(L, 1))
        return luaL_error(L, "the scenario's strategy is not loaded (no step function)");
    lua_Debug ar;
    lua_pushvalue(L, 1);
    lua_getinfo(L, ">S", &ar);
    snprintf(st->where, sizeof st->where, "%s:%d", ar.short_src, ar.linedefined);

    /* 2: the state table; fields that never change are set once */
    const ah_sim_config *c = &sc->config;
    lua_createtable(L, 0, 40);
    lua_pushinteger(L, c->vehicle.n_gears);
    lua_setfield(L, 2, "n_gears");
    lua_createtable(L, c->vehicle.n_gears, 0);
    for (int i = 0; i < c->vehicle.n_gears; i++) {
        lua_pushnumber(L, c->vehicle.gear_ratios[i]);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, 2, "gear_ratios");
#define SETN(k, v)                                                                          \
    lua_pushnumber(L, (v));                                                                \
    lua_setfield(L, 2, k)
    SETN("wheel_radius", c->vehicle.wheel_radius);
    SETN("mass", c->vehicle.mass);
    SETN("driveline_efficiency", c->vehicle.driveline_efficiency);
    SETN("idle_speed", c->engine.idle_speed);
    SETN("max_speed", c->engine.max_speed);
    SETN("clutch_slip_speed", c->driveline.clutch_slip_speed);
    SETN("tank_max_pressure", c->tank.max_pressure);
    SETN("tank_min_pressure", c->tank.min_pressure);
#undef SETN
    lua_pushboolean(L, c->charging_valve);
    lua_setfield(L, 2, "charging_valve");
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

    lua_pushlightuserdata(L, st);
    luaL_checkstack(L, NKEYS + AH_MODE_COUNT + NCLUTCH + 5 + 8, "the strategy's state keys");
    for (int i = 0; i < NKEYS; i++) lua_pushstring(L, step_keys[i]);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        lua_pushstring(L, ah_mode_name((ah_mode)m));
        st->mode_str[m] = lua_tostring(L, -1);
    }
    for (int k = 0; k < NCLUTCH; k++) lua_pushstring(L, ah_clutch_name((ah_clutch)k));
    static const char *const opt_names[5] = {"mode", "gear", "fallback", "strict", "controls"};
    for (int k = 0; k < 5; k++) {
        lua_pushstring(L, opt_names[k]);
        st->opt_key[k] = lua_tostring(L, -1);
    }
    /* the proxy the strategy reads through */
    lua_createtable(L, 0, 0);
    lua_createtable(L, 0, 4);
    lua_pushvalue(L, 2);
    lua_setfield(L, -2, "__index");
    lua_pushcfunction(L, state_newindex);
    lua_setfield(L, -2, "__newindex");
    lua_pushvalue(L, 2);
    lua_pushcclosure(L, state_pairs, 1);
    lua_setfield(L, -2, "__pairs");
    lua_pushliteral(L, "the strategy's state (read-only)");
    lua_setfield(L, -2, "__metatable");
    lua_setmetatable(L, -2);
    lua_pushcclosure(L, step_closure, 3 + NKEYS + AH_MODE_COUNT + NCLUTCH + 5 + 1);
    return 1;
}

void ah_lua_strategy_begin(lua_State *L, ah_scenario *sc, ah_lua_strategy *st)
{
    memset(st, 0, sizeof *st);
    st->S = ah_script_of(L);
    st->L = L;
    st->vehicle = &sc->config.vehicle;
    lua_pushcfunction(L, ah_lua_msgh);
    st->msgh_idx = lua_gettop(L);
    lua_pushcfunction(L, setup_protected);
    lua_pushlightuserdata(L, sc);
    lua_pushlightuserdata(L, st);
    int level = ah_budget_enter(st->S, AH_ENTRY_SETUP);
    int rc = lua_pcall(L, 2, 1, st->msgh_idx);
    if (rc == LUA_ERRMEM) {
        char m[512];
        ah_script_error(L, rc, st->S->budget_hits, m, sizeof m);
        lua_pushstring(L, m);
    }
    ah_budget_leave(st->S, level);
    if (rc != LUA_OK) lua_error(L); /* the caller's protected call reports it */
    st->call_idx = lua_gettop(L);
}
