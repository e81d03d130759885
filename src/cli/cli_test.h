/* cli_test.h — the modules of the test runner, `airhybrid test` (cli_test.c): what the runner
 * keeps (files, entries, counts), the planner (cli_test_plan.c: finding the files, probing
 * them, the order scenarios run in and what they compare with), the pool of forked workers
 * (cli_test_pool.c: process groups, caps on what a worker sends, signals, retries), the JUnit
 * writer (cli_test_junit.c) and the one sanitising of every text the runner prints or writes
 * (cli_test_text.c).  Internal to src/cli/: ah_tr_ names.
 */
#ifndef AH_CLI_TEST_H
#define AH_CLI_TEST_H

#include <limits.h>
#include <stdio.h>

#include <jansson.h>

#include "script.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

/* The caps that bound the runner's memory whatever the scenarios do (docs/security.md): what
 * one worker prints is kept up to AH_TR_OUTPUT_CAP bytes, every text of its answer (check
 * values, messages, names) up to AH_TR_TEXT_CAP, its whole answer up to AH_TR_ANSWER_CAP; a
 * marker says how much was cut. */
#define AH_TR_OUTPUT_CAP (256 * 1024)
#define AH_TR_TEXT_CAP (8 * 1024)
#define AH_TR_ANSWER_CAP (16 * 1024 * 1024)
/* After a worker exits, its pipes are read this long more (s): a process it left behind that
 * holds them is killed with its process group then. */
#define AH_TR_EXIT_GRACE 0.5

typedef struct {
    ah_script_opts so;
    int jobs;
    const char *filter;
    const char *junit;
    double timeout; /* s */
    int verbose;
    int no_fork;
} test_opts;

/* ---- small helpers (cli_test_text.c) ------------------------------------------------------ */

typedef struct {
    char *p;
    size_t n, cap;
} ah_tr_buf;

double ah_tr_now(void);
char *ah_tr_strdup(const char *s); /* exits 2 when out of memory */
void ah_tr_buf_add(ah_tr_buf *b, const char *s, size_t n);
json_t *ah_tr_jstr(const char *s); /* a JSON string even from bytes that are not UTF-8 */
const char *ah_tr_jget_str(const json_t *o, const char *key);
/* The message without its Lua traceback (kept with verbose). */
void ah_tr_message_text(const char *msg, int verbose, ah_tr_buf *out);
/* Every string in j longer than cap bytes cut there (at a character boundary) with
 * " [... N bytes cut]" appended: a worker's answer stays small whatever a scenario puts in
 * its check values, messages or names. */
void ah_tr_cap_strings(json_t *j, size_t cap);
/* Writes s for a terminal or a log: control characters (but newline and tab), DEL, the C1
 * controls and bytes that are not well-formed UTF-8 become '?', so a scenario's text cannot
 * move the cursor, rewrite a line or start an escape sequence. */
void ah_tr_put_terminal(FILE *f, const char *s, size_t n);
/* Writes s as XML character data (attribute-safe): only characters XML 1.0 allows, the rest
 * '?'; markup characters escaped. */
void ah_tr_put_xml(FILE *f, const char *s);

/* ---- what the runner keeps ---------------------------------------------------------------- */

typedef struct {
    char *path;          /* as found: the sort key and what messages show */
    char real[PATH_MAX]; /* resolved */
    json_t *probe;       /* the probe's answer, NULL when the file did not load */
    char *error;         /* why the file did not load */
    double seconds;
} ah_tr_file;

enum { AH_TR_REPORT_ONLY, AH_TR_TEST, AH_TR_SUMMARY }; /* what an entry needs */
enum { AH_TR_PENDING, AH_TR_RUNNING, AH_TR_DONE };

typedef struct {
    int file;           /* index into files, or -1 for a compared file found nowhere else */
    char *path;         /* the file (for summary-only entries: the resolved path) */
    int index;          /* the scenario in the file */
    char *name;
    int kind;           /* AH_TR_REPORT_ONLY, AH_TR_TEST, AH_TR_SUMMARY */
    int no_expect;      /* a test without expectations: run to see that it loads and runs */
    const json_t *deps; /* the probe's deps array (borrowed) */
    int state;
    json_t *result;     /* the worker's answer */
    char *error;        /* load or run failure, worker death */
    char *output;       /* what the worker printed (capped) */
    double seconds;
    int provides;       /* 1: a single-scenario file whose summary others compare with */
} ah_tr_entry;

typedef struct {
    int passed, failed, skipped, scenarios;
} ah_tr_counts;

typedef struct ah_tr_runner ah_tr_runner;
struct ah_tr_runner {
    ah_tr_file *files;
    size_t nfiles;
    ah_tr_entry *entries;
    size_t nentries, cap;
    json_t *others; /* resolved path -> {"summary": ...} | {"error": "..."} */
    const test_opts *to;
    size_t next_probe; /* the next file to probe */
    size_t next_print; /* entries before it have been reported, in order */
    ah_tr_counts c;
    void (*report)(ah_tr_runner *R); /* prints what finished, in path order (cli_test.c) */
};

ah_tr_entry *ah_tr_add_entry(ah_tr_runner *R);
const char *ah_tr_entry_real(const ah_tr_runner *R, const ah_tr_entry *e);

/* ---- the planner (cli_test_plan.c) -------------------------------------------------------- */

/* The files under paths (directories searched for *.lua, helpers skipped), sorted and without
 * duplicates, into R->files; 2 after a message when a path cannot be opened. */
int ah_tr_find_files(ah_tr_runner *R, const char *const *paths, int np, const char *cmd);

/* One job of a worker: probe a file, or run entry `index` of it. */
typedef struct {
    int probe;
    const char *path;
    int index;
    int evaluate;
    int correct; /* others compare with its corrected fuel energy (ah_test_job) */
} ah_tr_job;

/* The two phases the pool runs: pick the next job that is ready (1) or none (0); take back
 * a picked job a worker could not be started for; take a worker's answer (owning it). */
typedef struct {
    int (*pick)(ah_tr_runner *R, ah_tr_job *jb, size_t *target);
    void (*unpick)(ah_tr_runner *R, size_t target);
    void (*done)(ah_tr_runner *R, size_t target, json_t *res, const char *out, double seconds);
} ah_tr_phase;

extern const ah_tr_phase ah_tr_probe_phase;
extern const ah_tr_phase ah_tr_run_phase;

/* After the probes: the entries in file order and the summary-only runs compared scenarios
 * need. */
void ah_tr_plan(ah_tr_runner *R);

/* ---- the pool (cli_test_pool.c) ----------------------------------------------------------- */

/* The job in a fresh Lua state, in this process; its answer with every string capped. */
json_t *ah_tr_do_job(const ah_tr_job *jb, const json_t *others, const test_opts *to);

/* Runs the phase's jobs, at most to->jobs forked workers at a time, until pick has nothing
 * more and every worker has been reaped.  Returns 0, or the signal (SIGINT, SIGTERM) that
 * stopped the runner: it was passed on to every worker's process group, and the workers were
 * reaped. */
int ah_tr_run_pool(ah_tr_runner *R, const ah_tr_phase *ph);

/* SIGINT, SIGTERM and SIGHUP are caught (and passed on to the workers) from here on. */
void ah_tr_catch_signals(void);

/* ---- JUnit (cli_test_junit.c) ------------------------------------------------------------- */

/* Writes R's results to R->to->junit atomically; -1 with err on failure. */
int ah_tr_write_junit(const ah_tr_runner *R, const ah_tr_counts *c, double seconds, char *err,
                      size_t errsz);

#endif
