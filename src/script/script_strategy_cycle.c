/* script_strategy_cycle.c — the look-ahead a strategy gets (issue 13 item 2): the run's
 * resolved driving cycle as a read-only view over the C arrays (`s.cycle`, and the third
 * argument of `init`), whatever the scenario wrote (a shipped name, a CSV path, a table, an
 * `fn` cycle), and `s:preview(horizon_s [, step_s])`, the trace ahead of the current step.
 *
 * Nothing here runs in a step that does not ask: the view is built once per run, and the
 * preview reads the step in progress through the strategy's context, which the step call sets
 * anyway.  The views hold the trace's box (the userdata that owns the arrays) as a user value,
 * so a view kept by a script past its run still reads valid memory; the preview's context is a
 * userdata too, cut from the strategy when the run ends, so a preview called after its run
 * raises instead of reading a dead C frame. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "script_internal.h"

#define CYCLE_MT "airhybrid.cycle"
#define ARRAY_MT "airhybrid.cycle_array"

/* The most points one preview returns (a horizon of 10^4 s at dt = 0.1 s). */
#define PREVIEW_MAX_POINTS 100000

typedef enum { ARR_TIME, ARR_SPEED, ARR_GRADE } array_kind;

/* One array of the cycle: the box's trace (user value 1 keeps it alive) and which array. */
typedef struct {
    const ah_trace *tr;
    array_kind kind;
} cycle_array;

static double array_at(const cycle_array *a, size_t i)
{
    switch (a->kind) {
    case ARR_TIME: return a->tr->t[i];
    case ARR_SPEED: return a->tr->v[i];
    case ARR_GRADE: return a->tr->grade ? a->tr->grade[i] : 0.0;
    }
    return 0.0;
}

static const char *const array_name[] = {"time", "speed", "grade"};

static int array_index(lua_State *L)
{
    const cycle_array *a = luaL_checkudata(L, 1, ARRAY_MT);
    int isnum = 0;
    lua_Integer i = lua_tointegerx(L, 2, &isnum);
    if (!isnum) {
        char d[80];
        return luaL_error(L, "cycle.%s[%s]: the index must be a whole number from 1 to %d",
                          array_name[a->kind], ah_lua_describe(L, 2, d, sizeof d),
                          (int)a->tr->n);
    }
    if (i < 1 || (size_t)i > a->tr->n) { /* as a table would: nil past the end (ipairs stops) */
        lua_pushnil(L);
        return 1;
    }
    lua_pushnumber(L, array_at(a, (size_t)i - 1));
    return 1;
}

static int array_len(lua_State *L)
{
    const cycle_array *a = luaL_checkudata(L, 1, ARRAY_MT);
    lua_pushinteger(L, (lua_Integer)a->tr->n);
    return 1;
}

static int readonly_newindex(lua_State *L)
{
    char k[64];
    ah_lua_describe(L, 2, k, sizeof k);
    return luaL_error(L, "the cycle is read-only: the strategy assigned to [%s] (copy what you "
                         "need into your own tables)",
                      k);
}

/* Pushes the view of one array; the box is at box_idx. */
static void push_array(lua_State *L, const ah_trace *tr, array_kind kind, int box_idx)
{
    cycle_array *a = lua_newuserdatauv(L, sizeof *a, 1);
    a->tr = tr;
    a->kind = kind;
    if (luaL_newmetatable(L, ARRAY_MT)) {
        lua_pushcfunction(L, array_index);
        lua_setfield(L, -2, "__index");
        lua_pushcfunction(L, array_len);
        lua_setfield(L, -2, "__len");
        lua_pushcfunction(L, readonly_newindex);
        lua_setfield(L, -2, "__newindex");
        lua_pushliteral(L, "airhybrid.cycle_array (read-only)");
        lua_setfield(L, -2, "__metatable");
    }
    lua_setmetatable(L, -2);
    lua_pushvalue(L, box_idx);
    lua_setiuservalue(L, -2, 1);
}

/* cycle:speed_at(t), cycle:grade_at(t): linear between samples, held at the ends — the values
 * the simulation itself reads (ah_trace_speed, ah_trace_grade). */
static const ah_trace *cycle_check(lua_State *L)
{
    const ah_trace *const *p = luaL_checkudata(L, 1, CYCLE_MT);
    return *p;
}

static double check_time(lua_State *L, int idx, const char *fn)
{
    if (lua_type(L, idx) != LUA_TNUMBER || !isfinite(lua_tonumber(L, idx))) {
        char d[80];
        return luaL_error(L, "cycle:%s(t): t = %s is not allowed: a finite time in s is", fn,
                          ah_lua_describe(L, idx, d, sizeof d));
    }
    return lua_tonumber(L, idx);
}

