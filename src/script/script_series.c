/* script_series.c — the Lua side of `airhybrid test` (script_test.h): the time series of a run
 * collected row by row (ah_sim_row in a growable array owned by a userdata, its columns built
 * into Lua arrays only when a predicate asks for them), the `airhybrid.testing` module (the
 * data directory's cycle files), and probing or running one scenario of a test file with its
 * expectations checked by lua/airhybrid/expect.lua. */
#define _XOPEN_SOURCE 700
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "text.h"
#include "report.h"
#include "script_internal.h"
#include "script_test.h"

/* ---- the time series ------------------------------------------------------------------- */

#define SERIES_MT "airhybrid.series"

typedef struct {
    ah_script *S;  /* whose memory ceiling the rows count against */
    ah_sim_row *rows;
    size_t n, cap;
    int overflow;  /* 1 when a row could not be stored */
    /* the strategy's logged signals: names from the first row that has them, values n x
     * AH_SIM_MAX_SIGNALS beside the rows (a row's own pointer is valid only during its call) */
    ah_sim_signals names;
    double *sig;
} series_box;

#define SERIES_ROW_BYTES (sizeof(ah_sim_row) + AH_SIM_MAX_SIGNALS * sizeof(double))

/* An ah_row_fn: appends the row, doubling the array when full; the bytes count against the
 * state's memory ceiling like the trace arrays do. */
static ah_status series_append(void *ud, const ah_sim_row *r)
{
    series_box *b = ud;
    if (b->n == b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 4096;
        long long more = (long long)((cap - b->cap) * SERIES_ROW_BYTES);
        if (ah_script_account(b->S, more) != 0) {
            b->overflow = 1;
            return AH_ERR_NOMEM;
        }
        ah_sim_row *p = realloc(b->rows, cap * sizeof *p);
        if (p) b->rows = p;
        double *q = p ? realloc(b->sig, cap * AH_SIM_MAX_SIGNALS * sizeof *q) : NULL;
        if (q) b->sig = q;
        if (!p || !q) {
            ah_script_account(b->S, -more);
            b->overflow = 1;
            return AH_ERR_NOMEM;
        }
        b->cap = cap;
    }
    double *v = b->sig + b->n * AH_SIM_MAX_SIGNALS;
    if (r->signals && !b->names.n) b->names = *r->signals;
    for (int i = 0; i < b->names.n; i++)
        v[i] = r->signals && i < r->signals->n ? r->signals->value[i] : NAN;
    b->rows[b->n] = *r;
    b->rows[b->n++].signals = NULL;
    return AH_OK;
}

static int series_gc(lua_State *L)
{
    series_box *b = luaL_checkudata(L, 1, SERIES_MT);
    if (b->rows) ah_script_account(b->S, -(long long)(b->cap * SERIES_ROW_BYTES));
    free(b->rows);
    free(b->sig);
    b->rows = NULL;
    b->sig = NULL;
    b->n = b->cap = 0;
    return 0;
}

/* Pushes column col of row r: numbers in SI (NAN where the CSV has an empty field), the gear
 * as an integer, mode, requested mode, clutch and fit as their CSV spellings. */
static void push_cell(lua_State *L, const ah_sim_row *r, int col)
{
    double x = NAN;
    switch ((ah_ts_column)col) {
    case AH_TS_TIME: x = r->t; break;
    case AH_TS_TARGET_SPEED: x = r->target_speed; break;
    case AH_TS_SPEED: x = r->speed; break;
    case AH_TS_ACCEL: x = r->accel; break;
    case AH_TS_FORCE_DEMAND: x = r->force_demand; break;
    case AH_TS_FORCE_ENGINE: x = r->force_engine; break;
    case AH_TS_FORCE_BRAKE: x = r->force_brake; break;
    case AH_TS_ENGINE_SPEED: x = r->engine_speed; break;
    case AH_TS_ENGINE_TORQUE: x = r->engine_torque; break;
    case AH_TS_FRICTION_TORQUE: x = r->friction_torque; break;
    case AH_TS_GEAR: lua_pushinteger(L, r->gear); return;
    case AH_TS_MODE: lua_pushstring(L, ah_mode_name(r->mode)); return;
    case AH_TS_REQUESTED_MODE: lua_pushstring(L, ah_mode_name(r->requested)); return;
    case AH_TS_CLUTCH: lua_pushstring(L, ah_clutch_name(r->clutch)); return;
    case AH_TS_FIT: lua_pushstring(L, ah_fit_name(r->fit)); return;
    case AH_TS_FUEL_RATE: x = r->fuel_rate; break;
    case AH_TS_FUEL_MASS: x = r->fuel_mass; break;
    case AH_TS_TANK_PRESSURE: x = r->tank_pressure; break;
    case AH_TS_TANK_TEMPERATURE: x = r->tank_temperature; break;
    case AH_TS_TANK_MASS: x = r->tank_mass; break;
    case AH_TS_TANK_FLOW: x = r->tank_flow; break;
    case AH_TS_SOC_MASS: x = r->soc_mass; break;
    case AH_TS_DISTANCE: x = r->distance; break;
    case AH_TS_INTAKE_PRESSURE: x = r->intake_pressure; break;
    case AH_TS_CHARGING_CLOSE: x = r->charging_close; break;
    case AH_TS_PEAK_PRESSURE: x = r->peak_pressure; break;
    case AH_TS_SOC_PRESSURE: x = r->soc_pressure; break;
    case AH_TS_SOC_EXERGY: x = r->soc_exergy; break;
    case AH_TS_TORQUE_DEMAND: x = r->torque_demand; break;
    case AH_TS_ENGINE_POWER: x = r->engine_power; break;
    case AH_TS_WHEEL_POWER: x = r->wheel_power; break;
    case AH_TS_BRAKE_POWER: x = r->brake_power; break;
    case AH_TS_CLUTCH_SLIP_POWER: x = r->clutch_slip_power; break;
    case AH_TS_DRIVELINE_LOSS: x = r->driveline_loss_power; break;
    case AH_TS_TANK_ENTHALPY_RATE: x = r->tank_enthalpy_rate; break;
    case AH_TS_TANK_EXERGY_RATE: x = r->tank_exergy_rate; break;
    case AH_TS_NCOLS: break;
    }
    lua_pushnumber(L, x);
}


