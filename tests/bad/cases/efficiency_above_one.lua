-- efficiency above one
-- expect-exit: 1
-- expect-message: vehicle.driveline_efficiency = 1.5 is not allowed: a plausible value lies between 0.01 and 1
local s = dofile("_base.lua")
s.vehicle.driveline_efficiency = 1.5
return s
