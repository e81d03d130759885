-- airhybrid — the Lua half of the module.  Scenario and strategy scripts `require "airhybrid"`.
--
--   airhybrid.cycles      driving cycles (regulation tables, builders, CSV files)
--   airhybrid.presets     the paper's Tables I-III
--   airhybrid.strategies  shipped strategies: paper_conventional, paper_hybrid, ecms
--   airhybrid.engine_model(engine_table) -> model with :envelope, :solve, :apply, :cycle
--   airhybrid.run(scenario_table) -> summary (the fields of `airhybrid run --json`, plus
--                                  warnings and the logged signals)
-- Units are SI everywhere (Pa, K, m^3, kg, J, s, m/s, rad/s).
local core = require "airhybrid.core"

local M = {}
for k, v in pairs(core) do M[k] = v end

M.RPM = math.pi / 30 -- rad/s per rpm
M.KMH = 1 / 3.6      -- m/s per km/h

M.presets = require "airhybrid.presets"
M.cycles = require "airhybrid.cycles"

local cycles = M.cycles
local shipped = {
    nedc = cycles.nedc, ece15 = cycles.ece15, ["ece-15"] = cycles.ece15, eudc = cycles.eudc,
}

-- A cycle from a CSV file (time_s,speed_kmh; time_s,speed_mps[,grade]; t;v in m/s; ...).
-- A relative path is read relative to the script that calls this.
cycles.csv = core.cycle_csv

-- A cycle by name: a shipped regulation cycle (nedc, ece15, eudc) or NAME.csv in a data
-- directory given to the program (`--cycles DIR`).
function cycles.named(name)
    if type(name) ~= "string" then
        error("cycle name must be a string, not " .. type(name), 2)
    end
    local f = shipped[name:lower()]
    if f then return f() end
    local path = core.find_data(name .. ".csv")
    if path then return core.cycle_csv(path) end
    error(("unknown cycle '%s': the shipped cycles are nedc, ece15 and eudc; other cycles are "
        .. "read as NAME.csv from a data directory (airhybrid --cycles DIR) or given as a "
        .. "path ending in .csv"):format(name), 2)
end

-- Tunable strategies: a strategy built by a tunable factory remembers the factory and its
-- parameters (in a weak table, the strategy itself is untouched), so that `--set
-- strategy.NAME=VALUE` and the design studies can build it again with one parameter changed
-- (docs/scripting.md, "Overrides").  Every shipped strategy is tunable; wrap your own factory
-- with airhybrid.tunable(factory, name).
local origins = setmetatable({}, { __mode = "k" })

function M.tunable(factory, name)
    if type(factory) ~= "function" then
        error("airhybrid.tunable: the factory must be a function (parameters) -> strategy, not "
            .. type(factory), 2)
    end
    return function(p)
        local st = factory(p)
        if (p == nil or type(p) == "table") and (type(st) == "table" or type(st) == "function")
        then
            local copy = {}
            for k, v in pairs(p or {}) do copy[k] = v end
            origins[st] = { factory = factory, params = copy,
                name = name or (type(st) == "table" and type(st.name) == "string" and st.name)
                    or "the strategy" }
        end
        return st
    end
end

