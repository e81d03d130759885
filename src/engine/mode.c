/* mode.c — the mode table (ORDER MODE: one row per ah_mode, in the enum's order). */
#include "mode.h"

#include <string.h>

static const ah_mode_info modes[AH_MODE_COUNT + 1] = {
    /* name            fires pneumatic throttled revolutions */
    {"off", 0, 0, 0, 0},
    {"idle", 1, 0, 0, 2},
    {"cutoff", 0, 0, 1, 2},
    {"conventional", 1, 0, 1, 2},
    {"motor", 0, 1, 0, 1},
    {"pump", 0, 1, 0, 1},
    {"supercharge", 1, 1, 1, 2},
    {"undercharge", 1, 1, 1, 2},
    {"?", 0, 0, 0, 0}, /* any other value */
};

const ah_mode_info *ah_mode_get(ah_mode m)
{
    return &modes[(m >= 0 && m < AH_MODE_COUNT) ? m : AH_MODE_COUNT];
}

const char *ah_mode_name(ah_mode m)
{
    return ah_mode_get(m)->name;
}

int ah_mode_parse(const char *name, ah_mode *m)
{
    for (int i = 0; i < AH_MODE_COUNT; i++) /* the first letter first: strcmp once, mostly */
        if (name[0] == modes[i].name[0] && strcmp(name, modes[i].name) == 0) {
            *m = (ah_mode)i;
            return 0;
        }
    return -1;
}
