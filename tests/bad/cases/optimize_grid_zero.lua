-- optimize: a tank grid of no levels
-- command: optimize
-- args: --grid 0
-- expect-exit: 2
-- expect-message: --grid 0 is not allowed: a whole number of levels from 2 to 10001
return dofile("_base.lua")
