-- The paper's conventional car with the engine halved to 1 L (section 5.3: "the engine should
-- be downsized to a one-liter displacement"), the conventional twin of downsized_1l_hybrid.lua:
-- everything else is paper_conventional.lua (Table I-III, the same gear and clutch rules).
local s = dofile("paper_conventional.lua")
s.name = "downsized_1l_conventional"
s.description = "Conventional 1 L engine, 800 kg car, NEDC"
s.engine.displacement = 1.0e-3 -- m^3

s.expect = {
    -- Can a 1 L engine still drive the NEDC?  The hardest point (end of EUDC op 16) needs
    -- 31.4 kW at the crank (paper_conventional.lua).  At 120 km/h in 5th the engine turns
    -- 33.3 m/s x 2.84 / 0.282 m = 336 rad/s (3209 rpm); at wide-open throttle it traps about
    -- 1.2 g of air per cycle (0.1 MPa, 300 K, 1 L), burns 1.2/14.6 = 0.082 g of fuel, releases
    -- 0.8 x 0.082 g x 42.5 MJ/kg = 2.8 kJ, of which the ideal dual cycle at ratio 10 turns about
    -- 55 % into work: IMEP 15 bar, less 1.6 bar of friction (eq 51 at 3209 rpm), 110 N m,
    -- 37 kW > 31.4 kW.  So it follows the trace within R83's +-2 km/h and never falls behind.
    max_speed_error_mps = { max = 2 / 3.6 },
    trace_miss_steps = 0,
    distance_m = { 11013.19, abs = 1 },
    energy_balance_residual = { 0, abs = 1e-6 },
    wheel_positive_energy_J = { 3.0526e6, rel = 0.02 }, -- the same car on the same trace
    -- Same speeds, same gears (the shift rule reads engine speed only), same idle speed, so the
    -- engine turns exactly as the 2 L one did; FMEP (eq 51) is in bar, so the friction work
    -- scales with the displacement: half of the 2 L car's.  1 % for mode-boundary steps.
    { compare = "paper_conventional.lua", field = "friction_work_J", ratio = { 0.5, rel = 0.01 } },
    -- The friction work halves (2.1 MJ at the crank over the NEDC for the 2 L: 2 L x FMEP ~1.2
    -- bar x revolutions/2 ~ 4.2 MJ) and what is left is paid at an indicated efficiency at
    -- least the 2 L's (the small engine runs less throttled) and at most 48 %: the fuel falls
    -- by at least 2.1 MJ / 0.48 = 4.4 MJ.  Bound at 4 MJ.
    { compare = "paper_conventional.lua", field = "fuel_energy_J", difference = { max = -4.0e6 } },
    time_in_mode_s = { idle = { cycle = "idle_time_s", difference = { min = -0.1 } } },
}
return s
