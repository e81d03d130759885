-- wrong type number
-- expect-exit: 1
-- expect-message: engine.displacement must be a number (m^3), not the string "2 L"
local s = dofile("_base.lua")
s.engine.displacement = "2 L"
return s
