-- gc finalizer
-- expect-exit: 1
-- expect-message: gc_finalizer.lua:5: setmetatable: refused a metatable with __gc
-- a finalizer that would never end
setmetatable({}, { __gc = function() while true do end end })
