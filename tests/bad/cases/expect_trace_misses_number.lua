-- expect_trace_misses is a boolean scenario field (issue 13 item 1): anything else is refused
-- expect-exit: 1
-- expect-message: expect_trace_misses must be true or false, not the number 1
-- expect-absent: .expect_trace_misses
local s = dofile("_base.lua")
s.expect_trace_misses = 1
return s
