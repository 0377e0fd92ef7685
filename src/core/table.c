/* table.c — the deflection table and its cache.
 * Owns: swept(beta) for one static observer and a sky centred on the hole,
 * traced with the scene's own integrator (sr_trace_ray, one fixed plane) and
 * refined until the interpolation error measured at traced mid-points is
 * below the tolerance; the per-sample lookup (no allocation, no tracing); and
 * the cache that keeps tables between renders (one mutex, LRU, bounded).
 * Knows nothing of pixels or colours: render.c asks it about directions.
 */
#include <math.h>
#include <omp.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "table.h"

static const double PI = 3.14159265358979323846;

/* Interpolation points per interval: a degree-7 polynomial through 8 nodes
 * around it (pick_stencil). Measured against `exact` (r = 20): uniform nodes
 * reach the double-precision floor at spacing 0.06 in u with 8 points, 0.03
 * with 6, while 4 points are still 2e-9 off at 0.016. */
#define STENCIL 8 /* poly_eval is written out for 8 */
/* Initial node spacing in u = ln tan((beta - beta_c)/2). Near the edge
 * swept is -u + const + O(u e^u): almost a line, so this is already fine
 * there; refinement spends rays only where swept bends. */
#define START_SPACING 1.0
/* Refinement halves an interval at most this often (spacing 2^-12). */
#define MAX_DEPTH 12
/* Bounds one table's memory (about 100 bytes a node). */
#define MAX_NODES 65536
/* Lookup cells over u; each holds the first interval that reaches it. As
 * fine as the finest interval (a lookup is then one or two compares), but at
 * most CELLS_PER_INTERVAL per interval, so a deeply refined corner does not
 * cost the whole table (a binary search within the cell covers it). */
#define MAX_CELLS 65536
#define CELLS_PER_INTERVAL 16
/* The first node sits where |delta| = DELTA_FLOOR: below it no method in
 * double precision decides the fate (the tracer's own knife-edge floor). */
#define DELTA_FLOOR 1e-14
/* The accuracy bar's shape: errors count in units of max(1, BAR_DELTA/|delta|). */
#define BAR_DELTA 1e-5
/* Halving an interval cuts a degree-7 interpolation error by ~2^8 once the
 * spacing resolves the curve. Two halvings in a row that did not cut the
 * measured error by even NOISE_GAIN mean it measures the integrator's own
 * noise (a coarse tau), not interpolation: stop there. (One stall is not
 * enough: before the asymptotic regime a halving may gain only ~3x.) */
#define NOISE_GAIN 4.0
#define NOISE_STALLS 2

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
    /* cache bookkeeping, guarded by the cache's mutex */
    int refs, cached;
    struct sr_table *newer, *older;
};

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

double sr_critical_angle(double rg, double r0)
{
    if (!(rg > 0) || !(r0 > rg))
        return 0.0;
    double s = SR_CRITICAL_B * rg * sqrt(1.0 - rg / r0) / r0;
    if (s > 1.0)
        s = 1.0; /* r0 = 1.5 rg, up to rounding */
    return r0 >= SR_PHOTON_SPHERE * rg ? asin(s) : PI - asin(s);
}

void sr_table_spec_from_scene(const sr_scene *scene, sr_table_spec *spec)
{
    memset(spec, 0, sizeof *spec);
    spec->rg = scene->rg;
    spec->observer_r = scene->observer.r;
    spec->sky_radius = scene->sky.radius;
    spec->integrator = scene->integrator;
    spec->tolerance = scene->table_tolerance;
}

static int spec_equal(const sr_table_spec *a, const sr_table_spec *b)
{
    const sr_integration *x = &a->integrator, *y = &b->integrator;
    return a->rg == b->rg && a->observer_r == b->observer_r && a->sky_radius == b->sky_radius &&
           a->tolerance == b->tolerance && x->method == y->method && x->frame == y->frame &&
           x->step == y->step && x->tau == y->tau && x->tolerance == y->tolerance &&
           x->iteration_tolerance == y->iteration_tolerance && x->max_iterations == y->max_iterations &&
           x->max_steps == y->max_steps;
}

/* ------------------------------------------------------------ the lookup */

/* The table's abscissa of a ray whose direction has radial part n_r and
 * perpendicular part n_perp: t = tan(eps/2), eps = beta - beta_c, from
 * sin eps and cos eps by the angle-difference formulas (no atan2; the
 * absolute rounding of n_r, n_perp is the same as in the tracer's b). */
static double edge_tangent(const sr_table *t, double n_r, double n_perp)
{
    double s = n_perp * t->cos_bc + n_r * t->sin_bc; /* sin eps (sin beta = n_perp, cos beta = -n_r) */
    double c = n_perp * t->sin_bc - n_r * t->cos_bc; /* cos eps */
    return s / (1.0 + c);
}

static const interval *find_interval(const sr_table *t, double u)
{
    long k = (long)((u - t->u_lo) * t->inv_cell);
    if (!(k >= 0))
        k = 0;
    if (k >= t->n_cells)
        k = t->n_cells - 1;
    long lo = t->cell[k], hi = t->cell[k + 1];
    while (lo < hi) { /* the last interval starting at or below u */
        long mid = (lo + hi + 1) / 2;
        if (t->iv[mid].u0 <= u)
            lo = mid;
        else
            hi = mid - 1;
    }
    return &t->iv[lo];
}

