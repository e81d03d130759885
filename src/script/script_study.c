/* script_study.c — design-study files: the table validated key by key (a "did you mean" on
 * every key, messages naming the file and the key path), turned into an ah_study; the derived
 * factors and the output functions evaluated per point in the worker's own state
 * (script_study.h, docs/studies.md). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report.h"
#include "script_internal.h"
#include "script_study.h"
#include "text.h"

/* ---- messages ---------------------------------------------------------------------------- */

/* dst = src cut to dsz - 1 bytes: names are shorter fields than the paths they default to. */
static void copy_text(char *dst, size_t dsz, const char *src)
{
    size_t n = strlen(src);
    if (n >= dsz) n = dsz - 1;
    memmove(dst, src, n);
    dst[n] = '\0';
}

static int study_error(lua_State *L, const ah_study *st, const char *key, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return luaL_error(L, "%s: %s%s%s", st->path, key, key[0] ? ": " : "", msg);
}

/* Refuses a key of the table at t that is not in known, with a "did you mean". */
static void check_keys(lua_State *L, const ah_study *st, int t, const char *where,
                       const char *const *known)
{
    t = lua_absindex(L, t);
    lua_pushnil(L);
    while (lua_next(L, t)) {
        lua_pop(L, 1);
        if (lua_type(L, -1) != LUA_TSTRING) {
            char d[120];
            study_error(L, st, where, "%s is not a key name (the keys are names: %s, ...)",
                        ah_lua_describe(L, -1, d, sizeof d), known[0]);
        }
        const char *k = lua_tostring(L, -1);
        const char *best = NULL;
        size_t bd = SIZE_MAX;
        int ok = 0;
        char list[512] = "";
        for (const char *const *n = known; *n; n++) {
            if (strcmp(k, *n) == 0) ok = 1;
            size_t d = ah_edit_distance(k, *n);
            if (d < bd) bd = d, best = *n;
            if (list[0]) strncat(list, ", ", sizeof list - strlen(list) - 1);
            strncat(list, *n, sizeof list - strlen(list) - 1);
        }
        if (ok) continue;
        if (best && bd <= 3 && bd < strlen(k))
            study_error(L, st, where, "unknown key '%s' (did you mean '%s'?)", k, best);
        study_error(L, st, where, "unknown key '%s'; the keys are: %s", k, list);
    }
}

/* A list (keys 1..n, nothing else) at t: its length, or an error. */
static size_t list_length(lua_State *L, const ah_study *st, int t, const char *where,
                          size_t max)
{
    t = lua_absindex(L, t);
    size_t n = (size_t)lua_rawlen(L, t), count = 0;
    lua_pushnil(L);
    while (lua_next(L, t)) {
        lua_pop(L, 1);
        count++;
        if (!lua_isinteger(L, -1) || lua_tointeger(L, -1) < 1 ||
            (size_t)lua_tointeger(L, -1) > n)
            study_error(L, st, where, "must be a list {a, b, ...} with no other keys");
    }
    if (count != n) study_error(L, st, where, "must be a list {a, b, ...} with no holes");
    if (n > max) study_error(L, st, where, "has %zu entries: at most %zu are allowed", n, max);
    return n;
}

static char *dup(const char *s)
{
    char *c = malloc(strlen(s) + 1);
    if (c) strcpy(c, s);
    return c;
}

/* The value at idx as override text: numbers in shortest exact form, booleans, strings (quoted
 * when they would otherwise read as a number or a boolean).  NULL if it is none of those. */
static char *value_text(lua_State *L, int idx)
{
    char buf[64];
    int ty = lua_type(L, idx);
    if (ty == LUA_TNUMBER) {
        double v = lua_tonumber(L, idx);
        if (!isfinite(v)) return NULL;
        ah_format_number(v, buf, sizeof buf);
        return dup(buf);
    }
    if (ty == LUA_TBOOLEAN) return dup(lua_toboolean(L, idx) ? "true" : "false");
    if (ty != LUA_TSTRING) return NULL;
    size_t len;
    const char *s = lua_tolstring(L, idx, &len);
    if (strlen(s) != len || !ah_utf8_valid(s, len)) return NULL; /* it ends up in figures */
    ah_override_value v;
    ah_override_value_parse(s, &v);
    if (v.kind == AH_VALUE_STRING && v.len == len) return dup(s);
    char *c = malloc(len + 3);
    if (c) snprintf(c, len + 3, "'%s'", s);
    return c;
}

/* ---- loading ----------------------------------------------------------------------------- */

/* The name a file gives (out: AH_STUDY_NAME_MAX bytes): its base name, cut to
 * AH_STUDY_NAME_MAX - 1 characters, then without ".lua".  The cut is written out, not left
 * to snprintf, which gcc -O3 rightly flags as a silent truncation (-Wformat-truncation). */
static void name_from(char *out, const char *text)
{
    const char *b = strrchr(text, '/');
    const char *base = b ? b + 1 : text;
    size_t n = strlen(base);
    if (n > AH_STUDY_NAME_MAX - 1) n = AH_STUDY_NAME_MAX - 1;
    memcpy(out, base, n);
    out[n] = '\0';
    char *dot = strrchr(out, '.');
    if (dot && strcmp(dot, ".lua") == 0) *dot = '\0';
}

