-- csv missing
-- expect-exit: 1
-- expect-message: cannot open
-- expect-message: nothere.csv
-- expect-absent: stack traceback
local s = dofile("_base.lua")
s.cycle = "nothere.csv"
return s
