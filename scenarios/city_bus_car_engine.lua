-- The 12 t bus of city_bus_conventional.lua with the paper's 2 L car engine (Table I), to
-- show that a bus needs a much larger engine: the run completes but falls behind the trace.
local bus = dofile("_city_bus.lua")

return {
    name = "city_bus_car_engine",
    description = "12 t city bus with the paper's 2 L conventional engine: cannot follow",
    engine = bus.engine(false, 2.0e-3),
    vehicle = bus.vehicle(),
    driveline = bus.driveline,
    cycle = bus.cycle(),
    strategy = bus.conventional_strategy(),
    dt = 0.1,
    -- it is meant to fall behind: no warning, and `airhybrid test` does not fail it for that
    expect_trace_misses = true,
    expect = {
        -- 100 kW are needed at the end of each acceleration (city_bus_conventional.lua); the
        -- 2 L engine, governed at 2200 rpm, gives about 14 bar x 2 L / 4 pi = 223 N m, at most
        -- 51 kW.  So it must fall behind the trace, by more than R83's 2 km/h.
        trace_miss_steps = { min = 1 },
        max_speed_error_mps = { min = 2 / 3.6 },
        -- ...and still close its energy balance.
        energy_balance_residual = { 0, abs = 1e-6 },
    },
}
