-- The paper's conventional car made heavier, 1500 kg (a family car) with everything else of
-- Table III kept, so that the mass alone changes: the twin of heavy_1500kg_hybrid.lua.
local s = dofile("paper_conventional.lua")
s.name = "heavy_1500kg_conventional"
s.description = "Conventional 2 L engine, 1500 kg car, NEDC"
s.vehicle.mass = 1500 -- kg

s.expect = {
    -- The hardest point (EUDC op 16 end): 1500 x 0.28 + 1500 x 9.81 x 0.00863 + 461 = 1008 N at
    -- 33.3 m/s = 33.6 kW, 42 kW at the crank; the 2 L gives ~74 kW there.  It follows.
    max_speed_error_mps = { max = 2 / 3.6 },
    trace_miss_steps = 0,
    distance_m = { 11013.19, abs = 1 },
    energy_balance_residual = { 0, abs = 1e-6 },
    -- positive traction work of a 1500 kg Table III car over nedc.csv (eqs 55, 57, 58,
    -- integrated independently): 4.4649 MJ
    wheel_positive_energy_J = { 4.4649e6, rel = 0.02 },
    time_in_mode_s = { idle = { cycle = "idle_time_s", difference = { min = -0.1 } } },
    -- The braking asked at the wheels grows from 0.649 to 1.409 MJ (the negative part of the
    -- same integral) while the engine's motoring torque does not change: the friction brakes
    -- take more than in the 800 kg car.
    { compare = "paper_conventional.lua", field = "brake_energy_J", ratio = { min = 1 } },
}
return s
