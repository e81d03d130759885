-- an optimiser grid of one level: refused at load, naming the file, the key and the range
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: study_optimum_bad_grid.lua: optimum.grid = 1 is not allowed: a whole number from 2 to 10001
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { 0.05 } } },
    runs = "optimum",
    optimum = { grid = 1 },
    outputs = { "fuel_energy_J" },
}
