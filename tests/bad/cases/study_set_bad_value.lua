-- a bad entry of the study's own set list (every point applies it alike): refused at load,
-- naming the study file, the entry and what the field allows, before any point runs (issue
-- 16: every point failed with "--set dt=x1: dt must be a number (s), not "x1"" and the CSV
-- was written, exit 1)
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: airhybrid sweep: study_set_bad_value.lua: set[1]: 'dt=x1' cannot apply to scenario _base: dt must be a number (s), not "x1"
return {
    scenarios = { "_base.lua" },
    set = { "dt=x1" },
    factors = { { path = "tank.volume", levels = { 0.05, 0.08 } } },
    outputs = { "fuel_energy_J" },
}
