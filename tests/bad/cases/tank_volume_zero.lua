-- tank volume zero
-- expect-exit: 1
-- expect-message: tank.volume = 0 m^3 is not allowed: a plausible value lies between 0.0001 and 10 m^3
local s = dofile("_base.lua")
s.tank.volume = 0
return s
