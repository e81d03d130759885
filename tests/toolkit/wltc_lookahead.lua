-- Issue 13's case: a strategy that reads the cycle ahead, run by `airhybrid test` (forked
-- workers) with `cycle = "wltc_class3b"`, a name the loader resolves from the data directory.
-- Before the look-ahead the strategy had only the scenario's `cycle` field (here a string) and
-- crashed indexing it; now init's third argument and s.cycle are the resolved arrays.
--
-- Expected numbers come from the regulation (UN GTR 15, WLTC class 3b: 1800 s, 1801 samples at
-- 1 Hz, top speed 131.3 km/h; SOURCES.md of the data directory), not from the program; the
-- previews are checked against the target speeds the run's own rows show later.
local airhybrid = require "airhybrid"
local P = airhybrid.presets

local have, testing = pcall(require, "airhybrid.testing") -- only under `airhybrid test`
local found = false
for _, name in ipairs(have and testing.data_files() or {}) do found = found or name == "wltc_class3b" end
if not found then
    return { name = "wltc_lookahead", expect = {
        skip = "no wltc_class3b.csv in the data directory (--cycles DIR or AH_CYCLES_DIR)" } }
end

local seen = { previews = {} }
local inner = airhybrid.strategies.paper_conventional()
local step_fn = type(inner) == "table" and inner.step or inner

return {
    name = "wltc_lookahead",
    description = "A strategy reading the resolved WLTC class 3b and previewing 10 s ahead",
    engine = P.conventional_engine(),
    vehicle = P.vehicle(),
    cycle = "wltc_class3b",
    dt = 0.1,
    strategy = {
        init = function(_, scenario, cycle)
            seen.field = scenario.cycle -- what the scenario wrote: the name
            seen.n, seen.duration = cycle.n, cycle.duration
            local vmax = 0
            for i = 1, #cycle.speed do vmax = math.max(vmax, cycle.speed[i]) end
            seen.vmax = vmax
        end,
        step = function(s)
            if s.step % 997 == 0 then -- a few steps, spread over the cycle
                local _, v = s:preview(10)
                seen.previews[#seen.previews + 1] = { step = s.step, v = v }
            end
            return step_fn(s)
        end,
    },
    expect = {
        { name = "init sees the resolved cycle, not the name", check = function()
            local ok = seen.field == "wltc_class3b" and seen.n == 1801 and seen.duration == 1800
                and math.abs(seen.vmax * 3.6 - 131.3) < 1e-9
            return ok, string.format("%s: %s samples, %s s, %.4g km/h", tostring(seen.field),
                tostring(seen.n), tostring(seen.duration), (seen.vmax or 0) * 3.6),
                "wltc_class3b: 1801 samples, 1800 s, 131.3 km/h"
        end },
        { name = "each 10 s preview is the target speed of the 100 steps after it",
          check = function(series)
            -- row 1 is the initial state at t = 0, so step k (from 0) ends at row k + 2
            local tgt = series.target_speed_mps
            for _, p in ipairs(seen.previews) do
                local want = math.min(101, #tgt - 1 - p.step)
                if #p.v ~= want then return false, #p.v .. " points at step " .. p.step, want end
                for j = 1, #p.v do
                    if p.v[j] ~= tgt[p.step + j + 1] then
                        return false, string.format("step %d + %d: %.17g", p.step, j - 1, p.v[j]),
                            string.format("%.17g", tgt[p.step + j + 1])
                    end
                end
            end
            return #seen.previews == 19, #seen.previews .. " previews agree", "19 previews agree"
        end },
        energy_balance_residual = { 0, abs = 1e-6 }, -- every joule booked (sim.h)
    },
}