static void get_name(lua_State *L, const ah_study *st, int t, const char *key, const char *where,
                     char *out)
{
    lua_getfield(L, t, key);
    if (!lua_isnil(L, -1)) {
        size_t len;
        const char *s = lua_type(L, -1) == LUA_TSTRING ? lua_tolstring(L, -1, &len) : NULL;
        if (!s || len == 0 || len >= AH_STUDY_NAME_MAX || strpbrk(s, ",\"\n\r") ||
            !ah_utf8_valid(s, len))
            study_error(L, st, where,
                        "%s must be a name of 1 to %d bytes of UTF-8 text without commas, "
                        "quotes or line breaks",
                        key, AH_STUDY_NAME_MAX - 1);
        snprintf(out, AH_STUDY_NAME_MAX, "%s", s);
    }
    lua_pop(L, 1);
}

static void load_scenarios(lua_State *L, ah_study *st, int t)
{
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", st->path);
    char *slash = strrchr(dir, '/');
    if (slash) slash[1] = '\0';
    else dir[0] = '\0';
    lua_getfield(L, t, "scenarios");
    if (lua_isnil(L, -1))
        study_error(L, st, "scenarios", "is missing: the base scenario file(s), relative to the "
                                        "study's directory");
    if (lua_type(L, -1) == LUA_TSTRING) {
        lua_createtable(L, 1, 0);
        lua_insert(L, -2);
        lua_rawseti(L, -2, 1);
    }
    if (!lua_istable(L, -1))
        study_error(L, st, "scenarios", "must be a file name or a list of them");
    size_t n = list_length(L, st, -1, "scenarios", AH_STUDY_MAX_SCENARIOS);
    if (n == 0) study_error(L, st, "scenarios", "is empty: name at least one scenario file");
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, -1, (lua_Integer)i + 1);
        char where[64];
        snprintf(where, sizeof where, "scenarios[%zu]", i + 1);
        if (lua_type(L, -1) != LUA_TSTRING)
            study_error(L, st, where, "must be the path of a scenario file");
        const char *p = lua_tostring(L, -1);
        if (p[0] == '/') snprintf(st->scenario_path[i], sizeof st->scenario_path[i], "%s", p);
        else
            snprintf(st->scenario_path[i], sizeof st->scenario_path[i], "%s%s", dir, p);
        /* a base scenario that cannot be read fails every point alike: said here, once, read
         * as a point reads it (its directory readable, as ah_script_load_scenario makes it) */
        char sdir[4096], *buf, resolved[PATH_MAX], rerr[PATH_MAX + 512];
        size_t len;
        snprintf(sdir, sizeof sdir, "%s", st->scenario_path[i]);
        char *cut = strrchr(sdir, '/');
        if (cut) *cut = '\0';
        else snprintf(sdir, sizeof sdir, ".");
        ah_script_add_root(ah_script_of(L), sdir);
        if (ah_script_read(ah_script_of(L), st->scenario_path[i], &buf, &len, resolved, rerr,
                           sizeof rerr))
            study_error(L, st, where, "%s", rerr);
        free(buf);
        name_from(st->scenario_name[i], p);
        for (size_t j = 0; j < i; j++)
            if (strcmp(st->scenario_name[j], st->scenario_name[i]) == 0)
                study_error(L, st, where, "'%s' appears twice (scenarios are named by their "
                                          "file name)",
                            st->scenario_name[i]);
        lua_pop(L, 1);
    }
    st->n_scenarios = n;
    lua_pop(L, 1);
}

/* A column name (factor or output) that is already taken: the error names the other. */
static void check_name_free(lua_State *L, const ah_study *st, const char *where, const char *name,
                            size_t n_factors, size_t n_outputs, const char *hint)
{
    for (size_t j = 0; j < n_factors; j++)
        if (strcmp(st->factors[j].name, name) == 0)
            study_error(L, st, where, "the name '%s' is taken by factors[%zu]%s", name, j + 1,
                        hint);
    for (size_t j = 0; j < n_outputs; j++)
        if (strcmp(st->outputs[j].name, name) == 0)
            study_error(L, st, where, "the name '%s' is taken by outputs[%zu]%s", name, j + 1,
                        hint);
}

