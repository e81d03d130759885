-- missing strategy
-- expect-exit: 1
-- expect-message: strategy must be a function (state) -> mode, gear or a table with a step function, not missing
local s = dofile("_base.lua")
s.strategy = nil
return s
