-- The paper's hybrid with the other reading of "in braking situations, switch to pneumatic
-- pump mode": the pump only where the friction brakes would otherwise act (the demand is
-- beyond engine braking with the fuel cut off).
local airhybrid = require "airhybrid"
local s = dofile("paper_hybrid.lua")
s.name = "paper_hybrid_friction_braking"
s.description = "As paper_hybrid, pumping only where the friction brakes would act"
s.strategy = airhybrid.strategies.paper_hybrid { braking = "friction" }

-- Every expectation of paper_hybrid.lua holds for this reading too (the same car, trace, tank
-- and rules but rule 3), and two more compare the readings.
local base = s.expect
s.expect = {}
for k, v in pairs(base) do s.expect[k] = v end
-- The pump takes over where the conventional car's friction brakes act (same trace, same
-- gears, same demand): the brakes do less than in the conventional car.
s.expect[#s.expect + 1] = { compare = "paper_conventional.lua", field = "brake_energy_J",
                            ratio = { max = 1 } }
-- It pumps in a subset of the decelerations paper_hybrid pumps in (those beyond engine
-- braking), so it recovers no more; the paper (section 6): "regenerative braking is only
-- applicable for quite harsh braking situations".
s.expect[#s.expect + 1] = { compare = "paper_hybrid.lua", field = "recovered_braking_energy_J",
                            ratio = { max = 1 } }
return s
