-- runaway load
-- args: --time-budget 0.5
-- expect-exit: 1
-- expect-message: runaway_load.lua:6: the scenario file exceeded its time budget of 0.5 s of CPU time
-- (a loop while the scenario file runs)
while true do end
