/* driveline.h — gearbox, driveline efficiency and clutch (paper section 4.1, eqs 56, 60-61).
 *
 * Wheel force from engine brake torque through the overall ratio k_d (eq 56).  The driveline
 * efficiency eta_d reduces the power in the direction it flows: driving, F_w = k eta T / r_w;
 * engine braking, F_w = k T / (eta r_w) — eq 56 applied literally to a negative torque would
 * make the driveline a source of energy (docs/model.md).  A combustion engine cannot turn
 * below its minimum speed: the clutch slips (eq 60) and dissipates P_s = T |w_e - w_d| (eq 61).
 * A slipping clutch driven by the faster engine can only transmit driving torque.
 */
#ifndef AH_DRIVELINE_H
#define AH_DRIVELINE_H

#include "vehicle.h"

typedef struct {
    double clutch_slip_speed; /* rad/s: a combustion engine slips the clutch below it (1000 rpm) */
    int fuel_cutoff;          /* 1: a combustion mode asked for less than its least torque cuts
                                 the fuel (overrun cut-off); 0: it stays fired at closed throttle */
} ah_driveline;

void ah_driveline_defaults(ah_driveline *d);
ah_status ah_driveline_check(const ah_driveline *d, char *err, size_t errsz);

/* Engine-side speed of the driveline in gear (1-based): k_d v / r_w, rad/s. */
double ah_driveline_speed(const ah_vehicle *v, int gear, double speed);

/* Wheel force (N) from engine brake torque (N m) in gear: eq 56 with the efficiency applied
 * in the direction the power flows. */
double ah_driveline_force(const ah_vehicle *v, int gear, double torque);

/* Engine brake torque (N m) that gives wheel force F (N) in gear: the inverse of the above. */
double ah_driveline_torque(const ah_vehicle *v, int gear, double force);

#endif
