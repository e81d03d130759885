-- cycle unknown name
-- expect-exit: 1
-- expect-message: unknown cycle 'nedcc': the shipped cycles are nedc, ece15 and eudc
local s = dofile("_base.lua")
s.cycle = "nedcc"
return s
