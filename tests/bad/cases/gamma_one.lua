-- a heat-capacity ratio of 1
-- expect-exit: 1
-- expect-message: gamma = 1 is not allowed: it must be > 1
local s = dofile("_base.lua")
s.engine.gamma = 1
return s
