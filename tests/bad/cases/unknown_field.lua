-- unknown field
-- expect-exit: 1
-- expect-message: unknown field 'colour'; the fields of a scenario are: allow_coarse_dt, compare, cycle, description
local s = dofile("_base.lua")
s.colour = "red"
return s
