-- a string level that is not UTF-8: refused at load (it would be a tick label of the study
-- report and a CSV cell)
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: a level is a finite number, a string (UTF-8) or a boolean
return {
    scenarios = { "_base.lua" },
    factors = {
        { path = "strategy.braking", name = "braking", levels = { "decel", "fr\233" } },
    },
    outputs = { "fuel_energy_J" },
}
