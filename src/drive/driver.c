/* driver.c — trace follower: eq 55 solved for the wheel force, with feedback (see driver.h). */
#include "driver.h"

double ah_driver_force(const ah_driver_params *p, ah_driver *d, const ah_vehicle *veh,
                       double dt, double v, double v0_target, double v1_target, double grade)
{
    double m = veh->mass;
    double tau = p->response_time > 0.0 ? p->response_time : dt;
    /* feed-forward: what the trace itself asks for over the step */
    double ff = m * (v1_target - v0_target) / dt + ah_vehicle_aero_force(veh, v) +
                ah_vehicle_grade_force(veh, grade);
    if (v > 0.0 || v1_target > 0.0) ff += ah_vehicle_rolling_force(veh, grade);
    /* feedback on the error now, so that a step behind is caught up */
    double e = v0_target - v;
    double fb = m * e / tau;
    if (p->integral_time > 0.0) {
        d->integral += e * dt;
        fb += m * d->integral / (tau * p->integral_time);
    }
    return ff + fb;
}

void ah_driver_defaults(ah_driver_params *p)
{
    p->response_time = 0.0;
    p->integral_time = 0.0;
}
