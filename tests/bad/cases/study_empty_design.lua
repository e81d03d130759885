-- a list design with no points
-- command: sweep
-- expect-exit: 2
-- expect-message: study_empty_design.lua: the design is empty: it has no points
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume" } },
    design = { kind = "list", points = {} },
    outputs = { "fuel_energy_J" },
}
