-- The look-ahead a strategy gets (issue 13 item 2; docs/scripting.md, "Look-ahead"):
--   * init's third argument and s.cycle are the resolved cycle, sample for sample the arrays the
--     scenario built, whatever form the scenario wrote it in (a table, an `fn` cycle, a name);
--   * s:preview(h) on a ramp of known slope: times and speeds in closed form, clamped at the
--     cycle's end, and equal to the target speeds the strategy sees in the steps that follow;
--   * s:preview(h, step_s) on its own grid, ending at the horizon or the cycle's end;
--   * both are read-only, refuse bad arguments by name, and a preview kept past its run raises;
--   * the scenario's own `cycle` field as the strategy reads it stays what the scenario wrote.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

local n_ok, n_fail = 0, 0
local function check(name, cond, detail)
    if cond then
        n_ok = n_ok + 1
        print("ok    " .. name)
    else
        n_fail = n_fail + 1
        print("FAIL  " .. name .. (detail ~= nil and (": " .. tostring(detail)) or ""))
    end
end
local function raises(name, fn, want)
    local ok, e = pcall(fn)
    check(name, not ok and tostring(e):find(want, 1, true) ~= nil, ok and "no error" or e)
end

local function scenario(cycle, strategy, dt)
    return {
        engine = P.conventional_engine(), vehicle = P.vehicle(), cycle = cycle, dt = dt or 0.5,
        strategy = strategy,
    }
end