-- (for the C side) the name of a tunable strategy and the parameter names its factory reads
-- (learned by building it once more with a table that records every key read), or nil, why.
function M._tunable_params(st)
    local o = origins[st]
    if not o then
        return nil, "the scenario's strategy was not built by a tunable factory (a shipped "
            .. "strategy, airhybrid.strategies.NAME { ... }, or one wrapped by "
            .. "airhybrid.tunable), so it has no parameters to set"
    end
    local seen, list = {}, {}
    local proxy = setmetatable({}, {
        __index = function(_, k)
            if type(k) == "string" and not seen[k] then seen[k] = true; list[#list + 1] = k end
            return o.params[k]
        end,
        __pairs = function() return next, o.params, nil end,
    })
    o.factory(proxy)
    for k in pairs(o.params) do
        if type(k) == "string" and not seen[k] then seen[k] = true; list[#list + 1] = k end
    end
    table.sort(list)
    return o.name, list
end

-- (for the C side) the strategy built again with params[key] = value, or nil, the factory's
-- error.
function M._retune(st, key, value)
    local o = origins[st]
    local p = {}
    for k, v in pairs(o.params) do p[k] = v end
    p[key] = value
    local ok, new = pcall(o.factory, p)
    if not ok then return nil, tostring(new):gsub("^[^:]*:%d+: ", "") end
    if type(new) == "table" or type(new) == "function" then
        origins[new] = { factory = o.factory, params = p, name = o.name }
    end
    return new
end

-- In a host's Lua (a stock lua5.4 with the rock: airhybrid.host), run(scenario_table [,
-- opts]) copies the table's plain data into a Lua state of the program's, sandboxed unless
-- opts.trust (docs/install.md, "From a stock Lua"), and builds a shipped strategy there
-- again from its name and parameters: a function of the host's state (a strategy of its
-- own, cycles.fn) cannot move into that state and is refused.  `expect` is left out
-- (`airhybrid test` reads it, run does not).  A path runs the file in that state.
-- optimize(scenario_table [, options [, opts]]) runs the program's optimize there the same way.
if core.host then
    local run_file, run_table = core.run, core._run_table
    M._run_table = nil

    -- nil, or where the value holds something that is not plain data
    local function not_plain(v, where, seen)
        local ty = type(v)
        if ty == "table" then
            if seen[v] then return nil end
            seen[v] = true
            for k, x in pairs(v) do
                local at = type(k) == "string" and k:match("^[%a_][%w_]*$") and where .. "." .. k
                    or ("%s[%s]"):format(where, type(k) == "string" and ("%q"):format(k)
                        or tostring(k))
                local bad = not_plain(k, at .. " (a key)", seen) or not_plain(x, at, seen)
                if bad then return bad end
            end
            return nil
        end
        if ty == "function" or ty == "userdata" or ty == "thread" then
            return ("%s is a %s of this Lua state"):format(where, ty)
        end
        return nil
    end

    -- the scenario table as plain data, the shipped strategy's name and parameters; raises at
    -- the caller of airhybrid.run / optimize (level 3) what cannot cross
    local function portable(who, sc)
        local st, name, params = sc.strategy, nil, nil
        if type(st) == "table" or type(st) == "function" then
            local o = origins[st]
            if not (o and package.loaded["airhybrid.strategies." .. o.name] == o.factory) then
                error(who .. ": scenario.strategy is not built by a shipped strategy "
                    .. "(airhybrid.strategies.NAME { ... }): a strategy of the host's own is "
                    .. "a function of this Lua state and cannot move into the scenario's "
                    .. "state; put the scenario in a file and run its path", 3)
            end
            name, params = o.name, o.params
        end
        local t = {}
        for k, v in pairs(sc) do
            if k ~= "expect" and (k ~= "strategy" or name == nil) then t[k] = v end
        end
        local bad = not_plain(t, "scenario", {})
            or not_plain(params, "scenario.strategy's parameters", {})
        if bad then
            error(who .. ": " .. bad .. ", which cannot move into the scenario's own state: give "
                .. "plain data (numbers, strings, booleans, tables), or put the scenario in a "
                .. "file and run its path", 3)
        end
        return t, name, params
    end

    function M.run(sc, opts)
        if type(sc) ~= "table" then return run_file(sc, opts) end
        local t, name, params = portable("airhybrid.run", sc)
        -- opts.correct = false: as the program's run, without the corrected fuel's two runs
        local ro = type(opts) == "table" and opts.correct ~= nil and { correct = opts.correct }
            or nil
        return run_table("run", t, name, params, ro, opts)
    end

    -- optimize(scenario_table [, options [, opts]]): the program's airhybrid.optimize in the
    -- scenario's own state (opts as run's)
    function M.optimize(sc, options, opts)
        if type(sc) ~= "table" then
            error("airhybrid.optimize: give a scenario table, not " .. type(sc), 2)
        end
        local t, name, params = portable("airhybrid.optimize", sc)
        local bad = not_plain(options, "options", {})
        if bad then error("airhybrid.optimize: " .. bad, 2) end
        return run_table("optimize", t, name, params, options, opts)
    end
end

-- The shipped strategies, loaded on first use; pairs(airhybrid.strategies) lists every one
-- (name, factory) in name order, loading those not loaded yet.
M.strategies = setmetatable({}, {
    __pairs = function(t)
        local names, i = core.shipped_strategies(), 0
        return function()
            i = i + 1
            local k = names[i]
            if k then return k, t[k] end
        end, t, nil
    end,
    __index = function(t, k)
        local ok, s = pcall(require, "airhybrid.strategies." .. k)
        if not ok then
            error(("no shipped strategy '%s' (%s)"):format(k, s), 2)
        end
        if type(s) == "function" then s = M.tunable(s, k) end
        rawset(t, k, s)
        return s
    end,
})

-- Checks that value is one of the allowed strings; otherwise raises (at the caller's caller,
-- level 3: the strategy's user) "who: what = value is not allowed: "a", "b" or "c"" with the
-- nearest name when one is close.  Returns value.
function M.one_of(who, what, value, allowed)
    for _, a in ipairs(allowed) do
        if value == a then return value end
    end
    local quoted, best, bd = {}, nil, math.huge
    for i, a in ipairs(allowed) do
        quoted[i] = ("%q"):format(a)
        if type(value) == "string" then
            local d = core.edit_distance(value, a)
            if d < bd then best, bd = a, d end
        end
    end
    local list = #quoted > 1
        and table.concat(quoted, ", ", 1, #quoted - 1) .. " or " .. quoted[#quoted]
        or quoted[1] or "nothing"
    local hint = best and bd <= 3 and bd < #value and (" (did you mean %q?)"):format(best) or ""
    local shown = type(value) == "string" and ("%q"):format(value) or tostring(value)
    error(("%s: %s = %s is not allowed: %s%s"):format(who, what, shown, list, hint), 3)
end

-- The "did you mean" distance of the C side (case-insensitive optimal string alignment).
M.edit_distance = core.edit_distance

-- Engine-side speed of the driveline in gear g at the state's speed (rad/s).
function M.gear_speed(s, g)
    return s.gear_ratios[g] * s.speed / s.wheel_radius
end

-- Engine brake torque (N m) that gives the state's demanded wheel force in gear g: eq 56 with
-- the driveline efficiency applied in the direction the power flows.
function M.demand_torque(s, g)
    local k = s.gear_ratios[g] / s.wheel_radius
    local f = s.force
    if f >= 0 then return f / (k * s.driveline_efficiency) end
    return f * s.driveline_efficiency / k
end

-- The paper's gear rule (section 4.2): one gear down below `down`, one up above `up` (rad/s).
function M.shift(s, down, up)
    local g = s.gear
    local w = s.engine_speed
    if w > up and g < s.n_gears then return g + 1 end
    if w < down and g > 1 then return g - 1 end
    return g
end

return M
