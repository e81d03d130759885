---@meta airhybrid
-- LuaLS (lua-language-server) annotations for the airhybrid module, the scenario table, the
-- strategy's state and what a strategy returns.  Never loaded at run time: point the editor's
-- `workspace.library` at this folder (docs/scripting.md, "Editor support").  SI units
-- throughout (Pa, K, m^3, kg, J, s, m/s, rad/s).

---@alias airhybrid.Mode
---| "off"          # engine stopped, declutched
---| "idle"         # fired at zero torque, declutched
---| "cutoff"       # motored, no fuel
---| "conventional" # four-stroke spark ignition
---| "motor"        # pneumatic motor, two-stroke (needs engine.charging_valve)
---| "pump"         # pneumatic pump, two-stroke: regenerative braking
---| "supercharge"  # tank air added to the charge, four-stroke
---| "undercharge"  # part of the charge pushed into the tank while firing

---@alias airhybrid.Clutch "open"|"engaged"|"slipping"

---@class airhybrid.Friction Bidan eq 51: FMEP in bar with N in 1000 rpm
---@field a number bar (0.776)
---@field b number bar per 1000 rpm (0.189)
---@field c number bar per (1000 rpm)^2 (0.0209)

---@class airhybrid.Engine Table I
---@field displacement number m^3, V_M - V_m
---@field compression_ratio number V_M / V_m
---@field gas_constant number J/(kg K)
---@field gamma number c_p / c_v
---@field intake_pressure number Pa, wide-open throttle
---@field intake_temperature number K
---@field exhaust_pressure number Pa
---@field lhv number J/kg
---@field combustion_efficiency number eta_c, eq 33
---@field eps_v number heat fraction at constant volume, eq 34
---@field friction airhybrid.Friction
---@field idle_speed number rad/s
---@field max_speed? number rad/s (default 6000 rpm)
---@field afr_stoich? number
---@field afr_rich? number
---@field load_control? "throttle"|"quality"
---@field throttle_min_pressure? number Pa
---@field peak_pressure_limit? number Pa
---@field backflow_temperature? number K
---@field charging_valve? boolean a hybrid engine (default true)

---@class airhybrid.Tank Table II
---@field volume number m^3
---@field pressure number Pa, initial
---@field temperature number K, initial
---@field max_pressure? number Pa (default p_i eps^gamma)
---@field min_pressure? number Pa (default 0.2e6)
---@field wall_conductance? number W/K (default 0, adiabatic)
---@field ambient_temperature? number K (default the intake temperature)

---@class airhybrid.Vehicle Table III
---@field mass number kg
---@field rolling_coefficient number
---@field frontal_area number m^2
---@field drag_coefficient number
---@field air_density number kg/m^3
---@field wheel_radius number m
---@field gear_ratios number[] overall engine-to-wheel ratios, descending
---@field driveline_efficiency number
---@field gravity? number m/s^2 (default 9.81)

---@class airhybrid.Driveline
---@field clutch_slip_speed? number rad/s (default 1000 rpm)
---@field fuel_cutoff? boolean overrun fuel cut-off (default true)

---@class airhybrid.Driver
---@field response_time? number s (0: dead-beat)
---@field integral_time? number s (0: no integral action)

---@class airhybrid.Cycle a driving cycle, linear between samples
---@field name? string
---@field time number[] s, strictly increasing
---@field speed number[] m/s, >= 0
---@field grade? number[] rise over run

---@class airhybrid.CycleFn a cycle sampled from a function at the time step
---@field fn fun(t: number): number, number?
---@field duration number s

---@class airhybrid.Controls valve events and load instead of the solved ones (SI)
---@field charging_close? number m^3
---@field charging_close_pressure? number Pa
---@field charging_open? number m^3
---@field intake_close? number m^3
---@field exhaust_open? number m^3
---@field exhaust_close? number m^3
---@field intake_pressure? number Pa
---@field fuel_mass? number kg per cycle

---@class airhybrid.Options the optional third return value of a strategy
---@field fallback? airhybrid.Mode the mode to run when the asked one cannot
---@field strict? boolean a torque outside the envelope is an error
---@field controls? airhybrid.Controls
---@field log? table<string, number> the strategy's own signals (names fixed by the first step; docs/scripting.md)

