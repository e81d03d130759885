/* cylinder.c — ideal single-zone cylinder processes with their ledgers (see cylinder.h). */
#include "cylinder.h"

#include <math.h>
#include <string.h>

#include "numeric.h"

static ah_process *begin(ah_cyl *c, ah_proc_kind kind, ah_port port)
{
    if (c->cy->n_points >= AH_CYCLE_MAX_POINTS) {
        c->overflow = 1;
        return &c->sink;
    }
    ah_process *pr = &c->cy->procs[c->cy->n_points - 1];
    memset(pr, 0, sizeof *pr);
    pr->kind = kind;
    pr->port = port;
    return pr;
}

static void end(ah_cyl *c, const char *label)
{
    ah_cycle *cy = c->cy;
    if (cy->n_points >= AH_CYCLE_MAX_POINTS) {
        c->overflow = 1;
        return;
    }
    ah_point *pt = &cy->points[cy->n_points++];
    size_t n = strlen(label);
    if (n >= sizeof pt->label) n = sizeof pt->label - 1;
    memcpy(pt->label, label, n);
    pt->label[n] = '\0';
    pt->p = c->p;
    pt->V = c->V;
    pt->T = c->T;
    pt->m = c->m;
}

/* Entropy of the cylinder contents (J/K, up to m times a constant). */
static double S(const ah_cyl *c, double m, double T, double p)
{
    return m > 0.0 ? m * ah_gas_s(c->g, T, p) : 0.0;
}

void ah_cyl_start(ah_cyl *c, const ah_gas *g, ah_cycle *cy, ah_mode mode, int revolutions,
                  const char *label, double p, double V, double T)
{
    memset(cy, 0, sizeof *cy);
    cy->mode = mode;
    cy->revolutions = revolutions;
    c->g = g;
    c->cy = cy;
    c->p = p;
    c->V = V;
    c->T = T;
    c->m = p * V / (g->r * T);
    c->overflow = 0;
    end(c, label);
}

void ah_cyl_isentrope_to_volume(ah_cyl *c, double V, const char *label)
{
    ah_process *pr = begin(c, AH_PROC_ISENTROPE, AH_PORT_NONE);
    double ratio = c->V / V;
    double tr = pow(ratio, c->g->gamma - 1.0);
    double p2 = c->p * tr * ratio;
    pr->work = (c->p * c->V - p2 * V) / (c->g->gamma - 1.0);
    c->T *= tr;
    c->p = p2;
    c->V = V;
    end(c, label);
}

void ah_cyl_isentrope_to_pressure(ah_cyl *c, double p, const char *label)
{
    ah_process *pr = begin(c, AH_PROC_ISENTROPE, AH_PORT_NONE);
    double T2 = c->T * pow(p / c->p, c->g->k);
    double V2 = c->m * c->g->r * T2 / p;
    pr->work = (c->p * c->V - p * V2) / (c->g->gamma - 1.0);
    c->T = T2;
    c->p = p;
    c->V = V2;
    end(c, label);
}

void ah_cyl_fill(ah_cyl *c, ah_port port, ah_reservoir src, double p, const char *label)
{
    /* First law at constant volume (eq 1): c_v V dp / r = c_p T_src dm. */
    ah_process *pr = begin(c, AH_PROC_ISOCHORE, port);
    const ah_gas *g = c->g;
    double dm = c->V * (p - c->p) / (g->gamma * g->r * src.T);
    double m2 = c->m + dm;
    double T2 = p * c->V / (g->r * m2);
    pr->m_in = dm;
    pr->h_in = dm * g->cp * src.T;
    pr->s_gen = S(c, m2, T2, p) - S(c, c->m, c->T, c->p) - dm * ah_gas_s(g, src.T, src.p);
    c->m = m2;
    c->T = T2;
    c->p = p;
    end(c, label);
}

void ah_cyl_blowdown(ah_cyl *c, ah_port port, double p, const char *label)
{
    ah_process *pr = begin(c, AH_PROC_ISOCHORE, port);
    const ah_gas *g = c->g;
    double T2 = c->T * pow(p / c->p, g->k);
    double m2 = p * c->V / (g->r * T2);
    double mout = c->m - m2;
    pr->m_out = mout;
    pr->h_out = g->cv * c->V * (c->p - p) / g->r;
    /* Each element leaves at the cylinder's (isentropic) state and is throttled to p:
     * integral of r ln(p_cyl/p) dm, in closed form. */
    pr->s_gen = g->r * (c->m * log(c->p / p) - g->gamma * mout);
    c->m = m2;
    c->T = T2;
    c->p = p;
    end(c, label);
}

void ah_cyl_admit(ah_cyl *c, ah_port port, ah_reservoir src, double V, const char *label)
{
    /* First law at constant pressure (eq 4): c_p p dV / r = c_p T_src dm. */
    ah_process *pr = begin(c, AH_PROC_ISOBAR, port);
    const ah_gas *g = c->g;
    double p = src.p;
    double dm = p * (V - c->V) / (g->r * src.T);
    double m2 = c->m + dm;
    double T2 = m2 > 0.0 ? p * V / (g->r * m2) : src.T;
    pr->work = p * (V - c->V);
    pr->m_in = dm;
    pr->h_in = dm * g->cp * src.T;
    pr->s_gen = S(c, m2, T2, p) - S(c, c->m, c->T, c->p) - dm * ah_gas_s(g, src.T, src.p);
    c->m = m2;
    c->T = T2;
    c->p = p;
    c->V = V;
    end(c, label);
}

