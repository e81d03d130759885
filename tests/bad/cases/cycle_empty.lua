-- cycle empty
-- expect-exit: 1
-- expect-message: cycle: 0 samples: a trace needs at least two samples
local s = dofile("_base.lua")
s.cycle = { time = {}, speed = {} }
return s
