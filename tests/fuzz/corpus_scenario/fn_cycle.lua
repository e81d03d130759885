local airhybrid = require "airhybrid"
local P = airhybrid.presets
local e = P.engine()
e.charging_valve = false
return {
    engine = e, vehicle = P.vehicle(), dt = 0.5,
    driveline = { clutch_slip_speed = 100, fuel_cutoff = true },
    driver = { response_time = 0.5 },
    cycle = { fn = function(t) return t < 10 and t or 20 - t, 0.01 end, duration = 20, step = 1 },
    strategy = { init = function(self, sc) self.n = 0 end,
                 step = function(s) return { mode = "conventional", gear = 1, strict = false } end },
}
