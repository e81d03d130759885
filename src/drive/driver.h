/* driver.h — the driver who follows the cycle: the wheel force the trace requires.
 * Feed-forward: eq 55 solved for the wheel force with the trace's acceleration over the step
 * (mass times acceleration, plus the road loads of eqs 57-58 and the grade force); feedback on
 * the speed error (proportional with a response time, and optional integral action).
 */
#ifndef AH_DRIVER_H
#define AH_DRIVER_H

#include "vehicle.h"

typedef struct {
    double response_time; /* s: proportional gain m / response_time; <= 0 means one step */
    double integral_time; /* s: integral gain m / (response_time integral_time); 0 = none */
} ah_driver_params;

typedef struct {
    double integral; /* m/s s: integral of the speed error */
} ah_driver;

void ah_driver_defaults(ah_driver_params *p);

/* Demanded wheel force (N) for a step of length dt from t to t + dt: the vehicle at speed v
 * should follow the target from v0* (at t) to v1* (at t + dt) on grade `grade`.  With the
 * default gains the demand brings v exactly onto the trace at t + dt whenever it can. */
double ah_driver_force(const ah_driver_params *p, ah_driver *d, const ah_vehicle *veh,
                       double dt, double v, double v0_target, double v1_target, double grade);

#endif
