-- NaN in a field
-- expect-exit: 1
-- expect-message: engine.lhv = nan J/kg is not allowed: it must be a finite number
local s = dofile("_base.lua")
s.engine.lhv = 0 / 0
return s
