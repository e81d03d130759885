-- The paper's hybrid pneumatic-combustion car over the NEDC (section 5.3, Table V): the same
-- engine with the charging valve and the 50 L tank of Table II at 2 MPa, the paper's hybrid
-- rules of section 4.2, "pump when braking" read as every deceleration.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

return {
    name = "paper_hybrid",
    description = "Hybrid pneumatic-combustion 2 L engine, 50 L tank, NEDC (Table V)",
    engine = P.engine(),
    tank = P.tank(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = airhybrid.strategies.paper_hybrid { braking = "decel" },
    dt = 0.1,
}