static void load_factor(lua_State *L, ah_study *st, int t, size_t i)
{
    static const char *const known[] = {"path", "name", "levels", "range", "log", "base",
                                        "value", NULL};
    char where[64];
    snprintf(where, sizeof where, "factors[%zu]", i + 1);
    if (!lua_istable(L, t))
        study_error(L, st, where, "must be a table {path = ..., levels = {...}} (or range, "
                                  "or value = function(point))");
    check_keys(L, st, t, where, known);
    ah_study_factor *f = &st->factors[i];
    lua_getfield(L, t, "path");
    char err[512];
    if (lua_type(L, -1) != LUA_TSTRING)
        study_error(L, st, where, "path must be a scenario field's path (tank.volume, "
                                  "strategy.fill_target, cycle)");
    char probe[200];
    snprintf(probe, sizeof probe, "%s=0", lua_tostring(L, -1));
    if (strlen(lua_tostring(L, -1)) >= sizeof f->path || ah_override_check(probe, err, sizeof err))
        study_error(L, st, where, "path = '%s' is not a field path (tank.volume, "
                                  "vehicle.gear_ratios[2], strategy.fill_target)",
                    lua_tostring(L, -1));
    snprintf(f->path, sizeof f->path, "%s", lua_tostring(L, -1));
    lua_pop(L, 1);
    copy_text(f->name, sizeof f->name, f->path);
    get_name(L, st, t, "name", where, f->name);
    int has_levels = lua_getfield(L, t, "levels") != LUA_TNIL;
    int has_range = lua_getfield(L, t, "range") != LUA_TNIL;
    int has_fn = lua_getfield(L, t, "value") != LUA_TNIL;
    int lv = lua_absindex(L, -3), rg = lv + 1, fn = lv + 2;
    if (has_levels + has_range + has_fn == 0) {
        /* the values come from a list design's points (load_design checks the design) */
        f->kind = AH_FACTOR_LEVELS;
        lua_settop(L, lv - 1);
        has_levels = -1;
    } else if (has_levels + has_range + has_fn != 1)
        study_error(L, st, where, "%s (%s) needs exactly one of levels = {...}, range = {lo, "
                                  "hi} or value = function(point)",
                    f->name, has_levels + has_range + has_fn ? "more than one is given"
                                                             : "none is given");
    if (has_levels < 0) {
    } else if (has_levels) {
        f->kind = AH_FACTOR_LEVELS;
        if (!lua_istable(L, lv)) study_error(L, st, where, "levels must be a list of values");
        char w2[80];
        snprintf(w2, sizeof w2, "%s.levels", where);
        size_t n = list_length(L, st, lv, w2, AH_STUDY_MAX_LEVELS);
        if (n == 0) study_error(L, st, w2, "is empty: give at least one value");
        f->levels = calloc(n, sizeof *f->levels);
        if (!f->levels) luaL_error(L, "out of memory");
        f->n_levels = n;
        for (size_t k = 0; k < n; k++) {
            lua_rawgeti(L, lv, (lua_Integer)k + 1);
            f->levels[k] = value_text(L, -1);
            if (!f->levels[k]) {
                char d[120];
                study_error(L, st, w2, "[%zu] = %s: a level is a finite number, a string (UTF-8) "
                                       "or a boolean",
                            k + 1, ah_lua_describe(L, -1, d, sizeof d));
            }
            lua_pop(L, 1);
        }
    } else if (has_range) {
        f->kind = AH_FACTOR_RANGE;
        if (!lua_istable(L, rg) || lua_rawlen(L, rg) != 2)
            study_error(L, st, where, "range must be {lo, hi}, two numbers");
        lua_rawgeti(L, rg, 1);
        lua_rawgeti(L, rg, 2);
        if (lua_type(L, -2) != LUA_TNUMBER || lua_type(L, -1) != LUA_TNUMBER)
            study_error(L, st, where, "range must be {lo, hi}, two numbers");
        f->lo = lua_tonumber(L, -2);
        f->hi = lua_tonumber(L, -1);
        lua_pop(L, 2);
        if (!isfinite(f->lo) || !isfinite(f->hi) || !(f->lo < f->hi))
            study_error(L, st, where, "range = {%g, %g}: lo < hi, both finite", f->lo, f->hi);
    } else {
        f->kind = AH_FACTOR_DERIVED;
        if (!lua_isfunction(L, fn))
            study_error(L, st, where, "value must be a function(point) -> value");
        lua_pushvalue(L, fn);
        f->fn_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    }
    lua_settop(L, lv - 1);
    lua_getfield(L, t, "log");
    if (!lua_isnil(L, -1)) {
        if (!lua_isboolean(L, -1)) study_error(L, st, where, "log must be true or false");
        f->log_scale = lua_toboolean(L, -1);
        if (f->log_scale && (f->kind != AH_FACTOR_RANGE || !(f->lo > 0)))
            study_error(L, st, where, "log = true needs a range of positive numbers");
    }
    lua_pop(L, 1);
    lua_getfield(L, t, "base");
    if (!lua_isnil(L, -1)) {
        f->base = value_text(L, -1);
        if (!f->base) study_error(L, st, where, "base must be a number, a string or a boolean");
    }
    lua_pop(L, 1);
    check_name_free(L, st, where, f->name, i, 0, " (give name = ...)");
}

/* The factors against the design kind (named kind): ranges only for a latin hypercube,
 * levels or a value function unless a list design gives the values, a base value for each
 * levels factor of a one_at_a_time design. */
static void check_design_factors(lua_State *L, ah_study *st, const char *kind)
{
    for (size_t i = 0; i < st->n_factors; i++) {
        const ah_study_factor *f = &st->factors[i];
        char where[64];
        snprintf(where, sizeof where, "factors[%zu]", i + 1);
        if (f->kind == AH_FACTOR_RANGE && st->design != AH_DESIGN_LATIN_HYPERCUBE)
            study_error(L, st, where, "%s has a range: only a latin_hypercube design samples "
                                      "ranges (give levels = {...} for a %s design)",
                        f->name, kind);
        if (st->design != AH_DESIGN_LIST && f->kind == AH_FACTOR_LEVELS && !f->n_levels)
            study_error(L, st, where, "%s needs exactly one of levels = {...}, range = {lo, hi} "
                                      "or value = function(point) (only a list design gives "
                                      "the values in its points)",
                        f->name);
        if (st->design == AH_DESIGN_LIST && f->kind != AH_FACTOR_DERIVED && f->n_levels)
            study_error(L, st, where, "%s has levels: in a list design the points give the "
                                      "values (leave levels out)",
                        f->name);
        if (st->design == AH_DESIGN_ONE_AT_A_TIME && f->kind == AH_FACTOR_LEVELS && !f->base)
            study_error(L, st, where, "%s needs base = VALUE in a one_at_a_time design (the "
                                      "value it keeps while the others vary)",
                        f->name);
    }
}

