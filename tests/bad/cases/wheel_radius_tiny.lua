-- a wheel radius in mm where m is meant, and a vanishing one (issue 11 item 12)
-- expect-exit: 1
-- expect-message: vehicle.wheel_radius = 282 m is not allowed: a plausible value lies between 0.05 and 5 m: did you mean 282 mm = 0.282 m, or 282 cm = 2.82 m?
local s = dofile("_base.lua")
s.vehicle.wheel_radius = 282
return s
