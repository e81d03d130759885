-- The optimiser from Lua (airhybrid.optimize) against the shipped strategies and its own
-- replay; needs --trust: it writes the schedule to a CSV file and replays it from there.
--   * on three cycles the replayed optimum burns no more fuel than the paper's rules or
--     A-ECMS, hybrid and conventional, within the grid tolerance (0.5 %), and ends
--     charge-sustaining (tank pressure at least the initial);
--   * the replay agrees with the DP's prediction within 0.5 % of fuel;
--   * the shipped replay strategy, from the CSV, burns exactly what optimize's replay burns,
--     the file named by an absolute path or relative to the scenario file;
--   * doubling the tank grid changes the optimum by less than 0.5 %.
-- dt = 1 s keeps it short (docs/validation.md has the 0.1 s figures).
local airhybrid = require "airhybrid"
local scen = "../../scenarios/"
local GRID_TOL = 0.005
-- Every mode but supercharging: on the NEDC and the UDDS the optimiser leaves it out by
-- itself (no step asks for more than the conventional full load), on Artemis urban it would
-- need the full two-variable state, which takes some ten times longer than CI should spend
-- here.  An optimum over fewer modes can only burn more: the comparisons stay valid.
local MODES = { "off", "idle", "cutoff", "conventional", "motor", "pump", "undercharge" }

local n_ok, n_fail = 0, 0
local function check(ok, what)
    if ok then
        n_ok = n_ok + 1
        print("ok    " .. what)
    else
        n_fail = n_fail + 1
        print("FAIL  " .. what)
    end
end

local cycles = { { "nedc", airhybrid.cycles.nedc() } }
local dir = os.getenv("AH_CYCLES_DIR")
for _, name in ipairs { "udds", "artemis_urban" } do
    local f = dir and io.open(dir .. "/" .. name .. ".csv")
    if f then
        f:close()
        cycles[#cycles + 1] = { name, airhybrid.cycles.csv(dir .. "/" .. name .. ".csv") }
    else
        print("skip  " .. name .. ": no reference cycles (AH_CYCLES_DIR)")
    end
end

local function scenario(file, cycle)
    local s = dofile(scen .. file)
    s.cycle = cycle
    s.dt = 1
    s.expect = nil
    return s
end

-- A shipped strategy's fuel at dt = 1 s; where it cannot run at that step (the paper's rules
-- overdraw the tank with one 1 s step of motor flow on every cycle but the NEDC), at the
-- scenario's own 0.1 s, whose fuel differs from the 1 s model's by well under 0.5 %
-- (test_run.lua).
local function run_strategy(file, cycle)
    local ok, sum = pcall(airhybrid.run, scenario(file, cycle))
    if ok then return sum.fuel_energy_J, 1 end
    local s = scenario(file, cycle)
    s.dt = 0.1
    return airhybrid.run(s).fuel_energy_J, 0.1
end

local opt_nedc
for _, c in ipairs(cycles) do
    local name, cycle = c[1], c[2]
    for _, car in ipairs { "hybrid", "conventional" } do
        local s = scenario("paper_" .. car .. ".lua", cycle)
        local o = airhybrid.optimize(s, car == "hybrid" and { modes = MODES } or nil)
        if name == "nedc" and car == "hybrid" then opt_nedc = o end
        local fuel = o.replay.fuel_energy_J
        local rules, rdt = run_strategy("paper_" .. car .. ".lua", cycle)
        local ecms, edt = run_strategy("ecms_" .. car .. ".lua", cycle)
        local tag = ("%s %s: optimum %.4g MJ, rules %.4g MJ (dt %g s), A-ECMS %.4g MJ (dt %g s)")
            :format(name, car, fuel * 1e-6, rules * 1e-6, rdt, ecms * 1e-6, edt)
        check(fuel <= rules * (1 + GRID_TOL), tag .. ": optimum <= rules")
        check(fuel <= ecms * (1 + GRID_TOL), tag .. ": optimum <= A-ECMS")
        check(math.abs(fuel - o.predicted_fuel_energy_J) <= GRID_TOL * o.predicted_fuel_energy_J,
            ("%s %s: replay %.6g J within 0.5 %% of the prediction %.6g J"):format(name, car,
                fuel, o.predicted_fuel_energy_J))
        if car == "hybrid" then
            check(o.state == "pressure", name .. ": the pressure-only state (" .. o.state .. ")")
            check(o.replay.tank_final_pressure_Pa >= o.replay.tank_initial_pressure_Pa,
                ("%s: charge-sustaining, %.6g -> %.6g Pa"):format(name,
                    o.replay.tank_initial_pressure_Pa, o.replay.tank_final_pressure_Pa))
        else
            check(o.state == "none", name .. " conventional: no state (" .. o.state .. ")")
        end
        check(o.replay.trace_miss_steps == 0 and o.replay.max_speed_error_mps < 1e-3,
            name .. " " .. car .. ": the replay follows the trace")
    end
