#!/bin/sh
# check_rock.sh AIRHYBRID SCENARIO — the airhybrid module from a stock lua5.4 (LuaRocks, or the
# build's rock/ with LUA_PATH and LUA_CPATH set by the caller): `require "airhybrid"` works,
# airhybrid.run(SCENARIO) gives the same summary as `AIRHYBRID run SCENARIO --json` (every
# number identical), the engine model answers, and the sandbox holds for a scenario file run
# through the module unless it is trusted (docs/install.md, "From a stock Lua").
set -eu
bin=$1
scenario=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_rock: $*" >&2; exit 1; }

"$bin" run "$scenario" --json >"$work/cli.json"
cat >"$work/run.lua" <<'LUA'
local airhybrid = require "airhybrid"
assert(airhybrid.host == true, "not the host module")
local s = airhybrid.run(arg[1])
local keys = {}
for k, v in pairs(s) do if type(v) == "number" then keys[#keys + 1] = k end end
table.sort(keys)
for _, k in ipairs(keys) do print(k, ("%.17g"):format(s[k])) end
for k, v in pairs(s.time_in_mode_s or {}) do print("time_in_mode_s." .. k, ("%.17g"):format(v)) end
-- the engine model through the proxy: eq 51 at 2000 rpm, FMEP = 0.776 + 0.189*2 + 0.0209*4 bar
local m = airhybrid.engine_model(airhybrid.presets.engine())
local fmep = (0.776 + 0.189 * 2 + 0.0209 * 4) * 1e5
local want = fmep * 2e-3 / (4 * math.pi)
local got = m:friction(2000 * airhybrid.RPM)
assert(math.abs(got - want) < 1e-9 * want, ("friction %.17g, expected %.17g"):format(got, want))
LUA
lua5.4 "$work/run.lua" "$scenario" >"$work/lua.txt" || fail "lua5.4: require or run failed"
# the CLI's numbers: top-level fields and time_in_mode_s
awk '
    /^  "time_in_mode_s": \{/ { inm = 1; next }
    inm && /^  \}/ { inm = 0; next }
    { line = $0; gsub(/[",]/, "", line); n = split(line, f, /: */) }
    inm && n == 2 { sub(/^ +/, "", f[1]); print "time_in_mode_s." f[1], f[2]; next }
    /^  "[a-zA-Z_]+": -?[0-9]/ && n == 2 { sub(/^ +/, "", f[1]); print f[1], f[2] }
' "$work/cli.json" | sort >"$work/cli.txt"
sort "$work/lua.txt" | tr '\t' ' ' >"$work/lua_sorted.txt"
[ "$(wc -l <"$work/cli.txt")" -gt 20 ] || fail "too few numbers in the CLI's summary"
# every number both print is identical (the CLI adds what it computes itself, such as the
# charge-balance correction from extra runs, corrected_fuel_energy_J)
join "$work/cli.txt" "$work/lua_sorted.txt" >"$work/both.txt"
[ "$(wc -l <"$work/both.txt")" -gt 20 ] || fail "too few fields in common: $(head -c 400 "$work/lua.txt")"
awk '$2 != $3 { print "check_rock: " $1 ": airhybrid run " $2 ", airhybrid.run " $3; bad = 1 }
     END { exit bad }' "$work/both.txt" || exit 1

# the sandbox: a scenario that opens a file is refused, and runs when trusted
cat >"$work/sandbox.lua" <<'LUA'
local airhybrid = require "airhybrid"
local dir = arg[1]
local f = assert(io.open(dir .. "/writes.lua", "w"))
f:write([[
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local h = io.open("]] .. dir .. [[/written.txt", "w")
if h then h:write("x") h:close() end
return { engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
         cycle = airhybrid.cycles.ece15(), strategy = airhybrid.strategies.paper_hybrid() }
]])
f:close()
local ok, err = pcall(airhybrid.run, dir .. "/writes.lua")
assert(not ok and err:find("io", 1, true), "the sandbox let a scenario reach io: " .. tostring(err))
assert(not io.open(dir .. "/written.txt"), "a sandboxed scenario wrote a file")
local s = airhybrid.run(dir .. "/writes.lua", { trust = true })
assert(s.distance_m > 1014 and io.open(dir .. "/written.txt"), "a trusted scenario did not run")
LUA
lua5.4 "$work/sandbox.lua" "$work" || fail "the sandbox check failed"
echo "check_rock: $(wc -l <"$work/both.txt") numbers identical; the sandbox holds; the engine model answers"
