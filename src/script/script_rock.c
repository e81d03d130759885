/* script_rock.c — `airhybrid.core` for a stock Lua 5.4 (the LuaRocks module, docs/install.md):
 * the C module that `require "airhybrid"` loads from lua5.4 or any host program.
 *
 * The host's Lua state is not one the program created: it has no sandbox, no budgets and no
 * memory ceiling of ours, and the rest of src/script expects its own states.  So the host
 * never runs our C code on its own state.  Each scenario file runs in a fresh state of the
 * program's (sandboxed unless the caller passes trust = true, with the CLI's budgets and
 * ceiling), and its summary comes back as a plain table; an engine model lives in a private
 * state of the module and the host holds a proxy whose methods copy their plain-data
 * arguments in and the results out.  Cycle files are read here with the host's own rights
 * (the host is trusted: it could read them with io.open anyway).
 */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "script_internal.h"
#include "trace_formats.h"

#ifndef AH_VERSION
#define AH_VERSION "0.1.0"
#endif

#define HOST_KEY "airhybrid.host"
#define MODEL_KEY "airhybrid.host_engine"
#define COPY_DEPTH 32

typedef struct {
    ah_script *inner; /* the private state of the engine models; NULL until the first one */
} host_ud;

typedef struct {
    int ref; /* the model in the inner state's registry */
} model_ud;

/* ---- copying plain data between two states ----------------------------------------------- */

/* Pushes onto `to` a copy of the value at `idx` of `from`: nil, booleans, numbers, strings and
 * tables of them (keys too).  Returns NULL, or what could not be copied (nothing pushed). */
static const char *copy_value(lua_State *from, int idx, lua_State *to, int depth)
{
    idx = lua_absindex(from, idx);
    if (!lua_checkstack(to, 4) || !lua_checkstack(from, 4)) return "too deep a table";
    switch (lua_type(from, idx)) {
    case LUA_TNIL: lua_pushnil(to); return NULL;
    case LUA_TBOOLEAN: lua_pushboolean(to, lua_toboolean(from, idx)); return NULL;
    case LUA_TNUMBER:
        if (lua_isinteger(from, idx)) lua_pushinteger(to, lua_tointeger(from, idx));
        else lua_pushnumber(to, lua_tonumber(from, idx));
        return NULL;
    case LUA_TSTRING: {
        size_t n;
        const char *s = lua_tolstring(from, idx, &n);
        lua_pushlstring(to, s, n);
        return NULL;
    }
    case LUA_TTABLE: {
        if (depth >= COPY_DEPTH) return "a table nested more than 32 deep (a cycle?)";
        lua_newtable(to);
        lua_pushnil(from);
        while (lua_next(from, idx)) {           /* from: ..., key, value */
            const char *bad = copy_value(from, -2, to, depth + 1);
            if (!bad) {
                bad = copy_value(from, -1, to, depth + 1);
                if (bad) lua_pop(to, 1);
            }
            if (bad) {
                lua_pop(from, 2);
                lua_pop(to, 1);
                return bad;
            }
            lua_rawset(to, -3);
            lua_pop(from, 1);                   /* from: ..., key */
        }
        return NULL;
    }
    default: return "a function or userdata (only plain data crosses into the engine model)";
    }
}

typedef struct {
    lua_State *host;
    int first, last; /* the host's arguments to copy */
    const char *bad;
} copy_in_args;

/* Runs in the inner state, protected (its memory ceiling may stop a copy). */
static int copy_in_protected(lua_State *L)
{
    copy_in_args *a = lua_touserdata(L, 1);
    lua_pop(L, 1);
    int pushed = 0;
    for (int i = a->first; i <= a->last && !a->bad; i++)
        if (!(a->bad = copy_value(a->host, i, L, 0))) pushed++;
    return pushed; /* the caller's lua_pcall pads with nils up to the count it asked for */
}

/* ---- the host object and the inner state ------------------------------------------------- */

