-- a --set of the sweep's command line that cannot apply to the base scenario: refused before
-- any point runs, naming the option, the scenario and the study (issue 16: every point failed
-- with it, exit 1)
-- command: sweep
-- args: --set dt=x1 --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: airhybrid sweep: --set dt=x1: cannot apply to scenario _base of the study study_command_line_set_bad.lua: dt must be a number (s), not "x1"
return {
    scenarios = { "_base.lua" },
    factors = { { path = "tank.volume", levels = { 0.05, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
