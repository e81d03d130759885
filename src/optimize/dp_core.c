/* dp_core.c — Bellman's backward recursion on a state grid with boundary lines (dp_core.h). */
#include "dp_core.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* Bisection steps for a feasible edge: the edge is then known to 2^-24 of a grid cell, far
 * below the interpolation error of the cell itself. */
#define EDGE_STEPS 24

static double node_x(const ah_dp_problem *pb, int d, int i)
{
    if (pb->levels[d] < 2) return pb->lo[d];
    return pb->lo[d] + (pb->hi[d] - pb->lo[d]) * (double)i / (double)(pb->levels[d] - 1);
}

static double spacing(const ah_dp_problem *pb, int d)
{
    return pb->levels[d] < 2 ? 0.0 : (pb->hi[d] - pb->lo[d]) / (double)(pb->levels[d] - 1);
}

/* The end cost: zero inside the allowed final range, infeasible outside. */
static double end_cost(const ah_dp_problem *pb, double x0)
{
    if (pb->dims == 0) return 0.0;
    return x0 >= pb->end_lo && x0 <= pb->end_hi ? 0.0 : AH_DP_INF;
}

/* J(k, x0) along row j of the second variable, the feasible edges honoured. */
static double row_value(const ah_dp_table *tab, int k, int j, double x0)
{
    const ah_dp_problem *pb = tab->pb;
    if (k == pb->n_stages) return end_cost(pb, x0 > pb->hi[0] ? pb->hi[0] : x0);
    int L = pb->levels[0];
    const double *J = tab->J + (size_t)k * (size_t)tab->n_nodes + (size_t)j * (size_t)L;
    size_t e = (size_t)k * (size_t)tab->rows + (size_t)j;
    double bl = tab->blo[e], bh = tab->bhi[e];
    double tol = 1e-9 * (pb->hi[0] - pb->lo[0]);
    if (x0 > pb->hi[0]) x0 = pb->hi[0];
    if (!(bl <= bh) || x0 < bl - tol || x0 > bh + tol) return AH_DP_INF;
    if (x0 < bl) x0 = bl;
    if (x0 > bh) x0 = bh;
    double dx = spacing(pb, 0);
    int i = (int)floor((x0 - pb->lo[0]) / dx);
    if (i < 0) i = 0;
    if (i > L - 2) i = L - 2;
    double xa = node_x(pb, 0, i), xb = node_x(pb, 0, i + 1), Ja = J[i], Jb = J[i + 1];
    if (xa < bl) {
        xa = bl;
        Ja = tab->Jlo[e];
    }
    if (xb > bh) {
        xb = bh;
        Jb = tab->Jhi[e];
    }
    if (!(xb > xa)) return Ja < Jb ? Ja : Jb;
    double w = (x0 - xa) / (xb - xa);
    if (!AH_DP_FEASIBLE(Ja) || !AH_DP_FEASIBLE(Jb)) {
        /* an infeasible node inside the edges (a hole in the feasible set): only the exact
         * node itself may be used */
        if (w <= 0.0) return Ja;
        if (w >= 1.0) return Jb;
        return AH_DP_INF;
    }
    return Ja + w * (Jb - Ja);
}

double ah_dp_cost_to_go(const ah_dp_table *tab, int k, const double x[2])
{
    const ah_dp_problem *pb = tab->pb;
    if (pb->dims == 0) return k == pb->n_stages ? 0.0 : tab->J[k];
    if (x[0] < pb->lo[0] - 1e-9 * (pb->hi[0] - pb->lo[0]) || !isfinite(x[0])) return AH_DP_INF;
    if (pb->dims == 1) return row_value(tab, k, 0, x[0]);
    double y = x[1];
    if (!isfinite(y)) return AH_DP_INF;
    if (y < pb->lo[1]) y = pb->lo[1];
    if (y > pb->hi[1]) y = pb->hi[1];
    double dy = spacing(pb, 1);
    int j = (int)floor((y - pb->lo[1]) / dy);
    if (j < 0) j = 0;
    if (j > pb->levels[1] - 2) j = pb->levels[1] - 2;
    double w = (y - node_x(pb, 1, j)) / dy;
    if (w <= 0.0) return row_value(tab, k, j, x[0]);
    if (w >= 1.0) return row_value(tab, k, j + 1, x[0]);
    double a = row_value(tab, k, j, x[0]), b = row_value(tab, k, j + 1, x[0]);
    if (!AH_DP_FEASIBLE(a) || !AH_DP_FEASIBLE(b)) return AH_DP_INF;
    return (1.0 - w) * a + w * b;
}

