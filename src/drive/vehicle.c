/* vehicle.c — road loads, eqs 57-58, Table III defaults. */
#include "vehicle.h"

#include <math.h>

#include "units.h"

void ah_vehicle_defaults(ah_vehicle *v)
{
    static const double k[] = {13.45, 7.57, 5.01, 3.77, 2.84};
    v->mass = 800.0;
    v->rolling_coefficient = 0.00863;
    v->frontal_area = 2.06;
    v->drag_coefficient = 0.312;
    v->air_density = 1.293;
    v->wheel_radius = 0.282;
    v->n_gears = 5;
    for (int i = 0; i < 5; i++) v->gear_ratios[i] = k[i];
    v->driveline_efficiency = 0.8;
    v->gravity = AH_G0;
}

ah_status ah_vehicle_check(const ah_vehicle *v, char *err, size_t errsz)
{
    struct {
        double x;
        const char *name, *unit;
    } pos[] = {
        {v->mass, "mass", "kg"},
        {v->frontal_area, "frontal_area", "m^2"},
        {v->air_density, "air_density", "kg/m^3"},
        {v->wheel_radius, "wheel_radius", "m"},
        {v->gravity, "gravity", "m/s^2"},
    };
    for (size_t i = 0; i < sizeof pos / sizeof pos[0]; i++)
        if (!(pos[i].x > 0.0) || !isfinite(pos[i].x))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "vehicle.%s = %g %s is not allowed: it must be positive and finite",
                           pos[i].name, pos[i].x, pos[i].unit);
    if (!(v->rolling_coefficient >= 0.0) || !isfinite(v->rolling_coefficient))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "vehicle.rolling_coefficient = %g is not allowed: it must be >= 0",
                       v->rolling_coefficient);
    if (!(v->drag_coefficient >= 0.0) || !isfinite(v->drag_coefficient))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "vehicle.drag_coefficient = %g is not allowed: it must be >= 0",
                       v->drag_coefficient);
    if (!(v->driveline_efficiency > 0.0 && v->driveline_efficiency <= 1.0))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "vehicle.driveline_efficiency = %g is not allowed: it must be in (0, 1]",
                       v->driveline_efficiency);
    if (v->n_gears < 1 || v->n_gears > AH_MAX_GEARS)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "vehicle.gear_ratios has %d entries: between 1 and %d are allowed",
                       v->n_gears, AH_MAX_GEARS);
    for (int i = 0; i < v->n_gears; i++) {
        if (!(v->gear_ratios[i] > 0.0) || !isfinite(v->gear_ratios[i]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "vehicle.gear_ratios[%d] = %g is not allowed: ratios must be "
                           "positive",
                           i + 1, v->gear_ratios[i]);
        if (i > 0 && !(v->gear_ratios[i] < v->gear_ratios[i - 1]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "vehicle.gear_ratios[%d] = %g is not allowed: ratios must descend "
                           "(gear_ratios[%d] = %g)",
                           i + 1, v->gear_ratios[i], i, v->gear_ratios[i - 1]);
    }
    return AH_OK;
}

double ah_vehicle_rolling_force(const ah_vehicle *v, double grade)
{
    double f = v->mass * v->gravity * v->rolling_coefficient;
    return grade == 0.0 ? f : f / hypot(1.0, grade); /* a flat road is the common case */
}

double ah_vehicle_aero_force(const ah_vehicle *v, double speed)
{
    return 0.5 * v->air_density * v->frontal_area * v->drag_coefficient * speed * speed;
}

double ah_vehicle_grade_force(const ah_vehicle *v, double grade)
{
    return grade == 0.0 ? 0.0 : v->mass * v->gravity * grade / hypot(1.0, grade);
}
