-- a misspelt key of a study
-- command: sweep
-- expect-exit: 2
-- expect-message: study_unknown_key.lua: factors[1]: unknown key 'levls' (did you mean 'levels'?)
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levls = { 0.05, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
