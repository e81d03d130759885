/* study_csv.c — the study's CSV: comment lines (the study line with its hash, a shard line),
 * the header, one row per point.  Reading a file back (resume, merge) keeps every complete
 * row by id and says how many bytes end with the last complete line (a kill -9 can leave a
 * partial one); writing the final file puts the rows in id order, through a temporary file
 * renamed over the old one. */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "study_internal.h"

int ah_csv_split(const char *line, size_t len, char **fields, int max)
{
    int n = 0;
    size_t i = 0;
    for (;;) {
        if (n == max) return -1;
        char *f = malloc(len + 1);
        if (!f) return -1;
        size_t k = 0;
        if (i < len && line[i] == '"') {
            i++;
            for (;;) {
                if (i >= len) {
                    free(f);
                    return -1;
                }
                if (line[i] == '"') {
                    if (i + 1 < len && line[i + 1] == '"') {
                        f[k++] = '"';
                        i += 2;
                        continue;
                    }
                    i++;
                    break;
                }
                f[k++] = line[i++];
            }
            if (i < len && line[i] != ',') {
                free(f);
                return -1;
            }
        } else {
            while (i < len && line[i] != ',') f[k++] = line[i++];
        }
        f[k] = '\0';
        fields[n++] = f;
        if (i >= len) return n;
        i++; /* the comma */
    }
}

void ah_csv_append(char *buf, size_t n, const char *field, int first)
{
    size_t l = strlen(buf);
    if (!first && l + 1 < n) buf[l++] = ',', buf[l] = '\0';
    size_t fl = strlen(field);
    int quote = strpbrk(field, ",\"\r\n") != NULL ||
                (fl && (field[0] == ' ' || field[fl - 1] == ' '));
    if (!quote) {
        snprintf(buf + l, n - l, "%s", field);
        return;
    }
    if (l + 1 < n) buf[l++] = '"';
    for (const char *p = field; *p && l + 2 < n; p++) {
        char c = (*p == '\n' || *p == '\r') ? ' ' : *p;
        if (c == '"') buf[l++] = '"';
        buf[l++] = c;
    }
    if (l + 1 < n) buf[l++] = '"';
    buf[l < n ? l : n - 1] = '\0';
}

char *ah_study_line(const ah_design *d)
{
    char *s = malloc(256);
    if (s)
        snprintf(s, 256, "# airhybrid sweep: study %s, %zu points, hash %016llx", d->st->name,
                 d->n, (unsigned long long)d->hash);
    return s;
}

char *ah_study_header(const ah_design *d)
{
    const ah_study *st = d->st;
    size_t n = 64 + (st->n_factors + st->n_outputs) * (AH_STUDY_NAME_MAX + 4);
    char *h = malloc(n);
    if (!h) return NULL;
    h[0] = '\0';
    ah_csv_append(h, n, "id", 1);
    ah_csv_append(h, n, "scenario", 0);
    for (size_t f = 0; f < st->n_factors; f++) ah_csv_append(h, n, st->factors[f].name, 0);
    ah_csv_append(h, n, "run", 0);
    for (size_t k = 0; k < st->n_outputs; k++) ah_csv_append(h, n, st->outputs[k].name, 0);
    ah_csv_append(h, n, "status", 0);
    return h;
}

void ah_study_file_free(ah_study_file *f)
{
    free(f->study_line);
    free(f->header);
    for (size_t i = 0; f->rows && i < f->total; i++) free(f->rows[i]);
    free(f->rows);
    memset(f, 0, sizeof *f);
}

static char *dupn(const char *s, size_t n)
{
    char *c = malloc(n + 1);
    if (!c) return NULL;
    memcpy(c, s, n);
    c[n] = '\0';
    return c;
}

