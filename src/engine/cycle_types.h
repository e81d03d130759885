/* cycle_types.h — what one ideal cycle is: valve events, state points and process ledgers.
 *
 * The plain structs every cycle module shares (the per-mode cycles of cycle_motor.c,
 * cycle_pump.c and cycle_fourstroke.c, the cylinder processes of cylinder.c, the dispatch of
 * cycle.c above them).  Sign conventions: work is positive when the gas drives the piston; tank
 * mass and enthalpy are positive into the tank.
 */
#ifndef AH_CYCLE_TYPES_H
#define AH_CYCLE_TYPES_H

#include "engine.h"
#include "mode.h"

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
    double tank_in_temperature; /* K: mean temperature of the air entering the tank (T_c of eq
                                   53), NAN if none */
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

#endif
