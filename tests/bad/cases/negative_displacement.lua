-- negative displacement
-- expect-exit: 1
-- expect-message: engine.displacement = -0.002 m^3 is not allowed: it must be positive and finite
local s = dofile("_base.lua")
s.engine.displacement = -2e-3
return s