int ah_dp_best(const ah_dp_table *tab, int k, const double x[2], double *total, ah_dp_move *mv)
{
    const ah_dp_problem *pb = tab->pb;
    int best = -1;
    double bt = AH_DP_INF;
    for (int u = 0; u < pb->n_controls; u++) {
        ah_dp_move m;
        if (!pb->step(pb->model, k, u, x, &m)) continue;
        double c = m.cost + ah_dp_cost_to_go(tab, k + 1, m.x);
        if (c < bt) { /* strict: ties go to the lowest control, for any thread count */
            bt = c;
            best = u;
            if (mv) *mv = m;
        }
    }
    *total = bt;
    return best;
}

/* One edge of a row's feasible band (row_edges): dir -1 the lower, +1 the upper.  node is
 * the row's feasible node nearest that edge (first or last), or -1 when none is and the
 * band lies inside a cell about seed (Jseed its cost); the edge is bisected between an
 * infeasible point and the feasible one next to it, x[1] the row's temperature. */
static void band_edge(ah_dp_table *tab, int k, double *x, const double *J, int node, int dir,
                      double seed, double Jseed, double *edge, double *Jedge)
{
    const ah_dp_problem *pb = tab->pb;
    int L = pb->levels[0];
    double a, b, Jb, tot;
    if (node == (dir < 0 ? 0 : L - 1)) { /* the grid's end node is feasible */
        *edge = node_x(pb, 0, node);
        *Jedge = J[node];
        return;
    }
    if (node >= 0) {
        a = node_x(pb, 0, node + dir);
        b = node_x(pb, 0, node);
        Jb = J[node];
    } else {
        a = dir < 0 ? seed - spacing(pb, 0) : seed + spacing(pb, 0);
        if (dir < 0 && a < pb->lo[0]) a = pb->lo[0];
        if (dir > 0 && a > pb->hi[0]) a = pb->hi[0];
        b = seed;
        Jb = Jseed;
        x[0] = a;
        ah_dp_best(tab, k, x, &tot, NULL);
        if (AH_DP_FEASIBLE(tot)) b = a, Jb = tot;
    }
    for (int it = 0; it < EDGE_STEPS && (dir < 0 ? b > a : a > b); it++) {
        x[0] = 0.5 * (a + b);
        ah_dp_best(tab, k, x, &tot, NULL);
        if (AH_DP_FEASIBLE(tot)) b = x[0], Jb = tot;
        else a = x[0];
    }
    *edge = b;
    *Jedge = Jb;
}

/* The feasible edges of row j at stage k, from its nodes (already computed) and, where no
 * node is feasible, from the feasible band of stage k + 1 (a band narrower than a cell, as
 * the fixed end's). */
