-- wrong type table
-- expect-exit: 1
-- expect-message: vehicle must be a table, not the string "car"
local s = dofile("_base.lua")
s.vehicle = "car"
return s
