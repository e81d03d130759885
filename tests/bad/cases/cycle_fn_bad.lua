-- cycle fn bad
-- expect-exit: 1
-- expect-message: cycle.fn(0) returned "fast", not a speed in m/s
local s = dofile("_base.lua")
s.cycle = { fn = function(t) return "fast" end, duration = 10 }
return s
