-- gears not descending
-- expect-exit: 1
-- expect-message: vehicle.gear_ratios[3] = 8 is not allowed
local s = dofile("_base.lua")
s.vehicle.gear_ratios = { 13.45, 7.57, 8, 3.77 }
return s
