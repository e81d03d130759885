-- Logged signals from Lua (issue 13 item 3; docs/scripting.md, "Logged signals"):
--   * airhybrid.run's result has summary.signals: time_s (the step ends) and one array per name,
--     the values the strategy logged, NaN where a step logged none;
--   * a strategy that logs nothing has no `signals` and the same summary as before;
--   * the positional form's options table takes `log` too;
--   * refusals from Lua name the field (the exact messages are in tests/bad/cases/log_*.lua).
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

local function scenario(strategy)
    return {
        engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(), dt = 0.5,
        cycle = { time = { 0, 10, 20, 30 }, speed = { 0, 5, 5, 0 } }, strategy = strategy,
    }
end

-- the demand the strategy saw, logged; and the step's end, to check the time convention
local seen = {}
local r = airhybrid.run(scenario(function(s)
    seen[s.step + 1] = s.power
    local log = { demand_W = s.power, t_end = s.t + s.dt }
    if s.step % 3 ~= 1 then log.odd = s.step end
    return "conventional", 1, { log = log }
end), { correct = false })
local sig = r.signals
check("the summary has signals", type(sig) == "table")
check("60 steps of 0.5 s over the 30 s cycle", #sig.time_s == 60 and #sig.demand_W == 60, #sig.time_s)
local ok_t, ok_d, ok_o = true, true, true
for i = 1, #sig.time_s do
    ok_t = ok_t and sig.time_s[i] == sig.t_end[i] and math.abs(sig.time_s[i] - 0.5 * i) < 1e-12
    ok_d = ok_d and sig.demand_W[i] == seen[i]
    local k = i - 1
    if k % 3 ~= 1 then ok_o = ok_o and sig.odd[i] == k else ok_o = ok_o and sig.odd[i] ~= sig.odd[i] end
end
check("time_s is each step's end, s.t + s.dt (0.5 i s)", ok_t)
check("the values are what the strategy logged", ok_d)
check("a step that logged no value has NaN", ok_o)

local plain = airhybrid.run(scenario(function() return "conventional", 1 end), { correct = false })
check("a strategy that logs nothing has no signals", plain.signals == nil)
local same = true
for k, v in pairs(plain) do
    if type(v) == "number" and k ~= "signals" then same = same and (r[k] == v or (v ~= v and r[k] ~= r[k])) end
end
check("logging changes no summary field", same)

local ok, e = pcall(airhybrid.run, scenario(function()
    return { mode = "conventional", gear = 1, log = { speed_mps = 1 } }
end))
check("a built-in column's name is refused from Lua too", not ok
    and tostring(e):find("the decision's log.speed_mps is not allowed", 1, true), e)

print(string.format("%d passed, %d failed", n_ok, n_fail))
if n_fail > 0 then error(n_fail .. " check(s) failed") end
