-- dt coarse
-- expect-exit: 1
-- expect-message: dt = 2 s is not allowed: it is larger than the cycle's sample spacing of 1 s
-- expect-message: set allow_coarse_dt = true to allow it
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1, 2, 10 }, speed = { 0, 1, 1, 0 } }
s.dt = 2
return s
