/* script_module.c — airhybrid.core: the engine model, cycle files and whole runs, callable
 * from Lua (strategies, users' studies, tests). */
#define _XOPEN_SOURCE 700
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "friction.h"
#include "text.h"
#include "report.h"
#include "script_internal.h"
#include "trace_formats.h"
#include "units.h"

typedef struct {
    ah_engine e;
    ah_load_model lm;
} engine_ud;

static engine_ud *check_engine(lua_State *L)
{
    return luaL_checkudata(L, 1, "airhybrid.engine");
}

static ah_mode check_mode(lua_State *L, int idx)
{
    const char *s = luaL_checkstring(L, idx);
    ah_mode m;
    if (ah_mode_parse(s, &m))
        luaL_error(L, "unknown mode '%s': allowed modes are off, idle, cutoff, conventional, "
                      "motor, pump, supercharge, undercharge",
                   s);
    return m;
}

static double check_finite(lua_State *L, int idx, const char *what)
{
    double v = luaL_checknumber(L, idx);
    if (!isfinite(v)) luaL_error(L, "%s must be finite (got %f)", what, v);
    return v;
}

/* An engine speed within the engine's range, 0 to max_speed (rad/s): 0 writes the result
 * into *w and returns 1; otherwise pushes fail and the message (the model's convention for a
 * state it cannot run at) and returns 0.  A non-number raises, as a wrong type always does. */
static int engine_speed_arg(lua_State *L, const engine_ud *u, int idx, double *w)
{
    double x = luaL_checknumber(L, idx);
    if (x >= 0.0 && x <= u->e.max_speed) {
        *w = x;
        return 1;
    }
    luaL_pushfail(L);
    lua_pushfstring(L, "engine speed %f rad/s is outside the engine's range: 0 to %f rad/s "
                       "(engine.max_speed; rad/s, not rpm)",
                    x, u->e.max_speed);
    return 0;
}

static int l_engine_model(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    engine_ud *u = lua_newuserdatauv(L, sizeof *u, 0);
    ah_lua_engine(L, 1, "engine", &u->e, NULL);
    ah_load_model_init(&u->lm, &u->e);
    luaL_setmetatable(L, "airhybrid.engine");
    return 1;
}

static int l_envelope(lua_State *L)
{
    engine_ud *u = check_engine(L);
    ah_mode m = check_mode(L, 2);
    double w;
    if (!engine_speed_arg(L, u, 3, &w)) return 2;
    ah_reservoir tk = {luaL_optnumber(L, 4, 2e6), luaL_optnumber(L, 5, 300.0)};
    ah_envelope env;
    char err[512];
    if (ah_load_envelope(&u->lm, m, w, tk, &env, err, sizeof err)) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    lua_pushnumber(L, env.torque_min);
    lua_pushnumber(L, env.torque_max);
    return 2;
}

