local airhybrid = require "airhybrid"
local P = airhybrid.presets
return {
    name = "seed",
    engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
    cycle = { time = { 0, 5, 10, 20 }, speed = { 0, 3, 3, 0 } },
    strategy = function(s)
        if s.force < 0 then return "pump", 1, { fallback = "conventional" } end
        return "conventional", airhybrid.shift(s, 100, 250)
    end,
}
