-- a required engine field left out
-- expect-exit: 1
-- expect-message: engine.lhv is missing (a number, J/kg)
local s = dofile("_base.lua")
s.engine.lhv = nil
return s
