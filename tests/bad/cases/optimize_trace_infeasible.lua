-- optimize: a trace no mode and gear can follow: 0 to 100 km/h in 2 s.  The first second is
-- within reach of supercharging in first gear, the clutch slipping; the second (11 kN at
-- 50 km/h, 156 kW) of nothing
-- command: optimize
-- args: --dt 1
-- expect-exit: 1
-- expect-message: at t = 1.000 s no mode and gear can follow the cycle (it asks for 11268 N at the wheels at 50.0 km/h
-- expect-message: the car cannot follow this trace
local s = dofile("_base.lua")
s.cycle = { time = { 0, 2, 10 }, speed = { 0, 27.8, 27.8 } }
return s
