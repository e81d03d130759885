/* script_study.h — design-study files (docs/studies.md): a Lua file returning a plain table
 * (base scenarios, factors, design, outputs, runs), validated like a scenario with a "did you
 * mean" on every key, and turned into plain C data for the study layer (src/study), which
 * makes the points, shards and workers.  What needs Lua per point — a derived factor (a
 * function of the point) and an output that is a function of the summary — is evaluated here,
 * in the worker's own state.
 */
#ifndef AH_SCRIPT_STUDY_H
#define AH_SCRIPT_STUDY_H

#include <stdint.h>

#include <jansson.h>

#include "script.h"

#define AH_STUDY_MAX_FACTORS 32
#define AH_STUDY_MAX_OUTPUTS 64
#define AH_STUDY_MAX_SCENARIOS 16
#define AH_STUDY_MAX_LEVELS 4096
#define AH_STUDY_MAX_POINTS 10000000 /* points of one study (ids fit in 8 digits) */
#define AH_STUDY_NAME_MAX 64

typedef enum {
    AH_FACTOR_LEVELS = 0, /* a list of values */
    AH_FACTOR_RANGE,      /* a numeric range {lo, hi} (Latin hypercube) */
    AH_FACTOR_DERIVED     /* value = function(point) */
} ah_factor_kind;

typedef struct {
    char name[AH_STUDY_NAME_MAX]; /* the CSV column (default: the path) */
    char path[128];               /* the override path (script_override.h) */
    ah_factor_kind kind;
    size_t n_levels;
    char **levels;  /* LEVELS: each value as override text (numbers in shortest exact form) */
    double lo, hi;  /* RANGE */
    int log_scale;  /* RANGE: sampled uniformly in log(value) */
    char *base;     /* one_at_a_time: the base value (text), else NULL */
    int fn_ref;     /* DERIVED: the function in the study's state */
} ah_study_factor;

typedef struct {
    char name[AH_STUDY_NAME_MAX]; /* the CSV column */
    char field[128];              /* a summary field ("fuel_energy_J", "time_in_mode_s.motor"),
                                     or "" for a function */
    int fn_ref;                   /* a function (summary, point) -> value */
} ah_study_output;

typedef enum {
    AH_DESIGN_FACTORIAL = 0,
    AH_DESIGN_LIST,
    AH_DESIGN_LATIN_HYPERCUBE,
    AH_DESIGN_ONE_AT_A_TIME
} ah_design_kind;

/* The runs of every point: the scenario's strategy, the DP optimum, or both. */
#define AH_RUN_STRATEGY 1
#define AH_RUN_OPTIMUM 2

typedef struct {
    char name[AH_STUDY_NAME_MAX];
    char path[4096];    /* the study file as given */
    size_t n_scenarios;
    char scenario_name[AH_STUDY_MAX_SCENARIOS][AH_STUDY_NAME_MAX];
    char scenario_path[AH_STUDY_MAX_SCENARIOS][4096]; /* relative to the study's directory */
    size_t n_factors;
    ah_study_factor factors[AH_STUDY_MAX_FACTORS];
    ah_design_kind design;
    size_t lhs_points;  /* LATIN_HYPERCUBE */
    uint64_t seed;      /* LATIN_HYPERCUBE */
    size_t n_list;      /* LIST: points; list[p * n_factors + f] the text (NULL: derived) */
    char **list;
    size_t n_outputs;
    ah_study_output outputs[AH_STUDY_MAX_OUTPUTS];
    int runs;           /* AH_RUN_* bits */
    ah_dp_options optimum; /* the programme of the optimum points (study key `optimum`) */
    size_t n_sets;      /* fixed overrides of every point */
    char **sets;
    /* report: the heat map's two factors and output, the Pareto front's two columns */
    char heat_x[AH_STUDY_NAME_MAX], heat_y[AH_STUDY_NAME_MAX], heat_z[AH_STUDY_NAME_MAX];
    char pareto_x[AH_STUDY_NAME_MAX], pareto_y[AH_STUDY_NAME_MAX];
    int table_ref;      /* the study table in S */
} ah_study;

/* Loads and validates a study file in S.  Messages name the file, line and key. */
ah_status ah_study_load(ah_script *S, const char *path, ah_study *st, char *err, size_t errsz);
void ah_study_free(ah_script *S, ah_study *st);

/* The derived factors of one point: values[f] holds the text of every design factor (NULL for
 * the derived ones, which are filled in, in order, as malloc'd text; a derived factor sees the
 * factors before it).  `scenario` is the base scenario's name. */
ah_status ah_study_derive(ah_script *S, const ah_study *st, const char *scenario, char **values,
                          char *err, size_t errsz);

/* The summary a point's outputs read: ah_summary_json of sum and, when the study has optimum
 * runs, an object "optimum" (predicted_fuel_energy_J, replay_difference,
 * replay_guarded_steps, grid_levels) from dp, or nulls when dp is NULL (a strategy run). */
json_t *ah_study_summary_json(const ah_study *st, const ah_sim_summary *sum,
                              const ah_dp_outcome *dp, const char *name);

/* Output k of a point: a summary field or the output's function of (summary, point), as text
 * (numbers in shortest exact form, "" for nil). */
ah_status ah_study_output_value(ah_script *S, const ah_study *st, size_t k, const json_t *summary,
                                const char *scenario, char *const *values, char *out, size_t n,
                                char *err, size_t errsz);

#endif
