-- cycle nan speed
-- expect-exit: 1
-- expect-message: speed must be finite and >= 0
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1, 2 }, speed = { 0, 0 / 0, 0 } }
return s
