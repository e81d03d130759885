/* report_run.c — the run report's file list, writing order and atomic replacement (see
 * report_run.h); the figures are report_figures.c's, the page report_html.c's. */
#define _GNU_SOURCE /* renameat2 (Linux 3.15, glibc 2.28): the atomic exchange */
#include "report_run.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "report.h"
#include "report_figures.h"
#include "report_html.h"

#define PATH_MAX_ 4096

int ah_report_available(void)
{
#ifdef AH_HAVE_PLOT
    return 1;
#else
    return 0;
#endif
}

/* ---- the file list ------------------------------------------------------------------------- */

/* A run's name as a file-name part: letters, digits, '-' and '_' kept, the rest '_'. */
static void slug(char *out, size_t sz, const char *name)
{
    size_t k = 0;
    for (const char *p = name && *name ? name : "run"; *p && k + 1 < sz && k < 64; p++) {
        char c = *p;
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '-' || c == '_';
        out[k++] = ok ? c : '_';
    }
    out[k] = '\0';
}

void ah_report_file_name(char *out, size_t sz, const ah_report_run *runs, size_t n, size_t k,
                         const char *stem, const char *ext)
{
    const char *dot = ext ? "." : "";
    if (!ext) ext = "";
    if (n == 1) {
        snprintf(out, sz, "%s%s%s", stem, dot, ext);
        return;
    }
    char s[72], o[72];
    slug(s, sizeof s, runs[k].name);
    int dup = 0;
    for (size_t j = 0; j < n; j++) {
        slug(o, sizeof o, runs[j].name);
        dup |= j != k && strcmp(o, s) == 0;
    }
    if (dup)
        snprintf(out, sz, "%s_%s_%zu%s%s", stem, s, k + 1, dot, ext);
    else
        snprintf(out, sz, "%s_%s%s%s", stem, s, dot, ext);
}

ah_status ah_report_pick_signals(ah_report_run *run, const char *const *names, size_t n,
                                 const char *what, char *err, size_t errsz)
{
    const ah_sim_signals *sig = run->signal_names;
    int have = sig && run->signals ? sig->n : 0;
    if (n < 1 || n > AH_REPORT_SIGNAL_PANELS)
        return ah_errf(AH_ERR_RANGE, err, errsz, "%s: %zu signals given; the figure draws 1 to %d",
                       what, n, AH_REPORT_SIGNAL_PANELS);
    if (have <= 0)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: the strategy of %s logged no signals, so it has no '%s' to draw (a "
                       "strategy logs signals with `log` in its decision)",
                       what, run->name ? run->name : "the run", names[0]);
    int pick[AH_REPORT_SIGNAL_PANELS];
    for (size_t k = 0; k < n; k++) {
        pick[k] = -1;
        for (int c = 0; c < have && pick[k] < 0; c++)
            if (strcmp(sig->name[c], names[k]) == 0) pick[k] = c;
        if (pick[k] >= 0) continue;
        char list[AH_SIM_MAX_SIGNALS * (AH_SIM_SIGNAL_NAME + 2)];
        size_t len = 0;
        for (int c = 0; c < have; c++)
            len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", c ? ", " : "",
                                    sig->name[c]);
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "%s: the strategy of %s logged no signal '%s'; it logged: %s", what,
                       run->name ? run->name : "the run", names[k], list);
    }
    memcpy(run->signal_pick, pick, n * sizeof pick[0]);
    run->n_signal_pick = n;
    return AH_OK;
}

int ah_report_any_tank(const ah_report_run *runs, size_t n)
{
    for (size_t k = 0; k < n; k++)
        if (runs[k].sum->has_tank) return 1;
    return 0;
}

/* The figure table: which figures, in which order, one per report or one per run. */
static const struct {
    ah_report_fig_kind kind;
    const char *stem;
    int per_run;
    int needs_tank;
    int needs_signals; /* per run: only the runs whose strategy logged signals */
} fig_table[] = {
    {AH_FIG_SPEED, "speed", 0, 0, 0},
    {AH_FIG_MODES, "modes", 0, 0, 0},
    {AH_FIG_MODES_WINDOW, "modes_window", 0, 0, 0},
    {AH_FIG_TANK, "tank", 0, 1, 0},
    {AH_FIG_FUEL, "fuel", 0, 0, 0},
    {AH_FIG_POINTS, "operating_points", 1, 0, 0},
    {AH_FIG_SIGNALS, "signals", 1, 0, 1},
    {AH_FIG_HISTOGRAM, "operating_histogram", 1, 0, 0},
    {AH_FIG_EFFICIENCY_MAP, "efficiency_map", 1, 0, 0},
    {AH_FIG_TANK_STATE, "tank_state", 0, 1, 0},
    {AH_FIG_ENERGY, "energy_audit", 0, 0, 0},
};

