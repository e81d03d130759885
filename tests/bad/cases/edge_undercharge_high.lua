-- undercharging with the tank above the compression end pressure
-- args: --json --no-correct
-- expect-exit: 0
-- expect-message: "steps": 
local s = dofile("_base.lua")
s.tank.max_pressure = 4e6
s.tank.pressure = 3.5e6
s.strategy = function(st) if st.speed < 0.5 then return "off", 1 end return "undercharge", 1, { fallback = "conventional" } end
return s
