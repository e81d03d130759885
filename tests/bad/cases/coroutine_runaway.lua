-- a runaway loop hidden in a coroutine
-- args: --time-budget 0.5
-- expect-exit: 1
-- expect-message: the strategy call exceeded its time budget of 0.5 s
local s = dofile("_base.lua")
s.strategy = function(st)
    coroutine.wrap(function() while true do end end)()
end
return s
