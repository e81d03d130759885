-- Shared by the correction's test scenarios (a helper: the leading '_' keeps `airhybrid test`
-- from loading it).  The paper's cars over one ECE-15 (195 s), so that the tests are quick.
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local M = {}

function M.conventional(name)
    return { name = name, engine = P.conventional_engine(), vehicle = P.vehicle(),
             cycle = airhybrid.cycles.ece15(), strategy = airhybrid.strategies.paper_conventional(),
             dt = 0.1 }
end

-- The hybrid engine driven by the conventional rules, its tank never opened, starting hot
-- (600 K) and cooling to the 300 K ambient through its wall (100 W/K: a time constant
-- m c_v / (h A) = (2 MPa x 0.05 m^3 / (287 x 600)) x 718 / 100 = 4.2 s, so it ends at 300 K).
-- At constant volume and mass its internal energy p V / (gamma - 1) falls by
-- 2e6 x 0.05 / 0.4 x (1 - 300/600) = 125 kJ, 4.6 % of the ECE-15's 2.7 MJ of fuel: not
-- charge-sustaining (1 %), so the correction takes its reruns.  The fuel does not depend on
-- the tank (the valve stays shut), so the fit's slope is zero and the corrected fuel energy
-- is the fuel energy, that of the conventional car (the same engine without the valve,
-- Table I).
function M.cooling(name)
    local tank = P.tank()
    tank.temperature = 600
    tank.wall_conductance = 100
    return { name = name, engine = P.engine(), tank = tank, vehicle = P.vehicle(),
             cycle = airhybrid.cycles.ece15(), strategy = airhybrid.strategies.paper_conventional(),
             dt = 0.1 }
end

-- The paper's hybrid from a half-full tank (1 MPa): it ends 28 kJ lower, 1.2 % of its fuel,
-- so the fit is a real one.
function M.hybrid_low(name)
    local tank = P.tank()
    tank.pressure = 1.0e6
    return { name = name, engine = P.engine(), tank = tank, vehicle = P.vehicle(),
             cycle = airhybrid.cycles.ece15(),
             strategy = airhybrid.strategies.paper_hybrid { braking = "decel" }, dt = 0.1 }
end

return M
