/* cylinder.h — the single-zone cylinder processes the ideal cycles are built from.
 *
 * Each call moves the cylinder gas (p, V, T, m) along one ideal process, appends the new state
 * point to the cycle being built and writes the process's ledger: work on the piston,
 * heat, mass and enthalpy through the open valve, entropy generated.  The closed forms are
 * those of the paper: isentropes (eqs 8, 15, 21-22, 30-31, 39, 46-47), constant-volume
 * admission from a reservoir (eqs 1-3, 24-25), constant-pressure admission (eqs 4-5, 26-27),
 * constant-pressure expulsion (eqs 17-18) and the dual heat release (eqs 36-37).  The outflow
 * processes carry the cylinder's own state, never the reservoir's (docs/model.md).
 * Internal to the cycle modules: not part of the library's public surface.
 */
#ifndef AH_CYLINDER_H
#define AH_CYLINDER_H

#include "cycle_types.h"

typedef struct {
    const ah_gas *g;
    ah_cycle *cy;
    double p, V, T, m; /* Pa, m^3, K, kg */
    int overflow;      /* more points than AH_CYCLE_MAX_POINTS were asked for */
    ah_process sink;   /* absorbs the ledger after an overflow; never read */
} ah_cyl;

/* Starts a cycle at state (p, V, T); m follows from the gas law.  Clears *cy. */
void ah_cyl_start(ah_cyl *c, const ah_gas *g, ah_cycle *cy, ah_mode mode, int revolutions,
                  const char *label, double p, double V, double T);

/* Closed, adiabatic, reversible: to volume V, or to pressure p. */
void ah_cyl_isentrope_to_volume(ah_cyl *c, double V, const char *label);
void ah_cyl_isentrope_to_pressure(ah_cyl *c, double p, const char *label);

/* Constant volume, gas flowing in from a reservoir until the cylinder reaches p (<= src.p). */
void ah_cyl_fill(ah_cyl *c, ah_port port, ah_reservoir src, double p, const char *label);

/* Constant volume, gas flowing out into a reservoir at pressure p (< cylinder pressure);
 * the gas left behind expands isentropically. */
void ah_cyl_blowdown(ah_cyl *c, ah_port port, double p, const char *label);

/* Constant pressure src.p (the cylinder's), volume growing to V, gas flowing in at src.T. */
void ah_cyl_admit(ah_cyl *c, ah_port port, ah_reservoir src, double V, const char *label);

/* Constant pressure, volume shrinking to V, the cylinder's own gas flowing out. */
void ah_cyl_expel(ah_cyl *c, ah_port port, double V, const char *label);

/* Heat Q released at constant volume / at constant pressure (eqs 36, 37). */
void ah_cyl_heat_volume(ah_cyl *c, double Q, const char *label);
void ah_cyl_heat_pressure(ah_cyl *c, double Q, const char *label);

/* An empty cylinder (V = 0, m = 0) changing the pressure it is referred to: no ledger. */
void ah_cyl_empty_to_pressure(ah_cyl *c, double p, const char *label);

/* Ends the cycle: checks that the last point equals the first (relative tolerance tol on
 * p, V, T, m), drops the duplicate so that the last process returns to point 0, and sums the
 * ledger into the cycle totals.  Returns the largest relative mismatch found, or -1 when the
 * point table overflowed. */
double ah_cyl_finish(ah_cyl *c);

/* AH_ERR_PEAK (with the cycle left complete in *cy) when the peak pressure exceeds the
 * engine's limit, AH_OK otherwise. */
ah_status ah_cycle_check_peak(const ah_engine *e, const ah_cycle *cy, char *err, size_t errsz);

/* The checks the cycles that exchange air with the tank share (motor, pump, supercharge,
 * undercharge): AH_ERR_RANGE unless the tank's p_t and T_t are positive and finite. */
ah_status ah_cycle_check_tank(ah_reservoir tank, char *err, size_t errsz);
/* A valve event's cylinder volume *V (the control named `name`, m^3) within [V_m, V_M]
 * (ah_within's tolerance), then clamped onto it; AH_ERR_RANGE naming the value otherwise. */
ah_status ah_cycle_event_volume(const ah_engine *e, const char *name, double *V, char *err,
                                size_t errsz);

#endif
