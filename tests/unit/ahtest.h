/* ahtest.h — shared helpers for the cmocka unit tests. */
#ifndef AH_TEST_H
#define AH_TEST_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

/* Fails with both values printed when |a - b| > tol. */
#define assert_close(a, b, tol)                                                            \
    do {                                                                                   \
        double a_ = (a), b_ = (b), t_ = (tol);                                             \
        if (!(fabs(a_ - b_) <= t_))                                                        \
            fail_msg("%s = %.17g, expected %s = %.17g (tolerance %g)", #a, a_, #b, b_, t_); \
    } while (0)

/* Relative comparison against the magnitude of the expected value. */
#define assert_rel(a, b, rtol) assert_close((a), (b), (rtol) * fabs((double)(b)))

#endif