static int series_each(lua_State *L);

/* series.NAME -> the column as an array (built once, then cached in the user value);
 * series.n -> rows; series:each(fn). */
static int series_index(lua_State *L)
{
    series_box *b = luaL_checkudata(L, 1, SERIES_MT);
    const char *k = luaL_checkstring(L, 2);
    if (strcmp(k, "each") == 0) {
        lua_pushcfunction(L, series_each);
        return 1;
    }
    if (strcmp(k, "n") == 0) {
        lua_pushinteger(L, (lua_Integer)b->n);
        return 1;
    }
    int col = ah_timeseries_column_index(k);
    int sg = -1; /* a logged signal */
    for (int i = 0; col < 0 && i < b->names.n; i++)
        if (strcmp(k, b->names.name[i]) == 0) sg = i;
    if (col < 0 && sg < 0) {
        const char *best = NULL;
        size_t bd = 99;
        for (int c = 0; c < AH_TS_NCOLS; c++) {
            size_t d = ah_edit_distance(k, ah_timeseries_column_name(c));
            if (d < bd) bd = d, best = ah_timeseries_column_name(c);
        }
        for (int i = 0; i < b->names.n; i++) {
            size_t d = ah_edit_distance(k, b->names.name[i]);
            if (d < bd) bd = d, best = b->names.name[i];
        }
        if (best && bd <= 3 && bd < strlen(k))
            return luaL_error(L, "the series has no column '%s' (did you mean '%s'?)", k, best);
        luaL_Buffer lb; /* the strategy's signals after the CSV's columns */
        luaL_buffinit(L, &lb);
        for (int i = 0; i < b->names.n; i++) {
            luaL_addstring(&lb, i ? ", " : "; the strategy's logged signals: ");
            luaL_addstring(&lb, b->names.name[i]);
        }
        luaL_pushresult(&lb);
        return luaL_error(L, "the series has no column '%s'; the columns are those of the CSV "
                             "header: %s%s",
                          k, ah_timeseries_header(), lua_tostring(L, -1));
    }
    lua_getiuservalue(L, 1, 1); /* the cache */
    if (lua_getfield(L, -1, k) == LUA_TTABLE) return 1;
    lua_pop(L, 1);
    lua_createtable(L, b->n < (size_t)INT_MAX ? (int)b->n : INT_MAX, 0);
    for (size_t i = 0; i < b->n; i++) {
        if (sg >= 0) lua_pushnumber(L, b->sig[i * AH_SIM_MAX_SIGNALS + (size_t)sg]);
        else push_cell(L, &b->rows[i], col);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    lua_pushvalue(L, -1);
    lua_setfield(L, -3, k); /* cache[k] = column */
    return 1;
}

static int series_len(lua_State *L)
{
    series_box *b = luaL_checkudata(L, 1, SERIES_MT);
    lua_pushinteger(L, (lua_Integer)b->n);
    return 1;
}

/* series:each(fn) -> nothing when fn(row) is true at every row; else the step (1-based), its
 * time and fn's second result.  One row table is reused for every call (copy what you keep). */
static int series_each(lua_State *L)
{
    series_box *b = luaL_checkudata(L, 1, SERIES_MT);
    luaL_checktype(L, 2, LUA_TFUNCTION);
    lua_settop(L, 2);
    lua_createtable(L, 0, AH_TS_NCOLS + 2); /* 3: the row */
    for (size_t i = 0; i < b->n; i++) {
        const ah_sim_row *r = &b->rows[i];
        for (int c = 0; c < AH_TS_NCOLS; c++) {
            push_cell(L, r, c);
            lua_setfield(L, 3, ah_timeseries_column_name(c));
        }
        /* the old name of tank_soc_mass, readable for one release (docs/scripting.md) */
        push_cell(L, r, AH_TS_SOC_MASS);
        lua_setfield(L, 3, "soc");
        for (int k = 0; k < b->names.n; k++) {
            lua_pushnumber(L, b->sig[i * AH_SIM_MAX_SIGNALS + (size_t)k]);
            lua_setfield(L, 3, b->names.name[k]);
        }
        lua_pushinteger(L, (lua_Integer)i + 1);
        lua_setfield(L, 3, "step");
        lua_pushvalue(L, 2);
        lua_pushvalue(L, 3);
        if (ah_lua_pcall(L, 1, 2, 0) != LUA_OK) /* 4: the message */
            return luaL_error(L, "at t = %f s (step %d) the function raised an error: %s", r->t,
                              (int)i + 1, lua_tostring(L, -1));
        if (!lua_toboolean(L, 4)) {
            lua_pushinteger(L, (lua_Integer)i + 1);
            lua_pushnumber(L, r->t);
            lua_pushvalue(L, 5);
            return 3;
        }
        lua_settop(L, 3);
    }
    return 0;
}

/* Pushes an empty series userdata. */
static series_box *push_series(lua_State *L)
{
    series_box *b = lua_newuserdatauv(L, sizeof *b, 1);
    memset(b, 0, sizeof *b);
    b->S = ah_script_of(L);
    if (luaL_newmetatable(L, SERIES_MT)) {
        lua_pushcfunction(L, series_gc);
        lua_setfield(L, -2, "__gc");
        lua_pushcfunction(L, series_index);
        lua_setfield(L, -2, "__index");
        lua_pushcfunction(L, series_len);
        lua_setfield(L, -2, "__len");
        lua_pushliteral(L, "airhybrid.series (protected)");
        lua_setfield(L, -2, "__metatable");
    }
    lua_setmetatable(L, -2);
    lua_newtable(L);
    lua_setiuservalue(L, -2, 1);
    return b;
}

/* ---- airhybrid.testing: what the data directories hold ---------------------------------- */

#define NAMES_MT "airhybrid.names"

typedef struct {
    char **v;
    size_t n, cap;
} name_list;

static int names_gc(lua_State *L)
{
    name_list *nl = luaL_checkudata(L, 1, NAMES_MT);
    for (size_t i = 0; i < nl->n; i++) free(nl->v[i]);
    free(nl->v);
    nl->v = NULL;
    nl->n = nl->cap = 0;
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* data_files() -> sorted list of NAME for every NAME.csv in the declared data directories
 * (the first directory wins when two hold the same name), for generator scenarios. */
static int l_data_files(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    name_list *nl = lua_newuserdatauv(L, sizeof *nl, 0); /* freed by __gc, even on errors */
    memset(nl, 0, sizeof *nl);
    if (luaL_newmetatable(L, NAMES_MT)) {
        lua_pushcfunction(L, names_gc);
        lua_setfield(L, -2, "__gc");
        lua_pushliteral(L, "airhybrid.names (protected)");
        lua_setfield(L, -2, "__metatable");
    }
    lua_setmetatable(L, -2);
    int oom = 0;
    for (int d = 0; d < 4 && S->opts.data_dirs[d] && !oom; d++) {
        DIR *dir = opendir(S->opts.data_dirs[d]);
        if (!dir) continue;
        struct dirent *e;
        while ((e = readdir(dir)) != NULL) {
            size_t len = strlen(e->d_name);
            if (len <= 4 || strcmp(e->d_name + len - 4, ".csv") != 0 || e->d_name[0] == '.')
                continue;
            char full[2 * PATH_MAX];
            struct stat st;
            snprintf(full, sizeof full, "%s/%s", S->opts.data_dirs[d], e->d_name);
            if (stat(full, &st) != 0 || !S_ISREG(st.st_mode)) continue;
            int dup = 0;
            for (size_t i = 0; i < nl->n && !dup; i++)
                dup = strncmp(nl->v[i], e->d_name, len - 4) == 0 && nl->v[i][len - 4] == '\0';
            if (dup) continue;
            if (nl->n == nl->cap) {
                size_t cap = nl->cap ? 2 * nl->cap : 32;
                char **p = realloc(nl->v, cap * sizeof *p);
                if (!p) {
                    oom = 1;
                    break;
                }
                nl->v = p;
                nl->cap = cap;
            }
            char *s = malloc(len - 3);
            if (!s) {
                oom = 1;
                break;
            }
            memcpy(s, e->d_name, len - 4);
            s[len - 4] = '\0';
            nl->v[nl->n++] = s;
        }
        closedir(dir);
    }
    if (oom) return luaL_error(L, "out of memory listing the data directories");
    if (nl->n > 1) qsort(nl->v, nl->n, sizeof *nl->v, cmp_str);
    lua_createtable(L, (int)nl->n, 0);
    for (size_t i = 0; i < nl->n; i++) {
        lua_pushstring(L, nl->v[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    return 1;
}

/* data_dirs() -> the declared data directories that exist, as given. */
static int l_data_dirs(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    lua_newtable(L);
    int k = 0;
    for (int d = 0; d < 4 && S->opts.data_dirs[d]; d++) {
        struct stat st;
        if (stat(S->opts.data_dirs[d], &st) != 0 || !S_ISDIR(st.st_mode)) continue;
        lua_pushstring(L, S->opts.data_dirs[d]);
        lua_rawseti(L, -2, ++k);
    }
    return 1;
}

static int open_testing_module(lua_State *L)
{
    static const luaL_Reg funcs[] = {
        {"data_files", l_data_files},
        {"data_dirs", l_data_dirs},
        {NULL, NULL},
    };
    luaL_newlib(L, funcs);
    return 1;
}

/* package.preload["airhybrid.testing"]; only the states `airhybrid test` and `run` make have it. */
static void open_testing(lua_State *L)
{
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_PRELOAD_TABLE);
    lua_pushcfunction(L, open_testing_module);
    lua_setfield(L, -2, "airhybrid.testing");
    lua_pop(L, 1);
}

void ah_script_test_module(ah_script *S)
{
    open_testing(S->L);
}

/* ---- JSON <-> Lua ------------------------------------------------------------------------ */

/* The summary's field names and kinds, from the JSON of an empty summary: name -> "number" |
 * "integer" | "boolean" | "string" | { nested }. */
static void push_field_kinds(lua_State *L, const json_t *o)
{
    lua_createtable(L, 0, (int)json_object_size(o));
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)o, k, v)
    {
        switch (json_typeof(v)) {
        case JSON_OBJECT: push_field_kinds(L, v); break;
        case JSON_INTEGER: lua_pushstring(L, "integer"); break;
        case JSON_TRUE:
        case JSON_FALSE: lua_pushstring(L, "boolean"); break;
        case JSON_STRING: lua_pushstring(L, "string"); break;
        default: lua_pushstring(L, "number"); break;
        }
        lua_setfield(L, -2, k);
    }
}

/* t[key] as a new JSON string, or NULL when it is not a string. */
static json_t *json_field_string(lua_State *L, int t, const char *key)
{
    json_t *j = NULL;
    if (lua_getfield(L, t, key) == LUA_TSTRING) j = json_string(lua_tostring(L, -1));
    lua_pop(L, 1);
    return j;
}

/* Sets o[key] = v when v is not NULL; returns -1 when v is NULL but had to be there. */
static void set_opt(json_t *o, const char *key, json_t *v)
{
    if (v) json_object_set_new(o, key, v);
}

/* ---- paths ------------------------------------------------------------------------------- */

/* raw (a compare path) relative to the directory of the scenario file, resolved, and allowed
 * as dofile would allow it (issue 12: a compare target ran any *.lua of the machine). */
static int resolve_dep(ah_script *S, const char *scenario, const char *raw, char *out,
                       char *err, size_t errsz)
{
    char cand[PATH_MAX + 256];
    if (raw[0] == '/') {
        snprintf(cand, sizeof cand, "%s", raw);
    } else {
        const char *slash = strrchr(scenario, '/');
        if (slash)
            snprintf(cand, sizeof cand, "%.*s/%.255s", (int)(slash - scenario), scenario, raw);
        else
            snprintf(cand, sizeof cand, "%s", raw);
    }
    if (!realpath(cand, out)) {
        snprintf(err, errsz, "cannot open '%.*s' (compare, relative to the scenario's "
                             "directory): %s",
                 (int)(errsz > 200 ? errsz - 200 : 1), cand, strerror(errno));
        return -1;
    }
    char why[PATH_MAX + 1024];
    if (ah_script_path_allowed(S, cand, out, why, sizeof why)) {
        snprintf(err, errsz, "compare = \"%.200s\": %.*s", raw,
                 (int)(errsz > 300 ? errsz - 300 : 1), why);
        return -1;
    }
    return 0;
}

static void add_dir_root(ah_script *S, const char *path)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    ah_script_add_root(S, dir);
}

/* ---- protected calls --------------------------------------------------------------------- */

/* lua_pcall as a budget level of its own (the expectations' predicates and the user tables
 * they walk are the script's code, so a runaway one is stopped like a runaway strategy); the
 * message and status of a failure come from ah_script_error. */
static ah_status protected_call(ah_script *S, int nargs, int nres, int msgh, char *err,
                                size_t errsz)
{
    unsigned hits = S->budget_hits;
    int level = ah_budget_enter(S, AH_ENTRY_LOAD);
    int rc = ah_lua_pcall(S->L, nargs, nres, msgh);
    ah_status st = AH_OK;
    if (rc != LUA_OK) st = ah_script_error(S->L, rc, hits, err, errsz);
    ah_budget_leave(S, level);
    return st;
}

/* ---- probe ------------------------------------------------------------------------------- */

typedef struct {
    const char *path;
    const json_t *kinds; /* the summary's fields (an empty summary's JSON) */
    int index;           /* run: which entry */
    int evaluate;        /* run: check the expectations (else only the summary is wanted) */
    ah_scenario *sc;
    int loaded_sc;       /* the scenario was converted (ah_scenario_free needed) */
} test_args;

/* Loads the file and calls its chunk: pushes what it returned. */
static void load_value(lua_State *L, const char *path)
{
    ah_script *S = ah_script_of(L);
    if (ah_script_loadfile(S, path) != LUA_OK) lua_error(L);
    lua_call(L, 0, 1);
}

static void push_expect_module(lua_State *L)
{
    ah_lua_push_require(L); /* the require saved at start-up, not the script's global */
    lua_pushstring(L, "airhybrid.expect");
    lua_call(L, 1, 1);
}

/* -> the probe table of expect.probe */
static int probe_protected(lua_State *L)
{
    test_args *a = lua_touserdata(L, 1);
    load_value(L, a->path);           /* 2: value */
    push_expect_module(L);            /* 3: expect */
    lua_getfield(L, 3, "probe");
    lua_pushvalue(L, 2);
    lua_pushstring(L, a->path);
    push_field_kinds(L, a->kinds);
    lua_call(L, 3, 1);                /* 4: the probe table */
    return 1;
}

/* The compared files of the probe entry at e: [{"raw", "path" | "error", "corrected"?}], with
 * "corrected": true when a compare expectation reads the file's corrected fuel energy. */
static json_t *probe_deps(ah_script *S, const char *path, int e)
{
    lua_State *L = S->L;
    json_t *deps = json_array();
    lua_getfield(L, e, "corrected_deps");
    int ct = lua_gettop(L); /* stack now: ..., corrected_deps */
    if (lua_getfield(L, e, "deps") == LUA_TTABLE) {
        int dt = lua_gettop(L);
        for (lua_Integer k = 1; lua_rawgeti(L, dt, k) == LUA_TSTRING; k++) {
            const char *raw = lua_tostring(L, -1);
            json_t *jd = json_object();
            json_object_set_new(jd, "raw", json_string(raw));
            char resolved[PATH_MAX], why[PATH_MAX + 256];
            if (resolve_dep(S, path, raw, resolved, why, sizeof why) == 0)
                json_object_set_new(jd, "path", json_string(resolved));
            else
                json_object_set_new(jd, "error", json_string(why));
            if (lua_istable(L, ct)) {
                lua_pushvalue(L, -1);
                if (lua_rawget(L, ct) == LUA_TBOOLEAN && lua_toboolean(L, -1))
                    json_object_set_new(jd, "corrected", json_true());
                lua_pop(L, 1);
            }
            json_array_append_new(deps, jd);
            lua_pop(L, 1);
        }
    }
    lua_settop(L, ct - 1);
    return deps;
}

static json_t *empty_summary_json(void)
{
    ah_sim_summary z;
    memset(&z, 0, sizeof z);
    return ah_summary_json(&z, "");
}

ah_status ah_script_test_probe(ah_script *S, const char *path, json_t **out, char *err,
                               size_t errsz)
{
    lua_State *L = S->L;
    *out = NULL;
    open_testing(L);
    add_dir_root(S, path);
    json_t *kinds = empty_summary_json();
    if (!kinds) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory");
    test_args a = {path, kinds, 0, 0, NULL, 0};
    int top = lua_gettop(L);
    lua_pushcfunction(L, ah_lua_msgh);
    lua_pushcfunction(L, probe_protected);
    lua_pushlightuserdata(L, &a);
    int rc = protected_call(S, 1, 1, top + 1, err, errsz);
    json_decref(kinds);
    if (rc != AH_OK) {
        lua_settop(L, top);
        return (ah_status)rc;
    }
    /* the probe table holds only strings, booleans and plain tables (expect.probe) */
    int t = lua_gettop(L);
    json_t *o = json_object();
    set_opt(o, "kind", json_field_string(L, t, "kind"));
    set_opt(o, "reason", json_field_string(L, t, "reason"));
    json_t *entries = json_array();
    if (lua_getfield(L, t, "entries") == LUA_TTABLE) {
        int et = lua_gettop(L);
        for (lua_Integer i = 1; lua_rawgeti(L, et, i) == LUA_TTABLE; i++) {
            int e = lua_gettop(L);
            json_t *je = json_object();
            set_opt(je, "name", json_field_string(L, e, "name"));
            set_opt(je, "skip", json_field_string(L, e, "skip"));
            set_opt(je, "error", json_field_string(L, e, "error"));
            lua_getfield(L, e, "no_expect");
            if (lua_toboolean(L, -1)) json_object_set_new(je, "no_expect", json_true());
            lua_pop(L, 1);
            json_object_set_new(je, "deps", probe_deps(S, path, e));
            json_array_append_new(entries, je);
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    json_object_set_new(o, "entries", entries);
    lua_settop(L, top);
    *out = o;
    return AH_OK;
}

/* ---- run --------------------------------------------------------------------------------- */

/* -> plan (or nil), series (or nil), name; or skip reason as a 4th result */
static int run_load_protected(lua_State *L)
{
    test_args *a = lua_touserdata(L, 1);
    lua_settop(L, 1);
    load_value(L, a->path); /* 2: value */
    push_expect_module(L);  /* 3: expect */
    lua_getfield(L, 3, "entries");
    lua_pushvalue(L, 2);
    lua_pushstring(L, a->path);
    lua_call(L, 2, 2); /* 4: entries, 5: reason */
    if (!lua_istable(L, 4))
        return luaL_error(L, "%s: %s", a->path, lua_tostring(L, 5) ? lua_tostring(L, 5) : "?");
    if (lua_rawgeti(L, 4, a->index + 1) != LUA_TTABLE) /* 6: the entry */
        return luaL_error(L, "%s: it holds no scenario number %d", a->path, a->index + 1);
    lua_getfield(L, 6, "table"); /* 7: the scenario table */
    lua_getfield(L, 6, "name");  /* 8: its name */
    snprintf(a->sc->name, sizeof a->sc->name, "%s", lua_tostring(L, 8) ? lua_tostring(L, 8) : "?");
    lua_pushnil(L); /* 9: plan */
    if (a->evaluate) {
        lua_getfield(L, 7, "expect");
        int none = lua_isnil(L, -1);
        lua_pop(L, 1);
        if (none) {
            lua_pushnil(L);
            lua_pushnil(L);
            lua_pushvalue(L, 8);
            lua_pushstring(L, "it has no expect table");
            return 4;
        }
        lua_getfield(L, 3, "compile");
        lua_getfield(L, 7, "expect");
        push_field_kinds(L, a->kinds);
        lua_pushstring(L, a->path);
        lua_call(L, 3, 1);
        lua_replace(L, 9);
        lua_getfield(L, 9, "skip"); /* 10 */
        if (lua_type(L, 10) == LUA_TSTRING) {
            lua_pushnil(L);
            lua_pushnil(L);
            lua_pushvalue(L, 8);
            lua_pushvalue(L, 10);
            return 4;
        }
        lua_pop(L, 1);
    }
    ah_lua_apply_overrides(L, 7);
    ah_lua_scenario(L, 7, a->sc);
    a->loaded_sc = 1;
    int series = 0;
    if (a->evaluate) {
        lua_getfield(L, 9, "needs_series");
        series = lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    lua_pushvalue(L, 9);
    if (series) push_series(L);
    else lua_pushnil(L);
    lua_pushvalue(L, 8);
    return 3;
}

static void push_cycle_stats(lua_State *L, const ah_trace *tr, const ah_vehicle *v)
{
    ah_trace_stats st;
    ah_trace_stats_compute(tr, v, &st);
    lua_createtable(L, 0, 12);
    lua_pushinteger(L, (lua_Integer)tr->n);
    lua_setfield(L, -2, "samples");
#define N(key, val)                                                                         \
    lua_pushnumber(L, (val));                                                              \
    lua_setfield(L, -2, key)
    N("duration_s", st.duration);
    N("distance_m", st.distance);
    N("max_speed_mps", st.max_speed);
    N("mean_speed_mps", st.mean_speed);
    N("idle_time_s", st.idle_time);
    N("max_accel_mps2", st.max_accel);
    N("max_decel_mps2", st.max_decel);
    N("rpa_mps2", st.rpa);
    N("traction_energy_J_per_km", st.traction_energy_per_km);
    N("traction_energy_J", st.traction_energy_per_km * st.distance / 1000.0);
#undef N
    lua_pushinteger(L, st.stops);
    lua_setfield(L, -2, "stops");
}

/* ---- the SAE J1711 correction ----------------------------------------------------------- */

/* The reruns of the correction (ah_j1711_correct) as `airhybrid run` makes them (cli_run.c):
 * the same file and entry in a fresh state made with the same options (--set overrides, data
 * directories, budgets), from another initial tank pressure. */
typedef struct {
    const ah_script_opts *opts;
    const char *path;
    int index;
} rerun_ctx;

static ah_status test_rerun(void *ud, double p, ah_sim_summary *out)
{
    const rerun_ctx *c = ud;
    char err[1024];
    ah_script *R;
    ah_status rc = ah_script_new(&R, c->opts, err, sizeof err);
    if (rc) return rc;
    ah_script_test_module(R);
    ah_scenario sc;
    rc = ah_script_load_scenario_at(R, c->path, c->index, &sc, err, sizeof err);
    if (!rc) {
        sc.config.tank_pressure = p;
        rc = ah_script_simulate(R, &sc, NULL, NULL, out, err, sizeof err);
        ah_scenario_free(R, &sc);
    }
    ah_script_free(R);
    return rc;
}

typedef struct {
    ah_sim_summary *sum;
    const ah_sim_config *cfg; /* the run's: its initial tank pressure and the tank's limits */
    rerun_ctx rr;
    int done; /* the figure is final: reruns made, or none needed */
    int late; /* a check function's reading made the reruns */
} correction;

/* The corrected fuel energy, as `run` gives it: a run without a tank or a charge-sustaining
 * one is its own; the others take the reruns, made only with `full` (and the options to make
 * them with), else it stays NaN (null) for now. */
static void correct_fuel(correction *c, int full)
{
    if (c->done) return;
    ah_rerun_fn rerun = full && c->rr.opts ? test_rerun : NULL;
    ah_j1711_correct(c->sum, c->cfg->tank_pressure, c->cfg->tank.min_pressure,
                     c->cfg->tank.max_pressure, rerun, &c->rr);
    c->done = rerun || !c->sum->has_tank || c->sum->charge_sustaining;
}

#define CORRECTED_KEY "corrected_fuel_energy_J"
#define LATE_MT "airhybrid.late_correction"

/* The box a check function's summary reaches its correction through; emptied when the
 * expectations are done (a finaliser may still read the summary). */
typedef struct {
    correction *c;
} late_box;

/* summary's __index: a check function that reads corrected_fuel_energy_J before the figure is
 * final makes the reruns then, once (they count against its time budget); any other missing
 * field is nil.  (upvalue 1: the late_box) */
static int late_index(lua_State *L)
{
    late_box *b = lua_touserdata(L, lua_upvalueindex(1));
    if (!b->c || lua_type(L, 2) != LUA_TSTRING || strcmp(lua_tostring(L, 2), CORRECTED_KEY) != 0)
        return 0;
    if (!b->c->done) {
        correct_fuel(b->c, 1);
        b->c->late = 1;
    }
    if (!isfinite(b->c->sum->corrected_fuel_energy)) return 0;
    lua_pushnumber(L, b->c->sum->corrected_fuel_energy);
    lua_pushvalue(L, 2);
    lua_pushvalue(L, -2);
    lua_rawset(L, 1); /* summary[key] = value: the next reading finds it */
    return 1;
}

/* Gives the summary table at the top the late correction, when its figure is not final. */
static int push_late(lua_State *L, correction *c)
{
    if (!c || c->done) return LUA_NOREF;
    late_box *b = lua_newuserdatauv(L, sizeof *b, 0);
    b->c = c;
    lua_pushvalue(L, -1);
    int ref = luaL_ref(L, LUA_REGISTRYINDEX); /* kept until the box is emptied */
    lua_createtable(L, 0, 1);
    lua_insert(L, -2);
    lua_pushcclosure(L, late_index, 1);
    lua_setfield(L, -2, "__index");
    lua_setmetatable(L, -2); /* stack now: ..., summary */
    return ref;
}

static void empty_late(lua_State *L, int ref)
{
    if (ref == LUA_NOREF) return;
    lua_rawgeti(L, LUA_REGISTRYINDEX, ref);
    late_box *b = lua_touserdata(L, -1);
    if (b) b->c = NULL;
    lua_pop(L, 1);
    luaL_unref(L, LUA_REGISTRYINDEX, ref);
}

/* ---- run: the expectations --------------------------------------------------------------- */

typedef struct {
    test_args *a;
    const json_t *summary;
    const json_t *others;
    int plan_idx, series_idx; /* in the called function's own frame */
    correction *corr;         /* for the summary's late correction */
    int late_ref;             /* its box, LUA_NOREF when none */
} eval_args;

/* others[raw] for every compare path of the plan: {summary = ...} or {error = "..."} */
static void push_others(lua_State *L, const eval_args *e)
{
    lua_newtable(L);
    int ot = lua_gettop(L);
    lua_getfield(L, e->plan_idx, "deps");
    int dt = lua_gettop(L);
    for (lua_Integer k = 1; lua_rawgeti(L, dt, k) == LUA_TSTRING; k++) {
        const char *raw = lua_tostring(L, -1);
        char resolved[PATH_MAX], why[PATH_MAX + 256];
        lua_createtable(L, 0, 1);
        if (resolve_dep(ah_script_of(L), e->a->path, raw, resolved, why, sizeof why) != 0) {
            lua_pushstring(L, why);
            lua_setfield(L, -2, "error");
        } else {
            const json_t *o = e->others ? json_object_get(e->others, resolved) : NULL;
            const json_t *s = o ? json_object_get(o, "summary") : NULL;
            const json_t *er = o ? json_object_get(o, "error") : NULL;
            if (s) {
                ah_lua_push_json(L, s);
                lua_setfield(L, -2, "summary");
            } else {
                lua_pushstring(L, er && json_is_string(er) ? json_string_value(er)
                                                           : "no result was passed to it");
                lua_setfield(L, -2, "error");
            }
        }
        lua_setfield(L, ot, raw);
        lua_pop(L, 1);
    }
    lua_pop(L, 2); /* nil, deps; stack now: ..., others */
}

/* (eval_args, plan, series) -> the results list of expect.evaluate */
static int run_eval_protected(lua_State *L)
{
    eval_args *e = lua_touserdata(L, 1);
    push_expect_module(L);
    lua_getfield(L, -1, "evaluate");
    lua_pushvalue(L, e->plan_idx);
    lua_createtable(L, 0, 4); /* ctx */
    ah_lua_push_json(L, e->summary);
    e->late_ref = push_late(L, e->corr);
    lua_setfield(L, -2, "summary");
    push_cycle_stats(L, &e->a->sc->trace, &e->a->sc->config.vehicle);
    lua_setfield(L, -2, "cycle");
    lua_pushvalue(L, e->series_idx);
    lua_setfield(L, -2, "series");
    push_others(L, e);
    lua_setfield(L, -2, "others");
    lua_call(L, 2, 1);
    return 1;
}

/* results (a Lua list of plain tables of strings) -> JSON */
static json_t *results_json(lua_State *L, int t)
{
    json_t *arr = json_array();
    for (lua_Integer i = 1; lua_rawgeti(L, t, i) == LUA_TTABLE; i++) {
        int r = lua_gettop(L);
        json_t *o = json_object();
        set_opt(o, "name", json_field_string(L, r, "name"));
        set_opt(o, "status", json_field_string(L, r, "status"));
        set_opt(o, "text", json_field_string(L, r, "text"));
        set_opt(o, "detail", json_field_string(L, r, "detail"));
        json_array_append_new(arr, o);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    return arr;
}

/* A result of its own for a run that did not follow its trace: no result for any expectation,
 * unless the scenario says it means it (expect_trace_misses = true). */
static void add_trace_result(json_t *results, const ah_sim_summary *sum)
{
    char w[512];
    if (sum->trace_followed || sum->trace_misses_expected || !results ||
        !ah_sim_warning(sum, 0, w, sizeof w))
        return;
    json_t *r = json_object();
    char text[640];
    snprintf(text, sizeof text,
             "trace_followed = false: %s (a scenario that means it sets "
             "expect_trace_misses = true)",
             w);
    json_object_set_new(r, "name", json_string("trace_followed"));
    json_object_set_new(r, "status", json_string("fail"));
    json_object_set_new(r, "text", json_string(text));
    json_array_append_new(results, r);
}

/* The run's warnings (ah_sim_warning), as `airhybrid run` prints them; a trace not followed
 * is left out where the expectations were checked: it is a failure of its own there. */
static json_t *warnings_json(const ah_sim_summary *sum, int evaluated)
{
    json_t *arr = json_array();
    char w[512];
    int trace_failed = evaluated && !sum->trace_followed && !sum->trace_misses_expected;
    for (int k = trace_failed ? 1 : 0; arr && ah_sim_warning(sum, k, w, sizeof w); k++)
        json_array_append_new(arr, json_string(w));
    return arr;
}

/* The expectations (the plan at top + 2, the series at top + 3) checked against *sj: the
 * results into o; *sj rebuilt when a check function's reading corrected the fuel. */
static ah_status evaluate(ah_script *S, test_args *a, int top, const ah_test_job *jb,
                          correction *corr, json_t **sj, json_t *o, char *err, size_t errsz)
{
    lua_State *L = S->L;
    eval_args e = {a, *sj, jb->others, 2, 3, corr, LUA_NOREF};
    int base = lua_gettop(L);
    lua_pushcfunction(L, ah_lua_msgh);
    lua_pushcfunction(L, run_eval_protected);
    lua_pushlightuserdata(L, &e);
    lua_pushvalue(L, top + 2);
    lua_pushvalue(L, top + 3);
    char why[4096];
    ah_status st = protected_call(S, 3, 1, base + 1, why, sizeof why);
    empty_late(L, e.late_ref);
    if (st != AH_OK) return ah_errf(st, err, errsz, "checking the expectations failed: %s", why);
    json_t *results = results_json(L, lua_gettop(L));
    add_trace_result(results, corr->sum);
    json_object_set_new(o, "results", results);
    if (corr->late) {
        json_t *again = ah_summary_json(corr->sum, a->sc->name);
        if (!again) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory building the summary");
        json_decref(*sj);
        *sj = again;
    }
    return AH_OK;
}

/* Runs the loaded scenario (the series at top + 3 collecting its rows when there), then the
 * corrected fuel energy as far as the plan (top + 2) or the job asks; *sj its summary. */
static ah_status simulate(ah_script *S, test_args *a, int top, const ah_test_job *jb,
                          correction *corr, json_t **sj, char *err, size_t errsz)
{
    lua_State *L = S->L;
    series_box *box = lua_isuserdata(L, top + 3) ? lua_touserdata(L, top + 3) : NULL;
    ah_status st = ah_script_simulate(S, a->sc, box ? series_append : NULL, box, corr->sum, err,
                                      errsz);
    if (st != AH_OK && box && box->overflow)
        st = ah_errf(AH_ERR_NOMEM, err, errsz,
                     "the time series of %zu steps (for the expectations' predicates) does not "
                     "fit in the memory ceiling of %zu MiB (--memory-limit MIB changes it)",
                     box->n, S->mem_limit >> 20);
    if (st != AH_OK) return st;
    int needs = 0;
    if (lua_istable(L, top + 2)) {
        lua_getfield(L, top + 2, "needs_corrected");
        needs = lua_toboolean(L, -1);
        lua_pop(L, 1);
    }
    correct_fuel(corr, needs || jb->correct);
    *sj = ah_summary_json(corr->sum, a->sc->name);
    if (!*sj) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory building the summary");
    return AH_OK;
}

ah_status ah_script_test_run(ah_script *S, const ah_test_job *jb, json_t **out, char *err,
                             size_t errsz)
{
    lua_State *L = S->L;
    *out = NULL;
    open_testing(L);
    add_dir_root(S, jb->path);
    json_t *kinds = empty_summary_json();
    if (!kinds) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory");
    ah_scenario sc;
    memset(&sc, 0, sizeof sc);
    sc.table_ref = sc.strategy_ref = sc.strategy_obj = LUA_NOREF;
    snprintf(sc.path, sizeof sc.path, "%s", jb->path);
    test_args a = {jb->path, kinds, jb->index, jb->evaluate, &sc, 0};
    int top = lua_gettop(L);
    lua_pushcfunction(L, ah_lua_msgh);
    lua_pushcfunction(L, run_load_protected);
    lua_pushlightuserdata(L, &a);
    ah_status st = protected_call(S, 1, 4, top + 1, err, errsz);
    json_decref(kinds);
    json_t *o = json_object();
    if (sc.name[0]) json_object_set_new(o, "name", json_string(sc.name));
    *out = o;
    if (st != AH_OK) {
        if (a.loaded_sc) ah_scenario_free(S, &sc);
        lua_settop(L, top);
        return st;
    }
    /* top+1: msgh, +2: plan, +3: series, +4: name, +5: skip reason */
    if (lua_type(L, top + 5) == LUA_TSTRING) {
        json_object_set_new(o, "skip", json_string(lua_tostring(L, top + 5)));
        lua_settop(L, top);
        return AH_OK;
    }
    ah_sim_summary sum;
    correction corr = {&sum, &sc.config, {jb->opts, jb->path, jb->index}, 0, 0};
    json_t *sj = NULL;
    st = simulate(S, &a, top, jb, &corr, &sj, err, errsz);
    if (st == AH_OK && jb->evaluate) st = evaluate(S, &a, top, jb, &corr, &sj, o, err, errsz);
    if (st == AH_OK) {
        json_object_set_new(o, "summary", sj);
        json_object_set_new(o, "warnings", warnings_json(&sum, jb->evaluate));
    } else {
        json_decref(sj);
    }
    ah_scenario_free(S, &sc);
    lua_settop(L, top);
    return st;
}
