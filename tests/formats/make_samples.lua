-- Writes the ECE-15 (airhybrid.cycles.ece15, with a road grade added) in the cycle formats of
-- FASTSim, VECTO and SUMO, with plain Lua string formatting (not the program's writer), as
-- the samples test_trace_formats reads:
--     airhybrid lua --trust tests/formats/make_samples.lua tests/formats
-- The grade, 3 % x sin(2 pi t / 60 s), makes the grade columns count: the wheel energy of each
-- sample must equal the original's (docs/scenarios.md, "Cycles from other tools").
local airhybrid = require "airhybrid"
local dir = arg[1] or "."
local c = airhybrid.cycles.ece15()
local n = #c.time
local grade = {}
for i = 1, n do grade[i] = 0.03 * math.sin(2 * math.pi * c.time[i] / 60) end

local function write(name, header, row)
    local f = assert(io.open(dir .. "/" .. name, "w"))
    if header then f:write(header, "\n") end
    for i = 1, n do f:write(row(i), "\n") end
    f:close()
end
local g17 = "%.17g"
local function fmt(...)
    local parts = {}
    for k, x in ipairs { ... } do parts[k] = g17:format(x) end
    return parts
end

-- the original, in airhybrid's own layout
write("ece15_grade.csv", "time_s,speed_mps,grade",
    function(i) return table.concat(fmt(c.time[i], c.speed[i], grade[i]), ",") end)
-- FASTSim: m/s, grade as rise over run, road type 0
write("ece15_fastsim.csv", "time_s,mps,grade,road_type",
    function(i) return table.concat(fmt(c.time[i], c.speed[i], grade[i]), ",") .. ",0" end)
write("ece15_fastsim_legacy.csv", "cycSecs,cycMps,cycGrade,cycRoadType",
    function(i) return table.concat(fmt(c.time[i], c.speed[i], grade[i]), ",") .. ",0" end)
-- VECTO, time-based: km/h and %
write("ece15.vdri", "<t>,<v>,<grad>",
    function(i) return table.concat(fmt(c.time[i], c.speed[i] * 3.6, grade[i] * 100), ",") end)
-- SUMO emissionsDrivingCycle: no header, t;v;a;slope (a forward difference, slope degrees)
write("ece15_sumo.txt", nil, function(i)
    local a = i < n and (c.speed[i + 1] - c.speed[i]) / (c.time[i + 1] - c.time[i]) or 0
    return table.concat(fmt(c.time[i], c.speed[i], a, math.deg(math.atan(grade[i]))), ";")
end)
-- VECTO, distance-based (refused): <s> m, <v> km/h, <stop> s; one row where the car starts
-- moving after a stop (with the stop's duration) and one per second of driving
local f = assert(io.open(dir .. "/ece15_distance.vdri", "w"))
f:write("<s>,<v>,<stop>\n")
local s, still = 0, 0
for i = 1, n do
    if i > 1 then s = s + (c.speed[i] + c.speed[i - 1]) / 2 * (c.time[i] - c.time[i - 1]) end
    if c.speed[i] == 0 and i < n then
        still = still + (c.time[i + 1] - c.time[i])
    else
        f:write(table.concat(fmt(s, c.speed[i] * 3.6, still), ","), "\n")
        still = 0
    end
end
f:close()
