-- The paper's hybrid with the other reading of "in braking situations, switch to pneumatic
-- pump mode": the pump only where the friction brakes would otherwise act (the demand is
-- beyond engine braking with the fuel cut off).
local airhybrid = require "airhybrid"
local s = dofile("paper_hybrid.lua")
s.name = "paper_hybrid_friction_braking"
s.description = "As paper_hybrid, pumping only where the friction brakes would act"
s.strategy = airhybrid.strategies.paper_hybrid { braking = "friction" }
return s
