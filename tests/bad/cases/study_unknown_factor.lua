-- a study whose factor names no field of the scenario: refused before anything runs
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: --set tank.volme=0.05: unknown field 'tank.volme' (did you mean 'volume'?)
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volme", levels = { 0.05, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
