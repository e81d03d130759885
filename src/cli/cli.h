/* cli.h — the command line: `airhybrid COMMAND [options]`, and the helpers every command
 * shares (numbers, engine options, error output).  Exit codes: 0 success, 1 a run or
 * a test failed (a scenario that does not load or validate is a failed run), 2 the command
 * line was wrong or an output cannot be written.
 */
#ifndef AH_CLI_H
#define AH_CLI_H

#include <stdio.h>

#include "engine.h"
#include "tank.h"

int ah_cli_main(int argc, char **argv);

/* Commands (argv[0] is the command name). */
int ah_cmd_run(int argc, char **argv);
int ah_cmd_test(int argc, char **argv);
int ah_cmd_optimize(int argc, char **argv);
int ah_cmd_cycle(int argc, char **argv);
int ah_cmd_map(int argc, char **argv);
int ah_cmd_pv(int argc, char **argv);
int ah_cmd_cycle_info(int argc, char **argv);
int ah_cmd_lua(int argc, char **argv);
int ah_cmd_sweep(int argc, char **argv);

/* --- helpers ---------------------------------------------------------------------------- */

/* A number given as text: the whole string must be a finite plain decimal (text.h). */
int ah_parse_number(const char *s, double *out);

/* Prints "airhybrid CMD: message" to stderr and returns 2. */
int ah_usage_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Flushes stdout; 1 with a message naming cmd when the output could not be written (a full
 * disk, a closed pipe): every command's exit status tells whether its output was written. */
int ah_cli_flush_stdout(const char *cmd);

/* Writes the JSON value j to stdout (ah_json_dump's format) and releases it: 0, or 1 with a
 * message "cmd: why" when it could not be written. */
struct json_t;
int ah_cli_json_stdout(const char *cmd, struct json_t *j);

/* Every *.lua below dir (a suite: `airhybrid test DIR`, `airhybrid run DIR`), skipping names
 * that start with '_' or '.', each path (malloc'ed, dir/...) passed to push in directory
 * order; the caller sorts.  Depth at most 32. */
void ah_cli_walk_lua(const char *dir, void (*push)(void *ud, char *path), void *ud);

/* --- the engine and tank options shared by cycle, map and pv ---------------------------- *
 * --displacement, --compression-ratio, --gas-constant, --gamma, --wot-intake-pressure,
 * --intake-temperature, --exhaust-pressure, --backflow-temperature, --lhv,
 * --combustion-efficiency, --eps-v, --afr, --afr-rich, --load-control,
 * --throttle-min-pressure, --peak-pressure-limit, --friction-a/-b/-c, --tank-pressure,
 * --tank-temperature: rows of ah_option_table (cli_options.c) that write these fields. */
typedef struct {
    ah_engine engine;
    double tank_pressure;    /* Pa */
    double tank_temperature; /* K */
} ah_engine_opts;

void ah_engine_opts_defaults(ah_engine_opts *eo);
void ah_engine_opts_help(FILE *f);

#endif
