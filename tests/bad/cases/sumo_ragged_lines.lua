-- a SUMO cycle whose lines have different columns
-- expect-exit: 1
-- expect-message: sumo_ragged.txt:3: "2;2;1" has 3 fields but the first line has 2
local s = dofile("_base.lua")
s.cycle = "sumo_ragged.txt"
return s