end

-- the shipped replay strategy from the CSV file
local path = os.tmpname()
local f = assert(io.open(path, "w"))
f:write("# a schedule\ntime_s,mode,gear,ignored\n")
for i = 1, #opt_nedc.schedule.time_s do
    f:write(("%.17g,%s,%d,x\n"):format(opt_nedc.schedule.time_s[i], opt_nedc.schedule.mode[i],
        opt_nedc.schedule.gear[i]))
end
f:close()
local s = scenario("paper_hybrid.lua", airhybrid.cycles.nedc())
s.strategy = airhybrid.strategies.replay(path)
local rep = airhybrid.run(s)
check(rep.fuel_energy_J == opt_nedc.replay.fuel_energy_J,
    ("the replay strategy from the CSV: %.17g J, optimize's replay %.17g J"):format(
        rep.fuel_energy_J, opt_nedc.replay.fuel_energy_J))
-- a relative name is relative to the scenario file that gives it, not to replay.lua, which
-- passes it on (broke: "cannot open '.../lua/airhybrid/strategies/schedule.csv'")
local rdir = os.tmpname()
os.remove(rdir)
assert(os.execute("mkdir -p '" .. rdir .. "'"))
assert(os.execute(("cp '%s' '%s/schedule.csv'"):format(path, rdir)))
local f2 = assert(io.open(rdir .. "/relative.lua", "w"))
f2:write([[
local airhybrid = require "airhybrid"
return { strategy = airhybrid.strategies.replay "schedule.csv" }
]])
f2:close()
local ok_rel, rel = pcall(dofile, rdir .. "/relative.lua")
if ok_rel then
    s.strategy = rel.strategy
    ok_rel, rel = pcall(airhybrid.run, s)
end
check(ok_rel and rel.fuel_energy_J == rep.fuel_energy_J,
    "replay \"schedule.csv\" beside the scenario file: " .. (ok_rel and rel.fuel_energy_J or rel))
os.remove(rdir .. "/schedule.csv")
os.remove(rdir .. "/relative.lua")
os.remove(rdir)
os.remove(path)

-- grid refinement
local fine = airhybrid.optimize(scenario("paper_hybrid.lua", airhybrid.cycles.nedc()),
    { grid = 201, modes = MODES })
local d = math.abs(fine.replay.fuel_energy_J - opt_nedc.replay.fuel_energy_J)
    / fine.replay.fuel_energy_J
check(d < GRID_TOL, ("101 -> 201 tank levels: the optimum changes by %.3f %%"):format(100 * d))

-- bad options name the option and the range
local ok, e = pcall(airhybrid.optimize, scenario("paper_hybrid.lua", airhybrid.cycles.nedc()),
    { grid = 0 })
check(not ok and e:find("options.grid = 0 is not allowed: a whole number from 2 to 10001", 1,
    true), "options.grid = 0: " .. tostring(e))
ok, e = pcall(airhybrid.optimize, scenario("paper_hybrid.lua", airhybrid.cycles.nedc()),
    { stage = 7 })
check(not ok and e:find("stage = 7 s is not allowed: it must divide the cycle's 1180 s", 1, true),
    "options.stage = 7: " .. tostring(e))

print(("%d ok, %d failed"):format(n_ok, n_fail))
if n_fail > 0 then error(n_fail .. " check(s) failed") end
