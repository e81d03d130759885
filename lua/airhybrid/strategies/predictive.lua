-- A predictive variant of the paper's hybrid rules (docs/scripting.md, section 5, "A worked
-- predictive strategy"): the rules of paper_hybrid.lua, except that where they would burn fuel
-- (conventional or undercharge) while driving, the tank's air is spent in motor mode instead
-- when the trace ahead holds a deceleration that will refill it by pumping (rule 3).  The
-- look-ahead is s:preview over `horizon` seconds; the prediction is the kinetic energy the car
-- will give up before the lowest speed ahead, 1/2 m (v^2 - v_min^2), what the pump can take
-- back at the wheels.
-- Parameters: `horizon` (s, 10), `recover_J` (J, 30e3: the air is spent when at least this
-- much kinetic energy is predicted to come back; 0 spends it whenever the rules would burn
-- fuel), and every paper_hybrid parameter.
-- Logged signals: `recoverable_J` (the prediction) and `spent` (1 where the air was spent in
-- place of the rules' mode, else 0).
local airhybrid = require "airhybrid"

return function(p)
    p = p or {}
    local horizon = p.horizon or 10
    local recover_J = p.recover_J or 30e3
    if type(horizon) ~= "number" or not (horizon >= 0 and horizon <= 600) then
        error(("predictive: horizon = %s is not allowed: a number of seconds from 0 to 600 is")
            :format(tostring(horizon)), 2)
    end
    if type(recover_J) ~= "number" or not (recover_J >= 0 and recover_J < math.huge) then
        error(("predictive: recover_J = %s is not allowed: a finite energy >= 0 J is")
            :format(tostring(recover_J)), 2)
    end
    local rules = {}
    for k, v in pairs(p) do
        if k ~= "horizon" and k ~= "recover_J" then rules[k] = v end
    end
    local inner = airhybrid.strategies.paper_hybrid(rules)
    local inner_step = inner.step
    local mass
    local log = { recoverable_J = 0, spent = 0 } -- reused: the program copies the values
    return {
        name = "predictive",
        braking = inner.braking,
        step = function(s)
            mass = mass or s.mass
            local mode, g, opts = inner_step(s)
            local _, v = s:preview(horizon)
            local vmin, v0 = s.speed, s.speed
            for i = 1, #v do
                if v[i] < vmin then vmin = v[i] end
            end
            local recoverable = 0.5 * mass * (v0 * v0 - vmin * vmin)
            local spend = (mode == "conventional" or mode == "undercharge") and s.force > 0
                and recoverable >= recover_J and s.tank_pressure > 1.05 * s.tank_min_pressure
            log.recoverable_J = recoverable
            log.spent = spend and 1 or 0
            local d = { mode = mode, gear = g, log = log }
            if opts then
                for k, x in pairs(opts) do d[k] = x end
            end
            if spend then -- the motor, or the rules' fuel where it cannot drive the car
                d.mode, d.fallback = "motor", "conventional"
            end
            return d
        end,
    }
end
