-- Writes the NEDC as SUMO's emissionsDrivingCycle input: "t;v" with v in m/s, 1 Hz.
-- airhybrid lua --trust nedc_sumo.lua OUT
local airhybrid = require "airhybrid"
local c = airhybrid.cycles.nedc()
local f = assert(io.open(arg[1], "w"))
for i = 1, #c.time do f:write(("%d;%.10g\n"):format(c.time[i], c.speed[i])) end
f:close()
