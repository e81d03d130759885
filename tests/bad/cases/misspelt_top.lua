-- misspelt top
-- expect-exit: 1
-- expect-message: misspelt_top.lua:5: unknown field 'vehicel' (did you mean 'vehicle'?)
local s = dofile("_base.lua")
s.vehicel = s.vehicle
return s