size_t ah_report_figures(const ah_report_run *runs, size_t n_runs, ah_report_fig *out)
{
    size_t m = 0;
    if (n_runs > AH_REPORT_MAX_RUNS) n_runs = AH_REPORT_MAX_RUNS;
    for (size_t i = 0; i < sizeof fig_table / sizeof fig_table[0]; i++) {
        if (fig_table[i].needs_tank && !ah_report_any_tank(runs, n_runs)) continue;
        if (fig_table[i].kind == AH_FIG_MODES_WINDOW &&
            !(n_runs > 0 && runs[0].window_t1 > runs[0].window_t0))
            continue;
        size_t reps = fig_table[i].per_run ? n_runs : 1;
        for (size_t k = 0; k < reps && m < AH_REPORT_MAX_FIGURES; k++) {
            if (fig_table[i].needs_signals &&
                !(runs[k].signal_names && runs[k].signal_names->n > 0 && runs[k].signals))
                continue;
            ah_report_fig *f = &out[m++];
            f->kind = fig_table[i].kind;
            f->run = k;
            if (fig_table[i].per_run)
                ah_report_file_name(f->stem, sizeof f->stem, runs, n_runs, k, fig_table[i].stem,
                                    NULL);
            else
                snprintf(f->stem, sizeof f->stem, "%s", fig_table[i].stem);
        }
    }
    return m;
}

#define MAX_FILES (3 + AH_REPORT_MAX_RUNS + 2 * AH_REPORT_MAX_FIGURES)
#define FILE_NAME 168

const char *const *ah_report_files(const ah_report_run *runs, size_t n_runs)
{
    static char names[MAX_FILES][FILE_NAME];
    static const char *list[MAX_FILES + 1];
    size_t m = 0;
    if (n_runs > AH_REPORT_MAX_RUNS) n_runs = AH_REPORT_MAX_RUNS;
    /* the order of writing: the results, the figures, the page last (it embeds them) */
    snprintf(names[m++], FILE_NAME, "summary.json");
    for (size_t k = 0; k < n_runs; k++)
        ah_report_file_name(names[m++], FILE_NAME, runs, n_runs, k, "timeseries", "csv");
    ah_report_fig figs[AH_REPORT_MAX_FIGURES];
    size_t nf = ah_report_figures(runs, n_runs, figs);
    for (size_t i = 0; i < nf; i++) {
        snprintf(names[m++], FILE_NAME, "%s.svg", figs[i].stem);
        snprintf(names[m++], FILE_NAME, "%s.png", figs[i].stem);
    }
    snprintf(names[m++], FILE_NAME, "report.html");
    for (size_t i = 0; i < m; i++)
        list[i] = names[i];
    list[m] = NULL;
    return list;
}

double ah_report_mean_tank_pressure(const ah_report_run *run)
{
    if (!run->sum->has_tank || run->n_rows == 0) return NAN;
    double s = 0.0;
    for (size_t i = 0; i < run->n_rows; i++)
        s += run->rows[i].tank_pressure;
    return s / (double)run->n_rows;
}

/* ---- SHA-256 (FIPS 180-4), for the scenario file's fingerprint ----------------------------- */

static const uint32_t sha_k[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
    0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
    0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
    0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
    0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
    0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
    0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
    0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
    0xc67178f2};

#define ROR(x, n) (((x) >> (n)) | ((x) << (32 - (n))))

static void sha_block(uint32_t h[8], const unsigned char *b)
{
    uint32_t w[64];
    for (int i = 0; i < 16; i++)
        w[i] = (uint32_t)b[4 * i] << 24 | (uint32_t)b[4 * i + 1] << 16 |
               (uint32_t)b[4 * i + 2] << 8 | b[4 * i + 3];
    for (int i = 16; i < 64; i++) {
        uint32_t s0 = ROR(w[i - 15], 7) ^ ROR(w[i - 15], 18) ^ (w[i - 15] >> 3);
        uint32_t s1 = ROR(w[i - 2], 17) ^ ROR(w[i - 2], 19) ^ (w[i - 2] >> 10);
        w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h[0], bb = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; i++) {
        uint32_t t1 = hh + (ROR(e, 6) ^ ROR(e, 11) ^ ROR(e, 25)) + ((e & f) ^ (~e & g)) +
                      sha_k[i] + w[i];
        uint32_t t2 = (ROR(a, 2) ^ ROR(a, 13) ^ ROR(a, 22)) + ((a & bb) ^ (a & c) ^ (bb & c));
        hh = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = bb;
        bb = a;
        a = t1 + t2;
    }
    h[0] += a, h[1] += bb, h[2] += c, h[3] += d, h[4] += e, h[5] += f, h[6] += g, h[7] += hh;
}

