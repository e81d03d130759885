-- A 12 t city bus with an 8.9 L natural-gas engine over 20 bus stops (_city_bus.lua says
-- where every number comes from): the conventional twin of city_bus_hybrid.lua.
local bus = dofile("_city_bus.lua")

return {
    name = "city_bus_conventional",
    description = "12 t city bus, 8.9 L conventional engine, 20 stops",
    engine = bus.engine(false),
    vehicle = bus.vehicle(),
    driveline = bus.driveline,
    cycle = bus.cycle(),
    strategy = bus.conventional_strategy(),
    dt = 0.1,
    expect = {
        -- The hardest point is the end of each acceleration: 12 t x 0.8 m/s^2 + 12 t x 9.81 x
        -- 0.007 + 0.5 x 1.293 x 7.5 x 0.6 x 8^2 = 9600 + 824 + 186 = 10.6 kN at 8 m/s =
        -- 84.9 kW, 100 kW at the crank.  The 8.9 L engine at full load: about 14 bar BMEP x
        -- 8.9 L / 4 pi = 990 N m, 190 kW at 1800 rpm.  It follows within R83's 2 km/h.
        max_speed_error_mps = { max = 2 / 3.6 },
        trace_miss_steps = 0,
        distance_m = { cycle = "distance_m", rel = 1e-3 },
        energy_balance_residual = { 0, abs = 1e-6 },
        -- The traction work equals the cycle's positive traction energy for this vehicle
        -- (eqs 55, 57, 58 over the trace, ah_trace_stats: per stop 0.38 MJ of kinetic energy,
        -- 33 kJ of rolling while accelerating and 162 kJ while cruising, x 20 = 11.6 MJ).
        wheel_positive_energy_J = { cycle = "traction_energy_J", rel = 0.02 },
        -- idles at every stop: the cycle's 400 s at rest
        time_in_mode_s = { idle = { cycle = "idle_time_s", difference = { min = -0.1 } } },
    },
}
