-- strategy bad mode
-- expect-exit: 1
-- expect-message: at t = 0.000 s the strategy failed: the strategy returned mode "fly": the modes are off, idle, cutoff, conventional, motor, pump, supercharge, undercharge (the strategy defined at strategy_bad_mode.lua:5 returned "fly", 1)
local s = dofile("_base.lua")
s.strategy = function(st)
    return "fly", 1
end
return s
