-- (issue 11 item 12)
-- expect-exit: 1
-- expect-message: vehicle.gravity = 1e+300 m/s^2 is not allowed: a plausible value lies between 0 and 100 m/s^2
local s = dofile("_base.lua")
s.vehicle.gravity = 1e300
return s
