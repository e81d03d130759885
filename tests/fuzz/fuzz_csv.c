/* fuzz_csv.c — libFuzzer target (a): the CSV cycle reader.  Any bytes: ah_trace_parse_csv either
 * fails with a message or gives a trace that passes ah_trace_check, whose statistics are
 * finite.  Build with -DAH_FUZZ=ON (docs/security.md). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "trace.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[1024];
    ah_trace tr;
    /* the reader takes text that need not end in NUL: give it exactly the bytes */
    char *text = malloc(size ? size : 1);
    if (!text) return 0;
    memcpy(text, data, size);
    ah_status rc = ah_trace_parse_csv(text, size, "fuzz.csv", &tr, err, sizeof err);
    if (rc == AH_OK) {
        if (ah_trace_check(&tr, "fuzz.csv", err, sizeof err) != AH_OK) abort();
        ah_vehicle v;
        ah_vehicle_defaults(&v);
        ah_trace_stats st;
        ah_trace_stats_compute(&tr, &v, &st);
        if (!isfinite(st.duration) || !isfinite(st.distance) || st.distance < 0) abort();
        (void)ah_trace_speed(&tr, tr.t[0] + 0.5 * st.duration, NULL);
        ah_trace_free(&tr);
    } else if (err[0] == '\0' || tr.n != 0 || tr.t || tr.v || tr.grade) {
        abort(); /* a failure must say why and leave the trace empty */
    }
    free(text);
    return 0;
}
