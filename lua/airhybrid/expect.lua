-- airhybrid.expect: the expectations of a scenario (`expect = {...}`), checked by
-- `airhybrid test`.  Pure Lua 5.4: no io, no os, no globals.  The C side (src/script_series.c)
-- loads the scenario, runs it, and hands this module the summary (the JSON field names of
-- `airhybrid run --json`), the driving cycle's statistics and, when a predicate needs it, the
-- time series; the syntax is documented in docs/scenarios.md.
--
--   expect = {
--       skip = "why",                                   -- the whole scenario is skipped
--       fuel_energy_J = { 22.4e6, rel = 0.05 },         -- value within a tolerance
--       brake_events = { 1, abs = 0 },                  -- (abs, rel or both: the larger wins)
--       tank_final_pressure_Pa = { min = 1.9e6 },       -- a range (inclusive)
--       charge_sustaining = true,                       -- plain value: must be equal
--       time_in_mode_s = { supercharge = { max = 0 } }, -- nested summary fields
--       distance_m = { cycle = "distance_m", abs = 1 }, -- against a statistic of the cycle
--       fuel_energy_J = { compare = "other.lua", ratio = { max = 0.85 } }, -- another scenario
--       { compare = "other.lua", field = "fuel_energy_J", difference = { max = 0 } },
--       { field = "time_in_mode_s.idle", min = 280, name = "idles at the stops" },
--       { name = "never supercharges", each = function(row) return row.mode ~= "supercharge" end },
--       { name = "...", check = function(series, summary, cycle) return ok, measured, want end },
--   }
--
-- Every check yields one result { name, status = "pass" | "fail" | "skip", text, detail }:
-- text reads "<name> = <measured> (expected <what>)".

local M = {}

local huge, mtype, floor, abs = math.huge, math.type, math.floor, math.abs
local fmt_s = string.format

---------------------------------------------------------------------------------------------
-- helpers
---------------------------------------------------------------------------------------------

-- Statistics of the driving cycle the C side computes (ah_trace_stats_compute) and offers
-- to `cycle = "..."` references and to check functions; the same names as
-- `airhybrid cycle-info --json`.
M.CYCLE_FIELDS = {
    "samples", "duration_s", "distance_m", "max_speed_mps", "mean_speed_mps", "idle_time_s",
    "stops", "max_accel_mps2", "max_decel_mps2", "rpa_mps2", "traction_energy_J",
    "traction_energy_J_per_km",
}

local function is_finite(x) return type(x) == "number" and x == x and x ~= huge and x ~= -huge end

-- A number for people: 6 significant digits, integers as integers.
local function num(x)
    if type(x) ~= "number" then return tostring(x) end
    if x ~= x then return "nan" end
    if x == huge then return "inf" end
    if x == -huge then return "-inf" end
    if mtype(x) == "integer" then return tostring(x) end
    if x == floor(x) and abs(x) < 1e6 then return fmt_s("%d", x) end
    local s = fmt_s("%.6g", x)
    return s
end
M.format_number = num

local function show(x)
    if type(x) == "number" then return num(x) end
    if type(x) == "string" then return x end
    return tostring(x)
end

-- the C side's distance (ASCII case ignored, adjacent transpositions count one), so that the
-- runner and the scenario loader suggest the same names
local edit_distance = require("airhybrid.core").edit_distance

