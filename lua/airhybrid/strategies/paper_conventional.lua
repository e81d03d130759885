-- The paper's conventional-engine rules (section 4.2):
--   * below 1000 rpm shift one gear down, above 2500 rpm one gear up;
--   * below 1000 rpm in first gear the clutch slips (the driveline does this by itself:
--     driveline.clutch_slip_speed);
--   * standing still, the engine idles (clutch open).
-- Overrun fuel cut-off is the driveline's (driveline.fuel_cutoff): asking for less torque
-- than the least fired torque cuts the fuel.
local airhybrid = require "airhybrid"
local RPM = airhybrid.RPM

return function(p)
    p = p or {}
    local down = p.downshift_speed or 1000 * RPM -- rad/s
    local up = p.upshift_speed or 2500 * RPM     -- rad/s
    local stop = p.stop_speed or 0.01            -- m/s: below it the car counts as stopped
    local shift = airhybrid.shift
    return {
        name = "paper_conventional",
        step = function(s)
            if s.speed < stop and s.target_speed < stop then return "idle", 1 end
            return "conventional", shift(s, down, up)
        end,
    }
end
