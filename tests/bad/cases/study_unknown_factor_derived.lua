-- a derived factor (value = function(point)) whose path names no field: refused at load like
-- any other factor, its value computed for the first point as the point computes it
-- command: sweep
-- args: --out /dev/null/never.csv
-- expect-exit: 2
-- expect-message: study_unknown_factor_derived.lua: factors[2].path: unknown field 'tank.presure' in scenario _base (did you mean 'tank.pressure'?)
return {
    scenarios = { "_base.lua" },
    factors = {
        { path = "tank.max_pressure", levels = { 2.0e6, 2.5e6 } },
        { path = "tank.presure", value = function(p) return 0.8 * p["tank.max_pressure"] end },
    },
    outputs = { "fuel_energy_J" },
}
