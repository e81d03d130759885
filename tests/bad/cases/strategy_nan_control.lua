-- strategy nan control
-- expect-exit: 1
-- expect-message: the decision's controls.fuel_mass = nan is not allowed: a finite number is
local s = dofile("_base.lua")
s.strategy = function(st) return { mode = "conventional", gear = 1, controls = { fuel_mass = 0 / 0 } } end
return s
