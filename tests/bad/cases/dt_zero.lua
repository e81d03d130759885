-- dt zero
-- expect-exit: 1
-- expect-message: dt = 0 s is not allowed: the time step must be positive and finite
local s = dofile("_base.lua")
s.dt = 0
return s
