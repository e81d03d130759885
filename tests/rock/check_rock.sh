#!/bin/sh
# check_rock.sh AIRHYBRID SCENARIO — the airhybrid module from a stock lua5.4 (LuaRocks, or the
# build's rock/ with LUA_PATH and LUA_CPATH set by the caller): `require "airhybrid"` works;
# airhybrid.run(SCENARIO), airhybrid.run of the table the file returns (dofile'd in the host)
# and airhybrid.run of a table whose strategy replays a schedule read by
# airhybrid.schedule_csv each give the same summary as `AIRHYBRID run` of the same scenario
# file (every number identical); schedule_csv gives the columns of the file as awk reads them;
# airhybrid.optimize of a table gives the schedule and fuel figures of `AIRHYBRID optimize`;
# the engine model answers; the sandbox holds for a scenario run through the module, as a file
# or a table, unless it is trusted (docs/install.md, "From a stock Lua").
set -eu
bin=$1
scenario=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_rock: $*" >&2; exit 1; }

# numbers.lua: prints every number of a summary, "field value" (and time_in_mode_s.MODE)
cat >"$work/numbers.lua" <<'LUA'
return function(s)
    local keys = {}
    for k, v in pairs(s) do if type(v) == "number" then keys[#keys + 1] = k end end
    table.sort(keys)
    for _, k in ipairs(keys) do print(k, ("%.17g"):format(s[k])) end
    for k, v in pairs(s.time_in_mode_s or {}) do
        print("time_in_mode_s." .. k, ("%.17g"):format(v))
    end
end
LUA
# same NAME CLI_JSON LUA_TXT: every number that both print is identical (the file run of the
# module leaves out what the CLI computes from extra runs, corrected_fuel_energy_J; a table
# run has it, as the program's airhybrid.run(table) has)
same() {
    awk '
        /^  "time_in_mode_s": \{/ { inm = 1; next }
        inm && /^  \}/ { inm = 0; next }
        { line = $0; gsub(/[",]/, "", line); n = split(line, f, /: */) }
        inm && n == 2 { sub(/^ +/, "", f[1]); print "time_in_mode_s." f[1], f[2]; next }
        /^  "[a-zA-Z_]+": -?[0-9]/ && n == 2 { sub(/^ +/, "", f[1]); print f[1], f[2] }
    ' "$2" | sort >"$work/cli.txt"
    sort "$3" | tr '\t' ' ' >"$work/lua_sorted.txt"
    [ "$(wc -l <"$work/cli.txt")" -gt 20 ] || fail "$1: too few numbers in the CLI's summary"
    join "$work/cli.txt" "$work/lua_sorted.txt" >"$work/both_$1.txt"
    [ "$(wc -l <"$work/both_$1.txt")" -gt 20 ] ||
        fail "$1: too few fields in common: $(head -c 400 "$3")"
    awk -v what="$1" '$2 != $3 { print "check_rock: " what ": " $1 ": airhybrid run " $2 \
        ", airhybrid.run " $3; bad = 1 } END { exit bad }' "$work/both_$1.txt" || exit 1
}

"$bin" run "$scenario" --json >"$work/cli.json"
cat >"$work/run.lua" <<'LUA'
local airhybrid = require "airhybrid"
assert(airhybrid.host == true, "not the host module")
local numbers = dofile(arg[2] .. "/numbers.lua")
local s
if arg[3] == "table" then
    -- the table the scenario file returns, built in this state (its shipped strategy is
    -- built again in the scenario's own state from its name and parameters)
    local t = dofile(arg[1])
    assert(type(t) == "table" and type(t.strategy) ~= "string", "not a table scenario")
    s = airhybrid.run(t)
    assert(s.corrected_fuel_energy_J, "a table run gives the corrected fuel energy")
else
    s = airhybrid.run(arg[1])
end
numbers(s)
-- the engine model through the proxy: eq 51 at 2000 rpm, FMEP = 0.776 + 0.189*2 + 0.0209*4 bar
local m = airhybrid.engine_model(airhybrid.presets.engine())
local fmep = (0.776 + 0.189 * 2 + 0.0209 * 4) * 1e5
local want = fmep * 2e-3 / (4 * math.pi)
local got = m:friction(2000 * airhybrid.RPM)
assert(math.abs(got - want) < 1e-9 * want, ("friction %.17g, expected %.17g"):format(got, want))
LUA
lua5.4 "$work/run.lua" "$scenario" "$work" file >"$work/lua.txt" ||
    fail "lua5.4: require or run failed"
same file "$work/cli.json" "$work/lua.txt"
lua5.4 "$work/run.lua" "$scenario" "$work" table >"$work/lua_table.txt" ||
    fail "lua5.4: run of a scenario table failed"
same table "$work/cli.json" "$work/lua_table.txt"

# schedule_csv: the optimum of a short scenario, replayed by `airhybrid run` of a file whose
# strategy reads the schedule (replay "FILE", relative to the scenario file, not to replay.lua,
# which passes the name on) and by airhybrid.run of a table whose strategy replays the columns
# schedule_csv read in the host
cat >"$work/ece_rules.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return { name = "ece_rules", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
         cycle = airhybrid.cycles.ece15(), dt = 0.1, strategy = airhybrid.strategies.paper_hybrid() }
LUA
"$bin" optimize "$work/ece_rules.lua" --schedule "$work/schedule.csv" --json \
    >"$work/cli_optimize.json" || fail "airhybrid optimize failed"
cat >"$work/ece.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return { name = "ece_replay", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
         cycle = airhybrid.cycles.ece15(), dt = 0.1,
         strategy = airhybrid.strategies.replay "schedule.csv" }
LUA
"$bin" run "$work/ece.lua" --json >"$work/cli_replay.json" || fail "airhybrid run of the replay"
cat >"$work/replay.lua" <<'LUA'
local airhybrid = require "airhybrid"
local numbers = dofile(arg[1] .. "/numbers.lua")
local sch = airhybrid.schedule_csv(arg[1] .. "/schedule.csv")
-- the columns, as awk reads them (checked against the file by the shell)
local out = assert(io.open(arg[1] .. "/schedule_lua.txt", "w"))
for i = 1, #sch.time_s do
    out:write(("%.17g %s %d\n"):format(sch.time_s[i], sch.mode[i], sch.gear[i]))
end
out:close()
local P = airhybrid.presets
numbers(airhybrid.run {
    name = "ece_replay", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
    cycle = airhybrid.cycles.ece15(), dt = 0.1, strategy = airhybrid.strategies.replay(sch),
})
-- airhybrid.optimize of the rules' table: the schedule of the file, the CLI's fuel figures
local o = airhybrid.optimize(dofile(arg[1] .. "/ece_rules.lua"))
for i = 1, #sch.time_s do
    assert(o.schedule.time_s[i] == sch.time_s[i] and o.schedule.mode[i] == sch.mode[i]
        and o.schedule.gear[i] == sch.gear[i], "optimize's schedule differs at row " .. i)
end
assert(#o.schedule.time_s == #sch.time_s, "optimize's schedule has another length")
out = assert(io.open(arg[1] .. "/optimize_lua.txt", "w"))
out:write(("predicted_fuel_energy_J %.17g\npath_fuel_energy_J %.17g\nreplay_fuel_energy_J %.17g\n")
    :format(o.predicted_fuel_energy_J, o.path_fuel_energy_J, o.replay.fuel_energy_J))
out:close()
LUA
lua5.4 "$work/replay.lua" "$work" >"$work/lua_replay.txt" || fail "lua5.4: the replay failed"
same replay "$work/cli_replay.json" "$work/lua_replay.txt"
awk '/^  "(predicted|path|replay)_fuel_energy_J": / { gsub(/[",]/, ""); sub(/^ +/, "");
    sub(/: /, " "); print }' "$work/cli_optimize.json" >"$work/cli_optimize.txt"
[ "$(wc -l <"$work/cli_optimize.txt")" = 3 ] || fail "the CLI's optimize JSON"
cmp -s "$work/cli_optimize.txt" "$work/optimize_lua.txt" ||
    fail "airhybrid.optimize: $(diff "$work/cli_optimize.txt" "$work/optimize_lua.txt" | head -n 6)"
# the file's time_s, mode and gear columns (found by the header's names), printed the same way
awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) c[$i] = i; h = 1; next }
    { printf "%.17g %s %d\n", $c["time_s"], $c["mode"], $c["gear"] }' "$work/schedule.csv" \
    >"$work/schedule_awk.txt"
[ "$(wc -l <"$work/schedule_awk.txt")" -gt 1000 ] || fail "too short a schedule"
cmp -s "$work/schedule_awk.txt" "$work/schedule_lua.txt" ||
    fail "schedule_csv: the columns differ from the file's: $(diff "$work/schedule_awk.txt" \
        "$work/schedule_lua.txt" | head -n 4)"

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

# the sandbox for a table: its cycle file outside the library and opts.cycles is refused, and
# read when trusted (the same run as the cycle read by the host with cycles.csv); a strategy
# of the host's own (a function of the host's state) is refused, trusted or not
cat >"$work/sandbox_table.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local trip = arg[1] .. "/trip.csv"
local f = assert(io.open(trip, "w"))
f:write("time_s,speed_mps\n0,0\n10,5\n30,5\n40,0\n50,0\n")
f:close()
local function scenario(cycle, strategy)
    return { engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(), cycle = cycle,
             strategy = strategy or airhybrid.strategies.paper_hybrid() }
end
local ok, err = pcall(airhybrid.run, scenario(trip))
assert(not ok and err:find(trip, 1, true) and err:find("the sandbox reads only below", 1, true),
    "the sandbox let a table's cycle be read from anywhere: " .. tostring(err))
local trusted = airhybrid.run(scenario(trip), { trust = true })
local host = airhybrid.run(scenario(airhybrid.cycles.csv(trip)))
assert(trusted.distance_m > 100 and trusted.fuel_energy_J == host.fuel_energy_J,
    ("trusted %s J, read by the host %s J"):format(trusted.fuel_energy_J, host.fuel_energy_J))
local own = function(s) return s.speed > 0 and "conventional" or "off", 1 end
for _, o in ipairs { {}, { trust = true } } do
    ok, err = pcall(airhybrid.run, scenario(airhybrid.cycles.ece15(), own), o)
    assert(not ok and err:find("scenario.strategy is not built by a shipped strategy", 1, true),
        "a host's function crossed: " .. tostring(err))
end
-- what init.lua takes from the core works in a host too (both raised "attempt to call a nil
-- value" before): pairs over the shipped strategies, and one_of's "did you mean"
local names, seen = {}, {}
for k, f in pairs(airhybrid.strategies) do
    names[#names + 1] = k
    seen[k] = type(f) == "function"
end
local list = table.concat(names, " ")
assert(seen.paper_hybrid and seen.paper_conventional and seen.replay and #names >= 5,
    "pairs(airhybrid.strategies): " .. list)
table.sort(names)
assert(table.concat(names, " ") == list, "pairs(airhybrid.strategies) not in name order: " .. list)
ok, err = pcall(airhybrid.strategies.paper_hybrid, { braking = "decell" })
assert(not ok and err:find('braking = "decell" is not allowed: "decel" or "friction" (did you '
    .. 'mean "decel"?)', 1, true), "one_of: " .. tostring(err))
-- opts.correct = false as in the program: no corrected fuel energy (with it there is one: the
-- J1711 fit, or the fuel energy itself for a charge-sustaining run)
local ece = scenario(airhybrid.cycles.ece15())
assert(airhybrid.run(ece).corrected_fuel_energy_J
    and airhybrid.run(ece, { correct = false }).corrected_fuel_energy_J == nil, "opts.correct")
-- an error of the table's own comes back naming its field, with no file (a table has none)
ok, err = pcall(airhybrid.run, { engine = P.engine(), vehicle = P.vehicle() })
assert(not ok and err:find("^scenario: tank is missing %(a table%)"), "a table's error: " .. err)
ok, err = pcall(airhybrid.run, scenario({ time = { 0, 10 }, speed = { 0, 1 }, f = print }))
assert(not ok and err:find("scenario.cycle.f is a function of this Lua state", 1, true),
    "a function in the table: " .. tostring(err))
LUA
lua5.4 "$work/sandbox_table.lua" "$work" || fail "the sandbox check of a table failed"
echo "check_rock: $(wc -l <"$work/both_file.txt") numbers identical (file), $(wc -l \
    <"$work/both_table.txt") (table), $(wc -l <"$work/both_replay.txt") (schedule_csv replay);" \
    "optimize's schedule and fuel identical; the sandbox holds; the engine model answers"
