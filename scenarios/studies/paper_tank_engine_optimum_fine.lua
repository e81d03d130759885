-- The check of paper_tank_engine_optimum.lua's time step: the DP optimum at the scenarios' own
-- dt of 0.1 s (1 s stages: ten steps a stage, a decision held a second as at dt 1 s) for a
-- few designs of the 1 s study, NEDC: does the ranking of the tank volumes survive?  At 1 s
-- the explicit tank step favours pulsing, and by more the smaller the tank (docs/model.md
-- section 9; docs/studies.md).  8 points, about 10 s of CPU each.
local s = dofile("paper_tank_engine_optimum.lua")
s.name = "paper_tank_engine_optimum_fine"
s.description = "The DP optimum of a few designs at dt 0.1 s (1 s stages), NEDC"
s.set = {}
s.optimum = { grid = 101, stage = 1 }
s.design = { kind = "list", points = {} }
for _, f in ipairs(s.factors) do f.levels = nil end
for _, disp in ipairs({ 1.0e-3, 2.0e-3 }) do
    for _, v in ipairs({ 0.02, 0.05, 0.08, 0.15 }) do
        s.design.points[#s.design.points + 1] = {
            cycle = "nedc", ["tank.volume"] = v, ["tank.max_pressure"] = 2.0e6,
            ["tank.min_pressure"] = 0.1e6, ["engine.displacement"] = disp,
        }
    end
end
return s
