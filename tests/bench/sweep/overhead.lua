-- 1000 points of a one-step scenario: the per-point overhead of a sweep (tests/bench).
local masses = {}
for i = 1, 1000 do masses[i] = 1000 + i end
return {
    name = "overhead",
    scenarios = { "tiny_scenario.lua" },
    factors = { { path = "vehicle.mass", levels = masses } },
    outputs = { "fuel_energy_J" },
}
