-- a displacement in cm^3 where m^3 is meant: refused at load with the slip named (issue 11 item 12)
-- expect-exit: 1
-- expect-message: engine.displacement = 1600 m^3 is not allowed: a plausible value lies between 1e-05 and 0.05 m^3: did you mean 1600 cm^3 = 0.0016 m^3?
local s = dofile("_base.lua")
s.engine.displacement = 1600
return s
