-- Shared by the runner's own test scenarios (a helper: the leading '_' keeps `airhybrid test`
-- from loading it).  The paper's cars over one ECE-15 (195 s), so that the tests are quick.
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local M = {}
function M.conventional(name)
    return { name = name, engine = P.conventional_engine(), vehicle = P.vehicle(),
             cycle = airhybrid.cycles.ece15(), strategy = airhybrid.strategies.paper_conventional(),
             dt = 0.1 }
end
function M.hybrid(name)
    return { name = name, engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
             cycle = airhybrid.cycles.ece15(),
             strategy = airhybrid.strategies.paper_hybrid { braking = "decel" }, dt = 0.1 }
end
return M
