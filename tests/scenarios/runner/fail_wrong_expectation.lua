-- Must fail: the conventional car over ECE-15 does not use 99 MJ of fuel (about 2.7 MJ), and
-- its distance is right (so exactly one of the two fails).
local s = dofile("_short.lua").conventional("wrong_expectation")
s.expect = {
    fuel_energy_J = { 99e6, rel = 0.05, why = "a deliberately wrong value" },
    distance_m = { 1014.58, abs = 1 },
}
return s
