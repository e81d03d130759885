-- Memory over many airhybrid.run calls in one script (issue 12 item 1; docs/security.md):
--   airhybrid lua --trust tests/bench/run_loop_memory.lua [N]
-- runs the paper's car N times (default 1e5) over a 60 s cycle at dt = 1 s and prints the
-- resident set (VmRSS) and its peak (VmHWM) from /proc/self/status at 10^3, 10^4, 10^5 runs,
-- with the script's own Lua heap.  --trust only to read /proc (Linux).
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local n = tonumber(arg and arg[1]) or 100000
local t, v = {}, {}
for i = 0, 60 do t[#t + 1], v[#v + 1] = i, (i < 20 and i or i > 40 and 60 - i or 20) * 0.5 end
local s = {
    name = "loop", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
    cycle = { time = t, speed = v }, dt = 1,
    strategy = function() return "conventional", 1 end,
}
local function status(key)
    local f = assert(io.open("/proc/self/status"))
    local text = f:read("a")
    f:close()
    return tonumber(text:match(key .. ":%s*(%d+) kB"))
end
print(("%8s %12s %12s %12s"):format("runs", "VmRSS_kB", "VmHWM_kB", "lua_heap_kB"))
local report = { [1] = true, [1000] = true, [10000] = true, [100000] = true, [n] = true }
for i = 1, n do
    assert(airhybrid.run(s, { correct = false }).steps == 60)
    if report[i] then
        print(("%8d %12d %12d %12.0f"):format(i, status("VmRSS"), status("VmHWM"), collectgarbage("count")))
    end
end
