-- a SUMO cycle with a slope beyond 90 degrees
-- expect-exit: 1
-- expect-message: sumo_slope.txt:3: slope 91 in "2;2;1;91" is not between -90 and 90 degrees
local s = dofile("_base.lua")
s.cycle = "sumo_slope.txt"
return s
