-- A consumption no car has (issue 13 item 7): the conventional car idles 1000 s, then drives
-- 10 m (0 -> 1 -> 0 m/s over 20 s, linear between the samples: 20 x 1 / 2 = 10 m).  Idling
-- pays at least the friction at 800 rpm through an indicated efficiency of at most 48 %
-- (eq 51: FMEP 0.94 bar x 2 L x 800/120 s^-1 = 1.25 kW, scenarios/paper_hybrid.lua): 2.61 kW
-- for 1000 s = 2.61 MJ, 61.4 g of fuel at 42.5 MJ/kg, 0.0825 L at 745 kg/m^3, over 10 m:
-- 825 L/100 km at least, eight times the 100 L/100 km every command warns above.
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return {
    name = "idling",
    engine = P.conventional_engine(),
    vehicle = P.vehicle(),
    cycle = { time = { 0, 1000, 1010, 1020 }, speed = { 0, 0, 1, 0 } },
    strategy = airhybrid.strategies.paper_conventional(),
    dt = 0.1,
    expect = {
        distance_m = { 10, abs = 0.05 },             -- the trace's, followed within 2 km/h
        fuel_consumption_l_per_100km = { min = 800 }, -- the friction bound above
    },
}
