-- airhybrid.cycles: driving-cycle builders for airhybrid scenarios (pure Lua 5.4).
--
-- Every builder returns a plain cycle value
--
--     { name = "NEDC", time = {t1, t2, ...}, speed = {v1, v2, ...}, grade = {...} or nil }
--
-- time in s (strictly increasing), speed in m/s (>= 0), grade (optional) as rise over run.
-- The scenario loader (ah_trace_check in C) also bounds |time| <= 1e9 s, steps >= 1 us and
-- speed <= 1000 m/s, so those limits are not repeated here.
-- Speed between two samples is linear in time: the C side interpolates linearly, so a cycle
-- is fully described by its samples.  Builders that follow regulation tables take km/h and
-- say so in the argument names (to_kmh, start_kmh); everything they return is SI.
--
-- Errors are raised with error(msg, 2), so the position points at the scenario line that
-- called the builder; messages name the offending index or time and value.
--
-- No io, no os, no globals: this file returns the module table.

local M = {}

local KMH = 3.6         -- km/h per m/s (exact)
local MPH = 0.44704     -- m/s per mph (exact: 1609.344 m / 3600 s)
local EPS = 1e-9        -- s: corner times this close to a whole second count as on it

local floor, ceil, huge, mtype = math.floor, math.ceil, math.huge, math.type

---------------------------------------------------------------------------------------------
-- internal helpers
---------------------------------------------------------------------------------------------

-- Errors raised inside implementations are tables, re-raised by the public wrapper at the
-- caller's level; anything else (a bug in a user's function, say) passes through untouched.
local Fail = {}
local function fail(fmt, ...)
    error(setmetatable({ msg = string.format(fmt, ...) }, Fail), 0)
end

local function api(impl)
    return function(...)
        local ok, res = pcall(impl, ...)
        if ok then return res end
        if getmetatable(res) == Fail then error(res.msg, 2) end
        error(res, 0)
    end
end

-- A number as a user would write it: 5, 0.1, 13.888888888889, inf, nan.
local function fmt(x)
    if type(x) ~= "number" then return tostring(x) end
    if mtype(x) == "integer" then return tostring(x) end
    if x ~= x then return "nan" end
    if x == huge then return "inf" end
    if x == -huge then return "-inf" end
    return string.format("%.14g", x)
end

local function is_finite(x) return x == x and x ~= huge and x ~= -huge end

-- Checks that x is a finite number; returns an error fragment or nil.
local function number_problem(x)
    if type(x) ~= "number" then
        if x == nil then return "is missing" end
        return "is a " .. type(x) .. ", expected a number"
    end
    if not is_finite(x) then return fmt(x) .. " is not finite" end
    return nil
end

local function check_opts(fname, opts)
    if opts == nil then return {} end
    if type(opts) ~= "table" then
        fail("%s: options must be a table, got a %s", fname, type(opts))
    end
    return opts
end

local function check_name(fname, name, default)
    if name == nil then return default end
    if type(name) ~= "string" then
        fail("%s: name must be a string, got a %s", fname, type(name))
    end
    return name
end

-- Positive finite number option (s, m/s, m/s^2 ...).  allow_zero admits 0.
local function check_positive(fname, field, x, unit, allow_zero)
    local p = number_problem(x)
    if p then fail("%s: %s %s (%s)", fname, field, p, unit) end
    if allow_zero then
        if x < 0 then fail("%s: %s %s is negative (must be >= 0 %s)", fname, field, fmt(x), unit) end
    elseif x <= 0 then
        fail("%s: %s %s must be > 0 (%s)", fname, field, fmt(x), unit)
    end
    return x
end

local function snap(t)
    local r = floor(t + 0.5)
    if math.abs(t - r) <= EPS * math.max(1, math.abs(t)) then return r + 0.0 end
    return t
end

