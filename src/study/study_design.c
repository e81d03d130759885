/* study_design.c — the points of a study: full factorial (the first factor varies slowest),
 * an explicit list, a seeded Latin hypercube (McKay, Beckman & Conover 1979: each factor's
 * range cut into n equal strata, one sample per stratum, the strata paired by independent
 * random permutations) and one factor at a time around a base point; the shards; the study's
 * hash.  Point ids run scenario-major: id = 1 + (scenario x design points + design point) x
 * runs + run. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "script_override.h"
#include "study.h"

uint64_t ah_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1): the top 53 bits. */
static double uniform01(uint64_t *state)
{
    return (double)(ah_splitmix64(state) >> 11) * 0x1.0p-53;
}

static char *dup(const char *s)
{
    if (!s) return NULL;
    char *c = malloc(strlen(s) + 1);
    if (c) strcpy(c, s);
    return c;
}

/* FNV-1a, 64 bits. */
static void fnv(uint64_t *h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) {
        *h ^= b[i];
        *h *= 0x100000001B3ull;
    }
}

static void fnv_str(uint64_t *h, const char *s)
{
    fnv(h, s ? s : "\x01", s ? strlen(s) + 1 : 1);
}

static void fnv_file(uint64_t *h, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fnv_str(h, "(unreadable)");
        return;
    }
    char buf[8192];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) fnv(h, buf, n);
    fclose(f);
}

static ah_status grow(ah_design *d, size_t n, char *err, size_t errsz)
{
    size_t nf = d->st->n_factors ? d->st->n_factors : 1;
    if (n > AH_STUDY_MAX_POINTS)
        return ah_errf(AH_ERR_RANGE, err, errsz, "the design has more than %d points",
                       AH_STUDY_MAX_POINTS);
    d->values = calloc(n * nf, sizeof *d->values);
    if (!d->values) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory for %zu points", n);
    d->n_design = n;
    return AH_OK;
}

static ah_status factorial(ah_design *d, char *err, size_t errsz)
{
    const ah_study *st = d->st;
    size_t n = 1;
    for (size_t f = 0; f < st->n_factors; f++)
        if (st->factors[f].kind == AH_FACTOR_LEVELS) {
            n *= st->factors[f].n_levels;
            if (n > AH_STUDY_MAX_POINTS)
                return ah_errf(AH_ERR_RANGE, err, errsz,
                               "the full factorial has more than %d points",
                               AH_STUDY_MAX_POINTS);
        }
    ah_status rc = grow(d, n, err, errsz);
    if (rc) return rc;
    for (size_t p = 0; p < n; p++) {
        size_t rest = p;
        for (size_t f = st->n_factors; f-- > 0;) {
            const ah_study_factor *fa = &st->factors[f];
            if (fa->kind != AH_FACTOR_LEVELS) continue;
            d->values[p * st->n_factors + f] = dup(fa->levels[rest % fa->n_levels]);
            rest /= fa->n_levels;
        }
    }
    return AH_OK;
}

static ah_status latin_hypercube(ah_design *d, char *err, size_t errsz)
{
    const ah_study *st = d->st;
    size_t n = st->lhs_points;
    ah_status rc = grow(d, n, err, errsz);
    if (rc) return rc;
    size_t *perm = malloc(n * sizeof *perm);
    if (!perm) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory");
    uint64_t state = st->seed;
    for (size_t f = 0; f < st->n_factors; f++) {
        const ah_study_factor *fa = &st->factors[f];
        if (fa->kind == AH_FACTOR_DERIVED) continue;
        /* Fisher-Yates: perm[i] = the stratum of point i */
        for (size_t i = 0; i < n; i++) perm[i] = i;
        for (size_t i = n; i-- > 1;) {
            size_t j = (size_t)(ah_splitmix64(&state) % (uint64_t)(i + 1));
            size_t t = perm[i];
            perm[i] = perm[j];
            perm[j] = t;
        }
        for (size_t i = 0; i < n; i++) {
            double u = ((double)perm[i] + uniform01(&state)) / (double)n;
            char buf[64];
            if (fa->kind == AH_FACTOR_LEVELS) {
                size_t k = (size_t)(u * (double)fa->n_levels);
                if (k >= fa->n_levels) k = fa->n_levels - 1;
                d->values[i * st->n_factors + f] = dup(fa->levels[k]);
                continue;
            }
            double v = fa->log_scale ? exp(log(fa->lo) + u * (log(fa->hi) - log(fa->lo)))
                                     : fa->lo + u * (fa->hi - fa->lo);
            ah_format_number(v, buf, sizeof buf);
            d->values[i * st->n_factors + f] = dup(buf);
        }
    }
    free(perm);
    return AH_OK;
}

