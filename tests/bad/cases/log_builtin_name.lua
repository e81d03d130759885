-- a logged signal named like a column of the time series
-- expect-exit: 1
-- expect-message: the decision's log.speed_mps is not allowed: the time series has a column of that name (choose another name)
local s = dofile("_base.lua")
s.strategy = function(st) return { mode = "conventional", gear = 1, log = { speed_mps = st.speed } } end
return s
