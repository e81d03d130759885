-- strategy unknown option
-- expect-exit: 1
-- expect-message: the decision has an unknown field "gaer"; allowed: mode, gear, fallback, strict, controls, log
local s = dofile("_base.lua")
s.strategy = function(st) return { mode = "conventional", gaer = 1 } end
return s
