-- The paper's "further optimization" (section 6): tank volume 20-150 L x maximum pressure x
-- minimum pressure x engine displacement 1-2 L, on the NEDC and the WLTC class 3b, with the
-- paper's rules (scenarios/paper_hybrid.lua), A-ECMS (scenarios/ecms_hybrid.lua) and the DP
-- optimum (runs = "both": every point with its scenario's strategy and with the optimum).
-- 6 x 3 x 3 x 3 x 2 cycles = 324 design points, 2 scenarios, 2 runs: 1296 points.
-- The WLTC needs the reference cycles: airhybrid sweep ... --cycles DIR (docs/scenarios.md).
return {
    name = "paper_tank_engine",
    description = "Tank and engine sizing of the paper's hybrid car, rules, A-ECMS and the DP optimum",
    scenarios = { "../paper_hybrid.lua", "../ecms_hybrid.lua" },
    set = { "dt=1", "allow_coarse_dt=true" },
    factors = {
        { path = "cycle", levels = { "nedc", "wltc_class3b" } },
        { path = "tank.volume", levels = { 0.02, 0.035, 0.05, 0.08, 0.11, 0.15 } },   -- m^3
        { path = "tank.max_pressure", levels = { 1.5e6, 2.0e6, 2.5e6 } },              -- Pa
        { path = "tank.min_pressure", levels = { 0.1e6, 0.2e6, 0.4e6 } },              -- Pa
        { path = "engine.displacement", levels = { 1.0e-3, 1.5e-3, 2.0e-3 } },        -- m^3
        -- the tank starts 80 % of the way from its minimum to its maximum pressure
        { path = "tank.pressure", name = "initial_pressure",
          value = function(p)
              local lo, hi = p["tank.min_pressure"], p["tank.max_pressure"]
              return lo + 0.8 * (hi - lo)
          end },
    },
    runs = "both",
    outputs = { "fuel_energy_J", "corrected_fuel_energy_J", "charge_balance", "distance_m",
                "trace_miss_steps", "tank_final_pressure_Pa" },
    report = {
        heatmap = { x = "tank.volume", y = "engine.displacement", output = "fuel_energy_J" },
        pareto = { x = "tank.volume", y = "fuel_energy_J" },
    },
}
