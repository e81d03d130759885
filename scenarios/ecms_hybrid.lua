-- The paper's hybrid car driven by an adaptive equivalent-consumption strategy instead of the
-- paper's rules (lua/airhybrid/strategies/ecms.lua): each step the cheapest mode and gear by
-- fuel power plus a price on tank energy, the price adapted so the run ends charge-sustaining.
local airhybrid = require "airhybrid"
local s = dofile("paper_hybrid.lua")
s.name = "ecms_hybrid"
s.description = "Paper hybrid car, A-ECMS strategy (beyond the paper's rules)"
s.strategy = airhybrid.strategies.ecms {}
return s