---@class airhybrid.Decision: airhybrid.Options a strategy's answer as one table
---@field mode airhybrid.Mode
---@field gear integer

---@class airhybrid.State the strategy's view of the step (read-only, the same object each step)
---@field t number s, the step runs from t to t + dt
---@field dt number s
---@field step integer
---@field speed number m/s now
---@field target_speed number m/s, what the trace asks for at t + dt
---@field target_accel number m/s^2 over the step
---@field grade number rise over run
---@field force number N demanded at the wheels
---@field power number W demanded at the wheels
---@field engine_speed number rad/s in the current gear
---@field gear integer
---@field n_gears integer
---@field gear_ratios number[]
---@field mode airhybrid.Mode the previous step's actual mode
---@field clutch airhybrid.Clutch the previous step's clutch
---@field tank_pressure number Pa
---@field tank_temperature number K
---@field tank_mass number kg
---@field soc number state of charge on mass
---@field soc_pressure number state of charge on pressure
---@field soc_exergy number state of charge on exergy
---@field tank_min_pressure number Pa
---@field tank_max_pressure number Pa
---@field distance number m so far
---@field fuel_mass number kg so far
---@field mass number kg, the vehicle
---@field wheel_radius number m
---@field driveline_efficiency number
---@field idle_speed number rad/s
---@field max_speed number rad/s
---@field clutch_slip_speed number rad/s
---@field charging_valve boolean a hybrid engine
---@field engine airhybrid.EngineModel
---@field cycle airhybrid.CycleView the run's resolved driving cycle (read-only)
local State = {}
---The trace ahead: from the step's end (s.t + s.dt) over horizon_s seconds, clamped at the
---cycle's end; without step_s on the run's own step grid (speeds[1] == s.target_speed).
---@param horizon_s number s, >= 0
---@param step_s? number s, > 0 (default: the run's steps)
---@return number[] times s
---@return number[] speeds m/s
---@return number[] grades rise over run
function State:preview(horizon_s, step_s) end

---@class airhybrid.CycleView the resolved driving cycle, a read-only view over the program's arrays
---@field time number[] s, samples 1..n
---@field speed number[] m/s
---@field grade number[] rise over run (0 on a flat cycle)
---@field n integer samples
---@field duration number s
---@field t_start number s
---@field t_end number s
---@field has_grade boolean
local CycleView = {}
---Speed (m/s) at time t, linear between samples, held at the ends.
---@param t number s
---@return number
function CycleView:speed_at(t) end
---Grade at time t, linear between samples, held at the ends.
---@param t number s
---@return number
function CycleView:grade_at(t) end

---@alias airhybrid.StepFn fun(s: airhybrid.State, ...: number|integer|string): (airhybrid.Mode|airhybrid.Decision), integer?, airhybrid.Options?

---@class airhybrid.Strategy
---@field name? string
---@field step airhybrid.StepFn
---@field reads? string[] state fields passed to step after s, in this order (docs/scripting.md)
---@field init? fun(self: airhybrid.Strategy, scenario: airhybrid.Scenario, cycle: airhybrid.CycleView) called once before the run

---@class airhybrid.Scenario what a scenario file returns
---@field name? string default: the file name
---@field description? string
---@field engine airhybrid.Engine
---@field tank? airhybrid.Tank required when engine.charging_valve is true
---@field vehicle airhybrid.Vehicle
---@field driveline? airhybrid.Driveline
---@field driver? airhybrid.Driver
---@field cycle airhybrid.Cycle|airhybrid.CycleFn|string a table, a shipped name or a cycle file
---@field strategy airhybrid.Strategy|airhybrid.StepFn
---@field dt? number s (default 0.1)
---@field allow_coarse_dt? boolean a dt larger than the cycle's sample spacing
---@field expect_trace_misses? boolean the car is meant not to follow its trace: no warning, no test failure
---@field expect? table expectations for `airhybrid test` (docs/scenarios.md)
---@field report? airhybrid.ReportOptions what `airhybrid run --report` draws of this run

---@class airhybrid.ReportOptions
---@field signals? string[] 1 to 3 logged signals the signals figure draws, in this order (`run --signals` wins)

---@class airhybrid.OperatingPoint
---@field mode airhybrid.Mode
---@field fit "exact"|"clamped_max"|"clamped_min"
---@field torque number N m, brake
---@field indicated_torque number N m
---@field friction_torque number N m
---@field power number W
---@field work number J per cycle
---@field fuel number kg per cycle
---@field tank_mass number kg per cycle, + into the tank
---@field tank_enthalpy number J per cycle
---@field heat number J per cycle
---@field peak_pressure number Pa
---@field fuel_rate number kg/s
---@field tank_rate number kg/s
---@field tank_power number W, + into the tank: tank_enthalpy per second
---@field tank_exergy number J per cycle, + into the tank: the tank's exergy change, dead state the intake (p_i, T_i) (docs/model.md 6); 0 when no air flows
---@field tank_exergy_rate number W, + into the tank: tank_exergy per second (times w / (2 pi revolutions))
---@field revolutions number per cycle
---@field controls airhybrid.Controls the valve events / throttle / fuel that deliver it

---@class airhybrid.CyclePoint
---@field label string
---@field p number Pa
---@field V number m^3
---@field T number K
---@field m number kg
---@field process string
---@field work number J

---@class airhybrid.IdealCycle one cycle of a mode (per cycle, not per second)
---@field work number J delivered to the crankshaft (indicated)
---@field fuel number kg
---@field heat number J released into the gas by combustion (eq 33)
---@field tank_mass number kg into the tank, net (negative: drawn from it)
---@field tank_enthalpy number J into the tank, net (air leaving it carries h(T_t))
---@field tank_in_temperature number K, the mean temperature of the air entering the tank (eq 53's T_c); NaN when none enters
---@field intake_mass number kg drawn from the intake, net
---@field exhaust_mass number kg sent to the exhaust, net
---@field peak_pressure number Pa
---@field peak_temperature number K
---@field entropy_generated number J/K, >= 0
---@field imep number Pa, indicated mean effective pressure: work / swept volume
---@field efficiency number
---@field specific_work number J/kg
---@field specific_mass number kg/J
---@field revolutions integer crank revolutions per cycle: 1 (two-stroke modes) or 2
---@field over_peak_limit boolean the cycle's peak pressure is above the engine's limit (it is still returned)
---@field points airhybrid.CyclePoint[]

---@class airhybrid.EngineModel what the engine can do and what it costs
local EngineModel = {}
---Least and greatest brake torque (N m) in a mode at engine speed w (rad/s).
---@param mode airhybrid.Mode
---@param w number rad/s
---@param p_t? number Pa (default 2e6)
---@param T_t? number K (default 300)
---@return number|nil min N m, or nil
---@return number|string max N m, or the reason
function EngineModel:envelope(mode, w, p_t, T_t) end
---The operating point for a brake torque, clamped to the envelope.
---@param mode airhybrid.Mode
---@param w number rad/s
---@param p_t number Pa
---@param T_t number K
---@param torque number N m
---@return airhybrid.OperatingPoint|nil
---@return string? reason
function EngineModel:solve(mode, w, p_t, T_t, torque) end
---The operating point of explicit valve events.
---@param mode airhybrid.Mode
---@param w number rad/s
---@param p_t number Pa
---@param T_t number K
---@param controls airhybrid.Controls
---@return airhybrid.OperatingPoint|nil
---@return string? reason
function EngineModel:apply(mode, w, p_t, T_t, controls) end
---One ideal cycle of a mode.
---@param mode airhybrid.Mode
---@param opts? table tank_pressure, tank_temperature and controls
---@return airhybrid.IdealCycle
function EngineModel:cycle(mode, opts) end
---Friction torque, eq 51 (N m).
---@param w number rad/s
---@return number
function EngineModel:friction(w) end
---p_i eps^gamma (Pa).
---@return number
function EngineModel:max_tank_pressure() end

---@class airhybrid.Summary the summary of a run, with the field names of `airhybrid run --json`
---(src/drive/sim.c, ah_summary_fields; tests/lua_trusted/test_annotations.lua checks both ways)
---@field scenario string
---@field steps integer
---@field duration_s number s
---@field distance_m number m
---@field fuel_mass_kg number kg
---@field fuel_energy_J number J, fuel mass x lower heating value
---@field fuel_consumption_l_per_100km number? L/100 km (nil when the car did not move)
---@field effective_work_J number J at the crank
---@field efficiency number? effective work / fuel energy (nil without fuel)
---@field engine_brake_work_J number J absorbed by the engine (motored, pumping)
---@field indicated_work_J number J
---@field friction_work_J number J, eq 51
---@field wheel_positive_energy_J number J the wheels asked for
---@field wheel_negative_energy_J number J the wheels gave back (braking, coasting)
---@field brake_energy_J number J into the friction brakes
---@field clutch_slip_energy_J number J
---@field driveline_loss_J number J
---@field rolling_energy_J number J
---@field aero_energy_J number J
---@field grade_energy_J number J
---@field kinetic_energy_change_J number J, end - start
---@field exhaust_energy_J number J
---@field combustion_loss_J number J
---@field tank_energy_change_J number J, end - start (0 without a tank)
---@field tank_wall_heat_J number J through the tank's wall
---@field recovered_braking_energy_J number J of braking put into the tank
---@field pump_wheel_energy_J number J the pump took from the wheels
---@field energy_balance_residual number fraction of the fuel energy not booked
---@field time_in_mode_s table<airhybrid.Mode, number> s by mode
---@field fuel_energy_in_mode_J table<airhybrid.Mode, number> J by mode
---@field distance_in_mode_m table<airhybrid.Mode, number> m by mode
---@field steps_in_mode table<airhybrid.Mode, integer> steps by mode
---@field energy_by_loss_kind_J airhybrid.LossKinds the losses grouped by kind (docs/model.md, section 8)
---@field clutch_slip_time_s number s
---@field brake_time_s number s with the friction brakes on
---@field brake_events integer
---@field trace_miss_time_s number s
---@field trace_miss_steps integer
---@field clamped_steps integer
---@field fallback_steps integer steps that ran the decision's fallback mode
---@field over_rev_steps integer
---@field max_speed_error_mps number m/s
---@field trace_followed boolean
---@field has_tank boolean false for a conventional engine: its tank_* state fields are then nil
---@field tank_initial_pressure_Pa number? Pa
---@field tank_final_pressure_Pa number? Pa
---@field tank_initial_temperature_K number? K
---@field tank_final_temperature_K number? K
---@field tank_initial_mass_kg number? kg
---@field tank_final_mass_kg number? kg
---@field tank_min_pressure_Pa number? Pa
---@field tank_max_pressure_Pa number? Pa
---@field tank_initial_exergy_J number? J
---@field tank_final_exergy_J number? J
---@field tank_mass_in_kg number? kg
---@field tank_mass_out_kg number? kg
---@field charge_balance number? tank energy change / fuel energy (SAE J1711)
---@field exergy_charge_balance number? tank exergy change / fuel energy
---@field charge_sustaining boolean |charge_balance| <= 1 % (always true without a tank)
---@field corrected_fuel_energy_J number? J at zero tank energy change (J1711 fit of three runs)
---@field signals? table<string, number[]> airhybrid.run only: time_s (step ends) and each logged signal, one value per step
---@field warnings? string[] airhybrid.run only: the run's warnings (trace not followed, consumption above 100 L/100 km), also printed on stderr

---@class airhybrid.LossKinds energy_by_loss_kind_J: with the tank's and the car's energy change they sum to the fuel energy
---@field engine_thermal number J, combustion_loss_J + exhaust_energy_J
---@field engine_friction number J, friction_work_J (eq 51)
---@field tank_wall_heat number J, tank_wall_heat_J
---@field driveline number J, driveline_loss_J + clutch_slip_energy_J (eqs 56, 61)
---@field friction_brakes number J, brake_energy_J
---@field road number J, rolling_energy_J + aero_energy_J + grade_energy_J (eqs 57-58, grade)

---@class airhybrid.CycleStats
---@field duration number s
---@field distance number m
---@field max_speed number m/s
---@field mean_speed number m/s, idling included
---@field idle_time number s
---@field moving_time number s
---@field stops integer
---@field max_accel number m/s^2
---@field max_decel number m/s^2, positive
---@field samples integer

---@class airhybrid.Operation {"idle", duration_s}, {"accel", target_kmh, duration_s},
---{"cruise", duration_s}, {"decel", target_kmh, duration_s}; or the named fields
---@field [1]? "idle"|"accel"|"cruise"|"decel"
---@field [2]? number target_kmh (accel, decel: km/h) or duration_s (idle, cruise: s)
---@field [3]? number duration_s (accel, decel: s)
---@field op? "idle"|"accel"|"cruise"|"decel"
---@field to_kmh? number km/h (accel, decel)
---@field duration? number s

---@class airhybrid.cycles driving cycles: regulation tables, builders, files
local cycles = {}
---@return airhybrid.Cycle
function cycles.nedc() end
---@return airhybrid.Cycle
function cycles.ece15() end
---@return airhybrid.Cycle
function cycles.eudc() end
---The regulation way: { {"idle", 11}, {"accel", 15, 4}, {"cruise", 8}, {"decel", 10, 2}, ... }.
---Each operation, target speed before duration:
---  {"idle", duration_s}  {"accel", target_kmh, duration_s}  {"cruise", duration_s}
---  {"decel", target_kmh, duration_s}
---or named: {op = "accel", to_kmh = 15, duration = 4}.  The speed changes linearly to the
---target over the duration; accel must raise it, decel lower it, idle needs speed 0.
---@param ops airhybrid.Operation[]
---@param opts? {name?: string, start_kmh?: number} start_kmh: speed at t = 0 (km/h, default 0)
---@return airhybrid.Cycle
function cycles.operations(ops, opts) end
---From { {t, v}, ... } or { {t, v, grade}, ... }.
---@param list number[][]
---@param opts? {unit?: "mps"|"kmh"|"mph", name?: string}
---@return airhybrid.Cycle
function cycles.points(list, opts) end
---From a function f(t) -> speed_mps [, grade].
---@param f fun(t: number): number, number?
---@param opts {duration: number, step?: number, name?: string}
---@return airhybrid.Cycle
function cycles.fn(f, opts) end
---Synthetic stop-and-go with exact corner points.
---@param opts {cruise_speed: number, accel?: number, decel?: number, cruise_time?: number, stop_time?: number, count?: integer, lead_idle?: number, final_idle?: number, name?: string}
---@return airhybrid.Cycle
function cycles.microtrips(opts) end
---A cycle file (airhybrid CSV layouts, FASTSim, VECTO .vdri, SUMO), relative to the calling script.
---@param path string
---@return airhybrid.Cycle
function cycles.csv(path) end
---A shipped cycle by name, or NAME.csv from a data directory.
---@param name string
---@return airhybrid.Cycle
function cycles.named(name) end
---@param ... airhybrid.Cycle
---@return airhybrid.Cycle
function cycles.concat(...) end
---@param c airhybrid.Cycle
---@param n integer
---@return airhybrid.Cycle
function cycles.rep(c, n) end
---@param c airhybrid.Cycle
---@param opts? table
---@return airhybrid.CycleStats
function cycles.stats(c, opts) end
---Checks a cycle value; returns it unchanged or raises.
---@param c airhybrid.Cycle
---@return airhybrid.Cycle
function cycles.validate(c) end

---@class airhybrid.presets the paper's Tables I-III, fresh copies
local presets = {}
---@return airhybrid.Engine
function presets.engine() end
---The same engine without the charging valve.
---@return airhybrid.Engine
function presets.conventional_engine() end
---@return airhybrid.Tank
function presets.tank() end
---@return airhybrid.Vehicle
function presets.vehicle() end

---@class airhybrid.strategies the shipped strategies
local strategies = {}
---@param p? {downshift_speed?: number, upshift_speed?: number, stop_speed?: number}
---@return airhybrid.Strategy
function strategies.paper_conventional(p) end
---@param p? {braking?: "decel"|"friction", launch?: "until_empty"|"until_combustion_speed", fill_target?: number, fill_band?: number, fill_measure?: "pressure"|"mass"|"exergy", cruise_speed?: number, empty_pressure?: number, supercharge?: boolean, low_speed_motor?: boolean, downshift_speed?: number, upshift_speed?: number}
---@return airhybrid.Strategy
function strategies.paper_hybrid(p) end
---@param p? {price?: number, soc_gain?: number, soc_target?: number, modes?: airhybrid.Mode[], stop_speed?: number, lhv?: number}
---@return airhybrid.Strategy
function strategies.ecms(p) end

---@class airhybrid
---@field RPM number rad/s per rpm
---@field KMH number m/s per km/h
---@field version string
---@field host? boolean true in a stock Lua (the LuaRocks module)
---@field cycles airhybrid.cycles
---@field presets airhybrid.presets
---@field strategies airhybrid.strategies
local airhybrid = {}

---The engine model of an engine table.
---@param engine airhybrid.Engine
---@return airhybrid.EngineModel
function airhybrid.engine_model(engine) end

---A whole run.  In the program: a scenario table, in the same state (opts: {correct = false}
---skips the corrected fuel energy's two extra runs).  From a stock Lua: the path of a scenario
---file or a table of plain data with a shipped strategy, run in a state of its own, sandboxed
---unless opts.trust (docs/install.md, "From a stock Lua").
---@param scenario airhybrid.Scenario|string
---@param opts? {trust?: boolean, cycles?: string|string[], memory_limit?: number, time_budget?: number, correct?: boolean}
---@return airhybrid.Summary
function airhybrid.run(scenario, opts) end

---The fuel-optimal mode and gear schedule of the scenario's cycle (dynamic programming,
---docs/model.md section 9) and its replay (docs/scripting.md).  From a stock Lua the table runs
---in a state of its own as airhybrid.run's does, opts as run's.
---@param scenario airhybrid.Scenario
---@param options? {grid?: integer, temperature_grid?: integer, stage?: number, ["end"]?: "charge-sustaining"|"free"|"fixed", modes?: airhybrid.Mode[], state?: "auto"|"pressure"|"full", threads?: integer}
---@param opts? {trust?: boolean, cycles?: string|string[], memory_limit?: number, time_budget?: number} a stock Lua only
---@return table result predicted_fuel_energy_J, path_fuel_energy_J, schedule, replay (an airhybrid.Summary), ...
function airhybrid.optimize(scenario, options, opts) end

---A schedule file (`airhybrid optimize --schedule`) as the columns strategies.replay takes; a
---relative path is relative to the calling script (the sandbox's path rules in the program,
---the host's rights from a stock Lua).
---@param path string
---@return {time_s: number[], mode: airhybrid.Mode[], gear: integer[]}
function airhybrid.schedule_csv(path) end

---Checks that value is one of the allowed strings, else raises "who: what = value is not
---allowed: ..." at the caller's caller, with the nearest name when one is close.
---@generic T
---@param who string
---@param what string
---@param value T
---@param allowed string[]
---@return T
function airhybrid.one_of(who, what, value, allowed) end

---The "did you mean" distance of the program (case-insensitive optimal string alignment).
---@param a string
---@param b string
---@return integer
function airhybrid.edit_distance(a, b) end

---Engine-side speed of the driveline in gear g at the state's speed (rad/s).
---@param s airhybrid.State
---@param g integer
---@return number
function airhybrid.gear_speed(s, g) end

---Engine brake torque (N m) that gives the state's demanded wheel force in gear g (eq 56).
---@param s airhybrid.State
---@param g integer
---@return number
function airhybrid.demand_torque(s, g) end

---The paper's gear rule: one gear down below `down`, one up above `up` (rad/s).
---@param s airhybrid.State
---@param down number rad/s
---@param up number rad/s
---@return integer
function airhybrid.shift(s, down, up) end

---Makes a strategy factory's parameters settable with `--set strategy.NAME=VALUE`.
---@generic F
---@param factory F
---@param name? string
---@return F
function airhybrid.tunable(factory, name) end

return airhybrid
