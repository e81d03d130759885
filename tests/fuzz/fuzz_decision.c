/* fuzz_decision.c — libFuzzer target (c): the strategy-decision path.  The input is decoded into
 * the values a strategy returns at each step (nil, booleans, integers, any double including NaN
 * and infinities, mode names and other strings, tables of decision and valve-event fields,
 * nested), and a two-step simulation is run with them: every decision is either refused with a
 * message naming the strategy, or run by the physics (arbitrary valve events included) without
 * a crash, undefined behaviour or a non-finite output.  Build with -DAH_FUZZ=ON. */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "script_internal.h"

int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static const char fixture[] =
    "local airhybrid = require 'airhybrid'\n"
    "local P = airhybrid.presets\n"
    "return {\n"
    "    name = 'fuzz_decision',\n"
    "    engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),\n"
    "    cycle = { time = { 0, 1, 2 }, speed = { 0, 4, 12 } }, dt = 1,\n"
    "    strategy = function(s)\n"
    "        local r = FUZZ[s.step + 1]\n"
    "        return r[1], r[2], r[3]\n"
    "    end,\n"
    "}\n";

static ah_script *S;
static ah_scenario sc;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc, (void)argv;
    static char dir[64] = "/tmp/ah_fuzz_decision_XXXXXX";
    char path[128], err[4096];
    if (!mkdtemp(dir)) abort();
    snprintf(path, sizeof path, "%s/fixture.lua", dir);
    FILE *f = fopen(path, "wb");
    if (!f) abort();
    fputs(fixture, f);
    fclose(f);
    ah_script_opts o;
    ah_script_opts_defaults(&o);
    o.memory_limit = (size_t)64 << 20;
    o.call_budget = 0.2;
    if (ah_script_new(&S, &o, err, sizeof err)) abort();
    if (ah_script_load_scenario(S, path, &sc, err, sizeof err)) {
        fprintf(stderr, "%s\n", err);
        abort();
    }
    unlink(path);
    rmdir(dir);
    return 0;
}

typedef struct {
    const uint8_t *p, *end;
} input;

static unsigned byte(input *in)
{
    return in->p < in->end ? *in->p++ : 0;
}

static void bytes(input *in, void *out, size_t n)
{
    memset(out, 0, n);
    size_t k = (size_t)(in->end - in->p) < n ? (size_t)(in->end - in->p) : n;
    memcpy(out, in->p, k);
    in->p += k;
}

static const char *const words[] = {
    "off", "idle", "cutoff", "conventional", "motor", "pump", "supercharge", "undercharge",
    "mode", "gear", "fallback", "strict", "controls", "charging_open", "charging_close",
    "charging_close_pressure", "intake_close", "exhaust_open", "exhaust_close",
    "intake_pressure", "fuel_mass", "Pump", "", "gaer", "pump\0x"};
#define NWORDS (sizeof words / sizeof words[0])

/* Pushes one value decoded from the input. */
static void push_value(lua_State *L, input *in, int depth)
{
    unsigned op = byte(in);
    switch (op % 11) {
    case 0: lua_pushnil(L); break;
    case 1: lua_pushboolean(L, byte(in) & 1); break;
    case 2: lua_pushinteger(L, (lua_Integer)(int8_t)byte(in)); break; /* gears, -128..127 */
    case 3: {
        int64_t i;
        bytes(in, &i, sizeof i);
        lua_pushinteger(L, (lua_Integer)i);
        break;
    }
    case 4: { /* any bit pattern: NaN, infinities, subnormals */
        double x;
        bytes(in, &x, sizeof x);
        lua_pushnumber(L, x);
        break;
    }
    case 5: /* a plausible number for a valve event or a pressure */
        lua_pushnumber(L, ((double)(int8_t)byte(in)) * pow(10.0, (double)((int)byte(in) % 16 - 8)));
        break;
    case 6: {
        unsigned w = byte(in) % NWORDS;
        lua_pushlstring(L, words[w], w == NWORDS - 1 ? 6 : strlen(words[w]));
        break;
    }
    case 7: {
        char s[32];
        size_t n = byte(in) % sizeof s;
        bytes(in, s, n);
        lua_pushlstring(L, s, n);
        break;
    }
    case 8:
    case 9: { /* a table of fields */
        unsigned n = byte(in) % 6;
        lua_createtable(L, 0, (int)n);
        for (unsigned i = 0; i < n && depth < 3; i++) {
            if (op % 11 == 8) lua_pushstring(L, words[byte(in) % (NWORDS - 1)]);
            else push_value(L, in, depth + 1);
            push_value(L, in, depth + 1);
            if (lua_isnil(L, -2) || (lua_type(L, -2) == LUA_TNUMBER && isnan(lua_tonumber(L, -2))))
                lua_pop(L, 2); /* not a valid key */
            else
                lua_rawset(L, -3);
        }
        break;
    }
    default: lua_pushcfunction(L, ah_lua_msgh); break; /* a function, of all things */
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    input in = {data, data + size};
    lua_State *L = S->L;
    int top = lua_gettop(L);
    lua_createtable(L, 2, 0);
    for (int step = 1; step <= 2; step++) {
        lua_createtable(L, 3, 0);
        for (int k = 1; k <= 3; k++) {
            push_value(L, &in, 0);
            lua_rawseti(L, -2, k);
        }
        lua_rawseti(L, -2, step);
    }
    lua_setglobal(L, "FUZZ");
    ah_sim_summary sum;
    char err[4096] = "";
    ah_status rc = ah_script_simulate(S, &sc, NULL, NULL, &sum, err, sizeof err);
    if (rc != AH_OK && err[0] == '\0') abort();
    if (rc == AH_OK && (!isfinite(sum.fuel_mass) || !isfinite(sum.tank_final_pressure) ||
                        !isfinite(sum.distance)))
        abort();
    if (lua_gettop(L) != top) abort(); /* the stack is balanced whatever happened */
    lua_gc(L, LUA_GCSTEP, 0);
    return 0;
}
