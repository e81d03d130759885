-- tank volume zero
-- expect-exit: 1
-- expect-message: tank.volume = 0 m^3 is not allowed: it must be positive
local s = dofile("_base.lua")
s.tank.volume = 0
return s
