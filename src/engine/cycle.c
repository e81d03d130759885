/* cycle.c — dispatch to the per-mode cycles (eqs 1-49) and the mode characteristics of eqs
 * 11, 20, 42, 45, 49. */
#include "cycle.h"

#include <math.h>

ah_status ah_cycle_eval(const ah_engine *e, ah_mode mode, ah_reservoir tank,
                        const ah_controls *c, ah_cycle *out, char *err, size_t errsz)
{
    switch (mode) {
    case AH_MODE_MOTOR: return ah_cycle_motor(e, tank, c, out, err, errsz);
    case AH_MODE_PUMP: return ah_cycle_pump(e, tank, c, out, err, errsz);
    case AH_MODE_CONVENTIONAL:
    case AH_MODE_IDLE: return ah_cycle_conventional(e, c, out, err, errsz);
    case AH_MODE_SUPERCHARGE: return ah_cycle_supercharge(e, tank, c, out, err, errsz);
    case AH_MODE_UNDERCHARGE: return ah_cycle_undercharge(e, tank, c, out, err, errsz);
    case AH_MODE_CUTOFF: return ah_cycle_cutoff(e, out, err, errsz);
    case AH_MODE_OFF:
    case AH_MODE_COUNT: break;
    }
    return ah_errf(AH_ERR_RANGE, err, errsz, "mode '%s' has no thermodynamic cycle",
                   ah_mode_name(mode));
}

double ah_cycle_specific_work(const ah_cycle *cy)
{
    double drawn = -cy->tank_mass;
    return drawn > 0.0 ? cy->work / drawn : NAN;
}

double ah_cycle_specific_mass(const ah_cycle *cy)
{
    return cy->work < 0.0 ? cy->tank_mass / -cy->work : NAN;
}

double ah_cycle_efficiency(const ah_engine *e, const ah_cycle *cy)
{
    return cy->fuel > 0.0 ? cy->work / (cy->fuel * e->lhv) : NAN;
}

double ah_cycle_imep(const ah_engine *e, const ah_cycle *cy)
{
    return cy->work / e->displacement;
}
