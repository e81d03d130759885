-- airhybrid.presets: the parameter sets of Higelin et al. (paper Tables I-III), SI units.
--
-- Each function returns a fresh table (a deep copy on every call), so a scenario can change
-- fields of what it gets without affecting the next call:
--
--     local presets = require "airhybrid.presets"
--     local e = presets.engine()
--     e.displacement = 1.0e-3      -- the paper's suggested downsized engine
--
-- Field names match the C structs (src/engine.h, src/tank.h, src/vehicle.h).  Values the
-- paper does not give are marked "not in the paper" and are the defaults documented with
-- the C model.  Pure Lua 5.4: no io, no os, no globals.

local M = {}

local RPM = math.pi / 30   -- rad/s per rpm

local function deep_copy(x)
    if type(x) ~= "table" then return x end
    local r = {}
    for k, v in pairs(x) do r[k] = deep_copy(v) end
    return r
end

-- Table I: engine simulation parameters.
local ENGINE = {
    displacement = 2.0e-3,          -- m^3, V_M - V_m (Table I: 2000 cm^3), whole engine
    compression_ratio = 10,         -- -, V_M / V_m (Table I)
    gas_constant = 288,             -- J/(kg K), r (Table I)
    gamma = 1.4,                    -- -, specific heat ratio (Table I)
    intake_pressure = 0.1e6,        -- Pa, p_i, throttle wide open (Table I: 0.1 MPa)
    intake_temperature = 300,       -- K, T_i (Table I)
    exhaust_pressure = 0.11e6,      -- Pa, p_e (Table I: 0.11 MPa)
    backflow_temperature = 300,     -- K, exhaust gas drawn back into the cylinder (not in the paper)
    lhv = 42.5e6,                   -- J/kg, Q_LHV (Table I: 42500 kJ/kg)
    combustion_efficiency = 0.8,    -- -, eta_c, fraction of Q_LHV released (Table I, eq 33)
    eps_v = 0.5,                    -- -, epsilon_v, fraction released at constant volume (Table I,
                                    --   eq 34); epsilon_p = 1 - eps_v = 0.5 (Table I, eq 35)
    afr_stoich = 14.6,              -- -, stoichiometric air-fuel ratio (not in the paper)
    afr_rich = 14.6,                -- -, richest air-fuel ratio allowed (not in the paper)
    load_control = "throttle",      -- "throttle" (stoichiometric SI) | "quality" (not in the paper)
    throttle_min_pressure = 0.01e6, -- Pa, intake pressure with the throttle closed (not in the paper)
    peak_pressure_limit = 12e6,     -- Pa, greatest cylinder pressure allowed (not in the paper)
    -- Bidan friction (eq 51, Table I a, b, c): FMEP = a + b N + c N^2 with FMEP in bar and N
    -- in 1000 rpm (the paper gives no units; this reading gives 1.24 bar at 2000 rpm).
    friction = {
        a = 0.776,                  -- bar
        b = 0.189,                  -- bar per 1000 rpm
        c = 0.0209,                 -- bar per (1000 rpm)^2
    },
    idle_speed = 800 * RPM,         -- rad/s, 800 rpm (not in the paper)
    max_speed = 6000 * RPM,         -- rad/s, 6000 rpm (not in the paper)
    charging_valve = true,          -- hybrid engine: the charging valve joining each combustion
                                    --   chamber to the air tank is fitted (section 2, "The Concept")
}

-- Table II: air tank parameters and initial values.
local TANK = {
    volume = 0.05,                  -- m^3, V_t (Table II: 50 dm^3)
    pressure = 2e6,                 -- Pa, initial p_t (Table II: 2 MPa)
    temperature = 300,              -- K, initial T_t (Table II)
    min_pressure = 0.2e6,           -- Pa, below it the tank counts as empty (not in the paper)
    wall_conductance = 0,           -- W/K, 0 = adiabatic, as the paper assumes (section 3.7)
    ambient_temperature = 300,      -- K, wall heat sink and state-of-charge reference (not in the paper)
    -- max_pressure is left nil: the C side defaults it to p_i (V_M/V_m)^gamma = 2.512 MPa.
}

-- Table III: vehicle simulation parameters.
local VEHICLE = {
    mass = 800,                     -- kg, m_v (Table III)
    rolling_coefficient = 0.00863,  -- -, k_r (Table III, eq 57)
    frontal_area = 2.06,            -- m^2, A_f (Table III, eq 58)
    drag_coefficient = 0.312,       -- -, C_x (Table III, eq 58)
    air_density = 1.293,            -- kg/m^3, rho_a (Table III, eq 58)
    wheel_radius = 0.282,           -- m, r_w (Table III)
    gear_ratios = { 13.45, 7.57, 5.01, 3.77, 2.84 }, -- -, k_d, overall engine-to-wheel ratio
                                    --   per gear, 1st to 5th (Table III)
    driveline_efficiency = 0.8,     -- -, eta_d (Table III)
    gravity = 9.81,                 -- m/s^2, g (not in the paper's tables)
}

-- presets.engine() -> table: the paper's hybrid pneumatic-combustion engine (Table I).
function M.engine() return deep_copy(ENGINE) end

-- presets.conventional_engine() -> table: the same engine without the charging valve
-- (charging_valve = false): the paper's conventional reference (section 5.2).
function M.conventional_engine()
    local e = deep_copy(ENGINE)
    e.charging_valve = false
    return e
end

-- presets.tank() -> table: the paper's air tank and its initial state (Table II).
function M.tank() return deep_copy(TANK) end

-- presets.vehicle() -> table: the paper's small car (Table III).
function M.vehicle() return deep_copy(VEHICLE) end

return M
