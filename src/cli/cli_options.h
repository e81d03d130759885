/* cli_options.h — the options of every command but the global ones (run, test, cycle-info,
 * lua, optimize, sweep, cycle, map, pv): one table of options, as curl's
 * tool_getparam.c has, and one parser over it.  A row gives the option's name, its argument
 * kind, its flags, the commands that take it and its id; the parser checks the argument
 * (numbers in the grammar of text.h, with the row's range), refuses a value option given
 * twice, suggests the nearest option for a misspelt one, and each command's --help lists the
 * rows it takes.  The commands that evaluate ideal cycles (cycle, map, pv) read their engine,
 * tank, valve-event and load options from this table too, as comma lists (AH_ARG_LIST) and
 * crank-angle variants (--EVENT-deg); their messages keep the wording those commands always
 * had (cli_engine.h), and their --help keeps its own layout with the engine's defaults.
 *
 * To add an option: a row in ah_option_table (cli_options.c) with a new AH_O_ id, then a
 * case in the command's loop over ah_args_next (for cycle, map, pv: opts_parse_one in
 * cli_engine.c, or the command's extra handler; an engine number needs only its row).
 */
#ifndef AH_CLI_OPTIONS_H
#define AH_CLI_OPTIONS_H

#include <stdio.h>

#include "script.h"
#include "script_override.h"

/* The commands, as bits of ah_option.cmds. */
enum {
    AH_CMD_RUN = 1u << 0,
    AH_CMD_TEST = 1u << 1,
    AH_CMD_CYCLE_INFO = 1u << 2,
    AH_CMD_LUA = 1u << 3,
    AH_CMD_OPTIMIZE = 1u << 4,
    AH_CMD_SWEEP = 1u << 5,
    AH_CMD_CYCLE = 1u << 6,
    AH_CMD_MAP = 1u << 7,
    AH_CMD_PV = 1u << 8,
};
/* The commands that evaluate ideal cycles (cli_engine.h): the engine option set. */
#define AH_CMDS_ENGINE (AH_CMD_CYCLE | AH_CMD_MAP | AH_CMD_PV)
/* The commands that load scenarios and so take the script options. */
#define AH_CMDS_SCRIPT (AH_CMD_RUN | AH_CMD_TEST | AH_CMD_LUA | AH_CMD_OPTIMIZE | AH_CMD_SWEEP)
#define AH_CMDS_ALL (AH_CMDS_SCRIPT | AH_CMD_CYCLE_INFO)

typedef enum {
    AH_ARG_FLAG,   /* no argument: --json */
    AH_ARG_TEXT,   /* any word: --filter TEXT */
    AH_ARG_PATH,   /* a file or directory name */
    AH_ARG_NUMBER, /* a finite decimal within [min, max] (text.h's grammar) */
    AH_ARG_WHOLE,  /* a whole number within [min, max] */
    AH_ARG_LIST    /* numbers separated by commas, 1 to AH_ARGS_MAX_LIST: a->list, a->n_list */
} ah_arg_kind;

/* Row flags. */
enum {
    AH_OPTF_REPEAT = 1u << 0,  /* may be given up to AH_ARGS_MAX_REPEAT times (--cycles) */
    AH_OPTF_MIN_OPEN = 1u << 1, /* the range excludes min: > min rather than >= min */
    AH_OPTF_MANY = 1u << 2      /* may be given any number of times; the handler bounds it */
};

#define AH_ARGS_MAX_REPEAT 3 /* --cycles: the data directories a script may read */
#define AH_ARGS_MAX_LIST 32  /* values of one AH_ARG_LIST option */

/* ORDER OPTION: the ids; rows of ah_option_table may share an id (one option whose help
 * differs by command). */
