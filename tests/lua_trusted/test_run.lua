-- Whole runs from Lua (needs --trust: it writes a strategy file and re-runs it).
--   * a strategy changed on disk changes the result, with no rebuild;
--   * dividing the time step by 10 changes fuel and effective work by less than 0.5 %;
--   * every run closes its energy balance to 1e-6 and conserves the tank's mass;
--   * the summary has every field the issue names;
--   * the energy by loss kind groups the flat fields and closes the balance.
local airhybrid = require "airhybrid"
-- dofile resolves relative paths against this file
local scen = "../../scenarios/"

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

-- 1. a strategy written to disk, run, rewritten, run again
local dir = os.tmpname()
os.remove(dir)
assert(os.execute("mkdir -p '" .. dir .. "'"))
local sfile = dir .. "/my_strategy.lua"
local function write_strategy(upshift_rpm)
    local f = assert(io.open(sfile, "w"))
    f:write(([[
local airhybrid = require "airhybrid"
return { step = function(s)
    if s.speed < 0.01 and s.target_speed < 0.01 then return "idle", 1 end
    return "conventional", airhybrid.shift(s, 1000 * airhybrid.RPM, %d * airhybrid.RPM)
end }
]]):format(upshift_rpm))
    f:close()
end
local function run_with_file()
    local s = dofile(scen .. "paper_conventional.lua")
    s.strategy = dofile(sfile) -- read from disk now, every time
    return airhybrid.run(s)
end
write_strategy(2500)
local a = run_with_file()
write_strategy(1800)
local b = run_with_file()
check(a.fuel_energy_J ~= b.fuel_energy_J,
    ("changing the strategy file changes the fuel (%.4f MJ -> %.4f MJ)"):format(
        a.fuel_energy_J / 1e6, b.fuel_energy_J / 1e6))
-- and the shipped rule is what the first file encodes
local paper = airhybrid.run(dofile(scen .. "paper_conventional.lua"))
check(paper.fuel_energy_J == a.fuel_energy_J, "the same rule from a user file gives bit-identical fuel")
os.remove(sfile)
os.remove(dir)

-- 2. time step: 0.1 s -> 0.01 s
for _, name in ipairs { "paper_conventional.lua", "paper_hybrid.lua" } do
    local s1 = dofile(scen .. name)
    s1.dt = 0.1
    local r1 = airhybrid.run(s1)
    local s2 = dofile(scen .. name)
    s2.dt = 0.01
    local r2 = airhybrid.run(s2)
    local df = math.abs(r2.fuel_energy_J - r1.fuel_energy_J) / r1.fuel_energy_J
    local dw = math.abs(r2.effective_work_J - r1.effective_work_J) / r1.effective_work_J
    check(df < 0.005 and dw < 0.005,
        ("%s: dt 0.1 -> 0.01 s changes fuel by %.3g %% and effective work by %.3g %%"):format(
            name, 100 * df, 100 * dw))
    for _, r in ipairs { r1, r2 } do
        check(math.abs(r.energy_balance_residual) < 1e-6,
            ("%s: energy balance residual %.3g"):format(name, r.energy_balance_residual))
        if r.has_tank then
            local m = r.tank_initial_mass_kg + r.tank_mass_in_kg - r.tank_mass_out_kg
            check(math.abs(m - r.tank_final_mass_kg) <= 1e-12 * r.tank_initial_mass_kg,
                ("%s: tank mass %.9g kg = initial + in - out"):format(name, r.tank_final_mass_kg))
        end
    end
end

-- 3. the JSON fields the issue names
local required = { "fuel_energy_J", "fuel_mass_kg", "effective_work_J", "wheel_positive_energy_J",
    "brake_energy_J", "clutch_slip_energy_J", "recovered_braking_energy_J", "efficiency",
    "distance_m", "duration_s", "time_in_mode_s", "max_speed_error_mps", "energy_balance_residual",
    "has_tank" }
for _, k in ipairs(required) do check(paper[k] ~= nil, "summary has " .. k) end
-- the tank's state: numbers with a tank, nil (JSON null) for a conventional car, which has none
local tank_fields = { "tank_initial_pressure_Pa", "tank_final_pressure_Pa", "tank_initial_temperature_K",
    "tank_final_temperature_K", "tank_initial_mass_kg", "tank_final_mass_kg", "tank_min_pressure_Pa",
    "tank_max_pressure_Pa", "tank_initial_exergy_J", "tank_final_exergy_J", "tank_mass_in_kg",
    "tank_mass_out_kg" }
local hybrid = airhybrid.run(dofile(scen .. "paper_hybrid.lua"))
check(paper.has_tank == false and hybrid.has_tank == true, "has_tank: false conventional, true hybrid")
for _, k in ipairs(tank_fields) do
    check(paper[k] == nil, "a conventional car's summary has no " .. k)
    check(type(hybrid[k]) == "number", "a hybrid's summary has " .. k)
end
check(paper.tank_energy_change_J == 0, "a conventional car's tank energy change is 0 J")
check(math.abs(paper.distance_m - 11013.19) < 0.5, ("NEDC distance %.2f m"):format(paper.distance_m))

-- 4. energy by loss kind in airhybrid.run's summary: the six groups of the JSON, each the sum
-- of the flat fields it groups (docs/model.md, section 8), and with the tank's and the car's
-- energy change they give the fuel to the balance's residual (the kinds checked against the
-- time series: tests/toolkit/loss_kinds_paper_hybrid.lua and tests/unit/test_energy.c)
local groups = {
    engine_thermal = { "combustion_loss_J", "exhaust_energy_J" },
    engine_friction = { "friction_work_J" },
    tank_wall_heat = { "tank_wall_heat_J" },
    driveline = { "driveline_loss_J", "clutch_slip_energy_J" },
    friction_brakes = { "brake_energy_J" },
    road = { "rolling_energy_J", "aero_energy_J", "grade_energy_J" },
}
for _, r in ipairs({ paper, hybrid }) do
    local lk = r.energy_by_loss_kind_J
    check(type(lk) == "table", r.scenario .. ": energy_by_loss_kind_J is a table")
    local total, n = r.tank_energy_change_J + r.kinetic_energy_change_J, 0
    for name, fields in pairs(groups) do
        local want = 0
        for _, f in ipairs(fields) do want = want + r[f] end
        check(lk and lk[name] == want, ("%s: %s = %s J, the sum of %s"):format(r.scenario, name,
            tostring(lk and lk[name]), table.concat(fields, " + ")))
        total = total + (lk and lk[name] or 0)
    end
    for _ in pairs(lk or {}) do n = n + 1 end
    check(n == 6, r.scenario .. ": six kinds, no other")
    check(math.abs(total - r.fuel_energy_J) <= (math.abs(r.energy_balance_residual) + 1e-13)
        * r.fuel_energy_J, ("%s: kinds + stores %.10g J = fuel %.10g J"):format(r.scenario, total,
        r.fuel_energy_J))
end

print(("%d passed, %d failed"):format(n_ok, n_fail))
if n_fail > 0 then error("test_run failed") end