-- Samples a piecewise-linear trace given by its corners (ct strictly increasing, cv, cg
-- optional) at every whole second between corners and at every corner.  Returns the
-- time/speed(/grade) arrays.
local function sample_corners(ct, cv, cg)
    local t, v, g = { ct[1] }, { cv[1] }, cg and { cg[1] } or nil
    for k = 2, #ct do
        local t0, t1 = ct[k - 1], ct[k]
        local v0, v1 = cv[k - 1], cv[k]
        local g0, g1 = cg and cg[k - 1], cg and cg[k]
        local dt = t1 - t0
        for s = floor(t0) + 1, ceil(t1) - 1 do
            if s > t0 + EPS and s < t1 - EPS then
                local f = (s - t0) / dt
                t[#t + 1] = s + 0.0
                v[#v + 1] = v0 + (v1 - v0) * f
                if g then g[#g + 1] = g0 + (g1 - g0) * f end
            end
        end
        t[#t + 1] = t1
        v[#v + 1] = v1
        if g then g[#g + 1] = g1 end
    end
    return t, v, g
end

-- Full check of a cycle value; returns an error message or nil.
local function cycle_problem(c, what)
    if type(c) ~= "table" then return what .. " is a " .. type(c) .. ", expected a cycle table" end
    local t, v, g = c.time, c.speed, c.grade
    if type(t) ~= "table" then return what .. ": field time must be an array (s)" end
    if type(v) ~= "table" then return what .. ": field speed must be an array (m/s)" end
    if g ~= nil and type(g) ~= "table" then return what .. ": field grade must be an array or nil" end
    local n = #t
    if n < 2 then return what .. ": needs at least 2 samples, has " .. n end
    if #v ~= n then return what .. ": time has " .. n .. " samples but speed has " .. #v end
    if g and #g ~= n then return what .. ": time has " .. n .. " samples but grade has " .. #g end
    -- the common case first, in one pass without calls (x - x == 0 is false for inf and nan);
    -- the first sample it does not pass is described by the checks below
    local first = n + 1
    local prev = -huge
    for i = 1, n do
        local ti, vi = t[i], v[i]
        if type(ti) ~= "number" or type(vi) ~= "number" or ti - ti ~= 0 or vi - vi ~= 0
            or vi < 0 or not (ti > prev) then
            first = i
            break
        end
        if g then
            local gi = g[i]
            if type(gi) ~= "number" or gi - gi ~= 0 then
                first = i
                break
            end
        end
        prev = ti
    end
    for i = first, n do
        local p = number_problem(t[i])
        if p then return what .. ": time[" .. i .. "] " .. p end
        p = number_problem(v[i])
        if p then return what .. ": speed[" .. i .. "] " .. p end
        if v[i] < 0 then return what .. ": speed[" .. i .. "] " .. fmt(v[i]) .. " is negative" end
        if g then
            p = number_problem(g[i])
            if p then return what .. ": grade[" .. i .. "] " .. p end
        end
        if i > 1 and not (t[i] > t[i - 1]) then
            return what .. ": time[" .. i .. "] " .. fmt(t[i]) .. " is not after time[" .. (i - 1)
                .. "] " .. fmt(t[i - 1]) .. " (time must increase strictly)"
        end
    end
    return nil
end

---------------------------------------------------------------------------------------------
-- cycles.validate(c) -> c
-- Checks a cycle value (for example one written by hand): at least 2 samples, numbers,
-- finite, time (s) strictly increasing, speed (m/s) >= 0, grade (rise/run) nil or as long as
-- time.  Returns c unchanged; raises an error naming the field and index otherwise.
---------------------------------------------------------------------------------------------
M.validate = api(function(c)
    local p = cycle_problem(c, "cycle")
    if p then fail("%s", p) end
    return c
end)

---------------------------------------------------------------------------------------------
-- cycles.points(list, opts) -> cycle
-- list: { {t1, v1}, {t2, v2}, ... } with t in s and v in opts.unit; a third element per
--   point, {t, v, grade}, gives the grade (rise over run); then every point needs one.
-- opts.unit: "mps" (default, m/s) | "kmh" (km/h) | "mph" (mile/h); opts.name (default
--   "points").  Times are kept as given (they need not start at 0).
---------------------------------------------------------------------------------------------
local UNITS = { mps = 1, kmh = 1 / KMH, mph = MPH }

M.points = api(function(list, opts)
    opts = check_opts("points", opts)
    local unit = opts.unit or "mps"
    if UNITS[unit] == nil then
        fail("points: unknown unit %q (allowed: mps, kmh, mph)", tostring(unit))
    end
    local name = check_name("points", opts.name, "points")
    if type(list) ~= "table" then
        fail("points: expected a list of {t, v} pairs, got a %s", type(list))
    end
    local n = #list
    if n < 2 then fail("points: needs at least 2 points, got %d", n) end
    local has_grade = type(list[1]) == "table" and list[1][3] ~= nil
    local time, speed, grade = {}, {}, has_grade and {} or nil
    for i = 1, n do
        local p = list[i]
        if type(p) ~= "table" then
            fail("points[%d]: expected a {t, v} pair, got a %s", i, type(p))
        end
        local t, v, g = p[1], p[2], p[3]
        local why = number_problem(t)
        if why then fail("points[%d]: time %s", i, why) end
        why = number_problem(v)
        if why then fail("points[%d]: speed %s", i, why) end
        if v < 0 then fail("points[%d]: speed %s is negative (speed must be >= 0)", i, fmt(v)) end
        if has_grade then
            why = number_problem(g)
            if why then fail("points[%d]: grade %s (points[1] has a grade, so every point needs one)", i, why) end
        elseif g ~= nil then
            fail("points[%d]: has a grade but points[1] does not (give a grade for every point or none)", i)
        end
        if i > 1 and not (t > time[i - 1]) then
            fail("points[%d]: time %s is not after the previous time %s (time must increase strictly)",
                i, fmt(t), fmt(list[i - 1][1]))
        end
        time[i] = t
        speed[i] = unit == "kmh" and v / KMH or v * UNITS[unit]
        if has_grade then grade[i] = g end
    end
    return { name = name, time = time, speed = speed, grade = grade }
end)

---------------------------------------------------------------------------------------------
-- cycles.operations(ops, opts) -> cycle
-- The regulation way: a list of operations, each changing speed linearly over its duration.
--   {"idle", duration_s}            vehicle stopped (speed must be 0)
--   {"accel", to_kmh, duration_s}   linear acceleration to to_kmh (km/h), must increase speed
--   {"cruise", duration_s}          steady speed
--   {"decel", to_kmh, duration_s}   linear deceleration to to_kmh (km/h), must decrease speed
-- or in named form {op = "accel", to_kmh = 15, duration = 4}.  Durations in s, > 0, may be
-- fractional.  opts.start_kmh: speed at t = 0 (km/h, default 0); opts.name (default
-- "operations").  Sampled at every whole second (the regulation time base) from t = 0 and at
-- every operation boundary that falls between seconds.
---------------------------------------------------------------------------------------------
local OP_ARGS = { idle = false, accel = true, cruise = false, decel = true }
local OP_LIST = "idle, accel, cruise, decel"

local function build_operations(ops, opts)
    opts = check_opts("operations", opts)
    local name = check_name("operations", opts.name, "operations")
    local v_kmh = opts.start_kmh or 0
    local why = number_problem(v_kmh)
    if why then fail("operations: start_kmh %s (km/h)", why) end
    if v_kmh < 0 then fail("operations: start_kmh %s is negative (km/h, must be >= 0)", fmt(v_kmh)) end
    if type(ops) ~= "table" then
        fail("operations: expected a list of operations, got a %s", type(ops))
    end
    if #ops < 1 then fail("operations: needs at least 1 operation, got 0") end

    local ct, cv = { 0.0 }, { v_kmh / KMH }
    local t = 0.0
    for i = 1, #ops do
        local o = ops[i]
        if type(o) ~= "table" then
            fail("operations[%d]: expected a table such as {\"cruise\", 10}, got a %s", i, type(o))
        end
        local kind = o.op
        local named = kind ~= nil
        if not named then kind = o[1] end
        if type(kind) ~= "string" or OP_ARGS[kind] == nil then
            fail("operations[%d]: unknown operation %s (allowed: %s)", i,
                type(kind) == "string" and string.format("%q", kind) or tostring(kind), OP_LIST)
        end
        local to_kmh, duration
        if OP_ARGS[kind] then
            if named then to_kmh, duration = o.to_kmh, o.duration else to_kmh, duration = o[2], o[3] end
        else
            if named then duration = o.duration else duration = o[2] end
        end
        why = number_problem(duration)
        if why then fail("operations[%d] (%s): duration %s (s)", i, kind, why) end
        if duration <= 0 then
            fail("operations[%d] (%s): duration %s must be > 0 (s)", i, kind, fmt(duration))
        end
        local new_kmh = v_kmh
        if OP_ARGS[kind] then
            why = number_problem(to_kmh)
            if why then fail("operations[%d] (%s): to_kmh %s (km/h)", i, kind, why) end
            if to_kmh < 0 then
                fail("operations[%d] (%s): to_kmh %s is negative (km/h)", i, kind, fmt(to_kmh))
            end
            if kind == "accel" and not (to_kmh > v_kmh) then
                fail("operations[%d] (accel): to_kmh %s does not increase the speed %s km/h "
                    .. "(accel must increase speed; use cruise or decel)",
                    i, fmt(to_kmh), fmt(v_kmh))
            end
            if kind == "decel" and not (to_kmh < v_kmh) then
                fail("operations[%d] (decel): to_kmh %s does not decrease the speed %s km/h "
                    .. "(decel must decrease speed; use cruise or accel)",
                    i, fmt(to_kmh), fmt(v_kmh))
            end
            new_kmh = to_kmh
        elseif kind == "idle" and v_kmh ~= 0 then
            fail("operations[%d] (idle): the vehicle is moving at %s km/h (idle needs speed 0; decel to 0 first)",
                i, fmt(v_kmh))
        end
        local t1 = snap(t + duration)
        if not (t1 > t) then
            fail("operations[%d] (%s): duration %s is too small to advance time %s s", i, kind,
                fmt(duration), fmt(t))
        end
        t = t1
        v_kmh = new_kmh
        ct[#ct + 1] = t
        cv[#cv + 1] = v_kmh / KMH
    end
    local time, speed = sample_corners(ct, cv)
    return { name = name, time = time, speed = speed }
end

M.operations = api(build_operations)

---------------------------------------------------------------------------------------------
-- Regulation cycles.  Source: UNECE Regulation No. 83, Annex 4a, Appendix 1, Table 1
-- (elementary urban cycle, ECE-15) and Table 2 (extra-urban cycle, EUDC); identical to
-- 70/220/EEC Annex III as amended by 98/69/EC.  Transcribed from the tables and cross-checks
-- in /work/shared/cycles/SOURCES.md.  Speeds in km/h, durations in s.
---------------------------------------------------------------------------------------------

-- ECE-15: 195 s, 25 operations, 15 phases; 1014.58 m (the table integrates to 3652.5/3.6 m;
-- R83 quotes 1.013 km); idling 60 s; max 50 km/h.
local ECE15_OPS = {
    { "idle", 11 },          --  1 idling                              0 -> 11 s
    { "accel", 15, 4 },      --  2 acceleration 0-15                       15
    { "cruise", 8 },         --  3 steady speed 15                         23
    { "decel", 10, 2 },      --  4 deceleration 15-10                      25
    { "decel", 0, 3 },       --  5 deceleration, clutch disengaged 10-0    28
    { "idle", 21 },          --  6 idling                                  49
    { "accel", 15, 5 },      --  7 acceleration 0-15                       54
    { "cruise", 2 },         --  8 gear change                             56
    { "accel", 32, 5 },      --  9 acceleration 15-32                      61
    { "cruise", 24 },        -- 10 steady speed 32                         85
    { "decel", 10, 8 },      -- 11 deceleration 32-10                      93
    { "decel", 0, 3 },       -- 12 deceleration, clutch disengaged 10-0    96
    { "idle", 21 },          -- 13 idling                                 117
    { "accel", 15, 5 },      -- 14 acceleration 0-15                      122
    { "cruise", 2 },         -- 15 gear change                            124
    { "accel", 35, 9 },      -- 16 acceleration 15-35                     133
    { "cruise", 2 },         -- 17 gear change                            135
    { "accel", 50, 8 },      -- 18 acceleration 35-50                     143
    { "cruise", 12 },        -- 19 steady speed 50                        155
    { "decel", 35, 8 },      -- 20 deceleration 50-35                     163
    { "cruise", 13 },        -- 21 steady speed 35                        176
    -- 22 gear change: the table gives no speed; op 23 starts at 32 km/h, so the speed falls
    -- 35 -> 32 km/h over these 2 s (the reading JRC's V_nedc.txt reproduces; CO2MPAS's
    -- flat 35 km/h variant contradicts op 23's tabulated 32-10).
    { "decel", 32, 2 },      -- 22                                        178
    { "decel", 10, 7 },      -- 23 deceleration 32-10                     185
    { "decel", 0, 3 },       -- 24 deceleration, clutch disengaged 10-0   188
    { "idle", 7 },           -- 25 idling                                 195
}

-- EUDC: 400 s, 21 operations, 13 phases; 25037.5/3.6 = 6954.86 m; idling 40 s; max 120 km/h.
local EUDC_OPS = {
    { "idle", 20 },          --  1 idling                                  20 s
    { "accel", 15, 5 },      --  2 acceleration 0-15                       25
    { "cruise", 2 },         --  3 gear change                             27
    { "accel", 35, 9 },      --  4 acceleration 15-35                      36
    { "cruise", 2 },         --  5 gear change                             38
    { "accel", 50, 8 },      --  6 acceleration 35-50                      46
    { "cruise", 2 },         --  7 gear change                             48
    { "accel", 70, 13 },     --  8 acceleration 50-70                      61
    { "cruise", 50 },        --  9 steady speed 70                        111
    { "decel", 50, 8 },      -- 10 deceleration 70-50                     119
    { "cruise", 69 },        -- 11 steady speed 50                        188
    { "accel", 70, 13 },     -- 12 acceleration 50-70                     201
    { "cruise", 50 },        -- 13 steady speed 70                        251
    { "accel", 100, 35 },    -- 14 acceleration 70-100                    286
    { "cruise", 30 },        -- 15 steady speed 100                       316
    { "accel", 120, 20 },    -- 16 acceleration 100-120                   336
    { "cruise", 10 },        -- 17 steady speed 120                       346
    { "decel", 80, 16 },     -- 18 deceleration 120-80                    362
    { "decel", 50, 8 },      -- 19 deceleration 80-50                     370
    { "decel", 0, 10 },      -- 20 deceleration, clutch disengaged 50-0   380
    { "idle", 20 },          -- 21 idling                                 400
}

-- Other cycles that regulations define by operation tables (Japanese 10-mode / 10-15 mode,
-- ECE R40 motorcycle tables, the R83 low-powered-vehicle EUDC) are deliberately absent: no
-- source was at hand that states their tables and could be cross-checked.

-- cycles.ece15() -> cycle: ECE-15 elementary urban cycle, t = 0..195 s (1 Hz).
function M.ece15()
    return build_operations(ECE15_OPS, { name = "ECE-15" })
end

-- cycles.eudc() -> cycle: extra-urban driving cycle, t = 0..400 s (1 Hz).
function M.eudc()
    return build_operations(EUDC_OPS, { name = "EUDC" })
end

---------------------------------------------------------------------------------------------
-- cycles.concat(a, b, ...) -> cycle
-- Joins cycles end to end: each is shifted in time so that it starts where the previous one
-- ends, and the shared boundary sample is kept once (the speeds there must agree, to 1e-9
-- m/s).  The first cycle keeps its own times.  If any part has a grade, the result has one
-- (0 for parts without).  name = the parts' names joined by " + ".
---------------------------------------------------------------------------------------------
local function do_concat(parts)
    if #parts < 1 then fail("concat: needs at least 1 cycle") end
    local any_grade = false
    for i = 1, #parts do
        local p = cycle_problem(parts[i], "concat: argument " .. i)
        if p then fail("%s", p) end
        if parts[i].grade then any_grade = true end
    end
    local time, speed, grade = {}, {}, any_grade and {} or nil
    local names = {}
    for i = 1, #parts do
        local c = parts[i]
        names[i] = tostring(c.name or "?")
        local t, v, g = c.time, c.speed, c.grade
        local first, shift = 1, 0.0
        if i > 1 then
            local tend, vend = time[#time], speed[#speed]
            shift = tend - t[1]
            if math.abs(v[1] - vend) > 1e-9 then
                fail("concat: argument %d starts at %s m/s but argument %d ends at %s m/s "
                    .. "(the speed would jump at t = %s s)",
                    i, fmt(v[1]), i - 1, fmt(vend), fmt(tend))
            end
            first = 2
            if grade then
                -- at the joint keep the later part's grade (the road ahead)
                grade[#grade] = g and g[1] or 0.0
            end
        end
        local n = #time
        for k = first, #t do
            n = n + 1
            time[n] = t[k] + shift
            speed[n] = v[k]
            if grade then grade[n] = g and g[k] or 0.0 end
        end
    end
    return { name = table.concat(names, " + "), time = time, speed = speed, grade = grade }
end

M.concat = api(function(...)
    return do_concat(table.pack(...))
end)

---------------------------------------------------------------------------------------------
-- cycles.rep(c, n) -> cycle
-- c repeated n times (integer >= 1), end to end as concat.  name = c.name .. " x" .. n.
---------------------------------------------------------------------------------------------
local function do_rep(c, n)
    if mtype(n) ~= "integer" and not (type(n) == "number" and n == floor(n) and is_finite(n)) then
        fail("rep: count must be a whole number, got %s", fmt(n))
    end
    n = floor(n)
    if n < 1 then fail("rep: count must be >= 1, got %s", fmt(n)) end
    local p = cycle_problem(c, "rep: cycle")
    if p then fail("%s", p) end
    local parts = {}
    for i = 1, n do parts[i] = c end
    local r = do_concat(parts)
    r.name = tostring(c.name or "?") .. " x" .. n
    return r
end

M.rep = api(do_rep)

-- cycles.nedc() -> cycle: New European Driving Cycle = 4 x ECE-15 then EUDC (R83 Annex 4a),
-- t = 0..1180 s at 1 Hz, 11013.19 m, idling 280 s.
function M.nedc()
    local ece = M.ece15()
    local r = do_concat({ ece, ece, ece, ece, M.eudc() })
    r.name = "NEDC"
    return r
end

---------------------------------------------------------------------------------------------
-- cycles.fn(f, opts) -> cycle
-- A cycle from a Lua function of time: f(t) -> speed_mps [, grade], t in s.  Sampled every
-- opts.step s (default 1, > 0) over [0, opts.duration] (s, required, > 0); the last sample is
-- at duration even if it is not a multiple of step.  Each speed must be a finite number
-- >= 0; if f(0) returns a grade, every call must.  opts.name (default "fn").
---------------------------------------------------------------------------------------------
M.fn = api(function(f, opts)
    if type(f) ~= "function" and not (getmetatable(f) and getmetatable(f).__call) then
        fail("fn: expected a function f(t) -> speed_mps [, grade], got a %s", type(f))
    end
    opts = check_opts("fn", opts)
    local name = check_name("fn", opts.name, "fn")
    if opts.duration == nil then fail("fn: opts.duration is required (s)") end
    local duration = check_positive("fn", "duration", opts.duration, "s")
    local step = check_positive("fn", "step", opts.step or 1, "s")
    local n = floor(duration / step + EPS)
    local times = {}
    for i = 0, n do times[#times + 1] = i * step end
    if duration - times[#times] > EPS * math.max(1, duration) then
        times[#times + 1] = duration
    else
        times[#times] = duration
    end
    if #times < 2 then times = { 0.0, duration } end

    local time, speed, grade = {}, {}, nil
    for i = 1, #times do
        local t = times[i] + 0.0
        local v, g = f(t)
        if type(v) ~= "number" then
            fail("fn: f(%s) returned %s, expected a speed in m/s (number)", fmt(t),
                v == nil and "nothing" or ("a " .. type(v)))
        end
        if not is_finite(v) then fail("fn: f(%s) returned speed %s, which is not finite", fmt(t), fmt(v)) end
        if v < 0 then fail("fn: f(%s) returned speed %s m/s (speed must be >= 0)", fmt(t), fmt(v)) end
        if i == 1 and g ~= nil then grade = {} end
        if grade then
            local why = number_problem(g)
            if why then fail("fn: f(%s) grade %s (f(0) returned a grade, so every call must)", fmt(t), why) end
            grade[i] = g
        elseif g ~= nil then
            fail("fn: f(%s) returned a grade but f(0) did not (return a grade always or never)", fmt(t))
        end
        time[i] = t
        speed[i] = v
    end
    return { name = name, time = time, speed = speed, grade = grade }
end)

---------------------------------------------------------------------------------------------
-- cycles.microtrips(opts) -> cycle
-- Synthetic stop-and-go cycle for studying braking-energy recovery.  opts:
--   cruise_speed  m/s, required, > 0
--   accel         m/s^2, default 1.0, > 0
--   decel         m/s^2, default 1.0, > 0 (a magnitude: harsher braking = larger)
--   cruise_time   s, default 10, >= 0
--   stop_time     s, default 10, >= 0: idle before each trip after the first
--   lead_idle     s, default = stop_time, >= 0: idle before the first trip
--   final_idle    s, default 0, >= 0: idle after the last trip
--   count         number of trips, whole number >= 1, default 10
--   name          default "microtrips"
-- Each trip: idle, accelerate at accel to cruise_speed, cruise, decelerate at decel to 0.
-- Samples: every corner point exactly (so the accelerations are exact) plus every whole
-- second in between.  One trip covers v^2/(2 accel) + v cruise_time + v^2/(2 decel) m.
---------------------------------------------------------------------------------------------
M.microtrips = api(function(opts)
    if type(opts) ~= "table" then
        fail("microtrips: expected an options table with at least cruise_speed (m/s), got a %s", type(opts))
    end
    local name = check_name("microtrips", opts.name, "microtrips")
    if opts.cruise_speed == nil then fail("microtrips: cruise_speed is required (m/s)") end
    local v = check_positive("microtrips", "cruise_speed", opts.cruise_speed, "m/s")
    local a = check_positive("microtrips", "accel", opts.accel or 1.0, "m/s^2")
    local d = opts.decel or 1.0
    if type(d) == "number" and is_finite(d) and d < 0 then
        fail("microtrips: decel %s is negative (give the braking rate as a positive number, m/s^2)", fmt(d))
    end
    d = check_positive("microtrips", "decel", d, "m/s^2")
    local tc = check_positive("microtrips", "cruise_time", opts.cruise_time or 10, "s", true)
    local ts = check_positive("microtrips", "stop_time", opts.stop_time or 10, "s", true)
    local tl = check_positive("microtrips", "lead_idle", opts.lead_idle or ts, "s", true)
    local tf = check_positive("microtrips", "final_idle", opts.final_idle or 0, "s", true)
    local count = opts.count or 10
    if type(count) ~= "number" or not is_finite(count) or count ~= floor(count) or count < 1 then
        fail("microtrips: count must be a whole number >= 1, got %s", fmt(count))
    end

    local ct, cv = { 0.0 }, { 0.0 }
    local t = 0.0
    local function corner(dt, speed)
        if dt > 0 then
            t = t + dt
            ct[#ct + 1] = t
            cv[#cv + 1] = speed
        end
    end
    for i = 1, count do
        corner(i == 1 and tl or ts, 0.0)
        corner(v / a, v)
        corner(tc, v)
        corner(v / d, 0.0)
    end
    corner(tf, 0.0)
    local time, speed = sample_corners(ct, cv)
    return { name = name, time = time, speed = speed }
end)

---------------------------------------------------------------------------------------------
-- cycles.stats(c, opts) -> table
-- Summary of a cycle value, pure Lua:
--   duration    s, last time - first time
--   distance    m, trapezoidal integral of speed (exact for the linear interpolation)
--   max_speed   m/s
--   mean_speed  m/s, distance / duration (idling included)
--   idle_time   s, total length of the intervals whose two ends are both stopped
--   moving_time s, duration - idle_time
--   stops       number of times the vehicle comes to rest (moving sample -> stopped sample)
--   max_accel   m/s^2, steepest rise between samples (0 if none)
--   max_decel   m/s^2, steepest fall, as a positive number (0 if none)
--   samples     number of samples
-- "Stopped" means speed <= opts.stop_speed (m/s, default 0).
---------------------------------------------------------------------------------------------
M.stats = api(function(c, opts)
    local p = cycle_problem(c, "stats: cycle")
    if p then fail("%s", p) end
    opts = check_opts("stats", opts)
    local vstop = check_positive("stats", "stop_speed", opts.stop_speed or 0, "m/s", true)
    local t, v = c.time, c.speed
    local n = #t
    local dist, idle, stops, vmax, amax, dmax = 0.0, 0.0, 0, v[1], 0.0, 0.0
    for i = 2, n do
        local dt = t[i] - t[i - 1]
        dist = dist + 0.5 * (v[i] + v[i - 1]) * dt
        if v[i] <= vstop and v[i - 1] <= vstop then idle = idle + dt end
        if v[i] <= vstop and v[i - 1] > vstop then stops = stops + 1 end
        if v[i] > vmax then vmax = v[i] end
        local acc = (v[i] - v[i - 1]) / dt
        if acc > amax then amax = acc end
        if -acc > dmax then dmax = -acc end
    end
    local duration = t[n] - t[1]
    return {
        duration = duration,
        distance = dist,
        max_speed = vmax,
        mean_speed = dist / duration,
        idle_time = idle,
        moving_time = duration - idle,
        stops = stops,
        max_accel = amax,
        max_decel = dmax,
        samples = n,
    }
end)

-- Unit factors for scripts: speed_mps = speed_kmh / cycles.KMH = speed_mph * cycles.MPH.
M.KMH = KMH
M.MPH = MPH

return M
