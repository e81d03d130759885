-- gears not a list
-- expect-exit: 1
-- expect-message: vehicle.gear_ratios must be a list {k1, k2, ...} with no other keys
local s = dofile("_base.lua")
s.vehicle.gear_ratios = { 13.45, 7.57, top = 2 }
return s
