-- 400 runs of a 20 000-sample cycle in one script under a 32 MiB ceiling: every run's arrays
-- are released when it ends (issue 12 item 1: they were kept until the state closed, and the
-- loop stopped at run 89 with "do not fit in the memory ceiling")
-- command: lua
-- args: --memory-limit 32
-- expect-exit: 0
-- expect-message: 400 runs, memory flat
local airhybrid = require "airhybrid"
local s = dofile("_base.lua")
local t, v = {}, {}
for i = 1, 20000 do t[i], v[i] = i - 1, 0 end
s.cycle = { time = t, speed = v }
s.dt, s.allow_coarse_dt = 100, true
s.strategy = function() return "off", 1 end
local first
for i = 1, 400 do
    assert(airhybrid.run(s).steps == 200)
    -- a failing run releases its arrays too
    local bad = setmetatable({ strategy = function() error("stop") end }, { __index = s })
    local copy = {}
    for k, x in pairs(s) do copy[k] = x end
    copy.strategy = bad.strategy
    assert(not pcall(airhybrid.run, copy))
    collectgarbage()
    local kb = collectgarbage("count")
    first = first or kb
    assert(kb < first + 1024, ("run %d: %.0f KiB of Lua memory, %.0f at the start"):format(i, kb, first))
end
print("400 runs, memory flat")
