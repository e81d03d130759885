-- a run of 1e9 steps is refused when the scenario loads (issue 11 item 2)
-- expect-exit: 1
-- expect-message: the run would take 1e+09 steps (a cycle of 1e+08 s at dt = 0.1 s): at most 3e+07 are allowed (--max-steps N raises the limit)
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1e8 }, speed = { 0, 0 } }
return s
