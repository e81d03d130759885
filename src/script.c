/* script.c — the Lua state: allocator with a ceiling, the sandbox, confined require/dofile,
 * and running files (see script.h). */
#define _XOPEN_SOURCE 700
#include "script_internal.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- where the shipped Lua library is ---------------------------------------------------- */

static char lua_dir[PATH_MAX];

static int has_library(const char *dir)
{
    char p[PATH_MAX + 32];
    snprintf(p, sizeof p, "%s/airhybrid/init.lua", dir);
    return access(p, R_OK) == 0;
}

const char *ah_script_lua_dir(void)
{
    if (lua_dir[0]) return lua_dir;
    const char *env = getenv("AIRHYBRID_LUA_DIR");
    char cand[PATH_MAX];
    if (env && has_library(env) && realpath(env, lua_dir)) return lua_dir;
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) *slash = '\0';
        const char *rel[] = {"/../lua", "/../share/airhybrid/lua", "/../../lua"};
        for (size_t i = 0; i < sizeof rel / sizeof rel[0]; i++) {
            snprintf(cand, sizeof cand, "%s%s", exe, rel[i]);
            if (has_library(cand) && realpath(cand, lua_dir)) return lua_dir;
        }
    }
#ifdef AH_SOURCE_LUA_DIR
    if (has_library(AH_SOURCE_LUA_DIR) && realpath(AH_SOURCE_LUA_DIR, lua_dir)) return lua_dir;
#endif
    return NULL;
}

/* ---- memory ceiling ---------------------------------------------------------------------- */

static void *l_alloc(void *ud, void *ptr, size_t osize, size_t nsize)
{
    ah_script *S = ud;
    size_t old = ptr ? osize : 0; /* with ptr == NULL, osize is a type tag */
    if (nsize == 0) {
        free(ptr);
        S->mem -= old;
        return NULL;
    }
    if (nsize > old && S->mem + (nsize - old) > S->mem_limit) {
        S->mem_exceeded = 1;
        return NULL;
    }
    void *p = realloc(ptr, nsize);
    if (!p) return NULL;
    S->mem = S->mem - old + nsize;
    if (S->mem > S->mem_peak) S->mem_peak = S->mem;
    return p;
}

/* ---- paths ------------------------------------------------------------------------------- */

int ah_script_add_root(ah_script *S, const char *dir)
{
    char r[PATH_MAX];
    if (!realpath(dir, r)) return -1;
    for (int i = 0; i < S->nroots; i++)
        if (strcmp(S->roots[i], r) == 0) return 0;
    if (S->nroots >= AH_MAX_ROOTS) return -1;
    memcpy(S->roots[S->nroots++], r, sizeof r);
    return 0;
}

int ah_script_path_allowed(ah_script *S, const char *path, char *resolved, char *err,
                           size_t errsz)
{
    if (!realpath(path, resolved)) {
        snprintf(err, errsz, "cannot open '%s': %s", path, strerror(errno));
        return -1;
    }
    if (S->opts.trusted) return 0;
    for (int i = 0; i < S->nroots; i++) {
        size_t n = strlen(S->roots[i]);
        if (strncmp(resolved, S->roots[i], n) == 0 && (resolved[n] == '/' || resolved[n] == 0))
            return 0;
    }
    snprintf(err, errsz,
             "refused to read '%s': the sandbox allows only the scenario's directory, the "
             "shipped Lua library and declared data directories (run with --trust to lift it)",
             path);
    return -1;
}

int ah_script_read(ah_script *S, const char *path, char **buf, size_t *len, char *resolved,
                   char *err, size_t errsz)
{
    if (ah_script_path_allowed(S, path, resolved, err, errsz)) return -1;
    struct stat st;
    if (stat(resolved, &st) != 0 || !S_ISREG(st.st_mode)) {
        snprintf(err, errsz, "cannot read '%s': not a regular file", path);
        return -1;
    }
    FILE *f = fopen(resolved, "rb");
    if (!f) {
        snprintf(err, errsz, "cannot open '%s': %s", path, strerror(errno));
        return -1;
    }
    size_t cap = (size_t)st.st_size + 1, n = 0;
    char *b = malloc(cap);
    if (!b) {
        fclose(f);
        snprintf(err, errsz, "out of memory reading '%s'", path);
        return -1;
    }
    n = fread(b, 1, cap - 1, f);
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(b);
        snprintf(err, errsz, "cannot read '%s'", path);
        return -1;
    }
    b[n] = '\0';
    *buf = b;
    *len = n;
    return 0;
}

