/* main.c — the airhybrid program. */
#include "cli.h"

int main(int argc, char **argv)
{
    return ah_cli_main(argc, argv);
}
