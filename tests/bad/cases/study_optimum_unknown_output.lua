-- an optimiser output misspelt: the did-you-mean knows the optimum's fields
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: outputs[1]: 'optimum.predicted_fuel_energy' is not a summary field (did you mean 'optimum.predicted_fuel_energy_J'?)
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { 0.05 } } },
    runs = "both",
    outputs = { "optimum.predicted_fuel_energy" },
}
