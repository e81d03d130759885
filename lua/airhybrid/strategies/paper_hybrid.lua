-- The paper's hybrid rules (section 4.2), as literally as they can be read, with every
-- threshold a parameter:
--   1. "When the vehicle starts, use pneumatic motor mode as long as the tank is not empty.
--      Then switch to undercharge mode to fill up the tank to 80 % of its capacity."  Two
--      readings, parameter `launch`: "until_empty" (default, literal) = the motor drives from
--      each start until the tank is empty or the driver brakes; "until_combustion_speed" =
--      section 2.1's "pneumatic mode for a few cycles ... combustion as soon as the engine
--      speed is high enough": the motor only until the engine reaches the clutch-slip speed.
--   2. "If the tank is at 80 % of its capacity and speed is greater than 40 km/h, use
--      conventional combustion mode."  Below 40 km/h with the tank full, the only mode left
--      that the rules name is the motor ("low power in-city cruising", section 2.1): used.
--   3. "In braking situations, switch to pneumatic pump mode."  Two readings, parameter
--      `braking`: "decel" = whenever the driver asks for a negative wheel force; "friction" =
--      only when the friction brakes would otherwise act, i.e. when the demand is beyond what
--      conventional engine braking (fuel cut-off) gives.
--   4. "If full load conventional combustion mode torque is not high enough, switch to
--      supercharged mode."
-- The engine is stopped at standstill (section 2.1).  Gear rule as the conventional one.
-- "Capacity" is read on the pressure fraction p_t / p_max by default (`fill_measure`):
-- in the adiabatic tank that is the stored internal energy p V / (gamma - 1) (docs/model.md).
local airhybrid = require "airhybrid"
local RPM, KMH = airhybrid.RPM, airhybrid.KMH

return function(p)
    p = p or {}
    local one_of = airhybrid.one_of
    local braking = one_of("paper_hybrid", "braking", p.braking or "decel", { "decel", "friction" })
    local fill_target = p.fill_target or 0.8  -- of capacity
    local fill_band = p.fill_band or 0.02     -- hysteresis below the target
    local measure = one_of("paper_hybrid", "fill_measure", p.fill_measure or "pressure",
        { "pressure", "mass", "exergy" })
    local field = ({ pressure = "soc_pressure", mass = "soc", exergy = "soc_exergy" })[measure]
    local cruise = p.cruise_speed or 40 * KMH   -- m/s
    local down = p.downshift_speed or 1000 * RPM
    local up = p.upshift_speed or 2500 * RPM
    local empty = p.empty_pressure               -- Pa; default: the tank's minimum
    local stop = p.stop_speed or 0.01
    local supercharge = p.supercharge ~= false
    local low_speed_motor = p.low_speed_motor ~= false
    local launch = one_of("paper_hybrid", "launch", p.launch or "until_empty",
        { "until_empty", "until_combustion_speed" })

    local launching, charging = false, false
    local wot_floor -- N m, set at the first step
    local fallback_conv = { fallback = "conventional" }

    -- what never changes during a run, read from the state once (each read of the read-only
    -- state costs a lookup through its view): the gear rule and eq 56 below are
    -- airhybrid.shift, gear_speed and demand_torque written out on these locals (the same
    -- arithmetic in the same order, so the same numbers; a Lua call and its six view reads
    -- per step cost more than the rest of the rule chain)
    local e_empty, slip, vmax, engine
    local ratios, n_gears, radius, eta = {}, nil, nil, nil

    return {
        name = "paper_hybrid",
        braking = braking,
        -- the step's fields as arguments after s (docs/scripting.md, "strategy.reads"): no
        -- lookups through the read-only view for what the rules read every step
        reads = { "speed", "target_speed", "force", "gear", "engine_speed", "tank_pressure",
            field },
        step = function(s, speed, target_speed, force, g, w_e, p_t, soc)
            if not engine then
                e_empty = empty or s.tank_min_pressure * 1.05
                slip, vmax, engine = s.clutch_slip_speed, s.max_speed, s.engine
                n_gears, radius, eta = s.n_gears, s.wheel_radius, s.driveline_efficiency
                for i = 1, n_gears do ratios[i] = s.gear_ratios[i] end
            end
            if speed == nil then -- called as step(s), without the reads
                speed, target_speed, force, g, w_e, p_t, soc = s.speed, s.target_speed, s.force,
                    s.gear, s.engine_speed, s.tank_pressure, s[field]
            end
            if speed < stop and target_speed < stop then
                launching = true -- the next start is on the motor
                return "off", 1
            end
            -- the paper's gear rule (airhybrid.shift), then eq 56 inverted (gear_speed,
            -- demand_torque: the driveline efficiency in the direction the power flows)
            if w_e > up and g < n_gears then
                g = g + 1
            elseif w_e < down and g > 1 then
                g = g - 1
            end
            local ratio = ratios[g]
            local w = ratio * speed / radius
            local k = ratio / radius
            local torque
            if force >= 0 then torque = force / (k * eta) else torque = force * eta / k end
            if force < 0 then
                launching = false
                if braking == "decel" then return "pump", g, fallback_conv end
                local cut = engine:envelope("cutoff", w)
                if torque < cut then return "pump", g, fallback_conv end
                return "conventional", g
            end
            if launching then
                local done = p_t <= e_empty or (launch == "until_combustion_speed" and w >= slip)
                if not done then return "motor", g, fallback_conv end
                launching = false
            end
            if charging and soc >= fill_target then charging = false end
            if not charging and soc < fill_target - fill_band then charging = true end
            local mode
            if charging then
                mode = "undercharge"
            elseif speed > cruise then
                mode = "conventional"
            elseif low_speed_motor and p_t > e_empty then
                mode = "motor"
            else
                mode = "conventional"
            end
            if supercharge and mode ~= "motor" and w >= slip then
                -- full-load torque falls with speed (friction), so its value at the greatest
                -- speed is a floor: only above it is the engine model asked
                if not wot_floor then
                    local _, t = engine:envelope("conventional", vmax)
                    wot_floor = t or 0
                end
                if torque > wot_floor then
                    local _, tmax = engine:envelope("conventional", w)
                    if tmax and torque > tmax then
                        return "supercharge", g, fallback_conv
                    end
                end
            end
            return mode, g, fallback_conv
        end,
    }
end
