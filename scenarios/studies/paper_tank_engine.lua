-- The paper's "further optimization" (section 6): tank volume 20-150 L x maximum pressure x
-- minimum pressure x engine displacement 1-2 L, on the NEDC and the WLTC class 3b, with the
-- paper's rules (scenarios/paper_hybrid.lua) and A-ECMS (scenarios/ecms_hybrid.lua).
-- 2 cycles x 6 x 3 x 3 x 3 = 324 design points x 2 scenarios = 648 points.  The DP optimum of
-- the same designs is paper_tank_engine_optimum.lua (another time step: docs/studies.md).
-- The scenarios' own dt of 0.1 s: at 1 s the paper's rules empty the tank in one motor step
-- (20 and 35 L on the NEDC, even 50 L on the WLTC), so the rules' results would be failures.
-- The WLTC needs the reference cycles: airhybrid sweep ... --cycles DIR (docs/scenarios.md).
return {
    name = "paper_tank_engine",
    description = "Tank and engine sizing of the paper's hybrid car: the paper's rules and A-ECMS",
    scenarios = { "../paper_hybrid.lua", "../ecms_hybrid.lua" },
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
    outputs = {
        -- the fuel per distance corrected for the tank (SAE J1711), comparable across cycles
        { name = "corrected_L_per_100km",
          value = function(s)
              if s.corrected_fuel_energy_J == nil then return nil end
              return s.fuel_consumption_l_per_100km * s.corrected_fuel_energy_J / s.fuel_energy_J
          end },
        "fuel_energy_J", "corrected_fuel_energy_J", "charge_balance", "tank_final_pressure_Pa",
        "fuel_consumption_l_per_100km", "trace_miss_steps", "distance_m",
    },
    report = {
        heatmap = { x = "tank.volume", y = "engine.displacement", output = "corrected_L_per_100km" },
        pareto = { x = "tank.volume", y = "corrected_L_per_100km" },
    },
}
