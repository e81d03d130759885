/* version.c — see version.h; ah_version.h is generated in the build tree. */
#include "version.h"

#include <ah_version.h> /* generated in the build tree: <> as for a system header */

const char *ah_version(void)
{
    return AH_VERSION;
}

const char *ah_git_revision(void)
{
    return AH_GIT_REVISION;
}
