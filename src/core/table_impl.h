/* table_impl.h — private to the deflection table's three files: the
 * table's layout (its intervals, lookup cells and cache links) and the two
 * formulas the build and the lookup both evaluate (the edge tangent, an
 * interval's polynomial), inline so the per-sample path stays one function.
 * table_build.c makes a table, table_lookup.c answers from it, table_cache.c
 * keeps it between renders. Owns no state; never allocates.
 */
#ifndef SR_TABLE_IMPL_H
#define SR_TABLE_IMPL_H

#include <stdint.h>

#include "lru.h"
#include "table.h"

/* Interpolation points per interval: a degree-7 polynomial through 8 nodes
 * around it (pick_stencil). Measured against `exact` (r = 20): uniform nodes
 * reach the double-precision floor at spacing 0.06 in u with 8 points, 0.03
 * with 6, while 4 points are still 2e-9 off at 0.016. */
#define STENCIL 8 /* poly_eval is written out for 8 */

/* One interval between two nodes, as the lookup reads it. */
typedef struct {
    double u0, inv_w;     /* the interval starts at u0 and is 1 / inv_w wide */
    double c[STENCIL];    /* swept = sum c[k] x^k, x = (u - u0) inv_w in [0, 1] */
    sr_ray_status status; /* escaped: c is valid; else the fate of the whole interval */
    sr_ray_reason reason;
} interval;

struct sr_table {
    sr_table_spec spec;
    int flat; /* rg = 0: straight lines, no intervals */
    double r0, sin_bc, cos_bc;
    double t_first;   /* tan(eps/2) of the first node; below it (either side of the edge) undecided */
    double t_decided; /* tan(eps/2) of the first node not undecided: the knife edge's half-width */
    double u_lo, inv_cell;
    long n_iv, n_cells;
    interval *iv;
    int32_t *cell; /* n_cells + 1 entries */
    sr_table_info info;
    /* cache bookkeeping, guarded by the cache's mutex (table_cache.c) */
    int refs, cached;
    lru_node lru; /* in the cache's list of held tables while cached */
};

static inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* The table's abscissa of a ray whose direction has radial part n_r and
 * perpendicular part n_perp: t = tan(eps/2), eps = beta - beta_c, from
 * sin eps and cos eps by the angle-difference formulas (no atan2; the
 * absolute rounding of n_r, n_perp is the same as in the tracer's b). */
static inline double edge_tangent(const sr_table *t, double n_r, double n_perp)
{
    double s = n_perp * t->cos_bc + n_r * t->sin_bc; /* sin eps (sin beta = n_perp, cos beta = -n_r) */
    double c = n_perp * t->sin_bc - n_r * t->cos_bc; /* cos eps */
    return s / (1.0 + c);
}

/* Estrin's scheme: three levels of independent multiply-adds instead of
 * Horner's chain of seven (the lookup's longest dependency). */
static inline double poly_eval(const interval *iv, double x)
{
    const double *c = iv->c, x2 = x * x, x4 = x2 * x2;
    double p01 = c[0] + c[1] * x, p23 = c[2] + c[3] * x, p45 = c[4] + c[5] * x, p67 = c[6] + c[7] * x;
    return (p01 + p23 * x2) + (p45 + p67 * x2) * x4;
}

#endif
