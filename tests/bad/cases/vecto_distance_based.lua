-- a distance-based VECTO cycle: refused, with why
-- expect-exit: 1
-- expect-message: vecto_distance.vdri:1: a distance-based VECTO cycle (<s>, <v>, <stop>) gives target speeds by position
local s = dofile("_base.lua")
s.cycle = "vecto_distance.vdri"
return s
