-- The figure a test sees is `airhybrid run --json`'s (check_correction.sh compares the printed
-- value with it, and with the least-squares fit of the three runs it computes itself).
local s = dofile("_cars.lua").hybrid_low("identity")
s.expect = {
    charge_sustaining = false,
    corrected_fuel_energy_J = { min = 0 },
    { name = "prints the corrected figure", check = function(_, summary)
        print(string.format("corrected_fuel_energy_J %.17g", summary.corrected_fuel_energy_J))
        return true
    end },
}
return s
