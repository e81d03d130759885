-- The engine model's fit tells the truth for every mode (issue 13): the envelope m:envelope
-- gives is the reference, a request inside [lo, hi] is met exactly with that torque, one below
-- or above is clamped_min / clamped_max with the bound.  Off, idle and cut-off have one torque
-- (off and idle 0, cut-off its closed-throttle torque): off's fit was "exact" whatever was
-- asked, before the fix.
local airhybrid = require "airhybrid"
local m = airhybrid.engine_model(airhybrid.presets.engine())
local w = 2000 * airhybrid.RPM
local p_t, T_t = 1.5e6, 300 -- between the intake pressure and the pump's 2.512 MPa ceiling
local modes = { "off", "idle", "cutoff", "conventional", "motor", "pump", "supercharge",
    "undercharge" }

-- the solver meets a torque to 1e-9 of the work's scale (load.c); 1e-6 N m is far wider, and
-- far narrower than the 1 N m steps the requests are apart from the bounds
local tol = 1e-6

local function solve(mode, torque)
    local op, why = m:solve(mode, w, p_t, T_t, torque)
    assert(op, ("%s at %g N m: %s"):format(mode, torque, tostring(why)))
    return op
end

local function expect(mode, torque, fit, want)
    local op = solve(mode, torque)
    assert(op.fit == fit, ("%s asked %.6g N m: fit %s, expected %s"):format(mode, torque,
        op.fit, fit))
    assert(math.abs(op.torque - want) <= tol * math.max(1, math.abs(want)),
        ("%s asked %.6g N m: torque %.9g, expected %.9g"):format(mode, torque, op.torque, want))
end

for _, mode in ipairs(modes) do
    local lo, hi = m:envelope(mode, w, p_t, T_t)
    assert(lo, ("%s: %s"):format(mode, tostring(hi)))
    assert(lo <= hi, mode)
    local d = math.max(1, 0.1 * (hi - lo))
    expect(mode, lo - d, "clamped_min", lo)
    expect(mode, 0.5 * (lo + hi), "exact", 0.5 * (lo + hi))
    expect(mode, hi + d, "clamped_max", hi)
    if hi > lo then -- the ends themselves are met
        expect(mode, lo, "exact", lo)
        expect(mode, hi, "exact", hi)
    end
end

-- off: the engine stands still; its envelope is [0, 0] and zero its only torque
local lo, hi = m:envelope("off", w, p_t, T_t)
assert(lo == 0 and hi == 0, ("off envelope [%g, %g]"):format(lo, hi))
expect("off", 100, "clamped_max", 0)
expect("off", -100, "clamped_min", 0)
expect("off", 0, "exact", 0)
-- idle and cut-off: the same words in the same directions
expect("idle", 100, "clamped_max", 0)
expect("idle", -100, "clamped_min", 0)
local cut = m:envelope("cutoff", w, p_t, T_t)
assert(cut < 0, "cut-off absorbs torque: friction and pumping with the fuel cut")
expect("cutoff", 100, "clamped_max", cut)
expect("cutoff", cut - 100, "clamped_min", cut)
print("test_fit: ok")
