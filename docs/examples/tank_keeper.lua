-- A custom strategy: drive on air in town, keep the tank between two pressures.
--   * standing still: engine off;
--   * braking: pump while the tank has room, otherwise conventional (fuel cut-off);
--   * below 30 km/h with more than 1.2 MPa in the tank: pneumatic motor;
--   * tank below 1.8 MPa: undercharge when the engine model says undercharging can deliver
--     the torque asked for (it cannot at light loads with throttle control), else conventional;
--   * gears: the paper's 1000/2500 rpm rule.
local airhybrid = require "airhybrid"
local RPM, KMH = airhybrid.RPM, airhybrid.KMH

return airhybrid.tunable(function(p)
    p = p or {}
    local low, high = p.low_pressure or 1.2e6, p.refill_pressure or 1.8e6
    local town = p.town_speed or 30 * KMH
    return {
        name = "tank_keeper",
        step = function(s)
            if s.speed < 0.01 and s.target_speed < 0.01 then return "off", 1 end
            local g = airhybrid.shift(s, 1000 * RPM, 2500 * RPM)
            local w = airhybrid.gear_speed(s, g)
            local torque = airhybrid.demand_torque(s, g)
            if s.force < 0 then
                return "pump", g, { fallback = "conventional" }
            end
            if s.speed < town and s.tank_pressure > low then
                return "motor", g, { fallback = "conventional" }
            end
            if s.tank_pressure < high and w >= s.clutch_slip_speed then
                local lo, hi = s.engine:envelope("undercharge", w, s.tank_pressure,
                                                 s.tank_temperature)
                if lo and torque >= lo and torque <= hi then return "undercharge", g end
            end
            return "conventional", g
        end,
    }
end, "tank_keeper")
