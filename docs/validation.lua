-- Regenerates the numbers of docs/validation.md:
--     ./build/airhybrid lua --trust docs/validation.lua
-- (--trust: it reads the scenarios beside this directory.)  Both load-control models of the
-- combustion modes, the paper's rules in both braking readings, and the A-ECMS strategy with
-- its fair conventional baseline.
local airhybrid = require "airhybrid"
-- dofile resolves relative paths against this file
local scen = "../scenarios/"

local function load(name, control)
    local s = dofile(scen .. name)
    s.engine.load_control = control
    return s
end

local function row(label, r, base)
    local saving = base and 100 * (1 - r.fuel_energy_J / base.fuel_energy_J) or 0
    print(("| %-34s | %6.2f | %5.3f | %5.2f | %6.1f | %3d | %6.1f | %6.1f | %5.2f | %6.2f "
        .. "| %5.2f→%5.2f | %+6.3f | %6.2f |"):format(
        label, r.fuel_energy_J / 1e6, r.fuel_mass_kg, r.effective_work_J / 1e6,
        r.brake_energy_J / 1e3, r.brake_events, r.clutch_slip_energy_J / 1e3,
        r.recovered_braking_energy_J / 1e3, 100 * r.efficiency, r.fuel_consumption_l_per_100km,
        (r.tank_initial_pressure_Pa or 0) / 1e6, (r.tank_final_pressure_Pa or 0) / 1e6,
        100 * (r.charge_balance or 0), saving))
end

for _, control in ipairs { "throttle", "quality" } do
    print(("\n### load control: %s\n"):format(control))
    print("| run | fuel MJ | fuel kg | mech MJ | brake kJ | events | slip kJ | recovered kJ | eff % "
        .. "| L/100km | tank MPa | charge % | saving % |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: |")
    local conv = airhybrid.run(load("paper_conventional.lua", control))
    row("paper conventional", conv)
    local modes = {}
    for _, name in ipairs { "paper_hybrid.lua", "paper_hybrid_friction_braking.lua" } do
        local r = airhybrid.run(load(name, control))
        row(name:gsub("%.lua$", ""), r, conv)
        modes[#modes + 1] = { name, r }
    end
    local econv = airhybrid.run(load("ecms_conventional.lua", control))
    row("ecms conventional (saving vs paper)", econv, conv)
    local ehyb = airhybrid.run(load("ecms_hybrid.lua", control))
    row("ecms hybrid (saving vs ecms conv)", ehyb, econv)
    modes[#modes + 1] = { "ecms_hybrid", ehyb }
    print("\ntime in mode (s):\n")
    print("| run | off | idle | cutoff | conventional | motor | pump | supercharge | undercharge | slip | brakes |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    local all = { { "paper_conventional", conv }, { "ecms_conventional", econv } }
    for _, m in ipairs(modes) do all[#all + 1] = m end
    for _, m in ipairs(all) do
        local t = m[2].time_in_mode_s
        print(("| %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |"):format(
            m[1]:gsub("%.lua$", ""), t.off, t.idle, t.cutoff, t.conventional, t.motor, t.pump,
            t.supercharge, t.undercharge, m[2].clutch_slip_time_s, m[2].brake_time_s))
    end
end

-- engine braking available in overrun (fuel cut), at the wheels, per gear at 2000 rpm
local e = airhybrid.engine_model(airhybrid.presets.engine())
local v = airhybrid.presets.vehicle()
print("\nengine braking in overrun at 2000 rpm:")
local t = e:envelope("cutoff", 2000 * airhybrid.RPM)
for g, k in ipairs(v.gear_ratios) do
    print(("  gear %d: %.1f N m at the crank, %.0f N at the wheels (%.2f m/s^2 on 800 kg)"):format(
        g, t, k * t / (v.driveline_efficiency * v.wheel_radius),
        -k * t / (v.driveline_efficiency * v.wheel_radius) / v.mass))
end
