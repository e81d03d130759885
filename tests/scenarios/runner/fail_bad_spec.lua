-- Must fail: a value and a range at once.
local s = dofile("_short.lua").conventional("bad_spec")
s.expect = { distance_m = { 1014.58, min = 1000 } }
return s