void ah_cyl_expel(ah_cyl *c, ah_port port, double V, const char *label)
{
    /* The gas left behind keeps its temperature (eq 17); what leaves carries h(T). */
    ah_process *pr = begin(c, AH_PROC_ISOBAR, port);
    double m2 = c->V > 0.0 ? c->m * V / c->V : 0.0;
    pr->work = c->p * (V - c->V);
    pr->m_out = c->m - m2;
    pr->h_out = pr->m_out * c->g->cp * c->T;
    c->m = m2;
    c->V = V;
    end(c, label);
}

void ah_cyl_heat_volume(ah_cyl *c, double Q, const char *label)
{
    ah_process *pr = begin(c, AH_PROC_ISOCHORE, AH_PORT_NONE);
    pr->heat = Q;
    c->T += Q / (c->m * c->g->cv);
    c->p = c->m * c->g->r * c->T / c->V;
    end(c, label);
}

void ah_cyl_heat_pressure(ah_cyl *c, double Q, const char *label)
{
    ah_process *pr = begin(c, AH_PROC_ISOBAR, AH_PORT_NONE);
    pr->heat = Q;
    c->T += Q / (c->m * c->g->cp);
    double V2 = c->m * c->g->r * c->T / c->p;
    pr->work = c->p * (V2 - c->V);
    c->V = V2;
    end(c, label);
}

void ah_cyl_empty_to_pressure(ah_cyl *c, double p, const char *label)
{
    begin(c, AH_PROC_ISOCHORE, AH_PORT_NONE);
    c->p = p;
    end(c, label);
}

static double rel(double a, double b)
{
    double s = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
    return s > 0.0 ? fabs(a - b) / s : 0.0;
}

double ah_cyl_finish(ah_cyl *c)
{
    ah_cycle *cy = c->cy;
    if (c->overflow || cy->n_points < 2) return -1.0;
    const ah_point *a = &cy->points[0], *b = &cy->points[cy->n_points - 1];
    double mis = rel(a->p, b->p);
    double t;
    if ((t = rel(a->V, b->V)) > mis) mis = t;
    if ((t = rel(a->T, b->T)) > mis) mis = t;
    if ((t = rel(a->m, b->m)) > mis) mis = t;
    cy->n_points--; /* the last process now returns to points[0] */

    const ah_gas *g = c->g;
    double tin_m = 0, tin_h = 0, tout_m = 0, tout_h = 0;
    cy->peak_pressure = 0.0;
    cy->peak_temperature = 0.0;
    for (int i = 0; i < cy->n_points; i++) {
        const ah_process *pr = &cy->procs[i];
        cy->work += pr->work;
        cy->heat += pr->heat;
        cy->entropy_generated += pr->s_gen;
        switch (pr->port) {
        case AH_PORT_TANK: /* out of the cylinder = into the tank */
            tin_m += pr->m_out;
            tin_h += pr->h_out;
            tout_m += pr->m_in;
            tout_h += pr->h_in;
            break;
        case AH_PORT_INTAKE:
            cy->intake_mass += pr->m_in - pr->m_out;
            cy->intake_enthalpy += pr->h_in - pr->h_out;
            break;
        case AH_PORT_EXHAUST:
            cy->exhaust_mass += pr->m_out - pr->m_in;
            cy->exhaust_enthalpy += pr->h_out - pr->h_in;
            break;
        case AH_PORT_NONE:
            break;
        }
        if (cy->points[i].p > cy->peak_pressure) cy->peak_pressure = cy->points[i].p;
        if (cy->points[i].T > cy->peak_temperature && cy->points[i].m > 0.0)
            cy->peak_temperature = cy->points[i].T;
    }
    cy->tank_in_mass = tin_m;
    cy->tank_out_mass = tout_m;
    cy->tank_mass = tin_m - tout_m;
    cy->tank_enthalpy = tin_h - tout_h;
    cy->tank_in_temperature = tin_m > 0.0 ? tin_h / (g->cp * tin_m) : NAN;
    return mis;
}

ah_status ah_cycle_check_peak(const ah_engine *e, const ah_cycle *cy, char *err, size_t errsz)
{
    if (cy->peak_pressure > e->peak_pressure_limit)
        return ah_errf(AH_ERR_PEAK, err, errsz,
                       "%s cycle peak pressure %.4g MPa exceeds engine.peak_pressure_limit = "
                       "%.4g MPa",
                       ah_mode_name(cy->mode), cy->peak_pressure * 1e-6,
                       e->peak_pressure_limit * 1e-6);
    return AH_OK;
}

ah_status ah_cycle_check_tank(ah_reservoir tank, char *err, size_t errsz)
{
    if (!(tank.p > 0.0) || !isfinite(tank.p) || !(tank.T > 0.0) || !isfinite(tank.T))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "tank state p_t = %g Pa, T_t = %g K is not allowed: both must be "
                       "positive and finite",
                       tank.p, tank.T);
    return AH_OK;
}

ah_status ah_cycle_event_volume(const ah_engine *e, const char *name, double *V, char *err,
                                size_t errsz)
{
    if (!ah_within(*V, e->v_min, e->v_max))
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s = %g m^3 is not allowed: it must lie between V_m = %g and V_M = %g "
                       "m^3",
                       name, *V, e->v_min, e->v_max);
    *V = ah_clamp(*V, e->v_min, e->v_max);
    return AH_OK;
}
