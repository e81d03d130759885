-- Adaptive equivalent-consumption minimisation (A-ECMS), a strategy beyond the paper's rules.
--
-- Each step, for every gear the engine can run in and every mode the tank allows, it asks the
-- engine model what delivering the demanded torque costs (airhybrid.engine_model:solve) and
-- picks the cheapest by
--     J = fuel power + price * (power drawn from the tank)
-- where the fuel power is m_f Q_LHV per second and the tank power is the enthalpy rate out of
-- the tank (the pump and undercharging make it negative: a gain).  The price (J of fuel per J
-- of tank energy) adapts to the tank's state of charge,
--     price = price0 * (1 + gain * (soc_target - soc) / soc_target)
-- so that the run ends near where it started (charge-sustaining).  soc is the pressure fraction
-- p_t / p_max, the tank's stored-energy measure in the adiabatic model (docs/model.md 6).
local airhybrid = require "airhybrid"
local RPM = airhybrid.RPM

return function(p)
    p = p or {}
    local price0 = p.price or 3.0      -- J/J
    local gain = p.soc_gain or 20.0    -- price change per relative SOC error
    local soc_target = p.soc_target    -- default: the state of charge at the first step
    local stop = p.stop_speed or 0.01  -- m/s
    local lhv = p.lhv or 42.5e6        -- J/kg, the engine's Q_LHV
    local modes_drive = p.modes or { "conventional", "undercharge", "motor", "supercharge" }
    local gear_speed, demand_torque = airhybrid.gear_speed, airhybrid.demand_torque
    local opts = { fallback = "conventional" }

    local function cost(op, price)
        return op.fuel_rate * lhv - price * op.tank_power
    end

    -- Fuel rate (kg/s) of conventional mode for a torque, as the driveline will run it: fired
    -- inside the envelope; below the least fired torque the fuel is cut in a fraction of the
    -- cycles, down to full cut-off (docs/model.md 3.7).  nil if the torque is out of reach.
    local function conventional_fuel(engine, w, torque)
        local op = engine:solve("conventional", w, 1e5, 300, torque)
        if not op then return nil end
        if op.fit == "exact" then return op.fuel_rate end
        if op.fit == "clamped_max" then return nil end
        local tcut = engine:envelope("cutoff", w)
        if torque <= tcut then return 0 end
        local f = (op.torque - torque) / (op.torque - tcut)
        return (1 - f) * op.fuel_rate
    end

    return {
        name = "ecms",
        step = function(s)
            if s.speed < stop and s.target_speed < stop then
                -- the hybrid stops its engine; a conventional one idles
                return s.charging_valve and "off" or "idle", 1
            end
            if not s.charging_valve then
                -- a conventional engine: the same optimiser over gears, conventional mode only
                local best_g, best_j = nil, math.huge
                for g = 1, s.n_gears do
                    local w = gear_speed(s, g)
                    if w >= s.clutch_slip_speed and w <= s.max_speed then
                        local j = conventional_fuel(s.engine, w, demand_torque(s, g))
                        if j and j < best_j then best_j, best_g = j, g end
                    end
                end
                if not best_g then return "conventional", airhybrid.shift(s, 1000 * RPM, 2500 * RPM) end
                return "conventional", best_g
            end
            soc_target = soc_target or s.soc_pressure
            local price = price0 * (1 + gain * (soc_target - s.soc_pressure) / soc_target)
            if price < 0 then price = 0 end
            local p_t, T_t = s.tank_pressure, s.tank_temperature
            local best_mode, best_gear, best = nil, nil, math.huge
            for g = 1, s.n_gears do
                local w = gear_speed(s, g)
                if w <= s.max_speed then
                    local torque = demand_torque(s, g)
                    if s.force < 0 then
                        -- braking: the pump stores energy, cut-off costs nothing
                        local op = s.engine:solve("pump", w, p_t, T_t, torque)
                        if op and op.fit == "exact" and p_t < s.tank_max_pressure then
                            local j = cost(op, price)
                            if j < best then best, best_mode, best_gear = j, "pump", g end
                        end
                        if w >= s.clutch_slip_speed then
                            local f = conventional_fuel(s.engine, w, torque)
                            if f and f * lhv < best then
                                best, best_mode, best_gear = f * lhv, "conventional", g
                            end
                        end
                    else
                        for _, mode in ipairs(modes_drive) do
                            local combustion = mode ~= "motor"
                            local ok_speed = not combustion or w >= s.clutch_slip_speed
                            local ok_tank = true
                            if mode == "motor" or mode == "supercharge" then
                                ok_tank = p_t > s.tank_min_pressure * 1.05
                            elseif mode == "undercharge" then
                                ok_tank = p_t < s.tank_max_pressure
                            end
                            if ok_speed and ok_tank then
                                local op = s.engine:solve(mode, w, p_t, T_t, torque)
                                if op and op.fit == "exact" then
                                    local j = cost(op, price)
                                    if j < best then best, best_mode, best_gear = j, mode, g end
                                end
                            end
                        end
                    end
                end
            end
            if not best_mode then
                -- nothing delivers it exactly (a hard launch, the top of the envelope): the
                -- paper's gear rule and conventional, which the driveline slips if need be
                best_mode, best_gear = "conventional", airhybrid.shift(s, 1000 * RPM, 2500 * RPM)
            end
            return best_mode, best_gear, opts
        end,
    }
end
