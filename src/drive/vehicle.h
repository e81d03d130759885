/* vehicle.h — the car and its road loads (paper section 4.1, eqs 55, 57, 58; Table III).
 *
 * Longitudinal dynamics m dv/dt = F_w - F_r - F_a - F_b - F_g (eq 55, with a road-grade
 * force F_g added for user cycles); rolling resistance F_r = m g k_r (eq 57, times cos of the
 * grade angle); aerodynamic drag F_a = rho A_f C_x v^2 / 2 (eq 58).
 */
#ifndef AH_VEHICLE_H
#define AH_VEHICLE_H

#include "status.h"

#define AH_MAX_GEARS 12

typedef struct {
    double mass;                 /* m_v, kg */
    double rolling_coefficient;  /* k_r */
    double frontal_area;         /* A_f, m^2 */
    double drag_coefficient;     /* C_x */
    double air_density;          /* rho_a, kg/m^3 */
    double wheel_radius;         /* r_w, m */
    int n_gears;
    double gear_ratios[AH_MAX_GEARS]; /* k_d: overall engine-to-wheel ratios, descending */
    double driveline_efficiency; /* eta_d in (0, 1] */
    double gravity;              /* g, m/s^2 */
} ah_vehicle;

/* Table III. */
void ah_vehicle_defaults(ah_vehicle *v);
ah_status ah_vehicle_check(const ah_vehicle *v, char *err, size_t errsz);

/* Rolling resistance (eq 57) on a grade (rise over run), N, >= 0. */
double ah_vehicle_rolling_force(const ah_vehicle *v, double grade);
/* Aerodynamic drag (eq 58), N, at speed v (m/s, >= 0). */
double ah_vehicle_aero_force(const ah_vehicle *v, double speed);
/* Gravity along the road, N, positive uphill. */
double ah_vehicle_grade_force(const ah_vehicle *v, double grade);

#endif
