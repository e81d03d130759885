-- The report's --window must run forwards: T0 < T1, both numbers.
-- args: --report window_reversed_report --window 30:10
-- expect-exit: 2
-- expect-message: airhybrid run: --window '30:10': need 0 <= T0 < T1, got T0 = 30 s, T1 = 10 s
return dofile("_base.lua")
