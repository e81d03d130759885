-- optimiser options in a study that runs only the strategy: refused, naming the key
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: study_optimum_without_runs.lua: optimum: is for runs = "optimum" or "both" (runs is "strategy")
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { 0.05 } } },
    optimum = { grid = 51 },
    outputs = { "fuel_energy_J" },
}
