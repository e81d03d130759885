-- The paper's hybrid car with the 1 L engine it recommends (section 5.3) and the same 50 L
-- tank: everything else is paper_hybrid.lua.  Compared with its conventional 1 L twin, so that
-- the hybrid's saving is not credited with the downsizing, and with the 2 L hybrid.
local s = dofile("paper_hybrid.lua")
s.name = "downsized_1l_hybrid"
s.description = "Hybrid pneumatic-combustion 1 L engine, 50 L tank, 800 kg car, NEDC"
s.engine.displacement = 1.0e-3 -- m^3

s.expect = {
    -- follows the NEDC: 31.4 kW asked, ~37 kW at hand (downsized_1l_conventional.lua), and
    -- supercharging can add more, so never behind the trace
    max_speed_error_mps = { max = 2 / 3.6 },
    trace_miss_steps = 0,
    distance_m = { 11013.19, abs = 1 },
    energy_balance_residual = { 0, abs = 1e-6 },
    wheel_positive_energy_J = { 3.0526e6, rel = 0.02 },
    -- SAE J1711 charge-sustaining: |tank energy change| <= 1 % of the fuel energy
    charge_balance = { min = -0.01, max = 0.01 },
    -- tank between p_i and p_i (V_M/V_m)^gamma (paper_hybrid.lua): the ratio, not the
    -- displacement, sets the pump's ceiling
    tank_min_pressure_Pa = { min = 0.1e6 },
    -- p_max = 2.5119 MPa plus at most one step of pump work heating the tank
    -- (paper_hybrid.lua: 62 kPa)
    tank_max_pressure_Pa = { max = 2.5119e6 + 62e3 },
    time_in_mode_s = { off = { cycle = "idle_time_s", difference = { min = -0.1 } } },
    -- Against the 1 L conventional car: the engine is off through the 280 s at rest, where the
    -- conventional 1 L idles against eq 51's friction at 800 rpm, 0.94 bar x 1 L x 800/120 s^-1
    -- = 0.63 kW, paid at <= 48 % indicated efficiency: >= 1.3 kW x 280 s = 0.37 MJ saved.
    { compare = "downsized_1l_conventional.lua", field = "fuel_energy_J",
      difference = { max = -0.36e6 } },
    -- Against the 2 L hybrid: the same rules over the same trace, friction (eq 51, in bar)
    -- halved with the displacement while the engine turns: at least the 2 L hybrid's friction
    -- work saved at the crank, about 1.9 MJ, in fuel (at least 1:1, the efficiency being below
    -- 1).  Bound at 1.5 MJ for the different mode times.  The paper expects the friction and
    -- thermodynamic gains; it gives no figure.
    { compare = "paper_hybrid.lua", field = "fuel_energy_J", difference = { max = -1.5e6 } },
    { compare = "paper_hybrid.lua", field = "friction_work_J", ratio = { max = 0.6 } },
}
return s
