-- load control typo
-- expect-exit: 1
-- expect-message: engine.load_control = "throtle" is not allowed: "throttle" or "quality"
local s = dofile("_base.lua")
s.engine.load_control = "throtle"
return s
