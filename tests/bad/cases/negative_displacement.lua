-- negative displacement
-- expect-exit: 1
-- expect-message: engine.displacement = -0.002 m^3 is not allowed: a plausible value lies between 1e-05 and 0.05 m^3
local s = dofile("_base.lua")
s.engine.displacement = -2e-3
return s
