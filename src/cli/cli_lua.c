/* cli_lua.c — `airhybrid lua FILE [ARGS]`: a Lua script with the airhybrid module loaded. */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_options.h"
#include "script.h"

static void help(void)
{
    printf("usage: airhybrid lua [options] FILE [ARGS...]\n\n"
           "Runs FILE with `require \"airhybrid\"` available (arg[1..] = ARGS).  The script is\n"
           "sandboxed unless --trust: no io, os (but the clocks), debug or C modules; require\n"
           "and dofile only below FILE's directory, the shipped lua/ library and --cycles DIR.\n"
           "What the script prints goes to stdout; a write error there fails the command.\n\n");
    ah_args_help(stdout, AH_CMD_LUA);
}

int ah_cmd_lua(int argc, char **argv)
{
    ah_script_opts so;
    ah_script_opts_defaults(&so);
    so.time_budget = 60.0; /* a script is a program (a study may run many simulations) */
    ah_args args, *a = &args; /* holds the --cycles directories */
    ah_args_init(a, AH_CMD_LUA, "airhybrid lua", argc, argv);
    a->stop_at_word = 1; /* FILE ends the options: the words after it are the script's */
    int r;
    while ((r = ah_args_next(a)) == AH_ARGS_OPTION) {
        int s = ah_args_script(a, &so);
        if (s == AH_ARGS_ERROR) return 2;
        if (s) continue;
        if (a->opt->id == AH_O_HELP) {
            help();
            return 0;
        }
        return ah_usage_error(a->cmd_name, "--%s is not handled", a->opt->name);
    }
    if (r == AH_ARGS_ERROR) return 2;
    if (r == AH_ARGS_END) return ah_usage_error(a->cmd_name, "no script given (airhybrid lua FILE)");
    int i = a->i;
    const char *file = argv[i];
    ah_script *S;
    char err[4096];
    if (ah_script_new(&S, &so, err, sizeof err)) {
        fprintf(stderr, "airhybrid lua: %s\n", err);
        return 2;
    }
    ah_status rc = ah_script_run_file(S, file, argc - i - 1, argv + i + 1, err, sizeof err);
    ah_script_free(S);
    int wrote = ah_cli_flush_stdout("airhybrid lua");
    if (rc) {
        fprintf(stderr, "airhybrid lua: %s\n", err);
        return 1;
    }
    return wrote;
}
