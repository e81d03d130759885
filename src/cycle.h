/* cycle.h — the ideal thermodynamic cycle of each operating mode (paper section 3, eqs 1-49).
 *
 * One pure function per mode evaluates one periodic (steady) cycle for an engine, a tank
 * state (p_t, T_t) and valve events given as cylinder volumes.  Each returns the work
 * delivered to the crankshaft, fuel, the air exchanged with the tank and the state points
 * numbered as in Figures 2-6, together with a per-process ledger (work, heat, enthalpy
 * carried by the flows, entropy generated) so that the first and second laws can be checked
 * process by process.  Sign conventions: work is positive when the gas drives the piston;
 * tank mass and enthalpy are positive into the tank.
 */
#ifndef AH_CYCLE_H
#define AH_CYCLE_H

#include "engine.h"

typedef enum {
    AH_MODE_OFF = 0,      /* engine stopped and declutched */
    AH_MODE_IDLE,         /* combustion at zero brake torque, declutched */
    AH_MODE_CUTOFF,       /* overrun fuel cut-off: motored with the throttle closed */
    AH_MODE_CONVENTIONAL, /* four-stroke combustion, eqs 46-49 */
    AH_MODE_MOTOR,        /* pneumatic motor, two-stroke, eqs 1-11 */
    AH_MODE_PUMP,         /* pneumatic pump, two-stroke, eqs 12-20 */
    AH_MODE_SUPERCHARGE,  /* pneumatic supercharging, four-stroke, eqs 21-42 */
    AH_MODE_UNDERCHARGE,  /* undercharging (tank charging while firing), eqs 43-45 */
    AH_MODE_COUNT
} ah_mode;

const char *ah_mode_name(ah_mode m);
/* Returns 0 and sets *m when name is a mode name, -1 otherwise. */
int ah_mode_parse(const char *name, ah_mode *m);

/* A tank (or any large reservoir) as the cylinder sees it during one cycle. */
typedef struct {
    double p; /* Pa */
    double T; /* K */
} ah_reservoir;

/* Valve events and load variables.  NAN means "the mode's natural default" (see each
 * ah_cycle_* function).  Volumes are cylinder volumes in m^3, between V_m and V_M. */
typedef struct {
    double charging_open;           /* supercharge/undercharge V_10; pump charging opening */
    double charging_close;          /* motor V_3; supercharge/undercharge V_12; pump V_4' */
    double charging_close_pressure; /* motor at low load: cylinder pressure p_2 = p_3 < p_t */
    double intake_close;            /* pump V_2' (retarded intake closing) */
    double exhaust_open;            /* pump without expansion: V_4 (= V_m) or V_4' */
    double exhaust_close;           /* pump without expansion: exhaust closing volume */
    double intake_pressure;         /* combustion modes: intake (throttle) pressure, Pa */
    double fuel_mass;               /* combustion modes: fuel per cycle, kg */
} ah_controls;

void ah_controls_default(ah_controls *c);

typedef enum { AH_PROC_ISENTROPE = 0, AH_PROC_ISOBAR, AH_PROC_ISOCHORE } ah_proc_kind;

/* "isentrope", "isobar", "isochore". */
const char *ah_proc_kind_name(ah_proc_kind k);
typedef enum { AH_PORT_NONE = 0, AH_PORT_INTAKE, AH_PORT_EXHAUST, AH_PORT_TANK } ah_port;

typedef struct {
    char label[4]; /* as in the paper's figures: "1", "2'", "10", ... */
    double p;      /* Pa */
    double V;      /* m^3 */
    double T;      /* K */
    double m;      /* kg in the cylinder */
} ah_point;

/* The process from points[i] to points[i+1] (the last one returns to points[0]). */
typedef struct {
    ah_proc_kind kind; /* path in the P-V plane: isentrope (curve), isobar, isochore */
    ah_port port;      /* the valve open during the process */
    double work;       /* J done by the gas on the piston (integral of p dV) */
    double heat;       /* J released into the gas by combustion */
    double m_in;       /* kg entering through the port */
    double h_in;       /* J of enthalpy entering */
    double m_out;      /* kg leaving through the port */
    double h_out;      /* J of enthalpy leaving */
    double s_gen;      /* J/K of entropy generated (flows throttled to the reservoir pressure) */
} ah_process;

#define AH_CYCLE_MAX_POINTS 20