typedef enum {
    AH_O_HELP,
    AH_O_JSON,
    AH_O_CSV,
    AH_O_REPORT,
    AH_O_NO_REPORT,
    AH_O_OUTPUT_EVERY,
    AH_O_WINDOW,
    AH_O_SIGNALS,
    AH_O_DT,
    AH_O_NO_CORRECT,
    AH_O_JOBS,
    AH_O_FILTER,
    AH_O_JUNIT,
    AH_O_TIMEOUT,
    AH_O_VERBOSE,
    AH_O_NO_FORK,
    AH_O_VEHICLE,
    AH_O_TRUST,
    AH_O_CYCLES,
    AH_O_MEMORY_LIMIT,
    AH_O_TIME_BUDGET,
    AH_O_SET,
    AH_O_SCHEDULE,
    AH_O_COMPARE,
    AH_O_GRID,
    AH_O_TEMPERATURE_GRID,
    AH_O_STAGE,
    AH_O_END,
    AH_O_MODES,
    AH_O_STATE,
    AH_O_EXPORT,
    AH_O_MAX_STEPS,
    AH_O_RUN_BUDGET,
    /* sweep */
    AH_O_OUT,
    AH_O_JSON_FILE,
    AH_O_RESUME,
    AH_O_QUIET,
    AH_O_SHARD,
    AH_O_MERGE,
    AH_O_SLURM,
    AH_O_SHARDS,
    AH_O_SUBMIT,
    AH_O_PARTITION,
    AH_O_TIME_LIMIT,
    /* cycle, map, pv (cli_engine.c) */
    AH_O_ENGINE_FIELD, /* a number into ah_engine_opts at the row's data (an offsetof) */
    AH_O_LOAD_CONTROL,
    AH_O_CONTROL,      /* a valve event or load: ah_control_defs[data], in its unit */
    AH_O_CONTROL_DEG,  /* a valve event as crank angles: ah_control_defs[data] */
    AH_O_RPM,
    AH_O_ROD_RATIO,
    AH_O_TANK_PRESSURE, /* map: the sweep FROM:TO:N; cycle, pv: an ENGINE_FIELD row */
    AH_O_PLOT,
    AH_O_LOG,
    AH_O_REFERENCE,
    AH_O_COUNT
} ah_option_id;

typedef struct {
    const char *name;    /* without the dashes: "memory-limit" */
    char short_name;     /* 'j' for -j N / -jN, or 0 */
    ah_arg_kind arg;
    unsigned flags;      /* AH_OPTF_* */
    unsigned cmds;       /* AH_CMD_* bits of the commands that take it */
    ah_option_id id;
    const char *metavar; /* the argument in the help: "MIB" */
    double min, max;     /* AH_ARG_NUMBER, AH_ARG_WHOLE: the allowed range */
    const char *allowed; /* the range in words, for messages: "from 1 to 1048576 MiB"; the
                            unit for the engine options: "m^3" */
    const char *help;    /* one or more lines ('\n'), without the indentation */
    size_t data;         /* the handler's: an offsetof, a control's index */
} ah_option;

extern const ah_option ah_option_table[];
extern const size_t ah_option_count;

/* The parser's state: argv from word 1 (word 0 is the command). */
typedef struct {
    unsigned cmd;         /* AH_CMD_* */
    const char *cmd_name; /* "airhybrid run", for messages */
    int argc;
    char **argv;
    int i;                /* the next word */
    int rest;             /* after "--": every word is positional */
    int stop_at_word;     /* 1: the first positional word ends the options (lua FILE ARGS) */
    unsigned char seen[AH_O_COUNT];
    /* the item ah_args_next returned */
    const ah_option *opt; /* the option's row; NULL for a positional word */
    const char *value;    /* its argument as written, or the positional word */
    double number;        /* AH_ARG_NUMBER, AH_ARG_WHOLE: the value */
    double list[AH_ARGS_MAX_LIST]; /* AH_ARG_LIST: the values */
    int n_list;
    int engine_style;     /* cycle, map, pv: their messages (set by ah_args_init) */
    /* NULL, or called with each option's row before its value is taken: nonzero refuses the
     * option (after a message), so that "given twice" is said before anything about the
     * value (cycle, map, pv: a control given twice, or with its -deg row) */
    int (*before_value)(void *ud, const ah_option *r);
    void *before_ud;
    /* the script options' data directories, made absolute against the working directory */
    char dirs[AH_ARGS_MAX_REPEAT][4096];
    int n_dirs;
    const char *sets[AH_OVERRIDE_MAX]; /* --set PATH=VALUE, in command-line order */
    size_t n_sets;
} ah_args;

enum { AH_ARGS_END = -1, AH_ARGS_WORD = 0, AH_ARGS_OPTION = 1, AH_ARGS_ERROR = 2 };

void ah_args_init(ah_args *a, unsigned cmd, const char *cmd_name, int argc, char **argv);

/* The next item: AH_ARGS_OPTION (a->opt, a->value, a->number), AH_ARGS_WORD (a->value),
 * AH_ARGS_END, or AH_ARGS_ERROR after printing the message (the command exits 2). */
int ah_args_next(ah_args *a);

/* The script options every scenario-loading command shares (--trust, --cycles,
 * --memory-limit, --time-budget, --set) into so (which then points into a): 1 when a->opt was one of them, 0 when not,
 * AH_ARGS_ERROR after a message. */
int ah_args_script(ah_args *a, ah_script_opts *so);

/* After the loop: $AH_CYCLES_DIR as the data directory when no --cycles was given (for the
 * commands that read it), made absolute like --cycles. */
void ah_args_cycles_env(ah_args *a, ah_script_opts *so);

/* The "Options:" block of cmd's --help: its rows in table order, the argument after the
 * name, the help from column 24. */
void ah_args_help(FILE *f, unsigned cmd);

#endif
