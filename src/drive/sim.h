/* sim.h — the drive simulation: one vehicle over one driving cycle, a strategy deciding the
 * engine's mode every step (paper sections 4-5).
 *
 * Each step: the driver asks for a wheel force, the strategy picks mode and gear, the engine
 * delivers the nearest torque its mode allows (load.h), the driveline and clutch carry it to
 * the wheels (eqs 56, 60-61), friction brakes close the balance when the engine cannot
 * brake enough (eq 59), the vehicle integrates eq 55 and the tank eqs 52-54.  Every joule is
 * booked: the run closes its own energy balance and reports the residual.  The strategy is a
 * callback: this module knows nothing of Lua.
 */
#ifndef AH_SIM_H
#define AH_SIM_H

#include "driveline.h"
#include "driver.h"
#include "load.h"
#include "tank.h"
#include "trace.h"

typedef enum { AH_CLUTCH_OPEN = 0, AH_CLUTCH_ENGAGED = 1, AH_CLUTCH_SLIPPING = 2 } ah_clutch;

const char *ah_clutch_name(ah_clutch c);

/* The time step when a scenario sets none (s): the one place it is written. */
#define AH_SIM_DT_DEFAULT 0.1

typedef struct {
    ah_engine engine;
    int charging_valve;        /* 0: a conventional engine (no pneumatic modes, no tank) */
    ah_tank_params tank;
    double tank_pressure;      /* Pa, initial */
    double tank_temperature;   /* K, initial */
    ah_vehicle vehicle;
    ah_driveline driveline;
    ah_driver_params driver;
    const ah_trace *trace;
    double dt;                 /* s, default AH_SIM_DT_DEFAULT */
    double ambient_pressure;   /* Pa, dead state for exergy (default: engine intake pressure) */
    /* 1: the scenario expects the car not to follow its trace (a test of a vehicle that
     * cannot), so no warning is given; the summary's trace_followed still says.  Scenario
     * field `expect_trace_misses = true` (read by the scenario loader). */
    int expect_trace_misses;
} ah_sim_config;

/* What the strategy sees each step. */
typedef struct {
    int step;
    double t, dt;           /* s: the step runs from t to t + dt */
    double speed;           /* m/s now */
    double target_speed;    /* m/s the trace asks for at t + dt */
    double target_accel;    /* m/s^2 over the step */
    double grade;
    double force;           /* N demanded at the wheels */
    double power;           /* W: force times speed */
    double engine_speed;    /* rad/s of the driveline in the current gear */
    int gear;               /* current gear, 1..n */
    ah_mode mode;           /* mode of the previous step */
    ah_clutch clutch;       /* clutch of the previous step */
    double tank_pressure, tank_temperature, tank_mass; /* Pa, K, kg */
    double soc;             /* stored mass / mass of a full tank at ambient temperature */
    double soc_pressure;    /* p_t / p_max */
    double soc_exergy;      /* exergy / exergy of a full tank at ambient temperature */
    double distance;        /* m so far */
    double fuel_mass;       /* kg so far */
} ah_sim_input;

/* What the strategy decides. */
typedef struct {
    ah_mode mode;
    int gear;                /* 1..n */
    int has_controls;        /* 1: use controls instead of the solved ones */
    ah_controls controls;
    int has_fallback;        /* 1: use `fallback` when `mode` cannot run or deliver the torque */
    ah_mode fallback;
    int strict;              /* 1: a torque outside the envelope is an error, not clamped */
} ah_decision;

/* Returns AH_OK to go on; any other status stops the run with that status (a budget error
 * stays AH_ERR_BUDGET, a memory ceiling AH_ERR_NOMEM) and the reason in err, to which the
 * simulation adds the time. */
typedef ah_status (*ah_strategy_fn)(void *ud, const ah_sim_input *in, ah_decision *d,
                                    char *err, size_t errsz);

/* The signals a strategy logs (docs/scripting.md, "Logged signals"): extra time-series
 * columns after the built-in ones, named by the strategy at its first step. */
