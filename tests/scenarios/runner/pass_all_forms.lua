-- Every form of expectation, each one true by construction (ECE-15, 195 s, 1014.58 m, 60 s at
-- rest, 3 stops; R83's tables), so that the runner's own test can check the output.
local s = dofile("_short.lua").hybrid("all_forms")
s.expect = {
    -- value with an absolute tolerance; with a relative one; range; exact
    distance_m = { 1014.58, abs = 1 },
    fuel_mass_kg = { 0.05, rel = 0.9 },
    max_speed_error_mps = { max = 2 / 3.6 },
    trace_miss_steps = 0,
    has_tank = true,
    -- nested: time_in_mode_s below
    -- against a statistic of the cycle
    duration_s = { cycle = "duration_s", abs = 0.01 },
    time_in_mode_s = { supercharge = { max = 0 },
                       off = { cycle = "idle_time_s", ratio = { 1, rel = 0.01 } } },
    -- against another scenario: ratio, difference, tolerance
    wheel_positive_energy_J = { compare = "sub/pass_other.lua", rel = 0.01 },
    { compare = "sub/pass_other.lua", field = "fuel_energy_J", ratio = { max = 1 } },
    { compare = "sub/pass_other.lua", field = "time_in_mode_s.idle", difference = { max = 0 },
      name = "idles less than the conventional car" },
    { field = "brake_events", min = 0, name = "list form of a field" },
    -- predicates
    { name = "never supercharges", each = function(row) return row.mode ~= "supercharge" end },
    { name = "tank within its limits", check = function(series, summary, cycle)
        local lo, hi = math.huge, -math.huge
        for _, p in ipairs(series.tank_pressure_Pa) do
            lo, hi = math.min(lo, p), math.max(hi, p)
        end
        return lo >= 0.1e6 and hi <= 2.6e6 and #series == summary.steps + 1
            and cycle.stops == 3, string.format("[%.3g, %.3g] MPa", lo * 1e-6, hi * 1e-6),
            "within [0.1, 2.6] MPa"
    end },
}
return s
