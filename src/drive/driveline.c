/* driveline.c — eqs 56, 60-61 (see driveline.h). */
#include "driveline.h"

#include <math.h>

#include "units.h"

void ah_driveline_defaults(ah_driveline *d)
{
    d->clutch_slip_speed = 1000.0 * AH_RPM;
    d->fuel_cutoff = 1;
}

ah_status ah_driveline_check(const ah_driveline *d, char *err, size_t errsz)
{
    if (!(d->clutch_slip_speed >= 0.0) || !isfinite(d->clutch_slip_speed))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "driveline.clutch_slip_speed = %g rad/s is not allowed: it must be >= 0",
                       d->clutch_slip_speed);
    return AH_OK;
}

double ah_driveline_speed(const ah_vehicle *v, int gear, double speed)
{
    return v->gear_ratios[gear - 1] * speed / v->wheel_radius;
}

double ah_driveline_force(const ah_vehicle *v, int gear, double torque)
{
    double k = v->gear_ratios[gear - 1] / v->wheel_radius;
    return torque >= 0.0 ? k * v->driveline_efficiency * torque
                         : k * torque / v->driveline_efficiency;
}

double ah_driveline_torque(const ah_vehicle *v, int gear, double force)
{
    double k = v->gear_ratios[gear - 1] / v->wheel_radius;
    return force >= 0.0 ? force / (k * v->driveline_efficiency)
                        : force * v->driveline_efficiency / k;
}
