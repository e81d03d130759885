-- strategy not function
-- expect-exit: 1
-- expect-message: strategy must be a function (state) -> mode, gear or a table with a step function, not 5
local s = dofile("_base.lua")
s.strategy = 5
return s