/* A list design's points (the table design at stack index d): each a table giving every
 * factor that is not derived a value, kept as text in st->list.  The stack as it was. */
static void load_list_points(lua_State *L, ah_study *st, int d)
{
    lua_getfield(L, d, "points");
    int pt = lua_gettop(L);
    if (!lua_istable(L, pt)) study_error(L, st, "design.points", "must be a list of points");
    size_t n = list_length(L, st, pt, "design.points", AH_STUDY_MAX_POINTS);
    st->n_list = n;
    st->list = calloc(n * (st->n_factors ? st->n_factors : 1), sizeof *st->list);
    if (!st->list) luaL_error(L, "out of memory");
    const char *names[AH_STUDY_MAX_FACTORS + 1];
    size_t nn = 0;
    for (size_t i = 0; i < st->n_factors; i++)
        if (st->factors[i].kind != AH_FACTOR_DERIVED) names[nn++] = st->factors[i].name;
    names[nn] = NULL;
    for (size_t p = 0; p < n; p++) {
        char where[64];
        snprintf(where, sizeof where, "design.points[%zu]", p + 1);
        lua_rawgeti(L, pt, (lua_Integer)p + 1);
        if (!lua_istable(L, -1)) study_error(L, st, where, "must be a table {name = value}");
        check_keys(L, st, -1, where, names);
        for (size_t i = 0; i < st->n_factors; i++) {
            if (st->factors[i].kind == AH_FACTOR_DERIVED) continue;
            lua_getfield(L, -1, st->factors[i].name);
            char *v = value_text(L, -1);
            if (!v)
                study_error(L, st, where, "%s is %s: every point gives every factor a "
                                          "number, a string or a boolean",
                            st->factors[i].name,
                            lua_isnil(L, -1) ? "missing" : "not a number, string or boolean");
            st->list[p * st->n_factors + i] = v;
            lua_pop(L, 1);
        }
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

static void load_design(lua_State *L, ah_study *st, int t)
{
    static const char *const kinds[] = {"factorial", "list", "latin_hypercube", "one_at_a_time",
                                        NULL};
    static const char *const known[] = {"kind", "points", "seed", NULL};
    lua_getfield(L, t, "design");
    int d = lua_gettop(L);
    const char *kind = NULL;
    if (lua_isnil(L, d)) kind = "factorial";
    else if (lua_type(L, d) == LUA_TSTRING) kind = lua_tostring(L, d);
    else if (lua_istable(L, d)) {
        check_keys(L, st, d, "design", known);
        lua_getfield(L, d, "kind");
        kind = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : NULL;
        if (!kind) study_error(L, st, "design", "kind must be one of factorial, list, "
                                                "latin_hypercube, one_at_a_time");
    } else {
        study_error(L, st, "design", "must be a kind (\"factorial\", \"one_at_a_time\") or a "
                                     "table {kind = ..., points = ..., seed = ...}");
    }
    int k = -1;
    const char *best = NULL;
    size_t bd = SIZE_MAX;
    for (int i = 0; kinds[i]; i++) {
        if (strcmp(kind, kinds[i]) == 0) k = i;
        size_t dd = ah_edit_distance(kind, kinds[i]);
        if (dd < bd) bd = dd, best = kinds[i];
    }
    if (k < 0) {
        if (bd <= 3) study_error(L, st, "design", "unknown kind '%s' (did you mean '%s'?)", kind,
                                 best);
        study_error(L, st, "design", "unknown kind '%s': factorial, list, latin_hypercube or "
                                     "one_at_a_time",
                    kind);
    }
    st->design = (ah_design_kind)k;
    int has_points = 0;
    if (lua_istable(L, d)) {
        lua_getfield(L, d, "points");
        has_points = !lua_isnil(L, -1);
        lua_pop(L, 1);
    }
    check_design_factors(L, st, kinds[k]);
    if (st->design == AH_DESIGN_LATIN_HYPERCUBE) {
        lua_getfield(L, d, "points");
        if (!lua_isinteger(L, -1) || lua_tointeger(L, -1) < 1 ||
            lua_tointeger(L, -1) > AH_STUDY_MAX_POINTS)
            study_error(L, st, "design", "points must be a whole number of samples from 1 to "
                                         "%d for a latin_hypercube",
                        AH_STUDY_MAX_POINTS);
        st->lhs_points = (size_t)lua_tointeger(L, -1);
        lua_getfield(L, d, "seed");
        if (!lua_isinteger(L, -1) || lua_tointeger(L, -1) < 0)
            study_error(L, st, "design", "seed must be a whole number >= 0 (the same seed gives "
                                         "the same points on every machine)");
        st->seed = (uint64_t)lua_tointeger(L, -1);
        lua_pop(L, 2);
    } else if (st->design == AH_DESIGN_LIST) {
        if (!has_points)
            study_error(L, st, "design", "a list design needs points = { {name = value, ...}, "
                                         "... }");
        load_list_points(L, st, d);
    } else if (has_points) {
        study_error(L, st, "design", "points is for a list or latin_hypercube design, not %s",
                    kinds[k]);
    }
    lua_settop(L, d - 1);
}

/* The value of the summary JSON j at field (dotted: "time_in_mode_s.motor"), or NULL. */
static const json_t *summary_get(const json_t *j, const char *field)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", field);
    for (char *s = buf, *dot; j; s = dot + 1) {
        dot = strchr(s, '.');
        if (dot) *dot = '\0';
        j = json_is_object(j) ? json_object_get(j, s) : NULL;
        if (!dot) break;
    }
    return j;
}

/* Every leaf of the summary by its dotted name, in order: the list of the fields and the
 * closest to a misspelt one, from one walk. */
typedef struct {
    const char *want; /* the name looked for */
    size_t best_d;
    char best[128];
    char list[4096];
} field_walk;

static void walk_fields(const json_t *j, const char *prefix, field_walk *w)
{
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)j, k, v) {
        char full[128];
        snprintf(full, sizeof full, "%s%s", prefix, k);
        if (json_is_object(v)) {
            char p[160];
            snprintf(p, sizeof p, "%s.", full);
            walk_fields(v, p, w);
            continue;
        }
        if (w->list[0]) strncat(w->list, ", ", sizeof w->list - strlen(w->list) - 1);
        strncat(w->list, full, sizeof w->list - strlen(w->list) - 1);
        size_t d = ah_edit_distance(w->want, full);
        if (d < w->best_d) {
            w->best_d = d;
            snprintf(w->best, sizeof w->best, "%s", full);
        }
    }
}


