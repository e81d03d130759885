-- the second entry of the study's set names no field: set[2], the field and the nearest one by
-- their whole paths
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: airhybrid sweep: study_set_unknown_field.lua: set[2]: 'vehicle.mas=900' cannot apply to scenario _base: unknown field 'vehicle.mas' (did you mean 'vehicle.mass'?)
return {
    scenarios = { "_base.lua" },
    set = { "dt=0.5", "vehicle.mas=900" },
    factors = { { path = "tank.volume", levels = { 0.05, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
