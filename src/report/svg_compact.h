/* svg_compact.h — makes an SVG written by cairo smaller without changing what it shows.
 *
 * PLplot draws dashed lines in software, one stroked path per dash, and every tick and grid
 * line as its own path; cairo repeats the full style on each (some 230 bytes). Consecutive
 * stroked paths of one style are one path of several subpaths here: a stroke paints each
 * subpath as it would alone, so at opacity 1 the picture is the same (issue 17, at most
 * 300 kB an SVG). Fills are left alone: two opposite windings in one nonzero-filled path
 * would cut holes where they overlap.
 */
#ifndef AH_SVG_COMPACT_H
#define AH_SVG_COMPACT_H

#include <stddef.h>

#include "status.h"

/* Rewrites text[0..*len) in place (the result is never longer) and sets *len; *merged gets
 * the number of paths folded into the one before them. Lines that are not a one-line
 * `<path style="…" d="…"[ transform="…"]/>` are copied as they are. */
void ah_svg_merge_strokes(char *text, size_t *len, size_t *merged);

/* The same over a file, rewritten in place (a temporary file: the caller renames it). */
ah_status ah_svg_compact_file(const char *path, char *err, size_t errsz);

#endif
