-- a misspelt expect_trace_misses is an unknown field, with the right one suggested
-- expect-exit: 1
-- expect-message: unknown field 'expect_trace_miss' (did you mean 'expect_trace_misses'?)
local s = dofile("_base.lua")
s.expect_trace_miss = true
return s
