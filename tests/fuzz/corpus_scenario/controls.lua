local airhybrid = require "airhybrid"
local P = airhybrid.presets
local t = P.tank()
t.pressure = 1.5e6
return {
    engine = P.engine(), tank = t, vehicle = P.vehicle(), allow_coarse_dt = true, dt = 2,
    cycle = { time = { 0, 1, 2, 3, 4 }, speed = { 0, 2, 4, 4, 0 } },
    strategy = function(s)
        if s.tank_pressure > 1e6 then
            return "motor", 1, { controls = { charging_close = 3e-4 }, fallback = "idle" }
        end
        return "undercharge", 1
    end,
}
