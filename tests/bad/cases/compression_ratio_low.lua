-- compression ratio low
-- expect-exit: 1
-- expect-message: engine.compression_ratio = 0.9 is not allowed: a plausible value lies between 2 and 40
local s = dofile("_base.lua")
s.engine.compression_ratio = 0.9
return s
