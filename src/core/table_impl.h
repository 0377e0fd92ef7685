/* table_impl.h — private to the deflection table's three files: the
 * table's layout (its intervals, lookup cells and cache links) and the two
 * formulas the build and the lookup both evaluate (the edge tangent, an
 * interval's polynomial), inline so the per-sample path stays one function.
 * table_build.c makes a table, table_lookup.c answers from it, table_cache.c
 * keeps it between renders. Owns no state; never allocates.
 */
#ifndef SR_TABLE_IMPL_H
#define SR_TABLE_IMPL_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "lru.h"
#include "table.h"

/* Interpolation points per interval: a degree-7 polynomial through 8 nodes
 * around it (pick_stencil). Measured against `exact` (r = 20): uniform nodes
 * reach the double-precision floor at spacing 0.06 in u with 8 points, 0.03
 * with 6, while 4 points are still 2e-9 off at 0.016. */
#define STENCIL 8 /* poly_eval is written out for 8 */

/* ------------------------------------------------------------ the disk
 * (table_disk.c builds it, table_lookup.c reads it; docs/table.md, "The
 * disk"). A ray's distance is kept as v = b / r, a function of the abscissa
 * and of the in-plane angle psi swept from the eye: smooth even for rays
 * through the hole or straight away from it (b -> 0), where r(psi) is not.
 * Psi is cut into cells: uniform cells DISK_H wide, and below DISK_H
 * geometric ones halving toward psi = 0 (rays with small b sweep little).
 * A patch is v over one cell and one interval: degree 7 in each argument. */
#define DISK_H (3.14159265358979323846 / 16)
#define DISK_GEOMETRIC 16 /* cell c in 1..16: [H 2^(c-17), H 2^(c-16)); cell 0: [0, H 2^-16) */
#define DISK_DEG 8        /* coefficients per argument */
/* A cell's slot: a patch index, or one of these. */
#define DISK_OUT (-1)   /* nothing of the disk there: no ray between the nodes comes near the annulus */
#define DISK_TRACE (-2) /* the nodes do not cover the cell: the ray is traced */

typedef struct {
    double c[DISK_DEG][DISK_DEG]; /* v = sum_p t^p sum_k c[p][k] X^k, X and t in [0, 1] */
    double u_lo, u_hi;            /* 1/r of the rays between the nodes lies within these (with a margin) */
} disk_patch;

/* One interval's cells: slots disk_slot[first .. first + n); beyond n nothing. */
typedef struct {
    int32_t first, n;
} disk_span;

/* The cell holding psi >= 0, and psi's place t in [0, 1) within it. */
static inline int disk_cell(double psi, double *t)
{
    if (!(psi > 0)) {
        *t = 0;
        return 0;
    }
    if (psi >= DISK_H) {
        double q = psi / DISK_H, n = floor(q);
        *t = q - n;
        return n < 1e8 ? DISK_GEOMETRIC + (int)n : INT32_MAX;
    }
    int e;
    double m = frexp(psi / DISK_H, &e); /* psi / H = m 2^e, m in [0.5, 1), e <= 0 */
    if (DISK_GEOMETRIC + e >= 1) {
        *t = 2.0 * m - 1.0;
        return DISK_GEOMETRIC + e;
    }
    *t = ldexp(psi / DISK_H, DISK_GEOMETRIC);
    return 0;
}

static inline void disk_cell_bounds(int c, double *lo, double *hi)
{
    if (c == 0) {
        *lo = 0;
        *hi = ldexp(DISK_H, -DISK_GEOMETRIC);
    } else if (c <= DISK_GEOMETRIC) {
        *lo = ldexp(DISK_H, c - DISK_GEOMETRIC - 1);
        *hi = ldexp(DISK_H, c - DISK_GEOMETRIC);
    } else {
        *lo = (c - DISK_GEOMETRIC) * DISK_H;
        *hi = *lo + DISK_H;
    }
}

/* Horner in t over all eight powers of X at once, two at a time in the
 * compiler's vector type (SSE2: every x86-64 has it; each lane's sums and
 * products are the scalar ones, so the bytes do not depend on the CPU),
 * then Estrin's scheme in X. */
typedef double disk_v2 __attribute__((vector_size(16), may_alias));

