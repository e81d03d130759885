-- The DP optimum (airhybrid optimize, docs/model.md section 9) of the designs of
-- paper_tank_engine.lua: the least fuel any strategy could burn with each tank and engine,
-- charge-sustaining (the tank ends at least at its initial pressure).  324 points.
-- At dt 1 s with 1 s stages: at the scenarios' 0.1 s the programme costs about ten times as
-- much (7 s of CPU a point instead of 0.7 s); at 1 s it is about 6 % optimistic on the NEDC
-- (12.50 against 13.32 MJ for the Table II design, docs/model.md), by exploiting the explicit
-- tank step.  The strategies of paper_tank_engine.lua run at 0.1 s; docs/studies.md compares.
local s = dofile("paper_tank_engine.lua")
s.name = "paper_tank_engine_optimum"
s.description = "Tank and engine sizing of the paper's hybrid car: the DP optimum (dt 1 s)"
s.scenarios = { "../paper_hybrid.lua" }  -- the optimum does not depend on the strategy
s.set = { "dt=1", "allow_coarse_dt=true" }
s.runs = "optimum"
s.optimum = { grid = 201, temperature_grid = 7 }  -- 201 pressure levels, 7 temperature levels: docs/studies.md
s.outputs[#s.outputs + 1] = "optimum.predicted_fuel_energy_J"
s.outputs[#s.outputs + 1] = "optimum.replay_difference"
return s