static ah_status one_at_a_time(ah_design *d, char *err, size_t errsz)
{
    const ah_study *st = d->st;
    size_t n = 1;
    for (size_t f = 0; f < st->n_factors; f++) {
        const ah_study_factor *fa = &st->factors[f];
        if (fa->kind != AH_FACTOR_LEVELS) continue;
        for (size_t k = 0; k < fa->n_levels; k++) n += strcmp(fa->levels[k], fa->base) != 0;
    }
    ah_status rc = grow(d, n, err, errsz);
    if (rc) return rc;
    size_t p = 0;
    for (size_t vary = 0; vary <= st->n_factors; vary++) {
        /* vary == n_factors: the base point, first */
        size_t fv = vary == 0 ? st->n_factors : vary - 1;
        const ah_study_factor *fa = fv < st->n_factors ? &st->factors[fv] : NULL;
        if (fa && fa->kind != AH_FACTOR_LEVELS) continue;
        size_t nk = fa ? fa->n_levels : 1;
        for (size_t k = 0; k < nk; k++) {
            if (fa && strcmp(fa->levels[k], fa->base) == 0) continue;
            for (size_t f = 0; f < st->n_factors; f++) {
                const ah_study_factor *g = &st->factors[f];
                if (g->kind != AH_FACTOR_LEVELS) continue;
                d->values[p * st->n_factors + f] = dup(f == fv ? g->levels[k] : g->base);
            }
            p++;
        }
    }
    return AH_OK;
}

ah_status ah_design_build(const ah_study *st, const char *const *sets, size_t n_sets,
                          ah_design *d, char *err, size_t errsz)
{
    memset(d, 0, sizeof *d);
    d->st = st;
    ah_status rc;
    switch (st->design) {
    case AH_DESIGN_FACTORIAL: rc = factorial(d, err, errsz); break;
    case AH_DESIGN_LATIN_HYPERCUBE: rc = latin_hypercube(d, err, errsz); break;
    case AH_DESIGN_ONE_AT_A_TIME: rc = one_at_a_time(d, err, errsz); break;
    default:
        rc = grow(d, st->n_list, err, errsz);
        for (size_t i = 0; !rc && i < st->n_list * st->n_factors; i++)
            d->values[i] = dup(st->list[i]);
        break;
    }
    if (rc) {
        ah_design_free(d);
        return rc;
    }
    if (d->n_design == 0) {
        ah_design_free(d);
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: the design is empty: it has no points",
                       st->path);
    }
    d->n_runs = (st->runs & AH_RUN_STRATEGY ? 1 : 0) + (st->runs & AH_RUN_OPTIMUM ? 1 : 0);
    d->n = st->n_scenarios * d->n_design * d->n_runs;
    if (d->n > AH_STUDY_MAX_POINTS) {
        ah_design_free(d);
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: %zu points: at most %d are allowed",
                       st->path, d->n, AH_STUDY_MAX_POINTS);
    }
    /* the hash: what the rows depend on, never where the files are */
    uint64_t h = 0xCBF29CE484222325ull;
    fnv_file(&h, st->path);
    for (size_t s = 0; s < st->n_scenarios; s++) {
        fnv_str(&h, st->scenario_name[s]);
        fnv_file(&h, st->scenario_path[s]);
    }
    for (size_t i = 0; i < n_sets; i++) fnv_str(&h, sets[i]);
    for (size_t f = 0; f < st->n_factors; f++) fnv_str(&h, st->factors[f].name);
    for (size_t k = 0; k < st->n_outputs; k++) fnv_str(&h, st->outputs[k].name);
    for (size_t i = 0; i < d->n_design * st->n_factors; i++) fnv_str(&h, d->values[i]);
    fnv(&h, &d->n, sizeof d->n);
    d->hash = h;
    return AH_OK;
}

void ah_design_free(ah_design *d)
{
    if (d->values)
        for (size_t i = 0; i < d->n_design * (d->st->n_factors ? d->st->n_factors : 1); i++)
            free(d->values[i]);
    free(d->values);
    memset(d, 0, sizeof *d);
}

void ah_design_point(const ah_design *d, size_t id, ah_study_point *p)
{
    size_t i = id - 1;
    size_t r = i % d->n_runs;
    i /= d->n_runs;
    p->design = i % d->n_design;
    p->scenario = i / d->n_design;
    int first = d->st->runs & AH_RUN_STRATEGY ? AH_RUN_STRATEGY : AH_RUN_OPTIMUM;
    p->run = r == 0 ? first : AH_RUN_OPTIMUM;
}

ah_status ah_shard_parse(const char *text, ah_shard *s, char *err, size_t errsz)
{
    char *end;
    unsigned long k = strtoul(text, &end, 10), n = 0;
    int ok = end != text && *end == '/' && text[0] >= '0' && text[0] <= '9';
    if (ok) {
        const char *q = end + 1;
        n = strtoul(q, &end, 10);
        ok = end != q && *end == '\0' && q[0] >= '0' && q[0] <= '9';
    }
    if (!ok || n < 1 || n > 100000 || k < 1 || k > n)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "--shard %s is not allowed: K/N with whole numbers 1 <= K <= N <= "
                       "100000 (shard K of N)",
                       text);
    s->k = (unsigned)k;
    s->n = (unsigned)n;
    return AH_OK;
}

int ah_shard_has(const ah_shard *s, size_t id)
{
    return (id - 1) % s->n == s->k - 1;
}