void ah_sha256_hex(const void *data, size_t len, char hex[65])
{
    uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                     0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
    const unsigned char *p = data;
    size_t n = len;
    for (; n >= 64; p += 64, n -= 64)
        sha_block(h, p);
    unsigned char tail[128] = {0};
    memcpy(tail, p, n);
    tail[n] = 0x80;
    size_t tl = n + 9 <= 64 ? 64 : 128;
    uint64_t bits = (uint64_t)len * 8u;
    for (int i = 0; i < 8; i++)
        tail[tl - 1 - i] = (unsigned char)(bits >> (8 * i));
    sha_block(h, tail);
    if (tl == 128) sha_block(h, tail + 64);
    static const char digits[] = "0123456789abcdef";
    for (int i = 0; i < 32; i++) {
        unsigned v = (h[i / 4] >> (24 - 8 * (i % 4))) & 0xffu;
        hex[2 * i] = digits[v >> 4];
        hex[2 * i + 1] = digits[v & 15];
    }
    hex[64] = '\0';
}

/* The SHA-256 of a file; 0 on success. */
static int file_sha256(const char *path, char hex[65])
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    char *buf = NULL;
    size_t n = 0, cap = 0;
    for (;;) {
        if (n == cap) {
            char *nb = realloc(buf, cap = cap ? 2 * cap : 65536);
            if (!nb) break;
            buf = nb;
        }
        size_t k = fread(buf + n, 1, cap - n, f);
        n += k;
        if (k == 0) break;
    }
    int bad = ferror(f) || !buf;
    fclose(f);
    if (!bad) ah_sha256_hex(buf, n, hex);
    free(buf);
    return bad ? -1 : 0;
}

/* ---- summary.json ---------------------------------------------------------------------- */

static json_t *provenance_json(const ah_report_run *runs, size_t n, const ah_report_provenance *p)
{
    json_t *o = json_object();
    if (!o) return NULL;
    if (p && p->version) json_object_set_new(o, "version", json_string(p->version));
    if (p && p->git_revision) json_object_set_new(o, "git_revision", json_string(p->git_revision));
    json_t *sc = json_array();
    for (size_t k = 0; k < n && sc; k++) {
        json_t *e = json_object();
        if (!e) continue;
        json_object_set_new(e, "name", json_string(runs[k].name ? runs[k].name : ""));
        if (runs[k].scenario_file) {
            json_object_set_new(e, "file", json_string(runs[k].scenario_file));
            char hex[65];
            if (file_sha256(runs[k].scenario_file, hex) == 0)
                json_object_set_new(e, "sha256", json_string(hex));
        }
        json_array_append_new(sc, e);
    }
    if (sc) json_object_set_new(o, "scenarios", sc);
    if (p && p->command_line) json_object_set_new(o, "command_line", json_string(p->command_line));
    if (p && p->date) json_object_set_new(o, "date", json_string(p->date));
    return o;
}

/* One run: the layout of `airhybrid run --json`; two: that of the paper's comparison; more:
 * the scenarios and, for each, its fuel saving against the first (fuel_saving_vs_first, 0
 * for the first; null where it has no meaning).  All with the provenance object added. */