ah_status ah_study_file_read(const char *path, ah_study_file *f, char *err, size_t errsz)
{
    memset(f, 0, sizeof *f);
    FILE *fp = fopen(path, "rb");
    if (!fp) return ah_errf(AH_ERR_IO, err, errsz, "%s: %s", path, strerror(errno));
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len + 65536 > cap) {
            cap = cap ? 2 * cap : 1 << 20;
            char *nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                fclose(fp);
                return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory reading %s", path);
            }
            buf = nb;
        }
        size_t r = fread(buf + len, 1, cap - len, fp);
        len += r;
        if (r == 0) break;
    }
    fclose(fp);
    ah_status rc = AH_OK;
    size_t pos = 0, lineno = 0;
    while (pos < len) {
        char *nl = memchr(buf + pos, '\n', len - pos);
        if (!nl) break; /* a partial last line: not complete, not counted */
        size_t ll = (size_t)(nl - (buf + pos));
        const char *line = buf + pos;
        lineno++;
        if (lineno == 1) {
            unsigned long long total;
            if (ll < 3 || line[0] != '#' ||
                sscanf(line, "# airhybrid sweep: study %*[^,], %llu points", &total) != 1 ||
                total == 0 || total > AH_STUDY_MAX_POINTS) {
                rc = ah_errf(AH_ERR_PARSE, err, errsz,
                             "%s:1: not a file of airhybrid sweep (its first line is not "
                             "\"# airhybrid sweep: study NAME, N points, hash H\")",
                             path);
                break;
            }
            f->study_line = dupn(line, ll);
            f->total = (size_t)total;
            f->rows = calloc(f->total, sizeof *f->rows);
            if (!f->rows || !f->study_line) {
                rc = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory");
                break;
            }
        } else if (line[0] == '#') {
            unsigned k, n;
            if (sscanf(line, "# shard %u/%u", &k, &n) == 2) f->shard_k = k, f->shard_n = n;
        } else if (!f->header) {
            f->header = dupn(line, ll);
        } else {
            char *end;
            unsigned long long id = strtoull(line, &end, 10);
            if (end == line || *end != ',' || id < 1 || id > f->total) {
                rc = ah_errf(AH_ERR_PARSE, err, errsz,
                             "%s:%zu: a row must start with a point id from 1 to %zu", path,
                             lineno, f->total);
                break;
            }
            if (f->rows[id - 1]) {
                if (!f->first_duplicate) f->first_duplicate = (size_t)id;
            } else {
                f->rows[id - 1] = dupn(line, ll);
                f->n_rows++;
            }
        }
        pos += ll + 1;
        f->good_bytes = pos;
    }
    free(buf);
    if (!rc && !f->study_line)
        rc = ah_errf(AH_ERR_PARSE, err, errsz, "%s: empty, not a file of airhybrid sweep", path);
    if (rc) ah_study_file_free(f);
    return rc;
}

ah_status ah_study_file_write(const char *path, const char *study_line, const char *shard_line,
                              const char *header, char *const *rows, size_t total, char *err,
                              size_t errsz)
{
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    FILE *fp = fopen(tmp, "wb");
    if (!fp) return ah_errf(AH_ERR_IO, err, errsz, "%s: %s", tmp, strerror(errno));
    fprintf(fp, "%s\n", study_line);
    if (shard_line) fprintf(fp, "%s\n", shard_line);
    fprintf(fp, "%s\n", header);
    for (size_t i = 0; i < total; i++)
        if (rows[i]) fprintf(fp, "%s\n", rows[i]);
    int bad = ferror(fp);
    bad |= fflush(fp) != 0;
    bad |= fsync(fileno(fp)) != 0;
    bad |= fclose(fp) != 0;
    if (bad || rename(tmp, path) != 0) {
        int e = errno;
        remove(tmp);
        return ah_errf(AH_ERR_IO, err, errsz, "%s: %s", path, strerror(e));
    }
    return AH_OK;
}

/* The shards' merge so far: the first shard's study line, header and point count, the rows
 * taken, the shard count and which shards were given. */
typedef struct {
    ah_study_file all;
    unsigned shard_n;
    unsigned char *seen; /* shard_n + 1 flags, 1-based */
} merge_state;

/* Shard file i (f, read) into M: the first sets the study; the others must be of the same
 * study, header and shard count; a shard given twice, a point twice or a point outside its
 * shard is refused.  0 or 2 (reported). */