#define AH_SIM_MAX_SIGNALS 16
#define AH_SIM_SIGNAL_NAME 33 /* 32 characters and the NUL */
typedef struct {
    int n;
    char name[AH_SIM_MAX_SIGNALS][AH_SIM_SIGNAL_NAME];
    double value[AH_SIM_MAX_SIGNALS]; /* this step's; NAN where the step logged none */
} ah_sim_signals;

/* One row of the time series: the state at time t and what happened over the step that
 * ended there.  The first row (step 0) is the initial state at the trace's first time, before
 * any step: the trace's speed, the initial tank, gear 1, the mode the strategy first sees as
 * s.mode, and zero forces, torques, rates and power flows.  Every later row (step k >= 1) ends
 * the k-th step: its mode ran during (t - dt, t], and its rates and powers are the averages
 * over that step (the step's energy divided by dt), so that their sum times dt is the
 * summary's energy to round-off (docs/scripting.md, "time convention"). */
typedef struct {
    int step;               /* steps done: 0 for the initial state */
    double t;               /* s, end of the step */
    double target_speed;    /* m/s */
    double speed;           /* m/s */
    double accel;           /* m/s^2 */
    double force_demand;    /* N */
    double force_engine;    /* N at the wheels from the engine */
    double force_brake;     /* N friction brakes */
    double torque_demand;   /* N m at the crank the driver's force asks for in the gear (eq 56) */
    double engine_speed;    /* rad/s */
    double engine_torque;   /* N m brake */
    double friction_torque; /* N m */
    int gear;
    ah_mode mode;           /* the mode run, after fallbacks */
    ah_mode requested;      /* the mode the strategy asked for */
    ah_clutch clutch;
    ah_load_fit fit;
    double fuel_rate;       /* kg/s */
    double fuel_mass;       /* kg so far */
    /* power flows, W, averages over the step (energy / dt), each the rate of one summary
     * energy: */
    double engine_power;        /* brake power at the crank (effective_work_J when > 0,
                                 * engine_brake_work_J when < 0) */
    double wheel_power;         /* the engine's force at the wheels times the speed
                                 * (wheel_positive_energy_J / wheel_negative_energy_J) */
    double brake_power;         /* friction brakes, >= 0 (brake_energy_J) */
    double clutch_slip_power;   /* eq 61 (clutch_slip_energy_J) */
    double driveline_loss_power;/* crank to wheels (driveline_loss_J) */
    double tank_enthalpy_rate;  /* into the tank (tank_energy_change_J + tank_wall_heat_J) */
    double tank_exergy_rate;    /* dX/dt of the tank's air (tank_final_exergy_J -
                                 * tank_initial_exergy_J) */
    double tank_pressure;   /* Pa */
    double tank_temperature;/* K */
    double tank_mass;       /* kg */
    double tank_flow;       /* kg/s into the tank */
    double soc_mass;        /* stored mass / mass of a full tank at ambient temperature */
    double soc_pressure;    /* p_t / p_max */
    double soc_exergy;      /* exergy / exergy of a full tank at ambient temperature */
    double distance;        /* m */
    double intake_pressure; /* Pa, the throttle (NAN when not a combustion mode) */
    double charging_close;  /* m^3, NAN when not used */
    double peak_pressure;   /* Pa */
    /* the strategy's logged signals for this step, valid during the row call only (a
     * consumer that keeps rows copies the values); NULL: none.  The simulation sets NULL; the
     * Lua boundary passes each row on with its strategy's signals. */
    const ah_sim_signals *signals;
} ah_sim_row;

/* Returns AH_OK to go on; any other status stops the run with that status (AH_ERR_IO: the
 * time series could not be written; AH_ERR_NOMEM: not stored). */
typedef ah_status (*ah_row_fn)(void *ud, const ah_sim_row *row);

