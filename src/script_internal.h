/* script_internal.h — shared between the script_*.c files (the Lua boundary) only. */
#ifndef AH_SCRIPT_INTERNAL_H
#define AH_SCRIPT_INTERNAL_H

#include <limits.h>

#include <lauxlib.h>
#include <lua.h>
#include <lualib.h>

#include "script.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define AH_MAX_ROOTS 12
#define AH_MAX_LOADED 32

struct ah_script {
    lua_State *L;
    ah_script_opts opts;
    size_t mem, mem_peak, mem_limit;
    int mem_exceeded;
    int nroots;
    char roots[AH_MAX_ROOTS][PATH_MAX]; /* readable directories, resolved */
    int nloaded;
    char loaded[AH_MAX_LOADED][PATH_MAX]; /* files run so far (to locate fields by line) */
};

/* The script that owns a Lua state. */
static inline ah_script *ah_script_of(lua_State *L)
{
    return *(ah_script **)lua_getextraspace(L);
}

/* Message handler for lua_pcall: appends a traceback. */
int ah_lua_msgh(lua_State *L);

/* Allows reading below dir (resolved).  Returns 0, or -1 if the directory does not exist. */
int ah_script_add_root(ah_script *S, const char *dir);

/* Resolves path and checks it lies below a root (always true when trusted).  resolved gets
 * the real path.  Returns 0 if allowed; otherwise pushes nothing and writes why into err. */
int ah_script_path_allowed(ah_script *S, const char *path, char *resolved, char *err,
                           size_t errsz);

/* Reads a whole file (allowed paths only).  Caller frees *buf. */
int ah_script_read(ah_script *S, const char *path, char **buf, size_t *len, char *resolved,
                   char *err, size_t errsz);

/* Loads a Lua text chunk from an allowed file and pushes it (0), or pushes an error message
 * (non-zero). */
int ah_script_loadfile(ah_script *S, const char *path);

/* The airhybrid.core module (script_module.c). */
int ah_luaopen_core(lua_State *L);

/* Engine table -> ah_engine, validating every field (script_scenario.c).  The table is at
 * index idx; path names it in messages ("engine").  Returns 0 or raises a Lua error. */
void ah_lua_engine(lua_State *L, int idx, const char *path, ah_engine *e, int *charging_valve);

/* A cycle value (table, shipped name or CSV path) at idx -> trace (script_scenario.c). */
void ah_lua_trace(lua_State *L, int idx, const char *path, double dt, ah_trace *tr);

/* Scenario table at idx -> scenario (script_scenario.c); raises Lua errors. */
void ah_lua_scenario(lua_State *L, int idx, ah_scenario *sc);

/* Summary -> Lua table with the JSON field names (script_module.c). */
void ah_lua_push_summary(lua_State *L, const ah_sim_summary *s, const char *name);

/* Strategy callback (script_strategy.c). */
typedef struct {
    ah_script *S;
    lua_State *L;
    int fn_idx;     /* absolute stack index of the step function */
    int state_idx;  /* absolute stack index of the reused state table */
    int msgh_idx;   /* absolute stack index of the message handler */
    const ah_vehicle *vehicle;
    char where[256]; /* "file.lua:42" where the step function is defined */
} ah_lua_strategy;

/* Pushes the message handler, step function and state table; fills st. */
void ah_lua_strategy_begin(lua_State *L, ah_scenario *sc, ah_lua_strategy *st);
int ah_lua_strategy_step(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                         size_t errsz);

#endif
