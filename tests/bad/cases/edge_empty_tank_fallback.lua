-- the same with a fallback: it runs
-- args: --json
-- expect-exit: 0
-- expect-message: "fallback_steps": 
-- expect-regex: "fallback_steps": [1-9]
local s = dofile("_base.lua")
s.tank.pressure = 0.2e6 + 1
s.strategy = function(st) return "motor", 1, { fallback = "conventional" } end
return s
