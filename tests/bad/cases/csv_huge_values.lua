-- a CSV cycle whose last sample is at 9.28e59 s and 3.1e260 km/h (found by fuzz_csv: its
-- distance overflowed to infinity)
-- expect-exit: 1
-- expect-message: huge.csv: sample 5: time 9.28e+59 s is not allowed: time must be within +-1e+09 s
local s = dofile("_base.lua")
s.cycle = "huge.csv"
return s
