-- wrong type bool
-- expect-exit: 1
-- expect-message: engine.charging_valve must be true or false, not the string "yes"
local s = dofile("_base.lua")
s.engine.charging_valve = "yes"
return s
