-- optimize: a stage shorter than the scenario's time step
-- command: optimize
-- args: --stage 0.05 --schedule optimize_stage_short.out.csv
-- expect-exit: 1
-- expect-message: stage = 0.05 s is not allowed: a stage is a whole number of steps of dt = 0.1 s (dt, 2 dt, ...), at least one
local s = dofile("_base.lua")
s.dt = 0.1
return s
