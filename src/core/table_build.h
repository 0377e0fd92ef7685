/* table_build.h — private to the table's two build files: the traced node
 * and the builder that table_build.c (the sky's swept angle, refinement)
 * and table_disk.c (the disk's v(beta, psi)) share, and the two rules both
 * fit with: the stencil and the polynomial through it. Owns no state.
 */
#ifndef SR_TABLE_BUILD_H
#define SR_TABLE_BUILD_H

#include "table_impl.h"

typedef struct disk_curve disk_curve; /* a traced ray's v(psi), cell by cell (table_disk.c) */

/* A traced ray at abscissa u: a node, or an interval's check ray. */
typedef struct {
    double u, swept, delta;
    sr_ray_status status;
    sr_ray_reason reason;
    long steps;
    double error_estimate; /* sr_ray_result's: against the closed form (rad) */
    double beta, b;
    disk_curve *curve; /* spec.disk: its v(psi); owned by the builder's arena */
} node;

/* Every curve a build made, freed together at its end (a merged halving
 * drops check rays that other copies no longer point to). */
typedef struct {
    disk_curve *head;
} curve_arena;

/* Which side of the shadow's edge a build traces: escaped rays at
 * beta = beta_c + 2 atan(e^u), or (the disk only) captured ones at
 * beta = beta_c - 2 atan(e^u). */
typedef enum { SIDE_ESCAPE = 1, SIDE_CAPTURE = -1 } table_side;

typedef struct {
    sr_integration in;
    double rg, r0, R, beta_c;
    sr_table *t; /* sin_bc, cos_bc for edge_tangent */
    table_side side;
    int disk;
    double disk_inner, disk_outer;
    curve_arena *arena;
} builder;

/* The nodes interval i is fitted through (ascending into idx; returns how
 * many), within the run [lo, hi]; usable (NULL: every node) may refuse a
 * node (the disk: one without data on a cell). */
int pick_stencil(const node *nd, long lo, long hi, long i, long idx[STENCIL], int (*usable)(const node *, void *),
                 void *ctx);
/* Monomial coefficients of the polynomial through (x[k], y[k]), k < m. */
void fit_polynomial(const double *x, const double *y, int m, double c[STENCIL]);
/* The accuracy bar's unit at delta: max(1, 1e-5 / |delta|). */
double bar_weight(double delta);

/* ---- table_disk.c ---- */

/* The disk's tolerance is the table's times this: the disk's bar (1e-7 of
 * a crossing's radius, relative) over the sky's (1e-8 rad). */
#define DISK_TOLERANCE_SCALE 10.0

/* The curve of a traced ray from its states (psi[k], r[k], k < n, psi
 * increasing) and its result; it goes into b->arena. NULL: no curve (out of
 * memory, or b = 0: the ray sweeps nothing). */
disk_curve *disk_curve_new(const builder *b, const node *nd, const sr_ray_result *res, const double *psi,
                           const double *r, long n);
void disk_arena_free(curve_arena *a);
/* Where the curve's ray ends (its swept angle, or where it fell below the photon sphere); 0 for NULL. */
double disk_curve_end(const disk_curve *c);
/* The last error an interval measured and what it depended on (its cells'
 * kinds and stencils, its check ray): a refinement round that changed
 * none of it need not measure again. */
typedef struct {
    int valid;
    uint64_t key;
    double err;
} disk_error_memo;

/* The disk's error on interval i of the run [lo, hi] (nodes i and i + 1,
 * check ray mid), in the table tolerance's unit; -1 if nothing was checked.
 * memo (NULL: none) remembers it across rounds. */
double disk_interval_error(const builder *b, const node *nd, long lo, long hi, long i, const node *mid,
                           disk_error_memo *memo);
/* The final cells and patches of interval i into t (its span into *span). */
sr_status disk_interval_finish(const builder *b, const node *nd, long lo, long hi, long i, const node *mid,
                               sr_table *t, disk_span *span);

#endif
