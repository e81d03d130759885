-- a tank pressure in bar (issue 11 item 12)
-- expect-exit: 1
-- expect-message: tank.pressure = 20 Pa is not allowed: a plausible value lies between 10000 and 1e+08 Pa: did you mean 20 bar = 2e+06 Pa, or 20 MPa = 2e+07 Pa, or 20 kPa = 20000 Pa?
local s = dofile("_base.lua")
s.tank.pressure = 20
return s
