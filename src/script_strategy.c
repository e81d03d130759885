/* script_strategy.c — the strategy called every step: the state is written into one reused
 * table, the step function is called from fixed stack slots under lua_pcall, and the
 * decision is checked field by field (mode, gear, fallback, valve events). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "script_internal.h"

void ah_lua_strategy_begin(lua_State *L, ah_scenario *sc, ah_lua_strategy *st)
{
    st->S = ah_script_of(L);
    st->L = L;
    st->vehicle = &sc->config.vehicle;
    lua_pushcfunction(L, ah_lua_msgh);
    st->msgh_idx = lua_gettop(L);
    lua_rawgeti(L, LUA_REGISTRYINDEX, sc->strategy_ref);
    st->fn_idx = lua_gettop(L);
    lua_Debug ar;
    lua_pushvalue(L, st->fn_idx);
    lua_getinfo(L, ">S", &ar);
    snprintf(st->where, sizeof st->where, "%s:%d", ar.short_src, ar.linedefined);

    /* the state table: fields that never change are set once */
    const ah_sim_config *c = &sc->config;
    lua_createtable(L, 0, 40);
    st->state_idx = lua_gettop(L);
    lua_pushinteger(L, c->vehicle.n_gears);
    lua_setfield(L, -2, "n_gears");
    lua_createtable(L, c->vehicle.n_gears, 0);
    for (int i = 0; i < c->vehicle.n_gears; i++) {
        lua_pushnumber(L, c->vehicle.gear_ratios[i]);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, -2, "gear_ratios");
    lua_pushnumber(L, c->vehicle.wheel_radius);
    lua_setfield(L, -2, "wheel_radius");
    lua_pushnumber(L, c->vehicle.mass);
    lua_setfield(L, -2, "mass");
    lua_pushnumber(L, c->vehicle.driveline_efficiency);
    lua_setfield(L, -2, "driveline_efficiency");
    lua_pushnumber(L, c->engine.idle_speed);
    lua_setfield(L, -2, "idle_speed");
    lua_pushnumber(L, c->engine.max_speed);
    lua_setfield(L, -2, "max_speed");
    lua_pushnumber(L, c->driveline.clutch_slip_speed);
    lua_setfield(L, -2, "clutch_slip_speed");
    lua_pushnumber(L, c->tank.max_pressure);
    lua_setfield(L, -2, "tank_max_pressure");
    lua_pushnumber(L, c->tank.min_pressure);
    lua_setfield(L, -2, "tank_min_pressure");
    lua_pushboolean(L, c->charging_valve);
    lua_setfield(L, -2, "charging_valve");
    /* the engine model, for strategies that ask what a torque costs */
    lua_rawgeti(L, LUA_REGISTRYINDEX, sc->table_ref);
    lua_getfield(L, -1, "engine");
    lua_getglobal(L, "require");
    lua_pushstring(L, "airhybrid.core");
    lua_call(L, 1, 1);
    lua_getfield(L, -1, "engine_model");
    lua_pushvalue(L, -3);
    lua_call(L, 1, 1);
    lua_setfield(L, st->state_idx, "engine");
    lua_pop(L, 3);
}

static const char *const mode_list = "off, idle, cutoff, conventional, motor, pump, supercharge, "
                                     "undercharge";

static int parse_mode(lua_State *L, int idx, ah_mode *m)
{
    if (lua_type(L, idx) != LUA_TSTRING) return -1;
    return ah_mode_parse(lua_tostring(L, idx), m);
}

static int bad(ah_lua_strategy *st, char *err, size_t errsz, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    snprintf(err, errsz, "%s (strategy defined at %s)", msg, st->where);
    return 1;
}

static int read_controls(ah_lua_strategy *st, int idx, ah_decision *d, char *err, size_t errsz)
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
        const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tostring(L, -2) : NULL;
        size_t i;
        for (i = 0; k && i < sizeof f / sizeof f[0]; i++)
            if (strcmp(k, f[i].name) == 0) break;
        if (!k || i == sizeof f / sizeof f[0]) {
            lua_pop(L, 2);
            return bad(st, err, errsz,
                       "the decision's controls has an unknown field %s; allowed: "
                       "charging_open, charging_close, charging_close_pressure, intake_close, "
                       "exhaust_open, exhaust_close, intake_pressure, fuel_mass (SI units)",
                       k ? k : "(not a name)");
        }
        if (lua_type(L, -1) != LUA_TNUMBER || !isfinite(lua_tonumber(L, -1))) {
            const char *v = luaL_tolstring(L, -1, NULL);
            int r = bad(st, err, errsz, "the decision's controls.%s = %s is not a finite number",
                        k, v);
            lua_pop(L, 3);
            return r;
        }
        *(double *)((char *)&d->controls + f[i].off) = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    return 0;
}

