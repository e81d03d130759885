-- Plays back a schedule of modes and gears, such as the one `airhybrid optimize --schedule`
-- writes: each step runs the mode and gear of the schedule's last entry at or before the
-- step's start time.  The file is a CSV with a header naming at least time_s, mode and gear
-- (other columns are ignored; '#' lines are comments), read through the sandbox's path rules
-- relative to the calling script.  Or give the columns themselves:
--     airhybrid.strategies.replay "optimum.csv"
--     airhybrid.strategies.replay { time_s = {...}, mode = {...}, gear = {...} }
-- At the tank's limits it does what `optimize`'s own replay does (optimize/dp.h): a pump or
-- undercharge asked of a full tank (tank.max_pressure) runs cut-off or conventional, a motor
-- or supercharge of an empty one (tank.min_pressure) conventional.  A schedule replayed on
-- the scenario it was computed for never needs it.
local airhybrid = require "airhybrid"

return function(p)
    local sch
    if type(p) == "string" then
        sch = airhybrid.schedule_csv(p)
    elseif type(p) == "table" and type(p.time_s) == "table" then
        sch = p
    else
        error("replay: give the schedule's CSV file or a table {time_s = {...}, mode = {...}, "
            .. "gear = {...}}, not " .. type(p), 2)
    end
    local t, mode, gear = sch.time_s, sch.mode, sch.gear
    local n = #t
    if n == 0 or #mode ~= n or #gear ~= n then
        error(("replay: the schedule's columns must have one entry per row (%d times, %d modes,"
            .. " %d gears)"):format(n, #mode, #gear), 2)
    end
    local i = 1
    local pmin, pmax
    return {
        name = "replay",
        step = function(s)
            if not pmin then pmin, pmax = s.tank_min_pressure, s.tank_max_pressure end
            local now = s.t + 1e-6
            if t[i] > now then i = 1 end
            while i < n and t[i + 1] <= now do i = i + 1 end
            local m = mode[i]
            local pt = s.tank_pressure
            if pmax and (m == "pump" or m == "undercharge") and pt >= pmax then
                m = m == "pump" and "cutoff" or "conventional"
            elseif pmin and (m == "motor" or m == "supercharge") and pt <= pmin then
                m = "conventional"
            end
            return m, gear[i]
        end,
    }
end