/* Estrin's scheme: three levels of independent multiply-adds instead of
 * Horner's chain of seven (the lookup's longest dependency). */
static double poly_eval(const interval *iv, double x)
{
    const double *c = iv->c, x2 = x * x, x4 = x2 * x2;
    double p01 = c[0] + c[1] * x, p23 = c[2] + c[3] * x, p45 = c[4] + c[5] * x, p67 = c[6] + c[7] * x;
    return (p01 + p23 * x2) + (p45 + p67 * x2) * x4;
}

/* swept (and fate) as the table knows it at edge tangent tt. */
static sr_ray_status table_swept(const sr_table *t, double tt, double *swept, sr_ray_reason *reason)
{
    if (!(tt > -t->t_decided)) { /* the capture side of the edge (NaN: beta = 0 seen from r ~ rg) */
        *reason = SR_REASON_PHOTON_SPHERE;
        return SR_RAY_CAPTURED;
    }
    if (tt < t->t_first) {
        *reason = SR_REASON_KNIFE_EDGE;
        return SR_RAY_UNDECIDED;
    }
    double u = log(tt);
    const interval *iv = find_interval(t, u);
    if (iv->status != SR_RAY_ESCAPED) {
        *reason = iv->reason;
        return iv->status;
    }
    *swept = poly_eval(iv, (u - iv->u0) * iv->inv_w);
    *reason = isinf(t->spec.sky_radius) ? SR_REASON_TAIL : SR_REASON_SKY;
    return SR_RAY_ESCAPED;
}

/* sin and cos of a swept angle (swept angles stay below ~40 rad; beyond
 * 1e6, libm's): Cody-Waite reduction by pi/2 in two parts (fdlibm's
 * pio2_1, pio2_1t: exact to ~1e-25 here), then fdlibm's __kernel_sin and
 * __kernel_cos polynomials on |r| <= pi/4. Matches libm to 1.1e-16 over
 * [-50, 50] (measured on 2e7 points) in ~60% of its time: one sincos is a
 * sizeable share of a pixel. */