static host_ud *host_of(lua_State *L)
{
    return luaL_checkudata(L, lua_upvalueindex(1), HOST_KEY);
}

static int host_gc(lua_State *L)
{
    host_ud *h = luaL_checkudata(L, 1, HOST_KEY);
    if (h->inner) ah_script_free(h->inner);
    h->inner = NULL;
    return 0;
}

static ah_script *inner_of(lua_State *L, host_ud *h)
{
    if (!h->inner) {
        ah_script_opts o;
        ah_script_opts_defaults(&o);
        char err[1024];
        if (ah_script_new(&h->inner, &o, err, sizeof err))
            luaL_error(L, "airhybrid: cannot create the engine models' state: %s", err);
    }
    return h->inner;
}

/* Calls, in the inner state, function(args...) where the function is on the inner stack at
 * `fn` and the args are the host's [first, last]; leaves the results on the inner stack.
 * Raises a host error with the inner message on failure. */
static int inner_call(lua_State *L, ah_script *S, int fn, int first, int last)
{
    lua_State *I = S->L;
    lua_pushcfunction(I, ah_lua_msgh);
    lua_insert(I, fn);                          /* I: ..., msgh, fn */
    copy_in_args a = {L, first, last, NULL};
    lua_pushcfunction(I, copy_in_protected);
    lua_pushlightuserdata(I, &a);
    if (ah_lua_pcall(I, 1, last - first + 1, 0) != LUA_OK || a.bad) {
        char msg[512];
        snprintf(msg, sizeof msg, "%s", a.bad ? a.bad : lua_tostring(I, -1));
        lua_settop(I, 0);
        return luaL_error(L, "airhybrid: an argument cannot be passed: %s", msg);
    }
    if (ah_lua_pcall(I, last - first + 1, LUA_MULTRET, fn) != LUA_OK) {
        char msg[2048];
        snprintf(msg, sizeof msg, "%s", lua_tostring(I, -1) ? lua_tostring(I, -1) : "error");
        lua_settop(I, 0);
        return luaL_error(L, "%s", msg);
    }
    lua_remove(I, fn);                          /* I: ..., results */
    return lua_gettop(I) - fn + 1;
}

/* Copies the inner stack's values from `from` to the top onto the host and clears the inner
 * stack. */
static int results_out(lua_State *L, lua_State *I, int from)
{
    int n = lua_gettop(I) - from + 1;
    luaL_checkstack(L, n + 4, "airhybrid results");
    for (int i = from; i <= lua_gettop(I); i++) {
        const char *bad = copy_value(I, i, L, 0);
        if (bad) {
            lua_settop(I, 0);
            return luaL_error(L, "airhybrid: a result cannot be returned: %s", bad);
        }
    }
    lua_settop(I, 0);
    return n;
}

/* ---- engine models ----------------------------------------------------------------------- */

/* In the inner state: airhybrid.core.engine_model(table), from a freshly opened core. */
static int inner_engine_model(lua_State *L)
{
    lua_pushcfunction(L, ah_luaopen_core);
    lua_call(L, 0, 1);
    lua_getfield(L, -1, "engine_model");
    lua_pushvalue(L, 1);
    lua_call(L, 1, 1);
    return 1;
}

/* engine_model(engine_table) -> a model whose methods are those of the program's */
static int h_engine_model(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    lua_settop(L, 1);
    host_ud *h = host_of(L);
    ah_script *S = inner_of(L, h);
    lua_State *I = S->L;
    lua_settop(I, 0);
    lua_pushcfunction(I, inner_engine_model);
    inner_call(L, S, 1, 1, 1);                  /* I: model */
    model_ud *m = lua_newuserdatauv(L, sizeof *m, 1);
    m->ref = luaL_ref(I, LUA_REGISTRYINDEX);
    lua_settop(I, 0);
    lua_pushvalue(L, lua_upvalueindex(1));      /* the model keeps the host object alive */
    lua_setiuservalue(L, -2, 1);
    luaL_setmetatable(L, MODEL_KEY);
    return 1;
}

