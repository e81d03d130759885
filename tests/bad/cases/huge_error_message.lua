-- a 10 MB error message is cut
-- expect-exit: 1
-- expect-message: ... (10000026 bytes in all)
local s = dofile("_base.lua")
s.strategy = function(st) error(string.rep("x", 1e7)) end
return s
