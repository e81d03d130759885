-- cycle not monotonic
-- expect-exit: 1
-- expect-message: cycle: sample 3: time 1 s is not after the previous sample (2 s): time must increase strictly
local s = dofile("_base.lua")
s.cycle = { time = { 0, 2, 1, 3 }, speed = { 0, 1, 1, 0 } }
return s
