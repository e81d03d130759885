-- airhybrid.run gives the warnings as `airhybrid run` does (check_warnings.sh reads stderr):
-- summary.warnings lists them; none for the paper's conventional car (26 MJ over 11 km:
-- about 8 L/100 km).
local airhybrid = require "airhybrid"
local dir = arg[1]
local s = airhybrid.run(dofile(dir .. "/idling.lua"))
assert(#s.warnings == 1, #s.warnings)
assert(s.warnings[1]:find(("a fuel consumption of %.4g L/100 km is not plausible for a car "
    .. "(above 100 L/100 km)"):format(s.fuel_consumption_l_per_100km), 1, true), s.warnings[1])
-- scenarios/paper_conventional.lua's car (the sandbox reads only this directory)
local P = airhybrid.presets
local c = airhybrid.run { engine = P.conventional_engine(), vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(), strategy = airhybrid.strategies.paper_conventional(),
    dt = 0.1 }
assert(c.fuel_consumption_l_per_100km > 3 and c.fuel_consumption_l_per_100km < 20)
assert(#c.warnings == 0, c.warnings[1])
print("lua_run: ok")
