/* plot_dl.h — PLplot, loaded when the first figure is drawn (dlopen), not at process start.
 *
 * Linking libplplot pulls a dozen shared libraries (freetype, png, qhull, ...) into every
 * process, which the dynamic loader maps and relocates before main: a large part of the start
 * of a run that draws nothing (docs/performance.md).  plot.c includes this header after
 * <plplot.h>; every PLplot function it calls is redirected to a pointer of this table, which
 * ah_plot_dl_load fills once.  The list below is every PLplot function plot.c uses: a call to
 * one not listed fails to link (the program links no PLplot), so the list cannot fall behind.
 */
#ifndef AH_PLOT_DL_H
#define AH_PLOT_DL_H

#include <plplot.h>
#include <stddef.h>

#include "status.h"

/* The symbols as the library exports them (PLplot's plfoo macros name c_plfoo). */
#define AH_PL_FUNCS(X)                                                                      \
    X(c_pladv) X(c_plbox) X(c_plcol0) X(c_plend1) X(c_plfill) X(plgDevs) X(c_plgchr)        \
    X(c_plgspa) X(c_plgstrm) X(c_plinit) X(c_pllegend) X(c_plline) X(c_pllsty)              \
    X(c_plmkstrm) X(c_plmtex) X(c_plpsty) X(c_plptex) X(plsError) X(c_plschr)               \
    X(c_plscmap0n) X(c_plscol0a) X(c_plscolbg) X(c_plsdev) X(plsexit) X(c_plsfnam)          \
    X(c_plspage) X(c_plsetopt) X(c_plsstrm) X(c_plstring) X(c_plvpor) X(c_plwidth) X(c_plwind)

typedef struct {
#define AH_PL_MEMBER(f) __typeof__(f) *f;
    AH_PL_FUNCS(AH_PL_MEMBER)
#undef AH_PL_MEMBER
} ah_plot_dl_table;

extern ah_plot_dl_table ah_plot_dl;

/* Loads PLplot and fills ah_plot_dl, once per process (later calls give the first result).
 * AH_ERR_IO with the loader's reason when the library or one of its functions is missing. */
ah_status ah_plot_dl_load(char *err, size_t errsz);

#ifndef AH_PLOT_DL_TABLE_ONLY
#define c_pladv (*ah_plot_dl.c_pladv)
#define c_plbox (*ah_plot_dl.c_plbox)
#define c_plcol0 (*ah_plot_dl.c_plcol0)
#define c_plend1 (*ah_plot_dl.c_plend1)
#define c_plfill (*ah_plot_dl.c_plfill)
#define plgDevs (*ah_plot_dl.plgDevs)
#define c_plgchr (*ah_plot_dl.c_plgchr)
#define c_plgspa (*ah_plot_dl.c_plgspa)
#define c_plgstrm (*ah_plot_dl.c_plgstrm)
#define c_plinit (*ah_plot_dl.c_plinit)
#define c_pllegend (*ah_plot_dl.c_pllegend)
#define c_plline (*ah_plot_dl.c_plline)
#define c_pllsty (*ah_plot_dl.c_pllsty)
#define c_plmkstrm (*ah_plot_dl.c_plmkstrm)
#define c_plmtex (*ah_plot_dl.c_plmtex)
#define c_plpsty (*ah_plot_dl.c_plpsty)
#define c_plptex (*ah_plot_dl.c_plptex)
#define plsError (*ah_plot_dl.plsError)
#define c_plschr (*ah_plot_dl.c_plschr)
#define c_plscmap0n (*ah_plot_dl.c_plscmap0n)
#define c_plscol0a (*ah_plot_dl.c_plscol0a)
#define c_plscolbg (*ah_plot_dl.c_plscolbg)
#define c_plsdev (*ah_plot_dl.c_plsdev)
#define plsexit (*ah_plot_dl.plsexit)
#define c_plsfnam (*ah_plot_dl.c_plsfnam)
#define c_plsetopt (*ah_plot_dl.c_plsetopt)
#define c_plspage (*ah_plot_dl.c_plspage)
#define c_plsstrm (*ah_plot_dl.c_plsstrm)
#define c_plstring (*ah_plot_dl.c_plstring)
#define c_plvpor (*ah_plot_dl.c_plvpor)
#define c_plwidth (*ah_plot_dl.c_plwidth)
#define c_plwind (*ah_plot_dl.c_plwind)
#endif

#endif
