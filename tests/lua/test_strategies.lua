-- The shipped strategies and the Lua boundary, step by step (docs/testing.md):
--   * paper_hybrid around fill_target - fill_band and fill_target (the hysteresis of rule 1),
--     both braking readings at the cut-off torque, the cruise speed, eq 56 in the strategy;
--   * paper_conventional's gear rule at first gear and its stop rule;
--   * the state's fields checked inside a step against their definitions (soc on mass,
--     pressure, exergy: docs/model.md 6);
--   * gears given as floats: 1.0 and n.0 accepted, 2.5 refused;
--   * the engine model's rates: per cycle of 4 pi (four-stroke) or 2 pi (two-stroke) radians,
--     the tank's arguments in the documented order; the tank exergy's sign and its closed
--     form at the dead-state temperature;
--   * paper_hybrid's gear rule and supercharge threshold on its own constants;
--   * the state read sparsely (each field first read late, then seldom) equal to the state
--     read in full every step; pairs(s) lists every field.
--   * strategy.reads: the fields as arguments, in order, equal to s's; bad lists refused.
local airhybrid = require "airhybrid"
local P = airhybrid.presets
local RPM, KMH = airhybrid.RPM, airhybrid.KMH

local n_ok, n_fail = 0, 0
local function check(name, cond, detail)
    if cond then
        n_ok = n_ok + 1
        print("ok    " .. name)
    else
        n_fail = n_fail + 1
        print("FAIL  " .. name .. (detail ~= nil and (": " .. tostring(detail)) or ""))
    end
end
local function near(a, b, rel) return math.abs(a - b) <= rel * math.max(math.abs(b), 1e-300) end

local engine_tbl = P.engine()
local model = airhybrid.engine_model(engine_tbl)
local veh = P.vehicle()

-- A state table as the program gives it, for calling a strategy's step directly.
local function state(over)
    local s = {
        t = 10, dt = 0.1, step = 100, speed = 60 * KMH, target_speed = 60 * KMH, target_accel = 0,
        grade = 0, force = 300, power = 300 * 60 * KMH, gear = 3, n_gears = 5,
        gear_ratios = veh.gear_ratios, wheel_radius = veh.wheel_radius,
        driveline_efficiency = veh.driveline_efficiency, mass = veh.mass,
        mode = "conventional", clutch = "engaged", tank_pressure = 1.5e6,
        tank_temperature = 300, tank_mass = 0.87, soc = 0.5, soc_pressure = 0.5, soc_exergy = 0.4,
        tank_min_pressure = 0.2e6, tank_max_pressure = 2.5119e6, distance = 100, fuel_mass = 0.01,
        idle_speed = 800 * RPM, max_speed = 6000 * RPM, clutch_slip_speed = 1000 * RPM,
        charging_valve = true, engine = model,
    }
    s.engine_speed = s.gear_ratios[s.gear] * s.speed / s.wheel_radius
    for k, v in pairs(over or {}) do s[k] = v end
    return s
end

