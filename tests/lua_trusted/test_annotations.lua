-- The LuaLS annotations (lua/airhybrid/types/airhybrid.lua) against the real tables: a cheap
-- stand-in for lua-language-server, which Debian 12 does not package (docs/scripting.md,
-- section 6).  Needs --trust: it reads the annotation file.
--   * every key of a real summary (airhybrid.run of the paper's hybrid and conventional cars)
--     is a ---@field of airhybrid.Summary, and every field of the class is in both summaries
--     unless it is optional (name? or type?): then it must be in one of them, or in ALLOWED;
--   * the same for the engine model's operating point (airhybrid.OperatingPoint: m:solve and
--     m:apply in each mode at 2000 rpm and 1.5 MPa) and its ideal cycle (airhybrid.IdealCycle
--     and airhybrid.CyclePoint: m:cycle in each mode);
--   * the same for the strategy's state table (pairs over s at every step, both cars) and
--     airhybrid.State (its ---@field lines and its methods, function State:NAME), and for the
--     module (require "airhybrid", less its plumbing) and the class airhybrid (its fields and
--     functions, function airhybrid.NAME);
--   * a field annotated number, integer, boolean, string or a string alias holds that type;
--   * the keys of the by-mode tables (time_in_mode_s, ...) are exactly the airhybrid.Mode
--     alias's strings.
-- Usage: airhybrid lua --trust test_annotations.lua [ANNOTATION_FILE] (default: the shipped
-- one; a copy with a field removed must fail).
local airhybrid = require "airhybrid"
local here = debug.getinfo(1, "S").source:match("^@(.*)/[^/]*$") or "."
local types_file = arg and arg[1] or here .. "/../../lua/airhybrid/types/airhybrid.lua"
local scen = "../../scenarios/" -- dofile resolves relative paths against this file

-- optional fields that neither run has, and why
local ALLOWED = {
    ["airhybrid.Summary"] = { signals = "only when the strategy logs signals" },
    ["airhybrid.State"] = {},
    ["airhybrid.OperatingPoint"] = {},
    ["airhybrid.IdealCycle"] = {},
    ["airhybrid.CyclePoint"] = {},
    airhybrid = { host = "only in a stock Lua (true there: tests/rock/check_rock.sh)" },
}
-- keys of the real module that are no API of their own (init.lua's plumbing: names starting
-- with "_", and airhybrid.core's readers behind cycles.csv, cycles.named and
-- pairs(airhybrid.strategies), copied in with the rest of the core)
local INTERNAL = { airhybrid = { cycle_csv = true, find_data = true, shipped_strategies = true } }

local n_ok, n_fail = 0, 0
local function check(ok, what)
    if ok then
        n_ok = n_ok + 1
    else
        n_fail = n_fail + 1
        print("FAIL  " .. what)
    end
end

-- ---- the annotation file: classes (fields, optional, types, methods) and string aliases ----
local classes, aliases = {}, {}
do
    local cur, alias, locals = nil, nil, {}
    for line in assert(io.lines(types_file)) do
        local cname = line:match("^%-%-%-@class%s+([%w_.]+)")
        local aname, rest = line:match("^%-%-%-@alias%s+([%w_.]+)%s*(.*)$")
        if cname then
            cur, alias = { fields = {}, optional = {}, types = {} }, nil
            classes[cname] = cur
        elseif aname then
            cur, alias = nil, {}
            aliases[aname] = alias
            for s in rest:gmatch('"([^"]*)"') do alias[s] = true end
            if not rest:match('^"') then alias = rest == "" and alias or nil end
        elseif alias and line:match('^%-%-%-|') then
            alias[line:match('^%-%-%-|%s*"([^"]*)"')] = true
        elseif cur and line:match("^%-%-%-@field") then
            local f, opt, ty = line:match("^%-%-%-@field%s+([%a_][%w_]*)(%??)%s+(%S+)")
            if f then -- (an index field, [string] T, names no key)
                cur.fields[f] = true
                cur.types[f] = ty:gsub("%?$", "")
                cur.optional[f] = opt == "?" or ty:sub(-1) == "?" or nil
            end
        elseif cur and line:match("^local%s+[%a_][%w_]*%s*=%s*{}") then
            locals[line:match("^local%s+([%a_][%w_]*)")] = cur
            cur = nil
        elseif not line:match("^%-%-%-") then
            cur, alias = nil, nil
        end
        local obj, method = line:match("^function%s+([%a_][%w_]*)[:.]([%a_][%w_]*)%s*%(")
        if obj and locals[obj] then
            locals[obj].fields[method] = true
            locals[obj].types[method] = "function"
        end
    end
end
check(classes["airhybrid.Summary"] and classes["airhybrid.State"] and aliases["airhybrid.Mode"],
    types_file .. ": the classes airhybrid.Summary, airhybrid.State and the alias airhybrid.Mode")