int ah_script_loadfile(ah_script *S, const char *path)
{
    lua_State *L = S->L;
    char resolved[PATH_MAX], err[PATH_MAX + 256];
    char *buf;
    size_t len;
    if (ah_script_read(S, path, &buf, &len, resolved, err, sizeof err)) {
        lua_pushstring(L, err);
        return LUA_ERRFILE;
    }
    if (len > 0 && buf[0] == LUA_SIGNATURE[0]) {
        free(buf);
        lua_pushfstring(L, "refused to load '%s': precompiled (binary) chunks are not allowed, "
                           "only Lua source text",
                        path);
        return LUA_ERRSYNTAX;
    }
    const char *b = buf;
    if (len >= 1 && buf[0] == '#') { /* skip a #! line as lua.c does */
        while (len > 0 && *b != '\n') b++, len--;
    }
    char chunk[PATH_MAX + 1];
    snprintf(chunk, sizeof chunk, "@%s", path);
    int rc = luaL_loadbufferx(L, b, len, chunk, "t");
    free(buf);
    if (rc == LUA_OK && S->nloaded < AH_MAX_LOADED)
        snprintf(S->loaded[S->nloaded++], PATH_MAX, "%s", resolved);
    return rc;
}

/* ---- the confined library functions ------------------------------------------------------ */

int ah_lua_msgh(lua_State *L)
{
    const char *msg = lua_tostring(L, 1);
    if (msg == NULL) {
        if (luaL_callmeta(L, 1, "__tostring") && lua_type(L, -1) == LUA_TSTRING) return 1;
        msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    }
    ah_script *S = ah_script_of(L);
    if (S && S->mem_exceeded)
        msg = lua_pushfstring(L, "%s (memory ceiling of %d MiB reached)", msg,
                              (int)(S->mem_limit >> 20));
    luaL_traceback(L, L, msg, 1);
    return 1;
}

/* The directory of the Lua function `level` frames up, for relative dofile paths. */
static void caller_dir(lua_State *L, char *dir, size_t n)
{
    lua_Debug ar;
    snprintf(dir, n, ".");
    for (int level = 1; lua_getstack(L, level, &ar); level++) {
        lua_getinfo(L, "S", &ar);
        if (ar.source[0] == '@') {
            snprintf(dir, n, "%s", ar.source + 1);
            char *slash = strrchr(dir, '/');
            if (slash) *slash = '\0';
            else snprintf(dir, n, ".");
            return;
        }
    }
}

static void resolve_relative(lua_State *L, const char *name, char *out, size_t n)
{
    if (name[0] == '/') {
        snprintf(out, n, "%s", name);
        return;
    }
    char dir[PATH_MAX];
    caller_dir(L, dir, sizeof dir);
    snprintf(out, n, "%s/%s", dir, name);
}

static int l_dofile(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    char path[2 * PATH_MAX];
    resolve_relative(L, name, path, sizeof path);
    lua_settop(L, 1);
    if (ah_script_loadfile(ah_script_of(L), path) != LUA_OK) return lua_error(L);
    lua_call(L, 0, LUA_MULTRET);
    return lua_gettop(L) - 1;
}

static int l_loadfile(lua_State *L)
{
    const char *name = luaL_checkstring(L, 1);
    char path[2 * PATH_MAX];
    resolve_relative(L, name, path, sizeof path);
    if (ah_script_loadfile(ah_script_of(L), path) != LUA_OK) {
        luaL_pushfail(L);
        lua_insert(L, -2);
        return 2;
    }
    return 1;
}

/* load() for text chunks only, whatever mode the caller asks for. */
static int l_load(lua_State *L)
{
    size_t len;
    const char *s = lua_tolstring(L, 1, &len);
    const char *chunk = luaL_optstring(L, 2, "=(load)");
    int env = !lua_isnone(L, 4);
    if (!s) return luaL_error(L, "load: only strings are accepted in the sandbox");
    if (len > 0 && s[0] == LUA_SIGNATURE[0])
        return luaL_error(L, "load: precompiled (binary) chunks are not allowed");
    int rc = luaL_loadbufferx(L, s, len, chunk, "t");
    if (rc != LUA_OK) {
        luaL_pushfail(L);
        lua_insert(L, -2);
        return 2;
    }
    if (env) {
        lua_pushvalue(L, 4);
        if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
    }
    return 1;
}