-- 1. paper_hybrid's fill hysteresis: charging starts below fill_target - fill_band, and goes
--    on until fill_target; in between the previous state holds.
do
    local strat = airhybrid.strategies.paper_hybrid { fill_target = 0.6, fill_band = 0.05,
        supercharge = false }
    local seq = {
        { 0.58, "conventional" }, -- inside the band, not charging: stays so
        { 0.551, "conventional" }, -- just above the band's bottom (0.55)
        { 0.549, "undercharge" }, -- just below: charging starts
        { 0.57, "undercharge" }, -- inside the band, charging: goes on
        { 0.599, "undercharge" }, -- just below the target
        { 0.6, "conventional" },  -- the target reached: stops
        { 0.56, "conventional" }, -- back inside the band: not charging
    }
    for i, st in ipairs(seq) do
        local mode = strat.step(state { soc_pressure = st[1], soc = 0.1 })
        check(("paper_hybrid fill band step %d: soc_pressure %.3f -> %s"):format(i, st[1], st[2]),
            mode == st[2], mode)
    end
    -- the measure named by fill_measure is the one read
    local by_mass = airhybrid.strategies.paper_hybrid { fill_target = 0.6, fill_measure = "mass",
        supercharge = false }
    check("fill_measure = mass reads s.soc",
        by_mass.step(state { soc = 0.3, soc_pressure = 0.9 }) == "undercharge")
    -- below the cruise speed with a full tank: the motor; above: conventional
    local s2 = airhybrid.strategies.paper_hybrid { supercharge = false }
    check("full tank above 40 km/h: conventional",
        s2.step(state { soc_pressure = 0.9, speed = 45 * KMH, target_speed = 45 * KMH }) == "conventional")
    local s3 = airhybrid.strategies.paper_hybrid { supercharge = false }
    local sp = 35 * KMH
    check("full tank below 40 km/h: motor",
        s3.step(state { soc_pressure = 0.9, speed = sp, target_speed = sp,
            engine_speed = veh.gear_ratios[3] * sp / veh.wheel_radius }) == "motor")
    -- the empty mark: 5 % above tank.min_pressure
    local s4 = airhybrid.strategies.paper_hybrid { supercharge = false }
    check("tank at 1.02 x min: not the motor",
        s4.step(state { soc_pressure = 0.9, speed = sp, target_speed = sp, tank_pressure = 0.204e6 })
        == "conventional")
end

-- 2. paper_hybrid's friction-braking reading at the cut-off torque.  In gear 3 at 45 km/h the
--    demanded engine torque is F eta / k (eq 56, braking); the pump takes over only where
--    cut-off cannot brake hard enough.
do
    local g, v = 3, 45 * KMH -- 2120 rpm in third: no shift
    local k = veh.gear_ratios[g] / veh.wheel_radius
    local w = k * v
    local cut = model:envelope("cutoff", w)
    check("cut-off brakes (negative torque)", cut < 0, cut)
    local eta = veh.driveline_efficiency
    local function mode_for(torque)
        local strat = airhybrid.strategies.paper_hybrid { braking = "friction" }
        local f = torque * k / eta -- the force whose demanded torque is `torque`
        return (strat.step(state { force = f, speed = v, gear = g, engine_speed = w }))
    end
    check("friction reading: 0.9 x cut-off torque -> conventional", mode_for(0.9 * cut) == "conventional",
        mode_for(0.9 * cut))
    check("friction reading: 1.1 x cut-off torque -> pump", mode_for(1.1 * cut) == "pump",
        mode_for(1.1 * cut))
    -- the decel reading pumps at any deceleration
    local d = airhybrid.strategies.paper_hybrid { braking = "decel" }
    check("decel reading: a small deceleration -> pump",
        d.step(state { force = -10 }) == "pump")
    -- airhybrid.demand_torque: eq 56 inverted, both directions
    local s = state { force = -500 }
    check("demand_torque braking = F eta / k", near(airhybrid.demand_torque(s, g), -500 * eta / k, 1e-12))
    s = state { force = 500 }
    check("demand_torque driving = F / (k eta)", near(airhybrid.demand_torque(s, g), 500 / (k * eta), 1e-12))
end