static void sincos_swept(double x, double *sin_x, double *cos_x)
{
    const double two_over_pi = 6.36619772367581382433e-01, shift = 6755399441055744.0; /* 1.5 * 2^52 */
    const double pio2_1 = 1.57079632673412561417e+00, pio2_1t = 6.07710050650619224932e-11;
    if (!(fabs(x) < 1e6)) { /* a broken table (a wild tau) can hold anything: leave it to libm */
        *sin_x = sin(x);
        *cos_x = cos(x);
        return;
    }
    double k = (x * two_over_pi + shift) - shift; /* round to the nearest quarter turn */
    double r = (x - k * pio2_1) - k * pio2_1t, z = r * r;
    double s = r + r * z *
                       (-1.66666666666666324348e-01 +
                        z * (8.33333333332248946124e-03 +
                             z * (-1.98412698298579493134e-04 +
                                  z * (2.75573137070700676789e-06 +
                                       z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
    double hz = 0.5 * z, w = 1.0 - hz;
    double c =
        w + (((1.0 - w) - hz) +
             z * z *
                 (4.16666666666666019037e-02 +
                  z * (-1.38888888888741095749e-03 +
                       z * (2.48015872894767294178e-05 +
                            z * (-2.75573143513906633035e-07 +
                                 z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))))));
    switch ((long)k & 3) {
    case 0: *sin_x = s, *cos_x = c; break;
    case 1: *sin_x = c, *cos_x = -s; break;
    case 2: *sin_x = -s, *cos_x = -c; break;
    default: *sin_x = -c, *cos_x = s; break;
    }
}

/* Straight lines (rg = 0): the sky point is where P + s d meets r = R. */
static double flat_swept(const sr_table *t, double n_r, double n_perp)
{
    double R = t->spec.sky_radius, r0 = t->r0;
    if (isinf(R))
        return atan2(n_perp, n_r);
    double s = -r0 * n_r + sqrt(R * R - r0 * r0 * n_perp * n_perp);
    return atan2(s * n_perp, r0 + s * n_r);
}

sr_ray_status sr_table_sample(const sr_table *t, const double e1[3], const double d[3], double sky[3],
                              double *swept, sr_ray_reason *reason)
{
    /* the ray's orbit plane, as the tracer builds it: e1, and e2 along d's
     * part perpendicular to e1 */
    double n_r = dot3(d, e1), e2[3];
    for (int i = 0; i < 3; i++)
        e2[i] = d[i] - n_r * e1[i];
    double n_perp = sqrt(dot3(e2, e2));
    sr_ray_status st;
    if (t->flat) {
        *swept = flat_swept(t, n_r, n_perp);
        *reason = isinf(t->spec.sky_radius) ? SR_REASON_TAIL : SR_REASON_SKY;
        st = SR_RAY_ESCAPED;
    } else {
        st = table_swept(t, edge_tangent(t, n_r, n_perp), swept, reason);
        if (st != SR_RAY_ESCAPED)
            return st;
    }
    /* rotate e1 by swept toward e2, within the ray's own plane */
    double c, s;
    sincos_swept(*swept, &s, &c);
    s = n_perp > 0 ? s / n_perp : 0.0;
    for (int i = 0; i < 3; i++)
        sky[i] = c * e1[i] + s * e2[i];
    return st;
}

/* The batched form of sr_table_sample, stage by stage over the batch: a
 * sample is one long chain of dependent steps (sqrt, divide, log, search,
 * polynomial, sincos, divide) that keeps the CPU waiting; run one stage for
 * many samples at once and their chains overlap. Same results, bit for bit. */
void sr_table_sample_batch(const sr_table *t, const double e1[3], int n, const double (*d)[3],
                           double (*sky)[3], double *swept, sr_ray_status *status)
{
    double n_r[SR_TABLE_BATCH], n_perp[SR_TABLE_BATCH], e2[SR_TABLE_BATCH][3], u[SR_TABLE_BATCH];
    for (int k = 0; k < n; k++) {
        n_r[k] = dot3(d[k], e1);
        for (int i = 0; i < 3; i++)
            e2[k][i] = d[k][i] - n_r[k] * e1[i];
        n_perp[k] = dot3(e2[k], e2[k]);
    }
    for (int k = 0; k < n; k++)
        n_perp[k] = sqrt(n_perp[k]);
    if (t->flat) {
        for (int k = 0; k < n; k++) {
            swept[k] = flat_swept(t, n_r[k], n_perp[k]);
            status[k] = SR_RAY_ESCAPED;
        }
    } else {
        for (int k = 0; k < n; k++) {
            double tt = edge_tangent(t, n_r[k], n_perp[k]);
            status[k] = !(tt > -t->t_decided) ? SR_RAY_CAPTURED
                        : tt < t->t_first     ? SR_RAY_UNDECIDED
                                              : SR_RAY_ESCAPED;
            u[k] = tt;
        }
        for (int k = 0; k < n; k++)
            if (status[k] == SR_RAY_ESCAPED)
                u[k] = log(u[k]);
        for (int k = 0; k < n; k++)
            if (status[k] == SR_RAY_ESCAPED) {
                const interval *iv = find_interval(t, u[k]);
                status[k] = iv->status;
                if (iv->status == SR_RAY_ESCAPED)
                    swept[k] = poly_eval(iv, (u[k] - iv->u0) * iv->inv_w);
            }
    }
    for (int k = 0; k < n; k++)
        if (status[k] != SR_RAY_ESCAPED) {
            swept[k] = 0; /* defined, though nothing reads it */
        } else {
            double c, s;
            sincos_swept(swept[k], &s, &c);
            s = n_perp[k] > 0 ? s / n_perp[k] : 0.0;
            for (int i = 0; i < 3; i++)
                sky[k][i] = c * e1[i] + s * e2[k][i];
        }
}

void sr_table_ray(const sr_table *t, const double position[3], const double direction[3], sr_ray_result *out)
{
    memset(out, 0, sizeof *out);
    double r0 = sqrt(dot3(position, position)), dn = sqrt(dot3(direction, direction));
    double e1[3], d[3];
    for (int i = 0; i < 3; i++) {
        e1[i] = position[i] / r0;
        d[i] = direction[i] / dn;
    }
    double n_r = dot3(d, e1), e2[3];
    for (int i = 0; i < 3; i++)
        e2[i] = d[i] - n_r * e1[i];
    const double rg = t->spec.rg;
    out->b = r0 * sqrt(dot3(e2, e2)) / sqrt(1.0 - rg / r0);
    out->delta = rg > 0 ? out->b / (SR_CRITICAL_B * rg) - 1.0 : NAN;
    out->h_max = out->h_final = out->r_min = NAN;
    out->swept = NAN;
    out->sky[0] = out->sky[1] = out->sky[2] = NAN;
    out->status = sr_table_sample(t, e1, d, out->sky, &out->swept, &out->reason);
    if (out->status != SR_RAY_ESCAPED)
        out->sky[0] = out->sky[1] = out->sky[2] = NAN;
}

void sr_table_get_info(const sr_table *t, sr_table_info *info)
{
    *info = t->info;
}

const sr_table_spec *sr_table_get_spec(const sr_table *t)
{
    return &t->spec;
}

/* ------------------------------------------------------------ the build */

typedef struct {
    double u, swept, delta;
    sr_ray_status status;
    sr_ray_reason reason;
    long steps;
} node;

/* An interval between nodes i and i + 1 while the table is being refined. */
typedef struct {
    node mid; /* the check ray at its middle */
    int has_mid;
    int depth;         /* halvings from the start grid */
    int stopped;       /* for good: an undone halving, an unverifiable check ray (-1, -2: marks) */
    int parent_stalls; /* halvings in a row, up to the parent, that gained < NOISE_GAIN */
    int stalls;        /* the same including this interval's own halving (recomputed each round) */
    int side;          /* 1, 2: the left, right half of a split (0: from the start grid) */
    double parent_err; /* the error measured on the interval this one halves; <0: none */
    double err;        /* measured at mid, in the bar's unit; <0: not verified */
    interval fit;
} work_interval;

typedef struct {
    sr_integration in;
    double rg, r0, R, beta_c;
    sr_table *t; /* sin_bc, cos_bc for edge_tangent */
} builder;

/* Traces the node at target abscissa u: the ray from (r0, 0, 0) at angle
 * beta = beta_c + 2 atan(e^u) from the direction to the hole, in the z = 0
 * plane. Its abscissa is then recomputed from the direction as the tracer
 * sees it (normalised), so a pixel with the same direction finds the same u. */
static void trace_node(const builder *b, double u, node *out)
{
    double beta = b->beta_c + 2.0 * atan(exp(u));
    if (beta > PI)
        beta = PI;
    sr_ray_setup setup = {
        .rg = b->rg, .position = {b->r0, 0, 0}, .direction = {-cos(beta), sin(beta), 0}, .sky_radius = b->R};
    double dn = sqrt(dot3(setup.direction, setup.direction));
    double n_r = setup.direction[0] / dn, n_perp = fabs(setup.direction[1] / dn);
    out->u = log(edge_tangent(b->t, n_r, n_perp));
    sr_ray_result res;
    if (sr_trace_ray(&b->in, &setup, &res, NULL, NULL, NULL) != SR_OK) {
        res.status = SR_RAY_FAILED; /* not reached: the spec was validated */
        res.reason = SR_REASON_NON_FINITE;
    }
    out->swept = res.swept;
    out->delta = res.delta;
    out->status = res.status;
    out->reason = res.reason;
    out->steps = res.steps;
}

static void trace_batch(const builder *b, node **targets, const double *us, long n, int threads)
{
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long k = 0; k < n; k++)
        trace_node(b, us[k], targets[k]);
}

/* Monomial coefficients of the polynomial through (x[k], y[k]), k < m
 * (Newton's divided differences, then nested multiplication). */
static void fit_polynomial(const double *x, const double *y, int m, double c[STENCIL])
{
    double a[STENCIL];
    for (int k = 0; k < m; k++)
        a[k] = y[k];
    for (int j = 1; j < m; j++)
        for (int k = m - 1; k >= j; k--)
            a[k] = (a[k] - a[k - 1]) / (x[k] - x[k - j]);
    for (int k = 0; k < STENCIL; k++)
        c[k] = 0;
    c[0] = a[m - 1];
    for (int j = m - 2; j >= 0; j--) { /* c <- c (x - x[j]) + a[j] */
        for (int k = m - 1; k >= 1; k--)
            c[k] = c[k - 1] - x[j] * c[k];
        c[0] = a[j] - x[j] * c[0];
    }
}

static double bar_weight(double delta)
{
    double w = BAR_DELTA / fabs(delta);
    return w > 1.0 ? w : 1.0;
}

/* The nodes interval i is fitted through (ascending into idx; returns how
 * many): its two ends, then outward on either side in turn, within the run
 * [lo, hi] of escaped nodes, each next node at least as far from the last as
 * the gap before it (0.75 of it: the abscissae are not exactly dyadic). So
 * the nodes of a finer neighbour are skipped and a stencil never clusters on
 * one side: clustered nodes amplify the integrator's noise many times over.
 * On a uniform grid these are the STENCIL nearest nodes. */
static int pick_stencil(const node *nd, long lo, long hi, long i, long idx[STENCIL])
{
    long left[STENCIL], right[STENCIL];
    int nl = 0, nr = 0, turn = 0;
    left[nl++] = i;
    right[nr++] = i + 1;
    double gap_l = nd[i + 1].u - nd[i].u, gap_r = gap_l;
    while (nl + nr < STENCIL) {
        int took = 0;
        for (int side = 0; side < 2 && !took; side++) {
            if ((turn + side) % 2 == 0) {
                long at = left[nl - 1], j = at - 1;
                while (j >= lo && nd[at].u - nd[j].u < 0.75 * gap_l)
                    j--;
                if (j >= lo) {
                    gap_l = nd[at].u - nd[j].u;
                    left[nl++] = j;
                    took = 1;
                }
            } else {
                long at = right[nr - 1], j = at + 1;
                while (j <= hi && nd[j].u - nd[at].u < 0.75 * gap_r)
                    j++;
                if (j <= hi) {
                    gap_r = nd[j].u - nd[at].u;
                    right[nr++] = j;
                    took = 1;
                }
            }
        }
        if (!took)
            break;
        turn ^= 1;
    }
    int m = 0;
    for (int k = nl - 1; k >= 0; k--)
        idx[m++] = left[k];
    for (int k = 0; k < nr; k++)
        idx[m++] = right[k];
    return m;
}

/* Fits interval i (nodes i, i + 1) through its stencil and measures it at
 * its mid-point. */
static void fit_interval(const node *nd, const long *run_lo, const long *run_hi, long i, work_interval *w)
{
    interval *f = &w->fit;
    f->u0 = nd[i].u;
    f->inv_w = 1.0 / (nd[i + 1].u - nd[i].u);
    w->err = -1;
    if (!(nd[i + 1].u > nd[i].u)) { /* abscissae merged by rounding: nothing to fit between them */
        f->inv_w = 0;
        f->status = SR_RAY_UNDECIDED;
        f->reason = SR_REASON_KNIFE_EDGE;
        w->stopped = 1;
        return;
    }
    if (nd[i].status != SR_RAY_ESCAPED || nd[i + 1].status != SR_RAY_ESCAPED) {
        const node *bad = nd[i].status != SR_RAY_ESCAPED ? &nd[i] : &nd[i + 1];
        f->status = bad->status; /* a fate boundary: answer the non-escaped side */
        f->reason = bad->reason;
        return;
    }
    long idx[STENCIL];
    int m = pick_stencil(nd, run_lo[i], run_hi[i], i, idx);
    double x[STENCIL], y[STENCIL];
    for (int k = 0; k < m; k++) {
        x[k] = (nd[idx[k]].u - f->u0) * f->inv_w;
        y[k] = nd[idx[k]].swept;
    }
    fit_polynomial(x, y, m, f->c);
    f->status = SR_RAY_ESCAPED;
    f->reason = SR_REASON_NONE;
    if (!w->has_mid)
        return;
    if (w->mid.status != SR_RAY_ESCAPED) { /* unverifiable: answer the check ray's fate */
        f->status = w->mid.status;
        f->reason = w->mid.reason;
        w->stopped = 1;
        return;
    }
    double got = poly_eval(f, (w->mid.u - f->u0) * f->inv_w);
    w->err = fabs(got - w->mid.swept) / bar_weight(w->mid.delta);
}

/* The |delta| = DELTA_FLOOR point: delta(eps) = sin(beta_c + eps)/sin beta_c - 1
 * = cot(beta_c) sin eps - 2 sin^2(eps/2) ~ cot(beta_c) eps - eps^2/2. */
static double first_epsilon(double beta_c)
{
    double k = fabs(cos(beta_c) / sin(beta_c));
    return 2.0 * DELTA_FLOOR / (k + sqrt(k * k + 2.0 * DELTA_FLOOR));
}

static sr_status check_spec(const sr_table_spec *spec, sr_error *err)
{
    if (!(spec->rg >= 0 && isfinite(spec->rg)))
        return sr_fail_range(err, "rg", 0, INFINITY, 0, "rg must be a finite number >= 0 (got %g)", spec->rg);
    if (!(spec->observer_r > spec->rg && isfinite(spec->observer_r)))
        return sr_fail_rule(err, SR_ERR_RULE, "observer.r", "observer.r must be finite and greater than rg", "%s", "");
    if (!(spec->sky_radius > spec->observer_r))
        return sr_fail_rule(err, SR_ERR_RULE, "sky.radius", "sky.radius must be greater than observer.r", "%s", "");
    if (!(spec->tolerance > 0 && isfinite(spec->tolerance)))
        return sr_fail_range(err, "table_tolerance", 0, INFINITY, 1, "table_tolerance must be a positive number (got %g)",
                             spec->tolerance);
    sr_status st = sr_integration_validate(&spec->integrator, err);
    if (st != SR_OK)
        return st;
    if (spec->integrator.frame != SR_FRAME_PLANAR)
        return sr_fail_rule(err, SR_ERR_RULE, "integrator.frame",
                            "a deflection table is traced in one orbit plane: integrator.frame must be "
                            "planar (mode direct traces frame global per pixel)", "%s", "");
    return SR_OK;
}

/* Orders the refined intervals for lookup and sizes the lookup cells. */
static sr_status finish_table(sr_table *t, const node *nd, long n, const work_interval *wi)
{
    t->n_iv = n - 1;
    t->iv = malloc((size_t)t->n_iv * sizeof *t->iv);
    double min_w = INFINITY;
    for (long i = 0; i + 1 < n; i++)
        min_w = fmin(min_w, nd[i + 1].u - nd[i].u);
    double span = nd[n - 1].u - nd[0].u;
    double cells = fmin(ceil(span / min_w), CELLS_PER_INTERVAL * (double)t->n_iv);
    t->n_cells = cells > MAX_CELLS ? MAX_CELLS : cells < 1 ? 1 : (long)cells;
    t->cell = malloc((size_t)(t->n_cells + 1) * sizeof *t->cell);
    if (!t->iv || !t->cell)
        return SR_ENOMEM;
    double err = 0;
    for (long i = 0; i + 1 < n; i++) {
        t->iv[i] = wi[i].fit;
        if (wi[i].fit.status == SR_RAY_ESCAPED && wi[i].err > err)
            err = wi[i].err;
    }
    t->u_lo = nd[0].u;
    t->inv_cell = t->n_cells / span;
    long at = 0;
    for (long k = 0; k <= t->n_cells; k++) {
        double u = t->u_lo + k / t->inv_cell;
        while (at + 1 < t->n_iv && t->iv[at + 1].u0 <= u)
            at++;
        t->cell[k] = (int32_t)at;
    }
    t->cell[t->n_cells] = (int32_t)(t->n_iv - 1);
    t->t_first = exp(nd[0].u);
    t->t_decided = t->t_first; /* the knife edge: as far as the first nodes are undecided */
    for (long i = 0; i < n; i++)
        if (nd[i].status != SR_RAY_UNDECIDED) {
            t->t_decided = exp(nd[i].u);
            break;
        }
    t->info.error = err;
    t->info.nodes = n;
    t->info.intervals = t->n_iv;
    t->info.bytes = sizeof *t + (size_t)t->n_iv * sizeof *t->iv + (size_t)(t->n_cells + 1) * sizeof *t->cell;
    return SR_OK;
}

/* Runs of escaped nodes: run_lo[i], run_hi[i] bound the run holding node i
 * (for a non-escaped node, itself). */
static void find_runs(const node *nd, long n, long *run_lo, long *run_hi)
{
    for (long i = 0; i < n; i++)
        run_lo[i] = (i > 0 && nd[i].status == SR_RAY_ESCAPED && nd[i - 1].status == SR_RAY_ESCAPED)
                        ? run_lo[i - 1]
                        : i;
    for (long i = n - 1; i >= 0; i--)
        run_hi[i] = (i + 1 < n && nd[i].status == SR_RAY_ESCAPED && nd[i + 1].status == SR_RAY_ESCAPED)
                        ? run_hi[i + 1]
                        : i;
}

typedef struct {
    node *nd;
    work_interval *wi;
    long *run_lo, *run_hi;
    node **targets;
    double *us;
} build_arrays;

static void free_arrays(build_arrays *a)
{
    free(a->nd);
    free(a->wi);
    free(a->run_lo);
    free(a->run_hi);
    free(a->targets);
    free(a->us);
    memset(a, 0, sizeof *a);
}

static int alloc_arrays(build_arrays *a, long n)
{
    a->nd = malloc((size_t)n * sizeof *a->nd);
    a->wi = malloc((size_t)n * sizeof *a->wi);
    a->run_lo = malloc((size_t)n * sizeof *a->run_lo);
    a->run_hi = malloc((size_t)n * sizeof *a->run_hi);
    a->targets = malloc((size_t)n * sizeof *a->targets);
    a->us = malloc((size_t)n * sizeof *a->us);
    return a->nd && a->wi && a->run_lo && a->run_hi && a->targets && a->us;
}

/* The refinement loop: trace every interval's mid-point, fit, measure,
 * halve what fails (its mid-point becomes a node, already traced), repeat. */
static sr_status refine(const builder *b, double u_lo, double u_hi, double tol, int threads, sr_table *t)
{
    long n = (long)ceil((u_hi - u_lo) / START_SPACING) + 1;
    if (n < 2)
        n = 2;
    build_arrays a = {0}, next = {0};
    if (!alloc_arrays(&a, n))
        goto oom;
    long rays = 0, steps = 0;
    {
        /* the start grid and its mid-points, in one batch */
        node **tg = malloc((size_t)(2 * n - 1) * sizeof *tg);
        double *us = malloc((size_t)(2 * n - 1) * sizeof *us);
        if (!tg || !us) {
            free(tg);
            free(us);
            goto oom;
        }
        for (long i = 0; i < n; i++) {
            tg[i] = &a.nd[i];
            us[i] = u_lo + (u_hi - u_lo) * i / (n - 1);
        }
        for (long i = 0; i + 1 < n; i++) {
            a.wi[i] = (work_interval){.has_mid = 1, .depth = 0, .parent_err = -1, .err = -1};
            tg[n + i] = &a.wi[i].mid;
            us[n + i] = 0.5 * (us[i] + us[i + 1]);
        }
        trace_batch(b, tg, us, 2 * n - 1, threads);
        rays += 2 * n - 1;
        for (long i = 0; i < 2 * n - 1; i++)
            steps += tg[i]->steps;
        free(tg);
        free(us);
    }

    for (;;) {
        /* trace the mid-points still missing */
        long want = 0;
        for (long i = 0; i + 1 < n; i++)
            if (!a.wi[i].has_mid) {
                a.targets[want] = &a.wi[i].mid;
                a.us[want++] = 0.5 * (a.nd[i].u + a.nd[i + 1].u);
            }
        trace_batch(b, a.targets, a.us, want, threads);
        rays += want;
        for (long i = 0; i + 1 < n; i++)
            if (!a.wi[i].has_mid) {
                a.wi[i].has_mid = 1;
                steps += a.wi[i].mid.steps;
            }

        find_runs(a.nd, n, a.run_lo, a.run_hi);
        for (long i = 0; i + 1 < n; i++)
            fit_interval(a.nd, a.run_lo, a.run_hi, i, &a.wi[i]);
        /* A halving that left both halves worse than the whole, where the
         * whole's own halving had already stalled, is measuring noise and
         * amplifying it (close nodes, noisy values): undo it. (A single
         * worse halving is not enough: one mid-point can under-read the
         * whole's error by chance.) The node between the halves is the
         * whole's own mid-point check, so nothing is lost. */
        long merges = 0;
        for (long i = 0; i + 2 < n; i++) {
            work_interval *l = &a.wi[i], *r = &a.wi[i + 1];
            if (l->side == 1 && r->side == 2 && l->depth == r->depth && l->parent_err == r->parent_err &&
                l->parent_stalls >= 1 && l->err >= 0 && r->err >= 0 && fmin(l->err, r->err) > l->parent_err) {
                l->stopped = -2; /* marks the pair for the rebuild below */
                merges++;
                i++;
            }
        }
        long splits = 0;
        for (long i = 0; i + 1 < n; i++) {
            work_interval *w = &a.wi[i];
            if (w->stopped == -2) {
                i++;
                continue;
            }
            if (w->err < 0 || w->err <= tol || w->stopped)
                continue;
            /* judged on this round's error: a neighbour's halving changes it */
            int stalled = w->parent_err >= 0 && w->err > w->parent_err / NOISE_GAIN;
            w->stalls = stalled ? w->parent_stalls + 1 : 0;
            if (w->depth >= MAX_DEPTH || w->stalls >= NOISE_STALLS || n + splits + 1 > MAX_NODES)
                continue;
            w->stopped = -1; /* marks a split for the rebuild below */
            splits++;
        }
        if (splits == 0 && merges == 0)
            break;

        /* rebuild: a split interval's mid-point becomes a node between its
         * ends; a merged pair's middle node becomes their whole's mid-point */
        long m = n + splits - merges;
        if (!alloc_arrays(&next, m))
            goto oom;
        long j = 0;
        for (long i = 0; i < n; i++) {
            next.nd[j] = a.nd[i];
            if (i + 1 == n)
                break;
            work_interval *w = &a.wi[i];
            if (w->stopped == -1) {
                work_interval child = {.has_mid = 0,
                                       .depth = w->depth + 1,
                                       .parent_stalls = w->stalls,
                                       .parent_err = w->err,
                                       .err = -1};
                next.wi[j] = child;
                next.wi[j].side = 1;
                next.nd[j + 1] = w->mid;
                next.wi[j + 1] = child;
                next.wi[j + 1].side = 2;
                j += 2;
            } else if (w->stopped == -2) {
                next.wi[j] = (work_interval){.mid = a.nd[i + 1],
                                             .has_mid = 1,
                                             .depth = w->depth - 1,
                                             .stopped = 1,
                                             .parent_err = -1,
                                             .err = -1};
                i++; /* skip the middle node */
                j++;
            } else {
                next.wi[j] = *w;
                j++;
            }
        }
        free_arrays(&a);
        a = next;
        memset(&next, 0, sizeof next);
        n = m;
    }
    t->info.rays = rays;
    t->info.steps = steps;
    sr_status st = finish_table(t, a.nd, n, a.wi);
    free_arrays(&a);
    return st;
oom:
    free_arrays(&a);
    free_arrays(&next);
    return SR_ENOMEM;
}

sr_status sr_table_build(const sr_table_spec *spec, int threads, sr_table **out, sr_error *err)
{
    *out = NULL;
    sr_status st = check_spec(spec, err);
    if (st != SR_OK)
        return st;
    sr_table *t = calloc(1, sizeof *t);
    if (!t)
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory for a deflection table");
    t->spec = *spec;
    t->r0 = spec->observer_r;
    t->info.tolerance = spec->tolerance;
    t->info.bytes = sizeof *t;
    if (spec->rg == 0) { /* model only what the scene needs: no hole, no table */
        t->flat = 1;
        *out = t;
        return SR_OK;
    }
    const double beta_c = sr_critical_angle(spec->rg, spec->observer_r);
    t->sin_bc = sin(beta_c);
    t->cos_bc = cos(beta_c);
    t->info.beta_c = beta_c;
    builder b = {.in = spec->integrator,
                 .rg = spec->rg,
                 .r0 = spec->observer_r,
                 .R = spec->sky_radius,
                 .beta_c = beta_c,
                 .t = t};
    /* u spans the first resolvable ray to the ray looking straight away (beta = pi) */
    double u_lo = log(tan(0.5 * first_epsilon(beta_c))), u_hi = log(tan(0.5 * (PI - beta_c)));
    if (threads <= 0)
        threads = omp_get_max_threads();
    st = refine(&b, u_lo, u_hi, spec->tolerance, threads, t);
    if (st != SR_OK) {
        sr_table_free(t);
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory building a deflection table");
    }
    *out = t;
    return SR_OK;
}

void sr_table_free(sr_table *t)
{
    if (!t)
        return;
    free(t->iv);
    free(t->cell);
    free(t);
}

/* ------------------------------------------------------------ the cache */

typedef struct pending {
    sr_table_spec spec;
    struct pending *next;
} pending;

struct sr_table_cache {
    pthread_mutex_t lock;
    pthread_cond_t done; /* a pending build finished */
    size_t max_bytes;
    sr_table *newest, *oldest; /* held tables, most recently used first */
    pending *building;
    sr_table_cache_stats stats;
};

sr_table_cache *sr_table_cache_new(size_t max_bytes)
{
    sr_table_cache *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    if (pthread_mutex_init(&c->lock, NULL) != 0) {
        free(c);
        return NULL;
    }
    if (pthread_cond_init(&c->done, NULL) != 0) {
        pthread_mutex_destroy(&c->lock);
        free(c);
        return NULL;
    }
    c->max_bytes = max_bytes;
    return c;
}

static void unlink_table(sr_table_cache *c, sr_table *t)
{
    if (t->newer)
        t->newer->older = t->older;
    else
        c->newest = t->older;
    if (t->older)
        t->older->newer = t->newer;
    else
        c->oldest = t->newer;
    t->newer = t->older = NULL;
}

static void push_newest(sr_table_cache *c, sr_table *t)
{
    t->older = c->newest;
    t->newer = NULL;
    if (c->newest)
        c->newest->newer = t;
    c->newest = t;
    if (!c->oldest)
        c->oldest = t;
}

void sr_table_cache_free(sr_table_cache *c)
{
    if (!c)
        return;
    for (sr_table *t = c->newest; t;) {
        sr_table *older = t->older;
        sr_table_free(t);
        t = older;
    }
    pthread_cond_destroy(&c->done);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

void sr_table_cache_get_stats(sr_table_cache *c, sr_table_cache_stats *out)
{
    pthread_mutex_lock(&c->lock);
    *out = c->stats;
    pthread_mutex_unlock(&c->lock);
}

static sr_table *find_held(sr_table_cache *c, const sr_table_spec *spec)
{
    for (sr_table *t = c->newest; t; t = t->older)
        if (spec_equal(&t->spec, spec))
            return t;
    return NULL;
}

static pending *find_pending(sr_table_cache *c, const sr_table_spec *spec)
{
    for (pending *p = c->building; p; p = p->next)
        if (spec_equal(&p->spec, spec))
            return p;
    return NULL;
}

/* Drops least recently used tables, never keep, until the held bytes fit.
 * Returns the dropped tables nobody uses (chained through older) for the
 * caller to free outside the lock; a dropped table still in use is freed by
 * its last release. */
static sr_table *evict_to_fit(sr_table_cache *c, const sr_table *keep)
{
    sr_table *doomed = NULL;
    while (c->stats.bytes > c->max_bytes && c->oldest && c->oldest != keep) {
        sr_table *t = c->oldest;
        unlink_table(c, t);
        t->cached = 0;
        c->stats.bytes -= t->info.bytes;
        c->stats.tables--;
        c->stats.evictions++;
        if (t->refs == 0) {
            t->older = doomed;
            doomed = t;
        }
    }
    return doomed;
}

sr_status sr_table_acquire(sr_table_cache *c, const sr_table_spec *spec, int threads, const sr_table **table,
                           int *built, sr_error *err)
{
    *table = NULL;
    if (built)
        *built = 0;
    if (!c) {
        sr_table *t;
        sr_status st = sr_table_build(spec, threads, &t, err);
        if (st == SR_OK) {
            *table = t;
            if (built)
                *built = 1;
        }
        return st;
    }
    pthread_mutex_lock(&c->lock);
    c->stats.lookups++;
    for (;;) {
        sr_table *t = find_held(c, spec);
        if (t) {
            unlink_table(c, t);
            push_newest(c, t);
            t->refs++;
            c->stats.hits++;
            pthread_mutex_unlock(&c->lock);
            *table = t;
            return SR_OK;
        }
        if (!find_pending(c, spec))
            break;
        pthread_cond_wait(&c->done, &c->lock); /* someone is building it: wait, then look again */
    }
    pending *p = malloc(sizeof *p);
    if (!p) {
        pthread_mutex_unlock(&c->lock);
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory in the table cache");
    }
    p->spec = *spec;
    p->next = c->building;
    c->building = p;
    pthread_mutex_unlock(&c->lock);

    sr_table *t = NULL;
    sr_status st = sr_table_build(spec, threads, &t, err);

    sr_table *doomed = NULL;
    pthread_mutex_lock(&c->lock);
    for (pending **pp = &c->building; *pp; pp = &(*pp)->next)
        if (*pp == p) {
            *pp = p->next;
            break;
        }
    free(p);
    if (st == SR_OK) {
        c->stats.builds++;
        t->refs = 1;
        if (t->info.bytes <= c->max_bytes) {
            push_newest(c, t);
            t->cached = 1;
            c->stats.bytes += t->info.bytes;
            c->stats.tables++;
            doomed = evict_to_fit(c, t);
        }
    }
    pthread_cond_broadcast(&c->done);
    pthread_mutex_unlock(&c->lock);
    while (doomed) {
        sr_table *older = doomed->older;
        sr_table_free(doomed);
        doomed = older;
    }
    if (st == SR_OK) {
        *table = t;
        if (built)
            *built = 1;
    }
    return st;
}

void sr_table_release(sr_table_cache *c, const sr_table *table)
{
    sr_table *t = (sr_table *)table; /* the cache's own object, handed out const */
    if (!t)
        return;
    if (!c) {
        sr_table_free(t);
        return;
    }
    pthread_mutex_lock(&c->lock);
    int last = --t->refs == 0 && !t->cached;
    pthread_mutex_unlock(&c->lock);
    if (last)
        sr_table_free(t);
}
