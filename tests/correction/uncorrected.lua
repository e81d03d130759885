-- Nothing reads this run's corrected fuel energy: the runner makes no reruns (one load), and
-- the figure is null in the summary.
print("loaded uncorrected.lua")
local s = dofile("_cars.lua").hybrid_low("uncorrected")
s.expect = {
    charge_sustaining = false,
    { name = "does not read the corrected figure", check = function(_, summary)
        return summary.fuel_energy_J > 0
    end },
}
return s
