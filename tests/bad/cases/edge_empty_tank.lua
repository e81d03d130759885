-- the motor asked for with an empty tank and no fallback
-- expect-exit: 1
-- expect-message: the strategy asked for mode 'motor' in gear 1, which cannot run: the tank is empty
-- expect-message: (give the decision a fallback mode)
local s = dofile("_base.lua")
s.tank.pressure = 0.21e6
s.tank.min_pressure = 0.2e6
s.strategy = function(st) return "motor", 1 end
return s
