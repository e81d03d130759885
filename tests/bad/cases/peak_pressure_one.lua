-- (issue 11 item 12)
-- expect-exit: 1
-- expect-message: engine.peak_pressure_limit = 1 Pa is not allowed: a plausible value lies between 100000 and 1e+09 Pa
local s = dofile("_base.lua")
s.engine.peak_pressure_limit = 1
return s
