-- cycle samples 1e-9 s apart
-- expect-exit: 1
-- expect-message: samples must be at least 1e-06 s apart
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1, 1.000000001 }, speed = { 0, 1, 0 } }
return s
