-- supercharging past the peak-pressure limit
-- args: --json --no-correct
-- expect-exit: 0
-- expect-message: "steps": 
local s = dofile("_base.lua")
s.engine.peak_pressure_limit = 4e6
s.strategy = function(st) if st.speed < 0.5 then return "off", 1 end return "supercharge", 1, { fallback = "conventional" } end
return s
