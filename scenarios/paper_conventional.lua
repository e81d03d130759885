-- The paper's conventional car over the NEDC (section 5.2, Table IV): the 2 L engine of
-- Table I without the charging valve, the vehicle of Table III, the paper's gear and clutch
-- rules, idling at every stop.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

return {
    name = "paper_conventional",
    description = "Conventional 2 L engine, 800 kg car, NEDC (Table IV)",
    engine = P.conventional_engine(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = airhybrid.strategies.paper_conventional(),
    dt = 0.1,
}
