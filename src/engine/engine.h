/* engine.h — engine geometry, ambient ports, fuel and limits (paper Table I).
 *
 * The paper models the whole engine as one cylinder of displacement V_M - V_m and
 * compression ratio V_M / V_m; every mode's ideal cycle (eqs 1-49) and the friction law
 * (eq 51) read their parameters from here.  All fields are SI except the Bidan friction
 * coefficients, which keep the paper's units (bar, with N in 1000 rpm; see friction.h).
 */
#ifndef AH_ENGINE_H
#define AH_ENGINE_H

#include <stddef.h>

#include "gas.h"

/* How the combustion modes set their load (docs/model.md, "load control"). */
typedef enum {
    AH_CONTROL_THROTTLE = 0, /* stoichiometric SI: intake pressure is the load variable */
    AH_CONTROL_QUALITY = 1   /* unthrottled: fuel mass is the load variable (lean burn) */
} ah_load_control;

typedef struct {
    ah_gas gas;
    double displacement;          /* V_M - V_m, m^3 (whole engine) */
    double compression_ratio;     /* V_M / V_m, > 1 */
    double intake_pressure;       /* p_i with the throttle wide open, Pa */
    double intake_temperature;    /* T_i, K */
    double exhaust_pressure;      /* p_e, Pa */
    double backflow_temperature;  /* K, exhaust gas drawn back when the cylinder is below p_e */
    double lhv;                   /* Q_LHV, J/kg */
    double combustion_efficiency; /* eta_c of eq 33 (fraction of LHV released into the gas) */
    double eps_v;                 /* eq 34: fraction released at constant volume; eps_p = 1-eps_v */
    double afr_stoich;            /* stoichiometric air-fuel ratio (throttle control) */
    double afr_rich;              /* richest air-fuel ratio allowed (quality control) */
    ah_load_control control;
    double throttle_min_pressure; /* intake pressure with the throttle closed, Pa */
    double peak_pressure_limit;   /* greatest cylinder pressure allowed, Pa */
    double fmep_a, fmep_b, fmep_c;/* eq 51: FMEP = a + b N + c N^2, bar with N in 1000 rpm */
    double idle_speed;            /* rad/s */
    double max_speed;             /* rad/s */

    /* derived by ah_engine_init */
    double v_max; /* V_M, m^3 */
    double v_min; /* V_m, m^3 */
} ah_engine;

/* The engine's numeric fields as a scenario names them, for one validation loop (the scenario
 * reader) instead of a list kept in step by hand.  `required`: the field must be given when
 * the section is (0: it has a default that follows another field, or an optional limit). */
typedef struct {
    const char *name; /* scenario key, relative to `engine` (friction: "friction.a", ...) */
    size_t offset;    /* of the double in ah_engine */
    const char *unit; /* as the messages print it */
    int required;
} ah_engine_field;

extern const ah_engine_field ah_engine_fields[];
extern const int ah_engine_field_count;

static inline double *ah_engine_field_ptr(ah_engine *e, const ah_engine_field *f)
{
    return (double *)(void *)((char *)e + f->offset);
}

/* Table I, plus the defaults the paper leaves open (docs/model.md lists each). */
void ah_engine_defaults(ah_engine *e);

/* Validates every field and derives V_M, V_m.  The message names the field. */
ah_status ah_engine_init(ah_engine *e, char *err, size_t errsz);

/* The pressure at V_m of an isentropic compression of gas at pressure p from V_M:
 * p (V_M/V_m)^gamma (eqs 15, 21 and 30 over the whole stroke). */
static inline double ah_engine_compression_pressure(const ah_engine *e, double p)
{
    return p * pow(e->compression_ratio, e->gas.gamma);
}

/* The volume at which the isentrope through (p1, V_M) has pressure p: V_M (p1/p)^(1/gamma).
 * Where a compression from p1 at BDC reaches p_t: the pump's opening V_3 (eq 16), and
 * supercharging's and undercharging's V_10 (eq 43); with p1 = p_e, the motor's closing V_3
 * from which the expansion from p_t ends at p_e at BDC (full expansion, p_4 = p_e). */
static inline double ah_engine_compression_volume(const ah_engine *e, double p1, double p)
{
    return ah_gas_isentrope_volume(&e->gas, e->v_max, p1, p);
}

/* Compression end pressure from the intake with the throttle wide open: p_i (V_M/V_m)^gamma.
 * No pneumatic pump or undercharge cycle can push air into a tank above it. */
double ah_engine_max_tank_pressure(const ah_engine *e);

#endif