-- 2b. paper_hybrid's gear rule and eq 56 driving, which it computes on the run's constants
--     read at its first step (not through airhybrid.shift, gear_speed, demand_torque): one
--     gear up above 2500 rpm (not past the top), one down below 1000 rpm (not below first),
--     kept between; supercharging just above the full-load torque at w = k v, in the gear
--     the rule gives, and not just below it.
do
    local n = #veh.gear_ratios
    local function gear_for(g, rpm)
        local strat = airhybrid.strategies.paper_hybrid { supercharge = false }
        local _, got = strat.step(state { gear = g, engine_speed = rpm * RPM, soc_pressure = 0.9 })
        return got
    end
    for g = 1, n do
        local up, down = math.min(g + 1, n), math.max(g - 1, 1)
        check(("paper_hybrid gear %d at 3000 rpm -> %d"):format(g, up), gear_for(g, 3000) == up,
            gear_for(g, 3000))
        check(("paper_hybrid gear %d at 900 rpm -> %d"):format(g, down), gear_for(g, 900) == down,
            gear_for(g, 900))
        check(("paper_hybrid gear %d at 1800 rpm -> %d"):format(g, g), gear_for(g, 1800) == g,
            gear_for(g, 1800))
    end
    -- in 2nd at 2600 rpm the rule shifts to 3rd: the torque is the 3rd gear's
    local v = 45 * KMH
    local k = veh.gear_ratios[3] / veh.wheel_radius
    local _, tmax = model:envelope("conventional", k * v)
    local eta = veh.driveline_efficiency
    local function mode_for(torque)
        local strat = airhybrid.strategies.paper_hybrid()
        local f = torque * k * eta -- the force whose demanded torque is `torque` (driving)
        local m, g = strat.step(state { force = f, speed = v, gear = 2, engine_speed = 2600 * RPM,
            soc_pressure = 0.9 })
        return m .. " in " .. g
    end
    check("paper_hybrid: 1.01 x full-load torque in 3rd -> supercharge",
        mode_for(1.01 * tmax) == "supercharge in 3", mode_for(1.01 * tmax))
    check("paper_hybrid: 0.99 x full-load torque in 3rd -> conventional (tank full, 45 km/h > 40)",
        mode_for(0.99 * tmax) == "conventional in 3", mode_for(0.99 * tmax))
end

-- 3. paper_conventional: down into first gear below 1000 rpm; idles only when both the speed
--    and the target are at rest.
do
    local pc = airhybrid.strategies.paper_conventional()
    local v = 8 * KMH
    local m, g = pc.step(state { gear = 2, speed = v, engine_speed = veh.gear_ratios[2] * v / veh.wheel_radius })
    check("paper_conventional: 2nd below 1000 rpm -> 1st", m == "conventional" and g == 1, g)
    m = pc.step(state { speed = 0, target_speed = 1, gear = 1, engine_speed = 0 })
    check("paper_conventional: starting from rest is not idling", m == "conventional", m)
    m = pc.step(state { speed = 0, target_speed = 0, gear = 1, engine_speed = 0 })
    check("paper_conventional: at rest -> idle", m == "idle", m)
end

-- 3b. ecms: the price of tank energy rises as the tank falls below its target (the tank's
--     energy is dear when it is low, free when it is above the target), and the pump's stored
--     energy counts as a gain.
do
    local pmax = 2.5119e6
    local function ecms_mode(soc, force)
        local strat = airhybrid.strategies.ecms { soc_target = 0.5 }
        local v = 50 * KMH
        return (strat.step(state { soc_pressure = soc, tank_pressure = soc * pmax, speed = v,
            target_speed = v, force = force, gear = 3,
            engine_speed = veh.gear_ratios[3] * v / veh.wheel_radius }))
    end
    -- above the target the price is 0 (clamped): the motor's air costs nothing, no fuel
    check("ecms above its target cruises on the motor", ecms_mode(0.7, 300) == "motor", ecms_mode(0.7, 300))
    -- well below it the price is 3 (1 + 20 x 0.4) = 27 J/J: not the motor
    check("ecms well below its target does not use the motor", ecms_mode(0.3, 300) ~= "motor",
        ecms_mode(0.3, 300))
    -- braking below the target: storing air is a gain, cut-off a zero
    check("ecms brakes with the pump below its target", ecms_mode(0.3, -800) == "pump", ecms_mode(0.3, -800))
end

