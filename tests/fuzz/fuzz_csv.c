/* fuzz_csv.c — libFuzzer target (a): the cycle readers.  Any bytes: ah_trace_parse (the format
 * detection, the FASTSim, VECTO and SUMO readers, and ah_trace_parse_csv) either fails with a
 * message or gives a trace that passes ah_trace_check, whose statistics are finite, and that
 * each writer writes and the readers read back with the same times.  Build with -DAH_FUZZ=ON
 * (docs/security.md). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "trace_formats.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char err[1024];
    ah_trace tr;
    /* the reader takes text that need not end in NUL: give it exactly the bytes */
    char *text = malloc(size ? size : 1);
    if (!text) return 0;
    memcpy(text, data, size);
    ah_status rc = ah_trace_parse(text, size, "fuzz.csv", &tr, NULL, err, sizeof err);
    if (rc == AH_OK) {
        if (ah_trace_check(&tr, "fuzz.csv", err, sizeof err) != AH_OK) abort();
        ah_vehicle v;
        ah_vehicle_defaults(&v);
        ah_trace_stats st;
        ah_trace_stats_compute(&tr, &v, &st);
        if (!isfinite(st.duration) || !isfinite(st.distance) || st.distance < 0) abort();
        (void)ah_trace_speed(&tr, tr.t[0] + 0.5 * st.duration, NULL);
        for (int f = 0; f < AH_TRACE_FMT_COUNT; f++) {
            char *out;
            size_t len;
            if (ah_trace_write(&tr, (ah_trace_format)f, &out, &len, err, sizeof err) != AH_OK) {
                if (f != AH_TRACE_FMT_SUMO || err[0] == '\0') abort(); /* only a steep grade */
                continue;
            }
            ah_trace back;
            ah_trace_format got;
            if (ah_trace_parse(out, len, "written", &back, &got, err, sizeof err) != AH_OK) {
                /* km/h may come back an ulp above the speed bound; nothing else may fail */
                if (f != AH_TRACE_FMT_VECTO || !(st.max_speed > 0.999999 * AH_TRACE_SPEED_MAX_MPS))
                    abort();
                free(out);
                continue;
            }
            if (got != (ah_trace_format)f || back.n != tr.n) abort();
            for (size_t i = 0; i < tr.n; i++)
                if (back.t[i] != tr.t[i]) abort();
            ah_trace_free(&back);
            free(out);
        }
        ah_trace_free(&tr);
    } else if (err[0] == '\0' || tr.n != 0 || tr.t || tr.v || tr.grade) {
        abort(); /* a failure must say why and leave the trace empty */
    }
    free(text);
    return 0;
}
