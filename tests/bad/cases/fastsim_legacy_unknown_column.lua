-- an older FASTSim cycle with a column of another name
-- expect-exit: 1
-- expect-message: fastsim_legacy_slope.csv:1: fastsim-legacy column "cycSlope" is not one airhybrid reads: the columns are cycSecs, cycMps and optionally cycGrade
local s = dofile("_base.lua")
s.cycle = "fastsim_legacy_slope.csv"
return s
