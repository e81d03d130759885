-- gear wrong type
-- expect-exit: 1
-- expect-message: vehicle.gear_ratios[2] must be a number (overall engine-to-wheel ratio), not "fifth"
local s = dofile("_base.lua")
s.vehicle.gear_ratios = { 13.45, "fifth" }
return s
