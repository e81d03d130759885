-- The first study of docs/studies.md, and the one CI pushes through Slurm: the paper's hybrid
-- car (scenarios/paper_hybrid.lua) over the NEDC at a 1 s step, its 50 L tank of Table II
-- replaced by tanks of 50 to 150 L filled to three maximum pressures, the initial pressure
-- kept at 80 % of the maximum (a derived factor), with the two readings of the paper's
-- "pump when braking".  6 x 3 x 2 = 36 points, a few seconds on one core.
local FUEL_DENSITY = 0.745 -- kg/L, petrol (for the L/100 km column only)

return {
    name = "quick",
    description = "Tank volume x maximum pressure x braking rule, paper hybrid car, NEDC",
    scenarios = { "../paper_hybrid.lua" },
    -- every point: a 1 s step (the NEDC's samples are closer, so say it is meant)
    set = { "dt=1", "allow_coarse_dt=true" },
    factors = {
        { path = "tank.volume", levels = { 0.05, 0.07, 0.09, 0.11, 0.13, 0.15 } },   -- m^3
        { path = "tank.max_pressure", levels = { 1.5e6, 2.0e6, 2.5e6 } },             -- Pa
        { path = "tank.pressure", name = "initial_pressure",                          -- Pa
          value = function(p) return 0.8 * p["tank.max_pressure"] end },
        { path = "strategy.braking", name = "braking", levels = { "decel", "friction" } },
    },
    outputs = {
        "fuel_energy_J", "charge_balance", "tank_final_pressure_Pa", "recovered_braking_energy_J",
        { name = "fuel_L_per_100km",
          value = function(s) return s.fuel_energy_J / 42.5e6 / FUEL_DENSITY / (s.distance_m / 1e5) end },
    },
    report = {
        heatmap = { x = "tank.volume", y = "tank.max_pressure", output = "fuel_energy_J" },
        pareto = { x = "tank.volume", y = "fuel_energy_J" },
    },
}
