-- unknown field
-- expect-exit: 1
-- expect-message: unknown field 'colour'; the fields of a scenario are: name, description, engine
local s = dofile("_base.lua")
s.colour = "red"
return s
