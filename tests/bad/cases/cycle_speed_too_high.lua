-- cycle faster than any road vehicle
-- expect-exit: 1
-- expect-message: sample 2: speed 2000 m/s is not allowed: speed must be at most 1000 m/s (3600 km/h)
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1, 2 }, speed = { 0, 2000, 0 } }
return s
