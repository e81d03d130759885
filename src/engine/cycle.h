/* cycle.h — the ideal thermodynamic cycle of each operating mode (paper section 3, eqs 1-49).
 *
 * One pure function per mode evaluates one periodic (steady) cycle for an engine, a tank
 * state (p_t, T_t) and valve events given as cylinder volumes.  Each returns the work
 * delivered to the crankshaft, fuel, the air exchanged with the tank and the state points
 * numbered as in Figures 2-6, together with a per-process ledger (work, heat, enthalpy
 * carried by the flows, entropy generated) so that the first and second laws can be checked
 * process by process.  Sign conventions: work is positive when the gas drives the piston;
 * tank mass and enthalpy are positive into the tank.
 */
#ifndef AH_CYCLE_H
#define AH_CYCLE_H

#include "cycle_modes.h"

/* Dispatch on mode (off and idle have no cycle of their own: idle is conventional). */
ah_status ah_cycle_eval(const ah_engine *e, ah_mode mode, ah_reservoir tank,
                        const ah_controls *c, ah_cycle *out, char *err, size_t errsz);

/* Mode characteristics: eq 11 (motor specific work xi, J/kg, positive when delivering), eq 20
 * (pump specific mass zeta, kg/J of braking work), eqs 42/45/49 (efficiency: work over
 * m_f Q_LHV), and IMEP = work / displacement (Pa). NAN where undefined. */
double ah_cycle_specific_work(const ah_cycle *cy);
double ah_cycle_specific_mass(const ah_cycle *cy);
double ah_cycle_efficiency(const ah_engine *e, const ah_cycle *cy);
double ah_cycle_imep(const ah_engine *e, const ah_cycle *cy);

#endif