static int model_gc(lua_State *L)
{
    model_ud *m = luaL_checkudata(L, 1, MODEL_KEY);
    lua_getiuservalue(L, 1, 1);
    host_ud *h = lua_touserdata(L, -1);
    if (h && h->inner && m->ref != LUA_NOREF) luaL_unref(h->inner->L, LUA_REGISTRYINDEX, m->ref);
    m->ref = LUA_NOREF;
    return 0;
}

/* model:method(...) — upvalue 1 the method's name */
static int model_method(lua_State *L)
{
    model_ud *m = luaL_checkudata(L, 1, MODEL_KEY);
    lua_getiuservalue(L, 1, 1);
    host_ud *h = lua_touserdata(L, -1);
    lua_pop(L, 1);
    if (!h || !h->inner || m->ref == LUA_NOREF) return luaL_error(L, "the engine model is closed");
    lua_State *I = h->inner->L;
    lua_settop(I, 0);
    lua_rawgeti(I, LUA_REGISTRYINDEX, m->ref);  /* I: model */
    lua_getfield(I, 1, lua_tostring(L, lua_upvalueindex(1)));
    lua_insert(I, 1);                           /* I: method, model */
    /* the model is the first argument: call method(model, host args 2..n) */
    int nargs = lua_gettop(L);
    lua_pushcfunction(I, ah_lua_msgh);
    lua_insert(I, 1);                           /* I: msgh, method, model */
    copy_in_args a = {L, 2, nargs, NULL};
    lua_pushcfunction(I, copy_in_protected);
    lua_pushlightuserdata(I, &a);
    if (ah_lua_pcall(I, 1, nargs - 1, 0) != LUA_OK || a.bad) {
        char msg[512];
        snprintf(msg, sizeof msg, "%s", a.bad ? a.bad : lua_tostring(I, -1));
        lua_settop(I, 0);
        return luaL_error(L, "airhybrid: an argument cannot be passed: %s", msg);
    }
    if (ah_lua_pcall(I, nargs, LUA_MULTRET, 1) != LUA_OK) {
        char msg[2048];
        snprintf(msg, sizeof msg, "%s", lua_tostring(I, -1) ? lua_tostring(I, -1) : "error");
        lua_settop(I, 0);
        return luaL_error(L, "%s", msg);
    }
    return results_out(L, I, 2);
}

/* ---- whole runs -------------------------------------------------------------------------- */

static double opt_number(lua_State *L, int t, const char *k, double dflt)
{
    lua_getfield(L, t, k);
    double v = dflt;
    if (!lua_isnil(L, -1)) {
        if (!lua_isnumber(L, -1)) luaL_error(L, "run: opts.%s must be a number", k);
        v = lua_tonumber(L, -1);
    }
    lua_pop(L, 1);
    return v;
}

/* The host's opts table at idx (none or nil: the defaults) into o, as the CLI's options:
 * trust, memory_limit (MiB), time_budget (s per load and per strategy call, 0 for none),
 * cycles (a data directory or a list of up to three, kept in dirs). */
