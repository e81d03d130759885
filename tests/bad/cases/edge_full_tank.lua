-- pumping into a full tank
-- expect-exit: 1
-- expect-message: the tank is full
local s = dofile("_base.lua")
s.tank.pressure = s.tank.max_pressure or 2.5e6
s.tank.max_pressure = 2.5e6
s.strategy = function(st) return "pump", 1 end
return s
