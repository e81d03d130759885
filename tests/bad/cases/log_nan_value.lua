-- a logged value that is not a finite number
-- expect-exit: 1
-- expect-message: at t = 0.200 s the strategy failed: the decision's log.lambda = nan is not allowed: a finite number is
local s = dofile("_base.lua")
s.strategy = function(st)
    return { mode = "conventional", gear = 1, log = { lambda = st.step == 2 and 0 / 0 or 1 } }
end
return s
