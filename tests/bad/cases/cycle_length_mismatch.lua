-- cycle length mismatch
-- expect-exit: 1
-- expect-message: cycle: time has 3 samples and speed 2: they must match
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1, 2 }, speed = { 0, 1 } }
return s