-- 1. The ramp v = t (m/s) for 10 s, then 10 m/s to t = 20 s: the speed at any time is known.
local ramp = airhybrid.cycles.points({ { 0, 0 }, { 10, 10 }, { 20, 10 } }, { unit = "mps" })
local seen = { target = {} }
local kept
local r = airhybrid.run(scenario(ramp, {
    init = function(_, sc, cycle)
        seen.init_n, seen.init_sc = cycle.n, sc.cycle
        seen.arrays = { cycle.time[1], cycle.time[2], cycle.time[3], cycle.speed[2], #cycle.speed }
        seen.grade, seen.has_grade, seen.duration = cycle.grade[3], cycle.has_grade, cycle.duration
        seen.past_end = cycle.speed[4]
        seen.at = { cycle:speed_at(2.5), cycle:speed_at(15), cycle:speed_at(-1), cycle:speed_at(99) }
    end,
    step = function(s)
        kept = s
        seen.target[s.step] = s.target_speed
        if s.step == 0 then seen.p0 = { s:preview(3) } end
        if s.step == 4 then seen.p4 = { s:preview(0) } end
        if s.step == 37 then
            seen.p37 = { s:preview(3) }
            seen.q37 = { s:preview(3, 0.4) }
            seen.same_cycle = rawequal(s.cycle, s.cycle) and s.cycle.n
        end
        if s.step == 10 then
            seen.p10 = { s:preview(6) }
            seen.q10 = { s:preview(4, 1.5) }
        end
        return "conventional", 1
    end,
}))
check("the run completes over the ramp (distance 50 + 100 m)", math.abs(r.distance_m - 150) < 1,
    r.distance_m)
check("init's cycle has the scenario's 3 samples", seen.init_n == 3, seen.init_n)
check("init's cycle arrays are the scenario's", seen.arrays[1] == 0 and seen.arrays[2] == 10
    and seen.arrays[3] == 20 and seen.arrays[4] == 10 and seen.arrays[5] == 3,
    table.concat(seen.arrays, " "))
check("a flat cycle has grade 0 and has_grade false", seen.grade == 0 and seen.has_grade == false)
check("duration 20 s; past the last sample is nil", seen.duration == 20 and seen.past_end == nil)
check("speed_at interpolates and holds the ends", seen.at[1] == 2.5 and seen.at[2] == 10
    and seen.at[3] == 0 and seen.at[4] == 10, table.concat(seen.at, " "))
check("the scenario's own cycle field is still the table it wrote", seen.init_sc == ramp)

-- at step 0 (t = 0, dt = 0.5) the ends of steps 0..6: t = 0.5 .. 3.5, v = t on the ramp
local t0, v0, g0 = seen.p0[1], seen.p0[2], seen.p0[3]
local ok0 = #t0 == 7 and #v0 == 7 and #g0 == 7
for i = 1, #t0 do ok0 = ok0 and t0[i] == 0.5 * i and v0[i] == 0.5 * i and g0[i] == 0 end
check("preview(3) at t = 0: 7 points t = v = 0.5 .. 3.5 s", ok0, table.concat(t0, " "))
-- each preview point is the target speed the strategy sees in that later step
local ok1 = true
for i = 1, #seen.p10[2] do ok1 = ok1 and seen.p10[2][i] == seen.target[10 + i - 1] end
check("preview(6) at step 10 equals s.target_speed of steps 10..22", ok1 and #seen.p10[2] == 13,
    #seen.p10[2])
check("preview(0) is the step's end alone (= s.target_speed)", #seen.p4[1] == 1
    and seen.p4[1][1] == 2.5 and seen.p4[2][1] == seen.target[4])
-- at step 37 (t = 18.5) the horizon 21.5 s passes the end at 20 s: clamped to 19, 19.5, 20
local t37 = seen.p37[1]
check("preview clamps at the cycle's end", #t37 == 3 and t37[1] == 19 and t37[3] == 20,
    table.concat(t37, " "))
local q37 = seen.q37[1]
check("preview(3, 0.4) at t = 18.5: 19, 19.4, 19.8, then the end 20", #q37 == 4 and q37[1] == 19
    and math.abs(q37[3] - 19.8) < 1e-12 and q37[4] == 20, table.concat(q37, " "))
-- step 10 ends at 5.5: 5.5, 7, 8.5, then the horizon's end 9.5 (v = t on the ramp)
local q10t, q10v = seen.q10[1], seen.q10[2]
check("preview(4, 1.5) ends at the horizon: 5.5, 7, 8.5, 9.5", #q10t == 4 and q10t[2] == 7
    and q10t[4] == 9.5 and q10v[4] == 9.5, table.concat(q10t, " "))
check("s.cycle is one object with the run's samples", seen.same_cycle == 3)

-- 2. Read-only, validated, bounded to its run.
raises("a preview kept past its run raises", function() return kept:preview(1) end,
    "s:preview is available only inside a strategy call of its own run")
raises("the cycle's arrays are read-only", function() kept.cycle.speed[1] = 3 end,
    "the cycle is read-only: the strategy assigned to [1]")
raises("the cycle is read-only", function() kept.cycle.speed = {} end,
    "the cycle is read-only: the strategy assigned to [\"speed\"]")
raises("a misspelt cycle field is refused", function() return kept.cycle.sped end,
    "the cycle has no field \"sped\"; its fields are: time, speed, grade")
raises("s.cycle is read-only through the state", function() kept.cycle = nil end,
    "the strategy's state is read-only: it assigned to s[\"cycle\"]")
raises("a fractional index is refused", function() return kept.cycle.time[1.5] end,
    "cycle.time[1.5]: the index must be a whole number from 1 to 3")
check("the cycle stays readable after its run", kept.cycle.speed[2] == 10)
local function refused(arg_fn, want)
    local ok, e = pcall(airhybrid.run, scenario(ramp, function(s)
        arg_fn(s)
        return "conventional", 1
    end))
    return not ok and tostring(e):find(want, 1, true) ~= nil, e
end
check("a negative horizon is refused", refused(function(s) s:preview(-1) end,
    "s:preview(horizon_s): horizon_s = -1 is not allowed: a finite number of seconds >= 0 is"))
check("a dot call is refused with the hint", refused(function(s) s.preview(5) end,
    "s:preview is a method: call it with a colon, s:preview(horizon_s), not s.preview(...)"))
check("a zero step is refused", refused(function(s) s:preview(1, 0) end,
    "step_s = 0 is not allowed: a finite number of seconds > 0 is"))
check("NaN is refused", refused(function(s) s:preview(0 / 0) end, "horizon_s = "))
check("too many points (20 s at 0.1 ms) are refused", refused(function(s) s:preview(1e9, 1e-4) end,
    "points are more than the 100000 one preview may return"))

-- 3. An `fn` cycle and a CSV name are resolved the same way: the strategy sees arrays.
local fn_seen = {}
airhybrid.run(scenario({ fn = function(t) return t < 5 and t or 5 end, duration = 10 }, {
    init = function(_, _, cycle) fn_seen.n, fn_seen.v = cycle.n, cycle.speed[cycle.n] end,
    step = function(s)
        if s.step == 0 then fn_seen.p = { s:preview(1) } end
        return "conventional", 1
    end,
}, 0.5))
check("an fn cycle arrives as arrays (sampled at dt: 21 samples, ending at 5 m/s)",
    fn_seen.n == 21 and fn_seen.v == 5, tostring(fn_seen.n) .. " " .. tostring(fn_seen.v))
check("and previews like a table", #fn_seen.p[1] == 3 and fn_seen.p[2][3] == 1.5)

-- the shipped NEDC by name: the regulation's 1180 s and 120 km/h, from the strategy's view
local nedc_seen = {}
airhybrid.run(scenario("nedc", {
    init = function(_, _, cycle)
        local vmax = 0
        for i = 1, #cycle.speed do vmax = math.max(vmax, cycle.speed[i]) end
        nedc_seen.duration, nedc_seen.vmax = cycle.duration, vmax
    end,
    step = function() return "conventional", 1 end,
}, 0.1))
check("cycle = \"nedc\": duration 1180 s, top speed 120 km/h (UNECE R83)",
    nedc_seen.duration == 1180 and math.abs(nedc_seen.vmax * 3.6 - 120) < 1e-9,
    tostring(nedc_seen.duration) .. " " .. tostring(nedc_seen.vmax))

print(string.format("%d passed, %d failed", n_ok, n_fail))
if n_fail > 0 then error(n_fail .. " check(s) failed") end
