-- a FASTSim cycle (time_s,mps,grade) with a negative speed
-- expect-exit: 1
-- expect-message: fastsim_negative.csv:4: speed -0.5 in "2,-0.5,0" is negative: speed must be >= 0
local s = dofile("_base.lua")
s.cycle = "fastsim_negative.csv"
return s
