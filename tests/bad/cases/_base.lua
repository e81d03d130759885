-- A valid scenario the bad cases start from (no expect-exit header: not a case itself).
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return {
    name = "bad_base",
    engine = P.engine(),
    tank = P.tank(),
    vehicle = P.vehicle(),
    cycle = { time = { 0, 10, 20, 30, 40 }, speed = { 0, 5, 5, 5, 0 } },
    strategy = function(s) return "conventional", 1 end,
}
