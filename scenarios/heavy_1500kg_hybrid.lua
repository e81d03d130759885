-- The paper's hybrid car made heavier, 1500 kg, everything else of paper_hybrid.lua kept.
-- Section 5.3: "A heavier vehicle should allow more energy to be recovered."
local s = dofile("paper_hybrid.lua")
s.name = "heavy_1500kg_hybrid"
s.description = "Hybrid pneumatic-combustion 2 L engine, 50 L tank, 1500 kg car, NEDC"
s.vehicle.mass = 1500 -- kg

s.expect = {
    max_speed_error_mps = { max = 2 / 3.6 },          -- 42 kW asked, ~74 kW at hand
    trace_miss_steps = 0,
    distance_m = { 11013.19, abs = 1 },
    energy_balance_residual = { 0, abs = 1e-6 },
    wheel_positive_energy_J = { 4.4649e6, rel = 0.02 }, -- heavy_1500kg_conventional.lua
    charge_balance = { min = -0.01, max = 0.01 },       -- SAE J1711
    tank_min_pressure_Pa = { min = 0.1e6 },
    -- p_max = 2.5119 MPa plus at most one step of pump work heating the tank
    -- (paper_hybrid.lua: 62 kPa)
    tank_max_pressure_Pa = { max = 2.5119e6 + 62e3 },
    time_in_mode_s = { off = { cycle = "idle_time_s", difference = { min = -0.1 } } },
    -- The braking asked at the wheels over the NEDC (the negative part of eqs 55, 57, 58 over
    -- nedc.csv) grows from 0.649 MJ at 800 kg to 1.409 MJ at 1500 kg, x 2.17, while what the
    -- engine's own friction and the driveline take while pumping does not grow with the mass:
    -- the pump's share grows more than the demand.  Bound at x 1.5, well inside that.
    { compare = "paper_hybrid.lua", field = "recovered_braking_energy_J", ratio = { min = 1.5 } },
    -- idle-fuel floor of paper_hybrid.lua (the same engine, the same 280 s at rest)
    { compare = "heavy_1500kg_conventional.lua", field = "fuel_energy_J",
      difference = { max = -0.73e6 } },
}
return s
