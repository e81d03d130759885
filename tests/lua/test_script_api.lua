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

-- ... by the same procedure as the CLI (docs/model.md, "Corrected fuel"): a run that is not
-- charge-sustaining is rerun from 0.1 MPa above and below its initial pressure, halfway to a
-- tank limit nearer than that, and the fuel is fitted by least squares on the tank's energy
-- change and read at zero.  At 0.25 MPa with the preset's 0.2 MPa floor the lower rerun starts
-- at 0.225 MPa, not 0.15 (the floor the Lua path once ignored: its fit then differed).
local function hybrid(p)
    local tank = P.tank()
    tank.pressure = p
    return {
        engine = P.engine(), tank = tank, vehicle = P.vehicle(),
        cycle = airhybrid.cycles.nedc(),
        strategy = airhybrid.strategies.paper_hybrid { braking = "decel" },
    }
end
local low = airhybrid.run(hybrid(0.25e6))
assert(low.charge_sustaining == false, "the case needs a run that is not charge-sustaining")
local N, F = {}, {}
for _, p in ipairs { 0.25e6, 0.35e6, 0.225e6 } do
    local r = airhybrid.run(hybrid(p), { correct = false })
    N[#N + 1], F[#F + 1] = r.tank_energy_change_J, r.fuel_energy_J
end
local mn, mf = (N[1] + N[2] + N[3]) / 3, (F[1] + F[2] + F[3]) / 3
local sxx, sxy = 0, 0
for i = 1, 3 do sxx, sxy = sxx + (N[i] - mn) ^ 2, sxy + (N[i] - mn) * (F[i] - mf) end
local want_c = mf - sxy / sxx * mn
assert(math.abs(low.corrected_fuel_energy_J - want_c) <= 1e-9 * want_c,
    ("corrected %.9g, the hand fit %.9g"):format(low.corrected_fuel_energy_J, want_c))
-- a charge-sustaining run is its own corrected fuel, with or without the reruns
local own = airhybrid.run(hybrid(2e6), { correct = false })
assert(own.charge_sustaining and own.corrected_fuel_energy_J == own.fuel_energy_J)
print("ok")
