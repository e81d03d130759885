/* test_sandbox.c — the Lua sandbox and its limits (docs/security.md): the allow-list of the
 * standard library, confined file access (.., symlinks, bytecode), no finalizers, the memory
 * ceiling (and the process's peak RSS under it), the CPU-time budgets of loads and strategy
 * calls (loops, pcall, coroutines, __close, error handlers, a stuck C function), error
 * messages that cannot be turned against the reader, the strategy decision checks, the NaN
 * check and reproducible runs.  `test_sandbox --bench` times 1e6 strategy calls with and
 * without the watchdog instead.
 */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE /* wait4 */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "ahtest.h"
#include "script_internal.h"

#if defined(__SANITIZE_ADDRESS__)
#define AH_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AH_ASAN 1
#endif
#endif

static char dir[256];
static char err[8192];

/* ---- helpers ----------------------------------------------------------------------------- */

static void write_file(const char *name, const char *text, size_t len)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
}

static void write_text(const char *name, const char *text)
{
    write_file(name, text, strlen(text));
}

static const char *path_of(const char *name)
{
    static char p[512];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return p;
}

/* A valid scenario: the paper's car over a 40 s trapezoid sampled every second. */
static const char base_scenario[] =
    "local airhybrid = require 'airhybrid'\n"
    "local P = airhybrid.presets\n"
    "local t, v = {}, {}\n"
    "for i = 0, 40 do\n"
    "    t[#t + 1] = i; v[#v + 1] = (i < 10 and i or i > 30 and 40 - i or 10) * 0.5\n"
    "end\n"
    "return {\n"
    "    name = 'base',\n"
    "    engine = P.engine(),\n"
    "    tank = P.tank(),\n"
    "    vehicle = P.vehicle(),\n"
    "    cycle = { time = t, speed = v },\n"
    "    strategy = function(s) return 'conventional', 1 end,\n"
    "}\n";

static ah_script_opts opts(double load, double call, double mib)
{
    ah_script_opts o;
    ah_script_opts_defaults(&o);
    if (load) o.time_budget = load;
    if (call) o.call_budget = call;
    if (mib) o.memory_limit = (size_t)(mib * 1048576.0);
    return o;
}

/* Runs the Lua text as a file of dir (`airhybrid lua`). */
static ah_status run_lua_o(const char *text, const ah_script_opts *o)
{
    write_text("t.lua", text);
    ah_script *S;
    err[0] = '\0';
    assert_int_equal(ah_script_new(&S, o, err, sizeof err), AH_OK);
    ah_status rc = ah_script_run_file(S, path_of("t.lua"), 0, NULL, err, sizeof err);
    ah_script_free(S);
    return rc;
}

static ah_status run_lua(const char *text)
{
    ah_script_opts o = opts(0, 0, 0);
    return run_lua_o(text, &o);
}

/* Loads "s.lua" (base.lua is beside it) and simulates it. */
static ah_status run_scenario_o(const char *text, const ah_script_opts *o, ah_sim_summary *sum)
{
    write_text("base.lua", base_scenario);
    write_text("s.lua", text);
    ah_script *S;
    err[0] = '\0';
    assert_int_equal(ah_script_new(&S, o, err, sizeof err), AH_OK);
    ah_scenario sc;
    ah_sim_summary local;
    ah_status rc = ah_script_load_scenario(S, path_of("s.lua"), &sc, err, sizeof err);
    if (rc == AH_OK) {
        rc = ah_script_simulate(S, &sc, NULL, NULL, sum ? sum : &local, err, sizeof err);
        ah_scenario_free(S, &sc);
    }
    ah_script_free(S);
    return rc;
}

static ah_status run_scenario(const char *text)
{
    ah_script_opts o = opts(0, 0, 0);
    return run_scenario_o(text, &o, NULL);
}

#define assert_contains(hay, needle)                                                        \
    do {                                                                                   \
        if (!strstr((hay), (needle)))                                                      \
            fail_msg("expected \"%s\" in the message:\n%s", (needle), (hay));              \
    } while (0)

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/ah_test_sandbox_XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* ---- the allow-list ------------------------------------------------------------------------ */