typedef struct {
    int steps;
    int has_tank;                    /* 0: a conventional engine, the tank fields mean nothing */
    double duration;                 /* s */
    double distance;                 /* m */
    double fuel_mass;                /* kg */
    double fuel_energy;              /* J, fuel mass times LHV */
    double effective_work;           /* J, brake work the engine delivered (positive part) */
    double engine_brake_work;        /* J, brake work the engine absorbed (positive number) */
    double indicated_work;           /* J, net */
    double friction_work;            /* J */
    double wheel_positive_energy;    /* J, positive traction work at the wheels */
    double wheel_negative_energy;    /* J, engine braking work at the wheels (positive number) */
    double brake_energy;             /* J, friction brakes */
    double clutch_slip_energy;       /* J, eq 61 */
    double driveline_loss;           /* J */
    double rolling_energy, aero_energy, grade_energy; /* J */
    double kinetic_energy_change;    /* J */
    double exhaust_energy;           /* J, enthalpy to the exhaust net of the intake's */
    double combustion_loss;          /* J, (1 - eta_c) m_f Q_LHV */
    double tank_energy_change;       /* J, internal energy */
    double tank_wall_heat;           /* J lost through the wall */
    double recovered_braking_energy; /* J absorbed by the pump (indicated) */
    double pump_wheel_energy;        /* J taken from the wheels in pump mode */
    double energy_balance_residual;  /* relative to the fuel energy (or the largest term) */
    double efficiency;               /* effective work / fuel energy */
    double time_in_mode[AH_MODE_COUNT]; /* s */
    double fuel_energy_in_mode[AH_MODE_COUNT]; /* J of fuel burnt in each mode (sums to fuel_energy) */
    double distance_in_mode[AH_MODE_COUNT];    /* m driven in each mode (sums to distance) */
    int steps_in_mode[AH_MODE_COUNT];          /* steps run in each mode (sums to steps) */
    double clutch_slip_time, brake_time, trace_miss_time; /* s */
    int brake_events;                /* separate intervals with the friction brakes on */
    /* trace misses: steps where the wheels got less driving force than the driver asked (by
     * more than 1 N), whatever the reason (full load, a mode that cannot drive, an open
     * clutch), except holding the car at rest */
    int trace_miss_steps, clamped_steps, fallback_steps, over_rev_steps;
    double max_speed_error;          /* m/s */
    int trace_followed;              /* max_speed_error within AH_TRACE_TOLERANCE (2 km/h) */
    int trace_misses_expected;       /* the configuration's expect_trace_misses (not in JSON) */
    double tank_initial_pressure, tank_final_pressure;    /* Pa */
    double tank_initial_temperature, tank_final_temperature; /* K */
    double tank_initial_mass, tank_final_mass;            /* kg */
    double tank_min_pressure, tank_max_pressure;          /* Pa over the run */
    double tank_initial_exergy, tank_final_exergy;        /* J */
    double tank_mass_in, tank_mass_out;                   /* kg */
    double charge_balance;           /* (U_final - U_initial) / fuel energy (SAE J1711 style) */
    double exergy_charge_balance;    /* (X_final - X_initial) / fuel energy */
    int charge_sustaining;           /* |charge_balance| <= 1 % */
    double corrected_fuel_energy;    /* J: fuel energy minus the tank's net energy change */
    double fuel_consumption_l100km;  /* L/100 km, at the density fuel_density */
} ah_sim_summary;

/* The summary's fields, in the order the JSON lists them: one table feeds the finiteness
 * check at the end of a run and the JSON writer (report.c), so a new field is added once. */
typedef enum {
    AH_SUM_INT,   /* int */
    AH_SUM_BOOL,  /* int, 0 or 1 */
    AH_SUM_REAL,  /* double, always finite */
    AH_SUM_RATIO, /* double, NaN when its denominator is zero (JSON null), never infinite */
    AH_SUM_MODES, /* double[AH_MODE_COUNT], one per mode (a JSON object by mode name) */
    AH_SUM_MODES_INT /* int[AH_MODE_COUNT], one per mode (a JSON object by mode name) */
} ah_sum_kind;

