-- an absurd mass runs no more (issue 11 item 12)
-- expect-exit: 1
-- expect-message: vehicle.mass = 1e+300 kg is not allowed: a plausible value lies between 10 and 1e+06 kg
local s = dofile("_base.lua")
s.vehicle.mass = 1e300
return s
