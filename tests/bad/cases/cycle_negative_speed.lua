-- cycle negative speed
-- expect-exit: 1
-- expect-message: cycle: sample 2: speed -1 m/s is not allowed: speed must be finite and >= 0
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1, 2 }, speed = { 0, -1, 0 } }
return s
