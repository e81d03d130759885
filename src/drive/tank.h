/* tank.h — the compressed-air tank: constant volume, adiabatic by default (eqs 52-54).
 *
 * Mass balance (eq 52) and energy balance per step.  Charging with air at T_c raises the
 * temperature as eq 53 (dT = (gamma T_c - T) dm / m); discharging cools it as eq 54
 * (dT = (gamma - 1) T dm / m).  Both are applied as one exact energy balance per step,
 * U' = U + H_in - H_out, so that the tank receives exactly the enthalpy the cylinder sends
 * (docs/model.md).  An optional wall conductance h A (W/K) exchanges heat with the ambient.
 */
#ifndef AH_TANK_H
#define AH_TANK_H

#include "gas.h"

typedef struct {
    double volume;              /* m^3 */
    double max_pressure;        /* Pa: no mode pushes air above it; default p_i (V_M/V_m)^gamma */
    double min_pressure;        /* Pa: below it the tank counts as empty */
    double wall_conductance;    /* W/K; 0 = adiabatic (the paper) */
    double ambient_temperature; /* K: wall heat sink and state-of-charge reference */
} ah_tank_params;

typedef struct {
    double m; /* kg */
    double T; /* K */
    double p; /* Pa, from the gas law */
} ah_tank;

ah_status ah_tank_params_check(const ah_tank_params *tp, char *err, size_t errsz);

/* Fills *t with pressure p (Pa) and temperature T (K). */
ah_status ah_tank_init(ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double p,
                       double T, char *err, size_t errsz);

/* Applies one step's exchange with the engine: dm net mass in (kg, signed) and dh net
 * enthalpy in (J, signed; air leaving carries the tank's enthalpy).  Returns AH_ERR_RANGE
 * (and leaves *t unchanged) if the exchange would empty the tank. */
ah_status ah_tank_exchange(ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double dm,
                           double dh, char *err, size_t errsz);

/* Wall heat exchange over dt (s), integrated exactly at constant mass and volume.  Returns
 * the heat lost to the ambient (J, positive when the tank cools). */
double ah_tank_wall_heat(ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double dt);

/* Internal energy c_v m T (J). */
double ah_tank_energy(const ah_tank *t, const ah_gas *g);

/* Flow exergy is not the point here: this is the closed-system exergy of the tank contents
 * relative to the dead state (p0, T0) (J). */
double ah_tank_exergy(const ah_tank *t, const ah_gas *g, double p0, double T0);

/* State of charge on stored mass: m / m_full, m_full = p_max V / (r T_ambient). */
double ah_tank_soc_mass(const ah_tank *t, const ah_tank_params *tp, const ah_gas *g);

/* Pressure fraction p / p_max: in the adiabatic tank this measures the stored internal energy
 * (U = p V / (gamma - 1)) and the work an adiabatic motor can draw. */
double ah_tank_soc_pressure(const ah_tank *t, const ah_tank_params *tp);

/* Exergy relative to (p0, T_ambient) over that of a full tank at (p_max, T_ambient). */
double ah_tank_soc_exergy(const ah_tank *t, const ah_tank_params *tp, const ah_gas *g, double p0);

#endif
