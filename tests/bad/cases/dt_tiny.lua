-- dt = 1e-12 s (issue 11 item 2)
-- expect-exit: 1
-- expect-message: dt = 1e-12 s is not allowed: a plausible value lies between 0.0001 and 100 s
local s = dofile("_base.lua")
s.dt = 1e-12
return s
