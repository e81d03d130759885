/* study.h — design studies (docs/studies.md): the points of a study's design (full
 * factorial, explicit list, seeded Latin hypercube, one at a time), their deterministic
 * shards, the workers that run them (forked processes, each keeping one Lua state), the
 * study's CSV (one tidy row per point, in point order, byte-identical for any -j, sharding or
 * resume), the merge of shards, the Slurm job scripts and the study report.
 */
#ifndef AH_STUDY_H
#define AH_STUDY_H

#include <stdint.h>
#include <stdio.h>

#include "script.h"
#include "script_study.h"

/* ---- the design -------------------------------------------------------------------------- */

typedef struct {
    size_t scenario; /* index into the study's scenarios */
    int run;         /* AH_RUN_STRATEGY or AH_RUN_OPTIMUM */
    size_t design;   /* index of the design point (shared by its scenarios and runs) */
} ah_study_point;

typedef struct {
    const ah_study *st;
    size_t n_design;      /* design points */
    char **values;        /* values[d * n_factors + f]: text of factor f (NULL when derived) */
    size_t n;             /* points: scenarios x design points x runs */
    size_t n_runs;
    uint64_t hash;        /* of the study's contents and its points (never of paths) */
} ah_design;

/* Makes the points of st.  An empty design is an error. */
ah_status ah_design_build(const ah_study *st, const char *const *sets, size_t n_sets,
                          ah_design *d, char *err, size_t errsz);
void ah_design_free(ah_design *d);
/* Point id (1-based) -> its parts. */
void ah_design_point(const ah_design *d, size_t id, ah_study_point *p);

/* The RNG of the Latin hypercube (documented so that any implementation reproduces the points):
 * SplitMix64 (Steele, Lea & Flood 2014), state += 0x9E3779B97F4A7C15, output mixed by
 * z = (z ^ z >> 30) * 0xBF58476D1CE4E5B9, z = (z ^ z >> 27) * 0x94D049BB133111EB, z ^ z >> 31. */
uint64_t ah_splitmix64(uint64_t *state);

/* ---- shards ------------------------------------------------------------------------------ */

typedef struct {
    unsigned k, n; /* shard k of n, 1 <= k <= n; 1/1 is the whole study */
} ah_shard;

/* "K/N" -> shard; a message naming the text and the allowed form. */
ah_status ah_shard_parse(const char *text, ah_shard *s, char *err, size_t errsz);
/* Point id (1-based) belongs to shard s: ids are dealt round-robin, (id - 1) mod N = K - 1. */
int ah_shard_has(const ah_shard *s, size_t id);

/* ---- running ----------------------------------------------------------------------------- */

typedef struct {
    const char *study_path;
    ah_script_opts so;         /* the workers' script options (sandbox, --cycles, budgets) */
    const char *const *sets;   /* --set overrides of every point (before the factors) */
    size_t n_sets;
    int jobs;                  /* workers, >= 1 */
    const char *out;           /* the CSV */
    const char *json;          /* also this JSON file, or NULL */
    const char *report;        /* the report's directory, or NULL */
    int resume;
    int quiet;
    ah_shard shard;
    size_t recycle;            /* points per Lua state before a worker starts a fresh one */
} ah_sweep_opts;

void ah_sweep_opts_defaults(ah_sweep_opts *o);

/* Runs the sweep.  Returns 0 when every point of the shard ran ok, 1 when some failed (their
 * rows say why), 2 when the sweep could not run (bad study, output exists, I/O); the message
 * of a 2 is printed to stderr with the prefix cmd. */
int ah_sweep_run(const ah_sweep_opts *o, const char *cmd);

/* Joins shard files into out, exactly the file a single run writes.  Returns 0, or 2 after
 * printing what is wrong (different studies, a missing or duplicate point). */
int ah_sweep_merge(const char *out, const char *const *shards, size_t n, const char *cmd);

/* ---- Slurm ------------------------------------------------------------------------------- */

typedef struct {
    const char *dir;   /* where the job scripts, shard files and logs go */
    unsigned shards;   /* array tasks */
    int submit;        /* run sbatch on both scripts */
    const char *partition; /* or NULL */
    const char *time_limit; /* --time for each task, or NULL */
} ah_slurm_opts;

/* Writes DIR/sweep.sbatch (the job array) and DIR/merge.sbatch (the dependent merge) for the
 * sweep o; with submit, submits both and prints their job ids.  0, or 2 after a message. */
int ah_sweep_slurm(const ah_sweep_opts *o, const ah_slurm_opts *so, int argc_extra,
                   char *const *argv_extra, const char *cmd);

/* ---- the CSV ----------------------------------------------------------------------------- */

/* Splits one CSV line (RFC 4180 quoting, no line breaks inside fields) into at most max
 * fields, each malloc'd.  Returns the count, or -1 on bad quoting. */
int ah_csv_split(const char *line, size_t len, char **fields, int max);
/* Appends field to buf (quoted when it holds a comma, a quote or a space at an end). */
void ah_csv_append(char *buf, size_t n, const char *field, int first);

/* ---- the report -------------------------------------------------------------------------- */

/* Figures of a finished study from its CSV rows (study_report.c): main effects, a heat map,
 * the Pareto front, and index.html.  0, or 2 after a message. */
int ah_study_report(const ah_study *st, const ah_design *d, char *const *rows, const char *dir,
                    const char *cmd);

#endif
