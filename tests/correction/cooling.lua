-- A tank that only cools (_cars.lua): the correction's reruns, read by keyed expectations.
local s = dofile("_cars.lua").cooling("cooling")
s.expect = {
    charge_sustaining = false,
    tank_energy_change_J = { -125e3, rel = 1e-9 },      -- p V / (gamma - 1) x (1 - 300/600)
    -- zero slope: the fuel energy, as the conventional car's (rounding of a mean of three
    -- equal numbers and of the slope's sums: a few ulp)
    corrected_fuel_energy_J = { compare = "conventional.lua", rel = 1e-12 },
    { field = "corrected_fuel_energy_J", compare = "conventional.lua",
      difference = { 0, abs = 1e-6 }, name = "list form, against the conventional car" },
}
return s
