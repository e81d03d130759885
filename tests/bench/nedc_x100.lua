-- The paper's hybrid scenario over 100 NEDCs in a row (for the memory benchmark: the peak
-- memory must not grow with the cycle's length when the time series is streamed).
local airhybrid = require "airhybrid"
local s = dofile("../../scenarios/paper_hybrid.lua")
s.name = "bench_nedc_x100"
s.cycle = airhybrid.cycles.rep(airhybrid.cycles.nedc(), 100)
return s
