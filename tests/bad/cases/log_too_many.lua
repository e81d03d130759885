-- more signals than the time series takes
-- expect-exit: 1
-- expect-regex: the decision's log\.s[0-9]+ is one signal too many: at most 16 signals may be logged
local s = dofile("_base.lua")
local log = {}
for i = 1, 17 do log["s" .. i] = i end
s.strategy = function() return { mode = "conventional", gear = 1, log = log } end
return s