static void row_edges(ah_dp_table *tab, int k, int j)
{
    const ah_dp_problem *pb = tab->pb;
    int L = pb->levels[0];
    double *J = tab->J + (size_t)k * (size_t)tab->n_nodes + (size_t)j * (size_t)L;
    size_t e = (size_t)k * (size_t)tab->rows + (size_t)j;
    double x[2] = {0.0, node_x(pb, 1, j)};
    double tot;
    int first = -1, last = -1;
    for (int i = 0; i < L; i++)
        if (AH_DP_FEASIBLE(J[i])) {
            if (first < 0) first = i;
            last = i;
        }
    double seed = NAN, Jseed = AH_DP_INF;
    if (first < 0) {
        /* no feasible node: look for the band inside a cell, seeded by the next stage's */
        double cand[3];
        int nc = 0;
        if (k + 1 == pb->n_stages) {
            cand[nc++] = 0.5 * (pb->end_lo + (pb->end_hi < pb->hi[0] ? pb->end_hi : pb->hi[0]));
            cand[nc++] = pb->end_lo;
        } else {
            size_t e1 = (size_t)(k + 1) * (size_t)tab->rows + (size_t)j;
            if (tab->blo[e1] <= tab->bhi[e1]) {
                cand[nc++] = 0.5 * (tab->blo[e1] + tab->bhi[e1]);
                cand[nc++] = tab->blo[e1];
                cand[nc++] = tab->bhi[e1];
            }
        }
        for (int c = 0; c < nc && !isfinite(seed); c++) {
            x[0] = cand[c];
            if (x[0] < pb->lo[0] || x[0] > pb->hi[0]) continue;
            ah_dp_best(tab, k, x, &tot, NULL);
            if (AH_DP_FEASIBLE(tot)) {
                seed = x[0];
                Jseed = tot;
            }
        }
        if (!isfinite(seed)) {
            tab->blo[e] = INFINITY; /* the whole row is infeasible */
            tab->bhi[e] = -INFINITY;
            tab->Jlo[e] = tab->Jhi[e] = AH_DP_INF;
            return;
        }
    }
    band_edge(tab, k, x, J, first, -1, seed, Jseed, &tab->blo[e], &tab->Jlo[e]);
    band_edge(tab, k, x, J, last, +1, seed, Jseed, &tab->bhi[e], &tab->Jhi[e]);
}

typedef struct {
    ah_dp_table *tab;
    pthread_barrier_t *bar;
    int tid, nthreads;
} worker;

/* The nodes of stage k that belong to thread tid. */
static void stage_nodes(ah_dp_table *tab, int k, int tid, int nthreads)
{
    const ah_dp_problem *pb = tab->pb;
    double *J = tab->J + (size_t)k * (size_t)tab->n_nodes;
    int L = pb->levels[0];
    for (int n = tid; n < tab->n_nodes; n += nthreads) {
        double x[2] = {0.0, 0.0};
        if (pb->dims >= 1) x[0] = node_x(pb, 0, n % L);
        if (pb->dims == 2) x[1] = node_x(pb, 1, n / L);
        double tot;
        ah_dp_best(tab, k, x, &tot, NULL);
        J[n] = tot;
    }
}

static void stage_edges(ah_dp_table *tab, int k)
{
    if (tab->pb->dims == 0) return;
    for (int j = 0; j < tab->rows; j++) row_edges(tab, k, j);
}

static void *work(void *arg)
{
    worker *w = arg;
    for (int k = w->tab->pb->n_stages - 1; k >= 0; k--) {
        stage_nodes(w->tab, k, w->tid, w->nthreads);
        pthread_barrier_wait(w->bar);
        if (w->tid == 0) stage_edges(w->tab, k);
        pthread_barrier_wait(w->bar);
    }
    return NULL;
}

void ah_dp_table_free(ah_dp_table *tab)
{
    free(tab->J);
    free(tab->blo);
    free(tab->Jlo);
    free(tab->bhi);
    free(tab->Jhi);
    memset(tab, 0, sizeof *tab);
}

