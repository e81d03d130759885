-- The paper's hybrid pneumatic-combustion car over the NEDC (section 5.3, Table V): the same
-- engine with the charging valve and the 50 L tank of Table II at 2 MPa, the paper's hybrid
-- rules of section 4.2, "pump when braking" read as every deceleration.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

return {
    name = "paper_hybrid",
    description = "Hybrid pneumatic-combustion 2 L engine, 50 L tank, NEDC (Table V)",
    engine = P.engine(),
    tank = P.tank(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = airhybrid.strategies.paper_hybrid { braking = "decel" },
    dt = 0.1,

    -- `airhybrid test` checks these (docs/scenarios.md); the derivations are those of
    -- paper_conventional.lua where the same bound appears.
    expect = {
        distance_m = { 11013.19, abs = 1 },            -- the NEDC's length
        max_speed_error_mps = { max = 2 / 3.6 },       -- R83: +-2 km/h
        trace_miss_steps = 0,                          -- 31 kW needed, ~74 kW at hand
        energy_balance_residual = { 0, abs = 1e-6 },   -- every joule booked
        wheel_positive_energy_J = { 3.0526e6, rel = 0.02 }, -- the same trace, the same car
        -- SAE J1711: charge-sustaining when the tank's net energy change is within 1 % of the
        -- fuel energy (the paper, Figure 10: "the final tank pressure is the same as the
        -- initial pressure").
        charge_balance = { min = -0.01, max = 0.01 },
        -- The tank stays between the intake pressure p_i = 0.1 MPa (below it the motor mode
        -- has nothing to expand) and the ceiling the pump fills it to, p_max = p_i
        -- (V_M/V_m)^gamma = 0.1 MPa x 10^1.4 = 2.5119 MPa, plus what one step can add past it:
        -- the rules refuse the pump from a full tank (next entry), and above p_max the pump
        -- can raise the pressure only by heating the tank's air (the charging valve throttling
        -- it back and forth), by at most one step of its largest work: the whole charge
        -- compressed to 2.5 MPa each revolution, 2.57 g x 1005 J/(kg K) x (752 - 300) K =
        -- 1.17 kJ, at 4000 rpm for 0.1 s = 7.8 kJ, dp = (gamma - 1) dU / V = 62 kPa.
        -- (The strategy's own "empty" mark, tank.min_pressure = 0.2 MPa, is overshot by up to
        -- one step of motor flow: docs/scenarios.md, "What the suite found".)
        tank_min_pressure_Pa = { min = 0.1e6 },
        tank_max_pressure_Pa = { max = 2.5119e6 + 62e3 },
        { name = "never pumps from a full tank", each = (function()
            local p_before = 2e6 -- Pa, tank.pressure at the start
            return function(row)
                local ok = row.mode ~= "pump" or p_before < 2.5119e6
                p_before = row.tank_pressure_Pa
                return ok, string.format("pumping from %.4g MPa", p_before * 1e-6)
            end
        end)() },
        time_in_mode_s = {
            -- the engine is stopped at every standstill (section 2.1; Figure 11's plateaus):
            -- the cycle's 280 s at rest, less one 0.1 s step of rounding
            off = { cycle = "idle_time_s", difference = { min = -0.1 } },
            -- the only idling left is declutched, below the 1000 rpm clutch-slip speed in
            -- first gear (1000 rpm x 0.282 m / 13.45 = 2.196 m/s) at the end of each
            -- deceleration to rest: 30.04 s over the NEDC's 13 stops, from the trace
            idle = { max = 30.1 },
            -- Figure 9: "supercharged mode is never necessary" (31 kW asked, ~74 kW at hand)
            supercharge = 0,
        },
        -- The paper's claim: fuel -15 % (Tables IV, V: 26.4 -> 22.4 MJ, ratio 0.85).  The
        -- bound physics gives: the conventional car burns at least 0.73 MJ idling through the
        -- 280 s at rest (eq 51 at 800 rpm: FMEP 0.94 bar x 2 L x 800/120 s^-1 = 1.25 kW,
        -- paid through an indicated efficiency of at most eta_c (1 - 10^-0.4) = 48 %), and the
        -- hybrid's engine is off then.  (This model saves 9.5 %, ratio 0.905: the gap is
        -- discussed in docs/validation.md.)
        { compare = "paper_conventional.lua", field = "fuel_energy_J",
          difference = { max = -0.73e6 } },
        -- Pump mode at every deceleration recovers braking energy: at least Table V's 0.46 kJ
        -- (this model recovers far more: docs/validation.md).
        recovered_braking_energy_J = { min = 0.46e3 },
        -- The same as off >= 280 s, step by step: standing still (at the start and end of the
        -- step) the engine is off, never idling.
        { name = "engine off whenever the car stands still", each = (function()
            local was_still = true -- the cycle starts at rest
            return function(row)
                local still = row.speed_mps == 0 and row.target_speed_mps == 0
                local ok = not (still and was_still) or row.mode == "off"
                was_still = still
                return ok, "mode " .. row.mode
            end
        end)() },
    },
}
