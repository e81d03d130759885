-- cycle fn negative
-- expect-exit: 1
-- expect-message: cycle.fn: cycle: sample 1: speed -2 m/s is not allowed
local s = dofile("_base.lua")
s.cycle = { fn = function(t) return -2 end, duration = 10 }
return s
