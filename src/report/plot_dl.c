/* plot_dl.c — loads PLplot on first use (see plot_dl.h). */
#define AH_PLOT_DL_TABLE_ONLY
#include "plot_dl.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#ifndef AH_PLPLOT_SONAME
#define AH_PLPLOT_SONAME "libplplot.so"
#endif
#ifndef AH_PLPLOT_PATH
#define AH_PLPLOT_PATH AH_PLPLOT_SONAME
#endif

ah_plot_dl_table ah_plot_dl;

static pthread_once_t once = PTHREAD_ONCE_INIT;
static char load_error[512]; /* empty: loaded */

static void load(void)
{
    /* the soname first (what the package installs), then the file the build linked against */
    void *h = dlopen(AH_PLPLOT_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!h) h = dlopen(AH_PLPLOT_PATH, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *why = dlerror();
        snprintf(load_error, sizeof load_error,
                 "PLplot, needed for the figures, could not be loaded: %s (package libplplot17)",
                 why ? why : AH_PLPLOT_SONAME);
        return;
    }
    /* dlsym returns void *; POSIX guarantees it converts to a function pointer */
#define AH_PL_SYM(f)                                                                        \
    if (!load_error[0]) {                                                                   \
        void *p = dlsym(h, #f);                                                             \
        if (p) memcpy(&ah_plot_dl.f, &p, sizeof p);                                         \
        else snprintf(load_error, sizeof load_error,                                        \
                      "PLplot, needed for the figures, has no function %s in %s", #f,       \
                      AH_PLPLOT_SONAME);                                                    \
    }
    AH_PL_FUNCS(AH_PL_SYM)
#undef AH_PL_SYM
}

ah_status ah_plot_dl_load(char *err, size_t errsz)
{
    pthread_once(&once, load);
    if (load_error[0]) return ah_errf(AH_ERR_IO, err, errsz, "%s.", load_error);
    return AH_OK;
}
