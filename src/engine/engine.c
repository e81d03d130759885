/* engine.c — Table I defaults and validation of the engine parameters. */
#include "engine.h"

#include <math.h>
#include <stddef.h>

#include "units.h"

#define RPM AH_RPM

#define F(name, field, unit, req) {name, offsetof(ah_engine, field), unit, req}
const ah_engine_field ah_engine_fields[] = {
    F("displacement", displacement, "m^3", 1),
    F("compression_ratio", compression_ratio, "V_M / V_m", 1),
    F("gas_constant", gas.r, "J/(kg K)", 1),
    F("gamma", gas.gamma, "c_p / c_v", 1),
    F("intake_pressure", intake_pressure, "Pa", 1),
    F("intake_temperature", intake_temperature, "K", 1),
    F("exhaust_pressure", exhaust_pressure, "Pa", 1),
    F("backflow_temperature", backflow_temperature, "K", 0),
    F("lhv", lhv, "J/kg", 1),
    F("combustion_efficiency", combustion_efficiency, "fraction", 1),
    F("eps_v", eps_v, "fraction", 1),
    F("afr_stoich", afr_stoich, "ratio", 0),
    F("afr_rich", afr_rich, "ratio", 0), /* default: afr_stoich */
    F("throttle_min_pressure", throttle_min_pressure, "Pa", 0),
    F("peak_pressure_limit", peak_pressure_limit, "Pa", 0),
    F("idle_speed", idle_speed, "rad/s", 1),
    F("max_speed", max_speed, "rad/s", 0),
    F("friction.a", fmep_a, "bar", 1),
    F("friction.b", fmep_b, "bar per 1000 rpm", 1),
    F("friction.c", fmep_c, "bar per (1000 rpm)^2", 1),
};
#undef F
const int ah_engine_field_count = (int)(sizeof ah_engine_fields / sizeof ah_engine_fields[0]);

void ah_engine_defaults(ah_engine *e)
{
    ah_gas_init(&e->gas, 288.0, 1.4, NULL, 0);
    e->displacement = 2000e-6;
    e->compression_ratio = 10.0;
    e->intake_pressure = 0.1e6;
    e->intake_temperature = 300.0;
    e->exhaust_pressure = 0.11e6;
    e->backflow_temperature = 300.0;
    e->lhv = 42500e3;
    e->combustion_efficiency = 0.8;
    e->eps_v = 0.5;
    e->afr_stoich = 14.6;
    e->afr_rich = 14.6;
    e->control = AH_CONTROL_THROTTLE;
    e->throttle_min_pressure = 0.01e6;
    e->peak_pressure_limit = 12e6;
    e->fmep_a = 0.776;
    e->fmep_b = 0.189;
    e->fmep_c = 0.0209;
    e->idle_speed = 800.0 * RPM;
    e->max_speed = 6000.0 * RPM;
    ah_engine_init(e, NULL, 0);
}

static ah_status positive(double v, const char *name, const char *unit, char *err, size_t errsz)
{
    if (!(v > 0.0) || !isfinite(v))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.%s = %g %s is not allowed: it must be positive and finite", name,
                       v, unit);
    return AH_OK;
}

ah_status ah_engine_init(ah_engine *e, char *err, size_t errsz)
{
    ah_status rc;
    if ((rc = ah_gas_init(&e->gas, e->gas.r, e->gas.gamma, err, errsz)))
        return rc;
    struct {
        double v;
        const char *name, *unit;
    } pos[] = {
        {e->displacement, "displacement", "m^3"},
        {e->intake_pressure, "intake_pressure", "Pa"},
        {e->intake_temperature, "intake_temperature", "K"},
        {e->exhaust_pressure, "exhaust_pressure", "Pa"},
        {e->backflow_temperature, "backflow_temperature", "K"},
        {e->lhv, "lhv", "J/kg"},
        {e->afr_stoich, "afr_stoich", ""},
        {e->afr_rich, "afr_rich", ""},
        {e->throttle_min_pressure, "throttle_min_pressure", "Pa"},
        {e->peak_pressure_limit, "peak_pressure_limit", "Pa"},
        {e->idle_speed, "idle_speed", "rad/s"},
        {e->max_speed, "max_speed", "rad/s"},
    };
    for (size_t i = 0; i < sizeof pos / sizeof pos[0]; i++)
        if ((rc = positive(pos[i].v, pos[i].name, pos[i].unit, err, errsz)))
            return rc;
    if (!(e->compression_ratio > 1.0) || !isfinite(e->compression_ratio))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.compression_ratio = %g is not allowed: it must be > 1",
                       e->compression_ratio);
    if (!(e->combustion_efficiency > 0.0 && e->combustion_efficiency <= 1.0))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.combustion_efficiency = %g is not allowed: it must be in (0, 1]",
                       e->combustion_efficiency);
    if (!(e->eps_v >= 0.0 && e->eps_v <= 1.0))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.eps_v = %g is not allowed: it must be in [0, 1]", e->eps_v);
    if (e->afr_rich > e->afr_stoich)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.afr_rich = %g is not allowed: the richest air-fuel ratio cannot "
                       "be leaner than afr_stoich = %g",
                       e->afr_rich, e->afr_stoich);
    if (e->throttle_min_pressure >= e->intake_pressure)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.throttle_min_pressure = %g Pa is not allowed: it must be below "
                       "intake_pressure = %g Pa",
                       e->throttle_min_pressure, e->intake_pressure);
    if (e->idle_speed >= e->max_speed)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.idle_speed = %g rad/s is not allowed: it must be below max_speed "
                       "= %g rad/s",
                       e->idle_speed, e->max_speed);
    if (!isfinite(e->fmep_a) || !isfinite(e->fmep_b) || !isfinite(e->fmep_c))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine friction coefficients (a, b, c) = (%g, %g, %g) must be finite",
                       e->fmep_a, e->fmep_b, e->fmep_c);
    if (e->control != AH_CONTROL_THROTTLE && e->control != AH_CONTROL_QUALITY)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "engine.load_control = %d is not allowed: it must be throttle or quality",
                       (int)e->control);
    e->v_min = e->displacement / (e->compression_ratio - 1.0);
    e->v_max = e->v_min + e->displacement;
    return AH_OK;
}

double ah_engine_max_tank_pressure(const ah_engine *e)
{
    return ah_engine_compression_pressure(e, e->intake_pressure);
}