static ah_status write_summary(const char *path, const ah_report_run *runs, size_t n,
                               const ah_report_provenance *prov, char *err, size_t errsz)
{
    json_t *j;
    if (n == 1) {
        j = ah_summary_json(runs[0].sum, runs[0].name);
    } else {
        j = json_object();
        json_t *arr = json_array();
        for (size_t k = 0; k < n && arr; k++)
            json_array_append_new(arr, ah_summary_json(runs[k].sum, runs[k].name));
        if (j && arr) json_object_set_new(j, "scenarios", arr);
        if (n > 2 && j) {
            const ah_sim_summary *S[AH_REPORT_MAX_RUNS];
            for (size_t k = 0; k < n && k < AH_REPORT_MAX_RUNS; k++) S[k] = runs[k].sum;
            ah_savings_json(j, S, n);
        }
        double a = runs[0].sum->fuel_energy, b = runs[1].sum->fuel_energy;
        if (j && n == 2)
            json_object_set_new(j, "fuel_saving",
                                isfinite((a - b) / a) ? json_real((a - b) / a) : json_null());
        double ca = ah_summary_corrected_fuel(runs[0].sum);
        double cb = ah_summary_corrected_fuel(runs[1].sum);
        if (j && n == 2)
            json_object_set_new(j, "fuel_saving_corrected",
                                isfinite(ca) && isfinite(cb) ? json_real((ca - cb) / ca)
                                                             : json_null());
    }
    json_t *pj = j ? provenance_json(runs, n, prov) : NULL;
    if (!j || !pj) {
        json_decref(j);
        json_decref(pj);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory writing %s.", path);
    }
    json_object_set_new(j, "provenance", pj);
    ah_out o;
    ah_status rc = ah_out_open(&o, path, err, errsz);
    if (!rc && (rc = ah_json_dump(&o, j, err, errsz))) ah_out_abort(&o);
    if (!rc) rc = ah_out_commit(&o, err, errsz);
    json_decref(j);
    return rc;
}

static ah_status write_timeseries(const char *path, const ah_report_run *run, char *err,
                                  size_t errsz)
{
    ah_out o;
    ah_ts_writer w;
    ah_status rc = ah_out_open(&o, path, err, errsz);
    if (rc) return rc;
    const ah_sim_signals *names =
        run->signal_names && run->signal_names->n > 0 && run->signals ? run->signal_names : NULL;
    if ((rc = ah_timeseries_begin_signals(&w, o.f, names, err, errsz))) {
        ah_out_abort(&o);
        return rc;
    }
    ah_sim_signals sig;
    if (names) sig = *names;
    for (size_t i = 0; i < run->n_rows; i++) {
        ah_sim_row r = run->rows[i];
        r.signals = NULL;
        if (names) { /* the kept values beside the row */
            memcpy(sig.value, run->signals + i * AH_SIM_MAX_SIGNALS, sizeof sig.value);
            r.signals = &sig;
        }
        if (ah_timeseries_row(&w, &r)) {
            ah_out_abort(&o);
            return ah_errf(AH_ERR_IO, err, errsz, "cannot write %s: %s.", path, strerror(w.err_no));
        }
    }
    return ah_out_commit(&o, err, errsz);
}

/* ---- the whole report ------------------------------------------------------------------- */

ah_status ah_report_write(const char *dir, const ah_report_run *runs, size_t n_runs,
                          const ah_report_provenance *prov, char *err, size_t errsz)
{
    if (n_runs < 1 || n_runs > AH_REPORT_MAX_RUNS)
        return ah_errf(AH_ERR_RANGE, err, errsz, "a report shows 1 to %d runs, not %zu.",
                       AH_REPORT_MAX_RUNS, n_runs);
    for (size_t k = 0; k < n_runs; k++)
        if (runs[k].n_rows < 2)
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "%s: the run has %zu time steps; a report needs at least 2.",
                           runs[k].name, runs[k].n_rows);
    if (!ah_report_available())
        return ah_errf(AH_ERR_IO, err, errsz, "this airhybrid was built without PLplot.");
    char path[PATH_MAX_], name[FILE_NAME];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    ah_status rc = write_summary(path, runs, n_runs, prov, err, errsz);
    for (size_t k = 0; k < n_runs && !rc; k++) {
        if (runs[k].timeseries_streamed) continue;
        ah_report_file_name(name, sizeof name, runs, n_runs, k, "timeseries", "csv");
        snprintf(path, sizeof path, "%s/%s", dir, name);
        rc = write_timeseries(path, &runs[k], err, errsz);
    }
    ah_report_fig figs[AH_REPORT_MAX_FIGURES];
    size_t nf = ah_report_figures(runs, n_runs, figs);
    if (!rc) rc = ah_report_draw_figures(dir, runs, n_runs, figs, nf, err, errsz);
    if (!rc) rc = ah_report_write_html(dir, runs, n_runs, figs, nf, prov, err, errsz);
    return rc;
}

/* ---- building beside, swapping in ------------------------------------------------------- */

/* A name a report may hold: what ah_report_files lists, for any runs. */
static int report_like(const char *name)
{
    size_t n = strlen(name);
    return strcmp(name, "report.html") == 0 || strcmp(name, "summary.json") == 0 ||
           (n > 4 && (strcmp(name + n - 4, ".csv") == 0 || strcmp(name + n - 4, ".svg") == 0 ||
                      strcmp(name + n - 4, ".png") == 0));
}

