/* script_scenario.c — scenario tables: every field validated (type, unit, range), unknown
 * fields refused with a "did you mean", messages naming file:line, the field path, the value
 * and what is allowed; the table turned into an ah_sim_config, a driving cycle and a
 * strategy.  Validation runs as a budget level of its own wherever it is called from (a
 * cycle's `fn` or a table's __index is the script's code). */
#define _XOPEN_SOURCE 700
#include <ctype.h>
#include <stdarg.h>
#include <strings.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stdint.h>

#include "text.h"
#include "units.h"
#include "script_internal.h"
#include "trace_formats.h"

/* ---- locating a field in the files that built the table ---------------------------------- */

static int is_ident(int c)
{
    return isalnum(c) || c == '_';
}

/* Line (1-based) of `key =` in text, at or after line `from`, outside comments; 0 if none. */
static int find_key(const char *text, const char *key, int from)
{
    size_t kn = strlen(key);
    int line = 1;
    for (const char *p = text; *p; p++) {
        if (*p == '\n') {
            line++;
            continue;
        }
        if (p[0] == '-' && p[1] == '-') { /* a comment: to the end of the line or its ]] */
            const char *q = p + 2;
            int level = -1;
            if (*q == '[') {
                const char *r = q + 1;
                int eq = 0;
                while (*r == '=') r++, eq++;
                if (*r == '[') level = eq, q = r + 1;
            }
            for (; *q; q++) {
                if (*q == '\n') {
                    if (level < 0) break;
                    line++;
                } else if (level >= 0 && *q == ']') {
                    const char *r = q + 1;
                    int eq = 0;
                    while (*r == '=') r++, eq++;
                    if (*r == ']' && eq == level) {
                        q = r;
                        break;
                    }
                }
            }
            if (!*q) break;
            p = level < 0 ? q - 1 : q;
            continue;
        }
        if (line < from) continue;
        if (strncmp(p, key, kn) == 0 && (p == text || !is_ident((unsigned char)p[-1])) &&
            !is_ident((unsigned char)p[kn])) {
            const char *q = p + kn;
            while (*q == ' ' || *q == '\t') q++;
            if (*q == '=' && q[1] != '=') return line;
        }
    }
    return 0;
}

/* "file:line" of the field named by path (e.g. "vehicle.gear_ratios[3]"). */
static void locate(ah_script *S, const char *path, char *out, size_t n)
{
    char parent[128] = "", leaf[128];
    const char *dot = strrchr(path, '.');
    snprintf(leaf, sizeof leaf, "%s", dot ? dot + 1 : path);
    char *br = strchr(leaf, '[');
    if (br) *br = '\0';
    if (dot) {
        size_t pn = (size_t)(dot - path);
        if (pn >= sizeof parent) pn = sizeof parent - 1;
        memcpy(parent, path, pn);
        parent[pn] = '\0';
        char *pd = strrchr(parent, '.');
        if (pd) memmove(parent, pd + 1, strlen(pd));
    }
    if (ah_override_locate(S, path, out, n)) return;
    snprintf(out, n, "%s", S->nloaded ? S->loaded[0] : "scenario");
    for (int i = 0; i < S->nloaded; i++) {
        FILE *f = fopen(S->loaded[i], "rb");
        if (!f) continue;
        char *buf = malloc(1 << 20);
        size_t len = buf ? fread(buf, 1, (1 << 20) - 1, f) : 0;
        fclose(f);
        if (!buf) continue;
        buf[len] = '\0';
        int pl = parent[0] ? find_key(buf, parent, 1) : 1;
        int line = find_key(buf, leaf, pl ? pl : 1);
        if (!line && pl) line = pl;
        free(buf);
        if (line) {
            snprintf(out, n, "%s:%d", S->loaded[i], line);
            return;
        }
    }
}

/* Raises "file:line: path msg", carrying status st (AH_ERR_SCRIPT: none of its own). */
static int raise_field(lua_State *L, ah_status st, const char *path, const char *msg)
{
    char loc[PATH_MAX + 32];
    locate(ah_script_of(L), path, loc, sizeof loc);
    luaL_where(L, 1);
    lua_pushfstring(L, "%s: %s", loc, msg);
    lua_concat(L, 2);
    if (st != AH_ERR_SCRIPT) ah_lua_tag_error(L, st);
    return lua_error(L);
}

#if defined(__GNUC__)
#define AH_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define AH_PRINTF(f, a)
#endif

/* Raises "file:line: path ..." */
static int field_error(lua_State *L, const char *path, const char *fmt, ...) AH_PRINTF(3, 4);
static int field_error(lua_State *L, const char *path, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return raise_field(L, AH_ERR_SCRIPT, path, msg);
}

/* The same for an error that is not about the value: a name that names nothing, a ceiling. */
static int field_error_st(lua_State *L, ah_status st, const char *path, const char *fmt, ...)
    AH_PRINTF(4, 5);
static int field_error_st(lua_State *L, ah_status st, const char *path, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return raise_field(L, st, path, msg);
}

/* A range error from the physics modules already names the field first ("engine.x = ..."). */
static int physics_error(lua_State *L, const char *msg)
{
    char path[128];
    size_t i = 0;
    while (msg[i] && (is_ident((unsigned char)msg[i]) || msg[i] == '.' || msg[i] == '[' ||
                      msg[i] == ']') &&
           i < sizeof path - 1) {
        path[i] = msg[i];
        i++;
    }
    path[i] = '\0';
    return field_error(L, path, "%s", msg);
}

/* ---- did you mean ------------------------------------------------------------------------ */


