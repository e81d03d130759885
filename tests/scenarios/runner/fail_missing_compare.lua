-- Must fail: the scenario it compares with does not exist.
local s = dofile("_short.lua").conventional("missing_compare")
s.expect = { { compare = "no_such_scenario.lua", field = "fuel_energy_J", ratio = { max = 1 } } }
return s
