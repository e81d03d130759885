-- a run that would take 1e9 cheap steps (each strategy call within its budget) is stopped by
-- the whole-run budget (issue 11 item 2)
-- args: --max-steps 1e10 --run-budget 0.3
-- expect-exit: 1
-- expect-message: the whole run exceeded its time budget of 0.3 s of CPU time (--run-budget S changes it)
local s = dofile("_base.lua")
s.cycle = { time = { 0, 1e8 }, speed = { 0, 0 } }
return s
