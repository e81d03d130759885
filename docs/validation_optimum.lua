-- The optimum's table of docs/validation.md ("The optimum"): for the paper's car and engine,
-- throttle and quality load control, the fuel of the paper's rules, of A-ECMS and of the DP
-- optimum (airhybrid.optimize), hybrid and conventional, on five cycles, at dt = 1 s.
--   ./build/airhybrid lua --cycles ../shared/cycles docs/validation_optimum.lua
-- (a few minutes: Artemis urban needs the optimiser's full two-variable state).  Where a
-- shipped strategy cannot run at dt = 1 s (the paper's rules overdraw the tank with one 1 s
-- step of motor flow on most cycles) it runs at 0.1 s, marked *.
local airhybrid = require "airhybrid"
local scen = "../scenarios/" -- dofile resolves relative paths against this file
local bus = dofile(scen .. "_city_bus.lua")
local named = airhybrid.cycles.named
local cycles = {
    { "NEDC", function() return airhybrid.cycles.nedc() end },
    { "WLTC 3b", function() return named "wltc_class3b" end },
    { "UDDS", function() return named "udds" end },
    { "Artemis urban", function() return named "artemis_urban" end },
    { "city bus", function() return bus.cycle() end },
}

local function scenario(file, cycle, control, dt)
    local s = dofile(scen .. file)
    s.cycle = cycle()
    s.dt = dt or 1
    s.expect = nil
    s.engine.load_control = control
    return s
end

local function run(file, cycle, control)
    local ok, r = pcall(airhybrid.run, scenario(file, cycle, control))
    if ok then return r.fuel_energy_J, "" end
    return airhybrid.run(scenario(file, cycle, control, 0.1)).fuel_energy_J, "*"
end

local MODES = { "off", "idle", "cutoff", "conventional", "motor", "pump", "supercharge",
    "undercharge" }
for _, control in ipairs { "throttle", "quality" } do
    print(("\n%s control, fuel energy in MJ\n"):format(control))
    print("| cycle | conv. rules | conv. A-ECMS | conv. DP | hybrid rules | hybrid A-ECMS "
        .. "| hybrid DP | DP hybrid vs DP conv. | DP state | the hybrid optimum's modes (s) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for _, c in ipairs(cycles) do
        local f, o = {}, nil
        for _, car in ipairs { "conventional", "hybrid" } do
            local r, rm = run("paper_" .. car .. ".lua", c[2], control)
            local e, em = run("ecms_" .. car .. ".lua", c[2], control)
            o = airhybrid.optimize(scenario("paper_" .. car .. ".lua", c[2], control))
            f[car] = { r, rm, e, em, o.replay.fuel_energy_J }
        end
        local modes = {}
        for _, m in ipairs(MODES) do
            local t = o.replay.time_in_mode_s[m] or 0
            if t > 0 then modes[#modes + 1] = ("%s %.0f"):format(m, t) end
        end
        local cv, hy = f.conventional, f.hybrid
        print(("| %s | %.2f%s | %.2f%s | %.2f | %.2f%s | %.2f%s | %.2f | %.1f %% | %s | %s |"):format(
            c[1], cv[1] * 1e-6, cv[2], cv[3] * 1e-6, cv[4], cv[5] * 1e-6, hy[1] * 1e-6, hy[2],
            hy[3] * 1e-6, hy[4], hy[5] * 1e-6, 100 * (cv[5] - hy[5]) / cv[5], o.state,
            table.concat(modes, ", ")))
    end
end