typedef struct {
    ah_mode mode;
    int revolutions;          /* crank revolutions per cycle: 1 (two-stroke) or 2 */
    double work;              /* J per cycle delivered to the crankshaft (indicated) */
    double fuel;              /* kg per cycle */
    double heat;              /* J per cycle released into the gas, eq 33 */
    double tank_mass;         /* kg per cycle into the tank, net (negative: drawn) */
    double tank_enthalpy;     /* J per cycle into the tank, net (air leaving it carries h(T_t)) */
    double tank_in_mass;      /* kg per cycle entering the tank (gross) */
    double tank_in_temperature; /* K: mean temperature of the air entering the tank (eq 53), NAN if none */
    double tank_out_mass;     /* kg per cycle leaving the tank (gross) */
    double intake_mass;       /* kg per cycle drawn from the intake, net */
    double intake_enthalpy;   /* J per cycle drawn from the intake, net */
    double exhaust_mass;      /* kg per cycle sent to the exhaust, net */
    double exhaust_enthalpy;  /* J per cycle sent to the exhaust, net */
    double peak_pressure;     /* Pa */
    double peak_temperature;  /* K */
    double entropy_generated; /* J/K per cycle, >= 0 */
    int n_points;
    ah_point points[AH_CYCLE_MAX_POINTS];
    ah_process procs[AH_CYCLE_MAX_POINTS];
} ah_cycle;

/* Pneumatic motor, two-stroke (eqs 1-11).  Load: c->charging_close = V_3 in [V_m, V_M]; or, at
 * low load, c->charging_close_pressure = p_3 in [p_e, p_t] with V_3 = V_m (points 2 and 3
 * superimposed).  Default: full expansion (p_4 = p_e, ah_motor_full_expansion_volume). */
ah_status ah_cycle_motor(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                         ah_cycle *out, char *err, size_t errsz);
/* V_3 giving p_4 = p_e, or V_m when the tank is too low for any isobaric admission. */
double ah_motor_full_expansion_volume(const ah_engine *e, double tank_pressure);

/* Pneumatic pump, two-stroke (eqs 12-20).  Load: c->intake_close = V_2' (default V_M: the
 * greatest braking mass); c->charging_open (default: when the compression reaches p_t; a
 * larger volume advances the opening, a smaller one retards it, Figure 4); c->charging_close =
 * V_4' (default V_m); c->exhaust_open (default: no exhaust opening; V_m or V_4' removes the
 * expansion, Figure 4) with c->exhaust_close (default: the volume V_1 of eq 13). */
ah_status ah_cycle_pump(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                        ah_cycle *out, char *err, size_t errsz);
/* The opening volume of the charging valve at which compression reaches p_t (point 3). */
double ah_pump_natural_opening_volume(const ah_engine *e, double tank_pressure);

/* Conventional combustion, four-stroke (eqs 46-49 with the heat release of eqs 33-41).
 * Load: c->intake_pressure (throttle control, default wide open) or c->fuel_mass (quality
 * control, default the richest mixture). */
ah_status ah_cycle_conventional(const ah_engine *e, const ah_controls *c, ah_cycle *out,
                                char *err, size_t errsz);

/* Pneumatic supercharging (eqs 21-42).  Load: c->charging_open = V_10 (default: no tank air,
 * V_10 where compression reaches p_t); c->charging_close = V_12 <= V_10 (default V_10, the
 * optimum the paper names: close as soon as the cylinder reaches p_t).  Fuel follows the
 * load-control model on the trapped air m_12. */
ah_status ah_cycle_supercharge(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                               ah_cycle *out, char *err, size_t errsz);

/* Undercharging (eqs 43-45).  Load: c->charging_close = V_12 in [V_m, V_10] (default V_10: no
 * tank charging), with the intake pressure or fuel mass as in conventional mode.  V_10 follows
 * eq 43; unreachable when the compression cannot reach p_t. */
ah_status ah_cycle_undercharge(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                               ah_cycle *out, char *err, size_t errsz);

/* Overrun fuel cut-off: the four-stroke cycle motored with the throttle closed, no fuel. */
ah_status ah_cycle_cutoff(const ah_engine *e, ah_cycle *out, char *err, size_t errsz);

/* Dispatch on mode (off and idle have no cycle of their own: idle is conventional). */
ah_status ah_cycle_eval(const ah_engine *e, ah_mode mode, ah_reservoir tank,
                        const ah_controls *c, ah_cycle *out, char *err, size_t errsz);

/* Mode characteristics: eq 11 (motor specific work xi, J/kg, positive when delivering), eq 20
 * (pump specific mass zeta, kg/J of braking work), eqs 42/45/49 (efficiency: work over
 * m_f Q_LHV), and IMEP = work / displacement (Pa). NAN where undefined. */
double ah_cycle_specific_work(const ah_cycle *cy);
double ah_cycle_specific_mass(const ah_cycle *cy);
double ah_cycle_efficiency(const ah_engine *e, const ah_cycle *cy);
double ah_cycle_imep(const ah_engine *e, const ah_cycle *cy);

#endif