-- ---- the real tables -------------------------------------------------------------------------
-- key -> value of the last step that had it (nil: that car's table never had the key)
local function state_of(file)
    local sc = dofile(scen .. file)
    local inner, seen = sc.strategy, {}
    sc.expect = nil
    sc.strategy = {
        name = "annotations",
        step = function(s)
            for k, v in pairs(s) do seen[k] = v end
            if type(inner) == "function" then return inner(s) end
            return inner.step(s)
        end,
    }
    airhybrid.run(sc, { correct = false })
    return seen
end

-- operating points of m:solve and m:apply in every mode that exchanges air or burns fuel
-- (the pump and undercharge charge the tank, the motor and supercharge draw from it)
local function operating_points()
    local m, w, ops = airhybrid.engine_model(airhybrid.presets.engine()), 2000 * airhybrid.RPM, {}
    for _, mode in ipairs { "conventional", "pump", "motor", "undercharge", "supercharge",
        "cutoff", "idle", "off" } do
        local lo, hi = m:envelope(mode, w, 1.5e6, 300)
        if lo then
            ops[#ops + 1] = assert(m:solve(mode, w, 1.5e6, 300, 0.5 * (lo + hi)))
            ops[#ops + 1] = assert(m:apply(mode, w, 1.5e6, 300, ops[#ops].controls))
        end
    end
    return ops
end

-- ideal cycles of m:cycle in every mode, and their state points (a tank at 1.5 MPa, 300 K)
local function ideal_cycles()
    local m, cycles, points = airhybrid.engine_model(airhybrid.presets.engine()), {}, {}
    for _, mode in ipairs { "conventional", "pump", "motor", "undercharge", "supercharge",
        "cutoff", "idle" } do
        local c = m:cycle(mode, { tank_pressure = 1.5e6, tank_temperature = 300 })
        cycles[#cycles + 1] = c
        for _, pt in ipairs(c.points) do points[#points + 1] = pt end
    end
    return cycles, points
end
local cycles, cycle_points = ideal_cycles()

local real = {
    ["airhybrid.OperatingPoint"] = operating_points(),
    ["airhybrid.IdealCycle"] = cycles,
    ["airhybrid.CyclePoint"] = cycle_points,
    ["airhybrid.Summary"] = { airhybrid.run(dofile(scen .. "paper_hybrid.lua")),
        airhybrid.run(dofile(scen .. "paper_conventional.lua")) },
    ["airhybrid.State"] = { state_of("paper_hybrid.lua"), state_of("paper_conventional.lua") },
    airhybrid = { {} },
}
for k, v in pairs(airhybrid) do
    if not (type(k) == "string" and k:sub(1, 1) == "_") and not INTERNAL.airhybrid[k] then
        real.airhybrid[1][k] = v
    end
end

-- pairs in key order (the failures read the same every run)
local function sorted(t)
    local keys = {}
    for k in pairs(t) do keys[#keys + 1] = k end
    table.sort(keys, function(a, b) return tostring(a) < tostring(b) end)
    local i = 0
    return function()
        i = i + 1
        return keys[i], t[keys[i]]
    end
end

local primitive = { number = "number", integer = "number", boolean = "boolean", string = "string" }

for cname, tables in sorted(real) do
    local c = classes[cname] or { fields = {}, optional = {}, types = {} }
    local allowed = ALLOWED[cname]
    for i, t in ipairs(tables) do
        for k, v in sorted(t) do
            check(c.fields[k], ("%s: the real table (run %d) has %s, which has no ---@field"):format(
                cname, i, k))
            local ty = c.types[k]
            local want = ty and (primitive[ty] or (aliases[ty] and next(aliases[ty]) and "string"))
            if want then
                check(type(v) == want, ("%s.%s is annotated %s but holds a %s (run %d)"):format(
                    cname, k, ty, type(v), i))
                if ty == "integer" and type(v) == "number" then
                    check(math.type(v) == "integer" or v == math.floor(v),
                        ("%s.%s is annotated integer but holds %s"):format(cname, k, v))
                end
            end
        end
    end
    for f in sorted(c.fields) do
        local in_all, in_any = true, false
        for _, t in ipairs(tables) do
            if t[f] == nil then in_all = false else in_any = true end
        end
        if c.optional[f] then
            check(in_any or allowed[f], ("%s: the optional field %s is in no real table (and not "
                .. "in the test's ALLOWED list)"):format(cname, f))
        else
            check(in_all, ("%s: the field %s is missing from a real table: mark it optional "
                .. "(%s?) or remove it"):format(cname, f, f))
        end
    end
end

-- the by-mode tables: keyed by the Mode alias's strings, all of them
local modes = aliases["airhybrid.Mode"] or {}
for _, key in ipairs { "time_in_mode_s", "fuel_energy_in_mode_J", "distance_in_mode_m",
    "steps_in_mode" } do
    local t = real["airhybrid.Summary"][1][key]
    check(type(t) == "table", "summary." .. key .. " is a table")
    for m in sorted(type(t) == "table" and t or {}) do
        check(modes[m], ("summary.%s.%s: not a string of the airhybrid.Mode alias"):format(key, m))
    end
    for m in sorted(modes) do
        check(type(t) == "table" and t[m] ~= nil,
            ("summary.%s has no %s (a string of the airhybrid.Mode alias)"):format(key, m))
    end
end

print(("%d passed, %d failed"):format(n_ok, n_fail))
if n_fail > 0 then error("test_annotations failed") end