-- " (did you mean 'x'?)" or "; known: a, b, ..." for an unknown name.
local function suggest(name, known)
    local best, bd = nil, math.huge
    local list = {}
    for _, k in ipairs(known) do
        list[#list + 1] = k
        local d = edit_distance(name, k)
        if d < bd then best, bd = k, d end
    end
    table.sort(list)
    if best and bd <= 3 and bd < #name then return " (did you mean '" .. best .. "'?)" end
    return "; the known names are: " .. table.concat(list, ", ")
end

local function sorted_keys(t)
    local r = {}
    for k in pairs(t) do r[#r + 1] = k end
    table.sort(r, function(a, b) return tostring(a) < tostring(b) end)
    return r
end

-- Raised errors carry the scenario file and the path inside `expect`.
local function bad(where, path, fmt, ...)
    error(fmt_s("%s: expect%s: " .. fmt, where, path, ...), 0)
end

---------------------------------------------------------------------------------------------
-- M.entries(value, path) -> list of { table = scenario, name = string } | nil, reason
-- What a file returned: one scenario table, or a list of them (a generator).  Anything else is
-- "not a scenario" (nil plus a reason), and `airhybrid test` ignores the file.
---------------------------------------------------------------------------------------------
local SCENARIO_KEYS = { "engine", "vehicle", "cycle", "strategy", "expect" }

local function is_scenario(t)
    if type(t) ~= "table" then return false end
    for _, k in ipairs(SCENARIO_KEYS) do
        if rawget(t, k) ~= nil then return true end
    end
    return false
end

local function basename(path)
    return (path:match("([^/]+)$") or path):gsub("%.lua$", "")
end

function M.entries(value, path)
    if is_scenario(value) then
        local name = type(value.name) == "string" and value.name or basename(path)
        return { { table = value, name = name } }
    end
    if type(value) ~= "table" then
        return nil, "returns " .. (value == nil and "nothing" or ("a " .. type(value)))
            .. ", not a scenario table"
    end
    if #value == 0 or type(value[1]) ~= "table" then
        return nil, "returns a table that is neither a scenario (no engine, vehicle, cycle, "
            .. "strategy or expect field) nor a list of scenarios"
    end
    local list, seen = {}, {}
    for i, s in ipairs(value) do
        if not is_scenario(s) then
            error(fmt_s("%s: entry %d of the scenario list is a %s, not a scenario table", path,
                i, type(s)), 0)
        end
        local name = type(s.name) == "string" and s.name or (basename(path) .. "#" .. i)
        if seen[name] then
            error(fmt_s("%s: entries %d and %d of the scenario list are both named '%s': names "
                .. "must be unique", path, seen[name], i, name), 0)
        end
        seen[name] = i
        list[i] = { table = s, name = name }
    end
    return list
end

---------------------------------------------------------------------------------------------
-- M.compile(expect, fields, where) -> plan
-- Validates an expect table against the summary's fields (fields: name -> "number" |
-- "integer" | "boolean" | "string" | { nested fields }); raises "where: expect.path: ..." on
-- the first problem.  plan = { skip = string|nil, checks = {...}, deps = { raw paths },
-- needs_series = boolean, needs_corrected = boolean, corrected_deps = { [raw path] = true } }:
-- needs_corrected when a field expectation reads this run's corrected_fuel_energy_J (the
-- SAE J1711 correction takes two more runs, so the runner computes it only then, or when a
-- check function reads it), corrected_deps the compared files whose corrected figure a
-- compare expectation reads.
---------------------------------------------------------------------------------------------
local TEST_KEYS = { "abs", "rel", "min", "max" }
-- the summary field only the SAE J1711 correction's extra runs give (see M.compile)
local CORRECTED = "corrected_fuel_energy_J"
local FIELD_SPEC_KEYS = { "abs", "rel", "min", "max", "cycle", "compare", "ratio", "difference",
    "why" }
local LIST_KEYS = { "name", "field", "each", "check", "why", "abs", "rel", "min", "max", "cycle",
    "compare", "ratio", "difference" }

local function check_keys(spec, allowed, where, path, what)
    local set = {}
    for _, k in ipairs(allowed) do set[k] = true end
    for _, k in ipairs(sorted_keys(spec)) do
        if k ~= 1 and not set[k] then
            if type(k) ~= "string" then
                bad(where, path, "%s has a key %s that is not allowed (only the value may be "
                    .. "positional: { value, abs = ..., rel = ... })", what, tostring(k))
            end
            bad(where, path, "%s has an unknown key '%s'%s", what, k, suggest(k, allowed))
        end
    end
end

