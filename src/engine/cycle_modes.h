/* cycle_modes.h — one pure function per mode family: the ideal cycles of eqs 1-49.
 *
 * The motor (eqs 1-11) and the pump (eqs 12-20) are in cycle_motor.c and cycle_pump.c; the
 * four-stroke modes, conventional (eqs 46-49), supercharge (eqs 21-42), undercharge (eqs 43-45)
 * and cut-off, in cycle_fourstroke.c.  Callers normally go through ah_cycle_eval (cycle.h).
 */
#ifndef AH_CYCLE_MODES_H
#define AH_CYCLE_MODES_H

#include "cycle_types.h"

/* Pneumatic motor, two-stroke (eqs 1-11).  Load: c->charging_close = V_3 in [V_m, V_M]; or, at
 * low load, c->charging_close_pressure = p_3 in [p_e, p_t] with V_3 = V_m (points 2 and 3
 * superimposed).  Default: full expansion (p_4 = p_e, ah_motor_full_expansion_volume). */
ah_status ah_cycle_motor(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                         ah_cycle *out, char *err, size_t errsz);
/* V_3 giving p_4 = p_e, or V_m when the tank is too low for any isobaric admission. */
double ah_motor_full_expansion_volume(const ah_engine *e, double tank_pressure);

/* Pneumatic pump, two-stroke (eqs 12-20).  Load: c->intake_close = V_2' (default V_M: the
 * greatest braking mass); c->charging_open (default: when the compression reaches p_t; a
 * larger volume advances the opening, a smaller one retards it, Figure 4); c->charging_close =
 * V_4' (default V_m); c->exhaust_open (default: no exhaust opening; V_m or V_4' removes the
 * expansion, Figure 4) with c->exhaust_close (default: the volume V_1 of eq 13). */
ah_status ah_cycle_pump(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                        ah_cycle *out, char *err, size_t errsz);
/* The opening volume of the charging valve at which compression reaches p_t (point 3). */
double ah_pump_natural_opening_volume(const ah_engine *e, double tank_pressure);

/* Conventional combustion, four-stroke (eqs 46-49 with the heat release of eqs 33-41).
 * Load: c->intake_pressure (throttle control, default wide open) or c->fuel_mass (quality
 * control, default the richest mixture). */
ah_status ah_cycle_conventional(const ah_engine *e, const ah_controls *c, ah_cycle *out,
                                char *err, size_t errsz);

/* Pneumatic supercharging (eqs 21-42).  Load: c->charging_open = V_10 (default: no tank air,
 * V_10 where compression reaches p_t); c->charging_close = V_12 <= V_10 (default V_10, the
 * optimum the paper names: close as soon as the cylinder reaches p_t).  Fuel follows the
 * load-control model on the trapped air m_12. */
ah_status ah_cycle_supercharge(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                               ah_cycle *out, char *err, size_t errsz);

/* Undercharging (eqs 43-45).  Load: c->charging_close = V_12 in [V_m, V_10] (default V_10: no
 * tank charging), with the intake pressure or fuel mass as in conventional mode.  V_10 follows
 * eq 43; unreachable when the compression cannot reach p_t. */
ah_status ah_cycle_undercharge(const ah_engine *e, ah_reservoir tank, const ah_controls *c,
                               ah_cycle *out, char *err, size_t errsz);

/* Overrun fuel cut-off: the four-stroke cycle motored with the throttle closed, no fuel. */
ah_status ah_cycle_cutoff(const ah_engine *e, ah_cycle *out, char *err, size_t errsz);

#endif
