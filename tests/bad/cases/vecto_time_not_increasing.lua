-- a VECTO cycle whose time repeats
-- expect-exit: 1
-- expect-message: vecto_time_back.vdri:4: time 1 s is not after the previous sample (1 s, line 3): time must increase strictly
local s = dofile("_base.lua")
s.cycle = "vecto_time_back.vdri"
return s
