/* cycle_types.c — process-kind names and the controls' defaults (cycle_types.h). */
#include "cycle_types.h"

#include <math.h>

const char *ah_proc_kind_name(ah_proc_kind k)
{
    switch (k) {
    case AH_PROC_ISENTROPE: return "isentrope";
    case AH_PROC_ISOBAR: return "isobar";
    case AH_PROC_ISOCHORE: return "isochore";
    }
    return "?";
}

void ah_controls_default(ah_controls *c)
{
    c->charging_open = NAN;
    c->charging_close = NAN;
    c->charging_close_pressure = NAN;
    c->intake_close = NAN;
    c->exhaust_open = NAN;
    c->exhaust_close = NAN;
    c->intake_pressure = NAN;
    c->fuel_mass = NAN;
}