static void run_opts(lua_State *L, int idx, ah_script_opts *o, char dirs[4][PATH_MAX])
{
    ah_script_opts_defaults(o);
    if (lua_isnoneornil(L, idx)) return;
    luaL_checktype(L, idx, LUA_TTABLE);
    lua_getfield(L, idx, "trust");
    o->trusted = lua_toboolean(L, -1);
    lua_pop(L, 1);
    double mib = opt_number(L, idx, "memory_limit", 256);
    if (!(mib >= 1 && mib <= 1e6))
        luaL_error(L, "run: opts.memory_limit %g is out of range (1 to 1e6 MiB)", mib);
    o->memory_limit = (size_t)(mib * 1048576.0);
    double tb = opt_number(L, idx, "time_budget", -2);
    if (tb != -2) o->time_budget = o->call_budget = tb > 0 ? tb : AH_SCRIPT_NO_BUDGET;
    lua_getfield(L, idx, "cycles");
    int nd = 0;
    if (lua_type(L, -1) == LUA_TSTRING) {
        snprintf(dirs[nd], PATH_MAX, "%s", lua_tostring(L, -1));
        o->data_dirs[nd] = dirs[nd];
        nd++;
    } else if (lua_istable(L, -1)) {
        for (int i = 1; i <= 3; i++) {
            lua_rawgeti(L, -1, i);
            if (lua_type(L, -1) == LUA_TSTRING) {
                snprintf(dirs[nd], PATH_MAX, "%s", lua_tostring(L, -1));
                o->data_dirs[nd] = dirs[nd];
                nd++;
            }
            lua_pop(L, 1);
        }
    } else if (!lua_isnil(L, -1)) {
        luaL_error(L, "run: opts.cycles must be a directory or a list of them");
    }
    lua_pop(L, 1);
}

/* run(path [, opts]) -> summary, with the field names of `airhybrid run --json` */
static int h_run(lua_State *L)
{
    if (lua_type(L, 1) != LUA_TSTRING)
        return luaL_error(L, "run: give a scenario table or the path of a scenario file (got "
                             "%s)", luaL_typename(L, 1));
    const char *path = lua_tostring(L, 1);
    ah_script_opts o;
    char dirs[4][PATH_MAX];
    run_opts(L, 2, &o, dirs);
    char err[4096];
    ah_script *S;
    ah_status rc = ah_script_new(&S, &o, err, sizeof err);
    if (rc) return luaL_error(L, "%s", err);
    ah_scenario sc;
    ah_sim_summary sum;
    rc = ah_script_load_scenario(S, path, &sc, err, sizeof err);
    if (!rc) {
        rc = ah_script_simulate(S, &sc, NULL, NULL, &sum, err, sizeof err);
        ah_scenario_free(S, &sc);
    }
    ah_script_free(S);
    if (rc) return luaL_error(L, "%s", err);
    ah_lua_push_summary(L, &sum, sc.name);
    return 1;
}

/* In the scenario's state: (what, scenario, strategy name or nil, its parameters or nil,
 * options or nil) -> airhybrid[what](scenario, options) with scenario.strategy =
 * airhybrid.strategies[name](parameters), the shipped factory run in this state (sandboxed
 * unless trusted); what is "run" or "optimize". */
static int inner_run_table(lua_State *L)
{
    lua_settop(L, 5);
    lua_getglobal(L, "require");
    lua_pushliteral(L, "airhybrid");
    lua_call(L, 1, 1);                          /* what, scenario, name, params, options, M */
    if (lua_type(L, 3) == LUA_TSTRING) {
        lua_getfield(L, 6, "strategies");
        lua_getfield(L, -1, lua_tostring(L, 3));
        lua_pushvalue(L, 4);
        lua_call(L, 1, 1);                      /* ..., strategies, strategy */
        lua_setfield(L, 2, "strategy");
        lua_pop(L, 1);
    }
    /* the table has no file: its fields are named "scenario: ..." in messages, not located
     * in the library files loaded so far */
    ah_script_of(L)->nloaded = 0;
    lua_getfield(L, 6, lua_tostring(L, 1));
    lua_pushvalue(L, 2);
    lua_pushvalue(L, 5);
    lua_call(L, 2, 1);                          /* ..., result */
    return 1;
}

/* _run_table(what, scenario, strategy name or nil, its parameters or nil, options or nil
 * [, opts]) -> what airhybrid.run(scenario) (what = "run") or airhybrid.optimize(scenario,
 * options) ("optimize") returns in the program: the scenario's plain data (init.lua has checked
 * that it is plain and named the shipped strategy) copied into a fresh state of the program's,
 * with the CLI's options opts, and the result copied back. */
