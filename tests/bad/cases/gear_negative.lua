-- gear negative
-- expect-exit: 1
-- expect-message: vehicle.gear_ratios[2] = -1 is not allowed: ratios must be positive
local s = dofile("_base.lua")
s.vehicle.gear_ratios = { 13.45, -1 }
return s
