/* units.h — the few constants and conversions used at the edges (CLI, tables). */
#ifndef AH_UNITS_H
#define AH_UNITS_H

#define AH_PI 3.14159265358979323846
#define AH_RPM (2.0 * AH_PI / 60.0)  /* rad/s per rpm */
#define AH_KMH (1.0 / 3.6)           /* m/s per km/h */
#define AH_G0 9.81                   /* m/s^2, standard gravity used by eq 57 */

#endif
