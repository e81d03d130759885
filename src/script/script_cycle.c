/* script_cycle.c — a driving cycle by itself, for `airhybrid cycle-info` (script_test.h): a
 * shipped name, a NAME.csv in a data directory, or a Lua file returning a cycle table (or a
 * scenario, whose cycle is taken), evaluated in the sandboxed state and read by the scenario
 * loader's own cycle reader (ah_lua_trace), so a cycle is checked the same way everywhere. */
#define _XOPEN_SOURCE 700
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "text.h"
#include "script_internal.h"
#include "script_test.h"

typedef struct {
    const char *spec;
    ah_trace tr; /* arrays owned by the Lua state until it closes */
    char name[128];
} cycle_args;

static int cycle_protected(lua_State *L)
{
    cycle_args *a = lua_touserdata(L, 1);
    lua_settop(L, 1);
    if (ah_ends_with_nocase(a->spec, ".lua")) {
        if (ah_script_loadfile(ah_script_of(L), a->spec) != LUA_OK) return lua_error(L);
        lua_call(L, 0, 1); /* 2: what the file returned */
        if (!lua_istable(L, 2))
            return luaL_error(L, "%s: a cycle file must return a cycle table {time = {...}, "
                                 "speed = {...}} (or a scenario), not %s",
                              a->spec, luaL_typename(L, 2));
        lua_getfield(L, 2, "engine");
        int scenario = !lua_isnil(L, -1);
        lua_pop(L, 1);
        if (scenario) {
            lua_getfield(L, 2, "cycle"); /* a scenario: its cycle */
            lua_replace(L, 2);
        }
    } else {
        /* a name: shipped (nedc, ece15, eudc) or NAME.csv in a data directory */
        ah_lua_push_require(L); /* not the script's global */
        lua_pushstring(L, "airhybrid");
        lua_call(L, 1, 1);
        lua_getfield(L, -1, "cycles");
        lua_getfield(L, -1, "named");
        lua_pushstring(L, a->spec);
        lua_call(L, 1, 1);
        lua_replace(L, 2);
        lua_settop(L, 2);
    }
    const char *base = strrchr(a->spec, '/');
    snprintf(a->name, sizeof a->name, "%s", base ? base + 1 : a->spec);
    if (lua_istable(L, 2) && lua_getfield(L, 2, "name") == LUA_TSTRING)
        snprintf(a->name, sizeof a->name, "%s", lua_tostring(L, -1));
    lua_settop(L, 2);
    /* 0.1 s: the scenarios' default step, for cycles given as a function of time */
    ah_lua_trace(L, 2, "cycle", 0.1, &a->tr);
    return 0;
}

ah_status ah_script_load_cycle(ah_script *S, const char *spec, ah_trace *out, char *name,
                               size_t namesz, char *err, size_t errsz)
{
    lua_State *L = S->L;
    memset(out, 0, sizeof *out);
    if (ah_ends_with_nocase(spec, ".lua")) {
        char dir[PATH_MAX];
        snprintf(dir, sizeof dir, "%s", spec);
        char *slash = strrchr(dir, '/');
        if (slash) *slash = '\0';
        else snprintf(dir, sizeof dir, ".");
        ah_script_add_root(S, dir);
    }
    cycle_args a;
    memset(&a, 0, sizeof a);
    a.spec = spec;
    lua_pushcfunction(L, cycle_protected);
    lua_pushlightuserdata(L, &a);
    ah_status st = ah_script_pcall(S, 1, 0, AH_ENTRY_LOAD, err, errsz);
    if (st) return st;
    st = ah_trace_alloc(out, a.tr.n, a.tr.grade != NULL, err, errsz);
    if (st) return st;
    memcpy(out->t, a.tr.t, a.tr.n * sizeof *out->t);
    memcpy(out->v, a.tr.v, a.tr.n * sizeof *out->v);
    if (a.tr.grade) memcpy(out->grade, a.tr.grade, a.tr.n * sizeof *out->grade);
    if (name && namesz) snprintf(name, namesz, "%s", a.name);
    return AH_OK;
}
