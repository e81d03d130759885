-- an output that is no summary field
-- command: sweep
-- expect-exit: 2
-- expect-message: study_unknown_output.lua: outputs[2]: 'fuel_energy' is not a summary field (did you mean 'fuel_energy_J'?)
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { 0.05, 0.08 } } },
    outputs = { "distance_m", "fuel_energy" },
}
