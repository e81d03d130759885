-- The report's --window must lie within the cycle (here 40 s long); the report is not written.
-- args: --report window_past_end_report --window 10:100
-- expect-exit: 2
-- expect-message: airhybrid run: --window 10:100: T1 = 100 s is past the end of bad_base's cycle (40 s); the window must lie within 0..40 s
return dofile("_base.lua")
