-- the second factor names no field (the first one does): the message names factors[2], after
-- the earlier factor was applied at its first level as a point applies it; no list of fields
-- when no name is near
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: study_unknown_factor_second.lua: factors[2].path: unknown field 'tank.zzzzzzzz' in scenario _base; the fields of tank are: ambient_temperature, max_pressure, min_pressure, pressure, temperature, volume, wall_conductance
return {
    scenarios = { "_base.lua" },
    factors = {
        { path = "tank.volume", levels = { 0.05, 0.08 } },
        { path = "tank.zzzzzzzz", levels = { 1 } },
    },
    outputs = { "fuel_energy_J" },
}
