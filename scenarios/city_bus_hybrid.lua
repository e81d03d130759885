-- The 12 t city bus of city_bus_conventional.lua with the charging valve and a 150 L tank,
-- driven by the paper's hybrid rules (_city_bus.lua).  Stop-and-go at 12 t is where the
-- paper expects regenerative braking to matter (section 5.3).
local bus = dofile("_city_bus.lua")

return {
    name = "city_bus_hybrid",
    description = "12 t city bus, 8.9 L hybrid pneumatic-combustion engine, 150 L tank, 20 stops",
    engine = bus.engine(true),
    tank = bus.tank(),
    vehicle = bus.vehicle(),
    driveline = bus.driveline,
    cycle = bus.cycle(),
    strategy = bus.hybrid_strategy(),
    dt = 0.1,
    expect = {
        max_speed_error_mps = { max = 2 / 3.6 },   -- 100 kW asked, ~190 kW at hand
        trace_miss_steps = 0,
        distance_m = { cycle = "distance_m", rel = 1e-3 },
        energy_balance_residual = { 0, abs = 1e-6 },
        wheel_positive_energy_J = { cycle = "traction_energy_J", rel = 0.02 },
        charge_balance = { min = -0.01, max = 0.01 }, -- SAE J1711
        -- p_i .. p_i 10^1.4, plus one step of pump work heating the tank (paper_hybrid.lua,
        -- scaled: 8.9 L / 2 L x 62 kPa x 50 L / 150 L at the 2200 rpm governor: 51 kPa)
        tank_min_pressure_Pa = { min = 0.1e6 },
        tank_max_pressure_Pa = { max = 2.5119e6 + 51e3 },
        -- engine off through the 400 s at rest (less one 0.1 s step of rounding)
        time_in_mode_s = { off = { cycle = "idle_time_s", difference = { min = -0.1 } } },
        -- Braking from 8 m/s at 1.0 m/s^2 asks 12 t x 1.0 = 12 kN, of which rolling and air
        -- take 0.9 kN: 384 kJ - 26 kJ - 3 kJ = 355 kJ per stop at the wheels, 7.1 MJ over 20.
        -- The motored engine's friction (eq 51, ~1 bar x 8.9 L / 4 pi = 72 N m) and the
        -- driveline (15 %) take about a third; the pump gets the rest (~4.7 MJ).  Bound: half.
        recovered_braking_energy_J = { min = 3.5e6 },
        -- The conventional bus idles 400 s at 600 rpm against eq 51's friction, 0.90 bar x
        -- 8.9 L x 600/120 s^-1 = 4.0 kW, paid at <= 48 % indicated efficiency: >= 3.3 MJ of
        -- fuel the hybrid, engine off at rest, does not burn.
        { compare = "city_bus_conventional.lua", field = "fuel_energy_J",
          difference = { max = -3.3e6 } },
    },
}
