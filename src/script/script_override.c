/* script_override.c — `PATH=VALUE` overrides applied to a scenario table before validation
 * (script_override.h has the grammar).  The validation that follows is the scenario's own, so
 * an unknown field gets its "did you mean" from the scenario's known fields and a bad value
 * its field's message; only the location changes: a field set by an override is reported as
 * "--set PATH=VALUE" instead of a line of the file (ah_override_locate). */
#include <ctype.h>
#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "script_internal.h"
#include "script_override.h"
#include "text.h"

typedef struct {
    char name[AH_OVERRIDE_PATH_MAX];
    long index; /* 0: none, else the [INDEX] after the name */
} segment;

#define MAX_SEGMENTS 8

typedef struct {
    segment seg[MAX_SEGMENTS];
    int nseg;
    ah_override_value value;
    size_t path_len;  /* bytes of PATH in the spec */
} parsed;

static const char grammar[] =
    "PATH=VALUE, PATH a field's dotted name (tank.volume, vehicle.gear_ratios[2], "
    "strategy.fill_target), VALUE a number, true, false or text";

static ah_status parse(const char *spec, parsed *p, char *err, size_t errsz)
{
    memset(p, 0, sizeof *p);
    const char *eq = strchr(spec, '=');
    if (!eq)
        return ah_errf(AH_ERR_RANGE, err, errsz, "'%s' has no '=': an override is %s", spec,
                       grammar);
    p->path_len = (size_t)(eq - spec);
    if (p->path_len == 0 || p->path_len >= AH_OVERRIDE_PATH_MAX)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "'%s': the path must have 1 to %d characters: an override is %s", spec,
                       AH_OVERRIDE_PATH_MAX - 1, grammar);
    const char *s = spec;
    while (s < eq) {
        if (p->nseg == MAX_SEGMENTS)
            return ah_errf(AH_ERR_RANGE, err, errsz, "'%s': at most %d levels of fields", spec,
                           MAX_SEGMENTS);
        segment *g = &p->seg[p->nseg++];
        size_t n = 0;
        if (!(isalpha((unsigned char)*s) || *s == '_'))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "'%.*s' is not a field path: each part is a name (letters, digits, "
                           "'_', not starting with a digit), optionally with [INDEX]",
                           (int)p->path_len, spec);
        while (s < eq && (isalnum((unsigned char)*s) || *s == '_')) g->name[n++] = *s++;
        g->name[n] = '\0';
        if (s < eq && *s == '[') {
            char *end;
            long k = strtol(s + 1, &end, 10);
            if (end == s + 1 || end >= eq || *end != ']' || k < 1 || k > 1000000)
                return ah_errf(AH_ERR_RANGE, err, errsz,
                               "'%.*s': an index is [N] with N a whole number from 1",
                               (int)p->path_len, spec);
            g->index = k;
            s = end + 1;
        }
        if (s < eq) {
            if (*s != '.' || s + 1 == eq)
                return ah_errf(AH_ERR_RANGE, err, errsz,
                               "'%.*s' is not a field path: parts are separated by '.'",
                               (int)p->path_len, spec);
            s++;
        }
    }
    ah_override_value_parse(eq + 1, &p->value);
    return AH_OK;
}

ah_status ah_override_check(const char *spec, char *err, size_t errsz)
{
    parsed p;
    return parse(spec, &p, err, errsz);
}

ah_status ah_script_set_overrides(ah_script *S, const char *const *specs, size_t n, char *err,
                                  size_t errsz)
{
    for (size_t i = 0; i < S->n_overrides; i++) free(S->overrides[i]);
    S->n_overrides = 0;
    if (n > AH_OVERRIDE_MAX)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%zu overrides: at most %d are allowed", n,
                       AH_OVERRIDE_MAX);
    for (size_t i = 0; i < n; i++) {
        ah_status rc = ah_override_check(specs[i], err, errsz);
        if (rc) return rc;
        char *c = malloc(strlen(specs[i]) + 1);
        if (!c) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory");
        strcpy(c, specs[i]);
        S->overrides[S->n_overrides++] = c;
    }
    return AH_OK;
}

int ah_script_unknown_field(const ah_script *S, char *path, size_t pn, char *hint, size_t hn)
{
    if (!S->unknown_field[0]) return 0;
    snprintf(path, pn, "%s", S->unknown_field);
    snprintf(hint, hn, "%s", S->unknown_hint);
    return 1;
}

void ah_format_number(double v, char *buf, size_t n)
{
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, n, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) return;
    }
}

