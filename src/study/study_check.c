/* study_check.c — the overrides of a study told apart before any point runs (docs/studies.md
 * section 2): each base scenario is loaded with the overrides of its first point, as the
 * point applies them (the study's set, the command line's --set, the factors at the point's
 * values).  When that fails, the first override after which the scenario no longer loads is
 * the one to blame.  An entry of the study's set or a --set fails every point alike, and so
 * does a factor path that names no field: the study is refused, naming the study file and
 * the entry, the option or the factor.  A factor's value that fails only its own point (out
 * of its field's range) is left to that point's row. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "script_override.h"
#include "study_internal.h"

/* The scenario at path loaded with the first n overrides of ov: its status, why in err. */
static ah_status try_load(ah_script *S, const char *path, const char *const *ov, size_t n,
                          char *err, size_t errsz)
{
    ah_status rc = ah_script_set_overrides(S, ov, n, err, errsz);
    if (rc) return rc;
    ah_scenario sc;
    rc = ah_script_load_scenario(S, path, &sc, err, errsz);
    if (!rc) ah_scenario_free(S, &sc);
    char *nl = strchr(err, '\n');
    if (rc && nl) *nl = '\0';
    return rc;
}

/* msg without the "--set SPEC: " the scenario's validation puts in front of a field that
 * override spec set (the caller names the override its own way). */
static const char *without_spec(const char *msg, const char *spec)
{
    size_t sl = strlen(spec);
    if (strncmp(msg, "--set ", 6) == 0 && strncmp(msg + 6, spec, sl) == 0 &&
        strncmp(msg + 6 + sl, ": ", 2) == 0)
        return msg + 8 + sl;
    return msg;
}

/* Why the load failed with rc and msg, without the override's location: an unknown field by
 * its whole path and the nearest field's. */
static void reason(const ah_script *S, ah_status rc, const char *msg, const char *spec, char *out,
                   size_t n)
{
    char field[200], hint[1280];
    if (rc == AH_ERR_UNKNOWN_FIELD &&
        ah_script_unknown_field(S, field, sizeof field, hint, sizeof hint))
        snprintf(out, n, "unknown field '%s'%s", field, hint);
    else {
        /* a copy cut to n, not snprintf: a 4 KiB message into a smaller buffer is meant to be
         * cut (-O3's format-truncation would refuse "%s" here) */
        const char *m = without_spec(msg, spec);
        size_t l = strlen(m);
        if (n == 0) return;
        if (l > n - 1) l = n - 1;
        memcpy(out, m, l);
        out[l] = '\0';
    }
}

/* Override k of ov (the first nfixed: the study's set entries and the command line's --set,
 * then the factors) made the load of scenario s fail with rc and msg: the study's error, or
 * AH_OK for a failure that is the point's own (its row says it). */
static ah_status blame(ah_script *S, const ah_study *st, size_t s, const char *const *ov, size_t k,
                       size_t nfixed, ah_status rc, const char *msg, char *err, size_t errsz)
{
    const char *sname = st->scenario_name[s];
    char why[2048];
    /* a set entry or --set fails every point alike, whatever the status: the value as well
     * as the name is the same in every point */
    if (k < nfixed) reason(S, rc, msg, ov[k], why, sizeof why);
    if (k < st->n_sets)
        return ah_errf(rc, err, errsz, "%s: set[%zu]: '%s' cannot apply to scenario %s: %s",
                       st->path, k + 1, ov[k], sname, why);
    if (k < nfixed)
        return ah_errf(rc, err, errsz, "--set %s: cannot apply to scenario %s of the study %s: %s",
                       ov[k], sname, st->path, why);
    size_t f = k - nfixed;
    /* by the status, never the wording: a name that names nothing fails every value alike */
    if (rc != AH_ERR_UNKNOWN_FIELD) return AH_OK;
    char field[200], hint[1280];
    if (ah_script_unknown_field(S, field, sizeof field, hint, sizeof hint))
        return ah_errf(rc, err, errsz,
                       "%s: factors[%zu].path: unknown field '%s' in scenario "
                       "%s%s",
                       st->path, f + 1, field, sname, hint);
    /* an override that cannot be applied (a strategy parameter, a path through a number) */
    return ah_errf(rc, err, errsz,
                   "%s: factors[%zu].path: '%s' names nothing in scenario %s: "
                   "%s",
                   st->path, f + 1, st->factors[f].path, sname, without_spec(msg, ov[k]));
}

/* Scenario s with the overrides of its first point; on a failure, the override to blame. */
static ah_status check_scenario(ah_script *S, const ah_study *st, const ah_design *d, size_t s,
                                const char *const *sets, size_t n_sets, char *err, size_t errsz)
{
    const char *path = st->scenario_path[s];
    char *vals[AH_STUDY_MAX_FACTORS] = {0}, *made[AH_STUDY_MAX_FACTORS] = {0};
    const char *ov[AH_OVERRIDE_MAX];
    size_t nov = 0;
    for (size_t i = 0; i < st->n_sets && nov < AH_OVERRIDE_MAX; i++)
        ov[nov++] = st->sets[i];
    for (size_t i = 0; i < n_sets && nov < AH_OVERRIDE_MAX; i++)
        ov[nov++] = sets[i];
    size_t nfixed = nov;
    for (size_t f = 0; f < st->n_factors; f++) {
        const char *v = d->values[f]; /* design point 0 */
        vals[f] = v ? strcpy(malloc(strlen(v) + 1), v) : NULL;
    }
    char msg[4096];
    /* a derived factor that fails is the point's error: the factors before it are checked */
    ah_study_derive(S, st, st->scenario_name[s], vals, msg, sizeof msg);
    for (size_t f = 0; f < st->n_factors && vals[f] && nov < AH_OVERRIDE_MAX; f++) {
        size_t n = strlen(st->factors[f].path) + strlen(vals[f]) + 2;
        made[f] = malloc(n);
        snprintf(made[f], n, "%s=%s", st->factors[f].path, vals[f]);
        ov[nov++] = made[f];
    }
    ah_status rc = AH_OK;
    if (try_load(S, path, ov, nov, msg, sizeof msg)) {
        /* the first k overrides load and k + 1 do not: override k is to blame; the set entries
         * and --set are looked into only when they fail on their own (a later one may mend an
         * earlier one), and the scenario alone failing is the scenario's (every row says it) */
        size_t k = try_load(S, path, ov, nfixed, msg, sizeof msg) ? 0 : nfixed + 1;
        ah_status lrc = AH_OK;
        for (; k <= nov; k++)
            if ((lrc = try_load(S, path, ov, k, msg, sizeof msg)) != AH_OK) break;
        if (k >= 1 && k <= nov) rc = blame(S, st, s, ov, k - 1, nfixed, lrc, msg, err, errsz);
    }
    ah_script_set_overrides(S, NULL, 0, msg, sizeof msg);
    for (size_t f = 0; f < st->n_factors; f++)
        free(vals[f]), free(made[f]);
    return rc;
}

ah_status ah_study_check_overrides(ah_script *S, const ah_study *st, const ah_design *d,
                                   const char *const *sets, size_t n_sets, char *err, size_t errsz)
{
    for (size_t s = 0; s < st->n_scenarios; s++) {
        ah_status rc = check_scenario(S, st, d, s, sets, n_sets, err, errsz);
        if (rc) return rc;
    }
    return AH_OK;
}
