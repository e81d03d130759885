-- strategy wrong type
-- expect-exit: 1
-- expect-message: the strategy returned mode 3: the modes are
local s = dofile("_base.lua")
s.strategy = function(st) return 3 end
return s
