-- strategy bad gear
-- expect-exit: 1
-- expect-message: the strategy returned gear 7: a whole number from 1 to 5 is allowed
local s = dofile("_base.lua")
s.strategy = function(st) return "conventional", 7 end
return s
