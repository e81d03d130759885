-- 400 points of nedc.lua (tests/bench): at dt 1 s a point takes about 1 ms, so the 40 points of
-- nedc.lua last less than the sweep's fixed start (two Lua states and the study loaded, about
-- 25 ms of CPU) and its -j 2 / -j 1 ratio would measure the start, not the workers.
local s = dofile("nedc.lua")
s.name = "nedc_many"
local masses = {}
for i = 1, 400 do masses[i] = 1100 + 0.5 * i end
s.factors[1].levels = masses
return s
