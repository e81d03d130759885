-- blamed on gamma, not on tank.max_pressure = inf (issue 11 item 13)
-- expect-exit: 1
-- expect-message: engine.gamma = 1e+300 is not allowed: a plausible value lies between 1.01 and 2
-- expect-absent: max_pressure
local s = dofile("_base.lua")
s.engine.gamma = 1e300
return s
