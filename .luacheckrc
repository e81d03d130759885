-- luacheck configuration for every shipped Lua file (lua/, scenarios/, tests/, docs/):
--   luacheck lua scenarios tests/lua tests/lua_trusted tests/toolkit tests/scenarios tests/bench tests/formats docs
-- CI runs it and fails on any warning (docs/scripting.md, "Lint and editor support").

-- Scenarios, strategies and cycle scripts run in the sandbox (docs/security.md): Lua 5.4's
-- base library, coroutine, math, package, string, table and utf8, of os only the clocks, and
-- the `arg` table of `airhybrid lua`.  io, debug and the rest of os do not exist there, so
-- naming them is a warning here too.
local lib = { other_fields = true }
stds.airhybrid_sandbox = {
    read_globals = {
        "assert", "collectgarbage", "dofile", "error", "getmetatable", "ipairs", "load",
        "loadfile", "next", "pairs", "pcall", "print", "rawequal", "rawget", "rawlen", "rawset",
        "require", "select", "setmetatable", "tonumber", "tostring", "type", "xpcall", "warn",
        "_G", "_VERSION", "arg",
        coroutine = lib, math = lib, package = lib, string = lib, table = lib, utf8 = lib,
        os = { fields = { "clock", "time", "date", "difftime" } },
    },
}
std = "airhybrid_sandbox"

-- `not (x > y)` is how the library refuses NaN along with out-of-range values: `x <= y` would
-- let NaN through, so luacheck's hint to simplify it (W581) is wrong here.
ignore = { "581" }

max_line_length = 120

-- Files run with --trust (the full standard library: they write or read files directly).
files["tests/lua_trusted"] = { std = "lua54" }
files["docs/validation.lua"] = { std = "lua54" }
files["tests/bench/run_loop_memory.lua"] = { std = "lua54" }
files["tests/bench/nedc_sumo.lua"] = { std = "lua54" }
files["tests/formats/make_samples.lua"] = { std = "lua54" }
-- test_cycles.lua reads CSVs with io where it exists (a stock Lua) and asks first.
files["tests/lua/test_cycles.lua"] = { read_globals = { "io" } }

-- LuaLS annotations: declarations only (empty functions whose arguments are the documentation),
-- and a `---@param` with an inline table type must stay on one line.
files["lua/airhybrid/types"] = { ignore = { "212", "241" }, max_line_length = false }

-- Fixtures that must fail to load, and fuzz seeds, are not shipped code.
exclude_files = { "tests/scenarios/runner/fail_syntax_error.lua", "tests/bad/cases", "tests/fuzz" }
