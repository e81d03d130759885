-- infinite mass
-- expect-exit: 1
-- expect-message: vehicle.mass = inf kg is not allowed: it must be a finite number
local s = dofile("_base.lua")
s.vehicle.mass = math.huge
return s