json_t *ah_study_summary_json(const ah_study *st, const ah_sim_summary *sum,
                              const ah_dp_outcome *dp, const char *name)
{
    json_t *j = ah_summary_json(sum, name);
    if (!j || !(st->runs & AH_RUN_OPTIMUM)) return j;
    json_t *o = json_object();
    if (!o) {
        json_decref(j);
        return NULL;
    }
    double pred = dp ? dp->predicted_fuel_energy : NAN;
    json_object_set_new(o, "predicted_fuel_energy_J", dp ? json_real(pred) : json_null());
    /* (replay - prediction) / prediction: the interpolation error of the grid (docs/model.md
     * section 9 quotes 0.01-0.3 %) */
    json_object_set_new(o, "replay_difference",
                        dp && pred > 0 ? json_real((sum->fuel_energy - pred) / pred)
                                       : json_null());
    json_object_set_new(o, "replay_guarded_steps", dp ? json_integer(dp->guarded_steps)
                                                      : json_null());
    json_object_set_new(o, "grid_levels", dp ? json_integer(dp->levels) : json_null());
    json_object_set_new(j, "optimum", o);
    return j;
}

static void load_outputs(lua_State *L, ah_study *st, int t)
{
    static const char *const known[] = {"name", "field", "value", NULL};
    lua_getfield(L, t, "outputs");
    int o = lua_gettop(L);
    if (lua_isnil(L, o))
        study_error(L, st, "outputs", "is missing: the summary fields (fuel_energy_J, ...) or "
                                      "functions of the summary each row gets");
    if (!lua_istable(L, o)) study_error(L, st, "outputs", "must be a list");
    size_t n = list_length(L, st, o, "outputs", AH_STUDY_MAX_OUTPUTS);
    if (n == 0) study_error(L, st, "outputs", "is empty: name at least one output");
    ah_sim_summary empty;
    memset(&empty, 0, sizeof empty);
    ah_dp_outcome none;
    memset(&none, 0, sizeof none);
    json_t *sj = ah_study_summary_json(st, &empty, &none, "x");
    for (size_t i = 0; i < n; i++) {
        ah_study_output *out = &st->outputs[i];
        out->fn_ref = LUA_NOREF;
        char where[64];
        snprintf(where, sizeof where, "outputs[%zu]", i + 1);
        lua_rawgeti(L, o, (lua_Integer)i + 1);
        if (lua_type(L, -1) == LUA_TSTRING) {
            snprintf(out->field, sizeof out->field, "%s", lua_tostring(L, -1));
            copy_text(out->name, sizeof out->name, out->field);
        } else if (lua_istable(L, -1)) {
            check_keys(L, st, -1, where, known);
            get_name(L, st, lua_gettop(L), "name", where, out->name);
            lua_getfield(L, -1, "field");
            if (lua_type(L, -1) == LUA_TSTRING)
                snprintf(out->field, sizeof out->field, "%s", lua_tostring(L, -1));
            lua_pop(L, 1);
            lua_getfield(L, -1, "value");
            if (lua_isfunction(L, -1)) out->fn_ref = luaL_ref(L, LUA_REGISTRYINDEX);
            else lua_pop(L, 1);
            if ((out->field[0] != 0) == (out->fn_ref != LUA_NOREF))
                study_error(L, st, where, "needs field = \"summary_field\" or value = "
                                          "function(summary, point), one of them");
            if (!out->name[0]) {
                if (out->fn_ref != LUA_NOREF)
                    study_error(L, st, where, "a function output needs a name");
                copy_text(out->name, sizeof out->name, out->field);
            }
        } else {
            study_error(L, st, where, "must be a summary field name or {name = ..., value = "
                                      "function(summary, point)}");
        }
        lua_pop(L, 1);
        if (out->field[0] && sj && !summary_get(sj, out->field)) {
            field_walk w;
            memset(&w, 0, sizeof w);
            w.want = out->field;
            w.best_d = SIZE_MAX;
            walk_fields(sj, "", &w);
            json_decref(sj);
            if (w.best_d <= 3 && w.best_d < strlen(out->field))
                study_error(L, st, where, "'%s' is not a summary field (did you mean '%s'?)",
                            out->field, w.best);
            study_error(L, st, where, "'%s' is not a summary field; the fields are: %s",
                        out->field, w.list);
        }
        /* a column named after its field: the field's whole name must fit (a cut name would
         * pass for another column); a name given was checked by get_name (1 to 63 bytes) */
        if (strcmp(out->name, out->field) != 0 && strncmp(out->name, out->field,
                                                          strlen(out->name)) == 0 &&
            strlen(out->field) >= AH_STUDY_NAME_MAX)
            study_error(L, st, where, "the field '%s' is longer than %d bytes, too long to name "
                        "its column: give the output a name", out->field, AH_STUDY_NAME_MAX - 1);
        if (strpbrk(out->name, ",\"\n\r"))
            study_error(L, st, where, "the name '%s' cannot be a CSV column: no commas, quotes "
                        "or line breaks", out->name);
        check_name_free(L, st, where, out->name, st->n_factors, i, "");
    }
    json_decref(sj);
    st->n_outputs = n;
    lua_settop(L, o - 1);
}

