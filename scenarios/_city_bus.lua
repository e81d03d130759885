-- A 12 t city bus for the bus scenarios (a helper: the leading '_' keeps `airhybrid test` from
-- loading it as a scenario).  Returns functions that build fresh tables.  Where the numbers
-- come from:
--   vehicle  12 000 kg, a 12 m low-floor city bus in service; frontal area 2.55 m wide x 3.0 m
--            high less the rounded corners = 7.5 m^2; C_x 0.6 (city buses are blunt, 0.5-0.8);
--            k_r 0.007 (truck tyres on asphalt, 0.006-0.008); 275/70 R22.5 tyres, r_w =
--            22.5 in / 2 + 0.70 x 275 mm = 478 mm; a six-speed bus automatic, 3.36 1.91 1.42
--            1.00 0.72 0.62, times a 5.74 rear axle; eta_d 0.85.
--   engine   a stoichiometric spark-ignition natural-gas engine of 8.9 L (the size of the
--            Cummins Westport ISL G city-bus engine), throttle-controlled like the paper's,
--            with the paper's compression ratio 10 and Table I's thermodynamics; natural gas
--            LHV 47.1 MJ/kg and stoichiometric air-fuel ratio 17.2 (methane: 50.0 and 17.2);
--            600 rpm idle, 2200 rpm governed.
--   tank     150 L: between the strategy's 0.2 MPa "empty" mark and the 2.51 MPa ceiling it
--            holds (2.51 - 0.2) MPa x 0.15 m^3 / (gamma - 1) = 0.87 MJ, more than twice the
--            bus's kinetic energy at 28.8 km/h (0.5 x 12 t x 8^2 = 0.38 MJ): one stop fits.
--   cycle    20 stops 232 m apart: 20 s at each stop, 0.8 m/s^2 to 8 m/s (28.8 km/h), 20 s
--            at 8 m/s, 1.0 m/s^2 to rest (cycles.microtrips); every corner on a whole second,
--            so the 0.1 s step lands on them; 1160 s, 4.64 km, 400 s at rest.
--   rules    the paper's (section 4.2) with the shift speeds moved to the bus engine's range,
--            900 and 1800 rpm, and the clutch slipping below 700 rpm.
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local RPM = airhybrid.RPM

local M = {}

function M.vehicle()
    return {
        mass = 12000, rolling_coefficient = 0.007, frontal_area = 7.5, drag_coefficient = 0.6,
        air_density = 1.293, wheel_radius = 0.478, driveline_efficiency = 0.85, gravity = 9.81,
        gear_ratios = { 3.36 * 5.74, 1.91 * 5.74, 1.42 * 5.74, 1.00 * 5.74, 0.72 * 5.74,
                        0.62 * 5.74 },
    }
end

-- hybrid: with the charging valve; displacement in m^3 (default 8.9 L)
function M.engine(hybrid, displacement)
    local e = hybrid and P.engine() or P.conventional_engine()
    e.displacement = displacement or 8.9e-3
    e.lhv = 47.1e6
    e.afr_stoich, e.afr_rich = 17.2, 17.2
    e.idle_speed = 600 * RPM
    e.max_speed = 2200 * RPM
    return e
end

function M.tank()
    local t = P.tank()
    t.volume = 0.15
    return t
end

function M.cycle()
    return airhybrid.cycles.microtrips {
        name = "bus stop-and-go", cruise_speed = 8.0, accel = 0.8, decel = 1.0,
        cruise_time = 20, stop_time = 20, count = 20,
    }
end

M.driveline = { clutch_slip_speed = 700 * RPM }

function M.conventional_strategy()
    return airhybrid.strategies.paper_conventional {
        downshift_speed = 900 * RPM, upshift_speed = 1800 * RPM,
    }
end

function M.hybrid_strategy()
    return airhybrid.strategies.paper_hybrid {
        braking = "decel", downshift_speed = 900 * RPM, upshift_speed = 1800 * RPM,
    }
end

return M
