-- strategy error step1
-- expect-exit: 1
-- expect-message: at t = 0.000 s the strategy failed: strategy_error_step1.lua:7: boom at the first step
-- expect-message: stack traceback:
local s = dofile("_base.lua")
s.strategy = function(st)
    error("boom at the first step")
end
return s
