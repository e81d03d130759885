-- A scenario of one 1 s step (the benchmark of airhybrid sweep: what a point costs beyond its
-- simulation is the whole cost of this one).
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return {
    name = "tiny",
    engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
    cycle = { time = { 0, 1 }, speed = { 0, 0 } },
    strategy = function() return "off", 1 end,
    dt = 1,
}
