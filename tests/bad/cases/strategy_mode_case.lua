-- a mode in the wrong case gets a hint (issue 11 item 23)
-- expect-exit: 1
-- expect-message: the strategy returned mode "Conventional": the modes are off, idle, cutoff, conventional, motor, pump, supercharge, undercharge; mode names are lower case: did you mean "conventional"?
local s = dofile("_base.lua")
s.strategy = function(st) return "Conventional", 1 end
return s
