-- Must fail: the strategy raises an error 12 s into the cycle; the runner reports it as this
-- scenario's one failure and goes on.
local s = dofile("_short.lua").conventional("strategy_error")
local step = s.strategy.step
s.strategy = { step = function(st)
    if st.t >= 12 then error("deliberate strategy failure") end
    return step(st)
end }
s.expect = { distance_m = { 1014.58, abs = 1 } }
return s
