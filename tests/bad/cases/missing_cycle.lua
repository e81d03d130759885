-- missing cycle
-- expect-exit: 1
-- expect-message: cycle is missing (a driving cycle)
local s = dofile("_base.lua")
s.cycle = nil
return s
