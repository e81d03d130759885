-- the decision's log given as a number
-- expect-exit: 1
-- expect-message: the decision's log 3 is not allowed: a table {name = number, ...} of the strategy's own signals is
local s = dofile("_base.lua")
s.strategy = function() return { mode = "conventional", gear = 1, log = 3 } end
return s
