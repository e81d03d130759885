-- a factor path that is a field of the first base scenario (the paper's hybrid rules have a
-- fill_target) but not of the second (the conventional rules have none): every base scenario
-- is checked, and the message names the one it fails in
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: study_unknown_factor_one_scenario.lua: factors[1].path: 'strategy.fill_target' names nothing in scenario paper_conventional: paper_conventional has no parameter 'fill_target'
return {
    scenarios = { "../../../scenarios/paper_hybrid.lua", "../../../scenarios/paper_conventional.lua" },
    factors = { { path = "strategy.fill_target", levels = { 0.5 } } },
    outputs = { "fuel_energy_J" },
}
