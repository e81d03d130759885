/* ahtrace.h — driving-cycle traces the unit tests of the drive layer share. */
#ifndef AH_TEST_TRACE_H
#define AH_TEST_TRACE_H

#include "trace.h"

/* A steady trace: speed v (m/s) from t = 0 to duration (s); ah_trace_free it. */
static inline ah_trace ah_test_flat(double v, double duration)
{
    ah_trace tr;
    ah_trace_alloc(&tr, 2, 0, NULL, 0);
    tr.t[0] = 0.0;
    tr.t[1] = duration;
    tr.v[0] = tr.v[1] = v;
    return tr;
}

#endif