/* 0 when dir holds only regular files a report holds (or nothing); else -1 with the first
 * entry that is not in *bad. */
static int only_report_files(const char *dir, char *bad, size_t badsz)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    struct dirent *e;
    int ok = 0;
    while (!ok && (e = readdir(d))) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        char p[PATH_MAX_];
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        struct stat st;
        if (lstat(p, &st) != 0 || !S_ISREG(st.st_mode) || !report_like(e->d_name)) {
            snprintf(bad, badsz, "%s", e->d_name);
            ok = -1;
        }
    }
    closedir(d);
    return ok;
}

/* Removes a directory of regular files (a report, old or unfinished). */
static void remove_report_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        while ((e = readdir(d))) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
            char p[PATH_MAX_];
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            unlink(p);
        }
        closedir(d);
    }
    rmdir(dir);
}

/* mkdir -p of every ancestor of path (not path itself). */
static ah_status make_parents(const char *dir, char *err, size_t errsz)
{
    char path[PATH_MAX_];
    snprintf(path, sizeof path, "%s", dir);
    for (char *s = path + 1; *s; s++) {
        if (*s != '/') continue;
        *s = '\0';
        if (mkdir(path, 0777) != 0 && errno != EEXIST) {
            int e = errno;
            return ah_errf(AH_ERR_IO, err, errsz, "cannot create the report directory %s: %s: %s.",
                           dir, path, strerror(e));
        }
        *s = '/';
    }
    return AH_OK;
}

ah_status ah_report_begin(ah_report_dest *d, const char *dir, char *err, size_t errsz)
{
    memset(d, 0, sizeof *d);
    if (!dir || !*dir) return ah_errf(AH_ERR_IO, err, errsz, "the report directory is empty.");
    if (strlen(dir) > PATH_MAX_ - 256)
        return ah_errf(AH_ERR_IO, err, errsz, "the report directory name is too long.");
    if (strstr(dir, "%n")) /* PLplot reads it as a family-member placeholder */
        return ah_errf(AH_ERR_IO, err, errsz,
                       "the report directory %s contains \"%%n\", which PLplot rewrites.", dir);
    if (!ah_report_available())
        return ah_errf(AH_ERR_IO, err, errsz,
                       "this airhybrid was built without PLplot (AH_PLOT=OFF), so it cannot "
                       "draw the report's figures.");
    /* the directory as a rename target: no trailing slashes, not "." or ".." */
    char clean[PATH_MAX_];
    snprintf(clean, sizeof clean, "%s", dir);
    size_t n = strlen(clean);
    while (n > 1 && clean[n - 1] == '/') clean[--n] = '\0';
    const char *last = strrchr(clean, '/');
    last = last ? last + 1 : clean;
    if (strcmp(last, ".") == 0 || strcmp(last, "..") == 0 || strcmp(clean, "/") == 0)
        return ah_errf(AH_ERR_IO, err, errsz,
                       "the report directory %s cannot be replaced as a whole; name a directory "
                       "of its own (e.g. %s/report).",
                       dir, dir);
    ah_status rc = make_parents(clean, err, errsz);
    if (rc) return rc;
    struct stat st;
    if (lstat(clean, &st) == 0) {
        if (S_ISLNK(st.st_mode))
            return ah_errf(AH_ERR_IO, err, errsz,
                           "the report directory %s is a symbolic link; name the directory itself.",
                           dir);
        if (!S_ISDIR(st.st_mode))
            return ah_errf(AH_ERR_IO, err, errsz,
                           "the report directory %s exists and is not a directory.", dir);
        char bad[256];
        if (only_report_files(clean, bad, sizeof bad) != 0)
            return ah_errf(AH_ERR_IO, err, errsz,
                           "the report directory %s holds '%s', which is not a report's file; a "
                           "report replaces its whole directory, so name an empty or new one.",
                           dir, bad);
    }
    d->dir = strdup(clean);
    d->tmp = malloc(strlen(clean) + sizeof ".tmpXXXXXX");
    if (!d->dir || !d->tmp) {
        ah_report_abort(d);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory.");
    }
    sprintf(d->tmp, "%s.tmpXXXXXX", clean);
    if (!mkdtemp(d->tmp)) {
        int e = errno;
        free(d->tmp);
        d->tmp = NULL;
        ah_report_abort(d);
        return ah_errf(AH_ERR_IO, err, errsz, "cannot create the report directory %s: %s.", dir,
                       strerror(e));
    }
    /* a report directory gets an ordinary directory's mode, not mkdtemp's 0700 */
    mode_t mask = umask(0);
    umask(mask);
    chmod(d->tmp, 0777 & ~mask);
    int s = ah_out_register_temp(d->tmp, 1);
    if (s >= 0) d->slots[d->n_slots++] = s;
    return AH_OK;
}

