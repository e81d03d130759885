/* cli.c — command dispatch and the top-level help. */
#include <string.h>

#include "cli.h"
#include "version.h"

typedef struct {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
} command;

static const command commands[] = {
    {"run", ah_cmd_run, "run a scenario (no argument: the paper's NEDC comparison)"},
    {"optimize", ah_cmd_optimize, "the fuel-optimal mode and gear schedule (dynamic programming)"},
    {"test", ah_cmd_test, "run the scenarios under PATHs and check their expectations"},
    {"cycle", ah_cmd_cycle, "evaluate one ideal engine cycle of a mode"},
    {"cycle-info", ah_cmd_cycle_info, "statistics and traction energy of a driving cycle"},
    {"map", ah_cmd_map, "tabulate a mode's characteristics against tank pressure"},
    {"pv", ah_cmd_pv, "draw the P-V diagram of a mode's cycle (Figures 2-6)"},
    {"sweep", ah_cmd_sweep, "a design study: every point of a design, on all cores or Slurm"},
    {"lua", ah_cmd_lua, "run a Lua script with the airhybrid module loaded"},
};

/* The short usage: what bare `airhybrid` prints (it once ran the comparison and wrote
 * ./report/ into whatever directory it was started in). */
static void short_usage(FILE *f)
{
    fprintf(f, "usage: airhybrid COMMAND [options]\n\nCommands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-12s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n`airhybrid COMMAND --help` lists a command's options; `airhybrid --help` says more;\n"
               "`airhybrid run` runs the paper's comparison.\n");
}

static void usage(FILE *f)
{
    fprintf(f, "usage: airhybrid COMMAND [options]\n\n"
               "A scriptable simulator of the hybrid pneumatic-combustion engine (Higelin,\n"
               "Charlet, Chamaillard).  SI units in and out (Pa, K, m^3, kg, J, s, m/s, rad/s).\n\n"
               "Commands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  %-12s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n`airhybrid COMMAND --help` lists the options that command takes, with units and\n"
               "defaults (cycle, map and pv take the engine and tank options of Tables I and II).\n"
               "Numbers on the command line are plain decimals (2, 0.5, 1e-3), as in CSV files.\n"
               "`airhybrid --version` prints the version and the git revision of the build.\n"
               "Exit status: 0 success, 1 a run or test failed (including a scenario that does not\n"
               "load) or its output could not be written, 2 a bad command line or an output that\n"
               "cannot be opened.\n");
}

int ah_cli_main(int argc, char **argv)
{
    if (argc < 2) {
        short_usage(stderr);
        return 2;
    }
    const char *c = argv[1];
    if (strcmp(c, "--help") == 0 || strcmp(c, "-h") == 0 || strcmp(c, "help") == 0) {
        usage(stdout);
        return ah_cli_flush_stdout("airhybrid");
    }
    if (strcmp(c, "--version") == 0 || strcmp(c, "-V") == 0) {
        printf("airhybrid %s (git %s)\n", ah_version(), ah_git_revision());
        return ah_cli_flush_stdout("airhybrid");
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(c, commands[i].name) == 0) return commands[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "airhybrid: unknown command '%s'. Commands:", c);
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(stderr, " %s", commands[i].name);
    fprintf(stderr, " (airhybrid --help)\n");
    return 2;
}
