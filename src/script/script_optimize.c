/* script_optimize.c — the optimiser from Lua: airhybrid.optimize(scenario, options) runs the
 * dynamic programme of optimize/dp.h on a scenario table and replays its schedule; and
 * core.schedule_csv(path), the reader behind airhybrid.strategies.replay. */
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dp.h"
#include "script_internal.h"

/* A field of the options table: a whole number in [lo, hi], or the default.  who names the
 * table in messages ("airhybrid.optimize: options", or a study file's "optimum"). */
static int opt_int(lua_State *L, int idx, const char *who, const char *key, int dflt, int lo,
                   int hi)
{
    lua_getfield(L, idx, key);
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return dflt;
    }
    int isnum;
    lua_Integer v = lua_tointegerx(L, -1, &isnum);
    if (!isnum || v < lo || v > hi)
        luaL_error(L, "%s.%s = %s is not allowed: a whole number from %d to %d", who, key,
                   luaL_tolstring(L, -1, NULL), lo, hi);
    lua_pop(L, 1);
    return (int)v;
}

void ah_lua_dp_options(lua_State *L, int idx, ah_dp_options *o, const char *who)
{
    ah_dp_options_defaults(o);
    if (lua_isnoneornil(L, idx)) return;
    idx = lua_absindex(L, idx);
    luaL_checktype(L, idx, LUA_TTABLE);
    static const char *const known[] = {"grid", "temperature_grid", "stage", "end", "modes",
                                        "state", "threads", NULL};
    lua_pushnil(L);
    while (lua_next(L, idx)) { /* stack: ..., key, value */
        int ok = 0;
        if (lua_type(L, -2) == LUA_TSTRING)
            for (int i = 0; known[i]; i++) ok |= strcmp(lua_tostring(L, -2), known[i]) == 0;
        if (!ok)
            luaL_error(L, "%s.%s is not an option (grid, temperature_grid, stage, end, modes, "
                          "state, threads)",
                       who, luaL_tolstring(L, -2, NULL));
        lua_pop(L, 1);
    }
    o->levels = opt_int(L, idx, who, "grid", o->levels, 2, AH_DP_LEVELS_MAX);
    o->temperature_levels =
        opt_int(L, idx, who, "temperature_grid", o->temperature_levels, 2, AH_DP_TLEVELS_MAX);
    o->threads = opt_int(L, idx, who, "threads", 1, 1, AH_DP_THREADS_MAX);
    lua_getfield(L, idx, "stage");
    if (!lua_isnil(L, -1)) {
        if (!lua_isnumber(L, -1) || !(lua_tonumber(L, -1) > 0))
            luaL_error(L, "%s.stage must be a positive number of seconds (a multiple of dt "
                          "dividing the cycle)",
                       who);
        o->stage = lua_tonumber(L, -1);
    }
    lua_pop(L, 1);
    lua_getfield(L, idx, "end");
    if (!lua_isnil(L, -1)) {
        const char *e = lua_tostring(L, -1);
        if (!e || ah_dp_end_parse(e, &o->end))
            luaL_error(L, "%s[\"end\"] = %s is not allowed: \"charge-sustaining\", \"free\" or "
                          "\"fixed\"",
                       who, luaL_tolstring(L, -1, NULL));
    }
    lua_pop(L, 1);
    lua_getfield(L, idx, "state");
    if (!lua_isnil(L, -1)) {
        const char *e = lua_tostring(L, -1);
        if (e && strcmp(e, "auto") == 0) o->state = AH_DP_STATE_AUTO;
        else if (e && strcmp(e, "pressure") == 0) o->state = AH_DP_STATE_PRESSURE;
        else if (e && strcmp(e, "full") == 0) o->state = AH_DP_STATE_FULL;
        else
            luaL_error(L, "%s.state = %s is not allowed: \"auto\", \"pressure\" or \"full\"", who,
                       luaL_tolstring(L, -1, NULL));
    }
    lua_pop(L, 1);
    lua_getfield(L, idx, "modes");
    if (!lua_isnil(L, -1)) {
        luaL_checktype(L, -1, LUA_TTABLE);
        lua_Integer n = luaL_len(L, -1);
        for (lua_Integer i = 1; i <= n; i++) {
            lua_rawgeti(L, -1, i);
            ah_mode m = AH_MODE_OFF; /* luaL_error below does not return */
            const char *name = lua_tostring(L, -1);
            if (!name || ah_mode_parse(name, &m))
                luaL_error(L, "%s.modes[%d] = %s is not a mode", who, (int)i,
                           luaL_tolstring(L, -1, NULL));
            o->modes |= 1u << m;
            lua_pop(L, 1);
        }
        if (!o->modes) luaL_error(L, "%s.modes is empty", who);
    }
    lua_pop(L, 1);
}

