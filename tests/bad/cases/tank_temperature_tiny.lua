-- refused at load, not at t = 0.1 s as a non-finite exergy (issue 11 item 13)
-- expect-exit: 1
-- expect-message: tank.temperature = 1e-300 K is not allowed: a plausible value lies between 150 and 1000 K
-- expect-absent: at t =
local s = dofile("_base.lua")
s.tank.temperature = 1e-300
return s
