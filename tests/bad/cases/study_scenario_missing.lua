-- a base scenario file that does not exist: refused with the study, naming the entry and file
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: study_scenario_missing.lua: scenarios[2]:
-- expect-message: _no_such_scenario.lua
return {
    scenarios = { "_base.lua", "_no_such_scenario.lua" },
    factors = { { path = "tank.volume", levels = { 0.05 } } },
    outputs = { "fuel_energy_J" },
}
