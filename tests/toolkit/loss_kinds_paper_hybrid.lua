-- Energy by loss kind on the paper's hybrid over the NEDC (scenarios/paper_hybrid.lua),
-- checked against the time series a predicate sees
-- (docs/model.md, section 8, "Energy by loss kind"). Each kind is recomputed from the rows as
-- power times step length, from its own physics, never from the summary's flat fields:
--   engine_thermal   fuel_rate Q_LHV - (T + T_f) w_e - tank_enthalpy_rate   (the engine's
--                    control volume: fuel in, indicated work and the tank's enthalpy out)
--   engine_friction  T_f w_e (eq 51)
--   tank_wall_heat   sum of tank_enthalpy_rate dt less the internal energy gained, U = m c_v T
--   driveline        driveline_loss_W + clutch_slip_power_W
--   friction_brakes  F_b v_avg dt
--   road             (F_e - F_b) v_avg dt less the kinetic energy gained (eq 55)
-- and the kinds with the tank's and the car's energy change must give the rows' fuel: a
-- joule booked under the wrong kind, or lost, shows. The tolerance, 1e-9 of the fuel energy,
-- is the round-off of 11800 steps' sums (the summary closes its balance to ~1e-13).
local airhybrid = require "airhybrid"
local P = airhybrid.presets

local engine = P.engine() -- paper_hybrid's (Table I)
local cv = engine.gas_constant / (engine.gamma - 1) -- J/(kg K), Table I
local lhv = engine.lhv
local mass = P.vehicle().mass

local function from_rows(series)
    local t, v = series.time_s, series.speed_mps
    local k = { engine_thermal = 0, engine_friction = 0, tank_wall_heat = 0, driveline = 0,
        friction_brakes = 0, road = 0 }
    local fuel, enth, newton = 0, 0, 0
    for i = 2, #t do
        local h = t[i] - t[i - 1]
        local dx = 0.5 * (v[i - 1] + v[i]) * h
        local turning = series.clutch[i] ~= "open" or series.mode[i] == "idle"
        local we, T, Tf = series.engine_speed_radps[i], series.engine_torque_Nm[i],
            series.friction_torque_Nm[i]
        local w_ind = turning and (T + Tf) * we or 0
        local f = series.fuel_rate_kgps[i] * lhv
        fuel = fuel + f * h
        k.engine_thermal = k.engine_thermal + (f - w_ind - series.tank_enthalpy_rate_W[i]) * h
        k.engine_friction = k.engine_friction + (turning and Tf * we or 0) * h
        enth = enth + series.tank_enthalpy_rate_W[i] * h
        k.driveline = k.driveline + (series.driveline_loss_W[i] + series.clutch_slip_power_W[i]) * h
        k.friction_brakes = k.friction_brakes + series.force_brake_N[i] * dx
        newton = newton + (series.force_engine_N[i] - series.force_brake_N[i]) * dx
    end
    local n = #t
    local du = cv * (series.tank_mass_kg[n] * series.tank_temperature_K[n] -
        series.tank_mass_kg[1] * series.tank_temperature_K[1])
    local dke = 0.5 * mass * (v[n] ^ 2 - v[1] ^ 2)
    k.tank_wall_heat = enth - du
    k.road = newton - dke
    return k, fuel, du, dke
end

-- paper_hybrid's fields (scenarios/paper_hybrid.lua), written again: the sandbox of `airhybrid
-- test` reads no file outside this directory, so the shipped file cannot be dofile'd here
return {
    name = "loss_kinds_paper_hybrid",
    description = "paper_hybrid's energy by loss kind against its time series",
    engine = engine,
    tank = P.tank(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = airhybrid.strategies.paper_hybrid { braking = "decel" },
    dt = 0.1,
    expect = {
        { name = "each loss kind is its rows' P dt", check = function(series, summary)
            local want, fuel = from_rows(series)
            local got = summary.energy_by_loss_kind_J
            if type(got) ~= "table" then return false, "no energy_by_loss_kind_J", "an object" end
            local tol, n = 1e-9 * fuel, 0
            for name, w in pairs(want) do
                n = n + 1
                if type(got[name]) ~= "number" or math.abs(got[name] - w) > tol then
                    return false, string.format("%s = %s J", name, tostring(got[name])),
                        string.format("%.9g J from the rows", w)
                end
            end
            local extra = 0
            for _ in pairs(got) do extra = extra + 1 end
            if extra ~= n then return false, extra .. " kinds", n .. " kinds" end
            return true, n .. " kinds agree", n .. " kinds agree"
        end },
        { name = "kinds + tank + kinetic energy = fuel", check = function(series, summary)
            local k, fuel, du, dke = from_rows(series)
            local s = du + dke
            for _, w in pairs(k) do s = s + w end
            local g = summary.tank_energy_change_J + summary.kinetic_energy_change_J
            for _, w in pairs(summary.energy_by_loss_kind_J) do g = g + w end
            local f = summary.fuel_energy_J
            -- the summary's own sum to its residual (and the round-off of another order)
            local ok_sum = math.abs(g - f) <= (math.abs(summary.energy_balance_residual) + 1e-13) * f
            local ok_rows = math.abs(s - fuel) <= 1e-9 * fuel and math.abs(fuel - f) <= 1e-9 * f
            local got = string.format("summary %.12g J, rows %.12g J", g, s)
            return ok_sum and ok_rows, got, string.format("fuel %.12g J (rows %.12g J)", f, fuel)
        end },
        -- the run exercises every kind: the pump's braking, the motor, the brakes
        { name = "every kind is booked", check = function(_, summary)
            for name, w in pairs(summary.energy_by_loss_kind_J) do
                if name ~= "tank_wall_heat" and not (w > 1e3) then return false, name .. " = " .. w, "> 1 kJ" end
            end
            return true, "all > 1 kJ but the adiabatic wall", "all > 1 kJ but the adiabatic wall"
        end },
    },
}