static void test_allowlist(void **state)
{
    (void)state;
    /* the script raises on the first thing that is not as docs/security.md says */
    const char *check =
        "local function no(x, what) if x ~= nil then error(what .. ' is present') end end\n"
        "local function yes(x, what) if x == nil then error(what .. ' is missing') end end\n"
        "no(rawget(_G, 'io'), 'io'); no(rawget(_G, 'debug'), 'debug')\n"
        "no(package.loadlib, 'package.loadlib')\n"
        /* reading them says why they are missing (issue 11 item 23) */
        "for _, k in ipairs{'io', 'debug'} do\n"
        "  local ok, e = pcall(function() return _G[k] end)\n"
        "  assert(not ok and e:find(k .. ' was removed by the sandbox', 1, true), k)\n"
        "  assert(e:find('--trust lifts it', 1, true), k)\n"
        "end\n"
        "assert(getmetatable(_G) == 'the sandbox\\'s globals (protected)', 'globals')\n"
        "assert(type(getmetatable('')) == 'string', 'the strings\\' metatable')\n"
        "no(package.searchpath, 'package.searchpath')\n"
        "assert(package.path == '' and package.cpath == '', 'search paths')\n"
        "assert(#package.searchers == 2, 'searchers')\n"
        "yes(os.clock, 'os.clock'); yes(os.time, 'os.time'); yes(os.date, 'os.date')\n"
        "for _, k in ipairs{'execute', 'exit', 'getenv', 'remove', 'rename', 'tmpname'} do\n"
        "  local ok, e = pcall(function() return os[k] end)\n"
        "  assert(not ok and e:find('os.' .. k .. ' is refused in the sandbox', 1, true), k)\n"
        "end\n"
        "for _, lib in ipairs{'math', 'string', 'table', 'utf8', 'coroutine'} do\n"
        "  yes(_G[lib], lib) end\n"
        "yes(load, 'load'); yes(require, 'require'); yes(pcall, 'pcall')\n"
        "assert(package.loaded.os == nil and package.loaded.io == nil, 'loaded libraries')\n"
        "local ok, e = pcall(load, string.dump(function() return 1 end))\n"
        "assert(not ok and e:find('refused a precompiled (binary) chunk', 1, true), e)\n"
        "local f = load('return ...', '@/etc/passwd')\n"
        "assert(not f or select(2, pcall(error, 'x')) ~= nil)\n"
        "assert(load(function() return nil end))\n";
    assert_int_equal(run_lua(check), AH_OK);
    /* trusted: the whole library */
    ah_script_opts o = opts(0, 0, 0);
    o.trusted = 1;
    assert_int_equal(run_lua_o("assert(io and debug and os.getenv and package.loadlib)", &o),
                     AH_OK);
}

/* A string chunk cannot claim to be a file ("@name"): relative paths are resolved from the
 * file that called load, not from the directory the name claims. */
static void test_load_chunkname(void **state)
{
    (void)state;
    write_text("seven.lua", "return 7\n");
    assert_int_equal(run_lua("local f = load('return dofile(\\'seven.lua\\')', "
                             "'@/nonexistent/x.lua')\nassert(f() == 7)\n"),
                     AH_OK);
}

/* ---- confined files ---------------------------------------------------------------------- */