static int cycle_speed_at(lua_State *L)
{
    const ah_trace *tr = cycle_check(L);
    lua_pushnumber(L, ah_trace_speed(tr, check_time(L, 2, "speed_at"), NULL));
    return 1;
}

static int cycle_grade_at(lua_State *L)
{
    const ah_trace *tr = cycle_check(L);
    double t = check_time(L, 2, "grade_at");
    lua_pushnumber(L, tr->grade ? ah_trace_grade(tr, t, NULL) : 0.0);
    return 1;
}

/* The fields of the cycle view: arrays, counts and methods (in the user value 1). */
static int cycle_index(lua_State *L)
{
    cycle_check(L);
    lua_getiuservalue(L, 1, 1); /* the fields */
    lua_pushvalue(L, 2);
    if (lua_rawget(L, -2) != LUA_TNIL) return 1;
    char k[64];
    ah_lua_describe(L, 2, k, sizeof k);
    return luaL_error(L, "the cycle has no field %s; its fields are: time, speed, grade (arrays), "
                         "n, duration, t_start, t_end, has_grade, speed_at(t), grade_at(t)",
                      k);
}

void ah_lua_push_cycle_view(lua_State *L, const ah_scenario *sc)
{
    AH_STACK_MARK(L);
    if (lua_rawgeti(L, LUA_REGISTRYINDEX, sc->trace_ref) != LUA_TUSERDATA)
        luaL_error(L, "the scenario's cycle is not loaded (no trace)");
    int box = lua_gettop(L);
    const ah_trace *tr = lua_touserdata(L, box); /* the box is an ah_trace */
    const ah_trace **p = lua_newuserdatauv(L, sizeof *p, 2);
    *p = tr;
    if (luaL_newmetatable(L, CYCLE_MT)) {
        lua_pushcfunction(L, cycle_index);
        lua_setfield(L, -2, "__index");
        lua_pushcfunction(L, readonly_newindex);
        lua_setfield(L, -2, "__newindex");
        lua_pushliteral(L, "airhybrid.cycle (read-only)");
        lua_setfield(L, -2, "__metatable");
    }
    lua_setmetatable(L, -2);
    lua_createtable(L, 0, 10); /* the fields, hidden in the user value */
    push_array(L, tr, ARR_TIME, box);
    lua_setfield(L, -2, "time");
    push_array(L, tr, ARR_SPEED, box);
    lua_setfield(L, -2, "speed");
    push_array(L, tr, ARR_GRADE, box);
    lua_setfield(L, -2, "grade");
    lua_pushinteger(L, (lua_Integer)tr->n);
    lua_setfield(L, -2, "n");
    lua_pushnumber(L, tr->t[0]);
    lua_setfield(L, -2, "t_start");
    lua_pushnumber(L, tr->t[tr->n - 1]);
    lua_setfield(L, -2, "t_end");
    lua_pushnumber(L, tr->t[tr->n - 1] - tr->t[0]);
    lua_setfield(L, -2, "duration");
    lua_pushboolean(L, tr->grade != NULL);
    lua_setfield(L, -2, "has_grade");
    lua_pushcfunction(L, cycle_speed_at);
    lua_setfield(L, -2, "speed_at");
    lua_pushcfunction(L, cycle_grade_at);
    lua_setfield(L, -2, "grade_at");
    lua_setiuservalue(L, -2, 1);
    lua_pushvalue(L, box); /* the arrays' owner, for the view itself too */
    lua_setiuservalue(L, -2, 2);
    lua_remove(L, box);
    AH_STACK_CHECK(L, 1);
}

/* ---- s:preview(horizon_s [, step_s]) ----------------------------------------------------- */

/* The preview's context (ah_lua_preview_ctx): the run's time grid.  User value 1 keeps the
 * trace's box alive. */
struct ah_lua_preview_ctx {
    const ah_sim_input *in; /* the step in progress; NULL between calls (ah_lua_strategy_step) */
    const ah_trace *tr;
    double t0, t_end, dt;
    long nsteps;
};
typedef struct ah_lua_preview_ctx preview_ctx;

/* The end of step k, computed as the simulation computes it (sim.c: t = t0 + k dt, the last
 * step ending at the cycle's end), so preview times equal the rows' time_s bit for bit. */
static double step_end(const preview_ctx *c, long k)
{
    if (k >= c->nsteps - 1) return c->t_end;
    return (c->t0 + (double)k * c->dt) + c->dt;
}

static void push_point(lua_State *L, const preview_ctx *c, double t, lua_Integer i)
{
    lua_pushnumber(L, t);
    lua_rawseti(L, 4, i);
    lua_pushnumber(L, ah_trace_speed(c->tr, t, NULL));
    lua_rawseti(L, 5, i);
    lua_pushnumber(L, c->tr->grade ? ah_trace_grade(c->tr, t, NULL) : 0.0);
    lua_rawseti(L, 6, i);
}

