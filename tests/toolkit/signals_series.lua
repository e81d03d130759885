-- Logged signals in the series a scenario's predicates see (docs/scripting.md, "Logged
-- signals"): the strategy logs, at every step, the end of its step (s.t + s.dt) and its step
-- number, and from step 10 on only every other step a third signal.  Expected: the series has
-- them as columns beside the CSV's, row for row (time_s is the step's end, so it equals the
-- logged end exactly), and a step that logged no value has NaN there.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

return {
    name = "signals_series",
    description = "A strategy logging its own signals, checked through series and each",
    engine = P.conventional_engine(),
    vehicle = P.vehicle(),
    cycle = { time = { 0, 10, 20, 30 }, speed = { 0, 5, 5, 0 } },
    dt = 0.5,
    strategy = function(s)
        local log = { step_end = s.t + s.dt, k = s.step }
        if s.step < 10 or s.step % 2 == 0 then log.sometimes = -s.step end
        return { mode = "conventional", gear = 1, log = log }
    end,
    -- A row at t = 0 (the initial state, before any decision) has no logged values: NaN.
    expect = {
        { name = "series columns are the logged values", check = function(series)
            local t, e, k, m = series.time_s, series.step_end, series.k, series.sometimes
            local first = t[1] == 0 and 2 or 1 -- the initial-state row, when there is one
            if first == 2 and (e[1] == e[1] or k[1] == k[1] or m[1] == m[1]) then
                return false, "values at t = 0", "NaN at t = 0 (no step has logged yet)"
            end
            if #t - first + 1 ~= 60 then return false, #t .. " rows", "60 steps (30 s / 0.5 s)" end
            for i = first, #t do
                local step = math.floor(t[i] / 0.5 + 0.5) - 1 -- the row ends step `step`
                local want_m = (step < 10 or step % 2 == 0) and -step or nil
                local ok_m = want_m and m[i] == want_m or (not want_m and m[i] ~= m[i])
                if e[i] ~= t[i] or k[i] ~= step or not ok_m then
                    return false, string.format("row %d: %g %g %g %g", i, t[i], e[i], k[i], m[i]),
                        "step_end = time_s, k = the step, sometimes = -step or NaN"
                end
            end
            return true, "60 steps agree", "60 steps agree"
        end },
        { name = "each row carries the signals", each = function(row)
            if row.time_s == 0 then return row.k ~= row.k, "a value at t = 0" end
            return row.k == math.floor(row.time_s / 0.5 + 0.5) - 1 and row.step_end == row.time_s,
                string.format("k = %g at t = %g s", row.k, row.time_s)
        end },
    },
}