int ah_override_locate(ah_script *S, const char *path, char *out, size_t n)
{
    size_t pl = strlen(path);
    /* the last override of the path wins, so it is the one to name */
    for (size_t i = S->n_overrides; i-- > 0;) {
        const char *o = S->overrides[i];
        const char *eq = strchr(o, '=');
        size_t ol = (size_t)(eq - o);
        if (pl == 0 || ol < pl || strncmp(o, path, pl) != 0) continue;
        if (ol == pl || o[pl] == '.' || o[pl] == '[') {
            snprintf(out, n, "--set %s", o);
            return 1;
        }
    }
    return 0;
}

void ah_override_value_parse(const char *v, ah_override_value *out)
{
    size_t vl = strlen(v);
    double num;
    char *end;
    memset(out, 0, sizeof *out);
    if (strcmp(v, "true") == 0 || strcmp(v, "false") == 0) {
        out->kind = AH_VALUE_BOOL;
        out->boolean = v[0] == 't';
    } else if (vl > 0 && !isspace((unsigned char)v[0]) &&
               (num = strtod(v, &end), *end == '\0') && isfinite(num) &&
               strpbrk(v, "xXnN") == NULL) {
        /* decimal only: no hexadecimal, inf or nan (those read as text) */
        out->kind = AH_VALUE_NUMBER;
        out->number = num;
    } else {
        out->kind = AH_VALUE_STRING;
        out->text = v;
        out->len = vl;
        if (vl >= 2 && (v[0] == '"' || v[0] == '\'') && v[vl - 1] == v[0]) {
            out->text = v + 1;
            out->len = vl - 2;
        }
    }
}

void ah_lua_push_override_value(lua_State *L, const ah_override_value *v)
{
    if (v->kind == AH_VALUE_BOOL) lua_pushboolean(L, v->boolean);
    else if (v->kind == AH_VALUE_NUMBER) lua_pushnumber(L, v->number);
    else lua_pushlstring(L, v->text, v->len);
}

static void push_value(lua_State *L, const parsed *p)
{
    ah_lua_push_override_value(L, &p->value);
}

/* Pushes airhybrid[fname] (through the require saved at start-up). */
static void push_module_fn(lua_State *L, const char *fname)
{
    ah_lua_push_require(L);
    lua_pushstring(L, "airhybrid");
    lua_call(L, 1, 1);
    if (!lua_istable(L, -1)) luaL_error(L, "the airhybrid module is not a table");
    lua_getfield(L, -1, fname);
    lua_remove(L, -2);
}

/* strategy.KEY=VALUE on the scenario table at t: the strategy rebuilt by its factory. */
static void retune(lua_State *L, int t, const char *spec, const parsed *p)
{
    const char *key = p->seg[1].name;
    if (p->nseg != 2 || p->seg[0].index || p->seg[1].index)
        luaL_error(L, "--set %s: a strategy parameter is strategy.NAME", spec);
    lua_getfield(L, t, "strategy"); /* the current strategy */
    int st = lua_gettop(L);
    push_module_fn(L, "_tunable_params");
    lua_pushvalue(L, st);
    lua_call(L, 1, 2); /* name, list of parameter names (or nil, why) */
    if (lua_isnil(L, -2))
        ah_lua_error_as(L, AH_ERR_UNKNOWN_FIELD, "--set %s: %s", spec,
                        lua_tostring(L, -1) ? lua_tostring(L, -1) : "?");
    const char *sname = lua_tostring(L, -2) ? lua_tostring(L, -2) : "the strategy";
    int names = lua_gettop(L);
    int known = 0;
    const char *best = NULL;
    size_t bd = SIZE_MAX;
    luaL_Buffer list;
    luaL_buffinit(L, &list);
    for (lua_Integer i = 1; lua_rawgeti(L, names, i) == LUA_TSTRING; i++) {
        const char *k = lua_tostring(L, -1);
        if (strcmp(k, key) == 0) known = 1;
        size_t d = ah_edit_distance(key, k);
        if (d < bd) bd = d, best = k;
        lua_pop(L, 1);
        if (i > 1) luaL_addstring(&list, ", ");
        lua_rawgeti(L, names, i);
        luaL_addvalue(&list);
    }
    lua_pop(L, 1);
    luaL_pushresult(&list);
    if (!known) {
        if (best && bd <= 3 && bd < strlen(key))
            ah_lua_error_as(L, AH_ERR_UNKNOWN_FIELD,
                            "--set %s: %s has no parameter '%s' (did you mean '%s'?)", spec, sname,
                            key, best);
        ah_lua_error_as(L, AH_ERR_UNKNOWN_FIELD,
                        "--set %s: %s has no parameter '%s'; its parameters are: %s", spec, sname,
                        key, lua_tostring(L, -1));
    }
    push_module_fn(L, "_retune");
    lua_pushvalue(L, st);
    lua_pushstring(L, key);
    push_value(L, p);
    lua_call(L, 3, 2); /* new strategy or nil, message */
    if (lua_isnil(L, -2))
        luaL_error(L, "--set %s: %s", spec, lua_tostring(L, -1) ? lua_tostring(L, -1) : "?");
    lua_pop(L, 1);
    lua_setfield(L, t, "strategy");
    lua_settop(L, st - 1);
}

