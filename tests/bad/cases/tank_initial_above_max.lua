-- tank initial above max
-- expect-exit: 1
-- expect-message: tank.pressure = 3e+06 Pa is not allowed: the initial pressure must lie above tank.min_pressure = 200000 Pa and at most tank.max_pressure
local s = dofile("_base.lua")
s.tank.pressure = 3e6
return s
