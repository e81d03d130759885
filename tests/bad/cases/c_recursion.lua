-- C-stack recursion through __index
-- expect-exit: 1
-- expect-message: C stack overflow
local t = setmetatable({}, { __index = function(t, k) return t[k .. "!"] end })
return t.x
