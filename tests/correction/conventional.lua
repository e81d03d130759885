-- The conventional car: no tank, its corrected fuel energy is its fuel energy; compared with
-- the cooling tank's corrected figure (which is the same fuel: _cars.lua) in three ways: a
-- file in the suite that reads it too (cooling.lua), one that does not (plain.lua: the runner
-- asks its run for it), and a helper no test runs (_cooling.lua: a summary-only run).
local s = dofile("_cars.lua").conventional("conventional")
s.expect = {
    has_tank = false,
    corrected_fuel_energy_J = { compare = "cooling.lua", rel = 1e-12 },
    { field = "corrected_fuel_energy_J", compare = "plain.lua", ratio = { 1, rel = 1e-12 } },
    { field = "corrected_fuel_energy_J", compare = "_cooling.lua", rel = 1e-12 },
    { name = "corrected = fuel without a tank", check = function(_, summary)
        return summary.corrected_fuel_energy_J == summary.fuel_energy_J,
            summary.corrected_fuel_energy_J, summary.fuel_energy_J
    end },
}
return s
