-- a logged signal whose name is not an identifier
-- expect-exit: 1
-- expect-message: the decision's log has the name "my signal", which is not allowed: a signal's name is a letter or _ followed by letters, digits or _, at most 32 characters
local s = dofile("_base.lua")
s.strategy = function() return { mode = "conventional", gear = 1, log = { ["my signal"] = 1 } } end
return s
