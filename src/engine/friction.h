/* friction.h — engine friction, Bidan model (paper eq 51).
 *
 * W_f = (V_M - V_m)(a + b N + c N^2) per four-stroke cycle.  The paper gives no units; the only
 * reading that gives a plausible friction mean effective pressure for a 2 L engine is FMEP in
 * bar with N in 1000 rpm (1.2376 bar at 2000 rpm).  Friction is applied as a torque,
 * FMEP V_d / (4 pi), so that it is the same for two- and four-stroke modes.
 */
#ifndef AH_FRICTION_H
#define AH_FRICTION_H

#include "engine.h"

/* Friction mean effective pressure, Pa, at engine speed omega (rad/s, >= 0). */
double ah_friction_fmep(const ah_engine *e, double omega);

/* Friction torque, N m (>= 0 for the paper's coefficients), at engine speed omega (rad/s). */
double ah_friction_torque(const ah_engine *e, double omega);

#endif
