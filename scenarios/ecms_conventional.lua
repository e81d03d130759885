-- The fair baseline for ecms_hybrid: the conventional car with the same optimiser choosing
-- its gear each step (least fuel for the demanded torque; in overrun the gear with the most
-- engine braking), so that the hybrid's saving is not credited with the better gear choice.
local airhybrid = require "airhybrid"
local s = dofile("paper_conventional.lua")
s.name = "ecms_conventional"
s.description = "Paper conventional car, gears chosen by the ECMS optimiser"
s.strategy = airhybrid.strategies.ecms {}
return s
