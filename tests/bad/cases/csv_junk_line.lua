-- a CSV cycle with a junk line
-- expect-exit: 1
-- expect-message: junk.csv:4: time "ten" in "ten,5" is not a number
local s = dofile("_base.lua")
s.cycle = "junk.csv"
return s