-- 3c. ecms, a conventional car braking gently: each gear's fuel is the partial cut-off of
--     docs/model.md 3.7 (between the cut-off torque T_c and the least fired torque T_min the
--     fuel is cut in the fraction f = (T_min - T) / (T_min - T_c) of the cycles, so it burns
--     (1 - f) of the fuel at T_min), and the strategy takes the gear that burns least.  At
--     40 km/h and -300 N that is a higher gear than the cost with f and 1 - f swapped would
--     pick (checked here, so the case tells the two apart).
do
    local v, force = 40 * KMH, -300
    local function partial_cut_fuel(g, swapped)
        local k = veh.gear_ratios[g] / veh.wheel_radius
        local w = veh.gear_ratios[g] * v / veh.wheel_radius
        if w < 1000 * RPM or w > 6000 * RPM then return nil end
        local torque = force * veh.driveline_efficiency / k
        local lo = model:envelope("conventional", w)   -- T_min, the least fired torque
        local tc = model:envelope("cutoff", w)
        if torque >= lo or torque <= tc then return nil end -- not a partial cut in this gear
        local at_min = assert(model:solve("conventional", w, 1e5, 300, lo))
        local f = (lo - torque) / (lo - tc)
        return (swapped and f or 1 - f) * at_min.fuel_rate
    end
    local function cheapest(swapped)
        local best, bg = math.huge, nil
        for g = 1, #veh.gear_ratios do
            local q = partial_cut_fuel(g, swapped)
            if q and q < best then best, bg = q, g end
        end
        return bg
    end
    local want, swapped = cheapest(false), cheapest(true)
    check("ecms partial cut-off: the case tells the fuel fraction from its complement",
        want and swapped and want ~= swapped, tostring(want) .. " vs " .. tostring(swapped))
    local strat = airhybrid.strategies.ecms {}
    local m, g = strat.step(state { charging_valve = false, speed = v, target_speed = v,
        force = force, gear = 3 })
    check("ecms partial cut-off: the gear that burns least", m == "conventional" and g == want,
        tostring(m) .. " in " .. tostring(g) .. ", want " .. tostring(want))
end

-- 4. the state inside a step against its definitions, and float gears.
local r_gas = engine_tbl.gas_constant or 288
local gamma = engine_tbl.gamma or 1.4
local function scenario(strategy, cycle)
    return {
        name = "state_check",
        engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
        cycle = cycle or { name = "cruise", time = { 0, 20, 40, 60 },
            speed = { 0, 100 * KMH, 100 * KMH, 0 } },
        strategy = strategy, dt = 0.1,
    }