typedef struct {
    const char *key;  /* the JSON name: the field's name with its unit as suffix */
    size_t offset;    /* in ah_sim_summary */
    ah_sum_kind kind;
    const char *unit; /* SI unit, "" for a count or a pure number */
    int tank_only;    /* 1: meaningless without a tank (has_tank false): JSON null */
} ah_sum_field;

extern const ah_sum_field ah_summary_fields[];
extern const int ah_summary_field_count;

/* The field's value (kinds REAL, RATIO) or first value (MODES); the int (INT, BOOL). */
static inline const double *ah_sum_real(const ah_sim_summary *s, const ah_sum_field *f)
{
    return (const double *)(const void *)((const char *)s + f->offset);
}
static inline int ah_sum_int(const ah_sim_summary *s, const ah_sum_field *f)
{
    return *(const int *)(const void *)((const char *)s + f->offset);
}
/* The ints of a MODES_INT field, one per mode. */
static inline const int *ah_sum_ints(const ah_sim_summary *s, const ah_sum_field *f)
{
    return (const int *)(const void *)((const char *)s + f->offset);
}

/* A run whose energy balance leaves more than this fraction of its scale (the fuel energy,
 * or the largest term) unbooked is a defect of the model, not a result: it fails with
 * AH_ERR_NUMERIC (docs/model.md, "energy balance").  Shipped runs close to about 1e-14. */
#define AH_ENERGY_RESIDUAL_MAX 1e-6

/* The regulation's tolerance on the speed trace: +-2 km/h. */
#define AH_TRACE_TOLERANCE (2.0 / 3.6)

/* A fuel consumption above this (L/100 km) is not a car: a warning (a unit slip, a vehicle
 * that cannot follow its trace). */
#define AH_FUEL_PLAUSIBLE_MAX 100.0

/* The energy the run lost, grouped by kind (the summary's energy_by_loss_kind_J): each
 * group is a sum of the flat loss fields, and the groups together are the fuel energy less
 * the tank's internal-energy change and the car's kinetic-energy change, to the balance's
 * residual (stage_summary's sinks; docs/model.md, section 8, "Energy by loss kind").
 * ORDER LOSS: the names in ah_loss_kind_name (sim.c) follow this enum. */
typedef enum {
    AH_LOSS_ENGINE_THERMAL = 0, /* combustion_loss + exhaust_energy: fuel heat not made work */
    AH_LOSS_ENGINE_FRICTION,    /* friction_work (eq 51) */
    AH_LOSS_TANK_WALL,          /* tank_wall_heat */
    AH_LOSS_DRIVELINE,          /* driveline_loss + clutch_slip_energy (eq 61) */
    AH_LOSS_FRICTION_BRAKES,    /* brake_energy */
    AH_LOSS_ROAD,               /* rolling + aero + grade (eqs 57-58 and the grade force): work
                                 * done on the road; the grade's share is potential energy,
                                 * negative downhill */
    AH_LOSS_KIND_COUNT
} ah_loss_kind;

/* The JSON key of a kind ("engine_thermal", ...), NULL past the last. */
const char *ah_loss_kind_name(int k);
/* The kinds' energies (J). */
void ah_sim_loss_kinds(const ah_sim_summary *s, double out[AH_LOSS_KIND_COUNT]);

/* The i-th warning a summary calls for (a trace not followed, an implausible consumption),
 * formatted into buf; NULL when there is no i-th.  The outputs print them (the table, the warnings). */
const char *ah_sim_warning(const ah_sim_summary *s, int i, char *buf, size_t n);

#define AH_FUEL_DENSITY 745.0 /* kg/m^3, petrol, for L/100 km only */

void ah_sim_config_defaults(ah_sim_config *c);

/* Runs the whole cycle.  row may be NULL.  On error the summary holds the run so far and
 * err says at what time and why. */
ah_status ah_sim_run(const ah_sim_config *cfg, ah_strategy_fn strategy, void *sud,
                     ah_row_fn row, void *rud, ah_sim_summary *sum, char *err, size_t errsz);

#endif