static int h_run_table(lua_State *L)
{
    static const char *const whats[] = {"run", "optimize", NULL};
    luaL_checkoption(L, 1, NULL, whats);
    luaL_checktype(L, 2, LUA_TTABLE);
    ah_script_opts o;
    char dirs[4][PATH_MAX];
    run_opts(L, 6, &o, dirs);
    lua_settop(L, 5);
    char err[4096];
    ah_script *S;
    if (ah_script_new(&S, &o, err, sizeof err)) return luaL_error(L, "%s", err);
    lua_State *I = S->L;
    lua_settop(I, 0);
    lua_pushcfunction(I, inner_run_table);
    /* an error in the inner state comes back as a host error; S must be freed first */
    lua_pushcfunction(I, ah_lua_msgh);
    lua_insert(I, 1);                           /* I: msgh, inner_run_table */
    copy_in_args a = {L, 1, 5, NULL};
    lua_pushcfunction(I, copy_in_protected);
    lua_pushlightuserdata(I, &a);
    int rc = ah_lua_pcall(I, 1, 5, 0);
    if (rc == LUA_OK && !a.bad) rc = ah_lua_pcall(I, 5, 1, 1);
    if (rc != LUA_OK || a.bad) {
        snprintf(err, sizeof err, "%s%s", a.bad ? "run: the scenario cannot be passed: " : "",
                 a.bad ? a.bad : lua_tostring(I, -1) ? lua_tostring(I, -1) : "error");
        ah_script_free(S);
        lua_pushstring(L, err); /* no position: the caller's would be init.lua's */
        return lua_error(L);
    }
    const char *bad = copy_value(I, -1, L, 0);
    ah_script_free(S);
    if (bad) return luaL_error(L, "run: the result cannot be returned: %s", bad);
    return 1;
}

/* ---- files read with the host's rights --------------------------------------------------- */

/* Pushes the text of the file `name` (relative to the calling script) and sets path to the
 * name as opened; raises on failure. */
static const char *host_read(lua_State *L, const char *name, char *path, size_t n, size_t *len)
{
    ah_lua_script_relative(L, name, path, n);
    FILE *f = fopen(path, "rb");
    if (!f) luaL_error(L, "cannot open '%s': %s", path, strerror(errno));
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    char chunk[8192];
    size_t k;
    while ((k = fread(chunk, 1, sizeof chunk, f)) > 0)
        luaL_addlstring(&b, chunk, k);
    int bad = ferror(f);
    fclose(f);
    if (bad) luaL_error(L, "cannot read '%s'", path);
    luaL_pushresult(&b);
    return lua_tolstring(L, -1, len);
}

/* cycle_csv(path) -> cycle table; a relative path is relative to the calling script */
static int h_cycle_csv(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    char path[2 * PATH_MAX];
    size_t len;
    const char *text = host_read(L, name, path, sizeof path, &len);
    ah_trace tr;
    char err[1024];
    if (ah_trace_parse(text, len, name, &tr, NULL, err, sizeof err))
        return luaL_error(L, "%s", err);
    lua_createtable(L, 0, 4);
    const char *base = strrchr(name, '/');
    lua_pushstring(L, base ? base + 1 : name);
    lua_setfield(L, -2, "name");
    const double *cols[3] = {tr.t, tr.v, tr.grade};
    const char *keys[3] = {"time", "speed", "grade"};
    for (int c = 0; c < 3 && cols[c]; c++) {
        lua_createtable(L, (int)tr.n, 0);
        for (size_t i = 0; i < tr.n; i++) {
            lua_pushnumber(L, cols[c][i]);
            lua_rawseti(L, -2, (lua_Integer)i + 1);
        }
        lua_setfield(L, -2, keys[c]);
    }
    ah_trace_free(&tr);
    return 1;
}

