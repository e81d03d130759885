-- The airhybrid module's helpers at the Lua boundary (issues 10, 12, 13): the C edit distance,
-- one_of, the list of shipped strategies, the engine model's speed range, corrected fuel.
local airhybrid = require "airhybrid"

-- the C side's distance: case ignored, a transposition counts one, long names are far
assert(airhybrid.edit_distance("tank_pressur", "tank_pressure") == 1)
assert(airhybrid.edit_distance("Conventional", "conventional") == 0)
assert(airhybrid.edit_distance("gaer", "gear") == 1)
assert(airhybrid.edit_distance(("x"):rep(70), "x") == math.huge)

-- one_of: the value back, or the allowed values and the nearest one
assert(airhybrid.one_of("t", "k", "b", { "a", "b" }) == "b")
local ok, e = pcall(function() airhybrid.one_of("paper_hybrid", "braking", "frction", { "decel", "friction" }) end)
local want = 'paper_hybrid: braking = "frction" is not allowed: "decel" or "friction" '
    .. '(did you mean "friction"?)'
assert(not ok and e:find(want, 1, true), e)
ok, e = pcall(airhybrid.strategies.paper_hybrid, { launch = "now" })
assert(not ok and e:find('launch = "now" is not allowed: "until_empty" or "until_combustion_speed"', 1, true), e)

-- pairs lists every shipped strategy, in name order, before any was used
local names = {}
for k, f in pairs(airhybrid.strategies) do
    assert(type(f) == "function", k)
    names[#names + 1] = k
end
local list = table.concat(names, ",")
assert(list:find("ecms,paper_conventional,paper_hybrid", 1, true), list)

-- the engine model refuses speeds outside 0 .. max_speed, naming the range (issue 12 item 10)
local P = airhybrid.presets
local m = airhybrid.engine_model(P.engine())
local wmax = 6000 * airhybrid.RPM
local lo, why = m:envelope("conventional", 1e300)
assert(lo == nil and why:find("outside the engine's range: 0 to 628.3", 1, true), why)
lo, why = m:solve("motor", -1, 2e6, 300, 10)
assert(lo == nil and why:find("engine speed -1", 1, true), why)
ok, e = pcall(m.friction, m, -1e300)
assert(not ok and e:find("outside the engine's range", 1, true), e)
assert(m:friction(wmax) > 0 and m:envelope("conventional", wmax))

-- airhybrid.run gives the corrected fuel as the CLI's JSON does (issue 13 item 5)
local t, v = {}, {}
for i = 0, 40 do t[#t + 1] = i; v[#v + 1] = (i < 10 and i or i > 30 and 40 - i or 10) * 0.5 end
local sum = airhybrid.run {
    engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
    cycle = { time = t, speed = v },
    strategy = function() return "conventional", 1 end,
}
assert(type(sum.corrected_fuel_energy_J) == "number" and sum.corrected_fuel_energy_J > 0)
print("ok")