static void push_controls(lua_State *L, const ah_controls *c)
{
    lua_createtable(L, 0, 8);
#define F(name)                                                                             \
    if (!isnan(c->name)) {                                                                 \
        lua_pushnumber(L, c->name);                                                        \
        lua_setfield(L, -2, #name);                                                        \
    }
    F(charging_open) F(charging_close) F(charging_close_pressure) F(intake_close)
    F(exhaust_open) F(exhaust_close) F(intake_pressure) F(fuel_mass)
#undef F
}

static void read_controls(lua_State *L, int idx, ah_controls *c)
{
    ah_controls_default(c);
    if (lua_isnoneornil(L, idx)) return;
    luaL_checktype(L, idx, LUA_TTABLE);
#define F(name)                                                                             \
    lua_getfield(L, idx, #name);                                                           \
    if (!lua_isnil(L, -1)) c->name = luaL_checknumber(L, -1);                              \
    lua_pop(L, 1);
    F(charging_open) F(charging_close) F(charging_close_pressure) F(intake_close)
    F(exhaust_open) F(exhaust_close) F(intake_pressure) F(fuel_mass)
#undef F
}

static void push_op(lua_State *L, const ah_operating_point *op, double omega)
{
    double rate = ah_load_cycles(op, omega, 1.0); /* cycles per second */
    lua_createtable(L, 0, 20);
    lua_pushstring(L, ah_mode_name(op->mode));
    lua_setfield(L, -2, "mode");
    static const char *const fits[] = {"exact", "clamped_max", "clamped_min"};
    lua_pushstring(L, fits[op->fit]);
    lua_setfield(L, -2, "fit");
#define N(name, val)                                                                        \
    lua_pushnumber(L, (val));                                                              \
    lua_setfield(L, -2, name)
    N("torque", op->torque);
    N("indicated_torque", op->indicated_torque);
    N("friction_torque", op->friction_torque);
    N("work", op->work);
    N("fuel", op->fuel);
    N("fuel_rate", op->fuel * rate);
    N("tank_mass", op->tank_mass);
    N("tank_rate", op->tank_mass * rate);
    N("tank_enthalpy", op->tank_enthalpy);
    N("tank_power", op->tank_enthalpy * rate);
    N("tank_exergy", op->tank_exergy);
    N("tank_exergy_rate", op->tank_exergy * rate);
    N("heat", op->heat);
    N("peak_pressure", op->peak_pressure);
    N("power", op->torque * omega);
#undef N
    lua_pushinteger(L, op->revolutions);
    lua_setfield(L, -2, "revolutions");
    push_controls(L, &op->controls);
    lua_setfield(L, -2, "controls");
}

static int l_solve(lua_State *L)
{
    engine_ud *u = check_engine(L);
    ah_mode m = check_mode(L, 2);
    double w;
    if (!engine_speed_arg(L, u, 3, &w)) return 2;
    ah_reservoir tk = {luaL_checknumber(L, 4), luaL_checknumber(L, 5)};
    double torque = check_finite(L, 6, "torque");
    ah_operating_point op;
    char err[512];
    if (ah_load_solve(&u->lm, m, w, tk, torque, &op, err, sizeof err)) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    push_op(L, &op, w);
    return 1;
}

static int l_apply(lua_State *L)
{
    engine_ud *u = check_engine(L);
    ah_mode m = check_mode(L, 2);
    double w;
    if (!engine_speed_arg(L, u, 3, &w)) return 2;
    ah_reservoir tk = {luaL_checknumber(L, 4), luaL_checknumber(L, 5)};
    ah_controls c;
    read_controls(L, 6, &c);
    ah_operating_point op;
    char err[512];
    ah_status rc = ah_load_apply(&u->lm, m, w, tk, &c, &op, err, sizeof err);
    if (rc && rc != AH_ERR_PEAK) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    push_op(L, &op, w);
    return 1;
}

static int l_cycle(lua_State *L)
{
    engine_ud *u = check_engine(L);
    ah_mode m = check_mode(L, 2);
    ah_reservoir tk = {2e6, 300.0};
    ah_controls c;
    read_controls(L, 3, &c);
    if (lua_istable(L, 3)) {
        lua_getfield(L, 3, "tank_pressure");
        tk.p = luaL_optnumber(L, -1, tk.p);
        lua_getfield(L, 3, "tank_temperature");
        tk.T = luaL_optnumber(L, -1, tk.T);
        lua_pop(L, 2);
    }
    ah_cycle cy;
    char err[512];
    ah_status rc = ah_cycle_eval(&u->e, m, tk, &c, &cy, err, sizeof err);
    if (rc && rc != AH_ERR_PEAK) {
        luaL_pushfail(L);
        lua_pushstring(L, err);
        return 2;
    }
    lua_createtable(L, 0, 16);
#define N(name, val)                                                                        \
    lua_pushnumber(L, (val));                                                              \
    lua_setfield(L, -2, name)
    N("work", cy.work);
    N("fuel", cy.fuel);
    N("heat", cy.heat);
    N("tank_mass", cy.tank_mass);
    N("tank_enthalpy", cy.tank_enthalpy);
    N("tank_in_temperature", cy.tank_in_temperature);
    N("intake_mass", cy.intake_mass);
    N("exhaust_mass", cy.exhaust_mass);
    N("peak_pressure", cy.peak_pressure);
    N("peak_temperature", cy.peak_temperature);
    N("entropy_generated", cy.entropy_generated);
    N("imep", ah_cycle_imep(&u->e, &cy));
    N("efficiency", ah_cycle_efficiency(&u->e, &cy));
    N("specific_work", ah_cycle_specific_work(&cy));
    N("specific_mass", ah_cycle_specific_mass(&cy));
#undef N
    lua_pushinteger(L, cy.revolutions);
    lua_setfield(L, -2, "revolutions");
    lua_pushboolean(L, rc == AH_ERR_PEAK);
    lua_setfield(L, -2, "over_peak_limit");
    lua_createtable(L, cy.n_points, 0);
    for (int i = 0; i < cy.n_points; i++) {
        const ah_point *p = &cy.points[i];
        lua_createtable(L, 0, 7);
        lua_pushstring(L, p->label);
        lua_setfield(L, -2, "label");
        lua_pushnumber(L, p->p);
        lua_setfield(L, -2, "p");
        lua_pushnumber(L, p->V);
        lua_setfield(L, -2, "V");
        lua_pushnumber(L, p->T);
        lua_setfield(L, -2, "T");
        lua_pushnumber(L, p->m);
        lua_setfield(L, -2, "m");
        lua_pushstring(L, ah_proc_kind_name(cy.procs[i].kind));
        lua_setfield(L, -2, "process");
        lua_pushnumber(L, cy.procs[i].work);
        lua_setfield(L, -2, "work");
        lua_rawseti(L, -2, i + 1);
    }
    lua_setfield(L, -2, "points");
    return 1;
}

static int l_friction(lua_State *L)
{
    engine_ud *u = check_engine(L);
    double w;
    if (!engine_speed_arg(L, u, 2, &w)) return lua_error(L); /* a number, or nothing */
    lua_pushnumber(L, ah_friction_torque(&u->e, w));
    return 1;
}

static int l_max_tank(lua_State *L)
{
    engine_ud *u = check_engine(L);
    lua_pushnumber(L, ah_engine_max_tank_pressure(&u->e));
    return 1;
}

/* A path as a script names it: relative to the directory of the Lua file that calls, the
 * shipped library's own files (lua/airhybrid/, such as strategies/replay.lua passing on the
 * name its caller gave) passed over: the user's script is the one that named the file. */
void ah_lua_script_relative(lua_State *L, const char *name, char *path, size_t n)
{
    snprintf(path, n, "%s", name);
    if (name[0] == '/') return;
    const char *ld = ah_script_lua_dir();
    char lib[PATH_MAX + 16] = "";
    if (ld) snprintf(lib, sizeof lib, "@%s/airhybrid/", ld);
    size_t nlib = strlen(lib);
    lua_Debug ar;
    for (int level = 1; lua_getstack(L, level, &ar); level++) {
        lua_getinfo(L, "S", &ar);
        if (nlib && strncmp(ar.source, lib, nlib) == 0) continue;
        if (ar.source[0] == '@') {
            char dir[PATH_MAX];
            snprintf(dir, sizeof dir, "%s", ar.source + 1);
            char *sl = strrchr(dir, '/');
            if (sl) {
                *sl = '\0';
                snprintf(path, n, "%s/%s", dir, name);
            }
            break;
        }
    }
}

/* A CSV cycle file, read through the sandbox's path rules, as a cycle table. */
static int l_cycle_csv(lua_State *L)
{
    const char *name = ah_lua_check_name(L, 1, "cycles.csv");
    ah_script *S = ah_script_of(L);
    char path[2 * PATH_MAX], resolved[PATH_MAX], err[PATH_MAX + 512];
    ah_lua_script_relative(L, name, path, sizeof path);
    char *buf;
    size_t len;
    if (ah_script_read(S, path, &buf, &len, resolved, err, sizeof err))
        return ah_lua_plain_error(L, "%s", err);
    ah_trace tr;
    ah_status rc = ah_trace_parse(buf, len, name, &tr, NULL, err, sizeof err);
    free(buf);
    if (rc) return ah_lua_plain_error(L, "%s", err);
    lua_createtable(L, 0, 4);
    const char *base = strrchr(name, '/');
    lua_pushstring(L, base ? base + 1 : name);
    lua_setfield(L, -2, "name");
    lua_createtable(L, (int)tr.n, 0);
    lua_createtable(L, (int)tr.n, 0);
    for (size_t i = 0; i < tr.n; i++) {
        lua_pushnumber(L, tr.t[i]);
        lua_rawseti(L, -3, (lua_Integer)i + 1);
        lua_pushnumber(L, tr.v[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    lua_setfield(L, -3, "speed");
    lua_setfield(L, -2, "time");
    if (tr.grade) {
        lua_createtable(L, (int)tr.n, 0);
        for (size_t i = 0; i < tr.n; i++) {
            lua_pushnumber(L, tr.grade[i]);
            lua_rawseti(L, -2, (lua_Integer)i + 1);
        }
        lua_setfield(L, -2, "grade");
    }
    ah_trace_free(&tr);
    return 1;
}

/* edit_distance(a, b) -> the "did you mean" distance of the C side (text.h: optimal string
 * alignment, ASCII case ignored; math.huge for names of 64 bytes or more), so that Lua and C
 * suggest the same names. */
int ah_lua_edit_distance(lua_State *L)
{
    size_t d = ah_edit_distance(luaL_checkstring(L, 1), luaL_checkstring(L, 2));
    if (d == SIZE_MAX) lua_pushnumber(L, HUGE_VAL);
    else lua_pushinteger(L, (lua_Integer)d);
    return 1;
}

static int cmp_cstr(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* shipped_strategies() -> the sorted names of lua/airhybrid/strategies/NAME.lua, so that
 * pairs(airhybrid.strategies) lists them before any is loaded. */
int ah_lua_shipped_strategies(lua_State *L)
{
    const char *ld = ah_script_lua_dir();
    char dir[PATH_MAX + 64];
    lua_newtable(L);
    if (!ld) return 1;
    snprintf(dir, sizeof dir, "%s/airhybrid/strategies", ld);
    DIR *d = opendir(dir);
    if (!d) return 1;
    char *names[64];
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL && n < 64) {
        size_t len = strlen(e->d_name);
        if (len <= 4 || e->d_name[0] == '.' || strcmp(e->d_name + len - 4, ".lua") != 0) continue;
        names[n] = strndup(e->d_name, len - 4);
        if (names[n]) n++;
    }
    closedir(d);
    qsort(names, n, sizeof names[0], cmp_cstr);
    for (size_t i = 0; i < n; i++) {
        lua_pushstring(L, names[i]); /* may raise: free first what is left */
        free(names[i]);
        names[i] = NULL;
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 1;
}

/* find_data(name) -> path of a file in a declared data directory, or nil. */
static int l_find_data(lua_State *L)
{
    const char *name = ah_lua_check_name(L, 1, "cycles.named");
    ah_script *S = ah_script_of(L);
    if (strchr(name, '/') || strstr(name, "..")) return 0;
    for (int i = 0; i < 4 && S->opts.data_dirs[i]; i++) {
        char p[2 * PATH_MAX];
        snprintf(p, sizeof p, "%s/%s", S->opts.data_dirs[i], name);
        FILE *f = fopen(p, "rb");
        if (f) {
            fclose(f);
            lua_pushstring(L, p);
            return 1;
        }
    }
    return 0;
}

void ah_lua_push_json(lua_State *L, const json_t *j)
{
    switch (json_typeof(j)) {
    case JSON_OBJECT: {
        lua_createtable(L, 0, (int)json_object_size(j));
        const char *k;
        json_t *v;
        json_object_foreach((json_t *)j, k, v)
        {
            ah_lua_push_json(L, v);
            lua_setfield(L, -2, k);
        }
        break;
    }
    case JSON_ARRAY: {
        lua_createtable(L, (int)json_array_size(j), 0);
        size_t i;
        json_t *v;
        json_array_foreach(j, i, v)
        {
            ah_lua_push_json(L, v);
            lua_rawseti(L, -2, (lua_Integer)i + 1);
        }
        break;
    }
    case JSON_STRING: lua_pushstring(L, json_string_value(j)); break;
    case JSON_INTEGER: lua_pushinteger(L, (lua_Integer)json_integer_value(j)); break;
    case JSON_REAL: lua_pushnumber(L, json_real_value(j)); break;
    case JSON_TRUE: lua_pushboolean(L, 1); break;
    case JSON_FALSE: lua_pushboolean(L, 0); break;
    case JSON_NULL: lua_pushnil(L); break;
    }
}

void ah_lua_push_summary(lua_State *L, const ah_sim_summary *s, const char *name)
{
    json_t *j = ah_summary_json(s, name);
    if (!j) {
        lua_pushnil(L);
        return;
    }
    ah_lua_push_json(L, j);
    json_decref(j);
}

/* One run of the scenario table at 1 with the initial tank pressure p (> 0) or its own. */
static ah_status run_table(lua_State *L, double p, ah_signal_rec *rec, ah_sim_summary *sum,
                           char *name, size_t namesz, ah_tank_params *tank, char *err,
                           size_t errsz)
{
    ah_script *S = ah_script_of(L);
    ah_scenario *sc = lua_newuserdatauv(L, sizeof *sc, 0);
    memset(sc, 0, sizeof *sc);
    sc->table_ref = sc->strategy_ref = sc->strategy_obj = sc->trace_ref = LUA_NOREF;
    snprintf(sc->name, sizeof sc->name, "scenario");
    ah_lua_scenario(L, 1, sc);
    if (p > 0) sc->config.tank_pressure = p;
    if (tank) *tank = sc->config.tank;
    ah_status rc = ah_script_simulate_rec(S, sc, NULL, NULL, rec, sum, err, errsz);
    if (name) snprintf(name, namesz, "%s", sc->name);
    ah_scenario_free(S, sc);
    lua_pop(L, 1);
    return rc;
}

/* A rerun of the correction (ah_j1711_correct): the scenario table at 1 from another initial
 * tank pressure. */
static ah_status rerun(void *ud, double p, ah_sim_summary *out)
{
    char err[1024];
    return run_table(ud, p, NULL, out, NULL, 0, NULL, err, sizeof err);
}

static int signal_rec_gc(lua_State *L)
{
    ah_signal_rec_free(lua_touserdata(L, 1));
    return 0;
}

/* summary.signals = {time_s = {...}, NAME = {...}, ...}: the strategy's logged signals, one
 * value per step (NaN where a step logged none), beside the step ends. */
static void push_signals(lua_State *L, const ah_signal_rec *rec)
{
    const ah_sim_signals *sig = &rec->names;
    lua_createtable(L, 0, sig->n + 1);
    lua_createtable(L, rec->n < (size_t)INT_MAX ? (int)rec->n : INT_MAX, 0);
    for (size_t i = 0; i < rec->n; i++) {
        lua_pushnumber(L, rec->t[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    lua_setfield(L, -2, "time_s");
    for (int k = 0; k < sig->n; k++) {
        lua_createtable(L, rec->n < (size_t)INT_MAX ? (int)rec->n : INT_MAX, 0);
        for (size_t i = 0; i < rec->n; i++) {
            lua_pushnumber(L, rec->v[i * AH_SIM_MAX_SIGNALS + (size_t)k]);
            lua_rawseti(L, -2, (lua_Integer)i + 1);
        }
        lua_setfield(L, -2, sig->name[k]);
    }
    lua_setfield(L, -2, "signals");
}

/* summary.warnings = {"...", ...}: the run's warnings (ah_sim_warning: a trace not followed,
 * an implausible consumption), each also on stderr as `airhybrid run` prints them, with the
 * scenario's name. */
static void push_warnings(lua_State *L, const ah_sim_summary *sum, const char *name)
{
    char w[512];
    lua_newtable(L);
    for (int k = 0; ah_sim_warning(sum, k, w, sizeof w); k++) {
        fprintf(stderr, "airhybrid.run: warning: %s: %s\n", name, w);
        lua_pushstring(L, w);
        lua_rawseti(L, -2, k + 1);
    }
    lua_setfield(L, -2, "warnings");
}

/* run(scenario_table [, {correct = false}]) -> summary table: a whole simulation from Lua,
 * with the corrected fuel energy as `airhybrid run` gives it (correct = false skips the two
 * extra runs the correction of a hybrid that is not charge-sustaining takes). */
static int l_run(lua_State *L)
{
    luaL_checktype(L, 1, LUA_TTABLE);
    int want_correct = 1;
    if (lua_istable(L, 2)) {
        lua_getfield(L, 2, "correct");
        want_correct = lua_isnil(L, -1) || lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    lua_settop(L, 1);
    ah_sim_summary sum;
    char err[2048], name[128];
    /* the logged signals' record, in a userdata so that an error cannot leak it */
    ah_signal_rec *rec = lua_newuserdatauv(L, sizeof *rec, 0);
    memset(rec, 0, sizeof *rec);
    rec->S = ah_script_of(L);
    if (luaL_newmetatable(L, "airhybrid.signal_rec")) {
        lua_pushcfunction(L, signal_rec_gc);
        lua_setfield(L, -2, "__gc");
    }
    lua_setmetatable(L, -2);
    /* stack now: scenario, record (run_table reads the scenario at 1) */
    ah_tank_params tank;
    ah_status rc = run_table(L, 0.0, rec, &sum, name, sizeof name, &tank, err, sizeof err);
    if (rc) return ah_lua_status_error(L, rc, err);
    /* the correction of `airhybrid run` (cli_run.c), with the same reruns */
    ah_j1711_correct(&sum, sum.tank_initial_pressure, tank.min_pressure, tank.max_pressure,
                     want_correct ? rerun : NULL, L);
    ah_lua_push_summary(L, &sum, name);
    if (rec->n && lua_istable(L, -1)) push_signals(L, rec);
    if (lua_istable(L, -1)) push_warnings(L, &sum, name);
    return 1;
}

int ah_luaopen_core(lua_State *L)
{
    static const luaL_Reg methods[] = {
        {"envelope", l_envelope}, {"solve", l_solve},       {"apply", l_apply},
        {"cycle", l_cycle},       {"friction", l_friction}, {"max_tank_pressure", l_max_tank},
        {NULL, NULL},
    };
    if (luaL_newmetatable(L, "airhybrid.engine")) {
        luaL_newlib(L, methods);
        lua_setfield(L, -2, "__index");
        lua_pushstring(L, "airhybrid.engine");
        lua_setfield(L, -2, "__name");
        lua_pushliteral(L, "airhybrid.engine (protected)");
        lua_setfield(L, -2, "__metatable");
    }
    lua_pop(L, 1);
    static const luaL_Reg funcs[] = {
        {"engine_model", l_engine_model},
        {"cycle_csv", l_cycle_csv},
        {"find_data", l_find_data},
        {"edit_distance", ah_lua_edit_distance},
        {"shipped_strategies", ah_lua_shipped_strategies},
        {"run", l_run},
        {"optimize", ah_lua_optimize},
        {"schedule_csv", ah_lua_schedule_csv},
        {NULL, NULL},
    };
    luaL_newlib(L, funcs);
    lua_pushstring(L, "0.1.0");
    lua_setfield(L, -2, "version");
    return 1;
}

/* ---- running a loaded scenario ----------------------------------------------------------- */

typedef struct {
    ah_script *S;
    ah_scenario *sc;
    ah_row_fn row;
    void *rud;
    ah_signal_rec *rec;
    ah_sim_summary *sum;
    char *err;
    size_t errsz;
    ah_status rc;
} sim_args;

/* Passes each row on with the strategy's logged signals (the simulation knows nothing of
 * them); a strategy that logs none costs one call more per row, and only when rows are
 * asked for (a CSV, a report, a series).  A row that comes before the strategy's first
 * decision (the initial state at the trace's first time) is held until the first step's row,
 * whose signals name the columns, and passed on just before it with its signals empty. */
typedef struct {
    ah_row_fn row;
    void *rud;
    const ah_lua_strategy *st;
    int held;            /* 1: `first` waits for the first decided row */
    ah_sim_row first;
} signal_tee;

static ah_status signal_row(void *ud, const ah_sim_row *r)
{
    signal_tee *t = ud;
    const ah_lua_strategy *st = t->st;
    if (!st->sig_fixed) { /* no decision yet */
        t->first = *r;
        t->held = 1;
        return AH_OK;
    }
    if (t->held) {
        t->held = 0;
        ah_sim_signals none = st->sig;
        for (int i = 0; i < none.n; i++) none.value[i] = NAN;
        t->first.signals = none.n ? &none : NULL;
        ah_status rc = t->row(t->rud, &t->first);
        if (rc) return rc;
    }
    if (!st->sig.n) return t->row(t->rud, r);
    ah_sim_row c = *r;
    c.signals = &st->sig;
    return t->row(t->rud, &c);
}

/* Runs under lua_pcall: init and the state table may raise; the step loop itself never does
 * (each strategy call is its own protected call). */
static int sim_protected(lua_State *L)
{
    sim_args *a = lua_touserdata(L, 1);
    ah_scenario *sc = a->sc;
    if (sc->strategy_obj != LUA_NOREF) {
        lua_rawgeti(L, LUA_REGISTRYINDEX, sc->strategy_obj);
        lua_getfield(L, -1, "init");
        if (lua_isfunction(L, -1)) {
            lua_pushvalue(L, -2);
            lua_rawgeti(L, LUA_REGISTRYINDEX, sc->table_ref);
            ah_lua_push_cycle_view(L, sc); /* the resolved cycle (the arrays of s.cycle) */
            lua_call(L, 3, 0);
        } else {
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    ah_lua_strategy st;
    ah_lua_strategy_begin(L, sc, &st);
    st.rec = a->rec;
    signal_tee tee;
    memset(&tee, 0, sizeof tee);
    tee.row = a->row;
    tee.rud = a->rud;
    tee.st = &st;
    a->rc = ah_sim_run(&sc->config, ah_lua_strategy_step, &st, a->row ? signal_row : NULL, &tee,
                       a->sum, a->err, a->errsz);
    return 0;
}

ah_status ah_script_simulate(ah_script *S, ah_scenario *sc, ah_row_fn row, void *rud,
                             ah_sim_summary *sum, char *err, size_t errsz)
{
    return ah_script_simulate_rec(S, sc, row, rud, NULL, sum, err, errsz);
}

ah_status ah_script_simulate_rec(ah_script *S, ah_scenario *sc, ah_row_fn row, void *rud,
                                 ah_signal_rec *rec, ah_sim_summary *sum, char *err,
                                 size_t errsz)
{
    lua_State *L = S->L;
    sim_args a = {S, sc, row, rud, rec, sum, err, errsz, AH_OK};
    memset(sum, 0, sizeof *sum);
    lua_pushcfunction(L, sim_protected);
    lua_pushlightuserdata(L, &a);
    /* the whole run is a budget level of its own (untrusted scripts: each strategy call is
     * bounded, and so is their sum; the hook raises in the next call after it runs out) */
    ah_status st = ah_script_pcall(S, 1, 0, AH_ENTRY_RUN, err, errsz);
    return st ? st : a.rc;
}