/* package.searchers[2]: modules from the shipped library and the roots, text only. */
static int l_searcher(lua_State *L)
{
    ah_script *S = ah_script_of(L);
    const char *name = luaL_checkstring(L, 1);
    char rel[PATH_MAX], path[2 * PATH_MAX];
    size_t n = strlen(name);
    if (n == 0 || n >= sizeof rel - 16) return 0;
    for (size_t i = 0; i <= n; i++) rel[i] = name[i] == '.' ? '/' : name[i];
    if (strstr(rel, "..") || rel[0] == '/') {
        lua_pushfstring(L, "\n\tmodule name '%s' is not allowed", name);
        return 1;
    }
    luaL_Buffer tried;
    luaL_buffinit(L, &tried);
    for (int r = -1; r < S->nroots; r++) {
        const char *root = r < 0 ? ah_script_lua_dir() : S->roots[r];
        if (!root) continue;
        const char *fmt[] = {"%s/%s.lua", "%s/%s/init.lua"};
        for (int k = 0; k < 2; k++) {
            snprintf(path, sizeof path, fmt[k], root, rel);
            if (access(path, R_OK) != 0) {
                lua_pushfstring(L, "\n\tno file '%s'", path);
                luaL_addvalue(&tried);
                continue;
            }
            if (ah_script_loadfile(S, path) != LUA_OK)
                return luaL_error(L, "error loading module '%s' from '%s':\n\t%s", name, path,
                                  lua_tostring(L, -1));
            lua_pushstring(L, path);
            return 2;
        }
    }
    luaL_pushresult(&tried);
    return 1;
}

static void open_sandboxed(lua_State *L)
{
    static const luaL_Reg libs[] = {
        {LUA_GNAME, luaopen_base},       {LUA_LOADLIBNAME, luaopen_package},
        {LUA_COLIBNAME, luaopen_coroutine}, {LUA_TABLIBNAME, luaopen_table},
        {LUA_STRLIBNAME, luaopen_string}, {LUA_MATHLIBNAME, luaopen_math},
        {LUA_UTF8LIBNAME, luaopen_utf8},  {NULL, NULL},
    };
    for (const luaL_Reg *l = libs; l->func; l++) {
        luaL_requiref(L, l->name, l->func, 1);
        lua_pop(L, 1);
    }
    /* base without raw file access; load for text only */
    lua_pushcfunction(L, l_dofile);
    lua_setglobal(L, "dofile");
    lua_pushcfunction(L, l_loadfile);
    lua_setglobal(L, "loadfile");
    lua_pushcfunction(L, l_load);
    lua_setglobal(L, "load");
    /* os: the clocks only (the full library is opened unregistered and dropped) */
    lua_pushcfunction(L, luaopen_os);
    lua_call(L, 0, 1);
    lua_createtable(L, 0, 3);
    static const char *const keep[] = {"clock", "time", "date"};
    for (int i = 0; i < 3; i++) {
        lua_getfield(L, -2, keep[i]);
        lua_setfield(L, -2, keep[i]);
    }
    lua_setglobal(L, "os");
    lua_pop(L, 1);
    /* package: no C loaders, no search path outside the roots */
    lua_getglobal(L, "package");
    lua_pushnil(L);
    lua_setfield(L, -2, "loadlib");
    lua_pushstring(L, "");
    lua_setfield(L, -2, "cpath");
    lua_pushstring(L, "");
    lua_setfield(L, -2, "path");
    lua_pushnil(L);
    lua_setfield(L, -2, "searchpath");
    lua_getfield(L, -1, "searchers"); /* package, searchers */
    lua_createtable(L, 2, 0);         /* package, searchers, new */
    lua_rawgeti(L, -2, 1);            /* the preload searcher */
    lua_rawseti(L, -2, 1);
    lua_pushcfunction(L, l_searcher);
    lua_rawseti(L, -2, 2);
    lua_setfield(L, -3, "searchers"); /* package.searchers = {preload, confined} */
    lua_pop(L, 2);
}

