/* study_internal.h — shared between the study_*.c files only: the study's CSV file as read
 * back, and its lines. */
#ifndef AH_STUDY_INTERNAL_H
#define AH_STUDY_INTERNAL_H

#include "study.h"

typedef struct {
    char *study_line;       /* the first line: "# airhybrid sweep: study NAME, N points, hash H" */
    unsigned shard_k, shard_n; /* from a "# shard K/N" line, or 0 */
    char *header;
    size_t total;           /* N of the study line */
    char **rows;            /* rows[id - 1]: the row (no newline), or NULL */
    size_t n_rows;
    size_t first_duplicate; /* the first id found twice, or 0 */
    size_t good_bytes;      /* bytes up to the end of the last complete line */
} ah_study_file;

ah_status ah_study_file_read(const char *path, ah_study_file *f, char *err, size_t errsz);
void ah_study_file_free(ah_study_file *f);
/* The final file: the lines, then the rows in id order; atomically (temporary file, fsync,
 * rename). */
ah_status ah_study_file_write(const char *path, const char *study_line, const char *shard_line,
                              const char *header, char *const *rows, size_t total, char *err,
                              size_t errsz);
/* The study's overrides checked against each base scenario before any point runs
 * (study_check.c): the scenario loaded in S (which holds the study, for the derived factors)
 * with the overrides of its first point, the study's set, then the command line's sets, then
 * the factors.  A set entry or a --set that the scenario refuses, and a factor path that
 * names no field, are errors of the study: the message names the study file and the entry,
 * the option or the factor.  A factor's value that fails only its own point is left to the
 * point.  S's overrides are left empty. */
ah_status ah_study_check_overrides(ah_script *S, const ah_study *st, const ah_design *d,
                                   const char *const *sets, size_t n_sets, char *err,
                                   size_t errsz);
/* malloc'd lines for a design */
char *ah_study_line(const ah_design *d);
char *ah_study_header(const ah_design *d);

#endif
