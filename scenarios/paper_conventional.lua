-- The paper's conventional car over the NEDC (section 5.2, Table IV): the 2 L engine of
-- Table I without the charging valve, the vehicle of Table III, the paper's gear and clutch
-- rules, idling at every stop.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

return {
    name = "paper_conventional",
    description = "Conventional 2 L engine, 800 kg car, NEDC (Table IV)",
    engine = P.conventional_engine(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = airhybrid.strategies.paper_conventional(),
    dt = 0.1,

    -- `airhybrid test` checks these (docs/scenarios.md).  Each bound is derived from the
    -- regulation trace, Tables I-III and the paper's rules, never from this program's output.
    expect = {
        -- R83's tables integrate to 4 x 3652.5/3.6 + 25037.5/3.6 = 11013.19 m (SOURCES.md:
        -- 11.0132 km); a car that follows the trace covers exactly that.
        distance_m = { 11013.19, abs = 1 },
        -- R83 Annex 4a lets the driver deviate +-2 km/h from the trace.
        max_speed_error_mps = { max = 2 / 3.6 },
        -- The hardest point is the end of EUDC op 16, 0.28 m/s^2 at 120 km/h: 800 x 0.28 +
        -- 67.7 (eq 57) + 461 N (eq 58) = 753 N at 33.3 m/s = 25.1 kW, 31.4 kW at the crank
        -- (eta_d 0.8); the 2 L engine gives about 2 x 37 = 74 kW at 3200 rpm (ideal dual cycle
        -- at wide-open throttle, ~15 bar IMEP minus 1.6 bar FMEP).  It never falls behind.
        trace_miss_steps = 0,
        -- Every joule is booked (sim.h), so the balance closes to round-off.
        energy_balance_residual = { 0, abs = 1e-6 },
        -- Positive traction work of the Table III car over the trace, eqs 55, 57 and 58
        -- integrated independently from nedc.csv (2000 sub-steps per second): 3.0526 MJ.
        -- 2 % leaves room for the 0.1 s step of the driver.
        wheel_positive_energy_J = { 3.0526e6, rel = 0.02 },
        time_in_mode_s = {
            -- The engine idles whenever the car stands (section 4.2): at least the cycle's
            -- 280 s at rest (SOURCES.md; -0.1 s: one time step of rounding).
            -- (The paper counts 373.8 s of idling in Figure 8, the clutch-disengaged
            -- decelerations included; this model idles 309 s.)
            idle = { cycle = "idle_time_s", difference = { min = -0.1 } },
            -- No charging valve: none of the pneumatic modes can run.
            motor = 0, pump = 0, supercharge = 0, undercharge = 0,
        },
        recovered_braking_energy_J = 0,
        -- The last EUDC deceleration (50 -> 0 km/h at 1.39 m/s^2) asks 1112 - 68 - 80 = 964 N
        -- of braking at the wheels; the motored engine in 3rd gear (2360 rpm) gives about
        -- 21 N m of friction (eq 51, FMEP 1.34 bar) + 16 N m of pumping with the throttle
        -- closed, x 17.8 /m / 0.8 = 820 N.  So the friction brakes must act at least once, as
        -- the paper says (Figure 8: once).  (Table IV's 0.92 kJ of braking is far below this
        -- model's; docs/validation.md.)
        brake_events = { min = 1 },
    },
}
