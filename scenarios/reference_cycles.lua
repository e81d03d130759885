-- The paper's conventional and hybrid cars over every driving cycle in the data directory
-- (`airhybrid test --cycles DIR`, else $AH_CYCLES_DIR; the project's tests give it
-- ../shared/cycles, and docs/scenarios.md says where the official traces come from).
--
-- A generator: this file returns a LIST of scenarios, two per NAME.csv found (the cars of
-- paper_conventional.lua and paper_hybrid.lua, Tables I-III and the paper's rules), named
-- ref_NAME_conventional and ref_NAME_hybrid.  Each reads its CSV only when it runs.  Without
-- a data directory it returns one scenario that is skipped, with the reason.
--
-- What is checked is what must hold on any cycle: the run completes, it follows the trace
-- (or falls behind only where the engine is at full load, and that is recorded), the energy
-- balance closes, the hybrid's tank stays within its physical limits and its engine is off at
-- rest, the conventional engine idles at rest.  Charge sustaining is not asked: on short
-- cycles the paper's rules end with the tank where the last stop leaves it.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

local have, testing = pcall(require, "airhybrid.testing") -- only under `airhybrid test`
local files = have and testing.data_files() or {}
if #files == 0 then
    return {
        name = "reference_cycles",
        expect = {
            skip = "no reference cycles: give the directory of NAME.csv driving cycles with "
                .. "--cycles DIR or AH_CYCLES_DIR (docs/scenarios.md: where to get them)",
        },
    }
end

local TOL = 2 / 3.6 -- m/s: R83 Annex 4a (and the EPA's 2 mph) driver tolerance, about 2 km/h
local DT = 0.1      -- s

local common = {
    -- every joule is booked (sim.h): the residual is round-off
    energy_balance_residual = { 0, abs = 1e-6 },
    -- Off the trace by more than the tolerance only while behind it with the engine at full
    -- load (a "trace miss": the demand beyond what the engine can give); never ahead of it,
    -- since the friction brakes close any braking balance (eq 59).  The text records the
    -- largest speed error and the time spent behind the trace.
    { name = "follows the trace", check = function(series, s)
        local tgt, v, fit, t = series.target_speed_mps, series.speed_mps, series.fit, series.time_s
        for i = 1, #v do
            local e = tgt[i] - v[i]
            if math.abs(e) > TOL and not (e > 0 and fit[i] == "clamped_max") then
                return false, string.format("%.3g km/h %s the trace at t = %.1f s (%s)",
                    math.abs(e) * 3.6, e > 0 and "behind" or "ahead of", t[i], fit[i]),
                    "within 2 km/h, or behind it only at full load"
            end
        end
        return true, string.format("largest speed error %.3g km/h, %.1f s behind the trace at "
            .. "full load", s.max_speed_error_mps * 3.6, s.trace_miss_time_s),
            "within 2 km/h, or behind it only at full load"
    end },
}

local function copy(t)
    local r = {}
    for k, v in pairs(t) do r[k] = v end
    return r
end

local conventional = copy(common)
-- the engine idles whenever the car stands (section 4.2): the cycle's time at rest, less one
-- 0.1 s step per stop for stops that fall between step times
conventional[#conventional + 1] = { name = "idles at rest", check = function(_, s, c)
    local need = c.idle_time_s - DT * c.stops
    return s.time_in_mode_s.idle >= need - 1e-9, s.time_in_mode_s.idle,
        string.format(">= %.1f s (at rest %.1f s, %d stops)", need, c.idle_time_s, c.stops)
end }

local hybrid = copy(common)
-- the tank between p_i = 0.1 MPa and p_i (V_M/V_m)^gamma = 2.5119 MPa, plus at most one
-- step of pump work heating it past that (paper_hybrid.lua: 62 kPa)
hybrid.tank_min_pressure_Pa = { min = 0.1e6 }
hybrid.tank_max_pressure_Pa = { max = 2.5119e6 + 62e3 }
-- the engine is stopped whenever the car stands still (section 2.1)
hybrid[#hybrid + 1] = { name = "engine off at rest", check = function(series)
    local v, tgt, mode, t = series.speed_mps, series.target_speed_mps, series.mode, series.time_s
    local was_still = true
    for i = 1, #v do
        local still = v[i] == 0 and tgt[i] == 0
        if still and was_still and mode[i] ~= "off" then
            return false, string.format("%s at t = %.1f s", mode[i], t[i]), "off"
        end
        was_still = still
    end
    return true, "off at every step at rest", "off"
end }

local list = {}
for _, name in ipairs(files) do
    list[#list + 1] = {
        name = "ref_" .. name .. "_conventional",
        description = "Paper conventional car (Table I-III), cycle " .. name,
        engine = P.conventional_engine(),
        vehicle = P.vehicle(),
        cycle = name, -- NAME.csv in the data directory (cycles.named)
        strategy = airhybrid.strategies.paper_conventional(),
        dt = DT,
        expect = conventional,
    }
    list[#list + 1] = {
        name = "ref_" .. name .. "_hybrid",
        description = "Paper hybrid car (Table I-III), cycle " .. name,
        engine = P.engine(),
        tank = P.tank(),
        vehicle = P.vehicle(),
        cycle = name,
        strategy = airhybrid.strategies.paper_hybrid { braking = "decel" },
        dt = DT,
        expect = hybrid,
    }
end
return list
