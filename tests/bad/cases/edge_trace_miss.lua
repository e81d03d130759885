-- a vehicle that cannot follow the trace: reported as trace misses
-- args: --json --no-correct
-- expect-exit: 0
-- expect-message: "trace_miss_steps": 
-- expect-regex: "trace_miss_steps": [1-9]
local s = dofile("_base.lua")
s.vehicle.mass = 60000
s.cycle = { time = { 0, 10, 20 }, speed = { 0, 20, 20 } }
s.strategy = function(st) return "conventional", 1 end
return s