static int read_options(ah_lua_strategy *st, int idx, ah_decision *d, char *err, size_t errsz)
{
    lua_State *L = st->L;
    lua_pushnil(L);
    while (lua_next(L, idx)) {
        const char *k = lua_type(L, -2) == LUA_TSTRING ? lua_tostring(L, -2) : "";
        int vi = lua_gettop(L);
        if (strcmp(k, "mode") == 0) {
            if (parse_mode(L, vi, &d->mode)) {
                const char *v = luaL_tolstring(L, vi, NULL);
                int r = bad(st, err, errsz, "the strategy returned mode %s: allowed modes are %s",
                            v, mode_list);
                lua_pop(L, 3);
                return r;
            }
        } else if (strcmp(k, "gear") == 0) {
            if (!lua_isinteger(L, vi) &&
                !(lua_type(L, vi) == LUA_TNUMBER && lua_tonumber(L, vi) == floor(lua_tonumber(L, vi)))) {
                const char *v = luaL_tolstring(L, vi, NULL);
                int r = bad(st, err, errsz, "the strategy returned gear %s: a whole number from "
                                            "1 to %d is allowed",
                            v, st->vehicle->n_gears);
                lua_pop(L, 3);
                return r;
            }
            double g = lua_tonumber(L, vi);
            d->gear = fabs(g) < 1e6 ? (int)g : -1;
        } else if (strcmp(k, "fallback") == 0) {
            if (parse_mode(L, vi, &d->fallback)) {
                const char *v = luaL_tolstring(L, vi, NULL);
                int r = bad(st, err, errsz,
                            "the decision's fallback %s is not a mode: allowed modes are %s", v,
                            mode_list);
                lua_pop(L, 3);
                return r;
            }
            d->has_fallback = 1;
        } else if (strcmp(k, "strict") == 0) {
            d->strict = lua_toboolean(L, vi);
        } else if (strcmp(k, "controls") == 0) {
            if (!lua_istable(L, vi)) {
                lua_pop(L, 2);
                return bad(st, err, errsz, "the decision's controls must be a table");
            }
            if (read_controls(st, vi, d, err, errsz)) {
                lua_pop(L, 2);
                return 1;
            }
        } else {
            lua_pop(L, 2);
            return bad(st, err, errsz,
                       "the decision has an unknown field '%s'; allowed: mode, gear, fallback, "
                       "strict, controls",
                       k);
        }
        lua_pop(L, 1);
    }
    return 0;
}

int ah_lua_strategy_step(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                         size_t errsz)
{
    ah_lua_strategy *st = ud;
    lua_State *L = st->L;
    int s = st->state_idx;
#define SETN(k, v)                                                                          \
    lua_pushnumber(L, (v));                                                                \
    lua_setfield(L, s, k)
    SETN("t", in->t);
    SETN("dt", in->dt);
    SETN("speed", in->speed);
    SETN("target_speed", in->target_speed);
    SETN("target_accel", in->target_accel);
    SETN("grade", in->grade);
    SETN("force", in->force);
    SETN("power", in->power);
    SETN("engine_speed", in->engine_speed);
    SETN("tank_pressure", in->tank_pressure);
    SETN("tank_temperature", in->tank_temperature);
    SETN("tank_mass", in->tank_mass);
    SETN("soc", in->soc);
    SETN("soc_pressure", in->soc_pressure);
    SETN("soc_exergy", in->soc_exergy);
    SETN("distance", in->distance);
    SETN("fuel_mass", in->fuel_mass);
#undef SETN
    lua_pushinteger(L, in->step);
    lua_setfield(L, s, "step");
    lua_pushinteger(L, in->gear);
    lua_setfield(L, s, "gear");
    lua_pushstring(L, ah_mode_name(in->mode));
    lua_setfield(L, s, "mode");
    lua_pushstring(L, ah_clutch_name(in->clutch));
    lua_setfield(L, s, "clutch");

    int top = lua_gettop(L);
    lua_pushvalue(L, st->fn_idx);
    lua_pushvalue(L, s);
    if (lua_pcall(L, 1, 3, st->msgh_idx) != LUA_OK) {
        snprintf(err, errsz, "%s%s", lua_tostring(L, -1),
                 st->S->mem_exceeded ? " (memory ceiling reached)" : "");
        lua_settop(L, top);
        return 1;
    }
    int r = 0;
    if (lua_istable(L, top + 1)) {
        r = read_options(st, top + 1, d, err, errsz);
    } else {
        if (parse_mode(L, top + 1, &d->mode)) {
            const char *v = lua_isnil(L, top + 1) ? "nothing" : luaL_tolstring(L, top + 1, NULL);
            r = bad(st, err, errsz, "the strategy returned mode %s: allowed modes are %s", v,
                    mode_list);
        } else if (!lua_isnil(L, top + 2)) {
            if (lua_type(L, top + 2) != LUA_TNUMBER ||
                lua_tonumber(L, top + 2) != floor(lua_tonumber(L, top + 2)) ||
                fabs(lua_tonumber(L, top + 2)) > 1e6) {
                const char *v = luaL_tolstring(L, top + 2, NULL);
                r = bad(st, err, errsz,
                        "the strategy returned gear %s: a whole number from 1 to %d is allowed",
                        v, st->vehicle->n_gears);
            } else {
                d->gear = (int)lua_tonumber(L, top + 2);
            }
        }
        if (!r && lua_istable(L, top + 3)) r = read_options(st, top + 3, d, err, errsz);
        else if (!r && !lua_isnil(L, top + 3))
            r = bad(st, err, errsz, "the strategy's third result must be an options table");
    }
    lua_settop(L, top);
    return r;
}