static void set_num(lua_State *L, const char *k, double v)
{
    if (isnan(v)) lua_pushnil(L);
    else lua_pushnumber(L, v);
    lua_setfield(L, -2, k);
}

/* The result as a table; stack: ..., result table. */
static void push_result(lua_State *L, const ah_dp_result *r, const ah_sim_summary *rep,
                        const char *name)
{
    lua_createtable(L, 0, 12);
    set_num(L, "predicted_fuel_energy_J", r->predicted_fuel_energy);
    set_num(L, "path_fuel_energy_J", r->path_fuel_energy);
    lua_pushstring(L, ah_dp_state_name(r->state));
    lua_setfield(L, -2, "state");
    lua_pushstring(L, ah_dp_end_name(r->end));
    lua_setfield(L, -2, "end");
    lua_pushinteger(L, r->levels);
    lua_setfield(L, -2, "grid");
    lua_pushinteger(L, r->temperature_levels);
    lua_setfield(L, -2, "temperature_grid");
    lua_pushinteger(L, r->n_stages);
    lua_setfield(L, -2, "stages");
    set_num(L, "stage_s", r->stage);
    set_num(L, "final_tank_pressure_Pa", r->final_tank_pressure);
    /* the schedule, column by column */
    lua_createtable(L, 0, 6); /* stack: ..., result, schedule */
    static const char *const cols[] = {"time_s", "mode", "gear", "fuel_energy_J",
                                       "tank_pressure_Pa", "equivalence_factor"};
    for (int c = 0; c < 6; c++) {
        lua_createtable(L, r->n_stages, 0); /* stack: ..., schedule, column */
        for (int k = 0; k < r->n_stages; k++) {
            const ah_dp_stage *s = &r->stages[k];
            switch (c) {
            case 0: lua_pushnumber(L, s->t); break;
            case 1: lua_pushstring(L, ah_mode_name(s->mode)); break;
            case 2: lua_pushinteger(L, s->gear); break;
            case 3: lua_pushnumber(L, s->fuel_energy); break;
            case 4: lua_pushnumber(L, s->tank_pressure); break;
            default: lua_pushnumber(L, s->equivalence_factor); break;
            }
            lua_rawseti(L, -2, k + 1);
        }
        lua_setfield(L, -2, cols[c]);
    }
    lua_setfield(L, -2, "schedule");
    ah_lua_push_summary(L, rep, name);
    lua_setfield(L, -2, "replay");
}

ah_status ah_script_dp_allowed(const ah_script *S, const ah_sim_config *cfg,
                               const ah_dp_options *o, char *err, size_t errsz)
{
    /* The programme is C, out of reach of the script budgets' hook: an untrusted script may
     * not ask for more than about a minute of it (stages x nodes x controls). */
    if (S->opts.trusted) return AH_OK;
    double dur = cfg->trace->t[cfg->trace->n - 1] - cfg->trace->t[0];
    double stages = dur / (o->stage > 0 ? o->stage : cfg->dt);
    double nodes = (double)o->levels * (o->state == AH_DP_STATE_FULL ? o->temperature_levels : 1);
    if (stages * nodes * (2 + 6 * cfg->vehicle.n_gears) > 2e8)
        return ah_errf(AH_ERR_BUDGET, err, errsz,
                       "%.0f stages x %.0f grid nodes is more work than an untrusted script may "
                       "ask for (2e8 stage evaluations; a coarser grid or longer stages, or "
                       "--trust)",
                       stages, nodes);
    return AH_OK;
}

