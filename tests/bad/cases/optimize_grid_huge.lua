-- optimize: a tank grid of 10^9 levels (refused before any memory is asked for)
-- command: optimize
-- args: --grid 1000000000
-- expect-exit: 2
-- expect-message: --grid 1000000000 is not allowed: a whole number of levels from 2 to 10001
return dofile("_base.lua")
