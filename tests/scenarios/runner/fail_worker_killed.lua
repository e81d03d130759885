-- Must fail: the strategy never returns, so the runner's --timeout (given as 0.5 s by the test,
-- shorter than the 1 s budget of a strategy call) kills the worker process: the scenario fails
-- and the runner goes on.  This tests the runner's handling of a worker that dies, not the
-- sandbox's budget (tests/lua covers that).
local s = dofile("_short.lua").conventional("worker_killed")
s.strategy = function() while true do end end
s.expect = { distance_m = { 1014.58, abs = 1 } }
return s