/* schedule_csv(path) -> {time_s = {...}, mode = {...}, gear = {...}} as the program's reader
 * gives it (`airhybrid optimize --schedule`'s file), read with the host's rights; a relative
 * path is relative to the calling script */
static int h_schedule_csv(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    char path[2 * PATH_MAX], err[1024];
    size_t len;
    const char *text = host_read(L, name, path, sizeof path, &len);
    ah_schedule s;
    if (ah_schedule_parse_csv(text, len, name, &s, err, sizeof err))
        return luaL_error(L, "%s", err);
    ah_lua_push_schedule(L, &s);
    ah_schedule_free(&s);
    return 1;
}

/* find_data(name) -> nil: a host has no data directories (give cycle paths instead) */
static int h_find_data(lua_State *L)
{
    luaL_checkstring(L, 1);
    return 0;
}

/* ---- the module -------------------------------------------------------------------------- */

/* Where the Lua half of the module is: the directory of the airhybrid/init.lua that the
 * host's package.path finds (the inner states load the same files). */
static void set_library_dir(lua_State *L)
{
    lua_getglobal(L, "package");
    if (!lua_istable(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    lua_getfield(L, -1, "searchpath");
    lua_pushliteral(L, "airhybrid");
    lua_getfield(L, -3, "path");
    if (lua_isfunction(L, -3) && lua_isstring(L, -1) && ah_lua_pcall(L, 2, 1, 0) == LUA_OK &&
        lua_isstring(L, -1)) {
        char dir[PATH_MAX];
        snprintf(dir, sizeof dir, "%s", lua_tostring(L, -1)); /* DIR/airhybrid/init.lua */
        for (int k = 0; k < 2; k++) {
            char *sl = strrchr(dir, '/');
            if (sl) *sl = '\0';
        }
        ah_script_set_lua_dir(dir);
    }
    lua_settop(L, 0);
}

int luaopen_airhybrid_core(lua_State *L);

int luaopen_airhybrid_core(lua_State *L)
{
    set_library_dir(L);
    host_ud *h = lua_newuserdatauv(L, sizeof *h, 0);
    h->inner = NULL;
    if (luaL_newmetatable(L, HOST_KEY)) {
        lua_pushcfunction(L, host_gc);
        lua_setfield(L, -2, "__gc");
    }
    lua_setmetatable(L, -2);                    /* host */
    if (luaL_newmetatable(L, MODEL_KEY)) {
        static const char *const methods[] = {"envelope", "solve",    "apply",
                                              "cycle",    "friction", "max_tank_pressure"};
        lua_createtable(L, 0, 6);
        for (size_t i = 0; i < sizeof methods / sizeof methods[0]; i++) {
            lua_pushstring(L, methods[i]);
            lua_pushcclosure(L, model_method, 1);
            lua_setfield(L, -2, methods[i]);
        }
        lua_setfield(L, -2, "__index");
        lua_pushcfunction(L, model_gc);
        lua_setfield(L, -2, "__gc");
        lua_pushliteral(L, "airhybrid.engine");
        lua_setfield(L, -2, "__name");
    }
    lua_pop(L, 1);
    static const luaL_Reg funcs[] = {
        {"engine_model", h_engine_model}, {"run", h_run},
        {"_run_table", h_run_table},      {"cycle_csv", h_cycle_csv},
        {"schedule_csv", h_schedule_csv}, {"find_data", h_find_data},
        {"edit_distance", ah_lua_edit_distance},
        {"shipped_strategies", ah_lua_shipped_strategies},
        {NULL, NULL},
    };
    luaL_newlibtable(L, funcs);
    lua_pushvalue(L, -2);
    luaL_setfuncs(L, funcs, 1);                 /* each function has the host as upvalue 1 */
    lua_pushstring(L, AH_VERSION);
    lua_setfield(L, -2, "version");
    lua_pushboolean(L, 1);
    lua_setfield(L, -2, "host");                /* the module runs in a host's own Lua */
    return 1;
}