static int l_preview(lua_State *L)
{
    preview_ctx *c = lua_touserdata(L, lua_upvalueindex(1));
    const ah_sim_input *in = c->in;
    if (!in)
        return luaL_error(L, "s:preview is available only inside a strategy call of its own run");
    char d[80];
    if (lua_type(L, 1) != LUA_TUSERDATA)
        return luaL_error(L, "s:preview is a method: call it with a colon, s:preview(horizon_s), "
                             "not s.preview(...)");
    if (lua_type(L, 2) != LUA_TNUMBER || !isfinite(lua_tonumber(L, 2)) || lua_tonumber(L, 2) < 0)
        return luaL_error(L, "s:preview(horizon_s): horizon_s = %s is not allowed: a finite "
                             "number of seconds >= 0 is",
                          ah_lua_describe(L, 2, d, sizeof d));
    double h = lua_tonumber(L, 2);
    double step = 0.0; /* 0: the simulation's own steps */
    if (!lua_isnoneornil(L, 3)) {
        if (lua_type(L, 3) != LUA_TNUMBER || !isfinite(lua_tonumber(L, 3)) ||
            !(lua_tonumber(L, 3) > 0))
            return luaL_error(L, "s:preview(horizon_s, step_s): step_s = %s is not allowed: a "
                                 "finite number of seconds > 0 is (or nil: the run's dt)",
                              ah_lua_describe(L, 3, d, sizeof d));
        step = lua_tonumber(L, 3);
    }
    double te = step_end(c, in->step);
    double last = fmin(te + h, c->t_end);
    double npts = 1.0 + floor((last - te) / (step > 0 ? step : c->dt) * (1.0 + 1e-12) + 1e-9);
    if (npts > PREVIEW_MAX_POINTS) {
        char m[256]; /* luaL_error knows no %g */
        snprintf(m, sizeof m, "s:preview(%g, %g): %.0f points are more than the %d one preview "
                              "may return: give a shorter horizon or a longer step_s",
                 h, step > 0 ? step : c->dt, npts, PREVIEW_MAX_POINTS);
        return luaL_error(L, "%s", m);
    }
    lua_settop(L, 3);
    lua_createtable(L, (int)npts + 1, 0); /* 4: times */
    lua_createtable(L, (int)npts + 1, 0); /* 5: speeds */
    lua_createtable(L, (int)npts + 1, 0); /* 6: grades */
    lua_Integer i = 0;
    if (step == 0.0) {
        /* the ends of this step and the next ones: what s.target_speed will be in each */
        for (long k = in->step; k < c->nsteps; k++) {
            double t = step_end(c, k);
            if (t > te + h * (1.0 + 1e-12) + 1e-9) break;
            push_point(L, c, t, ++i);
        }
    } else {
        for (lua_Integer j = 0;; j++) {
            double t = te + (double)j * step;
            if (t > last * (1.0 + 1e-15) + 1e-12) break;
            push_point(L, c, fmin(t, c->t_end), ++i);
        }
        lua_rawgeti(L, 4, i);
        double tl = lua_tonumber(L, -1);
        lua_pop(L, 1);
        if (tl < last) push_point(L, c, last, ++i); /* the horizon's end (or the cycle's) */
    }
    return 3;
}

void ah_lua_push_preview(lua_State *L, const ah_scenario *sc, ah_lua_strategy *st)
{
    AH_STACK_MARK(L);
    preview_ctx *c = lua_newuserdatauv(L, sizeof *c, 1);
    memset(c, 0, sizeof *c);
    c->tr = &sc->trace;
    if (lua_rawgeti(L, LUA_REGISTRYINDEX, sc->trace_ref) == LUA_TUSERDATA)
        c->tr = lua_touserdata(L, -1); /* the box's trace: alive as long as the context */
    lua_setiuservalue(L, -2, 1);
    const ah_sim_config *cfg = &sc->config;
    c->t0 = c->tr->t[0];
    c->t_end = c->tr->t[c->tr->n - 1];
    c->dt = cfg->dt;
    /* the step count of sim.c's run_setup */
    c->nsteps = (long)ceil((c->t_end - c->t0) / cfg->dt - 1e-9);
    if (c->nsteps < 1) c->nsteps = 1;
    st->preview_ctx = c;
    lua_pushcclosure(L, l_preview, 1);
    AH_STACK_CHECK(L, 1);
}


void ah_lua_preview_set(struct ah_lua_preview_ctx *c, const ah_sim_input *in)
{
    c->in = in;
}