void ah_report_track(ah_report_dest *d, const ah_report_run *runs, size_t n_runs)
{
    if (!d->tmp) return;
    for (const char *const *f = ah_report_files(runs, n_runs); *f; f++) {
        if (d->n_slots >= sizeof d->slots / sizeof d->slots[0]) break;
        char p[PATH_MAX_];
        snprintf(p, sizeof p, "%s/%s", d->tmp, *f);
        int s = ah_out_register_temp(p, 0);
        if (s >= 0) d->slots[d->n_slots++] = s;
    }
}

static void untrack(ah_report_dest *d)
{
    for (size_t i = 0; i < d->n_slots; i++)
        ah_out_unregister_temp(d->slots[i]);
    d->n_slots = 0;
}

ah_status ah_report_commit(ah_report_dest *d, char *err, size_t errsz)
{
    if (!d->tmp) return ah_errf(AH_ERR_IO, err, errsz, "no report is being built.");
    /* a new directory: one rename; an existing one: exchanged in one step, then the old
     * report (now at the temporary's name) is removed */
    if (rename(d->tmp, d->dir) == 0) {
        untrack(d);
        free(d->tmp);
        d->tmp = NULL;
        return AH_OK;
    }
    int e = errno;
    if (e == EEXIST || e == ENOTEMPTY) {
        char bad[256];
        if (only_report_files(d->dir, bad, sizeof bad) != 0) {
            ah_report_abort(d);
            return ah_errf(AH_ERR_IO, err, errsz,
                           "the report directory %s now holds '%s', which is not a report's "
                           "file; not replaced.",
                           d->dir, bad);
        }
        if (renameat2(AT_FDCWD, d->tmp, AT_FDCWD, d->dir, RENAME_EXCHANGE) == 0) {
            remove_report_dir(d->tmp);
            untrack(d);
            free(d->tmp);
            d->tmp = NULL;
            return AH_OK;
        }
        e = errno;
        if (e == ENOSYS || e == EINVAL) {
            /* a filesystem without the exchange: the old report goes aside first, so for a
             * moment there is none (never a mix) */
            char *old = malloc(strlen(d->dir) + sizeof ".oldXXXXXX");
            if (old) {
                sprintf(old, "%s.oldXXXXXX", d->dir);
                if (mkdtemp(old) && rename(d->dir, old) == 0) {
                    if (rename(d->tmp, d->dir) == 0) {
                        remove_report_dir(old);
                        free(old);
                        untrack(d);
                        free(d->tmp);
                        d->tmp = NULL;
                        return AH_OK;
                    }
                    e = errno;
                    rename(old, d->dir); /* put the previous report back */
                } else {
                    e = errno;
                    rmdir(old);
                }
                free(old);
            }
        }
    }
    ah_report_abort(d);
    return ah_errf(AH_ERR_IO, err, errsz, "cannot put the report into %s: %s.", d->dir,
                   strerror(e));
}

void ah_report_abort(ah_report_dest *d)
{
    if (d->tmp) remove_report_dir(d->tmp);
    untrack(d);
    free(d->tmp);
    free(d->dir);
    memset(d, 0, sizeof *d);
}

ah_status ah_report_prepare_dir(const char *dir, char *err, size_t errsz)
{
    ah_report_dest d;
    ah_status rc = ah_report_begin(&d, dir, err, errsz);
    ah_report_abort(&d);
    return rc;
}

ah_status ah_report_write_atomic(const char *dir, const ah_report_run *runs, size_t n_runs,
                                 const ah_report_provenance *prov, char *err, size_t errsz)
{
    ah_report_dest d;
    ah_status rc = ah_report_begin(&d, dir, err, errsz);
    if (rc) return rc;
    ah_report_track(&d, runs, n_runs);
    rc = ah_report_write(d.tmp, runs, n_runs, prov, err, errsz);
    if (!rc) rc = ah_report_commit(&d, err, errsz);
    ah_report_abort(&d);
    return rc;
}
