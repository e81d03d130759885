-- Only a check function reads the corrected fuel energy: the runner makes the reruns when it
-- does (three loads), and the figure is the fuel energy (zero slope, _cars.lua).
print("loaded late.lua")
local s = dofile("_cars.lua").cooling("late")
s.expect = {
    { name = "corrected = fuel when the tank only cools", check = function(_, summary)
        local c, f = summary.corrected_fuel_energy_J, summary.fuel_energy_J
        return c ~= nil and math.abs(c - f) <= 1e-12 * f, c, f
    end },
}
return s
