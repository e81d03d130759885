/* script.h — the Lua boundary: the only module that knows Lua.
 *
 * A script state is one Lua 5.4 state with the `airhybrid` module (C functions plus the Lua
 * library under lua/), sandboxed unless trusted: only base (without file loaders), math,
 * string, table, utf8 and coroutine; `require` and `dofile` confined to the scenario's
 * directory, the shipped library and declared data directories; text chunks only; a memory
 * ceiling; a CPU-time budget per file load and per strategy call (docs/security.md).
 * Scenario files return a plain table; it is validated field by field and turned into an
 * ah_sim_config, a driving cycle and a strategy callback.
 *
 * A script state belongs to the thread that created it: create, use and free it there.
 */
#ifndef AH_SCRIPT_H
#define AH_SCRIPT_H

#include "dp.h"
#include "sim.h"

/* A budget of this value (or any negative one) means no budget at all. */
#define AH_SCRIPT_NO_BUDGET (-1.0)

typedef struct {
    int trusted;             /* 1: full standard library, no path confinement */
    size_t memory_limit;     /* bytes; 0 = 256 MiB */
    double time_budget;      /* s of CPU per file load, script and strategy init; 0 = 10 s */
    double call_budget;      /* s of CPU per strategy call; 0 = 1 s */
    const char *data_dirs[4];/* extra readable directories (CSV cycles), NULL-terminated;
                                relative ones are taken from the working directory */
    /* PATH=VALUE overrides (`--set`, script_override.h) every scenario loaded gets before its
     * validation; copied by ah_script_new */
    const char *const *overrides;
    size_t n_overrides;
    double max_steps;        /* steps a scenario's run may take; 0 = AH_SCRIPT_MAX_STEPS */
    double run_budget;       /* s of CPU for one whole run (untrusted only); 0 = 600 s */
} ah_script_opts;

/* The default bound on a run's steps, checked when the scenario loads: 3e7 steps are 83 h of
 * driving at dt = 0.01 s, about a minute of CPU for a rule-based strategy. */
#define AH_SCRIPT_MAX_STEPS 3e7

typedef struct ah_script ah_script;

void ah_script_opts_defaults(ah_script_opts *o);
ah_status ah_script_new(ah_script **out, const ah_script_opts *o, char *err, size_t errsz);
void ah_script_free(ah_script *S);

/* The directory of the shipped Lua library (lua/), as found at start-up. */
const char *ah_script_lua_dir(void);
/* Sets the library's directory (the LuaRocks module: where the host's package.path found
 * airhybrid/init.lua); a directory without the library leaves the search as it was. */
void ah_script_set_lua_dir(const char *dir);

/* Runs a Lua file with arg = {[0] = path, ...}; its own errors come back as AH_ERR_SCRIPT. */
ah_status ah_script_run_file(ah_script *S, const char *path, int argc, char **argv, char *err,
                             size_t errsz);

#define AH_SCENARIO_REPORT_SIGNALS 3 /* report.signals: at most the signals figure's panels */

/* A loaded scenario.  The table stays in the Lua state (registry refs). */
typedef struct {
    char name[128];
    char path[4096];
    ah_sim_config config;
    /* report = { signals = {...} }: the signals the run report's signals figure draws, in
     * this order (n_report_signals 0: the field is not given) */
    char report_signals[AH_SCENARIO_REPORT_SIGNALS][AH_SIM_SIGNAL_NAME];
    int n_report_signals;
    ah_trace trace;
    int table_ref;    /* the scenario table */
    int strategy_ref; /* the strategy's step function */
    int strategy_obj; /* the strategy table (for init/finish), or LUA_NOREF */
    int trace_ref;    /* the box owning the trace's arrays (> 0), released with the scenario */
} ah_scenario;

/* Loads and validates a scenario file.  Messages name the file, line and field. */
ah_status ah_script_load_scenario(ah_script *S, const char *path, ah_scenario *sc, char *err,
                                  size_t errsz);
/* The same for entry `index` (0-based) of a file that returns a list of scenarios (a
 * generator: docs/scenarios.md); its name is the entry's `name`, else FILE#k.  index < 0 is
 * ah_script_load_scenario. */
ah_status ah_script_load_scenario_at(ah_script *S, const char *path, int index, ah_scenario *sc,
                                     char *err, size_t errsz);
/* How many scenarios the file's list holds (*n), or *n = 0 when it returns anything else (one
 * scenario, or something ah_script_load_scenario will explain).  A file that does not load
 * is *n = 0 too: the load itself reports it. */
void ah_script_count_scenarios(ah_script *S, const char *path, int *n);
/* Validates a scenario table on the top of the Lua stack (used by airhybrid.run from Lua). */
void ah_scenario_free(ah_script *S, ah_scenario *sc);

/* Runs the loaded scenario with its strategy. */
ah_status ah_script_simulate(ah_script *S, ah_scenario *sc, ah_row_fn row, void *rud,
                             ah_sim_summary *sum, char *err, size_t errsz);

/* ---- the optimum (script_optimize.c) ------------------------------------------------------ */

/* Refuses, for an untrusted S, a dynamic programme of more than 2e8 stage evaluations (it runs
 * in C, out of reach of the script budgets): AH_ERR_BUDGET with the stages and nodes. */
ah_status ah_script_dp_allowed(const ah_script *S, const ah_sim_config *cfg,
                               const ah_dp_options *o, char *err, size_t errsz);

/* What the programme itself says besides the replay's summary. */
typedef struct {
    double predicted_fuel_energy; /* J: J(0, x0), the Bellman cost-to-go at the start */
    int guarded_steps;            /* replay steps whose mode the schedule's guard changed */
    int levels;                   /* tank pressure levels used */
    ah_dp_state state;
} ah_dp_outcome;

/* The DP optimum of cfg (ah_dp_optimize with o, after ah_script_dp_allowed) replayed through
 * the forward simulation: sum is the replay's summary, the figures a strategy run gives.  out
 * may be NULL. */
ah_status ah_script_optimum(const ah_script *S, const ah_sim_config *cfg, const ah_dp_options *o,
                            ah_sim_summary *sum, ah_dp_outcome *out, char *err, size_t errsz);
#endif