/* strategy=NAME: the shipped strategy NAME with its defaults. */
static void replace_strategy(lua_State *L, int t, const char *spec, const parsed *p)
{
    if (p->value.kind != AH_VALUE_STRING)
        luaL_error(L, "--set %s: strategy=NAME takes the name of a shipped strategy", spec);
    push_module_fn(L, "strategies");
    lua_pushlstring(L, p->value.text, p->value.len);
    lua_gettable(L, -2); /* raises "no shipped strategy 'x'" */
    lua_call(L, 0, 1);
    lua_setfield(L, t, "strategy");
    lua_pop(L, 1);
}

/* One override on the scenario table at t. */
static void apply_one(lua_State *L, int t, const char *spec)
{
    parsed p;
    char err[512];
    if (parse(spec, &p, err, sizeof err)) luaL_error(L, "--set: %s", err);
    if (strcmp(p.seg[0].name, "strategy") == 0 && !p.seg[0].index) {
        if (p.nseg == 1) replace_strategy(L, t, spec, &p);
        else retune(L, t, spec, &p);
        return;
    }
    int top = lua_gettop(L);
    lua_pushvalue(L, t);
    char sofar[AH_OVERRIDE_PATH_MAX] = "";
    for (int i = 0; i < p.nseg; i++) {
        const segment *g = &p.seg[i];
        int last = i == p.nseg - 1;
        size_t sl = strlen(sofar);
        snprintf(sofar + sl, sizeof sofar - sl, "%s%s", i ? "." : "", g->name);
        /* stack: ..., the table that holds g */
        if (last && !g->index) {
            push_value(L, &p);
            lua_setfield(L, -2, g->name);
            break;
        }
        lua_getfield(L, -1, g->name);
        if (lua_isnil(L, -1) && !g->index) {
            /* a section the file left out (driveline, driver): made, then validated */
            lua_pop(L, 1);
            lua_newtable(L);
            lua_pushvalue(L, -1);
            lua_setfield(L, -3, g->name);
        } else if (!lua_istable(L, -1)) {
            char d[120];
            ah_lua_error_as(L, AH_ERR_UNKNOWN_FIELD, "--set %s: %s is %s, not a table with fields",
                            spec, sofar, ah_lua_describe(L, -1, d, sizeof d));
        }
        lua_remove(L, -2);
        if (g->index) {
            lua_Integer len = (lua_Integer)lua_rawlen(L, -1);
            sl = strlen(sofar);
            snprintf(sofar + sl, sizeof sofar - sl, "[%ld]", g->index);
            if (g->index > len + (last ? 1 : 0))
                luaL_error(L, "--set %s: %s is beyond the end of the list (%d entries)", spec,
                           sofar, (int)len);
            if (last) {
                push_value(L, &p);
                lua_rawseti(L, -2, g->index);
                break;
            }
            lua_rawgeti(L, -1, g->index);
            if (!lua_istable(L, -1)) {
                char d[120];
                ah_lua_error_as(L, AH_ERR_UNKNOWN_FIELD,
                                "--set %s: %s is %s, not a table with fields", spec, sofar,
                                ah_lua_describe(L, -1, d, sizeof d));
            }
            lua_remove(L, -2);
        }
    }
    lua_settop(L, top);
}

void ah_lua_apply_overrides(lua_State *L, int idx)
{
    ah_script *S = ah_script_of(L);
    if (!S->n_overrides) return;
    idx = lua_absindex(L, idx);
    if (!lua_istable(L, idx)) return; /* the validation says what is wrong */
    for (size_t i = 0; i < S->n_overrides; i++) apply_one(L, idx, S->overrides[i]);
}
