-- a signal first logged after the first step (the first step declares the columns)
-- expect-exit: 1
-- expect-message: at t = 0.100 s the strategy failed: the decision's log.late is a new signal: the signals are the names the first step logs (early); log every signal from the first step on
local s = dofile("_base.lua")
s.strategy = function(st)
    local log = { early = 1 }
    if st.step > 0 then log.late = 2 end
    return "conventional", 1, { log = log }
end
return s
