-- Tests for airhybrid.cycles.  Plain Lua 5.4; prints one line per check and raises an error
-- at the end if any check failed.
--
--   lua5.4 -e 'package.path="/work/main/lua/?.lua;"..package.path' tests/lua/test_cycles.lua [REFDIR]
--
-- REFDIR holds the reference CSVs (time_s,speed_kmh); default /work/shared/cycles.  Reading
-- them needs io; without io, or without the files, those checks print "skipped: ...".
-- Expected values come from hand derivations from the regulation tables (written out below)
-- and from the reference files, never from the module itself.

local cycles = require "airhybrid.cycles"

local REF_DIR = (type(arg) == "table" and arg[1]) or "/work/shared/cycles"

local n_ok, n_fail, n_skip = 0, 0, 0

local function check(name, cond, detail)
    if cond then
        n_ok = n_ok + 1
        print("ok    " .. name)
    else
        n_fail = n_fail + 1
        print("FAIL  " .. name .. (detail and (": " .. tostring(detail)) or ""))
    end
end

local function skip(name, why)
    n_skip = n_skip + 1
    print("skip  " .. name .. ": " .. why)
end

local function near(a, b, tol) return type(a) == "number" and math.abs(a - b) <= tol end

-- Expects fn() to raise an error containing `fragment` (plain text).  Also checks that the
-- error position is the caller's (this file), not the module's: builders use error(msg, 2).
local function check_error(name, fragment, fn)
    local ok, msg = pcall(fn)
    if ok then
        check("error: " .. name, false, "no error raised")
        return
    end
    msg = tostring(msg)
    local has = msg:find(fragment, 1, true) ~= nil
    local in_module = msg:find("airhybrid[/\\]cycles%.lua:%d+:") ~= nil
    check("error: " .. name, has and not in_module,
        (not has and ("message lacks \"" .. fragment .. "\": " .. msg))
        or ("position points into the module: " .. msg))
end

local KMH = 3.6

local function trapz(t, v)
    local d = 0
    for i = 2, #t do d = d + 0.5 * (v[i] + v[i - 1]) * (t[i] - t[i - 1]) end
    return d
end