static int merge_shard(merge_state *M, ah_study_file *f, size_t i, const char *const *shards,
                       const char *cmd)
{
    ah_study_file *all = &M->all;
    int rc = 0;
    if (i == 0) {
        all->study_line = f->study_line, f->study_line = NULL;
        all->header = f->header, f->header = NULL;
        all->total = f->total;
        all->rows = calloc(all->total, sizeof *all->rows);
        M->shard_n = f->shard_n ? f->shard_n : 1;
        M->seen = calloc(M->shard_n + 1, 1);
        if (!all->rows || !M->seen || !all->header) {
            fprintf(stderr, "%s: %s: %s\n", cmd, shards[i],
                    all->header ? "out of memory" : "no header line");
            rc = 2;
        }
    } else if (strcmp(f->study_line, all->study_line) != 0) {
        fprintf(stderr,
                "%s: %s is a shard of another study: its first line is\n  %s\nbut %s "
                "has\n  %s\n",
                cmd, shards[i], f->study_line, shards[0], all->study_line);
        rc = 2;
    } else if (!f->header || strcmp(f->header, all->header) != 0) {
        fprintf(stderr, "%s: %s: its header differs from %s's\n", cmd, shards[i], shards[0]);
        rc = 2;
    } else if ((f->shard_n ? f->shard_n : 1) != M->shard_n) {
        fprintf(stderr, "%s: %s is shard %u/%u, %s one of %u\n", cmd, shards[i], f->shard_k,
                f->shard_n, shards[0], M->shard_n);
        rc = 2;
    }
    if (!rc && f->first_duplicate) {
        fprintf(stderr, "%s: %s holds point %zu twice\n", cmd, shards[i], f->first_duplicate);
        rc = 2;
    }
    unsigned k = f->shard_n ? f->shard_k : 1;
    if (!rc && M->seen[k]) {
        fprintf(stderr, "%s: shard %u/%u is given twice (%s)\n", cmd, k, M->shard_n, shards[i]);
        rc = 2;
    }
    if (!rc) M->seen[k] = 1;
    for (size_t id = 1; !rc && id <= f->total; id++) {
        if (!f->rows[id - 1]) continue;
        ah_shard s = {k, M->shard_n};
        if (!ah_shard_has(&s, id)) {
            fprintf(stderr, "%s: %s holds point %zu, which is not in shard %u/%u\n", cmd,
                    shards[i], id, k, M->shard_n);
            rc = 2;
        } else if (all->rows[id - 1]) {
            fprintf(stderr, "%s: point %zu is in two shards (%s)\n", cmd, id, shards[i]);
            rc = 2;
        } else {
            all->rows[id - 1] = f->rows[id - 1];
            f->rows[id - 1] = NULL;
        }
    }
    return rc;
}

/* Every point is there; else the first missing one, its shard and whether that shard was
 * given (then unfinished).  0 or 2 (reported). */
static int merge_complete(const merge_state *M, const char *cmd)
{
    const ah_study_file *all = &M->all;
    for (size_t id = 1; id <= all->total; id++)
        if (!all->rows[id - 1]) {
            size_t missing = 0;
            for (size_t j = id; j <= all->total; j++) missing += all->rows[j - 1] == NULL;
            ah_shard s = {1, M->shard_n};
            for (unsigned k = 1; k <= M->shard_n; k++) {
                s.k = k;
                if (ah_shard_has(&s, id)) break;
            }
            fprintf(stderr,
                    "%s: %zu of the %zu points are missing, the first point %zu (shard %u/%u%s)\n",
                    cmd, missing, all->total, id, s.k, M->shard_n,
                    M->seen[s.k] ? ", not finished: run it again with --resume" : ", not given");
            return 2;
        }
    return 0;
}

int ah_sweep_merge(const char *out, const char *const *shards, size_t n, const char *cmd)
{
    char err[4096];
    if (n == 0) {
        fprintf(stderr, "%s: --merge OUT.csv SHARD.csv ...: no shard files given\n", cmd);
        return 2;
    }
    if (access(out, F_OK) == 0) {
        fprintf(stderr, "%s: %s exists: the merge writes a new file (remove it first)\n", cmd,
                out);
        return 2;
    }
    merge_state M;
    memset(&M, 0, sizeof M);
    int rc = 0;
    for (size_t i = 0; i < n && !rc; i++) {
        ah_study_file f;
        if (ah_study_file_read(shards[i], &f, err, sizeof err)) {
            fprintf(stderr, "%s: %s\n", cmd, err);
            rc = 2;
            break;
        }
        rc = merge_shard(&M, &f, i, shards, cmd);
        ah_study_file_free(&f);
    }
    if (!rc) rc = merge_complete(&M, cmd);
    if (!rc && ah_study_file_write(out, M.all.study_line, NULL, M.all.header, M.all.rows,
                                   M.all.total, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        rc = 2;
    }
    if (!rc) fprintf(stderr, "%s: %zu points from %zu shards merged into %s\n", cmd, M.all.total,
                     n, out);
    free(M.seen);
    ah_study_file_free(&M.all);
    return rc;
}