ah_status ah_script_optimum(const ah_script *S, const ah_sim_config *cfg, const ah_dp_options *o,
                            ah_sim_summary *sum, ah_dp_outcome *out, char *err, size_t errsz)
{
    ah_status rc = ah_script_dp_allowed(S, cfg, o, err, errsz);
    if (rc) return rc;
    ah_dp_result r;
    rc = ah_dp_optimize(cfg, o, &r, err, errsz);
    if (rc) return rc;
    ah_schedule sch;
    rc = ah_schedule_from_result(&r, &sch, err, errsz);
    if (!rc) {
        ah_schedule_player pl = {&sch, &cfg->tank, 0, 0};
        rc = ah_sim_run(cfg, ah_schedule_strategy, &pl, NULL, NULL, sum, err, errsz);
        ah_schedule_free(&sch);
        if (rc) {
            /* the message says it was the replay that failed, not the programme */
            char m[1024];
            snprintf(m, sizeof m, "%s", err);
            ah_errf(rc, err, errsz, "the replay of the optimum: %s", m);
        }
        if (out) {
            out->predicted_fuel_energy = r.predicted_fuel_energy;
            out->guarded_steps = pl.guarded;
            out->levels = r.levels;
            out->state = r.state;
        }
    }
    ah_dp_result_free(&r);
    return rc;
}

/* optimize(scenario_table[, options]) -> result table (see docs/scripting.md). */
int ah_lua_optimize(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    ah_dp_options o;
    ah_lua_dp_options(L, 2, &o, "airhybrid.optimize: options");
    ah_script *S = ah_script_of(L);
    ah_scenario *sc = lua_newuserdatauv(L, sizeof *sc, 0);
    memset(sc, 0, sizeof *sc);
    sc->table_ref = sc->strategy_ref = sc->strategy_obj = LUA_NOREF;
    snprintf(sc->name, sizeof sc->name, "scenario");
    ah_lua_scenario(L, 1, sc);
    ah_dp_result r;
    char err[2048];
    ah_status rc = ah_script_dp_allowed(S, &sc->config, &o, err, sizeof err);
    if (rc) {
        ah_scenario_free(S, sc);
        return luaL_error(L, "airhybrid.optimize: %s", err);
    }
    rc = ah_dp_optimize(&sc->config, &o, &r, err, sizeof err);
    if (rc) {
        ah_scenario_free(S, sc);
        return luaL_error(L, "airhybrid.optimize: %s", err);
    }
    ah_schedule sch;
    ah_sim_summary rep;
    if (!(rc = ah_schedule_from_result(&r, &sch, err, sizeof err))) {
        ah_schedule_player pl = {&sch, &sc->config.tank, 0, 0};
        rc = ah_sim_run(&sc->config, ah_schedule_strategy, &pl, NULL, NULL, &rep, err,
                        sizeof err);
        ah_schedule_free(&sch);
    }
    if (rc) {
        ah_dp_result_free(&r);
        ah_scenario_free(S, sc);
        return luaL_error(L, "airhybrid.optimize: the replay: %s", err);
    }
    push_result(L, &r, &rep, sc->name);
    ah_dp_result_free(&r);
    ah_scenario_free(S, sc);
    return 1;
}

/* Pushes {time_s = {...}, mode = {...}, gear = {...}}: the schedule's columns (mode names as
 * strategies return them). */
void ah_lua_push_schedule(lua_State *L, const ah_schedule *s)
{
    lua_createtable(L, 0, 3);
    lua_createtable(L, (int)s->n, 0);
    lua_createtable(L, (int)s->n, 0);
    lua_createtable(L, (int)s->n, 0); /* stack: result, time, mode, gear */
    for (size_t i = 0; i < s->n; i++) {
        lua_pushnumber(L, s->t[i]);
        lua_rawseti(L, -4, (lua_Integer)i + 1);
        lua_pushstring(L, ah_mode_name(s->mode[i]));
        lua_rawseti(L, -3, (lua_Integer)i + 1);
        lua_pushinteger(L, s->gear[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    lua_setfield(L, -4, "gear");
    lua_setfield(L, -3, "mode");
    lua_setfield(L, -2, "time_s");
}

/* schedule_csv(path) -> {time_s = {...}, mode = {...}, gear = {...}}, read through the
 * sandbox's path rules, relative to the calling script. */
int ah_lua_schedule_csv(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    ah_script *S = ah_script_of(L);
    char path[2 * PATH_MAX], resolved[PATH_MAX], err[PATH_MAX + 512];
    ah_lua_script_relative(L, name, path, sizeof path);
    char *buf;
    size_t len;
    if (ah_script_read(S, path, &buf, &len, resolved, err, sizeof err))
        return luaL_error(L, "%s", err);
    ah_schedule s;
    ah_status rc = ah_schedule_parse_csv(buf, len, name, &s, err, sizeof err);
    free(buf);
    if (rc) return luaL_error(L, "%s", err);
    ah_lua_push_schedule(L, &s);
    ah_schedule_free(&s);
    return 1;
}