-- Reads a time_s,speed_kmh CSV.  Returns times, speeds (km/h) or nil, reason.
local function read_csv(path)
    local io = rawget(_G, "io") -- nil in the sandbox, where reading the global raises
    if type(io) ~= "table" or type(io.open) ~= "function" then
        -- in the program's sandbox: its own CSV reader, confined to the data directories
        local ok, airhybrid = pcall(require, "airhybrid")
        if not ok or not airhybrid.cycles.csv then return nil, "io is unavailable" end
        local ok2, c = pcall(airhybrid.cycles.csv, path)
        if not ok2 then return nil, c end
        local kmh = {}
        for i, x in ipairs(c.speed) do kmh[i] = x * 3.6 end
        return c.time, kmh
    end
    local f = io.open(path, "r")
    if not f then return nil, "cannot open" end
    local t, v = {}, {}
    local header = true
    for line in f:lines() do
        if header then
            header = false
        elseif line:match("%S") then
            local a, b = line:match("^%s*([^,]+),([^,]+)%s*$")
            t[#t + 1], v[#v + 1] = tonumber(a), tonumber(b)
        end
    end
    f:close()
    return t, v
end

-- Compares a built cycle with a reference CSV, speed within tol km/h, times exact.
local function compare_with_reference(label, c, file, tol)
    local path = REF_DIR .. "/" .. file
    local rt, rv = read_csv(path)
    if not rt then
        skip(label .. " equals " .. file, "skipped: reference cycles not found at " .. path)
        return
    end
    local same_n = #rt == #c.time
    local worst, worst_i, bad_t = 0, nil, nil
    for i = 1, math.min(#rt, #c.time) do
        if c.time[i] ~= rt[i] and bad_t == nil then bad_t = i end
        local d = math.abs(c.speed[i] * KMH - rv[i])
        if d > worst then worst, worst_i = d, i end
    end
    check(label .. ": " .. #c.time .. " samples, as " .. file .. " (" .. #rt .. ")", same_n)
    check(label .. ": times equal " .. file .. " point for point", bad_t == nil,
        bad_t and ("first difference at index " .. bad_t))
    check(string.format("%s: speeds equal %s within %.3g km/h (max diff %.3g km/h)", label, file,
        tol, worst), worst <= tol, worst_i and ("at t = " .. tostring(rt[worst_i])))
    -- the reference's own trapezoidal distance, an independent figure
    local dref = trapz(rt, rv) / KMH
    local dc = cycles.stats(c).distance
    check(string.format("%s: distance %.3f m matches %s's %.3f m (within 0.05 m)", label, dc,
        file, dref), near(dc, dref, 0.05))
end

---------------------------------------------------------------------------------------------
-- Regulation cycles
---------------------------------------------------------------------------------------------

-- ECE-15 distance by hand, in km/h * s, one trapezoid per moving operation of R83 Annex 4a
-- Table 1 (op: area):
--  2: 15*4/2 = 30        3: 15*8 = 120          4: (15+10)/2*2 = 25     5: 10*3/2 = 15
--  7: 15*5/2 = 37.5      8: 15*2 = 30           9: (15+32)/2*5 = 117.5 10: 32*24 = 768
-- 11: (32+10)/2*8 = 168 12: 15                 14: 37.5               15: 30
-- 16: (15+35)/2*9 = 225 17: 35*2 = 70          18: (35+50)/2*8 = 340  19: 50*12 = 600
-- 20: (50+35)/2*8 = 340 21: 35*13 = 455        22: (35+32)/2*2 = 67   23: (32+10)/2*7 = 147
-- 24: 15
local ECE_AREAS = { 30, 120, 25, 15, 37.5, 30, 117.5, 768, 168, 15, 37.5, 30, 225, 70, 340,
    600, 340, 455, 67, 147, 15 }
-- EUDC, R83 Annex 4a Table 2:
--  2: 37.5  3: 30  4: 225  5: 70  6: 340  7: 50*2 = 100  8: (50+70)/2*13 = 780  9: 70*50 = 3500
-- 10: (70+50)/2*8 = 480  11: 50*69 = 3450  12: 780  13: 3500  14: (70+100)/2*35 = 2975
-- 15: 100*30 = 3000  16: (100+120)/2*20 = 2200  17: 120*10 = 1200  18: (120+80)/2*16 = 1600
-- 19: (80+50)/2*8 = 520  20: 50*10/2 = 250
local EUDC_AREAS = { 37.5, 30, 225, 70, 340, 100, 780, 3500, 480, 3450, 780, 3500, 2975, 3000,
    2200, 1200, 1600, 520, 250 }
local function sum(a) local s = 0 for i = 1, #a do s = s + a[i] end return s end
local ECE_DIST = sum(ECE_AREAS) / KMH     -- 3652.5 / 3.6 = 1014.583 m
local EUDC_DIST = sum(EUDC_AREAS) / KMH   -- 25037.5 / 3.6 = 6954.861 m

check("hand sums: ECE-15 3652.5 km/h*s, EUDC 25037.5 km/h*s",
    sum(ECE_AREAS) == 3652.5 and sum(EUDC_AREAS) == 25037.5)

local ece, eudc, nedc = cycles.ece15(), cycles.eudc(), cycles.nedc()
local se, su, sn = cycles.stats(ece), cycles.stats(eudc), cycles.stats(nedc)

check("ece15 name", ece.name == "ECE-15", ece.name)
check("eudc name", eudc.name == "EUDC", eudc.name)
check("nedc name", nedc.name == "NEDC", nedc.name)

check(string.format("ECE-15 distance %.4f m = 3652.5/3.6 = 1014.5833 m", se.distance),
    near(se.distance, ECE_DIST, 1e-9) and near(se.distance, 1014.58, 0.005))
check("ECE-15 duration 195 s, t = 0..195", se.duration == 195 and ece.time[1] == 0 and ece.time[#ece.time] == 195)
check("ECE-15 idle time 60 s (ops 1, 6, 13, 25: 11+21+21+7)", near(se.idle_time, 60, 1e-12), se.idle_time)
check("ECE-15 3 stops", se.stops == 3, se.stops)
check("ECE-15 max speed 50 km/h", near(se.max_speed * KMH, 50, 1e-12))
check("ECE-15 mean speed 18.731 km/h", near(se.mean_speed * KMH, 18.731, 0.0005), se.mean_speed * KMH)
-- spot values straight from the table
check("ECE-15 v(15 s) = 15 km/h (end of op 2)", near(ece.speed[16] * KMH, 15, 1e-12))
check("ECE-15 v(13 s) = 7.5 km/h (mid op 2)", near(ece.speed[14] * KMH, 7.5, 1e-12))
check("ECE-15 v(177 s) = 33.5 km/h (mid op 22, gear change 35 -> 32)", near(ece.speed[178] * KMH, 33.5, 1e-12))
check("ECE-15 v(178 s) = 32 km/h (start of op 23)", near(ece.speed[179] * KMH, 32, 1e-12))
check("ECE-15 v(181 s) = 32 - 22*3/7 km/h (op 23)", near(ece.speed[182] * KMH, 32 - 22 * 3 / 7, 1e-12))

check(string.format("EUDC distance %.4f m = 25037.5/3.6 = 6954.8611 m", su.distance),
    near(su.distance, EUDC_DIST, 1e-9))
check("EUDC duration 400 s", su.duration == 400 and eudc.time[1] == 0)
check("EUDC idle time 40 s", near(su.idle_time, 40, 1e-12), su.idle_time)
check("EUDC max speed 120 km/h", near(su.max_speed * KMH, 120, 1e-12))
check("EUDC max decel 50 km/h in 10 s = 1.3889 m/s^2 (op 20)", near(su.max_decel, 50 / KMH / 10, 1e-12))

check(string.format("NEDC distance %.3f m = 11013.2 m +- 0.5", sn.distance), near(sn.distance, 11013.2, 0.5))
check("NEDC distance = 4 x ECE-15 + EUDC by hand (11013.194 m)", near(sn.distance, 4 * ECE_DIST + EUDC_DIST, 1e-6))
check("NEDC duration 1180 s, t = 0..1180", sn.duration == 1180 and nedc.time[1] == 0 and nedc.time[#nedc.time] == 1180)
check("NEDC 1181 samples at whole seconds", (function()
    if #nedc.time ~= 1181 then return false end
    for i = 1, #nedc.time do if nedc.time[i] ~= i - 1 then return false end end
    return true
end)())
check("NEDC idle time 280 s", near(sn.idle_time, 280, 1e-9), sn.idle_time)
check("NEDC 13 stops (3 per ECE-15, 1 in the EUDC)", sn.stops == 13, sn.stops)
check("NEDC mean speed 33.60 km/h", near(sn.mean_speed * KMH, 33.600, 0.0005), sn.mean_speed * KMH)
check("NEDC v(780 + 336 s) = 120 km/h (EUDC op 16 end)", near(nedc.speed[1117] * KMH, 120, 1e-12))
check("NEDC has no grade", nedc.grade == nil)
check("regulation builders return fresh tables", cycles.nedc().speed ~= nedc.speed and cycles.ece15().time ~= ece.time)

compare_with_reference("NEDC", nedc, "nedc.csv", 0.001)
compare_with_reference("ECE-15", ece, "ece15.csv", 0.001)
compare_with_reference("EUDC", eudc, "eudc.csv", 0.001)
compare_with_reference("NEDC (constructed reference)", nedc, "nedc_constructed.csv", 1e-9)

---------------------------------------------------------------------------------------------
-- operations
---------------------------------------------------------------------------------------------
do
    -- fractional durations: boundaries at 0.5, 2.75, 3.75, 4.0
    local c = cycles.operations({ { "idle", 0.5 }, { "accel", 9, 2.25 }, { "cruise", 1 }, { "decel", 0, 0.25 } },
        { name = "frac" })
    local want_t = { 0, 0.5, 1, 2, 2.75, 3, 3.75, 4 }
    -- accel 0 -> 9 km/h over 0.5..2.75 s: 4 km/h per s
    local want_v = { 0, 0, 2, 6, 9, 9, 9, 0 }
    local ok = #c.time == #want_t
    for i = 1, #want_t do
        ok = ok and near(c.time[i], want_t[i], 1e-12) and near(c.speed[i] * KMH, want_v[i], 1e-12)
    end
    check("operations: fractional durations sampled at whole seconds and at boundaries", ok)
    check("operations: name from opts", c.name == "frac")
    check("operations: default name", cycles.operations({ { "idle", 3 } }).name == "operations")

    local pos = cycles.operations({ { "idle", 2 }, { "accel", 36, 5 }, { "cruise", 3 }, { "decel", 0, 4 } })
    local named = cycles.operations({ { op = "idle", duration = 2 }, { op = "accel", to_kmh = 36, duration = 5 },
        { op = "cruise", duration = 3 }, { op = "decel", to_kmh = 0, duration = 4 } })
    local same = #pos.time == #named.time and #pos.time == 15
    for i = 1, #pos.time do same = same and pos.time[i] == named.time[i] and pos.speed[i] == named.speed[i] end
    check("operations: named-field form equals positional form (15 samples, t = 0..14)", same)
    check("operations: 36 km/h = 10 m/s exactly at end of accel", pos.speed[8] == 10)
    check("operations: distance 2-7-3-4 trapezoid = 25+30+20 = 75 m", near(cycles.stats(pos).distance, 75, 1e-12))

    local s = cycles.operations({ { "cruise", 2 }, { "decel", 0, 2 } }, { start_kmh = 18 })
    check("operations: start_kmh 18 km/h = 5 m/s, 5 samples", s.speed[1] == 5 and #s.time == 5 and s.speed[5] == 0)
end

---------------------------------------------------------------------------------------------
-- points
---------------------------------------------------------------------------------------------
do
    local p = cycles.points({ { 0, 0 }, { 10, 36 }, { 20, 36 } }, { unit = "kmh", name = "p" })
    check("points: km/h converted (36 km/h = 10 m/s)", p.speed[2] == 10 and p.speed[3] == 10 and p.name == "p")
    local m = cycles.points({ { 5, 0 }, { 6, 100 } }, { unit = "mph" })
    check("points: mph converted (100 mph = 44.704 m/s), user times kept", near(m.speed[2], 44.704, 1e-12)
        and m.time[1] == 5 and m.name == "points")
    local d = cycles.points({ { 0, 1 }, { 2, 3 } })
    check("points: default unit m/s, no grade", d.speed[1] == 1 and d.speed[2] == 3 and d.grade == nil)
    local g = cycles.points({ { 0, 1, 0.02 }, { 2, 3, -0.01 } })
    check("points: third element is the grade", g.grade and g.grade[1] == 0.02 and g.grade[2] == -0.01)
end

---------------------------------------------------------------------------------------------
-- concat, rep
---------------------------------------------------------------------------------------------
do
    local c = cycles.concat(ece, eudc)
    check("concat: ECE-15 + EUDC lasts 195 + 400 = 595 s", cycles.stats(c).duration == 595)
    check("concat: 196 + 401 - 1 = 596 samples (shared boundary kept once)", #c.time == 596)
    check("concat: EUDC shifted by 195 s", c.time[197] == 196 and c.time[596] == 595)
    check("concat: distance adds", near(cycles.stats(c).distance, ECE_DIST + EUDC_DIST, 1e-6))
    check("concat: name joins the parts", c.name == "ECE-15 + EUDC", c.name)
    check("concat: inputs unchanged and not aliased", #ece.time == 196 and c.time ~= ece.time)

    local a = cycles.points({ { 10, 0 }, { 20, 5 } })
    local b = cycles.points({ { 3, 5, 0.1 }, { 7, 0, 0.1 } })
    local ab = cycles.concat(a, b)
    check("concat: first part keeps its times; next starts where it ends (10, 20, 24)",
        #ab.time == 3 and ab.time[1] == 10 and ab.time[2] == 20 and ab.time[3] == 24)
    check("concat: grade filled with 0 for parts without one", ab.grade and ab.grade[1] == 0 and ab.grade[3] == 0.1)

    local r = cycles.rep(ece, 4)
    check("rep: 4 x ECE-15 lasts 780 s with 781 samples", cycles.stats(r).duration == 780 and #r.time == 781)
    local same = true
    for i = 1, 781 do same = same and r.time[i] == nedc.time[i] and r.speed[i] == nedc.speed[i] end
    check("rep: 4 x ECE-15 equals the first 780 s of the NEDC", same)
    check("rep: name", r.name == "ECE-15 x4", r.name)
    check("rep: n = 1 is a copy", #cycles.rep(ece, 1).time == 196 and cycles.rep(ece, 1).time ~= ece.time)
    check("rep: 3 x EUDC lasts 1200 s", cycles.stats(cycles.rep(eudc, 3)).duration == 1200)
end

---------------------------------------------------------------------------------------------
-- fn
---------------------------------------------------------------------------------------------
do
    local f = cycles.fn(function(t) return 2 * t end, { duration = 4 })
    check("fn: default step 1 s, t = 0..4", #f.time == 5 and f.time[5] == 4 and f.speed[5] == 8 and f.name == "fn")
    local h = cycles.fn(function(t) return 1 + t, 0.03 end, { duration = 1.25, step = 0.5, name = "ramp" })
    check("fn: step 0.5 over 1.25 s gives 0, 0.5, 1, 1.25", #h.time == 4 and h.time[3] == 1 and h.time[4] == 1.25)
    check("fn: grade returned as second value", h.grade and #h.grade == 4 and h.grade[4] == 0.03)
    check("fn: name from opts", h.name == "ramp")
    local s = cycles.fn(function(t) return 10 * math.sin(math.pi * t / 100) ^ 2 end, { duration = 100, step = 0.1 })
    -- integral of 10 sin^2(pi t/100) over 0..100 = 500 m; trapezoid error is tiny for this step
    check("fn: sin^2 cycle distance 500 m", near(cycles.stats(s).distance, 500, 1e-6), cycles.stats(s).distance)
end

---------------------------------------------------------------------------------------------
-- microtrips
---------------------------------------------------------------------------------------------
do
    local v, a, d, tc, ts, n = 10, 1.3, 2.5, 7.3, 5, 3
    local m = cycles.microtrips({ cruise_speed = v, accel = a, decel = d, cruise_time = tc, stop_time = ts, count = n })
    local st = cycles.stats(m)
    local trip = v * v / (2 * a) + v * tc + v * v / (2 * d)  -- closed form, m
    check(string.format("microtrips: distance = %d x (v^2/2a + v tc + v^2/2d) = %.6f m", n, n * trip),
        near(st.distance, n * trip, 1e-9), st.distance)
    local dur = ts + n * (v / a + tc + v / d) + (n - 1) * ts
    check("microtrips: duration lead + n trips + (n-1) stops", near(st.duration, dur, 1e-9), st.duration)
    check("microtrips: idle time lead + (n-1) stops = 15 s", near(st.idle_time, ts * n, 1e-9), st.idle_time)
    check("microtrips: 3 stops", st.stops == n)
    check("microtrips: name", m.name == "microtrips")
    -- every interval has slope exactly a, 0 or -d
    local exact = true
    for i = 2, #m.time do
        local s = (m.speed[i] - m.speed[i - 1]) / (m.time[i] - m.time[i - 1])
        if not (near(s, a, 1e-12) or s == 0 or near(s, -d, 1e-12)) then exact = false end
    end
    check("microtrips: every interval's acceleration is exactly accel, 0 or -decel", exact)
    check("microtrips: max accel = 1.3, max decel = 2.5 m/s^2",
        near(st.max_accel, a, 1e-12) and near(st.max_decel, d, 1e-12))
    -- the corner at the end of the first acceleration, t = 5 + 10/1.3, is a sample
    local corner = false
    for i = 1, #m.time do
        if near(m.time[i], ts + v / a, 1e-12) and m.speed[i] == v then corner = true end
    end
    check("microtrips: corner point t = 5 + 10/1.3 s at cruise speed is a sample", corner)
    local whole = true
    for s = 0, math.floor(dur) do
        local found = false
        for i = 1, #m.time do if m.time[i] == s then found = true break end end
        whole = whole and found
    end
    check("microtrips: whole seconds are samples too", whole)

    local one = cycles.microtrips({ cruise_speed = 15 })
    local s1 = cycles.stats(one)
    -- defaults: accel 1, decel 1, cruise 10 s, stop 10 s, 10 trips, lead 10 s
    check("microtrips: defaults, 10 trips of 112.5 + 150 + 112.5 m",
        near(s1.distance, 10 * 375, 1e-9) and s1.stops == 10)
    check("microtrips: defaults, duration 10 x (10 + 15 + 10 + 15) = 500 s", near(s1.duration, 500, 1e-9), s1.duration)
    local l = cycles.microtrips({ cruise_speed = 5, count = 2, lead_idle = 0, stop_time = 3, final_idle = 4,
        cruise_time = 0 })
    local sl = cycles.stats(l)
    check("microtrips: lead_idle 0 starts moving at t = 0, final_idle adds 4 s",
        l.speed[2] > 0 and near(sl.duration, 2 * 10 + 3 + 4, 1e-9) and near(sl.idle_time, 7, 1e-9))
end

---------------------------------------------------------------------------------------------
-- stats
---------------------------------------------------------------------------------------------
do
    local c = cycles.points({ { 0, 0 }, { 10, 10 }, { 20, 10 }, { 25, 0 }, { 30, 0 }, { 32, 0 } })
    local s = cycles.stats(c)
    check("stats: distance 50 + 100 + 25 = 175 m", near(s.distance, 175, 1e-12))
    check("stats: duration 32 s, mean 175/32 m/s", s.duration == 32 and near(s.mean_speed, 175 / 32, 1e-12))
    check("stats: idle 7 s, moving 25 s, 1 stop", s.idle_time == 7 and s.moving_time == 25 and s.stops == 1)
    check("stats: max speed 10, max accel 1, max decel 2", s.max_speed == 10 and s.max_accel == 1 and s.max_decel == 2)
    local s2 = cycles.stats(cycles.points({ { 0, 0.05 }, { 5, 0.05 }, { 6, 3 } }), { stop_speed = 0.1 })
    check("stats: stop_speed threshold counts creeping as idle", s2.idle_time == 5)
end

---------------------------------------------------------------------------------------------
-- validation errors
---------------------------------------------------------------------------------------------
check_error("points time not increasing",
    "points[3]: time 5 is not after the previous time 5 (time must increase strictly)",
    function() return cycles.points({ { 0, 0 }, { 5, 1 }, { 5, 2 } }) end)
check_error("points decreasing time", "points[2]: time 3 is not after the previous time 4",
    function() return cycles.points({ { 4, 0 }, { 3, 1 } }) end)
check_error("points too few", "at least 2 points", function() return cycles.points({ { 0, 0 } }) end)
check_error("points not a list", "expected a list of {t, v} pairs", function() return cycles.points(5) end)
check_error("points element not a table", "points[2]: expected a {t, v} pair",
    function() return cycles.points({ { 0, 0 }, 7 }) end)
check_error("points time not a number", "points[2]: time is a string, expected a number",
    function() return cycles.points({ { 0, 0 }, { "1", 0 } }) end)
check_error("points speed missing", "points[2]: speed is missing",
    function() return cycles.points({ { 0, 0 }, { 1 } }) end)
check_error("points speed not finite", "points[2]: speed inf is not finite",
    function() return cycles.points({ { 0, 0 }, { 1, math.huge } }) end)
check_error("points time nan", "points[1]: time nan is not finite",
    function() return cycles.points({ { 0 / 0, 0 }, { 1, 0 } }) end)
check_error("points negative speed", "points[2]: speed -1 is negative (speed must be >= 0)",
    function() return cycles.points({ { 0, 0 }, { 1, -1 } }) end)
check_error("points unknown unit", "unknown unit \"km/h\" (allowed: mps, kmh, mph)",
    function() return cycles.points({ { 0, 0 }, { 1, 1 } }, { unit = "km/h" }) end)
check_error("points grade on some points only", "points[2]: has a grade but points[1] does not",
    function() return cycles.points({ { 0, 0 }, { 1, 1, 0.1 } }) end)
check_error("points grade missing later", "points[2]: grade is missing",
    function() return cycles.points({ { 0, 0, 0.1 }, { 1, 1 } }) end)
check_error("points opts not a table", "points: options must be a table",
    function() return cycles.points({ { 0, 0 }, { 1, 1 } }, "kmh") end)

check_error("operations unknown op", "operations[2]: unknown operation \"brake\" (allowed: idle, accel, cruise, decel)",
    function() return cycles.operations({ { "idle", 1 }, { "brake", 0, 2 } }) end)
check_error("operations op not a string", "unknown operation 5 (allowed: idle, accel, cruise, decel)",
    function() return cycles.operations({ { 5, 1 } }) end)
check_error("operations zero duration", "operations[1] (idle): duration 0 must be > 0 (s)",
    function() return cycles.operations({ { "idle", 0 } }) end)
check_error("operations negative duration", "operations[2] (cruise): duration -3 must be > 0",
    function() return cycles.operations({ { "accel", 10, 2 }, { "cruise", -3 } }) end)
check_error("operations missing duration", "operations[1] (accel): duration is missing",
    function() return cycles.operations({ { "accel", 15 } }) end)
check_error("operations infinite duration", "duration inf is not finite",
    function() return cycles.operations({ { "idle", math.huge } }) end)
check_error("operations accel not increasing",
    "operations[3] (accel): to_kmh 10 does not increase the speed 15 km/h (accel must increase speed",
    function() return cycles.operations({ { "idle", 1 }, { "accel", 15, 4 }, { "accel", 10, 2 } }) end)
check_error("operations decel not decreasing",
    "operations[2] (decel): to_kmh 20 does not decrease the speed 15 km/h (decel must decrease speed",
    function() return cycles.operations({ { "accel", 15, 4 }, { "decel", 20, 2 } }) end)
check_error("operations decel from standstill", "(decel): to_kmh 0 does not decrease the speed 0 km/h",
    function() return cycles.operations({ { "decel", 0, 2 } }) end)
check_error("operations negative target", "operations[2] (decel): to_kmh -5 is negative",
    function() return cycles.operations({ { "accel", 15, 4 }, { "decel", -5, 2 } }) end)
check_error("operations missing to_kmh (named)", "operations[1] (accel): to_kmh is missing",
    function() return cycles.operations({ { op = "accel", duration = 4 } }) end)
check_error("operations idle while moving", "operations[2] (idle): the vehicle is moving at 15 km/h",
    function() return cycles.operations({ { "accel", 15, 4 }, { "idle", 2 } }) end)
check_error("operations empty list", "needs at least 1 operation", function() return cycles.operations({}) end)
check_error("operations element not a table", "operations[1]: expected a table",
    function() return cycles.operations({ "idle" }) end)

check_error("concat speed jump", "concat: argument 2 starts at 1 m/s but argument 1 ends at 0 m/s",
    function() return cycles.concat(ece, cycles.points({ { 0, 1 }, { 1, 1 } })) end)
check_error("concat not a cycle", "concat: argument 2 is a number", function() return cycles.concat(ece, 3) end)
check_error("concat bad cycle", "concat: argument 1: time[2] 0 is not after time[1] 0",
    function() return cycles.concat({ name = "x", time = { 0, 0 }, speed = { 0, 0 } }) end)
check_error("concat length mismatch", "time has 2 samples but speed has 1",
    function() return cycles.concat({ time = { 0, 1 }, speed = { 0 } }) end)
check_error("rep count 0", "rep: count must be >= 1, got 0", function() return cycles.rep(ece, 0) end)
check_error("rep count fractional", "rep: count must be a whole number, got 1.5",
    function() return cycles.rep(ece, 1.5) end)
check_error("rep not a cycle", "rep: cycle is a string", function() return cycles.rep("NEDC", 2) end)

check_error("fn negative speed", "fn: f(3) returned speed -1 m/s (speed must be >= 0)",
    function() return cycles.fn(function(t) return t < 3 and 1 or -1 end, { duration = 5 }) end)
check_error("fn nothing returned", "fn: f(0) returned nothing, expected a speed in m/s",
    function() return cycles.fn(function() end, { duration = 5 }) end)
check_error("fn string returned", "fn: f(2) returned a string",
    function() return cycles.fn(function(t) return t < 2 and 1 or "fast" end, { duration = 5 }) end)
check_error("fn not finite", "fn: f(0.5) returned speed inf, which is not finite",
    function() return cycles.fn(function(t) return t >= 0.5 and math.huge or 1 end, { duration = 1, step = 0.5 }) end)
check_error("fn nan", "returned speed nan",
    function() return cycles.fn(function() return 0 / 0 end, { duration = 1 }) end)
check_error("fn missing duration", "fn: opts.duration is required (s)",
    function() return cycles.fn(function() return 0 end) end)
check_error("fn bad step", "fn: step 0 must be > 0 (s)",
    function() return cycles.fn(function() return 0 end, { duration = 1, step = 0 }) end)
check_error("fn not a function", "fn: expected a function", function() return cycles.fn(5, { duration = 1 }) end)
check_error("fn grade inconsistent", "fn: f(1) returned a grade but f(0) did not",
    function() return cycles.fn(function(t) if t > 0 then return 1, 0.1 end return 1 end, { duration = 2 }) end)
check_error("fn grade not a number", "fn: f(1) grade is a string",
    function() return cycles.fn(function(t) return 1, t > 0 and "steep" or 0 end, { duration = 2 }) end)
do  -- an error inside the user's own function passes through unchanged
    local ok, msg = pcall(cycles.fn, function() error("my bug", 0) end, { duration = 1 })
    check("fn: an error raised by f itself passes through", not ok and msg == "my bug", msg)
end

check_error("microtrips no options", "microtrips: expected an options table", function() return cycles.microtrips() end)
check_error("microtrips missing cruise_speed", "microtrips: cruise_speed is required (m/s)",
    function() return cycles.microtrips({ accel = 1 }) end)
check_error("microtrips zero cruise_speed", "microtrips: cruise_speed 0 must be > 0 (m/s)",
    function() return cycles.microtrips({ cruise_speed = 0 }) end)
check_error("microtrips negative decel", "microtrips: decel -2 is negative (give the braking rate as a positive number",
    function() return cycles.microtrips({ cruise_speed = 10, decel = -2 }) end)
check_error("microtrips zero accel", "microtrips: accel 0 must be > 0 (m/s^2)",
    function() return cycles.microtrips({ cruise_speed = 10, accel = 0 }) end)
check_error("microtrips negative cruise_time", "microtrips: cruise_time -1 is negative",
    function() return cycles.microtrips({ cruise_speed = 10, cruise_time = -1 }) end)
check_error("microtrips bad count", "microtrips: count must be a whole number >= 1, got 2.5",
    function() return cycles.microtrips({ cruise_speed = 10, count = 2.5 }) end)
check_error("microtrips string stop_time", "microtrips: stop_time is a string",
    function() return cycles.microtrips({ cruise_speed = 10, stop_time = "10" }) end)

check_error("stats bad cycle", "stats: cycle: speed[2] -1 is negative",
    function() return cycles.stats({ time = { 0, 1 }, speed = { 0, -1 } }) end)
check_error("validate too short", "needs at least 2 samples",
    function() return cycles.validate({ time = { 0 }, speed = { 0 } }) end)
check_error("validate grade length", "grade has 1",
    function() return cycles.validate({ time = { 0, 1 }, speed = { 0, 0 }, grade = { 0 } }) end)
check("validate returns a good cycle unchanged", cycles.validate(nedc) == nedc)
-- the check's fast pass hands the first sample it does not pass to the described checks: each
-- kind of bad sample, past the first ones, gets the message of its field and index
local function long_cycle(edit)
    local c = { time = {}, speed = {}, grade = {} }
    for i = 1, 10 do c.time[i], c.speed[i], c.grade[i] = i - 1.0, 1.0, 0.0 end
    edit(c)
    return c
end
check_error("validate nan time", "cycle: time[5] nan is not finite",
    function() return cycles.validate(long_cycle(function(c) c.time[5] = 0 / 0 end)) end)
check_error("validate inf speed", "cycle: speed[7] inf is not finite",
    function() return cycles.validate(long_cycle(function(c) c.speed[7] = math.huge end)) end)
check_error("validate negative last speed", "cycle: speed[10] -0.5 is negative",
    function() return cycles.validate(long_cycle(function(c) c.speed[10] = -0.5 end)) end)
check_error("validate string grade", "cycle: grade[3] is a string, expected a number",
    function() return cycles.validate(long_cycle(function(c) c.grade[3] = "x" end)) end)
check_error("validate time not increasing at the end", "cycle: time[10] 8 is not after time[9] 8",
    function() return cycles.validate(long_cycle(function(c) c.time[10] = 8.0 end)) end)
check_error("validate first of two problems", "cycle: speed[4] -1 is negative",
    function() return cycles.validate(long_cycle(function(c) c.speed[4] = -1; c.time[8] = 0 end)) end)

---------------------------------------------------------------------------------------------
print(string.format("%d passed, %d failed, %d skipped", n_ok, n_fail, n_skip))
if n_fail > 0 then error(n_fail .. " check(s) failed", 0) end