/* A column the report names: a factor or an output. */
static void check_column(lua_State *L, const ah_study *st, const char *where, const char *name,
                         int factor_only)
{
    const char *best = NULL;
    size_t bd = SIZE_MAX;
    for (size_t i = 0; i < st->n_factors; i++) {
        if (strcmp(st->factors[i].name, name) == 0) return;
        size_t d = ah_edit_distance(name, st->factors[i].name);
        if (d < bd) bd = d, best = st->factors[i].name;
    }
    for (size_t i = 0; !factor_only && i < st->n_outputs; i++) {
        if (strcmp(st->outputs[i].name, name) == 0) return;
        size_t d = ah_edit_distance(name, st->outputs[i].name);
        if (d < bd) bd = d, best = st->outputs[i].name;
    }
    if (best && bd <= 3)
        study_error(L, st, where, "'%s' is not a %s (did you mean '%s'?)", name,
                    factor_only ? "factor" : "factor or output", best);
    study_error(L, st, where, "'%s' is not a %s of the study", name,
                factor_only ? "factor" : "factor or output");
}

static void load_report(lua_State *L, ah_study *st, int t)
{
    static const char *const known[] = {"heatmap", "pareto", NULL};
    lua_getfield(L, t, "report");
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    int r = lua_gettop(L);
    if (!lua_istable(L, r)) study_error(L, st, "report", "must be a table {heatmap = ..., pareto = ...}");
    check_keys(L, st, r, "report", known);
    lua_getfield(L, r, "heatmap");
    if (!lua_isnil(L, -1)) {
        static const char *const hk[] = {"x", "y", "output", NULL};
        if (!lua_istable(L, -1))
            study_error(L, st, "report.heatmap", "must be {x = FACTOR, y = FACTOR, output = ...}");
        check_keys(L, st, -1, "report.heatmap", hk);
        get_name(L, st, lua_gettop(L), "x", "report.heatmap", st->heat_x);
        get_name(L, st, lua_gettop(L), "y", "report.heatmap", st->heat_y);
        get_name(L, st, lua_gettop(L), "output", "report.heatmap", st->heat_z);
        if (!st->heat_x[0] || !st->heat_y[0] || !st->heat_z[0])
            study_error(L, st, "report.heatmap", "needs x, y (factors) and output");
        check_column(L, st, "report.heatmap.x", st->heat_x, 1);
        check_column(L, st, "report.heatmap.y", st->heat_y, 1);
        check_column(L, st, "report.heatmap.output", st->heat_z, 0);
    }
    lua_pop(L, 1);
    lua_getfield(L, r, "pareto");
    if (!lua_isnil(L, -1)) {
        static const char *const pk[] = {"x", "y", NULL};
        if (!lua_istable(L, -1))
            study_error(L, st, "report.pareto", "must be {x = COLUMN, y = COLUMN} (both minimised)");
        check_keys(L, st, -1, "report.pareto", pk);
        get_name(L, st, lua_gettop(L), "x", "report.pareto", st->pareto_x);
        get_name(L, st, lua_gettop(L), "y", "report.pareto", st->pareto_y);
        if (!st->pareto_x[0] || !st->pareto_y[0])
            study_error(L, st, "report.pareto", "needs x and y (factors or outputs)");
        check_column(L, st, "report.pareto.x", st->pareto_x, 0);
        check_column(L, st, "report.pareto.y", st->pareto_y, 0);
    }
    lua_settop(L, r - 1);
}

