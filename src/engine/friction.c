/* friction.c — Bidan friction, eq 51 (units: see friction.h). */
#include "friction.h"

#include "units.h"

double ah_friction_fmep(const ah_engine *e, double omega)
{
    double n = omega / (1000.0 * AH_RPM); /* N in 1000 rpm */
    return 1e5 * (e->fmep_a + n * (e->fmep_b + n * e->fmep_c));
}

double ah_friction_torque(const ah_engine *e, double omega)
{
    return ah_friction_fmep(e, omega) * e->displacement / (4.0 * AH_PI);
}