static void open_trusted(lua_State *L)
{
    luaL_openlibs(L);
    lua_getglobal(L, "package");
    lua_getfield(L, -1, "searchers");
    lua_pushcfunction(L, l_searcher); /* the shipped library first, then the usual path */
    for (lua_Integer i = (lua_Integer)luaL_len(L, -2); i >= 2; i--) {
        lua_rawgeti(L, -2, i);
        lua_rawseti(L, -3, i + 1);
    }
    lua_rawseti(L, -2, 2);
    lua_pop(L, 2);
    /* dofile/loadfile resolve relative paths against the calling file, as in the sandbox, so
     * that composed scenarios (dofile("base.lua")) behave the same trusted or not */
    lua_pushcfunction(L, l_dofile);
    lua_setglobal(L, "dofile");
    lua_pushcfunction(L, l_loadfile);
    lua_setglobal(L, "loadfile");
}

void ah_script_opts_defaults(ah_script_opts *o)
{
    memset(o, 0, sizeof *o);
    o->memory_limit = (size_t)256 << 20;
    o->time_budget = 10.0;
}

ah_status ah_script_new(ah_script **out, const ah_script_opts *o, char *err, size_t errsz)
{
    ah_script *S = calloc(1, sizeof *S);
    if (!S) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory creating the Lua state");
    if (o) S->opts = *o;
    else ah_script_opts_defaults(&S->opts);
    S->mem_limit = S->opts.memory_limit ? S->opts.memory_limit : ((size_t)256 << 20);
    S->L = lua_newstate(l_alloc, S);
    if (!S->L) {
        free(S);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory creating the Lua state");
    }
    *(ah_script **)lua_getextraspace(S->L) = S;
    const char *ld = ah_script_lua_dir();
    if (!ld) {
        ah_script_free(S);
        return ah_errf(AH_ERR_IO, err, errsz,
                       "the airhybrid Lua library (lua/airhybrid/init.lua) was not found: set "
                       "AIRHYBRID_LUA_DIR to the project's lua/ directory");
    }
    ah_script_add_root(S, ld);
    for (int i = 0; i < 4 && S->opts.data_dirs[i]; i++) ah_script_add_root(S, S->opts.data_dirs[i]);
    if (S->opts.trusted) open_trusted(S->L);
    else open_sandboxed(S->L);
    luaL_getsubtable(S->L, LUA_REGISTRYINDEX, LUA_PRELOAD_TABLE);
    lua_pushcfunction(S->L, ah_luaopen_core);
    lua_setfield(S->L, -2, "airhybrid.core");
    lua_pop(S->L, 1);
    *out = S;
    return AH_OK;
}

void ah_script_free(ah_script *S)
{
    if (!S) return;
    if (S->L) lua_close(S->L);
    free(S);
}

static void add_dir_of(ah_script *S, const char *path)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    else snprintf(dir, sizeof dir, ".");
    ah_script_add_root(S, dir);
}

ah_status ah_script_run_file(ah_script *S, const char *path, int argc, char **argv, char *err,
                             size_t errsz)
{
    lua_State *L = S->L;
    add_dir_of(S, path);
    lua_createtable(L, argc, 1);
    lua_pushstring(L, path);
    lua_rawseti(L, -2, 0);
    for (int i = 0; i < argc; i++) {
        lua_pushstring(L, argv[i]);
        lua_rawseti(L, -2, i + 1);
    }
    lua_setglobal(L, "arg");
    lua_pushcfunction(L, ah_lua_msgh);
    int base = lua_gettop(L);
    if (ah_script_loadfile(S, path) != LUA_OK) {
        ah_errf(AH_ERR_SCRIPT, err, errsz, "%s", lua_tostring(L, -1));
        lua_settop(L, base - 1);
        return AH_ERR_SCRIPT;
    }
    for (int i = 0; i < argc; i++) lua_pushstring(L, argv[i]);
    int rc = lua_pcall(L, argc, 0, base);
    if (rc != LUA_OK) {
        ah_errf(S->mem_exceeded ? AH_ERR_NOMEM : AH_ERR_SCRIPT, err, errsz, "%s",
                lua_tostring(L, -1));
        lua_settop(L, base - 1);
        return S->mem_exceeded ? AH_ERR_NOMEM : AH_ERR_SCRIPT;
    }
    lua_settop(L, base - 1);
    return AH_OK;
}