/* runs, and the options of the optimum's dynamic programme (those of airhybrid.optimize). */
static void load_runs(lua_State *L, ah_study *st, int t)
{
    lua_getfield(L, t, "runs");
    st->runs = AH_RUN_STRATEGY;
    if (!lua_isnil(L, -1)) {
        const char *r = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : "";
        if (strcmp(r, "strategy") == 0) st->runs = AH_RUN_STRATEGY;
        else if (strcmp(r, "optimum") == 0) st->runs = AH_RUN_OPTIMUM;
        else if (strcmp(r, "both") == 0) st->runs = AH_RUN_STRATEGY | AH_RUN_OPTIMUM;
        else
            study_error(L, st, "runs", "must be \"strategy\" (the scenario's own), \"optimum\" "
                                       "(the DP optimum) or \"both\"");
    }
    lua_pop(L, 1);
    lua_getfield(L, t, "optimum");
    if (!lua_isnil(L, -1)) {
        if (!lua_istable(L, -1))
            study_error(L, st, "optimum", "must be a table of the optimiser's options {grid = "
                                          "101, stage = 1, ...}");
        if (!(st->runs & AH_RUN_OPTIMUM))
            study_error(L, st, "optimum", "is for runs = \"optimum\" or \"both\" (runs is "
                                          "\"strategy\")");
    }
    char who[4200];
    snprintf(who, sizeof who, "%s: optimum", st->path);
    ah_lua_dp_options(L, lua_gettop(L), &st->optimum, who);
    lua_pop(L, 1);
}

