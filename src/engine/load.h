/* load.h — load solving: each mode's torque envelope and the valve event (or throttle, or
 * fuel) that delivers a requested brake torque (paper section 3, with friction eq 51).
 *
 * Every mode is driven along one monotone control path x (docs/model.md, "load paths"):
 * motor: p_3 at V_m then V_3 (eqs 1-11); pump: intake closing V_2', then an advanced
 * charging-valve opening (eqs 12-20, Figure 4); conventional: intake pressure or fuel (eqs
 * 46-49); supercharge: charging opening V_10 up to the peak-pressure limit (eqs 21-42);
 * undercharge: intake pressure (or fuel) with V_12 = V_m, then V_12 at full load (eqs 43-45).
 * The work is closed-form where the paper's equations allow it (motor, pump, conventional)
 * and from the full cycle otherwise; the solve is Brent's method to a relative work
 * tolerance of 1e-10 of the envelope width.
 */
#ifndef AH_LOAD_H
#define AH_LOAD_H

#include "cycle.h"
#include "units.h"

typedef enum {
    AH_FIT_EXACT = 0,   /* the requested torque is delivered */
    AH_FIT_CLAMPED_MAX, /* above the envelope: its greatest torque is delivered */
    AH_FIT_CLAMPED_MIN  /* below the envelope: its least torque is delivered */
} ah_load_fit;

/* What one operating point costs and delivers, per engine cycle. */
typedef struct {
    ah_mode mode;
    ah_load_fit fit;
    ah_controls controls;     /* the valve events / throttle / fuel that deliver it */
    int revolutions;          /* per cycle: 1 or 2 (0 when off) */
    double torque;            /* N m, brake */
    double indicated_torque;  /* N m */
    double friction_torque;   /* N m */
    double work;              /* J per cycle, indicated */
    double fuel;              /* kg per cycle */
    double heat;              /* J per cycle released into the gas */
    double tank_mass;         /* kg per cycle into the tank (net) */
    double tank_enthalpy;     /* J per cycle into the tank (net) */
    double tank_exergy;       /* J per cycle: the tank's exergy change, dead state the intake
                               * (p_i, T_i): dH (1 - T_i/T_t) - dm T_i s(T_t, p_t), docs/model.md
                               * 6 (0 when no air flows or the tank state is not given) */
    double intake_mass;       /* kg per cycle from the intake (net) */
    double intake_enthalpy;   /* J per cycle from the intake (net) */
    double exhaust_mass;      /* kg per cycle to the exhaust (net) */
    double exhaust_enthalpy;  /* J per cycle to the exhaust (net) */
    double peak_pressure;     /* Pa */
} ah_operating_point;

/* How many of op's cycles an engine turning at omega (rad/s) runs in h seconds: omega h /
 * (2 pi revolutions), 0 when it is off.  What a step books of every per-cycle quantity
 * (sim.c's step and the optimiser's stage model alike). */
static inline double ah_load_cycles(const ah_operating_point *op, double omega, double h)
{
    return op->revolutions > 0 ? omega * h / (2.0 * AH_PI * op->revolutions) : 0.0;
}

typedef struct {
    const ah_engine *e;
    double eps_g1;       /* (V_M / V_m)^(gamma - 1) */
    double eps_g;        /* (V_M / V_m)^gamma */
    double cutoff_work;  /* J per cycle, motored with the throttle closed */
    /* Throttle control: with stoichiometric fuel no temperature of the conventional cycle
     * depends on the intake pressure, so every per-cycle quantity is affine in it:
     * q(p) = conv_zero.q + p conv_slope.q (exact, docs/model.md 3.3). */
    ah_operating_point conv_zero, conv_slope;
    ah_operating_point cutoff; /* the cut-off cycle (without the speed-dependent friction) */
} ah_load_model;

/* e must outlive lm and already be ah_engine_init'ed. */
void ah_load_model_init(ah_load_model *lm, const ah_engine *e);


typedef struct {
    double torque_min; /* N m, brake (after friction) */
    double torque_max; /* N m */
    double x_min, x_max; /* the control path's ends */
} ah_envelope;


/* Least and greatest brake torque of a mode at engine speed omega (rad/s) and tank state.
 * AH_ERR_UNREACHABLE, with the reason in err, when the mode cannot run at all (an empty or
 * full tank, a tank below the intake pressure for supercharging, ...). */
ah_status ah_load_envelope(const ah_load_model *lm, ah_mode mode, double omega,
                           ah_reservoir tank, ah_envelope *env, char *err, size_t errsz);

/* The operating point delivering brake torque `torque` (N m), clamped to the envelope (see
 * op->fit).  Modes off, idle and cutoff have one torque whatever the request (off: nothing;
 * idle: zero brake torque; cutoff: fixed), and op->fit compares the request with it:
 * exact when equal (to rounding), clamped_max above, clamped_min below. */
ah_status ah_load_solve(const ah_load_model *lm, ah_mode mode, double omega, ah_reservoir tank,
                        double torque, ah_operating_point *op, char *err, size_t errsz);

/* What the solve of a full-cycle pneumatic mode (supercharge, undercharge) computes from the
 * tank state alone, kept for the next solve at the same state: the path's ends (after the
 * peak-pressure limit), their cycles and the junction of the two segments.  The step loop
 * asks for undercharging at an unchanged tank in every step whose request falls back (the
 * tank changes only when air flows), and these ends are most of a solve's cost.  A memo
 * belongs to one caller (it is not shared between threads); zero it before the first use.
 * The tank state is matched bit for bit and a cycle does not depend on the engine speed
 * (only the friction does, recomputed), so a solve with a memo gives exactly the numbers of
 * one without. */
typedef struct {
    int valid;              /* the fields below hold the ends for (mode, p, T) */
    int has_joint;          /* joint holds the cycle at x = 1 */
    ah_mode mode;
    double p, T;            /* Pa, K: the tank state they were computed at */
    double x0, x1;          /* the path's ends, x1 after the peak-pressure limit */
    double p_lo, v10_wot;   /* undercharge: the path's constants (path_range) */
    ah_operating_point a, b, joint; /* the cycles at x0, x1 and 1 (torques at any speed) */
} ah_load_memo;

/* ah_load_solve with a memo (NULL: none) for the full-cycle pneumatic modes. */
ah_status ah_load_solve_memo(const ah_load_model *lm, ah_load_memo *memo, ah_mode mode,
                             double omega, ah_reservoir tank, double torque,
                             ah_operating_point *op, char *err, size_t errsz);

/* The operating point for explicit controls (a strategy's own valve events): the full
 * cycle with those controls. */
ah_status ah_load_apply(const ah_load_model *lm, ah_mode mode, double omega, ah_reservoir tank,
                        const ah_controls *c, ah_operating_point *op, char *err, size_t errsz);

/* a <- (1 - f) a + f b for every per-cycle quantity: a fraction f of the cycles run as b
 * (the peak pressure is the greater).  Partial cut-off in overrun and at idle. */
void ah_load_blend(ah_operating_point *a, const ah_operating_point *b, double f);

/* Fills op from a full cycle (used by ah_load_apply and by tests). */
void ah_load_from_cycle(const ah_load_model *lm, const ah_cycle *cy, double omega,
                        ah_operating_point *op);

#endif
