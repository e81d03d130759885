-- 400 runs that fail while loading, after their 20 000-sample cycle was read (the strategy is
-- not a function), then 400 good runs, under a 32 MiB ceiling and without collectgarbage():
-- each run releases the cycle's arrays when it ends (issue 12 item 1: a failing load kept
-- them until the state closed, and run 100 stopped with "do not fit in the memory ceiling"
-- instead of the strategy's message; the arrays live outside Lua's heap, so waiting for the
-- collector is not enough)
-- command: lua
-- args: --memory-limit 32
-- expect-exit: 0
-- expect-message: 400 failing loads, 400 good runs, memory flat
local airhybrid = require "airhybrid"
local s = dofile("_base.lua")
local t, v = {}, {}
for i = 1, 20000 do t[i], v[i] = i - 1, 0 end
s.cycle = { time = t, speed = v }
s.dt, s.allow_coarse_dt = 100, true
s.strategy = 42
for i = 1, 400 do
    local ok, msg = pcall(airhybrid.run, s)
    assert(not ok)
    assert(msg:find("strategy must be a function", 1, true), ("run %d: %s"):format(i, msg))
end
s.strategy = function() return "off", 1 end
for _ = 1, 400 do assert(airhybrid.run(s, { correct = false }).steps == 200) end
print("400 failing loads, 400 good runs, memory flat")
