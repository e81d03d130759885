-- Tests for airhybrid.presets.  Plain Lua 5.4; prints one line per check and raises an error
-- at the end if any check failed.
--
--   lua5.4 -e 'package.path="/work/main/lua/?.lua;"..package.path' tests/lua/test_presets.lua
--
-- Expected values are the paper's Tables I-III converted to SI by hand.

local presets = require "airhybrid.presets"

local n_ok, n_fail = 0, 0
local function check(name, cond, detail)
    if cond then
        n_ok = n_ok + 1
        print("ok    " .. name)
    else
        n_fail = n_fail + 1
        print("FAIL  " .. name .. (detail ~= nil and (": " .. tostring(detail)) or ""))
    end
end

local function near(a, b, tol) return type(a) == "number" and math.abs(a - b) <= tol * math.max(1, math.abs(b)) end

-- Checks every expected field and that there are no others (catches misspelt names).
local function check_fields(label, t, want)
    for k, v in pairs(want) do
        local got = t[k]
        if type(v) == "number" then
            check(string.format("%s.%s = %.10g", label, k, v), near(got, v, 1e-12), got)
        elseif type(v) == "table" then
            check_fields(label .. "." .. k, got or {}, v)
        else
            check(string.format("%s.%s = %s", label, k, tostring(v)), got == v, got)
        end
    end
    local extra = {}
    for k in pairs(t) do if want[k] == nil then extra[#extra + 1] = tostring(k) end end
    table.sort(extra)
    check(label .. ": no fields beyond the specified ones", #extra == 0, table.concat(extra, ", "))
end

local ENGINE = {
    displacement = 2000e-6,          -- 2000 cm^3
    compression_ratio = 10,
    gas_constant = 288,
    gamma = 1.4,
    intake_pressure = 100000,        -- 0.1 MPa
    intake_temperature = 300,
    exhaust_pressure = 110000,       -- 0.11 MPa
    backflow_temperature = 300,
    lhv = 42500e3,                   -- 42500 kJ/kg
    combustion_efficiency = 0.8,
    eps_v = 0.5,
    afr_stoich = 14.6,
    afr_rich = 14.6,
    load_control = "throttle",
    throttle_min_pressure = 10000,
    peak_pressure_limit = 12000000,
    friction = { a = 0.776, b = 0.189, c = 0.0209 },
    idle_speed = 83.775804095727823, -- 800 rpm = 800 * 2 pi / 60 rad/s
    max_speed = 628.31853071795865,  -- 6000 rpm = 200 pi rad/s
    charging_valve = true,
}
local TANK = {
    volume = 50e-3,                  -- 50 dm^3
    pressure = 2000000,              -- 2 MPa
    temperature = 300,
    min_pressure = 200000,
    wall_conductance = 0,
    ambient_temperature = 300,
}
local VEHICLE = {
    mass = 800,
    rolling_coefficient = 0.00863,
    frontal_area = 2.06,
    drag_coefficient = 0.312,
    air_density = 1.293,
    wheel_radius = 0.282,
    gear_ratios = { 13.45, 7.57, 5.01, 3.77, 2.84 },
    driveline_efficiency = 0.8,
    gravity = 9.81,
}

check_fields("engine", presets.engine(), ENGINE)
check_fields("tank", presets.tank(), TANK)
check_fields("vehicle", presets.vehicle(), VEHICLE)
check("vehicle: 5 gears", #presets.vehicle().gear_ratios == 5)
check("tank.max_pressure left nil (C default p_i eps^gamma)", presets.tank().max_pressure == nil)

do -- consistency: the initial tank pressure is below the pump limit p_i (V_M/V_m)^gamma
    local e, t = presets.engine(), presets.tank()
    local pmax = e.intake_pressure * e.compression_ratio ^ e.gamma
    check(string.format("p_i eps^gamma = %.4f MPa (2.512 MPa) > initial tank pressure", pmax / 1e6),
        near(pmax, 2.51189e6, 1e-5) and t.pressure < pmax)
    local fmep2000 = e.friction.a + e.friction.b * 2 + e.friction.c * 4
    check(string.format("Bidan FMEP at 2000 rpm = %.4f bar (1.2376)", fmep2000), near(fmep2000, 1.2376, 1e-9))
end

local conv = presets.conventional_engine()
check("conventional_engine: charging_valve = false", conv.charging_valve == false)
do
    local want = {}
    for k, v in pairs(ENGINE) do want[k] = v end
    want.charging_valve = false
    check_fields("conventional_engine", conv, want)
end

-- fresh copies
do
    local e1 = presets.engine()
    e1.displacement = 1e-3
    e1.friction.a = 99
    e1.charging_valve = false
    e1.new_field = 1
    local e2 = presets.engine()
    check("engine: changing a field does not affect the next call", e2.displacement == 2.0e-3 and e2.new_field == nil)
    check("engine: changing a nested field does not affect the next call", e2.friction.a == 0.776)
    check("engine: charging_valve still true after a caller cleared it", e2.charging_valve == true)
    check("engine: no shared subtables between calls", e1.friction ~= e2.friction)

    local c1 = presets.conventional_engine()
    c1.friction.b = 0
    check("conventional_engine: copies are fresh", presets.conventional_engine().friction.b == 0.189
        and presets.engine().friction.b == 0.189)
    check("conventional_engine does not share friction with engine",
        presets.conventional_engine().friction ~= presets.engine().friction)

    local v1 = presets.vehicle()
    v1.gear_ratios[1] = 1
    v1.gear_ratios[6] = 2
    v1.mass = 1500
    local v2 = presets.vehicle()
    check("vehicle: gear_ratios copied fresh",
        v2.gear_ratios[1] == 13.45 and #v2.gear_ratios == 5 and v1.gear_ratios ~= v2.gear_ratios)
    check("vehicle: mass unaffected by an earlier change", v2.mass == 800)

    local t1 = presets.tank()
    t1.pressure = 0.5e6
    t1.max_pressure = 3e6
    local t2 = presets.tank()
    check("tank: fresh copy each call", t2.pressure == 2e6 and t2.max_pressure == nil and t1 ~= t2)
end

print(string.format("%d passed, %d failed", n_ok, n_fail))
if n_fail > 0 then error(n_fail .. " check(s) failed", 0) end
