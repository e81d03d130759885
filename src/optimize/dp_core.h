/* dp_core.h — deterministic dynamic programming over time stages and a one- or two-variable
 * state grid: Bellman's backward recursion (Bellman 1957) with the numerics of the generic
 * `dpm` function of Sundström & Guzzella (2009).
 *
 * The cost-to-go J(k, x) is kept at the nodes of a regular grid and interpolated linearly
 * between them (bilinearly in two variables).  Infeasible states and controls carry the
 * finite cost AH_DP_INF, so sums stay finite and comparisons stay exact.  Interpolating
 * between a feasible node and an infeasible one would price the feasible states of that cell
 * near AH_DP_INF; the boundary-line method avoids it: at every stage (and every row of the
 * second variable) the exact edges of the feasible set in the first variable, and the cost-to-go
 * on them, are found by bisection, and a cell cut by an edge is interpolated between the edge
 * and its feasible node.  The model is a callback; this module knows nothing of engines.
 */
#ifndef AH_DP_CORE_H
#define AH_DP_CORE_H

#include "status.h"

/* The cost of an infeasible state or control (J of fuel energy: no cycle comes near it).
 * Costs >= AH_DP_INF / 2 mean "infeasible". */
#define AH_DP_INF 1e15
#define AH_DP_FEASIBLE(j) ((j) < 0.5 * AH_DP_INF)

#define AH_DP_THREADS_MAX 64

/* One control applied for one stage from a state: its cost and the next state. */
typedef struct {
    double cost;
    double x[2];
} ah_dp_move;

/* Stage k (0-based), control u (0..n_controls-1), state x: returns 1 and fills *mv when the
 * control is feasible there, 0 when not.  Called from several threads at once: it may only
 * read the model. */
typedef int (*ah_dp_step_fn)(const void *model, int k, int u, const double x[2], ah_dp_move *mv);

typedef struct {
    int n_stages;          /* >= 1 */
    int n_controls;        /* >= 1 */
    int dims;              /* 0: no state (one node), 1 or 2 */
    int levels[2];         /* grid levels per variable (>= 2 for each variable used) */
    double lo[2], hi[2];   /* grid ranges; states above hi are priced as at hi (conservative
                              when the cost-to-go falls with the state), below lo infeasible */
    double end_lo, end_hi; /* allowed final x[0] (any for dims 0) */
    ah_dp_step_fn step;
    const void *model;
    int threads;           /* 1..AH_DP_THREADS_MAX */
} ah_dp_problem;

/* The solved cost-to-go. */
typedef struct {
    const ah_dp_problem *pb;
    int n_nodes;  /* levels[0] * levels[1] (1 without state) */
    int rows;     /* levels[1] (1 in one variable) */
    double *J;    /* (n_stages + 1) x n_nodes, node (i, j) at i + levels[0] j */
    double *blo, *Jlo, *bhi, *Jhi; /* (n_stages + 1) x rows: feasible edges in x[0] and J there */
} ah_dp_table;

/* The backward recursion.  AH_ERR_NOMEM or AH_ERR_RANGE (a bad problem, message names it). */
ah_status ah_dp_solve(const ah_dp_problem *pb, ah_dp_table *tab, char *err, size_t errsz);
void ah_dp_table_free(ah_dp_table *tab);

/* J(k, x) interpolated, boundary lines honoured (k = n_stages gives the end cost). */
double ah_dp_cost_to_go(const ah_dp_table *tab, int k, const double x[2]);

/* The best control at stage k from state x: argmin over u of cost + J(k + 1, next).  Returns
 * the control (-1 when none is feasible) and its total in *total (AH_DP_INF when none). */
int ah_dp_best(const ah_dp_table *tab, int k, const double x[2], double *total, ah_dp_move *mv);

#endif
