-- compression ratio low
-- expect-exit: 1
-- expect-message: engine.compression_ratio = 0.9 is not allowed: it must be > 1
local s = dofile("_base.lua")
s.engine.compression_ratio = 0.9
return s
