/* text.h — small text utilities shared by the command line and the Lua boundary. */
#ifndef AH_TEXT_H
#define AH_TEXT_H

#include <stddef.h>

/* Optimal-string-alignment distance between a and b, ignoring ASCII case: Levenshtein plus
 * adjacent transpositions, the commonest typing slips; for the "did you mean" of unknown
 * fields, options, modes and columns.  SIZE_MAX when either string has 64 bytes or more. */
size_t ah_edit_distance(const char *a, const char *b);

#endif