static void test_bytecode_refused(void **state)
{
    (void)state;
    static const char bin[] = "\x1bLua\x54\x00 not really bytecode";
    write_file("b.lua", bin, sizeof bin - 1);
    assert_int_equal(run_lua("dofile('b.lua')"), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: refused to load");
    assert_contains(err, "precompiled (binary) chunks are not allowed, only Lua source text");
    assert_int_equal(run_lua("require 'b'"), AH_ERR_SCRIPT);
    assert_contains(err, "precompiled (binary) chunks are not allowed");
}

static void test_outside_refused(void **state)
{
    (void)state;
    /* a file of another directory, reached by "..", by an absolute path and by a symlink */
    char other[256], target[300];
    snprintf(other, sizeof other, "/tmp/ah_test_other_XXXXXX");
    assert_non_null(mkdtemp(other));
    snprintf(target, sizeof target, "%s/secret.lua", other);
    FILE *f = fopen(target, "w");
    assert_non_null(f);
    fputs("return 'secret'\n", f);
    fclose(f);
    char link[600];
    snprintf(link, sizeof link, "%s/evil.lua", dir);
    assert_int_equal(symlink(target, link), 0);

    assert_int_equal(run_lua("return require 'evil'"), AH_ERR_SCRIPT);
    assert_contains(err, "refused to read");
    assert_contains(err, "(it resolves to '");
    assert_contains(err, "--trust lifts it");
    assert_int_equal(run_lua("dofile('evil.lua')"), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: refused to read");
    char text[800];
    snprintf(text, sizeof text, "dofile('%s')", target);
    assert_int_equal(run_lua(text), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: refused to read");
    assert_int_equal(run_lua("require '..secret'"), AH_ERR_SCRIPT);
    assert_contains(err, "module name '..secret' is refused");
    assert_int_equal(run_lua("local c = require 'airhybrid.core'; c.cycle_csv('/etc/passwd')"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: refused to read '/etc/passwd'");
    /* loadfile reports instead of raising, with the place */
    assert_int_equal(run_lua("local f, e = loadfile('evil.lua'); error(e, 0)"), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: refused to read");
    /* trusted: allowed */
    ah_script_opts o = opts(0, 0, 0);
    o.trusted = 1;
    snprintf(text, sizeof text, "assert(dofile('%s') == 'secret')", link);
    assert_int_equal(run_lua_o(text, &o), AH_OK);
    unlink(target);
    rmdir(other);
}

/* A dofile from inside a coroutine pushed the chunk onto the main thread's stack (and called
 * a string): files are now loaded onto the thread that asks. */
static void test_dofile_in_coroutine(void **state)
{
    (void)state;
    write_text("seven.lua", "return 7\n");
    assert_int_equal(run_lua("local co = coroutine.wrap(function() return dofile('seven.lua') "
                             "end)\nassert(co() == 7)\n"
                             "local ok, m = coroutine.resume(coroutine.create(function() "
                             "return require 'seven' end))\nassert(ok and m == 7, m)\n"),
                     AH_OK);
}

static void test_gc_refused(void **state)
{
    (void)state;
    assert_int_equal(run_lua("setmetatable({}, {__gc = function() while true do end end})"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: setmetatable: refused a metatable with __gc");
    ah_script_opts o = opts(0, 0, 0);
    o.trusted = 1;
    assert_int_equal(run_lua_o("setmetatable({}, {__gc = function() end})", &o), AH_OK);
    /* the protection of __metatable is kept */
    assert_int_equal(run_lua("local t = setmetatable({}, {__metatable = 1}); setmetatable(t, {})"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "cannot change a protected metatable");
}

static void test_table_move_bounded(void **state)
{
    (void)state;
    assert_int_equal(run_lua("table.move({}, 1, math.maxinteger, 2)"), AH_ERR_SCRIPT);
    assert_contains(err, "table.move: refused to move more than 16777216 elements");
    assert_int_equal(run_lua("local t = table.move({1, 2, 3}, 1, 3, 2); assert(t[4] == 3)"),
                     AH_OK);
}

/* ---- memory ------------------------------------------------------------------------------ */

static void test_memory_ceiling(void **state)
{
    (void)state;
    /* in a child, so that its peak RSS is the bomb's alone */
    write_text("bomb.lua", "local s = 'x'\nwhile true do s = s .. s end\n");
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        ah_script_opts o = opts(0, 0, 64);
        ah_script *S;
        if (ah_script_new(&S, &o, err, sizeof err)) _exit(10);
        ah_status rc = ah_script_run_file(S, path_of("bomb.lua"), 0, NULL, err, sizeof err);
        ah_script_free(S);
        if (rc != AH_ERR_NOMEM) _exit(11);
        if (!strstr(err, "bomb.lua:2: the script reached its memory ceiling of 64 MiB")) {
            fprintf(stderr, "message: %s\n", err);
            _exit(12);
        }
        _exit(0);
    }
    int status;
    struct rusage ru;
    assert_int_equal(wait4(pid, &status, 0, &ru), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    double peak = (double)ru.ru_maxrss / 1024.0; /* MiB */
    print_message("memory bomb under a 64 MiB ceiling: peak RSS %.1f MiB\n", peak);
#ifndef AH_ASAN
    /* the strings double: 16 + 32 MiB live when the 64 MiB one is refused; the process
     * itself is a few MiB.  ASan's shadow memory and quarantine make RSS meaningless. */
    assert_true(peak > 40.0);
    assert_true(peak < 64.0 + 24.0);
#endif
}

static void test_trace_memory(void **state)
{
    (void)state;
    ah_script_opts o = opts(0, 0, 32);
    assert_int_equal(run_scenario_o("local s = dofile('base.lua')\n"
                                    "s.cycle = { fn = function(t) return 1 end, duration = 1e6 }\n"
                                    "return s\n",
                                    &o, NULL),
                     AH_ERR_NOMEM);
    assert_contains(err, "cycle: 10000001 samples (229 MiB) do not fit in the memory ceiling of "
                         "32 MiB");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.cycle = { fn = function(t) return 1 end, duration = 1e300, "
                                  "step = 1e-300 }\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "at most 50000000 are allowed");
}

static void test_file_over_ceiling(void **state)
{
    (void)state;
    size_t n = 3u << 20;
    char *big = malloc(n);
    assert_non_null(big);
    memset(big, '-', n);
    write_file("big.lua", big, n);
    free(big);
    ah_script_opts o = opts(0, 0, 2);
    assert_int_equal(run_lua_o("dofile('big.lua')", &o), AH_ERR_SCRIPT);
    assert_contains(err, "refused to read");
    assert_contains(err, "it is 3.0 MiB, more than the memory ceiling of 2 MiB");
}

/* ---- time budgets ------------------------------------------------------------------------ */

/* The error, the status, and that it came within the budget plus the watchdog's lag. */
static void expect_budget(const char *text, double budget, ah_status want, const char *msg)
{
    ah_script_opts o = opts(budget, budget, 0);
    double t0 = cpu_now();
    ah_status rc = run_lua_o(text, &o);
    double el = cpu_now() - t0;
    if (rc != want) fail_msg("status %d (%s), expected %d: %s", rc, ah_status_name(rc), want, err);
    assert_contains(err, msg);
    print_message("stopped after %.3f s of CPU (budget %g s)\n", el, budget);
    assert_true(el >= budget * 0.9);
    assert_true(el < budget + 1.0);
}

static void test_budget_loops(void **state)
{
    (void)state;
    expect_budget("local x = 0\nwhile true do x = x + 1 end\n", 0.2, AH_ERR_BUDGET,
                  "t.lua:2: the script exceeded its time budget of 0.2 s of CPU time");
    /* a pcall cannot keep it: the hook raises at the next instruction outside */
    expect_budget("while true do pcall(function() while true do end end) end\n", 0.2,
                  AH_ERR_BUDGET, "exceeded its time budget of 0.2 s");
    /* the hook reaches coroutines, nested ones too */
    expect_budget("coroutine.wrap(function() while true do end end)()\n", 0.2, AH_ERR_BUDGET,
                  "t.lua:1: the script exceeded its time budget");
    expect_budget("local co = coroutine.create(function() coroutine.wrap(function()\n"
                  "  while true do end end)() end)\nwhile true do coroutine.resume(co) end\n",
                  0.2, AH_ERR_BUDGET, "t.lua:2: the script exceeded its time budget");
    /* __close handlers run by coroutine.close in the coroutine's thread */
    expect_budget("local co = coroutine.create(function()\n"
                  "  local x <close> = setmetatable({}, {__close = function() while true do "
                  "end end})\n  coroutine.yield() end)\n"
                  "coroutine.resume(co)\ncoroutine.close(co)\n",
                  0.2, AH_ERR_BUDGET, "exceeded its time budget");
    /* message handlers and error objects' __tostring */
    expect_budget("xpcall(error, function() while true do end end)\n", 0.2, AH_ERR_BUDGET,
                  "exceeded its time budget");
    /* the handler's call is itself hooked, so the budget error replaces the error object */
    expect_budget("error(setmetatable({}, {__tostring = function() while true do end end}))\n",
                  0.2, AH_ERR_BUDGET, "t.lua:1: the script exceeded its time budget");
    /* a loop in a module it requires */
    write_text("slow.lua", "while true do end\n");
    /* (the script and the module started together: the outer level is named, where the
     * loop is) */
    expect_budget("require 'slow'\n", 0.2, AH_ERR_BUDGET,
                  "slow.lua:1: the script exceeded its time budget");
}

static void test_budget_scenario(void **state)
{
    (void)state;
    ah_script_opts o = opts(0.2, 0.2, 0);
    double t0 = cpu_now();
    assert_int_equal(run_scenario_o("local s = dofile('base.lua')\n"
                                    "s.strategy = function(st)\n"
                                    "    if st.step == 5 then while true do end end\n"
                                    "    return 'conventional', 1\nend\nreturn s\n",
                                    &o, NULL),
                     AH_ERR_BUDGET); /* the strategy's status passes through the simulation */
    assert_contains(err, "at t = 0.500 s the strategy failed: ");
    assert_contains(err, "s.lua:3: the strategy call exceeded its time budget of 0.2 s");
    assert_true(cpu_now() - t0 < 1.2);
    /* init, the state's setup (engine table fields read through __index) and the cycle */
    assert_int_equal(run_scenario_o("local s = dofile('base.lua')\n"
                                    "s.strategy = { step = s.strategy,\n"
                                    "  init = function() while true do end end }\nreturn s\n",
                                    &o, NULL),
                     AH_ERR_BUDGET); /* init's budget error keeps its status too */
    assert_contains(err, "s.lua:3: the strategy's init exceeded its time budget of 0.2 s");
    assert_int_equal(run_scenario_o("local s = dofile('base.lua')\n"
                                    "s.cycle = { fn = function(t) while true do end end, "
                                    "duration = 10 }\nreturn s\n",
                                    &o, NULL),
                     AH_ERR_BUDGET);
    assert_contains(err, "s.lua:2: the scenario file exceeded its time budget of 0.2 s");
    /* the default: no budget at all */
    ah_script_opts none = opts(AH_SCRIPT_NO_BUDGET, AH_SCRIPT_NO_BUDGET, 0);
    assert_int_equal(run_lua_o("local t = os.clock() while os.clock() - t < 0.3 do end", &none),
                     AH_OK);
}

/* One long C function (a backtracking pattern) cannot be interrupted by the hook: the
 * watchdog ends the process after twice the budget plus the grace, with a message. */
static void test_hard_stop(void **state)
{
    (void)state;
    int fds[2];
    assert_int_equal(pipe(fds), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dup2(fds[1], 2);
        ah_script_opts o = opts(0.2, 0.2, 0);
        run_lua_o("local x = ('a'):rep(5000)\nx:find('a*a*b')\n", &o);
        _exit(0); /* not reached: the find takes minutes */
    }
    close(fds[1]);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    char out[1024] = "";
    ssize_t n = read(fds[0], out, sizeof out - 1);
    close(fds[0]);
    out[n > 0 ? n : 0] = '\0';
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 1);
    assert_contains(out, "the script exceeded its time budget of 0.2 s of CPU time and is stuck "
                         "inside one library function");
    double wall = (double)(t1.tv_sec - t0.tv_sec) + (t1.tv_nsec - t0.tv_nsec) * 1e-9;
    print_message("hard stop after %.2f s of wall time (expected 1.4 s of CPU)\n", wall);
    assert_true(wall > 1.3);
}

/* A forked child has no watchdog thread; its scripts start one afresh. */
static void test_budget_after_fork(void **state)
{
    (void)state;
    ah_script_opts o = opts(0.2, 0.2, 0);
    ah_script *S;
    assert_int_equal(ah_script_new(&S, &o, err, sizeof err), AH_OK);
    write_text("ok.lua", "return 1\n");
    assert_int_equal(ah_script_run_file(S, path_of("ok.lua"), 0, NULL, err, sizeof err), AH_OK);
    assert_int_equal(S->watchdog_state, 1);
    write_text("loop.lua", "while true do end\n");
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        ah_status rc = ah_script_run_file(S, path_of("loop.lua"), 0, NULL, err, sizeof err);
        ah_script_free(S);
        _exit(rc == AH_ERR_BUDGET ? 0 : 1);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    ah_script_free(S);
}

/* ---- messages ---------------------------------------------------------------------------- */

static void test_messages(void **state)
{
    (void)state;
    /* an error object whose __tostring fails again */
    assert_int_equal(run_lua("error(setmetatable({}, {__tostring = function() error('again') "
                             "end}))"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "(error object is a table)");
    assert_int_equal(run_lua("error()"), AH_ERR_SCRIPT);
    assert_contains(err, "(error object is nil)");
    /* a 100 MB message is cut; control characters cannot reach the terminal */
    assert_int_equal(run_lua("error(string.rep('x', 1e8))"), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: xxxxxxxxxx");
    assert_contains(err, "xxx... (1000000");
    assert_contains(err, " bytes in all)\nstack traceback:");
    assert_int_equal(run_lua("error('\\27[2Jcleared')"), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: ?[2Jcleared");
    /* the tracebacks show the script's frames, not our protected calls */
    assert_int_equal(run_lua("local function f() error('deep') end\nf()\n"), AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: deep\nstack traceback:\n");
    assert_null(strstr(err, "[C]: in ?"));
}

static void test_recursion(void **state)
{
    (void)state;
    assert_int_equal(run_lua("local function f(n) return 1 + f(n + 1) end\nf(1)\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "t.lua:1: stack overflow");
    assert_int_equal(run_lua("local t = setmetatable({}, {__index = function(t, k) return "
                             "t[k .. 'x'] end})\nreturn t.a\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "C stack overflow");
    /* a strategy that runs a whole simulation from inside a strategy, without end */
    write_text("base.lua", base_scenario);
    assert_int_equal(run_lua("local airhybrid = require 'airhybrid'\n"
                             "local s = dofile('base.lua')\n"
                             "s.strategy = function() airhybrid.run(s) end\n"
                             "airhybrid.run(s)\n"),
                     AH_ERR_SCRIPT);
    /* each level adds "at t = 0 s the strategy failed: "; the cause is past the message's end */
    assert_contains(err, "t.lua:4: at t = 0.000 s the strategy failed: ");
}

/* A failure's status travels with its error object, not with its text: a budget error that
 * reaches the top through airhybrid.run stays AH_ERR_BUDGET; the script's own error that only
 * quotes one is a script error; a name that names nothing is AH_ERR_UNKNOWN_FIELD. */
static void test_status_by_identity(void **state)
{
    (void)state;
    ah_script_opts o = opts(20, 0.2, 0);
    write_text("base.lua", base_scenario);
    static const char loop[] = "local airhybrid = require 'airhybrid'\n"
                               "local s = dofile('base.lua')\n"
                               "s.strategy = function() while true do end end\n";
    char text[1024];
    snprintf(text, sizeof text, "%sairhybrid.run(s)\n", loop);
    assert_int_equal(run_lua_o(text, &o), AH_ERR_BUDGET);
    assert_contains(err, "the strategy call exceeded its time budget of 0.2 s");
    snprintf(text, sizeof text,
             "%slocal ok, e = pcall(airhybrid.run, s)\nerror('gave up: ' .. e)\n", loop);
    assert_int_equal(run_lua_o(text, &o), AH_ERR_SCRIPT);
    assert_contains(err, "gave up: ");
    assert_contains(err, "exceeded its time budget");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\ns.vehicle.mas = 1\nreturn s\n"),
                     AH_ERR_UNKNOWN_FIELD);
    assert_contains(err, "unknown field 'vehicle.mas' (did you mean 'mass'?)");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\ns.vehicle.mass = -1\nreturn s\n"),
                     AH_ERR_SCRIPT);
}

/* The unknown field a load refused, by its whole path, for a study's own message (issue 16:
 * "did you mean 'volume'" named a factor's field by its leaf only): the nearest field in
 * full, or the fields of its table when none is near, and nothing left over once a later
 * load refuses no name (a stale record would name the wrong field for another failure). */
static void test_unknown_field_record(void **state)
{
    (void)state;
    write_text("base.lua", base_scenario);
    ah_script_opts o = opts(0, 0, 0);
    ah_script *S;
    assert_int_equal(ah_script_new(&S, &o, err, sizeof err), AH_OK);
    ah_scenario sc;
    char field[200], hint[1280];
    write_text("s.lua", "local s = dofile('base.lua')\ns.vehicle.mas = 1\nreturn s\n");
    assert_int_equal(ah_script_load_scenario(S, path_of("s.lua"), &sc, err, sizeof err),
                     AH_ERR_UNKNOWN_FIELD);
    assert_int_equal(ah_script_unknown_field(S, field, sizeof field, hint, sizeof hint), 1);
    assert_string_equal(field, "vehicle.mas");
    assert_string_equal(hint, " (did you mean 'vehicle.mass'?)");
    write_text("s.lua", "local s = dofile('base.lua')\ns.tank.zzzzzzzz = 1\nreturn s\n");
    assert_int_equal(ah_script_load_scenario(S, path_of("s.lua"), &sc, err, sizeof err),
                     AH_ERR_UNKNOWN_FIELD);
    assert_int_equal(ah_script_unknown_field(S, field, sizeof field, hint, sizeof hint), 1);
    assert_string_equal(field, "tank.zzzzzzzz");
    assert_non_null(strstr(hint, "; the fields of tank are: ambient_temperature, "));
    /* a value error after it: no field name to report */
    write_text("s.lua", "local s = dofile('base.lua')\ns.vehicle.mass = -1\nreturn s\n");
    assert_int_equal(ah_script_load_scenario(S, path_of("s.lua"), &sc, err, sizeof err),
                     AH_ERR_SCRIPT);
    assert_int_equal(ah_script_unknown_field(S, field, sizeof field, hint, sizeof hint), 0);
    ah_script_free(S);
}

/* ---- strategy decisions ------------------------------------------------------------------ */

static void expect_decision(const char *ret, const char *msg)
{
    char text[1024];
    snprintf(text, sizeof text,
             "local s = dofile('base.lua')\n"
             "s.strategy = function(st) if st.step < 3 then return 'conventional', 1 end\n"
             "  return %s end\nreturn s\n",
             ret);
    assert_int_equal(run_scenario(text), AH_ERR_SCRIPT);
    assert_contains(err, "at t = 0.300 s the strategy failed: ");
    assert_contains(err, msg);
    assert_contains(err, "(the strategy defined at ");
    assert_contains(err, "s.lua:2 returned ");
}

static void test_decisions(void **state)
{
    (void)state;
    expect_decision("'fly', 2", "the strategy returned mode \"fly\": the modes are off, idle, "
                                "cutoff, conventional, motor, pump, supercharge, undercharge");
    expect_decision("'fly', 2", "returned \"fly\", 2)");
    expect_decision("nil", "the strategy returned no mode");
    expect_decision("'pump\\0x', 1", "the strategy returned mode \"pump\\0x\"");
    expect_decision("'pump', 6", "the strategy returned gear 6: a whole number from 1 to 5");
    expect_decision("'pump', 0", "the strategy returned gear 0:");
    expect_decision("'pump', 2.5", "the strategy returned gear 2.5:");
    expect_decision("'pump', 0/0", "the strategy returned gear nan:");
    expect_decision("'pump', math.huge", "the strategy returned gear inf:");
    expect_decision("'pump', '2'", "the strategy returned gear \"2\":");
    expect_decision("'pump', 2, 5", "the strategy's third result 5 is not allowed");
    expect_decision("{mode = 'pump', gaer = 2}", "the decision has an unknown field \"gaer\"");
    expect_decision("{mode = 'pump', gaer = 2}", "returned {");
    expect_decision("{mode = 'pump', strict = 1}", "the decision's strict 1 is not allowed");
    expect_decision("{mode = 'pump', fallback = 'walk'}", "the decision's fallback \"walk\"");
    expect_decision("{mode = 'conventional', controls = {fuel_mass = 0/0}}",
                    "the decision's controls.fuel_mass = nan is not allowed: a finite number is");
    expect_decision("{mode = 'conventional', controls = {valve = 1}}",
                    "the decision's controls has an unknown field \"valve\"");
    expect_decision("{mode = 'conventional', controls = 3}",
                    "the decision's controls 3 is not allowed");
    expect_decision("setmetatable({}, {__tostring = function() while true do end end})",
                    "the decision table has no mode");
    expect_decision("{gear = 2}", "the decision table has no mode");
    expect_decision("'pump', 2, {mode = 'motor'}", "an options table with another mode");
    /* a huge string in a decision is described, not copied */
    expect_decision("string.rep('y', 1e7), 1", "... (10000000 bytes)");
}

/* The state is written with raw sets: a strategy that removes a field and sets a metatable
 * on the state cannot make the next step's write run its code. */
static void test_state_raw(void **state)
{
    (void)state;
    /* the state is read-only: a strategy that assigns to it, or replaces its metatable, stops
     * with a message naming its line (the program skips writing unchanged fields) */
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  st.speed = nil\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "s.lua:3: the strategy's state is read-only: it assigned to s[\"speed\"]");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  setmetatable(st, {__newindex = function() error('ran') end,\n"
                                  "                    __index = function() error('ran') end})\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "bad argument #1 to 'setmetatable' (table expected, got userdata)");
    /* no other route writes it: rawset (the view is a userdata), the table pairs hands out
     * (it hands out none: issue 11, pairs gave the hidden table), the tables inside it */
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  rawset(st, 'mass', 1)\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "s.lua:3: bad argument #1 to 'rawset' (table expected, got userdata)");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  local f, t = pairs(st)\n"
                                  "  assert(t == nil, 'pairs handed out a table')\n"
                                  "  for k, v in pairs(st) do\n"
                                  "    if type(v) == 'table' then v.x = 1 end\n"
                                  "  end\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_OK);
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  st.gear_ratios[1] = 99\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "s.lua:3: the strategy's state is read-only: it assigned to s[1]");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "local seen = {}\n"
                                  "s.strategy = function(st)\n"
                                  "  if not seen.mass then\n"
                                  "    for k, v in pairs(st) do seen[k] = v end\n"
                                  "  else\n"
                                  "    assert(st.mass == seen.mass and st.n_gears == 5)\n"
                                  "    assert(#st.gear_ratios == 5 and st.gear_ratios[5] > 0)\n"
                                  "  end\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_OK);
    /* a misspelt field is named with the nearest one, not read as nil */
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  if st.tank_pressur > 1 then return 'motor', 1 end\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "s.lua:3: the strategy's state has no field \"tank_pressur\" (did you "
                         "mean tank_pressure?)");
    /* reading goes through, pairs lists the fields */
    assert_int_equal(run_scenario("local s = dofile('base.lua')\n"
                                  "s.strategy = function(st)\n"
                                  "  local n = 0 for k in pairs(st) do n = n + 1 end\n"
                                  "  assert(n > 20 and st.n_gears == 5 and st.speed >= 0)\n"
                                  "  return 'conventional', 1 end\nreturn s\n"),
                     AH_OK);
}

/* ---- the scenario's own checks ----------------------------------------------------------- */

static void test_coarse_dt(void **state)
{
    (void)state;
    assert_int_equal(run_scenario("local s = dofile('base.lua')\ns.dt = 2\nreturn s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "s.lua:2: dt = 2 s is not allowed: it is larger than the cycle's sample "
                         "spacing of 1 s");
    assert_contains(err, "set allow_coarse_dt = true to allow it");
    assert_int_equal(run_scenario("local s = dofile('base.lua')\ns.dt = 2\n"
                                  "s.allow_coarse_dt = true\nreturn s\n"),
                     AH_OK);
    assert_int_equal(run_scenario("local s = dofile('base.lua')\ns.allow_coarse_dt = 1\n"
                                  "return s\n"),
                     AH_ERR_SCRIPT);
    assert_contains(err, "allow_coarse_dt must be true or false, not the number 1");
}

/* ---- numbers and determinism ------------------------------------------------------------- */

static ah_status c_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *e, size_t n)
{
    (void)ud, (void)in, (void)e, (void)n;
    d->mode = AH_MODE_CONVENTIONAL;
    d->gear = 1;
    return 0;
}

static void test_nonfinite_stops(void **state)
{
    (void)state;
    /* an infinite dead-state pressure (not a scenario field) makes the exergies infinite */
    write_text("base.lua", base_scenario);
    ah_script *S;
    assert_int_equal(ah_script_new(&S, NULL, err, sizeof err), AH_OK);
    ah_scenario sc;
    assert_int_equal(ah_script_load_scenario(S, path_of("base.lua"), &sc, err, sizeof err), AH_OK);
    sc.config.ambient_pressure = INFINITY;
    ah_sim_summary sum;
    ah_status rc = ah_sim_run(&sc.config, c_strategy, NULL, NULL, NULL, &sum, err, sizeof err);
    assert_int_equal(rc, AH_ERR_NUMERIC);
#ifdef NDEBUG
    assert_contains(err, "the run produced a non-finite tank_initial_exergy_J by its end");
#else
    assert_contains(err, "at t = 0.100 s the step made the summary's tank_initial_exergy_J "
                         "non-finite");
#endif
    ah_scenario_free(S, &sc);
    ah_script_free(S);
}

static void test_reproducible(void **state)
{
    (void)state;
    /* math.random starts from a fixed seed; two states give the same summary bit for bit */
    ah_sim_summary a, b;
    const char *text = "local s = dofile('base.lua')\n"
                       "s.strategy = function(st)\n"
                       "  return math.random() < 0.5 and 'conventional' or 'motor', 1,\n"
                       "         { fallback = 'conventional' } end\nreturn s\n";
    ah_script_opts o = opts(0, 0, 0);
    assert_int_equal(run_scenario_o(text, &o, &a), AH_OK);
    assert_int_equal(run_scenario_o(text, &o, &b), AH_OK);
    assert_memory_equal(&a, &b, sizeof a);
    assert_true(a.time_in_mode[AH_MODE_MOTOR] > 0.0);
}

/* ---- the cost of the budget on the hot path (--bench) ------------------------------------ */

typedef struct {
    ah_scenario *sc;
    double ns;
} bench_args;

static int bench_protected(lua_State *L)
{
    bench_args *a = lua_touserdata(L, 1);
    ah_lua_strategy st;
    ah_lua_strategy_begin(L, a->sc, &st);
    ah_sim_input in;
    memset(&in, 0, sizeof in);
    in.gear = 1;
    in.speed = in.target_speed = 5.0;
    ah_decision d;
    char e[512];
    const int n = 1000000;
    for (int i = 0; i < 10000; i++) ah_lua_strategy_step(&st, &in, &d, e, sizeof e);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int i = 0; i < n; i++) {
        in.step = i;
        in.t = i * 0.1;
        if (ah_lua_strategy_step(&st, &in, &d, e, sizeof e)) return luaL_error(L, "%s", e);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    a->ns = ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / n;
    return 0;
}

static double bench_once(int budget)
{
    ah_script_opts o = opts(budget ? 0 : AH_SCRIPT_NO_BUDGET, budget ? 0 : AH_SCRIPT_NO_BUDGET, 0);
    ah_script *S;
    if (ah_script_new(&S, &o, err, sizeof err)) return -1;
    ah_scenario sc;
    if (ah_script_load_scenario(S, path_of("b.lua"), &sc, err, sizeof err)) return -1;
    bench_args a = {&sc, 0};
    lua_pushcfunction(S->L, bench_protected);
    lua_pushlightuserdata(S->L, &a);
    if (lua_pcall(S->L, 1, 0, 0)) {
        fprintf(stderr, "%s\n", lua_tostring(S->L, -1));
        return -1;
    }
    ah_scenario_free(S, &sc);
    ah_script_free(S);
    return a.ns;
}

static int bench(void)
{
    if (setup(NULL)) return 1;
    write_text("base.lua", base_scenario);
    write_text("b.lua", "local s = dofile('base.lua')\n"
                        "s.strategy = function(st)\n"
                        "  if st.speed < 0.01 and st.target_speed < 0.01 then return 'off', 1 end\n"
                        "  return 'conventional', 3 end\nreturn s\n");
    double best[2] = {1e30, 1e30};
    for (int r = 0; r < 7; r++)
        for (int k = 0; k < 2; k++) {
            double ns = bench_once(k);
            if (ns < 0) return 1;
            if (ns < best[k]) best[k] = ns;
        }
    printf("1e6 strategy calls (state table of 21 fields, a two-way rule), best of 7:\n"
           "  without a budget (no watchdog): %.1f ns per call\n"
           "  with the budgets (watchdog):    %.1f ns per call\n",
           best[0], best[1]);
    teardown(NULL);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--bench") == 0) return bench();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_allowlist, setup, teardown),
        cmocka_unit_test_setup_teardown(test_load_chunkname, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bytecode_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_outside_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_dofile_in_coroutine, setup, teardown),
        cmocka_unit_test_setup_teardown(test_gc_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_table_move_bounded, setup, teardown),
        cmocka_unit_test_setup_teardown(test_memory_ceiling, setup, teardown),
        cmocka_unit_test_setup_teardown(test_trace_memory, setup, teardown),
        cmocka_unit_test_setup_teardown(test_file_over_ceiling, setup, teardown),
        cmocka_unit_test_setup_teardown(test_budget_loops, setup, teardown),
        cmocka_unit_test_setup_teardown(test_budget_scenario, setup, teardown),
        cmocka_unit_test_setup_teardown(test_hard_stop, setup, teardown),
        cmocka_unit_test_setup_teardown(test_budget_after_fork, setup, teardown),
        cmocka_unit_test_setup_teardown(test_messages, setup, teardown),
        cmocka_unit_test_setup_teardown(test_recursion, setup, teardown),
        cmocka_unit_test_setup_teardown(test_status_by_identity, setup, teardown),
        cmocka_unit_test_setup_teardown(test_decisions, setup, teardown),
        cmocka_unit_test_setup_teardown(test_state_raw, setup, teardown),
        cmocka_unit_test_setup_teardown(test_coarse_dt, setup, teardown),
        cmocka_unit_test_setup_teardown(test_nonfinite_stops, setup, teardown),
        cmocka_unit_test_setup_teardown(test_reproducible, setup, teardown),
        cmocka_unit_test_setup_teardown(test_unknown_field_record, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
