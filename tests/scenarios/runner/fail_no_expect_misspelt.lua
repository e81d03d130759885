-- A scenario without an expect table whose field is misspelt: it does not load, so it is a
-- failure with the loader's file:line (it was reported "SKIP ... it has no expect table").
local short = dofile("_short.lua")
local s = short.conventional("no_expect_misspelt")
s.vehicel = s.vehicle
return s
