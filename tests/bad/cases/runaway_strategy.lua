-- a runaway loop in the strategy
-- args: --time-budget 0.5
-- expect-exit: 1
-- expect-message: at t = 0.000 s the strategy failed: runaway_strategy.lua:8: the strategy call exceeded its time budget of 0.5 s of CPU time
local s = dofile("_base.lua")
s.strategy = function(st)
    local n = 0
    while true do n = n + 1 end
end
return s