local function finite_number(where, path, key, x)
    if not is_finite(x) then
        bad(where, path, "%s must be a finite number, not %s", key,
            type(x) == "number" and num(x) or ("the " .. type(x) .. " " .. tostring(x)))
    end
    return x
end

-- A plain test on a number or value: exact, value with tolerance, or range.
local function compile_test(spec, where, path, ftype)
    if type(spec) ~= "table" then
        if ftype == "boolean" and type(spec) ~= "boolean" then
            bad(where, path, "is a true/false field: expected true or false, not %s", show(spec))
        end
        if (ftype == "number" or ftype == "integer") and type(spec) ~= "number" then
            bad(where, path, "is a number field: expected a number or a table such as "
                .. "{ value, rel = 0.01 } or { min = ..., max = ... }, not the %s %s",
                type(spec), show(spec))
        end
        if type(spec) == "number" then finite_number(where, path, "the value", spec) end
        return { kind = "eq", value = spec }
    end
    if ftype == "boolean" or ftype == "string" then
        bad(where, path, "is a %s field: give the value itself (e.g. %s), not a table", ftype,
            ftype == "boolean" and "true" or "\"text\"")
    end
    local t = {}
    for _, k in ipairs(TEST_KEYS) do
        if spec[k] ~= nil then t[k] = finite_number(where, path, k, spec[k]) end
    end
    local v = spec[1]
    if v ~= nil then
        finite_number(where, path, "the value", v)
        if t.min or t.max then
            bad(where, path, "give either a value (with abs/rel) or a range (min/max), not both")
        end
        if (t.abs and t.abs < 0) or (t.rel and t.rel < 0) then
            bad(where, path, "abs and rel are tolerances and must be >= 0")
        end
        if t.abs or t.rel then return { kind = "tol", value = v, abs = t.abs, rel = t.rel } end
        return { kind = "eq", value = v }
    end
    if t.abs or t.rel then
        bad(where, path, "abs/rel need a value to be near: { value, abs = ... }")
    end
    if not t.min and not t.max then
        bad(where, path, "says nothing to check: give { value, abs = ... | rel = ... }, "
            .. "{ min = ... }, { max = ... } or { min = ..., max = ... }")
    end
    if t.min and t.max and t.min > t.max then
        bad(where, path, "min = %s is above max = %s", num(t.min), num(t.max))
    end
    return { kind = "range", min = t.min, max = t.max }
end

local function field_type(fields, parts)
    local t = fields
    for i, p in ipairs(parts) do
        if type(t) ~= "table" then return nil, i end
        t = t[p]
        if t == nil then return nil, i end
    end
    return t
end