static int cmp_cstr(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* Refuses the first key of table t (in sorted order, so that the message does not depend on
 * the table's hash order) that is not one of known[]: the nearest name when one is close,
 * else the list of the fields. */
static void check_known(lua_State *L, int t, const char *path, const char *const *known)
{
    t = lua_absindex(L, t);
    const char *first = NULL; /* the smallest unknown name */
    int bad_key = 0;          /* a key that is no name at all (a number, a table...) */
    char bad_desc[120] = "";
    lua_pushnil(L); /* stack now: ..., key */
    while (lua_next(L, t)) { /* stack now: ..., key, value */
        lua_pop(L, 1);
        size_t kl = 0;
        const char *k = lua_type(L, -1) == LUA_TSTRING ? lua_tolstring(L, -1, &kl) : NULL;
        if (!k || strlen(k) != kl || kl > 100) {
            char d[120];
            ah_lua_describe(L, -1, d, sizeof d);
            if (!bad_key || strcmp(d, bad_desc) < 0) snprintf(bad_desc, sizeof bad_desc, "%s", d);
            bad_key = 1;
            continue;
        }
        int ok = 0;
        for (const char *const *n = known; *n && !ok; n++) ok = strcmp(k, *n) == 0;
        if (!ok && (!first || strcmp(k, first) < 0)) first = k; /* the key stays in t */
    }
    if (!bad_key && !first) return;
    char list[1024] = "";
    size_t nk = 0;
    const char *sorted[64];
    for (const char *const *n = known; *n && nk < 64; n++) sorted[nk++] = *n;
    qsort(sorted, nk, sizeof sorted[0], cmp_cstr);
    for (size_t i = 0; i < nk; i++) {
        size_t k = strlen(list);
        snprintf(list + k, sizeof list - k, "%s%s", i ? ", " : "", sorted[i]);
    }
    if (bad_key)
        field_error(L, path, "%s has a key %s that is not a field name: its fields are %s",
                    path[0] ? path : "the scenario", bad_desc, list);
    const char *best = NULL;
    size_t bd = SIZE_MAX;
    for (size_t i = 0; i < nk; i++) {
        size_t dd = ah_edit_distance(first, sorted[i]);
        if (dd < bd) bd = dd, best = sorted[i];
    }
    char p[200];
    snprintf(p, sizeof p, "%s%s%s", path, path[0] ? "." : "", first);
    /* the same in full for ah_script_unknown_field: the message names the nearest field by
     * its name in the table, that record by its whole path ("tank.volume") */
    ah_script *S = ah_script_of(L);
    snprintf(S->unknown_field, sizeof S->unknown_field, "%s", p);
    if (best && bd <= 3 && bd < strlen(first)) {
        snprintf(S->unknown_hint, sizeof S->unknown_hint, " (did you mean '%s%s%s'?)", path,
                 path[0] ? "." : "", best);
        field_error_st(L, AH_ERR_UNKNOWN_FIELD, p, "unknown field '%s' (did you mean '%s'?)", p,
                       best);
    }
    snprintf(S->unknown_hint, sizeof S->unknown_hint, "; the fields of %s are: %s",
             path[0] ? path : "a scenario", list);
    field_error_st(L, AH_ERR_UNKNOWN_FIELD, p, "unknown field '%s'; the fields of %s are: %s", p,
                path[0] ? path : "a scenario", list);
}

/* ---- typed getters ----------------------------------------------------------------------- */

/* The units a number may have been written in by mistake, by the kind of SI unit it should
 * be in: x in the slipped unit is x * factor + offset in SI. */
typedef enum {
    SLIP_NONE = 0,
    SLIP_VOLUME,
    SLIP_PRESSURE,
    SLIP_TEMPERATURE,
    SLIP_SPEED,
    SLIP_MASS,
    SLIP_LENGTH,
    SLIP_SPECIFIC_ENERGY,
    SLIP_FRACTION,
    SLIP_TIME
} slip_kind;

static const struct {
    slip_kind kind;
    const char *unit;
    double factor, offset;
    double from; /* suggested only for |x| >= from (1.5 is no slip for 0.015) */
} unit_slip[] = {
    {SLIP_VOLUME, "cm^3", 1e-6, 0.0, 0.0},          {SLIP_VOLUME, "L", 1e-3, 0.0, 0.0},
    {SLIP_PRESSURE, "bar", 1e5, 0.0, 0.0},          {SLIP_PRESSURE, "MPa", 1e6, 0.0, 0.0},
    {SLIP_PRESSURE, "kPa", 1e3, 0.0, 0.0},          {SLIP_TEMPERATURE, "degC", 1.0, 273.15, 0.0},
    {SLIP_SPEED, "rpm", AH_PI / 30.0, 0.0, 0.0},    {SLIP_MASS, "t", 1e3, 0.0, 0.0},
    {SLIP_LENGTH, "mm", 1e-3, 0.0, 0.0},            {SLIP_LENGTH, "cm", 1e-2, 0.0, 0.0},
    {SLIP_SPECIFIC_ENERGY, "MJ/kg", 1e6, 0.0, 0.0}, {SLIP_SPECIFIC_ENERGY, "kJ/kg", 1e3, 0.0, 0.0},
    {SLIP_FRACTION, "%", 1e-2, 0.0, 10.0},          {SLIP_TIME, "ms", 1e-3, 0.0, 0.0},
};

enum { F_REQUIRED = 1, F_ZERO_OK = 2 };

/* A number field of a section: read at its offset from the section's struct, checked to be
 * finite and within a plausible range (which catches unit slips: 1600 for a displacement in
 * m^3), with the slip suggested. */
typedef struct {
    const char *key;
    size_t off;       /* of the double, from the section's base */
    const char *unit; /* SI, or what the number is */
    unsigned flags;   /* F_REQUIRED, F_ZERO_OK (0 is allowed besides the range) */
    double lo, hi;    /* the plausible range, inclusive */
    slip_kind slip;
} number_field;

static int get_number(lua_State *L, int t, const char *path, const char *key, const char *unit,
                      int required, double *out)
{
    char p[200];
    snprintf(p, sizeof p, "%s%s%s", path, path[0] ? "." : "", key); /* a top-level field: no dot */
    lua_getfield(L, t, key);
    int ty = lua_type(L, -1);
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        if (required) field_error(L, path, "%s is missing (a number, %s)", p, unit);
        return 0;
    }
    if (ty != LUA_TNUMBER) {
        char d[120];
        field_error(L, p, "%s must be a number (%s), not the %s %s", p, unit,
                    lua_typename(L, ty), ah_lua_describe(L, -1, d, sizeof d));
    }
    double v = lua_tonumber(L, -1);
    lua_pop(L, 1);
    if (!isfinite(v))
        field_error(L, p, "%s = %s %s is not allowed: it must be a finite number", p,
                    isnan(v) ? "nan" : v > 0 ? "inf" : "-inf", unit);
    *out = v;
    return 1;
}

/* "1600 m^3", or "0.9" for a pure number. */
static const char *with_unit(char *buf, size_t n, double x, const char *unit)
{
    snprintf(buf, n, "%g%s%s", x, unit[0] ? " " : "", unit);
    return buf;
}

/* Refuses x when it lies outside f's plausible range, suggesting the units it fits in. */
static void check_plausible(lua_State *L, const char *path, const number_field *f, double x)
{
    if ((x >= f->lo && x <= f->hi) || ((f->flags & F_ZERO_OK) && x == 0.0)) return;
    char p[200], hint[300] = "", a[64], b[64], c[64];
    snprintf(p, sizeof p, "%s%s%s", path, path[0] ? "." : "", f->key);
    int fits = 0;
    for (size_t i = 0; i < sizeof unit_slip / sizeof unit_slip[0]; i++) {
        if (unit_slip[i].kind != f->slip || fabs(x) < unit_slip[i].from) continue;
        double si = x * unit_slip[i].factor + unit_slip[i].offset;
        if (!(si >= f->lo && si <= f->hi)) continue;
        size_t k = strlen(hint);
        snprintf(hint + k, sizeof hint - k, "%s%g %s = %s", fits++ ? ", or " : ": did you mean ",
                 x, unit_slip[i].unit, with_unit(a, sizeof a, si, f->unit));
    }
    if (fits) strncat(hint, "?", sizeof hint - strlen(hint) - 1);
    field_error(L, p, "%s = %s is not allowed: a plausible value lies between %g and %s%s%s", p,
                with_unit(b, sizeof b, x, f->unit), f->lo, with_unit(c, sizeof c, f->hi, f->unit),
                (f->flags & F_ZERO_OK) ? " (or is 0)" : "", hint);
}

/* Reads the number fields of the table at t into base + offset: each one present is checked
 * to be finite and plausible, in the order of the table (so messages do not depend on the
 * Lua table's order); a missing one keeps the default already there. */
static void read_numbers(lua_State *L, int t, const char *path, const number_field *f,
                         size_t n, void *base)
{
    for (size_t i = 0; i < n; i++) {
        double *dst = (double *)(void *)((char *)base + f[i].off);
        if (get_number(L, t, path, f[i].key, f[i].unit, f[i].flags & F_REQUIRED, dst))
            check_plausible(L, path, &f[i], *dst);
    }
}

/* The names of a section: its number fields and extra (NULL-terminated), into out (NULL
 * terminated, at most cap - 1). */
static void field_names(const number_field *f, size_t n, const char *const *extra,
                        const char **out, size_t cap)
{
    size_t k = 0;
    for (size_t i = 0; i < n && k + 1 < cap; i++) out[k++] = f[i].key;
    for (; extra && *extra && k + 1 < cap; extra++) out[k++] = *extra;
    out[k] = NULL;
}

static int get_bool(lua_State *L, int t, const char *path, const char *key, int *out)
{
    char p[200];
    snprintf(p, sizeof p, "%s%s%s", path, path[0] ? "." : "", key); /* a top-level field: no dot */
    lua_getfield(L, t, key);
    int ty = lua_type(L, -1);
    if (ty == LUA_TNIL) {
        lua_pop(L, 1);
        return 0;
    }
    if (ty != LUA_TBOOLEAN) {
        char d[120];
        field_error(L, p, "%s must be true or false, not the %s %s", p, lua_typename(L, ty),
                    ah_lua_describe(L, -1, d, sizeof d));
    }
    *out = lua_toboolean(L, -1);
    lua_pop(L, 1);
    return 1;
}

/* Pushes the subtable t[key] (or nil); raises if it is something else. */
static int push_table(lua_State *L, int t, const char *path, const char *key, int required)
{
    char p[200];
    snprintf(p, sizeof p, "%s%s%s", path, path[0] ? "." : "", key);
    lua_getfield(L, t, key);
    int ty = lua_type(L, -1);
    if (ty == LUA_TTABLE) return 1;
    if (ty == LUA_TNIL && !required) return 0;
    if (ty == LUA_TNIL) field_error(L, path[0] ? path : key, "%s is missing (a table)", p);
    char d[120];
    return field_error(L, p, "%s must be a table, not the %s %s", p, lua_typename(L, ty),
                       ah_lua_describe(L, -1, d, sizeof d));
}

/* ---- sections ---------------------------------------------------------------------------- */

/* The engine's number fields (ORDER: validation and messages follow this order). */
static const number_field engine_fields[] = {
    {"displacement", offsetof(ah_engine, displacement), "m^3", F_REQUIRED, 1e-5, 0.05,
     SLIP_VOLUME},
    {"compression_ratio", offsetof(ah_engine, compression_ratio), "", F_REQUIRED, 2.0, 40.0,
     SLIP_NONE},
    {"gas_constant", offsetof(ah_engine, gas.r), "J/(kg K)", F_REQUIRED, 100.0, 5000.0,
     SLIP_NONE},
    {"gamma", offsetof(ah_engine, gas.gamma), "", F_REQUIRED, 1.01, 2.0, SLIP_NONE},
    {"intake_pressure", offsetof(ah_engine, intake_pressure), "Pa", F_REQUIRED, 1e4, 1e6,
     SLIP_PRESSURE},
    {"intake_temperature", offsetof(ah_engine, intake_temperature), "K", F_REQUIRED, 150.0,
     600.0, SLIP_TEMPERATURE},
    {"exhaust_pressure", offsetof(ah_engine, exhaust_pressure), "Pa", F_REQUIRED, 1e4, 1e6,
     SLIP_PRESSURE},
    {"backflow_temperature", offsetof(ah_engine, backflow_temperature), "K", 0, 150.0, 2000.0,
     SLIP_TEMPERATURE},
    {"lhv", offsetof(ah_engine, lhv), "J/kg", F_REQUIRED, 1e6, 2e8, SLIP_SPECIFIC_ENERGY},
    {"combustion_efficiency", offsetof(ah_engine, combustion_efficiency), "", F_REQUIRED, 0.01,
     1.0, SLIP_FRACTION},
    {"eps_v", offsetof(ah_engine, eps_v), "", F_REQUIRED, 0.0, 1.0, SLIP_FRACTION},
    {"afr_stoich", offsetof(ah_engine, afr_stoich), "", 0, 1.0, 100.0, SLIP_NONE},
    {"afr_rich", offsetof(ah_engine, afr_rich), "", 0, 1.0, 100.0, SLIP_NONE},
    {"throttle_min_pressure", offsetof(ah_engine, throttle_min_pressure), "Pa", 0, 100.0, 1e6,
     SLIP_PRESSURE},
    {"peak_pressure_limit", offsetof(ah_engine, peak_pressure_limit), "Pa", 0, 1e5, 1e9,
     SLIP_PRESSURE},
    {"idle_speed", offsetof(ah_engine, idle_speed), "rad/s", F_REQUIRED, 20.0, 300.0,
     SLIP_SPEED},
    {"max_speed", offsetof(ah_engine, max_speed), "rad/s", 0, 50.0, 2000.0, SLIP_SPEED},
};
#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

/* eq 51's coefficients: FMEP = a + b N + c N^2 in bar, N in 1000 rpm. */
static const number_field friction_fields[] = {
    {"a", offsetof(ah_engine, fmep_a), "bar", F_REQUIRED, -20.0, 20.0, SLIP_NONE},
    {"b", offsetof(ah_engine, fmep_b), "bar per 1000 rpm", F_REQUIRED, -20.0, 20.0, SLIP_NONE},
    {"c", offsetof(ah_engine, fmep_c), "bar per (1000 rpm)^2", F_REQUIRED, -5.0, 5.0,
     SLIP_NONE},
};

static void read_load_control(lua_State *L, int idx, const char *path, ah_engine *e)
{
    lua_getfield(L, idx, "load_control");
    if (!lua_isnil(L, -1)) {
        const char *s = lua_type(L, -1) == LUA_TSTRING ? lua_tostring(L, -1) : NULL;
        char p[200];
        snprintf(p, sizeof p, "%s.load_control", path);
        if (s && strcmp(s, "throttle") == 0) e->control = AH_CONTROL_THROTTLE;
        else if (s && strcmp(s, "quality") == 0) e->control = AH_CONTROL_QUALITY;
        else {
            char d[120];
            field_error(L, p, "%s = %s is not allowed: \"throttle\" or \"quality\"", p,
                        ah_lua_describe(L, -1, d, sizeof d));
        }
    }
    lua_pop(L, 1);
}

/* engine.friction = {a = ..., b = ..., c = ...}. */
static void read_friction(lua_State *L, int idx, const char *path, ah_engine *e)
{
    char fp[200];
    snprintf(fp, sizeof fp, "%s.friction", path);
    push_table(L, idx, path, "friction", 1);
    const char *names[8];
    field_names(friction_fields, COUNT(friction_fields), NULL, names, COUNT(names));
    check_known(L, -1, fp, names);
    read_numbers(L, lua_gettop(L), fp, friction_fields, COUNT(friction_fields), e);
    lua_pop(L, 1);
}

void ah_lua_engine(lua_State *L, int idx, const char *path, ah_engine *e, int *charging_valve)
{
    static const char *const extra[] = {"load_control", "friction", "charging_valve", NULL};
    const char *known[COUNT(engine_fields) + 4];
    field_names(engine_fields, COUNT(engine_fields), extra, known, COUNT(known));
    idx = lua_absindex(L, idx);
    check_known(L, idx, path, known);
    ah_engine_defaults(e);
    lua_getfield(L, idx, "afr_rich");
    int has_rich = !lua_isnil(L, -1);
    lua_pop(L, 1);
    read_numbers(L, idx, path, engine_fields, COUNT(engine_fields), e);
    if (!has_rich) e->afr_rich = e->afr_stoich; /* stoichiometric unless told */
    read_load_control(L, idx, path, e);
    int cv = 1;
    get_bool(L, idx, path, "charging_valve", &cv);
    if (charging_valve) *charging_valve = cv;
    read_friction(L, idx, path, e);
    char msg[512];
    if (ah_engine_init(e, msg, sizeof msg)) physics_error(L, msg);
}

/* The tank's fields, from the scenario's config (the initial state sits beside the tank's
 * parameters there). */
static const number_field tank_fields[] = {
    {"volume", offsetof(ah_sim_config, tank.volume), "m^3", F_REQUIRED, 1e-4, 10.0,
     SLIP_VOLUME},
    {"pressure", offsetof(ah_sim_config, tank_pressure), "Pa", F_REQUIRED, 1e4, 1e8,
     SLIP_PRESSURE},
    {"temperature", offsetof(ah_sim_config, tank_temperature), "K", F_REQUIRED, 150.0, 1000.0,
     SLIP_TEMPERATURE},
    {"max_pressure", offsetof(ah_sim_config, tank.max_pressure), "Pa", 0, 1e4, 1e8,
     SLIP_PRESSURE},
    {"min_pressure", offsetof(ah_sim_config, tank.min_pressure), "Pa", 0, 1e3, 1e8,
     SLIP_PRESSURE},
    {"wall_conductance", offsetof(ah_sim_config, tank.wall_conductance), "W/K", 0, 0.0, 1e5,
     SLIP_NONE},
    {"ambient_temperature", offsetof(ah_sim_config, tank.ambient_temperature), "K", 0, 150.0,
     600.0, SLIP_TEMPERATURE},
};

static void read_tank(lua_State *L, int idx, const ah_engine *e, ah_sim_config *c)
{
    const char *known[COUNT(tank_fields) + 1];
    field_names(tank_fields, COUNT(tank_fields), NULL, known, COUNT(known));
    idx = lua_absindex(L, idx);
    check_known(L, idx, "tank", known);
    ah_tank_params *tp = &c->tank;
    tp->max_pressure = ah_engine_max_tank_pressure(e);
    tp->ambient_temperature = e->intake_temperature;
    read_numbers(L, idx, "tank", tank_fields, COUNT(tank_fields), c);
    char msg[512];
    if (ah_tank_params_check(tp, msg, sizeof msg)) physics_error(L, msg);
    if (!(c->tank_pressure > tp->min_pressure) || !(c->tank_pressure <= tp->max_pressure))
        field_error(L, "tank.pressure",
                    "tank.pressure = %g Pa is not allowed: the initial pressure must lie above "
                    "tank.min_pressure = %g Pa and at most tank.max_pressure = %g Pa",
                    c->tank_pressure, tp->min_pressure, tp->max_pressure);
}

static const number_field vehicle_fields[] = {
    {"mass", offsetof(ah_vehicle, mass), "kg", F_REQUIRED, 10.0, 1e6, SLIP_MASS},
    {"rolling_coefficient", offsetof(ah_vehicle, rolling_coefficient), "", F_REQUIRED, 0.0, 0.5,
     SLIP_NONE},
    {"frontal_area", offsetof(ah_vehicle, frontal_area), "m^2", F_REQUIRED, 0.01, 50.0,
     SLIP_NONE},
    {"drag_coefficient", offsetof(ah_vehicle, drag_coefficient), "", F_REQUIRED, 0.0, 5.0,
     SLIP_NONE},
    {"air_density", offsetof(ah_vehicle, air_density), "kg/m^3", F_REQUIRED, 0.0, 10.0,
     SLIP_NONE},
    {"wheel_radius", offsetof(ah_vehicle, wheel_radius), "m", F_REQUIRED, 0.05, 5.0,
     SLIP_LENGTH},
    {"driveline_efficiency", offsetof(ah_vehicle, driveline_efficiency), "", F_REQUIRED, 0.01,
     1.0, SLIP_FRACTION},
    {"gravity", offsetof(ah_vehicle, gravity), "m/s^2", 0, 0.0, 100.0, SLIP_NONE},
};

static void read_gear_ratios(lua_State *L, int idx, ah_vehicle *v)
{
    push_table(L, idx, "vehicle", "gear_ratios", 1);
    lua_Integer n = (lua_Integer)lua_rawlen(L, -1);
    if (n < 1 || n > AH_MAX_GEARS)
        field_error(L, "vehicle.gear_ratios",
                    "vehicle.gear_ratios has %d entries: between 1 and %d are allowed", (int)n,
                    AH_MAX_GEARS);
    lua_pushnil(L);
    while (lua_next(L, -2)) {
        lua_pop(L, 1);
        if (!lua_isinteger(L, -1) || lua_tointeger(L, -1) < 1 || lua_tointeger(L, -1) > n)
            field_error(L, "vehicle.gear_ratios",
                        "vehicle.gear_ratios must be a list {k1, k2, ...} with no other keys");
    }
    v->n_gears = (int)n;
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i);
        char p[64];
        snprintf(p, sizeof p, "vehicle.gear_ratios[%d]", (int)i);
        if (lua_type(L, -1) != LUA_TNUMBER) {
            char d[120];
            field_error(L, p, "%s must be a number (overall engine-to-wheel ratio), not %s", p,
                        ah_lua_describe(L, -1, d, sizeof d));
        }
        v->gear_ratios[i - 1] = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

static void read_vehicle(lua_State *L, int idx, ah_vehicle *v)
{
    static const char *const extra[] = {"gear_ratios", NULL};
    const char *known[COUNT(vehicle_fields) + 2];
    field_names(vehicle_fields, COUNT(vehicle_fields), extra, known, COUNT(known));
    idx = lua_absindex(L, idx);
    check_known(L, idx, "vehicle", known);
    ah_vehicle_defaults(v);
    read_numbers(L, idx, "vehicle", vehicle_fields, COUNT(vehicle_fields), v);
    read_gear_ratios(L, idx, v);
    char msg[512];
    if (ah_vehicle_check(v, msg, sizeof msg)) physics_error(L, msg);
}

/* ---- driving cycles ---------------------------------------------------------------------- */

static size_t trace_bytes(const ah_trace *tr)
{
    return tr->n * sizeof(double) * (tr->grade ? 3 : 2);
}

static int trace_gc(lua_State *L)
{
    ah_trace *tr = lua_touserdata(L, 1);
    ah_script_account(ah_script_of(L), -(long long)trace_bytes(tr));
    ah_trace_free(tr);
    return 0;
}

/* A userdata that owns the trace's arrays until the state closes (no leak on errors).  The
 * arrays count against the memory ceiling like the script's own memory. */
static ah_trace *new_trace_box(lua_State *L, size_t n, int grade, const char *path)
{
    ah_trace *tr = lua_newuserdatauv(L, sizeof *tr, 0);
    memset(tr, 0, sizeof *tr);
    if (luaL_newmetatable(L, "airhybrid.trace")) {
        lua_pushcfunction(L, trace_gc);
        lua_setfield(L, -2, "__gc");
        lua_pushliteral(L, "airhybrid.trace (protected)");
        lua_setfield(L, -2, "__metatable");
    }
    lua_setmetatable(L, -2);
    ah_script *S = ah_script_of(L);
    long long bytes = (long long)n * (long long)sizeof(double) * (grade ? 3 : 2);
    /* boxes nothing holds any more give their arrays back first */
    if (ah_script_account(S, bytes) && (lua_gc(L, LUA_GCCOLLECT), ah_script_account(S, bytes)))
        field_error_st(L, AH_ERR_NOMEM, path, "%s: %zu samples (%.0f MiB) do not fit in the memory ceiling of %g "
                             "MiB (--memory-limit)",
                    path, n, (double)bytes / 1048576.0, (double)S->mem_limit / 1048576.0);
    char msg[256];
    if (ah_trace_alloc(tr, n, grade, msg, sizeof msg)) {
        ah_script_account(S, -bytes);
        field_error(L, path, "%s", msg);
    }
    return tr;
}

static void read_array(lua_State *L, int t, const char *path, const char *key, double *dst,
                       size_t n)
{
    lua_getfield(L, t, key);
    for (size_t i = 0; i < n; i++) {
        lua_rawgeti(L, -1, (lua_Integer)i + 1);
        if (lua_type(L, -1) != LUA_TNUMBER) {
            char p[200], d[120];
            snprintf(p, sizeof p, "%s.%s[%zu]", path, key, i + 1);
            field_error(L, p, "%s must be a number, not %s", p,
                        ah_lua_describe(L, -1, d, sizeof d));
        }
        dst[i] = lua_tonumber(L, -1);
        lua_pop(L, 1);
    }
    lua_pop(L, 1);
}

/* Samples the most a cycle may have (about 1.2 GB of arrays, beyond any memory ceiling). */
#define TRACE_MAX_SAMPLES 50000000.0

/* "cycle: sample 4: time ..." from ah_trace_check, as "cycle.time[4]: ..." with its line. */
static int trace_error(lua_State *L, const char *path, const char *msg)
{
    const char *q = strstr(msg, ": sample ");
    if (q) {
        unsigned long i = strtoul(q + 9, NULL, 10);
        const char *what = strstr(q, ": time ")    ? "time"
                           : strstr(q, ": speed ") ? "speed"
                                                   : "grade";
        char p[200];
        snprintf(p, sizeof p, "%s.%s[%lu]", path, what, i);
        return field_error(L, p, "%s", msg);
    }
    return field_error(L, path, "%s", msg);
}

/* Keeps the trace box at `box` alive: with ref, until the scenario that holds *ref is freed
 * (a run's arrays go when the run ends, issue 12: a loop of runs kept every one); without,
 * until the state closes.  Pops everything from box up. */
static void keep_box(lua_State *L, int box, int *ref)
{
    lua_pushvalue(L, box);
    int r = luaL_ref(L, LUA_REGISTRYINDEX);
    if (ref) {
        if (*ref > 0) luaL_unref(L, LUA_REGISTRYINDEX, *ref);
        *ref = r;
    }
    lua_settop(L, box - 1);
}

static void trace_from_table(lua_State *L, int idx, const char *path, double dt, ah_trace *out,
                             int *ref)
{
    static const char *const known[] = {"name", "time", "speed", "grade", "fn", "duration",
                                        "step", NULL};
    idx = lua_absindex(L, idx);
    check_known(L, idx, path, known);
    lua_getfield(L, idx, "fn");
    int is_fn = lua_isfunction(L, -1);
    lua_pop(L, 1);
    char msg[512];
    if (is_fn) {
        /* a function of time, sampled at the time step */
        double dur = 0.0, step = dt;
        get_number(L, idx, path, "duration", "s", 1, &dur);
        get_number(L, idx, path, "step", "s", 0, &step);
        char p[200];
        if (!(dur > 0.0)) {
            snprintf(p, sizeof p, "%s.duration", path);
            field_error(L, p, "%s = %g s is not allowed: it must be positive", p, dur);
        }
        if (!(step > 0.0)) {
            snprintf(p, sizeof p, "%s.step", path);
            field_error(L, p, "%s = %g s is not allowed: it must be positive", p, step);
        }
        double ns = ceil(dur / step - 1e-9) + 1.0;
        if (!(ns <= TRACE_MAX_SAMPLES))
            field_error(L, path,
                        "%s: duration / step = %g / %g gives %.3g samples: at most %.0f are "
                        "allowed",
                        path, dur, step, ns, TRACE_MAX_SAMPLES);
        size_t n = (size_t)ns;
        ah_trace *tr = new_trace_box(L, n, 1, path);
        int box = lua_gettop(L);
        for (size_t i = 0; i < n; i++) {
            double t = i + 1 == n ? dur : (double)i * step;
            lua_getfield(L, idx, "fn");
            lua_pushnumber(L, t);
            lua_call(L, 1, 2);
            if (lua_type(L, -2) != LUA_TNUMBER) {
                char d[120];
                field_error(L, path, "%s.fn(%g) returned %s, not a speed in m/s", path, t,
                            ah_lua_describe(L, -2, d, sizeof d));
            }
            if (!lua_isnil(L, -1) && lua_type(L, -1) != LUA_TNUMBER) {
                char d[120];
                field_error(L, path, "%s.fn(%g) returned the grade %s, not a number", path, t,
                            ah_lua_describe(L, -1, d, sizeof d));
            }
            tr->t[i] = t;
            tr->v[i] = lua_tonumber(L, -2);
            tr->grade[i] = lua_type(L, -1) == LUA_TNUMBER ? lua_tonumber(L, -1) : 0.0;
            lua_pop(L, 2);
        }
        if (ah_trace_check(tr, path, msg, sizeof msg)) field_error(L, path, "%s.fn: %s", path, msg);
        *out = *tr;
        keep_box(L, box, ref);
        return;
    }
    lua_getfield(L, idx, "time");
    lua_getfield(L, idx, "speed");
    if (!lua_istable(L, -2) || !lua_istable(L, -1))
        field_error(L, path, "%s needs the arrays time (s) and speed (m/s), or fn and duration",
                    path);
    size_t n = lua_rawlen(L, -2), nv = lua_rawlen(L, -1);
    lua_pop(L, 2);
    if (n != nv)
        field_error(L, path, "%s: time has %zu samples and speed %zu: they must match", path, n,
                    nv);
    if ((double)n > TRACE_MAX_SAMPLES)
        field_error(L, path, "%s: %zu samples: at most %.0f are allowed", path, n,
                    TRACE_MAX_SAMPLES);
    lua_getfield(L, idx, "grade");
    int grade = lua_istable(L, -1);
    if (grade && lua_rawlen(L, -1) != n)
        field_error(L, path, "%s: grade has %zu samples, time %zu: they must match", path,
                    (size_t)lua_rawlen(L, -1), n);
    if (!grade && !lua_isnil(L, -1)) {
        char p[200], d[120];
        snprintf(p, sizeof p, "%s.grade", path);
        field_error(L, p, "%s must be an array of grades (rise over run), not %s", p,
                    ah_lua_describe(L, -1, d, sizeof d));
    }
    lua_pop(L, 1);
    ah_trace *tr = new_trace_box(L, n, grade, path);
    int box = lua_gettop(L);
    read_array(L, idx, path, "time", tr->t, n);
    read_array(L, idx, path, "speed", tr->v, n);
    if (grade) read_array(L, idx, path, "grade", tr->grade, n);
    if (ah_trace_check(tr, path, msg, sizeof msg)) trace_error(L, path, msg);
    *out = *tr;
    keep_box(L, box, ref);
}

typedef struct {
    const char *path;
    double dt;
    ah_trace *out;
    ah_scenario *sc;
    char base_dir[PATH_MAX]; /* a relative CSV path in the table starts here ("": the cwd) */
    int *trace_ref;          /* where the trace box's ref goes (NULL: kept with the state) */
} check_args;

/* The directory a scenario's relative paths start from, resolved: the scenario file's, or
 * for a table given to airhybrid.run, the directory of the script that called it. */
static void scenario_dir(lua_State *L, const ah_scenario *sc, char *out)
{
    char dir[PATH_MAX] = "";
    lua_Debug ar;
    if (sc->path[0]) {
        snprintf(dir, sizeof dir, "%s", sc->path);
    } else {
        for (int level = 1; lua_getstack(L, level, &ar); level++) {
            lua_getinfo(L, "S", &ar);
            if (ar.source[0] == '@') {
                snprintf(dir, sizeof dir, "%s", ar.source + 1);
                break;
            }
        }
    }
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    if (!realpath(dir, out)) out[0] = '\0';
}

/* t.cycle, when it is a relative file name, as dir/name (dir absolute). */
static void anchor_one(lua_State *L, int t, const char *dir)
{
    lua_pushliteral(L, "cycle");
    if (lua_rawget(L, t) == LUA_TSTRING) {
        const char *s = lua_tostring(L, -1);
        if (s[0] != '/' && ah_trace_is_file_name(s)) {
            lua_pushliteral(L, "cycle");
            lua_pushfstring(L, "%s/%s", dir, s);
            lua_rawset(L, t);
        }
    }
    lua_pop(L, 1);
}

void ah_lua_anchor_cycle(lua_State *L, int idx, const char *file)
{
    idx = lua_absindex(L, idx);
    if (!lua_istable(L, idx)) return;
    char dir[PATH_MAX], real[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", file);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    if (!realpath(dir, real)) return; /* the file was just read from there: cannot happen */
    anchor_one(L, idx, real);
    lua_Unsigned n = lua_rawlen(L, idx); /* a list of scenarios: each entry */
    for (lua_Unsigned i = 1; i <= n && i <= 100000; i++) {
        if (lua_rawgeti(L, idx, (lua_Integer)i) == LUA_TTABLE) anchor_one(L, lua_gettop(L), real);
        lua_pop(L, 1);
    }
}

/* Arguments: the cycle value, the check_args (light userdata). */
static int trace_protected(lua_State *L)
{
    check_args *a = lua_touserdata(L, 2);
    lua_settop(L, 1);
    int ty = lua_type(L, 1);
    if (ty == LUA_TTABLE) {
        trace_from_table(L, 1, a->path, a->dt, a->out, a->trace_ref);
        return 0;
    }
    if (ty != LUA_TSTRING) {
        char d[120];
        field_error(L, a->path,
                    "%s must be a cycle table, a shipped cycle name or a CSV path, not the %s %s",
                    a->path, lua_typename(L, ty), ah_lua_describe(L, 1, d, sizeof d));
    }
    const char *s = lua_tostring(L, 1);
    /* the library through the require saved at start-up, not a global the script may have
     * replaced */
    ah_lua_push_require(L);
    lua_pushstring(L, "airhybrid");
    lua_call(L, 1, 1);
    if (!lua_istable(L, -1))
        field_error(L, a->path, "%s: the airhybrid module is not a table (package.loaded was "
                                "changed?)",
                    a->path);
    lua_getfield(L, -1, "cycles");
    if (!lua_istable(L, -1))
        field_error(L, a->path, "%s: airhybrid.cycles is not a table", a->path);
    int csv = ah_trace_is_file_name(s);
    lua_getfield(L, -1, csv ? "csv" : "named");
    if (csv && s[0] != '/' && a->base_dir[0]) /* relative to the file that names it */
        lua_pushfstring(L, "%s/%s", a->base_dir, s);
    else
        lua_pushvalue(L, 1);
    lua_call(L, 1, 1);
    trace_from_table(L, -1, a->path, a->dt, a->out, a->trace_ref);
    return 0;
}

/* Runs f(value at idx, a) protected, as a budget level of its own; returns the pcall's code
 * with the error on the top of the stack (nothing pushed on success). */
static int run_checked_rc(lua_State *L, lua_CFunction f, int idx, check_args *a)
{
    ah_script *S = ah_script_of(L);
    idx = lua_absindex(L, idx);
    lua_pushcfunction(L, ah_lua_msgh);
    int msgh = lua_gettop(L);
    lua_pushcfunction(L, f);
    lua_pushvalue(L, idx);
    lua_pushlightuserdata(L, a);
    int level = ah_budget_enter(S, AH_ENTRY_LOAD);
    int rc = ah_lua_pcall(L, 2, 0, msgh);
    if (rc == LUA_ERRMEM) {
        char m[512];
        ah_script_error(L, rc, S->budget_hits, m, sizeof m);
        lua_pushstring(L, m);
        ah_lua_tag_error(L, AH_ERR_NOMEM);
    }
    ah_budget_leave(S, level);
    lua_remove(L, msgh);
    return rc;
}

/* The same, raising its error. */
static void run_checked(lua_State *L, lua_CFunction f, int idx, check_args *a)
{
    if (run_checked_rc(L, f, idx, a) != LUA_OK) lua_error(L);
}

void ah_lua_trace(lua_State *L, int idx, const char *path, double dt, ah_trace *out)
{
    check_args a = {path, dt, out, NULL, "", NULL};
    run_checked(L, trace_protected, idx, &a);
}

/* ---- the scenario ------------------------------------------------------------------------ */

/* strategy:init(scenario, cycle), called by the simulation, as a budget level of its own.
 * Upvalue 1: the strategy table; arguments: the proxy (ignored), the scenario and the resolved
 * cycle (script_strategy_cycle.c). */
static int budgeted_init(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    lua_settop(L, 3);
    lua_pushcfunction(L, ah_lua_msgh); /* 4 */
    lua_pushvalue(L, lua_upvalueindex(1));
    lua_getfield(L, -1, "init");       /* 5 table, 6 init */
    lua_insert(L, 5);                  /* 5 init, 6 table */
    lua_pushvalue(L, 2);
    lua_pushvalue(L, 3);
    int level = ah_budget_enter(S, AH_ENTRY_INIT);
    int rc = ah_lua_pcall(L, 3, 0, 4);
    if (rc == LUA_ERRMEM) {
        char m[512];
        ah_script_error(L, rc, S->budget_hits, m, sizeof m);
        lua_pushstring(L, m);
        ah_lua_tag_error(L, AH_ERR_NOMEM);
    }
    ah_budget_leave(S, level);
    if (rc != LUA_OK) return lua_error(L);
    return 0;
}

/* The smallest spacing of the cycle's samples (s) and the (1-based) sample that ends it. */
static double min_spacing(const ah_trace *tr, size_t *at)
{
    double m = INFINITY;
    *at = 0;
    for (size_t i = 1; i < tr->n; i++)
        if (tr->t[i] - tr->t[i - 1] < m) {
            m = tr->t[i] - tr->t[i - 1];
            *at = i + 1;
        }
    return m;
}

/* ---- the scenario: its stages ------------------------------------------------------------ */

static void read_name(lua_State *L, int idx, ah_scenario *sc)
{
    char d[120];
    lua_getfield(L, idx, "name");
    if (lua_type(L, -1) == LUA_TSTRING) {
        size_t len;
        const char *nm = lua_tolstring(L, -1, &len);
        int printable = len > 0 && len < sizeof sc->name;
        for (size_t i = 0; printable && i < len; i++)
            printable = (unsigned char)nm[i] >= 0x20 && nm[i] != 0x7f;
        /* the name is drawn in figures and written into HTML and JSON: well-formed UTF-8 */
        if (!printable || !ah_utf8_valid(nm, len))
            field_error(L, "name",
                        "name = %s is not allowed: 1 to %zu bytes of printable UTF-8 text are",
                        ah_lua_describe(L, -1, d, sizeof d), sizeof sc->name - 1);
        snprintf(sc->name, sizeof sc->name, "%s", nm);
    } else if (!lua_isnil(L, -1)) {
        field_error(L, "name", "name must be a string, not %s",
                    ah_lua_describe(L, -1, d, sizeof d));
    }
    lua_pop(L, 1);
    lua_getfield(L, idx, "description");
    if (!lua_isnil(L, -1) && lua_type(L, -1) != LUA_TSTRING)
        field_error(L, "description", "description must be a string, not %s",
                    ah_lua_describe(L, -1, d, sizeof d));
    lua_pop(L, 1);
}

static const number_field driveline_fields[] = {
    {"clutch_slip_speed", offsetof(ah_driveline, clutch_slip_speed), "rad/s", 0, 0.0, 1000.0,
     SLIP_SPEED},
};

/* 0 means one time step (driver.c); anything else is a time constant a driver could have. */
static const number_field driver_fields[] = {
    {"response_time", offsetof(ah_driver_params, response_time), "s", F_ZERO_OK, 1e-3, 1000.0,
     SLIP_TIME},
    {"integral_time", offsetof(ah_driver_params, integral_time), "s", F_ZERO_OK, 1e-3, 1e5,
     SLIP_TIME},
};

static const number_field dt_field = {"dt", offsetof(ah_sim_config, dt), "s", 0, 1e-4, 100.0,
                                      SLIP_TIME};

/* engine, tank, vehicle, driveline, driver: each validated, then checked by its physics. */
static void read_sections(lua_State *L, int idx, ah_sim_config *c)
{
    push_table(L, idx, "", "engine", 1);
    ah_lua_engine(L, -1, "engine", &c->engine, &c->charging_valve);
    lua_pop(L, 1);
    if (push_table(L, idx, "", "tank", c->charging_valve)) read_tank(L, -1, &c->engine, c);
    lua_pop(L, 1);
    push_table(L, idx, "", "vehicle", 1);
    read_vehicle(L, -1, &c->vehicle);
    lua_pop(L, 1);
    if (push_table(L, idx, "", "driveline", 0)) {
        static const char *const extra[] = {"fuel_cutoff", NULL};
        const char *known[COUNT(driveline_fields) + 2];
        field_names(driveline_fields, COUNT(driveline_fields), extra, known, COUNT(known));
        check_known(L, -1, "driveline", known);
        read_numbers(L, lua_gettop(L), "driveline", driveline_fields, COUNT(driveline_fields),
                     &c->driveline);
        get_bool(L, lua_gettop(L), "driveline", "fuel_cutoff", &c->driveline.fuel_cutoff);
        char msg[256];
        if (ah_driveline_check(&c->driveline, msg, sizeof msg)) physics_error(L, msg);
    }
    lua_pop(L, 1);
    if (push_table(L, idx, "", "driver", 0)) {
        const char *known[COUNT(driver_fields) + 1];
        field_names(driver_fields, COUNT(driver_fields), NULL, known, COUNT(known));
        check_known(L, -1, "driver", known);
        read_numbers(L, lua_gettop(L), "driver", driver_fields, COUNT(driver_fields),
                     &c->driver);
    }
    lua_pop(L, 1);
}

/* dt (default AH_SIM_DT_DEFAULT, set by ah_sim_config_defaults), then the cycle, which a function of time is sampled at; a dt coarser
 * than the cycle's samples needs allow_coarse_dt; the number of steps is bounded. */
static void read_time_and_cycle(lua_State *L, int idx, check_args *a)
{
    ah_scenario *sc = a->sc;
    ah_sim_config *c = &sc->config;
    lua_getfield(L, idx, "dt");
    if (!lua_isnil(L, -1)) {
        char d[120];
        if (lua_type(L, -1) != LUA_TNUMBER)
            field_error(L, "dt", "dt must be a number (s), not %s",
                        ah_lua_describe(L, -1, d, sizeof d));
        c->dt = lua_tonumber(L, -1);
        if (!(c->dt > 0.0) || !isfinite(c->dt))
            field_error(L, "dt", "dt = %g s is not allowed: the time step must be positive and "
                                 "finite",
                        c->dt);
        check_plausible(L, "", &dt_field, c->dt);
    }
    lua_pop(L, 1);
    int coarse = 0;
    get_bool(L, idx, "", "allow_coarse_dt", &coarse);

    lua_getfield(L, idx, "cycle");
    if (lua_isnil(L, -1)) field_error(L, "cycle", "cycle is missing (a driving cycle)");
    check_args ca = *a;
    ca.path = "cycle";
    ca.dt = c->dt;
    ca.out = &sc->trace;
    ca.trace_ref = &sc->trace_ref;
    run_checked(L, trace_protected, -1, &ca);
    lua_pop(L, 1);
    c->trace = &sc->trace;
    size_t at;
    double gap = min_spacing(&sc->trace, &at);
    if (!coarse && c->dt > gap * (1.0 + 1e-9))
        field_error(L, "dt",
                    "dt = %g s is not allowed: it is larger than the cycle's sample spacing of "
                    "%g s (samples %zu and %zu, at t = %g s), so steps would skip parts of the "
                    "trace; set allow_coarse_dt = true to allow it",
                    c->dt, gap, at - 1, at, sc->trace.t[at - 1]);
    double duration = sc->trace.t[sc->trace.n - 1] - sc->trace.t[0];
    double steps = ceil(duration / c->dt - 1e-9);
    double most = ah_script_max_steps(ah_script_of(L));
    if (steps > most)
        field_error(L, "dt",
                    "the run would take %.4g steps (a cycle of %g s at dt = %g s): at most %.4g "
                    "are allowed (--max-steps N raises the limit)",
                    steps, duration, c->dt, most);
}

/* strategy = function(s) or {step = function(s), init = function(self, scenario)?}. */
static void read_strategy(lua_State *L, int idx, ah_scenario *sc)
{
    char d[120];
    lua_getfield(L, idx, "strategy");
    int ty = lua_type(L, -1);
    sc->strategy_obj = LUA_NOREF;
    if (ty == LUA_TFUNCTION) {
        sc->strategy_ref = luaL_ref(L, LUA_REGISTRYINDEX);
        return;
    }
    if (ty != LUA_TTABLE)
        field_error(L, "strategy",
                    "strategy must be a function (state) -> mode, gear or a table with a step "
                    "function, not %s",
                    ty == LUA_TNIL ? "missing" : ah_lua_describe(L, -1, d, sizeof d));
    int t = lua_gettop(L);
    lua_getfield(L, t, "step");
    if (!lua_isfunction(L, -1))
        field_error(L, "strategy", "strategy must be a function or a table with a step "
                                   "function; its step is %s",
                    ah_lua_describe(L, -1, d, sizeof d));
    sc->strategy_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    lua_getfield(L, t, "init");
    int has_init = lua_isfunction(L, -1);
    if (!has_init && !lua_isnil(L, -1))
        field_error(L, "strategy.init", "strategy.init must be a function, not %s",
                    ah_lua_describe(L, -1, d, sizeof d));
    lua_pop(L, 1);
    if (has_init) {
        /* the simulation calls obj:init(scenario, cycle); a proxy whose init is budgeted (the rest
         * of the table is reached through __index) */
        lua_createtable(L, 0, 1);
        lua_pushvalue(L, t);
        lua_pushcclosure(L, budgeted_init, 1);
        lua_setfield(L, -2, "init");
        lua_createtable(L, 0, 2);
        lua_pushvalue(L, t);
        lua_setfield(L, -2, "__index");
        lua_pushliteral(L, "the strategy (protected)");
        lua_setfield(L, -2, "__metatable");
        lua_setmetatable(L, -2);
        lua_replace(L, t);
    }
    sc->strategy_obj = luaL_ref(L, LUA_REGISTRYINDEX);
}

/* report = { signals = {"NAME", ...} }: the signals the run report's signals figure draws
 * (`airhybrid run --report`; the command's --signals wins), 1 to AH_SCENARIO_REPORT_SIGNALS
 * names, each once; that the strategy logs them is checked once it has (cli_run.c). */
static void read_report(lua_State *L, int idx, ah_scenario *sc)
{
    static const char *const known[] = {"signals", NULL};
    char d[120], p[40];
    sc->n_report_signals = 0;
    lua_getfield(L, idx, "report"); /* stack now: ..., report */
    if (lua_isnil(L, -1)) {
        lua_pop(L, 1);
        return;
    }
    if (!lua_istable(L, -1))
        field_error(L, "report", "report = %s is not allowed: a table { signals = {\"NAME\", "
                                 "...} } is", ah_lua_describe(L, -1, d, sizeof d));
    check_known(L, -1, "report", known);
    lua_getfield(L, -1, "signals"); /* stack now: ..., report, signals */
    lua_Integer n = lua_istable(L, -1) ? (lua_Integer)lua_rawlen(L, -1) : 0;
    if (!lua_isnil(L, -1) && (n < 1 || n > AH_SCENARIO_REPORT_SIGNALS))
        field_error(L, "report.signals",
                    "report.signals = %s is not allowed: a list of 1 to %d names of signals "
                    "the strategy logs is", ah_lua_describe(L, -1, d, sizeof d),
                    AH_SCENARIO_REPORT_SIGNALS);
    for (lua_Integer i = 1; i <= n; i++) {
        lua_rawgeti(L, -1, i); /* stack now: ..., report, signals, name */
        size_t len = 0;
        const char *v = lua_type(L, -1) == LUA_TSTRING ? lua_tolstring(L, -1, &len) : NULL;
        snprintf(p, sizeof p, "report.signals[%d]", (int)i);
        if (!v || len == 0 || len >= AH_SIM_SIGNAL_NAME || strlen(v) != len)
            field_error(L, p, "%s = %s is not allowed: the name of a signal the strategy logs "
                              "(1 to %d characters) is", p, ah_lua_describe(L, -1, d, sizeof d),
                        AH_SIM_SIGNAL_NAME - 1);
        for (int k = 0; k < sc->n_report_signals; k++)
            if (strcmp(sc->report_signals[k], v) == 0)
                field_error(L, p, "%s = \"%s\" is not allowed: report.signals[%d] names it "
                                  "already", p, v, k + 1);
        memcpy(sc->report_signals[sc->n_report_signals++], v, len + 1);
        lua_pop(L, 1);
    }
    lua_pop(L, 2);
}

/* The scenario table at 1 -> a->sc, stage by stage in the order of the data flow. */
static int scenario_protected(lua_State *L)
{
    static const char *const known[] = {"name", "description", "engine", "tank", "vehicle",
                                        "driveline", "driver", "cycle", "strategy", "dt",
                                        "allow_coarse_dt", "expect_trace_misses", "expect",
                                        "compare", "tags", "report", NULL};
    check_args *a = lua_touserdata(L, 2);
    ah_scenario *sc = a->sc;
    const int idx = 1;
    lua_settop(L, 1);
    if (!lua_istable(L, idx))
        luaL_error(L, "%s: a scenario file must return a table (it returned %s)",
                   sc->path[0] ? sc->path : "scenario", luaL_typename(L, idx));
    check_known(L, idx, "", known);
    ah_sim_config_defaults(&sc->config);
    read_name(L, idx, sc);
    read_sections(L, idx, &sc->config);
    read_time_and_cycle(L, idx, a);
    /* a scenario about a car that cannot follow its trace (a test of the limits) says so:
     * no warning, and `airhybrid test` does not fail it for the misses */
    get_bool(L, idx, "", "expect_trace_misses", &sc->config.expect_trace_misses);
    read_strategy(L, idx, sc);
    read_report(L, idx, sc);
    lua_pushvalue(L, idx);
    sc->table_ref = luaL_ref(L, LUA_REGISTRYINDEX);
    return 0;
}

void ah_lua_scenario(lua_State *L, int idx, ah_scenario *sc)
{
    check_args a = {"", 0.0, NULL, sc, "", NULL};
    scenario_dir(L, sc, a.base_dir);
    if (run_checked_rc(L, scenario_protected, idx, &a) != LUA_OK) {
        /* what the stages took before the failing one (the cycle's arrays, the strategy) is
         * released now, not when the state closes: a script may loop over failing runs */
        ah_scenario_free(ah_script_of(L), sc);
        lua_error(L);
    }
}

typedef struct {
    const char *path;
    ah_scenario *sc;
    int index; /* < 0: the file is one scenario; else the entry of its list */
    int count; /* ah_script_count_scenarios: the list's length, 0 for anything else */
} load_args;

/* The list entry a->index of the value at the top, replaced by the entry's table, with its
 * name in a->sc: the entries as `airhybrid test` sees them (expect.entries), so both
 * commands agree on names and on what counts as a list. */
static void pick_entry(lua_State *L, load_args *a)
{
    int v = lua_gettop(L);
    ah_lua_push_require(L);
    lua_pushstring(L, "airhybrid.expect");
    lua_call(L, 1, 1);
    lua_getfield(L, -1, "entries");
    lua_pushvalue(L, v);
    lua_pushstring(L, a->path);
    lua_call(L, 2, 2);
    if (!lua_istable(L, -2))
        luaL_error(L, "%s: %s", a->path, lua_tostring(L, -1) ? lua_tostring(L, -1) : "?");
    if (lua_rawgeti(L, -2, a->index + 1) != LUA_TTABLE)
        luaL_error(L, "%s: it holds no scenario number %d", a->path, a->index + 1);
    lua_getfield(L, -1, "name");
    snprintf(a->sc->name, sizeof a->sc->name, "%s", lua_tostring(L, -1) ? lua_tostring(L, -1) : "?");
    lua_pop(L, 1);
    lua_getfield(L, -1, "table");
    lua_replace(L, v);
    lua_settop(L, v);
}

static int load_protected(lua_State *L)
{
    load_args *a = lua_touserdata(L, 1);
    ah_script *S = ah_script_of(L);
    if (ah_script_loadfile(S, a->path) != LUA_OK) return lua_error(L);
    lua_call(L, 0, 1);
    if (a->index >= 0) pick_entry(L, a);
    ah_lua_apply_overrides(L, -1);
    ah_lua_scenario(L, -1, a->sc);
    return 0;
}

/* A list: a table whose first element is a table and which is no scenario itself (none of
 * the fields a scenario has), as expect.entries decides. */
static int count_protected(lua_State *L)
{
    load_args *a = lua_touserdata(L, 1);
    ah_script *S = ah_script_of(L);
    if (ah_script_loadfile(S, a->path) != LUA_OK) return lua_error(L);
    lua_call(L, 0, 1);
    if (!lua_istable(L, -1) || lua_rawgeti(L, -1, 1) != LUA_TTABLE) return 0;
    static const char *const own[] = {"engine", "vehicle", "cycle", "strategy", "expect"};
    for (size_t i = 0; i < COUNT(own); i++) {
        lua_pushstring(L, own[i]);
        if (lua_rawget(L, 2) != LUA_TNIL) return 0;
        lua_pop(L, 1);
    }
    a->count = (int)luaL_len(L, 2);
    return 0;
}

void ah_script_count_scenarios(ah_script *S, const char *path, int *n)
{
    lua_State *L = S->L;
    *n = 0;
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    ah_script_add_root(S, dir);
    int top = lua_gettop(L);
    load_args a = {path, NULL, -1, 0};
    lua_pushcfunction(L, count_protected);
    lua_pushlightuserdata(L, &a);
    if (ah_lua_pcall(L, 1, 0, 0) == LUA_OK) *n = a.count;
    lua_settop(L, top);
}

ah_status ah_script_load_scenario(ah_script *S, const char *path, ah_scenario *sc, char *err,
                                  size_t errsz)
{
    return ah_script_load_scenario_at(S, path, -1, sc, err, errsz);
}

ah_status ah_script_load_scenario_at(ah_script *S, const char *path, int index, ah_scenario *sc,
                                     char *err, size_t errsz)
{
    lua_State *L = S->L;
    memset(sc, 0, sizeof *sc);
    sc->table_ref = sc->strategy_ref = sc->strategy_obj = LUA_NOREF;
    snprintf(sc->path, sizeof sc->path, "%s", path);
    const char *base = strrchr(path, '/');
    snprintf(sc->name, sizeof sc->name, "%s", base ? base + 1 : path);
    char *dot = strrchr(sc->name, '.');
    if (dot && strcmp(dot, ".lua") == 0) *dot = '\0';
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    ah_script_add_root(S, dir);
    S->print_stderr = 1; /* stdout carries the run's JSON or CSV */
    S->unknown_field[0] = S->unknown_hint[0] = '\0';

    lua_pushcfunction(L, load_protected);
    load_args a = {path, sc, index, 0};
    lua_pushlightuserdata(L, &a);
    ah_status st = ah_script_pcall(S, 1, 0, AH_ENTRY_NONE, err, errsz);
    if (st) ah_scenario_free(S, sc);
    return st;
}

void ah_scenario_free(ah_script *S, ah_scenario *sc)
{
    if (!S || !sc) return;
    luaL_unref(S->L, LUA_REGISTRYINDEX, sc->table_ref);
    luaL_unref(S->L, LUA_REGISTRYINDEX, sc->strategy_ref);
    luaL_unref(S->L, LUA_REGISTRYINDEX, sc->strategy_obj);
    if (sc->trace_ref > 0) {
        /* The box may outlive the run (a strategy can keep s.cycle, whose views hold it), so
         * the collector frees it; but its arrays live outside Lua's heap, where the collector
         * does not see them, and a loop of runs would not make it collect (issue 12 item 1):
         * the step below counts them as if they were allocated, so that the collector keeps
         * pace with the runs. */
        lua_rawgeti(S->L, LUA_REGISTRYINDEX, sc->trace_ref);
        ah_trace *tr = luaL_testudata(S->L, -1, "airhybrid.trace");
        size_t kib = tr ? trace_bytes(tr) / 1024 : 0;
        lua_pop(S->L, 1);
        luaL_unref(S->L, LUA_REGISTRYINDEX, sc->trace_ref);
        if (kib > 0) lua_gc(S->L, LUA_GCSTEP, kib > INT_MAX ? INT_MAX : (int)kib);
    }
    sc->table_ref = sc->strategy_ref = sc->strategy_obj = sc->trace_ref = LUA_NOREF;
    memset(&sc->trace, 0, sizeof sc->trace); /* the arrays were the box's */
}
