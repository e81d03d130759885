-- 40 points of the paper's hybrid car over the NEDC (tests/bench): points per second at the
-- step the command line sets (--set dt=1 --set allow_coarse_dt=true, or --set dt=0.1).
local masses = {}
for i = 1, 40 do masses[i] = 1100 + 5 * i end
return {
    name = "nedc",
    scenarios = { "../../../scenarios/paper_hybrid.lua" },
    factors = { { path = "vehicle.mass", levels = masses } },
    outputs = { "fuel_energy_J" },
}
