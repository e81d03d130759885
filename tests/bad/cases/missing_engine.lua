-- missing engine
-- expect-exit: 1
-- expect-message: engine is missing (a table)
local s = dofile("_base.lua")
s.engine = nil
return s
