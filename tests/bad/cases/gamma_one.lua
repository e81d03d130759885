-- a heat-capacity ratio of 1
-- expect-exit: 1
-- expect-message: engine.gamma = 1 is not allowed: a plausible value lies between 1.01 and 2
local s = dofile("_base.lua")
s.engine.gamma = 1
return s
