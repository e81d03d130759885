-- a study whose factor names no field of the scenario: refused at load, before anything runs,
-- naming the study file, the factor (its index and key), the field by its whole path, the
-- scenario and the nearest field by its whole path (issue 16: the message named only the base
-- scenario and the override, "paper_hybrid: --set tank.volme=0.05: ... (did you mean
-- 'volume'?)", as if a point had failed)
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: airhybrid sweep: study_unknown_factor.lua: factors[1].path: unknown field 'tank.volme' in scenario _base (did you mean 'tank.volume'?)
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volme", levels = { 0.05, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
