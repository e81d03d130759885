/* numeric.h — range tests every layer shares: a closed interval with the tolerance of a
 * value written out to about ten significant digits, and the clamp that follows it. */
#ifndef AH_NUMERIC_H
#define AH_NUMERIC_H

#include <math.h>

/* Relative tolerance of ah_within: a bound that a user copies to ten significant digits (V_m
 * = 2.2222222222e-4 m^3 for the Table I engine, 1e-11 below the exact 2/9 * 1e-3) is the
 * bound.  Physically nothing: 1e-9 of a cylinder volume is 0.2 mm^3. */
#define AH_WITHIN_RTOL 1e-9

/* v in [lo, hi] up to AH_WITHIN_RTOL of the larger bound's magnitude; NaN is never within. */
static inline int ah_within(double v, double lo, double hi)
{
    double tol = AH_WITHIN_RTOL * (fabs(lo) > fabs(hi) ? fabs(lo) : fabs(hi));
    return v >= lo - tol && v <= hi + tol;
}

/* v clamped to [lo, hi] (for a value ah_within accepted: it moves by the tolerance at most). */
static inline double ah_clamp(double v, double lo, double hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

#endif
