/* dp.h — the fuel-optimal schedule of modes and gears over a known driving cycle, by
 * deterministic dynamic programming (dp_core.h) on the drive model that `run` uses (sim.h:
 * the engine's ideal cycles and load solves, eqs 1-51; the driveline and vehicle, eqs 55-61;
 * the tank, eqs 52-54).
 *
 * The trace is followed exactly: each step's wheel force is the driver's feed-forward demand
 * (driver.h) and a control that falls behind the trace (by more than the 1 N the simulation
 * tolerates), over-revs the engine or cannot run is infeasible.  A stage is a whole number of
 * the scenario's steps, all run with one decision, exactly as `run` runs them; the state is
 * the tank: its pressure alone where the physics allows (the adiabatic tank with every mode
 * but supercharging: the pressure-only property, docs/model.md), else pressure and
 * temperature; none for a car without a tank.  Pure: no I/O, no globals; threads only inside
 * ah_dp_optimize.
 */
#ifndef AH_DP_H
#define AH_DP_H

#include "dp_core.h"
#include "sim.h"

#define AH_DP_LEVELS_MAX 10001 /* tank pressure levels */
#define AH_DP_TLEVELS_MAX 1001 /* tank temperature levels (full state) */

typedef enum {
    AH_DP_END_CHARGE_SUSTAINING = 0, /* the tank ends at least at its initial pressure */
    AH_DP_END_FREE,                  /* any end state */
    AH_DP_END_FIXED                  /* the initial pressure within end_tolerance */
} ah_dp_end;

typedef enum {
    AH_DP_STATE_AUTO = 0, /* as small as the physics allows (options only) */
    AH_DP_STATE_NONE,     /* no tank: the conventional car */
    AH_DP_STATE_PRESSURE, /* tank pressure (adiabatic tank, no supercharging) */
    AH_DP_STATE_FULL      /* tank pressure and temperature (mass and internal energy) */
} ah_dp_state;

const char *ah_dp_state_name(ah_dp_state s);
const char *ah_dp_end_name(ah_dp_end e);
/* 0 and *e on a name ("charge-sustaining", "free", "fixed"), -1 otherwise. */
int ah_dp_end_parse(const char *name, ah_dp_end *e);

typedef struct {
    int levels;             /* tank pressure levels, 2..AH_DP_LEVELS_MAX (default 101) */
    int temperature_levels; /* tank temperature levels of the full state (default 13) */
    double stage;           /* s: a whole multiple of the scenario's dt dividing the cycle;
                               0: dt */
    ah_dp_end end;
    double end_tolerance;   /* Pa, fixed end (default: 0.5 % of the initial pressure or one
                               grid cell, whichever is wider) */
    unsigned modes;         /* bit (1u << mode) per mode allowed; 0: the default set: every
                               mode for a hybrid, supercharging only where some step asks for
                               more than the conventional full load (below it supercharging
                               is dominated by conventional combustion: dp.c); idle, cut-off
                               and conventional without a tank (off is start-stop: ask for it) */
    ah_dp_state state;      /* AH_DP_STATE_AUTO, or force one (FULL is always allowed;
                               PRESSURE only where it is exact) */
    int threads;            /* 1..AH_DP_THREADS_MAX (default 1) */
} ah_dp_options;

void ah_dp_options_defaults(ah_dp_options *o);

/* One stage of the optimal schedule, along the forward pass from the initial tank state. */
typedef struct {
    double t;                  /* s, start of the stage */
    ah_mode mode;              /* the mode decided (the decision `run` is given) */
    int gear;                  /* 1..n */
    ah_mode mode_run;          /* the mode run in the stage's last step (after cut-off,
                                  declutching at low speed: sim.c's rules) */
    double fuel_energy;        /* J over the stage */
    double tank_pressure;      /* Pa at the start of the stage */
    double tank_temperature;   /* K at the start of the stage */
    double equivalence_factor; /* -dJ/dU: fuel energy the optimum would pay for one more joule
                                  of internal energy in the tank at this time (NAN without a
                                  tank or off the feasible set) */
} ah_dp_stage;

typedef struct {
    ah_dp_state state;
    ah_dp_end end;
    int levels, temperature_levels;       /* as used (1 where a variable is absent) */
    double grid_lo, grid_hi;              /* Pa, the pressure grid */
    double tgrid_lo, tgrid_hi;            /* K, the temperature grid (full state) */
    unsigned modes;                       /* as used */
    int n_controls;
    int n_stages, substeps;               /* stages and scenario steps per stage */
    double stage, dt;                     /* s */
    double end_lo, end_hi;                /* Pa, the allowed end pressure */
    double predicted_fuel_energy;         /* J: J(0, x0), the Bellman cost-to-go */
    double path_fuel_energy;              /* J: the forward pass's fuel at its real states */
    double final_tank_pressure, final_tank_temperature; /* forward pass */
    double edge_min_pressure;             /* Pa: the least initial pressure from which the end
                                             constraint can be met (boundary line at t0) */
    ah_dp_stage *stages;                  /* n_stages */
} ah_dp_result;

/* Computes the optimum.  Errors (each names the option or field and the allowed range):
 * a bad option, a cycle the car cannot follow (with the time), an end constraint that cannot
 * be met.  On error *out holds nothing to free. */
ah_status ah_dp_optimize(const ah_sim_config *cfg, const ah_dp_options *opt, ah_dp_result *out,
                         char *err, size_t errsz);
void ah_dp_result_free(ah_dp_result *r);

/* ---- playing a schedule back in the forward simulation ---------------------------------- */

typedef struct {
    size_t n;
    double *t;     /* s, start of each entry, increasing */
    ah_mode *mode;
    int *gear;
} ah_schedule;

/* The schedule of a result (copies). */
ah_status ah_schedule_from_result(const ah_dp_result *r, ah_schedule *s, char *err,
                                  size_t errsz);
/* Parses a schedule CSV from memory: a header naming at least time_s, mode and gear (other
 * columns ignored), '#' comment lines and blank lines skipped.  Errors name source:line. */
ah_status ah_schedule_parse_csv(const char *text, size_t len, const char *source,
                                ah_schedule *s, char *err, size_t errsz);
void ah_schedule_free(ah_schedule *s);

/* The decision of the schedule at the step starting at time t (the entry in force), with the
 * guard the replay needs at the tank's limits: a pump or undercharge asked of a full tank
 * runs cut-off or conventional instead, a motor or supercharge of an empty one conventional
 * (the optimum never asks it; a replay off the optimum's states may).  Returns 1 when the
 * guard changed the mode. */
int ah_schedule_decide(const ah_schedule *s, size_t *hint, const ah_sim_input *in,
                       const ah_tank_params *tp, ah_decision *d);

/* The replay as a strategy (ah_strategy_fn) for ah_sim_run: ud is an ah_schedule_player. */
typedef struct {
    const ah_schedule *schedule;
    const ah_tank_params *tank; /* the scenario's tank: its limits for the guard */
    size_t hint;
    int guarded;                /* steps whose mode the guard changed */
} ah_schedule_player;

ah_status ah_schedule_strategy(void *ud, const ah_sim_input *in, ah_decision *d, char *err,
                               size_t errsz);

#endif
