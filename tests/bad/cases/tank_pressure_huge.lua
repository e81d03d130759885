-- (issue 11 item 12)
-- expect-exit: 1
-- expect-message: tank.pressure = 1e+30 Pa is not allowed: a plausible value lies between 10000 and 1e+08 Pa
local s = dofile("_base.lua")
s.tank.pressure = 1e30
return s
