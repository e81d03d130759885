-- A small study with both runs on every point (tests/study/check_optimum.sh): the paper's rules
-- and the DP optimum of the same car, NEDC at dt 1 s, 2 tank volumes x 2 maximum pressures.
return {
    name = "optimum_check",
    scenarios = { "../../scenarios/paper_hybrid.lua" },
    set = { "dt=1", "allow_coarse_dt=true" },
    factors = {
        { path = "tank.volume", levels = { 0.05, 0.1 } },           -- m^3
        { path = "tank.max_pressure", levels = { 2.0e6, 2.5e6 } },  -- Pa
    },
    runs = "both",
    optimum = { grid = 101 },
    outputs = { "fuel_energy_J", "corrected_fuel_energy_J", "tank_final_pressure_Pa",
                "charge_balance", "optimum.predicted_fuel_energy_J", "optimum.replay_difference" },
}
