-- tank max below min
-- expect-exit: 1
-- expect-message: tank.min_pressure = 200000 Pa is not allowed: it must be positive and below tank.max_pressure = 100000 Pa
local s = dofile("_base.lua")
s.tank.max_pressure = 0.1e6
return s