local function split_path(s)
    local parts = {}
    for p in s:gmatch("[^%.]+") do parts[#parts + 1] = p end
    return parts
end

local function known_names(t)
    local r = {}
    for k in pairs(t) do r[#r + 1] = k end
    return r
end

local function unknown_field(where, fields, parts, upto)
    local parent = fields
    for i = 1, upto - 1 do parent = parent[parts[i]] end
    local name = parts[upto]
    local prefix = table.concat(parts, ".", 1, upto - 1)
    if type(parent) ~= "table" then
        bad(where, "." .. table.concat(parts, "."), "'%s' is not a group of fields", prefix)
    end
    bad(where, "." .. table.concat(parts, "."), "unknown summary field '%s'%s",
        (prefix ~= "" and prefix .. "." or "") .. name, suggest(name, known_names(parent)))
end

-- One summary-field expectation (key form or list form).
local function compile_field(checks, deps, spec, fields, parts, where, label, name)
    local path = "." .. table.concat(parts, ".")
    local ftype, at = field_type(fields, parts)
    if ftype == nil then unknown_field(where, fields, parts, at) end
    if type(ftype) == "table" then
        -- a group (time_in_mode_s): a table of its fields' expectations
        if type(spec) ~= "table" or spec[1] ~= nil then
            bad(where, path, "is a group of fields (%s): give a table of them, e.g. "
                .. "%s = { %s = { max = 0 } }", table.concat(sorted_keys(ftype), ", "),
                parts[#parts], sorted_keys(ftype)[1])
        end
        for _, k in ipairs(sorted_keys(spec)) do
            local sub = {}
            for i, p in ipairs(parts) do sub[i] = p end
            sub[#sub + 1] = k
            if type(k) ~= "string" then bad(where, path, "has a key %s that is not a field name",
                tostring(k)) end
            compile_field(checks, deps, spec[k], fields, sub, where, nil, nil)
        end
        return
    end
    local c = { kind = "field", parts = parts, label = name or label or table.concat(parts, ".") }
    if type(spec) == "table" then
        check_keys(spec, FIELD_SPEC_KEYS, where, path, "this expectation")
        if spec.why ~= nil and type(spec.why) ~= "string" then
            bad(where, path, "why must be a string")
        end
        c.why = spec.why
        local has_ref = spec.cycle ~= nil or spec.compare ~= nil
        if spec.cycle ~= nil and spec.compare ~= nil then
            bad(where, path, "give either cycle or compare, not both")
        end
        if has_ref then
            if ftype ~= "number" and ftype ~= "integer" then
                bad(where, path, "is a %s field: only number fields can be compared", ftype)
            end
            if spec.cycle ~= nil then
                local ok = false
                for _, f in ipairs(M.CYCLE_FIELDS) do if f == spec.cycle then ok = true end end
                if not ok then
                    bad(where, path, "cycle = %s is not a statistic of the driving cycle%s",
                        show(spec.cycle), type(spec.cycle) == "string"
                        and suggest(spec.cycle, M.CYCLE_FIELDS) or "")
                end
                c.ref = { cycle = spec.cycle }
            else
                if type(spec.compare) ~= "string" or not spec.compare:match("%.lua$") then
                    bad(where, path, "compare must be the path of a scenario file ending in "
                        .. ".lua (relative to this scenario's directory), not %s",
                        show(spec.compare))
                end
                c.ref = { compare = spec.compare }
                deps[#deps + 1] = spec.compare
            end
            if spec[1] ~= nil or spec.min ~= nil or spec.max ~= nil then
                bad(where, path, "with %s, say how the two compare: ratio = { ... }, "
                    .. "difference = { ... } or a tolerance abs/rel (no value, min or max)",
                    spec.cycle and "cycle" or "compare")
            end
            local n = (spec.ratio ~= nil and 1 or 0) + (spec.difference ~= nil and 1 or 0)
                + ((spec.abs ~= nil or spec.rel ~= nil) and 1 or 0)
            if n ~= 1 then
                bad(where, path, "with %s give exactly one of ratio = { ... } (this / that), "
                    .. "difference = { ... } (this - that) or abs/rel (a tolerance around "
                    .. "that)", spec.cycle and "cycle" or "compare")
            end
            if spec.ratio ~= nil then
                c.on = "ratio"
                c.test = compile_test(spec.ratio, where, path .. ".ratio", "number")
            elseif spec.difference ~= nil then
                c.on = "difference"
                c.test = compile_test(spec.difference, where, path .. ".difference", "number")
            else
                c.on = "near"
                local t = {}
                if spec.abs ~= nil then t.abs = finite_number(where, path, "abs", spec.abs) end
                if spec.rel ~= nil then t.rel = finite_number(where, path, "rel", spec.rel) end
                if (t.abs and t.abs < 0) or (t.rel and t.rel < 0) then
                    bad(where, path, "abs and rel are tolerances and must be >= 0")
                end
                c.test = { kind = "tol", abs = t.abs, rel = t.rel }
            end
        else
            if spec.ratio ~= nil or spec.difference ~= nil then
                bad(where, path, "ratio and difference need something to compare with: "
                    .. "compare = \"other.lua\" or cycle = \"distance_m\"")
            end
            local plain = {}
            for k, v in pairs(spec) do if k ~= "why" then plain[k] = v end end
            c.test = compile_test(plain, where, path, ftype)
        end
    else
        c.test = compile_test(spec, where, path, ftype)
    end
    checks[#checks + 1] = c
end

function M.compile(expect, fields, where)
    where = where or "scenario"
    if type(expect) ~= "table" then
        error(fmt_s("%s: expect must be a table of expectations, not the %s %s", where,
            type(expect), show(expect)), 0)
    end
    local plan = { checks = {}, deps = {}, needs_series = false, needs_corrected = false,
        corrected_deps = {} }
    if expect.skip ~= nil then
        if type(expect.skip) ~= "string" or expect.skip == "" then
            bad(where, ".skip", "must be a non-empty string saying why the scenario is skipped")
        end
        plan.skip = expect.skip
    end
    local field_names = known_names(fields)
    field_names[#field_names + 1] = "skip"
    -- key form, in sorted order so that the output does not depend on table traversal
    for _, k in ipairs(sorted_keys(expect)) do
        if type(k) == "string" and k ~= "skip" then
            if fields[k] == nil then
                bad(where, "." .. k, "unknown summary field '%s'%s", k, suggest(k, field_names))
            end
            compile_field(plan.checks, plan.deps, expect[k], fields, { k }, where, nil, nil)
        elseif type(k) ~= "string" and (mtype(k) ~= "integer" or k < 1 or k > #expect) then
            bad(where, "[" .. tostring(k) .. "]", "is not a field name nor a list position")
        end
    end
    -- list form, in order
    for i, e in ipairs(expect) do
        local path = "[" .. i .. "]"
        if type(e) ~= "table" then
            bad(where, path, "must be a table ({ name = ..., each = function(row) ... end }, "
                .. "{ name = ..., check = function(series, summary, cycle) ... end } or "
                .. "{ field = ..., ... }), not the %s %s", type(e), show(e))
        end
        check_keys(e, LIST_KEYS, where, path, "this expectation")
        if e.name ~= nil and type(e.name) ~= "string" then
            bad(where, path, "name must be a string")
        end
        if e.why ~= nil and type(e.why) ~= "string" then
            bad(where, path, "why must be a string")
        end
        local n = (e.each ~= nil and 1 or 0) + (e.check ~= nil and 1 or 0)
            + (e.field ~= nil and 1 or 0)
        if n ~= 1 then
            bad(where, path, "give exactly one of each = function(row), check = "
                .. "function(series, summary, cycle) or field = \"summary_field\"")
        end
        if e.each ~= nil or e.check ~= nil then
            local f = e.each or e.check
            local key = e.each and "each" or "check"
            if type(f) ~= "function" then
                bad(where, path, "%s must be a function, not the %s %s", key, type(f), show(f))
            end
            for _, k in ipairs(FIELD_SPEC_KEYS) do
                if k ~= "why" and e[k] ~= nil then
                    bad(where, path, "'%s' belongs to field expectations, not to %s", k, key)
                end
            end
            plan.checks[#plan.checks + 1] = {
                kind = key, fn = f, label = e.name or (key .. " " .. path), why = e.why,
            }
            plan.needs_series = true
        else
            if type(e.field) ~= "string" or e.field == "" then
                bad(where, path, "field must be a summary field name such as \"fuel_energy_J\" "
                    .. "or \"time_in_mode_s.idle\"")
            end
            local spec = {}
            for k, v in pairs(e) do
                if k ~= "name" and k ~= "field" then spec[k] = v end
            end
            local parts = split_path(e.field)
            if field_type(fields, parts) == nil then
                local _, at = field_type(fields, parts)
                unknown_field(where, fields, parts, at)
            end
            compile_field(plan.checks, plan.deps, spec, fields, parts, where, e.field, e.name)
        end
    end
    for _, c in ipairs(plan.checks) do
        if c.kind == "field" and c.parts[1] == CORRECTED then
            plan.needs_corrected = true -- the measured value is this run's own
            if c.ref and c.ref.compare then plan.corrected_deps[c.ref.compare] = true end
        end
    end
    return plan
end

-- M.probe(value, path, fields) -> what a file holds, for the runner to schedule it:
-- { kind = "none", reason } or { kind = "scenarios", entries = { { name, skip, error,
-- no_expect, deps = { raw compare paths }, corrected_deps = { [raw path] = true } } } }
-- (corrected_deps: the compared files whose corrected fuel energy is read, so that the runner
-- computes it in their runs).  An invalid expect table is the entry's
-- error (reported as that scenario's failure), not the whole file's.
function M.probe(value, path, fields)
    local list, reason = M.entries(value, path)
    if not list then return { kind = "none", reason = reason } end
    local out = { kind = "scenarios", entries = {} }
    for i, e in ipairs(list) do
        local d = { name = e.name, deps = {} }
        local x = rawget(e.table, "expect")
        if x == nil then
            d.no_expect = true
        else
            local ok, plan = pcall(M.compile, x, fields, path)
            if ok then
                d.skip, d.deps, d.corrected_deps = plan.skip, plan.deps, plan.corrected_deps
            else
                d.error = tostring(plan)
            end
        end
        out.entries[i] = d
    end
    return out
end

---------------------------------------------------------------------------------------------
-- M.evaluate(plan, ctx) -> results
-- ctx = { summary = table, cycle = stats, series = userdata or nil,
--         others = { [raw path] = { summary = table } | { error = string } } }
---------------------------------------------------------------------------------------------
local function get(t, parts)
    for _, p in ipairs(parts) do
        if type(t) ~= "table" then return nil end
        t = t[p]
    end
    return t
end

local function tol_of(test, target)
    local a = test.abs or 0
    local r = test.rel and test.rel * abs(target) or 0
    return a > r and a or r
end

local function tol_text(test)
    if test.abs and test.rel then
        return fmt_s(" ± max(%s, %s %%)", num(test.abs), num(test.rel * 100))
    elseif test.rel then
        return fmt_s(" ± %s %%", num(test.rel * 100))
    elseif test.abs then
        return " ± " .. num(test.abs)
    end
    return ""
end

-- Does x pass test?  (test.value for "tol" may be overridden by target.)
local function pass(test, x, target)
    if test.kind == "eq" then return x == test.value end
    if test.kind == "tol" then
        local v = target or test.value
        return abs(x - v) <= tol_of(test, v)
    end
    if test.min and not (x >= test.min) then return false end
    if test.max and not (x <= test.max) then return false end
    return x == x
end

local function range_text(test, scale, shift, unit)
    -- the range in terms of the reference: scale x R or R + shift
    local function bound(b)
        if scale then return num(b) .. " x " .. unit .. " = " .. num(b * scale) end
        if shift then
            if b == 0 then return unit .. " = " .. num(shift) end
            return unit .. (b < 0 and " - " or " + ") .. num(abs(b)) .. " = " .. num(shift + b)
        end
        return num(b)
    end
    if test.min and test.max then
        if scale then
            return fmt_s("in [%s, %s] x %s = [%s, %s]", num(test.min), num(test.max), unit,
                num(test.min * scale), num(test.max * scale))
        elseif shift then
            return fmt_s("in %s + [%s, %s] = [%s, %s]", unit, num(test.min), num(test.max),
                num(shift + test.min), num(shift + test.max))
        end
        return fmt_s("in [%s, %s]", num(test.min), num(test.max))
    end
    if test.min then return ">= " .. bound(test.min) end
    return "<= " .. bound(test.max)
end

local function plain_text(test)
    if test.kind == "eq" then return show(test.value) end
    if test.kind == "tol" then return num(test.value) .. tol_text(test) end
    return range_text(test)
end

local function other_name(raw, entry)
    if entry and entry.summary and type(entry.summary.scenario) == "string" then
        return entry.summary.scenario
    end
    return basename(raw)
end

local function eval_field(c, ctx)
    local x = get(ctx.summary, c.parts)
    local label = c.label
    if x == nil then
        local why = "it was not finite"
        if ctx.summary.has_tank == false and tostring(c.parts[1]):match("^tank_") then
            why = "the run has no tank"
        end
        return false, label .. " has no value (null in the summary: " .. why .. ")"
    end
    if not c.ref then
        local ok = pass(c.test, x)
        return ok, label .. " = " .. show(x) .. " (expected " .. plain_text(c.test) .. ")"
    end
    local ref, rname
    if c.ref.cycle then
        ref = ctx.cycle and ctx.cycle[c.ref.cycle]
        rname = "cycle " .. c.ref.cycle
        if type(ref) ~= "number" then
            return false, label .. " = " .. show(x) .. ": the cycle statistic " .. c.ref.cycle
                .. " is not available"
        end
    else
        local o = ctx.others and ctx.others[c.ref.compare]
        rname = other_name(c.ref.compare, o)
        if not o then
            return false, label .. " = " .. show(x) .. ": " .. c.ref.compare .. " was not run"
        end
        if o.error then
            return false, label .. " = " .. show(x) .. " (expected a comparison with "
                .. c.ref.compare .. ", which did not run: " .. o.error .. ")"
        end
        ref = get(o.summary, c.parts)
        if type(ref) ~= "number" then
            return false, label .. " = " .. show(x) .. ": " .. rname .. " has no value for "
                .. table.concat(c.parts, ".")
        end
    end
    local head = label .. " = " .. show(x) .. " (expected "
    if c.on == "near" then
        local ok = pass(c.test, x, ref)
        return ok, head .. rname .. " = " .. num(ref) .. tol_text(c.test) .. ")"
    elseif c.on == "ratio" then
        if ref == 0 then
            return false, head .. "a ratio to " .. rname .. ", which is 0)"
        end
        local r = x / ref
        local t = c.test
        local exp
        if t.kind == "range" then
            exp = range_text(t, ref, nil, rname)
        else
            exp = plain_text(t) .. " x " .. rname .. " = " .. num((t.value or 0) * ref)
        end
        return pass(t, r), head .. exp .. "; ratio " .. num(r) .. ")"
    else
        local d = x - ref
        local t = c.test
        local exp
        if t.kind == "range" then
            exp = range_text(t, nil, ref, rname)
        else
            exp = rname .. " + " .. plain_text(t) .. " = " .. num(ref + (t.value or 0))
        end
        return pass(t, d), head .. exp .. "; difference " .. num(d) .. ")"
    end
end

local function eval_each(c, ctx)
    local n = #ctx.series
    local i, t, msg = ctx.series:each(c.fn)
    -- rows, not steps: the first row is the initial state at t = 0 (sim.h)
    if not i then return true, c.label .. " (holds at all " .. n .. " rows)" end
    return false, c.label .. " (fails first at t = " .. num(t) .. " s, row " .. i .. " of " .. n
        .. (msg ~= nil and (": " .. show(msg)) or "") .. ")"
end

local function eval_check(c, ctx)
    local ok, measured, expected = c.fn(ctx.series, ctx.summary, ctx.cycle)
    if type(ok) ~= "boolean" then
        return false, c.label .. ": the check function must return true or false first, not "
            .. (ok == nil and "nothing" or ("the " .. type(ok) .. " " .. show(ok)))
    end
    local text = c.label
    if measured ~= nil then text = text .. " = " .. show(measured) end
    if expected ~= nil then text = text .. " (expected " .. show(expected) .. ")" end
    return ok, text
end

function M.evaluate(plan, ctx)
    local results = {}
    for _, c in ipairs(plan.checks) do
        local f = c.kind == "field" and eval_field or c.kind == "each" and eval_each or eval_check
        local ok, passed, text = pcall(f, c, ctx)
        local r = { name = c.label }
        if not ok then
            r.status = "fail"
            r.text = c.label .. ": the check raised an error: " .. tostring(passed)
        else
            r.status, r.text = passed and "pass" or "fail", text
        end
        if r.status == "fail" and c.why then r.detail = c.why end
        results[#results + 1] = r
    end
    return results
end

return M
