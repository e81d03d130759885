/* script_test.h — the Lua side of `airhybrid test` and `airhybrid cycle-info`: loading a
 * scenario file to learn what it holds (probe), running one of its scenarios with the time
 * series collected and its expectations (lua/airhybrid/expect.lua) evaluated, and loading a
 * driving cycle by itself.  Results are JSON objects, so that a forked worker can send them
 * through a pipe; nothing here includes lua.h for its callers.
 */
#ifndef AH_SCRIPT_TEST_H
#define AH_SCRIPT_TEST_H

#include <jansson.h>

#include "script.h"
#include "trace.h"

/* Loads the file in S (a fresh state) without running any simulation and tells what it holds:
 *   {"kind": "scenarios", "entries": [{"name", "skip"?, "error"?, "no_expect"?,
 *                                      "deps": [{"raw", "path"?, "error"?}]}]}
 *   {"kind": "none", "reason": "..."}       (not a scenario: the runner ignores the file)
 * deps are the other scenario files the entry's `compare` expectations name, resolved
 * (realpath) relative to the file's directory.  A file that does not load is AH_ERR_SCRIPT
 * with the message in err.  *out is owned by the caller. */
ah_status ah_script_test_probe(ah_script *S, const char *path, json_t **out, char *err,
                               size_t errsz);

/* One run of a test: entry `index` (0-based, in the order the probe listed) of path.  others
 * maps resolved paths of compared scenarios to {"summary": {...}} or {"error": "..."}; with
 * evaluate = 0 the expectations are not evaluated (a run only to give its summary to others).
 * The summary's corrected_fuel_energy_J is computed as `airhybrid run` computes it
 * (ah_j1711_correct, the same reruns from fresh states made with opts) when an expectation of
 * the entry reads it, when a check function reads it, or when `correct` says that others
 * compare with it; else it is the run's own figure when no reruns are needed (no tank, or a
 * charge-sustaining run) and null otherwise.  opts NULL: no reruns. */
typedef struct {
    const char *path;
    int index;
    const json_t *others;
    int evaluate;
    int correct;
    const ah_script_opts *opts; /* the options S was made with */
} ah_test_job;

/* Runs jb in S, a fresh state.  On success *out = {"name", "summary", "results": [{"name",
 * "status", "text", "detail"?}]} or {"name", "skip": "why"}.  A scenario that fails to load or
 * stops mid-run returns its status with the message in err, and *out = {"name"} when the name
 * is known. */
ah_status ah_script_test_run(ah_script *S, const ah_test_job *jb, json_t **out, char *err,
                             size_t errsz);

/* Gives S's scripts `require "airhybrid.testing"` (the data directory's cycle names, as
 * generators such as scenarios/reference_cycles.lua read them), as `airhybrid test` does;
 * `airhybrid run` gives it too, so that it runs such a file's scenarios. */
void ah_script_test_module(ah_script *S);

/* A driving cycle by itself (script_cycle.c): a shipped name (nedc, ece15, eudc), NAME of
 * NAME.csv in a declared data directory, or a Lua file returning a cycle table (or a scenario
 * table, whose cycle is taken).  The samples are copied into out (free with ah_trace_free);
 * name gets the cycle's name.  Messages name the file and the field. */
ah_status ah_script_load_cycle(ah_script *S, const char *spec, ah_trace *out, char *name,
                               size_t namesz, char *err, size_t errsz);

#endif