ah_status ah_dp_solve(const ah_dp_problem *pb, ah_dp_table *tab, char *err, size_t errsz)
{
    memset(tab, 0, sizeof *tab);
    if (pb->n_stages < 1 || pb->n_controls < 1 || pb->dims < 0 || pb->dims > 2 || !pb->step)
        return ah_errf(AH_ERR_RANGE, err, errsz,
                       "the DP problem is malformed (%d stages, %d controls, %d state variables)",
                       pb->n_stages, pb->n_controls, pb->dims);
    for (int d = 0; d < pb->dims; d++)
        if (pb->levels[d] < 2 || !(pb->hi[d] > pb->lo[d]))
            return ah_errf(AH_ERR_RANGE, err, errsz,
                           "the DP grid of state variable %d needs at least 2 levels over a "
                           "positive range (%d levels, %g to %g)",
                           d + 1, pb->levels[d], pb->lo[d], pb->hi[d]);
    if (pb->threads < 1 || pb->threads > AH_DP_THREADS_MAX)
        return ah_errf(AH_ERR_RANGE, err, errsz, "threads = %d is not allowed: 1 to %d",
                       pb->threads, AH_DP_THREADS_MAX);
    tab->pb = pb;
    tab->n_nodes = pb->dims == 0 ? 1 : pb->levels[0] * (pb->dims == 2 ? pb->levels[1] : 1);
    tab->rows = pb->dims == 2 ? pb->levels[1] : 1;
    size_t nn = (size_t)(pb->n_stages + 1) * (size_t)tab->n_nodes;
    size_t ne = (size_t)(pb->n_stages + 1) * (size_t)tab->rows;
    tab->J = malloc(nn * sizeof *tab->J);
    tab->blo = malloc(ne * sizeof(double));
    tab->Jlo = malloc(ne * sizeof(double));
    tab->bhi = malloc(ne * sizeof(double));
    tab->Jhi = malloc(ne * sizeof(double));
    if (!tab->J || !tab->blo || !tab->Jlo || !tab->bhi || !tab->Jhi) {
        ah_dp_table_free(tab);
        return ah_errf(AH_ERR_NOMEM, err, errsz,
                       "out of memory for the DP's cost-to-go (%zu values)", nn);
    }
    /* the end stage: its cost and its edges are exact */
    for (int n = 0; n < tab->n_nodes; n++) {
        double x0 = pb->dims ? node_x(pb, 0, n % pb->levels[0]) : 0.0;
        tab->J[(size_t)pb->n_stages * (size_t)tab->n_nodes + (size_t)n] = end_cost(pb, x0);
    }
    for (int j = 0; j < tab->rows; j++) {
        size_t e = (size_t)pb->n_stages * (size_t)tab->rows + (size_t)j;
        tab->blo[e] = pb->end_lo > pb->lo[0] ? pb->end_lo : pb->lo[0];
        tab->bhi[e] = pb->end_hi < pb->hi[0] ? pb->end_hi : pb->hi[0];
        tab->Jlo[e] = tab->Jhi[e] = 0.0;
    }
    int nt = pb->threads;
    if (nt > tab->n_nodes) nt = tab->n_nodes;
    if (nt <= 1) {
        for (int k = pb->n_stages - 1; k >= 0; k--) {
            stage_nodes(tab, k, 0, 1);
            stage_edges(tab, k);
        }
        return AH_OK;
    }
    pthread_barrier_t bar;
    if (pthread_barrier_init(&bar, NULL, (unsigned)nt)) {
        ah_dp_table_free(tab);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "could not set up %d DP threads", nt);
    }
    pthread_t th[AH_DP_THREADS_MAX];
    worker w[AH_DP_THREADS_MAX];
    int started = 1;
    for (int i = 0; i < nt; i++) w[i] = (worker){tab, &bar, i, nt};
    for (int i = 1; i < nt; i++) {
        if (pthread_create(&th[i], NULL, work, &w[i])) break;
        started++;
    }
    if (started < nt) {
        /* a thread could not start: the barrier would never open, so fall back to one thread
         * after stopping those that did (they wait at the first barrier) is not possible
         * portably; cancel them instead */
        for (int i = 1; i < started; i++) pthread_cancel(th[i]);
        for (int i = 1; i < started; i++) pthread_join(th[i], NULL);
        pthread_barrier_destroy(&bar);
        ah_dp_table_free(tab);
        return ah_errf(AH_ERR_NOMEM, err, errsz, "could not start %d DP threads (-j)", nt);
    }
    work(&w[0]);
    for (int i = 1; i < nt; i++) pthread_join(th[i], NULL);
    pthread_barrier_destroy(&bar);
    return AH_OK;
}
