/* version.h — the program's version and the git revision it was built from (written into
 * the build tree at every build by cmake/version.cmake), for --version and provenance. */
#ifndef AH_VERSION_INFO_H
#define AH_VERSION_INFO_H

/* "0.1.0" */
const char *ah_version(void);
/* The abbreviated commit ("3447ff6a23c1", "-dirty" when the tree had uncommitted changes),
 * or "unknown" when not built from a git checkout. */
const char *ah_git_revision(void);

#endif
