-- optimize: a stage that does not divide the cycle (40 s in stages of 3 s)
-- command: optimize
-- args: --dt 1 --stage 3
-- expect-exit: 1
-- expect-message: stage = 3 s is not allowed: it must divide the cycle's 40 s
return dofile("_base.lua")