static inline double disk_patch_eval(const disk_patch *p, double X, double t)
{
    const disk_v2 tv = {t, t};
    const disk_v2 *r = (const disk_v2 *)p->c[DISK_DEG - 1]; /* rows are 16-byte aligned: 8 doubles each */
    disk_v2 q0 = r[0], q1 = r[1], q2 = r[2], q3 = r[3];
    for (int j = DISK_DEG - 2; j >= 0; j--) {
        r = (const disk_v2 *)p->c[j];
        q0 = q0 * tv + r[0];
        q1 = q1 * tv + r[1];
        q2 = q2 * tv + r[2];
        q3 = q3 * tv + r[3];
    }
    const double X2 = X * X, X4 = X2 * X2;
    return (q0[0] + q0[1] * X + (q1[0] + q1[1] * X) * X2) + (q2[0] + q2[1] * X + (q3[0] + q3[1] * X) * X2) * X4;
}

/* One interval between two nodes, as the lookup reads it. */
typedef struct {
    double u0, inv_w;     /* the interval starts at u0 and is 1 / inv_w wide */
    double c[STENCIL];    /* swept = sum c[k] x^k, x = (u - u0) inv_w in [0, 1] */
    sr_ray_status status; /* escaped: c is valid; else the fate of the whole interval */
    sr_ray_reason reason;
    double estimate; /* escaped: the error estimate (rad) of a ray looked up here (table_build.c) */
} interval;

struct sr_table {
    sr_table_spec spec;
    int flat; /* rg = 0: straight lines, no intervals */
    double r0, sin_bc, cos_bc;
    double lapse0;   /* sqrt(1 - rg / r0): b = r0 n_perp / lapse0 */
    uint64_t serial; /* sr_table_serial */
    double t_first;   /* tan(eps/2) of the first node; below it (either side of the edge) undecided */
    double t_decided; /* tan(eps/2) of the first node not undecided: the knife edge's half-width */
    /* what the table's inversion (sr_table_beta_for_swept) asks of every
     * star image, worked out once when the table is built: */
    double beta_c_of_lookups; /* atan2(sin_bc, cos_bc), the edge angle as the lookups recover it */
    double u_decided;         /* ln t_decided */
    long first_decided;       /* the first escaped interval starting at or past u_decided (n_iv: none) */
    double u_lo, inv_cell;
    long n_iv, n_cells;
    interval *iv;
    int32_t *cell; /* n_cells + 1 entries */
    sr_table_info info;
    /* the disk (spec.disk): per interval of iv its cells; the capture side
     * of the edge has intervals of its own, over u = ln tan((beta_c - beta)/2) */
    disk_span *disk_iv;
    long n_civ, n_ccells;
    double c_lo, c_inv_cell;
    interval *civ; /* status captured; c unused */
    int32_t *ccell;
    disk_span *disk_civ;
    double *c_end; /* per capture interval: the swept angle where its rays reach r = 1.5 rg (the larger end's) */
    int32_t *disk_slot;
    long n_slots;
    disk_patch *patch;
    long n_patches;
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
static inline void edge_tangent_parts(const sr_table *t, double n_r, double n_perp, double *num, double *den)
{
    *num = n_perp * t->cos_bc + n_r * t->sin_bc;       /* sin eps (sin beta = n_perp, cos beta = -n_r) */
    *den = 1.0 + (n_perp * t->sin_bc - n_r * t->cos_bc); /* 1 + cos eps */
}

static inline double edge_tangent(const sr_table *t, double n_r, double n_perp)
{
    double num, den;
    edge_tangent_parts(t, n_r, n_perp, &num, &den);
    return num / den;
}

/* Estrin's scheme: three levels of independent multiply-adds instead of
 * Horner's chain of seven (the lookup's longest dependency). */
static inline double poly_eval(const interval *iv, double x)
{
    const double *c = iv->c, x2 = x * x, x4 = x2 * x2;
    double p01 = c[0] + c[1] * x, p23 = c[2] + c[3] * x, p45 = c[4] + c[5] * x, p67 = c[6] + c[7] * x;
    return (p01 + p23 * x2) + (p45 + p67 * x2) * x4;
}

/* d(poly_eval)/dx: the polynomial's slope (per unit of x), Horner's. */
static inline double poly_slope(const interval *iv, double x)
{
    double d = 0;
    for (int k = STENCIL - 1; k >= 1; k--)
        d = d * x + k * iv->c[k];
    return d;
}

/* Fills the fields the inversion reads (beta_c_of_lookups, u_decided,
 * first_decided) once the intervals are in place (table_lookup.c). */
void sr_table_derive_inversion(sr_table *t);

#endif
