/* cli_engine.h — the option set shared by the commands that evaluate ideal cycles (`cycle`,
 * `map`, `pv`): the MODE word, the engine and tank options, the valve events
 * and load variables of ah_controls (cylinder volumes, or crank angles turned into volumes
 * by the slider-crank law), the engine speed for friction (eq 51) and comma lists of
 * settings, all rows of the shared option table (cli_options.h; ah_cycle_opts_parse walks
 * it).  Parsing, the controls of one setting and the evaluation are kept apart from any
 * printing so that each command only formats.
 */
#ifndef AH_CLI_ENGINE_H
#define AH_CLI_ENGINE_H

#include <stdio.h>

#include "cli.h"
#include "cli_options.h"
#include "cycle.h"

/* ---- the controls the command line can set ------------------------------------------- */

enum {
    AH_CTL_CHARGING_OPEN,
    AH_CTL_CHARGING_CLOSE,
    AH_CTL_CHARGING_CLOSE_PRESSURE,
    AH_CTL_INTAKE_CLOSE,
    AH_CTL_EXHAUST_OPEN,
    AH_CTL_EXHAUST_CLOSE,
    AH_CTL_INTAKE_PRESSURE,
    AH_CTL_FUEL_MASS,
    AH_CTL_COUNT
};

typedef struct {
    const char *opt;   /* option name, without the dashes */
    const char *field; /* the ah_controls field, for messages */
    const char *json;  /* JSON key: the field with its SI unit */
    const char *unit;
    size_t off;     /* offsetof(ah_controls, field) */
    int valve;      /* a cylinder volume: also settable as a crank angle, --OPT-deg */
    unsigned modes; /* bit 1 << mode for the modes whose cycle reads it; elsewhere refused */
} ah_control_def;

extern const ah_control_def ah_control_defs[AH_CTL_COUNT];

/* ---- crank angles ---------------------------------------------------------------------- */

typedef struct {
    double lo, hi;    /* degrees */
    const char *what; /* for messages */
} ah_stroke;

/* The stroke in which valve event ctl of mode m happens; 0 when ctl is not one of m's. */
int ah_event_stroke(int ctl, ah_mode m, ah_stroke *s);
/* The crank angle (deg) of a valve event at cylinder volume V (m^3) in stroke s, for crank
 * radius / rod length lambda. */
double ah_event_angle(const ah_engine *e, double lambda, const ah_stroke *s, double V);

/* ---- options ---------------------------------------------------------------------------- */

#define AH_CLI_MAX_VALUES AH_ARGS_MAX_LIST /* comma-list items per option */

typedef struct {
    int given;                   /* 0 not given, 1 in the control's unit, 2 as a crank angle */
    int n;                       /* values (1 unless a comma list) */
    double v[AH_CLI_MAX_VALUES]; /* as given */
    double x[AH_CLI_MAX_VALUES]; /* in the control's unit, angles converted by finish */
} ah_control_arg;

typedef struct {
    const char *cmd; /* "airhybrid cycle", for messages */
    unsigned cmd_bit; /* AH_CMD_CYCLE, AH_CMD_MAP or AH_CMD_PV: its rows of ah_option_table */
    int lists;       /* comma lists allowed (map, pv) */
    ah_engine_opts eo;
    int have_mode;
    ah_mode mode;
    double rpm;       /* friction and brake torque */
    double rod_ratio; /* crank radius / rod length */
    int json;
    ah_control_arg ctl[AH_CTL_COUNT];
    int n_given;             /* controls given, in command-line order: the settings and */
    int order[AH_CTL_COUNT]; /* their names follow the order the user wrote them in */
} ah_cycle_opts;

/* cmd_bit: AH_CMD_CYCLE, AH_CMD_MAP or AH_CMD_PV; map and pv take comma lists. */
void ah_cycle_opts_init(ah_cycle_opts *co, const char *cmd, unsigned cmd_bit);

/* A command's own options (its rows of ah_option_table: --tank-pressure FROM:TO:N and --plot
 * of map, --out, --log, --reference of pv), tried before the shared ones: 1 consumed, 0 not
 * ours, 2 bad (reported). */
typedef int (*ah_cycle_opts_extra)(void *ctx, ah_cycle_opts *co, const ah_args *a);

#define AH_PARSE_HELP (-1)

/* Walks argv through the option table (cli_options.h): the MODE word (anywhere), --help / -h
 * (AH_PARSE_HELP), the command's own options (extra), then the shared ones.  Returns 0, 2 on
 * a command-line error (already reported) or AH_PARSE_HELP. */
int ah_cycle_opts_parse(ah_cycle_opts *co, int argc, char **argv, ah_cycle_opts_extra extra,
                        void *ctx);

/* After parsing: the mode is there, the engine is valid and derived, every control applies
 * to the mode and every crank angle lies in the stroke of its event (then becomes a volume).
 * Returns 0 or 2 (reported). */
int ah_cycle_opts_finish(ah_cycle_opts *co);

/* Combinations of the comma lists (1 without lists). */
long ah_cycle_opts_settings(const ah_cycle_opts *co);

/* The controls of setting s (the first list on the command line varies slowest) and its
 * name, "default" or "charging-close=0.00025 intake-close-deg=240" (name may be NULL). */
void ah_cycle_opts_setting(const ah_cycle_opts *co, long s, ah_controls *c, char *name,
                           size_t namesz);

/* ---- evaluation ------------------------------------------------------------------------ */

typedef struct {
    ah_cycle cy;
    double omega;            /* rad/s */
    double imep;             /* Pa */
    double indicated_torque; /* N m */
    double friction_torque;  /* N m, eq 51 */
    double brake_torque;     /* N m */
    double merit;            /* eq 11, 20 or 42/45/49 by mode; NAN where undefined */
} ah_cycle_result;

/* The JSON key of the mode's characteristic: the motor's specific work, the pump's specific
 * mass, the combustion modes' efficiency. */
const char *ah_cycle_merit_key(ah_mode m);

/* One cycle of co's mode and engine at tank pressure tank_pressure (Pa) with controls c. */
ah_status ah_cycle_opts_evaluate(const ah_cycle_opts *co, double tank_pressure,
                                 const ah_controls *c, ah_cycle_result *r, char *err, size_t errsz);

/* Range errors are the user's inputs (exit 2); an unreachable state, the peak-pressure limit
 * or a solver failure is a run that failed (exit 1). */
int ah_cli_status_exit(ah_status rc);

/* ---- text ------------------------------------------------------------------------------ */

/* "motor, pump, ..." : the modes these commands evaluate. */
void ah_cli_mode_list(char *buf, size_t n);
/* "pneumatic motor, two-stroke (eqs 1-11, Figure 2)", ... */
const char *ah_cli_mode_title(ah_mode m);
/* What the mode does with no control given. */
const char *ah_cli_mode_defaults(ah_mode m);
/* The valve-event, load and output options (map: with the comma-list sentence; json: the
 * command takes --json, which pv, a figure, does not). */
void ah_cycle_opts_help(FILE *f, int map, int json);

#endif
