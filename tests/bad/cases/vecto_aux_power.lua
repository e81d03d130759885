-- a VECTO cycle with an auxiliary-power column the model has no input for
-- expect-exit: 1
-- expect-message: vecto_padd.vdri:1: vecto column "<Padd>" is not one airhybrid reads
local s = dofile("_base.lua")
s.cycle = "vecto_padd.vdri"
return s
