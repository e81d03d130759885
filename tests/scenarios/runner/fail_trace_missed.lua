-- Must fail: a strategy that only ever asks for cut-off cannot drive, so the car stays at rest
-- through the ECE-15 (0 m, a largest speed error of the cycle's top speed, 50 km/h).  Its one
-- expectation passes; the run fails anyway, on its own, for not following its trace (issue 13
-- item 1), because the scenario does not declare expect_trace_misses.
local s = dofile("_short.lua").conventional("trace_missed")
s.strategy = function() return "cutoff", 1 end
s.expect = { distance_m = { 0, abs = 1e-9, why = "cut-off cannot move the car" } }
return s
