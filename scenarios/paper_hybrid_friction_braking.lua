-- The paper's hybrid with the other reading of "in braking situations, switch to pneumatic
-- pump mode": the pump only where the friction brakes would otherwise act (the demand is
-- beyond engine braking with the fuel cut off).
local airhybrid = require "airhybrid"
local s = dofile("paper_hybrid.lua")
s.name = "paper_hybrid_friction_braking"
s.description = "As paper_hybrid, pumping only where the friction brakes would act"
s.strategy = airhybrid.strategies.paper_hybrid { braking = "friction" }

-- Every expectation of paper_hybrid.lua holds for this reading too (the same car, trace, tank
-- and rules but rule 3), and two more compare the readings.
local base = s.expect
s.expect = {}
for k, v in pairs(base) do s.expect[k] = v end
-- The pump takes over where the conventional car's friction brakes act (same trace, same
-- gears, same demand): the brakes do less than in the conventional car.
s.expect[#s.expect + 1] = { compare = "paper_conventional.lua", field = "brake_energy_J",
                            ratio = { max = 1 } }
-- It pumps in a subset of the decelerations paper_hybrid pumps in (those beyond engine
-- braking), so it recovers no more; the paper (section 6): "regenerative braking is only
-- applicable for quite harsh braking situations".
s.expect[#s.expect + 1] = { compare = "paper_hybrid.lua", field = "recovered_braking_energy_J",
                            ratio = { max = 1 } }
-- Rule 3 in this reading, step by step: while braking, the pump is asked for exactly where the
-- demanded engine torque (eq 56 braking, T = F eta / k in the strategy's gear at the step's
-- starting speed) is below what cut-off gives at that engine speed (the engine model's cut-off
-- envelope), and conventional where it is not.  A flipped comparison, or the efficiency applied
-- the wrong way, changes the mode of hundreds of steps.
local P = airhybrid.presets
local model = airhybrid.engine_model(P.engine())
local veh = P.vehicle()
s.expect[#s.expect + 1] = { name = "pumps exactly where cut-off cannot brake hard enough",
    each = (function()
        local v0 = 0 -- m/s, the speed at the step's start (the cycle starts at rest)
        return function(row)
            local ok, why = true, ""
            local f = row.force_demand_N
            if f < 0 and v0 > 0.01 and (row.requested_mode == "pump" or row.requested_mode == "conventional") then
                local k = veh.gear_ratios[row.gear] / veh.wheel_radius
                local torque = f * veh.driveline_efficiency / k
                local cut = model:envelope("cutoff", k * v0)
                -- 1e-9 relative: a demand at the cut-off torque itself may go either way
                local margin = 1e-9 * math.abs(cut)
                if torque < cut - margin then ok = row.requested_mode == "pump"
                elseif torque > cut + margin then ok = row.requested_mode == "conventional" end
                why = ("asked for %s at %.2f N m, cut-off gives %.2f N m"):format(
                    row.requested_mode, torque, cut)
            end
            v0 = row.speed_mps
            return ok, why
        end
    end)() }
return s
