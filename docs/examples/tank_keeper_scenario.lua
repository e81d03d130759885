-- The paper's hybrid car with the tank_keeper strategy, over the NEDC.
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local tank_keeper = dofile("tank_keeper.lua")

return {
    name = "tank_keeper_nedc",
    engine = P.engine(),
    tank = P.tank(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = tank_keeper { town_speed = 30 / 3.6 },
    dt = 0.1,
}