static int study_protected(lua_State *L)
{
    static const char *const known[] = {"name", "description", "scenarios", "factors", "design",
                                        "outputs", "runs", "optimum", "set", "report", NULL};
    ah_study *st = lua_touserdata(L, 1);
    ah_script *S = ah_script_of(L);
    if (ah_script_loadfile(S, st->path) != LUA_OK) return lua_error(L);
    lua_call(L, 0, 1);
    int t = lua_gettop(L);
    if (!lua_istable(L, t))
        return luaL_error(L, "%s: a study file must return a table (it returned %s)", st->path,
                          luaL_typename(L, t));
    check_keys(L, st, t, "", known);
    name_from(st->name, st->path);
    get_name(L, st, t, "name", "name", st->name);
    lua_getfield(L, t, "description");
    if (!lua_isnil(L, -1) && lua_type(L, -1) != LUA_TSTRING)
        study_error(L, st, "description", "must be a string");
    lua_pop(L, 1);
    load_scenarios(L, st, t);

    lua_getfield(L, t, "factors");
    int fl = lua_gettop(L);
    if (lua_isnil(L, fl)) lua_newtable(L), lua_replace(L, fl);
    if (!lua_istable(L, fl)) study_error(L, st, "factors", "must be a list of factors");
    size_t nf = list_length(L, st, fl, "factors", AH_STUDY_MAX_FACTORS);
    for (size_t i = 0; i < nf; i++) {
        lua_rawgeti(L, fl, (lua_Integer)i + 1);
        st->n_factors = i + 1;
        load_factor(L, st, lua_gettop(L), i);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
    load_design(L, st, t);
    load_runs(L, st, t);
    load_outputs(L, st, t);


    lua_getfield(L, t, "set");
    if (!lua_isnil(L, -1)) {
        if (!lua_istable(L, -1)) study_error(L, st, "set", "must be a list of \"PATH=VALUE\"");
        size_t n = list_length(L, st, -1, "set", AH_OVERRIDE_MAX / 2);
        st->sets = calloc(n ? n : 1, sizeof *st->sets);
        if (!st->sets) luaL_error(L, "out of memory");
        for (size_t i = 0; i < n; i++) {
            lua_rawgeti(L, -1, (lua_Integer)i + 1);
            char where[32], err[512];
            snprintf(where, sizeof where, "set[%zu]", i + 1);
            if (lua_type(L, -1) != LUA_TSTRING) study_error(L, st, where, "must be \"PATH=VALUE\"");
            if (ah_override_check(lua_tostring(L, -1), err, sizeof err))
                study_error(L, st, where, "%s", err);
            st->sets[i] = dup(lua_tostring(L, -1));
            st->n_sets = i + 1;
            lua_pop(L, 1);
        }
    }
    lua_pop(L, 1);
    load_report(L, st, t);
    lua_pushvalue(L, t);
    st->table_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    return 0;
}

/* f(ud) protected, under the budget of kind: the study's load and each point's functions. */
static ah_status study_pcall(ah_script *S, lua_CFunction f, void *ud, ah_entry_kind kind,
                             char *err, size_t errsz)
{
    lua_State *L = S->L;
    int top = lua_gettop(L);
    lua_pushcfunction(L, ah_lua_msgh);
    lua_pushcfunction(L, f);
    lua_pushlightuserdata(L, ud);
    unsigned hits = S->budget_hits;
    int level = ah_budget_enter(S, kind);
    int rc = ah_lua_pcall(L, 1, 0, top + 1);
    ah_budget_leave(S, level);
    ah_status st = AH_OK;
    if (rc != LUA_OK) st = ah_script_error(L, rc, hits, err, errsz);
    lua_settop(L, top);
    return st;
}

ah_status ah_study_load(ah_script *S, const char *path, ah_study *st, char *err, size_t errsz)
{
    memset(st, 0, sizeof *st);
    st->table_ref = LUA_NOREF;
    for (size_t i = 0; i < AH_STUDY_MAX_FACTORS; i++) st->factors[i].fn_ref = LUA_NOREF;
    snprintf(st->path, sizeof st->path, "%s", path);
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    ah_script_add_root(S, dir);
    S->print_stderr = 1;
    ah_status rc = study_pcall(S, study_protected, st, AH_ENTRY_LOAD, err, errsz);
    if (rc) ah_study_free(S, st);
    return rc;
}

void ah_study_free(ah_script *S, ah_study *st)
{
    for (size_t i = 0; i < st->n_factors; i++) {
        ah_study_factor *f = &st->factors[i];
        for (size_t k = 0; k < f->n_levels; k++) free(f->levels[k]);
        free(f->levels);
        free(f->base);
        if (S) luaL_unref(S->L, LUA_REGISTRYINDEX, f->fn_ref);
    }
    for (size_t i = 0; i < st->n_list * st->n_factors; i++) free(st->list[i]);
    free(st->list);
    for (size_t i = 0; i < st->n_sets; i++) free(st->sets[i]);
    free(st->sets);
    for (size_t i = 0; S && i < st->n_outputs; i++)
        luaL_unref(S->L, LUA_REGISTRYINDEX, st->outputs[i].fn_ref);
    if (S) luaL_unref(S->L, LUA_REGISTRYINDEX, st->table_ref);
    memset(st, 0, sizeof *st);
}

/* ---- per point --------------------------------------------------------------------------- */

/* Pushes the point: {scenario = name, [factor name] = value, [factor path] = value}. */
static void push_point(lua_State *L, const ah_study *st, const char *scenario,
                       char *const *values, size_t upto)
{
    lua_createtable(L, 0, (int)(2 * upto + 1));
    lua_pushstring(L, scenario);
    lua_setfield(L, -2, "scenario");
    for (size_t i = 0; i < upto; i++) {
        if (!values[i]) continue;
        ah_override_value v;
        ah_override_value_parse(values[i], &v);
        ah_lua_push_override_value(L, &v);
        lua_pushvalue(L, -1);
        lua_setfield(L, -3, st->factors[i].path);
        lua_setfield(L, -2, st->factors[i].name);
    }
}

typedef struct {
    const ah_study *st;
    const char *scenario;
    char **values;
    size_t k;                 /* the factor or output */
    const json_t *summary;    /* outputs */
    char *out;
    size_t outsz;
} point_args;

static int derive_protected(lua_State *L)
{
    point_args *a = lua_touserdata(L, 1);
    const ah_study_factor *f = &a->st->factors[a->k];
    lua_rawgeti(L, LUA_REGISTRYINDEX, f->fn_ref);
    push_point(L, a->st, a->scenario, a->values, a->k);
    lua_call(L, 1, 1);
    char *v = value_text(L, -1);
    if (!v) {
        char d[120];
        return luaL_error(L, "factor %s: value(point) returned %s, not a finite number, a "
                             "string or a boolean",
                          f->name, ah_lua_describe(L, -1, d, sizeof d));
    }
    a->values[a->k] = v;
    return 0;
}

static int output_protected(lua_State *L)
{
    point_args *a = lua_touserdata(L, 1);
    const ah_study_output *o = &a->st->outputs[a->k];
    lua_rawgeti(L, LUA_REGISTRYINDEX, o->fn_ref);
    ah_lua_push_json(L, a->summary);
    push_point(L, a->st, a->scenario, a->values, a->st->n_factors);
    lua_call(L, 2, 1);
    if (lua_isnil(L, -1)) {
        a->out[0] = '\0';
        return 0;
    }
    char *v = value_text(L, -1);
    if (!v) {
        char d[120];
        return luaL_error(L, "output %s: value(summary, point) returned %s, not a finite "
                             "number, a string, a boolean or nil",
                          o->name, ah_lua_describe(L, -1, d, sizeof d));
    }
    snprintf(a->out, a->outsz, "%s", v);
    free(v);
    return 0;
}

ah_status ah_study_derive(ah_script *S, const ah_study *st, const char *scenario, char **values,
                          char *err, size_t errsz)
{
    for (size_t i = 0; i < st->n_factors; i++) {
        if (st->factors[i].kind != AH_FACTOR_DERIVED) continue;
        free(values[i]);
        values[i] = NULL;
        point_args a = {st, scenario, values, i, NULL, NULL, 0};
        ah_status rc = study_pcall(S, derive_protected, &a, AH_ENTRY_INIT, err, errsz);
        if (rc) return rc;
    }
    return AH_OK;
}

ah_status ah_study_output_value(ah_script *S, const ah_study *st, size_t k, const json_t *summary,
                                const char *scenario, char *const *values, char *out, size_t n,
                                char *err, size_t errsz)
{
    const ah_study_output *o = &st->outputs[k];
    out[0] = '\0';
    if (o->field[0]) {
        const json_t *j = summary_get(summary, o->field);
        if (json_is_number(j)) ah_format_number(json_number_value(j), out, n);
        else if (json_is_string(j)) snprintf(out, n, "%s", json_string_value(j));
        else if (json_is_boolean(j)) snprintf(out, n, "%s", json_is_true(j) ? "true" : "false");
        return AH_OK;
    }
    point_args a = {st, scenario, (char **)values, k, summary, out, n};
    return study_pcall(S, output_protected, &a, AH_ENTRY_INIT, err, errsz);
}