end
do
    local tank = P.tank()
    local V, pmax = tank.volume, nil
    local worst = { soc = 0, soc_pressure = 0, soc_exergy = 0 }
    local gears_seen = {}
    local steps = 0
    local limits_ok = true
    local strat = {
        step = function(s)
            steps = steps + 1
            pmax = s.tank_max_pressure
            -- the limits as the scenario gives them (Table II's engine: p_i 10^1.4)
            limits_ok = limits_ok and s.tank_min_pressure == tank.min_pressure
                and math.abs(pmax - 1e5 * 10 ^ 1.4) < 1e-6
            local T0, p0 = 300, engine_tbl.intake_pressure or 1e5
            local cv, cp = r_gas / (gamma - 1), gamma * r_gas / (gamma - 1)
            local m, T, p = s.tank_mass, s.tank_temperature, s.tank_pressure
            local soc = m * r_gas * T0 / (pmax * V)
            local x = m * (cv * (T - T0) + p0 * r_gas * (T / p - T0 / p0)
                - T0 * (cp * math.log(T / T0) - r_gas * math.log(p / p0)))
            local xfull = pmax * V * (math.log(pmax / p0) - 1 + p0 / pmax)
            local e1 = math.abs(s.soc - soc) / soc
            local e2 = math.abs(s.soc_pressure - p / pmax)
            local e3 = math.abs(s.soc_exergy - x / xfull)
            if e1 > worst.soc then worst.soc = e1 end
            if e2 > worst.soc_pressure then worst.soc_pressure = e2 end
            if e3 > worst.soc_exergy then worst.soc_exergy = e3 end
            if s.speed < 0.01 and s.target_speed < 0.01 then return "off", 1.0 end
            local g = airhybrid.shift(s, 1000 * RPM, 2500 * RPM) + 0.0 -- a float gear
            gears_seen[g] = true
            -- pump when braking, undercharge while driving: the tank's state moves
            if s.force < 0 then return "pump", g, { fallback = "conventional" } end
            return "undercharge", g, { fallback = "conventional" }
        end,
    }
    local ok, res = pcall(airhybrid.run, scenario(strat))
    check("a run with float gears 1.0 .. 5.0 succeeds", ok, res)
    check("it reached first and top gear as floats", gears_seen[1.0] and gears_seen[5.0])
    check("it ran every step", steps >= 599, steps)
    check("s.tank_min_pressure, s.tank_max_pressure = the scenario's (0.2 MPa, 2.5119 MPa)", limits_ok)
    check("s.soc = m r T_a / (p_max V)", worst.soc < 1e-12, worst.soc)
    check("s.soc_pressure = p / p_max", worst.soc_pressure < 1e-12, worst.soc_pressure)
    check("s.soc_exergy = X / X(full tank at T_a)", worst.soc_exergy < 1e-9, worst.soc_exergy)
    if ok then check("the tank moved", res.tank_max_pressure_Pa > res.tank_min_pressure_Pa * 1.05) end

    local frac = { step = function(s)
        if s.speed < 0.01 and s.target_speed < 0.01 then return "off", 1 end
        return "conventional", 2.5
    end }
    local ok2, msg = pcall(airhybrid.run, scenario(frac))
    check("a fractional gear 2.5 is refused", not ok2 and tostring(msg):find("whole number", 1, true),
        msg)
    local over = { step = function() return "conventional", 6.0 end }
    local ok3, msg3 = pcall(airhybrid.run, scenario(over))
    check("gear 6.0 of 5 is refused", not ok3 and tostring(msg3):find("whole number", 1, true), msg3)
end

-- 5. the engine model's rates and argument order.
do
    local w = 2000 * RPM
    local op = model:solve("conventional", w, 1e5, 300, 60)
    check("conventional: fuel_rate = fuel w / (4 pi)", near(op.fuel_rate, op.fuel * w / (4 * math.pi), 1e-12))
    check("conventional: power = T w", near(op.power, op.torque * w, 1e-12))
    local pump = model:solve("pump", w, 1.5e6, 300, -50)
    check("pump: tank_rate = tank_mass w / (2 pi)", near(pump.tank_rate, pump.tank_mass * w / (2 * math.pi), 1e-12))
    check("pump: tank_power = tank_enthalpy w / (2 pi) > 0 (into the tank)",
        near(pump.tank_power, pump.tank_enthalpy * w / (2 * math.pi), 1e-12) and pump.tank_power > 0)
    -- the exergy the pump's air brings the tank, per cycle and per second: at T_t = T_0 (the
    -- intake's 300 K) the isothermal flow exergy dm r T_0 ln(p_t/p_i), r = 288 J/(kg K) and
    -- p_i = 0.1 MPa (docs/model.md 6), positive into the tank
    check("pump at T_t = T_0: tank_exergy = dm r T_0 ln(p_t/p_i) > 0",
        near(pump.tank_exergy, pump.tank_mass * 288 * 300 * math.log(1.5e6 / 1e5), 1e-12)
        and pump.tank_exergy > 0, pump.tank_exergy)
    check("pump: tank_exergy_rate = tank_exergy w / (2 pi)",
        near(pump.tank_exergy_rate, pump.tank_exergy * w / (2 * math.pi), 1e-12))
    local uc = model:solve("undercharge", w, 1.5e6, 300, 200)
    check("undercharge: tank_exergy_rate = tank_exergy w / (4 pi) > 0 (four-stroke)",
        near(uc.tank_exergy_rate, uc.tank_exergy * w / (4 * math.pi), 1e-12)
        and uc.tank_exergy_rate > 0, uc.tank_exergy_rate)
    -- the pump's indicated work: brake torque plus friction, per revolution
    check("pump: work = (T + T_f) 2 pi", near(pump.work, (pump.torque + pump.friction_torque) * 2 * math.pi, 1e-12))
    local motor = model:solve("motor", w, 1.5e6, 300, 50)
    check("motor at (p_t = 1.5 MPa, T_t = 300 K) delivers 50 N m", motor and near(motor.torque, 50, 1e-9),
        motor and motor.torque)
    check("motor: tank_power < 0 (out of the tank)", motor and motor.tank_power < 0)
    check("motor: tank_exergy_rate < 0 (out of the tank), tank_exergy w / (2 pi)",
        motor and motor.tank_exergy_rate < 0
        and near(motor.tank_exergy_rate, motor.tank_exergy * w / (2 * math.pi), 1e-12))
    -- a warmer tank: same pressure, less mass per stroke for the same work (eqs 3, 5)
    local warm = model:solve("motor", w, 1.5e6, 400, 50)
    check("motor: a warmer tank draws less mass", warm and warm.tank_rate > motor.tank_rate,
        warm and warm.tank_rate)
end

-- 6. The state read sparsely (script_strategy.c writes a field into the state only once the
--    strategy has read it, and from then on whenever it changes): what a strategy sees must
--    not depend on when it first reads a field or how seldom it reads it.  A run whose
--    strategy reads all 21 per-step fields every step is the reference; a second run makes
--    the same decisions (from the same fields) and reads each other field first at its own
--    step, then only every 5th step: every value it reads equals the reference's at that step
--    (a field written late, or not kept current, gives an old value); pairs(s) in the sparse
--    run lists every field, with the reference's values.
do
    local fields = { "t", "dt", "speed", "target_speed", "target_accel", "grade", "force", "power",
        "engine_speed", "tank_pressure", "tank_temperature", "tank_mass", "soc", "soc_pressure",
        "soc_exergy", "distance", "fuel_mass", "step", "gear", "mode", "clutch" }

    -- the decision, from speed, target_speed, force, gear, engine_speed: the tank moves both ways
    local function decide(s)
        if s.speed < 0.01 and s.target_speed < 0.01 then return "off", 1 end
        local g = airhybrid.shift(s, 1000 * RPM, 2500 * RPM)
        if s.force < 0 then return "pump", g, { fallback = "conventional" } end
        return "undercharge", g, { fallback = "conventional" }
    end

    local function sparse_scenario(strategy)
        return {
            name = "state_reads", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
            cycle = airhybrid.cycles.points({ { 0, 0 }, { 15, 15 }, { 30, 15 }, { 40, 0 }, { 45, 0 },
                { 55, 12 }, { 60, 0 } }, { unit = "mps" }),
            strategy = strategy, dt = 0.5,
        }
    end

    local ref, n_steps = {}, 0
    local ok, err = pcall(airhybrid.run, sparse_scenario(function(s)
        n_steps = n_steps + 1
        local row = {}
        for _, k in ipairs(fields) do row[k] = s[k] end
        ref[n_steps] = row
        return decide(s)
    end))
    check("the reference run", ok, err)

    local seen, listed, k_step = {}, nil, 0
    ok, err = pcall(airhybrid.run, sparse_scenario(function(s)
        k_step = k_step + 1
        for i, k in ipairs(fields) do
            if k_step >= 3 * i and (k_step - 3 * i) % 5 == 0 then
                seen[#seen + 1] = { k_step, k, s[k] }
            end
        end
        if k_step == 40 then
            listed = {}
            for k, v in pairs(s) do listed[k] = v end
        end
        return decide(s)
    end))
    check("the sparse run", ok, err)
    check("both runs took the same steps", k_step == n_steps and n_steps > 100, k_step)

    local bad, first_bad = 0, nil
    for _, r in ipairs(seen) do
        local want = ref[r[1]] and ref[r[1]][r[2]]
        if r[3] ~= want then
            bad = bad + 1
            first_bad = first_bad or ("step %d: s.%s = %s, the reference %s"):format(r[1], r[2],
                tostring(r[3]), tostring(want))
        end
    end
    check(("%d sparse reads equal the reference's"):format(#seen), bad == 0 and #seen > 200, first_bad)
    -- the fields that change along the run were read after they changed
    local changed = 0
    for _, k in ipairs({ "t", "distance", "fuel_mass", "tank_pressure", "step", "mode", "gear" }) do
        local first, later
        for _, r in ipairs(seen) do
            if r[2] == k then
                if first == nil then first = r[3] elseif r[3] ~= first then later = true end
            end
        end
        if later then changed = changed + 1 end
    end
    check("the sparse reads saw t, distance, fuel, tank, step, mode and gear change", changed == 7,
        changed)

    local missing, wrong = {}, {}
    for _, k in ipairs(fields) do
        if listed == nil or listed[k] == nil then missing[#missing + 1] = k
        elseif listed[k] ~= ref[40][k] then wrong[#wrong + 1] = k end
    end
    check("pairs(s) at step 40 lists every field", #missing == 0, table.concat(missing, ", "))
    check("pairs(s) at step 40 gives the reference's values", #wrong == 0, table.concat(wrong, ", "))
    check("pairs(s) lists the constants too", listed and listed.wheel_radius == P.vehicle().wheel_radius)
end

-- 7. strategy.reads: the listed fields come as arguments after s, in the listed order, each
--    the value s gives at that step (here all 21, shuffled, against s, and dt against the
--    scenario's); a wrong list is refused by name before the run.
do
    local all = { "clutch", "t", "soc_exergy", "speed", "mode", "dt", "fuel_mass", "step",
        "target_speed", "grade", "gear", "force", "power", "engine_speed", "tank_pressure",
        "tank_temperature", "tank_mass", "soc", "soc_pressure", "target_accel", "distance" }
    local calls, bad, first_bad = 0, 0, nil
    local r_ok, r_err = pcall(airhybrid.run, {
        name = "reads", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(), dt = 0.5,
        cycle = airhybrid.cycles.points({ { 0, 0 }, { 15, 15 }, { 30, 0 } }, { unit = "mps" }),
        strategy = {
            reads = all,
            step = function(s, ...)
                calls = calls + 1
                local args = table.pack(...)
                if args.n ~= #all then bad = bad + 1 end
                for i, k in ipairs(all) do
                    if args[i] ~= s[k] then
                        bad = bad + 1
                        first_bad = first_bad or ("step %d: argument %d (%s) = %s, s.%s = %s")
                            :format(calls, i, k, tostring(args[i]), k, tostring(s[k]))
                    end
                end
                if args[6] ~= 0.5 then bad = bad + 1 end
                if s.speed < 0.01 and s.target_speed < 0.01 then return "off", 1 end
                local g = airhybrid.shift(s, 1000 * RPM, 2500 * RPM)
                if s.force < 0 then return "pump", g, { fallback = "conventional" } end
                return "undercharge", g, { fallback = "conventional" }
            end,
        },
    })
    check("a run with all 21 fields as arguments", r_ok, r_err)
    check(("every argument of %d steps is the field s gives"):format(calls),
        bad == 0 and calls >= 60, first_bad or bad)
    local function refused(reads, want)
        local ok, e = pcall(airhybrid.run, {
            engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(), dt = 0.5,
            cycle = airhybrid.cycles.points({ { 0, 0 }, { 5, 5 } }, { unit = "mps" }),
            strategy = { reads = reads, step = function() return "conventional", 1 end },
        })
        return not ok and tostring(e):find(want, 1, true) ~= nil, e
    end
    check("reads must be a list", refused("speed",
        'strategy.reads = "speed" is not allowed: a list of the state\'s fields is (of t, dt,'))
    check("a misspelt field is refused with the nearest name", refused({ "speed", "forse" },
        'strategy.reads[2] = "forse" is not allowed (did you mean force?): the fields a step '
        .. "function may take as arguments are t, dt, speed,"))
    check("a constant is not a step field", refused({ "wheel_radius" },
        'strategy.reads[1] = "wheel_radius" is not allowed: the fields'))
    check("a field listed twice is refused", refused({ "speed", "gear", "speed" },
        "strategy.reads lists speed twice (at 1 and 3): list each field once"))
end

print(("%d ok, %d failed"):format(n_ok, n_fail))
if n_fail > 0 then error(n_fail .. " check(s) failed") end
