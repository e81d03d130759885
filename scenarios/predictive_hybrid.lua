-- The worked predictive strategy of docs/scripting.md (section 5): the paper's hybrid car and
-- rules over the NEDC, except that the tank's air is spent in motor mode where the rules would
-- burn fuel while a deceleration within the 10 s look-ahead will refill it
-- (lua/airhybrid/strategies/predictive.lua).  Tuned from the command line:
--   airhybrid run scenarios/predictive_hybrid.lua --set strategy.recover_J=60e3
--   airhybrid run scenarios/predictive_hybrid.lua --set strategy.horizon=20
local airhybrid = require "airhybrid"
local P = airhybrid.presets

local MASS = P.vehicle().mass -- kg
local HORIZON = 10            -- s, the strategy's default
local DT = 0.1                -- s

return {
    name = "predictive_hybrid",
    description = "Paper hybrid car, NEDC, air spent ahead of predicted decelerations",
    engine = P.engine(),
    tank = P.tank(),
    vehicle = P.vehicle(),
    cycle = airhybrid.cycles.nedc(),
    strategy = airhybrid.strategies.predictive { braking = "decel" },
    dt = DT,

    -- The derivations are those of paper_hybrid.lua where the same bound appears.
    expect = {
        distance_m = { 11013.19, abs = 1 },            -- the NEDC's length
        max_speed_error_mps = { max = 2 / 3.6 },       -- R83: +-2 km/h (the fallback drives)
        energy_balance_residual = { 0, abs = 1e-6 },   -- every joule booked
        -- SAE J1711 charge-sustaining (1 % of the fuel energy), so the fuel compares with
        -- paper_hybrid's without a correction
        charge_balance = { min = -0.01, max = 0.01 },
        -- the tank between p_i = 0.1 MPa and p_i (V_M/V_m)^gamma = 2.5119 MPa, plus one step of
        -- pump work heating it past that (62 kPa, paper_hybrid.lua)
        tank_min_pressure_Pa = { min = 0.1e6 },
        tank_max_pressure_Pa = { max = 2.5119e6 + 62e3 },
        -- the logged prediction, recomputed from the rows: at each step, 1/2 m (v^2 - v_min^2)
        -- with v the speed at the step's start (the previous row's) and v_min the least of v
        -- and the target speeds of the rows within the horizon (s:preview's points are those
        -- rows' times); `spent` only where a deceleration that large is ahead
        { name = "recoverable_J is the kinetic energy down to the lowest speed ahead",
          check = function(series)
            local t, v, tgt, rec, spent = series.time_s, series.speed_mps, series.target_speed_mps,
                series.recoverable_J, series.spent
            local first = t[1] == 0 and 2 or 1 -- a row of the initial state has no decision
            local worst = 0
            for i = first, #t do
                local v0 = i > 1 and v[i - 1] or 0
                local vmin = v0
                local j = i
                while j <= #t and t[j] <= t[i] + HORIZON + 1e-9 do
                    if tgt[j] < vmin then vmin = tgt[j] end
                    j = j + 1
                end
                local want = 0.5 * MASS * (v0 * v0 - vmin * vmin)
                local err = math.abs(rec[i] - want)
                if err > worst then worst = err end
                if spent[i] == 1 and rec[i] < 30e3 then
                    return false, string.format("spent at t = %.1f s with %.0f J ahead", t[i], rec[i]),
                        ">= 30 kJ ahead wherever the air is spent"
                end
            end
            return worst <= 1e-6 * 0.5 * MASS * (120 / 3.6) ^ 2, string.format("largest error %.3g J", worst),
                "within 1e-6 of the kinetic energy at 120 km/h"
        end },
        -- the engine is stopped at every standstill (section 2.1), as in paper_hybrid
        time_in_mode_s = { off = { cycle = "idle_time_s", difference = { min = -0.1 } } },
    },
}
