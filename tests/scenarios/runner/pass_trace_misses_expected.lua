-- Must pass: fail_trace_missed.lua's car, which cannot follow its trace, in a scenario that
-- says it means it (expect_trace_misses = true): its expectations are all that is checked.
local s = dofile("_short.lua").conventional("trace_misses_expected")
s.strategy = function() return "cutoff", 1 end
s.expect_trace_misses = true
s.expect = { distance_m = { 0, abs = 1e-9, why = "cut-off cannot move the car" },
             trace_followed = false }
return s
