/* table_build.c — building a deflection table: swept(beta) for one static
 * observer and a sky centred on the hole, traced with the scene's own
 * integrator (sr_trace_ray, one fixed plane) at nodes in u = ln tan((beta -
 * beta_c)/2), fitted interval by interval (degree-7 stencils) and refined
 * until the error measured at each interval's traced mid-point is below the
 * tolerance or is the integrator's own noise (docs/table.md, "The table").
 * Owns the table's memory (sr_table_free). Must not: know pixels, colours
 * or the cache (table_cache.c holds built tables).
 */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "table_build.h"

static const double PI = 3.14159265358979323846;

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

double sr_critical_angle(double rg, double r0)
{
    if (!(rg > 0) || !(r0 > rg))
        return 0.0;
    double s = SR_CRITICAL_B * rg * sqrt(1.0 - rg / r0) / r0;
    if (s > 1.0)
        s = 1.0; /* r0 = 1.5 rg, up to rounding */
    return r0 >= SR_PHOTON_SPHERE * rg ? asin(s) : PI - asin(s);
}

double sr_edge_angle(double rg, double r0, double R)
{
    if (!(rg > 0) || !(r0 > rg) || !(r0 < SR_PHOTON_SPHERE * rg) || !(R > r0) || !(R < SR_PHOTON_SPHERE * rg))
        return sr_critical_angle(rg, r0);
    /* b(r) = r / sqrt(1 - rg/r) falls from b(r0) to b_c over [r0, 1.5 rg]: the
     * ray with b turns back where b(r) = b, at or above R while b <= b(R) */
    double s = (R / r0) * sqrt((1.0 - rg / r0) / (1.0 - rg / R));
    return PI - asin(s < 1.0 ? s : 1.0);
}

void sr_table_spec_from_scene(const sr_scene *scene, sr_table_spec *spec)
{
    memset(spec, 0, sizeof *spec);
    spec->rg = scene->rg;
    spec->observer_r = scene->observer.r;
    spec->sky_radius = scene->sky.radius;
    spec->integrator = scene->integrator;
    spec->tolerance = scene->table_tolerance;
    if (scene->disk.kind != SR_DISK_NONE) {
        spec->disk = 1;
        spec->disk_inner = scene->disk.inner;
        spec->disk_outer = scene->disk.outer;
    }
}

/* Where an interval stands in the refinement. A round marks intervals
 * IV_SPLIT and IV_MERGE, and the rebuild that ends it replaces them. */
typedef enum {
    IV_OPEN = 0, /* halved while it misses its check ray by more than the tolerance */
    IV_STOPPED,  /* for good: an undone halving, an unverifiable check ray, merged abscissae */
    IV_SPLIT,    /* this round: halve it (its check ray becomes the node between the halves) */
    IV_MERGE     /* this round, the left half of a pair: undo the halving that made the pair */
} iv_state;

/* Which half of a split an interval is. */
typedef enum { IV_WHOLE = 0 /* from the start grid, or a merge */, IV_LEFT, IV_RIGHT } iv_side;

/* An interval between nodes i and i + 1 while the table is being refined. */
typedef struct {
    node mid; /* the check ray at its middle */
    int has_mid;
    int depth; /* halvings from the start grid */
    iv_state state;
    int parent_stalls; /* halvings in a row, up to the parent, that gained < NOISE_GAIN */
    int stalls;        /* the same including this interval's own halving (recomputed each round) */
    iv_side side;
    double parent_err; /* the error measured on the interval this one halves; <0: none */
    double err;        /* measured at mid, in the bar's unit; <0: not verified */
    interval fit;
    disk_error_memo disk_memo; /* the disk's last measurement (copied with the interval) */
} work_interval;

/* Records a ray's states for the disk's curve: (psi, r) in growing arrays. */
typedef struct {
    double *psi, *r;
    long n, cap;
    int failed;
} state_log;

static int log_state(void *ctx, const sr_ray_state *st)
{
    state_log *lg = ctx;
    if (lg->n == lg->cap) {
        long cap = lg->cap ? 2 * lg->cap : 1024;
        double *p = realloc(lg->psi, (size_t)cap * sizeof *p), *r = p ? realloc(lg->r, (size_t)cap * sizeof *r) : NULL;
        if (p)
            lg->psi = p;
        if (!p || !r) {
            lg->failed = 1;
            return 1;
        }
        lg->r = r;
        lg->cap = cap;
    }
    lg->psi[lg->n] = st->angle;
    lg->r[lg->n] = st->r;
    lg->n++;
    return 0;
}

/* Traces the node at target abscissa u: the ray from (r0, 0, 0) at angle
 * beta = beta_c + side 2 atan(e^u) from the direction to the hole, in the
 * z = 0 plane. Its abscissa is then recomputed from the direction as the
 * tracer sees it (normalised), so a pixel with the same direction finds the
 * same u. With a disk its states become its curve v(psi). */
static void trace_node(const builder *b, double u, node *out)
{
    double beta = b->beta_c + b->side * 2.0 * atan(exp(u));
    if (beta > PI)
        beta = PI;
    if (beta < 0)
        beta = 0;
    sr_ray_setup setup = {.rg = b->rg,
                          .position = {b->r0, 0, 0},
                          .direction = {-cos(beta), sin(beta), 0},
                          .sky_radius = b->R,
                          .keep_until_r = b->disk ? b->disk_outer : 0};
    double dn = sqrt(dot3(setup.direction, setup.direction));
    double n_r = setup.direction[0] / dn, n_perp = fabs(setup.direction[1] / dn);
    out->u = log(b->side * edge_tangent(b->t, n_r, n_perp));
    out->beta = beta;
    out->b = b->r0 * n_perp / sqrt(1.0 - b->rg / b->r0);
    out->curve = NULL;
    sr_ray_result res;
    state_log lg = {0};
    if (sr_trace_ray(&b->in, &setup, &res, b->disk ? log_state : NULL, &lg, NULL) != SR_OK) {
        res.status = SR_RAY_FAILED; /* not reached: the spec was validated */
        res.reason = SR_REASON_NON_FINITE;
    }
    out->swept = res.swept;
    out->delta = res.delta;
    out->status = res.status;
    out->reason = res.reason;
    out->steps = res.steps;
    out->error_estimate = res.error_estimate;
    if (b->disk && !lg.failed)
        out->curve = disk_curve_new(b, out, &res, lg.psi, lg.r, lg.n);
    free(lg.psi);
    free(lg.r);
}

static void trace_batch(const builder *b, node **targets, const double *us, long n, int threads)
{
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long k = 0; k < n; k++)
        trace_node(b, us[k], targets[k]);
}

/* Monomial coefficients of the polynomial through (x[k], y[k]), k < m
 * (Newton's divided differences, then nested multiplication). */
void fit_polynomial(const double *x, const double *y, int m, double c[STENCIL])
{
    double a[STENCIL];
    for (int k = 0; k < STENCIL; k++)
        a[k] = k < m ? y[k] : 0;
    if (m <= 0) {
        memset(c, 0, STENCIL * sizeof *c);
        return;
    }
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

double bar_weight(double delta)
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
int pick_stencil(const node *nd, long lo, long hi, long i, long idx[STENCIL], int (*usable)(const node *, void *),
                 void *ctx)
{
    long left[STENCIL], right[STENCIL];
    int nl = 0, nr = 0, turn = 0;
    /* the interval's own ends come first, when usable; else the nearest usable ones */
    long a = i, z = i + 1;
    while (a >= lo && usable && !usable(&nd[a], ctx))
        a--;
    while (z <= hi && usable && !usable(&nd[z], ctx))
        z++;
    if (a >= lo)
        left[nl++] = a;
    if (z <= hi)
        right[nr++] = z;
    if (nl == 0 && nr == 0)
        return 0;
    double gap_l = nd[i + 1].u - nd[i].u, gap_r = gap_l;
    while (nl + nr < STENCIL) {
        int took = 0;
        for (int side = 0; side < 2 && !took; side++) {
            if ((turn + side) % 2 == 0) {
                long at = nl ? left[nl - 1] : z, j = at - 1;
                while (j >= lo && (nd[at].u - nd[j].u < 0.75 * gap_l || (usable && !usable(&nd[j], ctx))))
                    j--;
                if (j >= lo) {
                    gap_l = nd[at].u - nd[j].u;
                    left[nl++] = j;
                    took = 1;
                }
            } else {
                long at = nr ? right[nr - 1] : a, j = at + 1;
                while (j <= hi && (nd[j].u - nd[at].u < 0.75 * gap_r || (usable && !usable(&nd[j], ctx))))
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
 * its mid-point: the swept angle (escape side) and the disk's v (with a
 * disk; the capture side has nothing else), the larger miss counting. */
static void fit_interval(const builder *b, const node *nd, const long *run_lo, const long *run_hi, long i,
                         work_interval *w)
{
    interval *f = &w->fit;
    f->u0 = nd[i].u;
    f->inv_w = 1.0 / (nd[i + 1].u - nd[i].u);
    f->estimate = NAN;
    w->err = -1;
    if (!(nd[i + 1].u > nd[i].u)) { /* abscissae merged by rounding: nothing to fit between them */
        f->inv_w = 0;
        f->status = SR_RAY_UNDECIDED;
        f->reason = SR_REASON_KNIFE_EDGE;
        w->state = IV_STOPPED;
        return;
    }
    const sr_ray_status side_status = b->side == SIDE_ESCAPE ? SR_RAY_ESCAPED : SR_RAY_CAPTURED;
    if (nd[i].status != side_status || nd[i + 1].status != side_status) {
        const node *bad = nd[i].status != side_status ? &nd[i] : &nd[i + 1];
        f->status = bad->status; /* a fate boundary: answer the other side */
        f->reason = bad->reason;
        return;
    }
    f->status = side_status;
    f->reason = b->side == SIDE_ESCAPE ? SR_REASON_NONE : SR_REASON_PHOTON_SPHERE;
    if (b->side == SIDE_ESCAPE) {
        long idx[STENCIL];
        int m = pick_stencil(nd, run_lo[i], run_hi[i], i, idx, NULL, NULL);
        double x[STENCIL], y[STENCIL];
        for (int k = 0; k < m; k++) {
            x[k] = (nd[idx[k]].u - f->u0) * f->inv_w;
            y[k] = nd[idx[k]].swept;
        }
        fit_polynomial(x, y, m, f->c);
        /* a looked-up ray's error: the worst of the rays it is drawn through
         * (each against the closed form), plus the miss at the check ray */
        f->estimate = 0;
        for (int k = 0; k < m; k++)
            f->estimate = fmax(f->estimate, nd[idx[k]].error_estimate);
    } else {
        memset(f->c, 0, sizeof f->c);
    }
    if (!w->has_mid)
        return;
    if (w->mid.status != side_status) { /* unverifiable: answer the check ray's fate */
        f->status = w->mid.status;
        f->reason = w->mid.reason;
        w->state = IV_STOPPED;
        return;
    }
    if (b->side == SIDE_ESCAPE) {
        double got = poly_eval(f, (w->mid.u - f->u0) * f->inv_w);
        w->err = fabs(got - w->mid.swept) / bar_weight(w->mid.delta);
        f->estimate = fmax(f->estimate, w->mid.error_estimate) + fabs(got - w->mid.swept);
    }
    if (b->disk) {
        double e = disk_interval_error(b, nd, run_lo[i], run_hi[i], i, &w->mid, &w->disk_memo);
        if (e > w->err)
            w->err = e;
    }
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
        return sr_fail_range(err, "rg", 0, INFINITY, 0, "and finite", "%g", spec->rg);
    if (!(spec->observer_r > spec->rg && isfinite(spec->observer_r)))
        return sr_fail_rule(err, SR_ERR_RULE, "observer.r", "observer.r must be finite and greater than rg", "%s", "");
    if (!(spec->sky_radius > spec->observer_r))
        return sr_fail_rule(err, SR_ERR_RULE, "sky.radius", "sky.radius must be greater than observer.r", "%s", "");
    if (!(spec->tolerance > 0 && isfinite(spec->tolerance)))
        return sr_fail_range(err, "table_tolerance", 0, INFINITY, 1, "rad", "%g", spec->tolerance);
    sr_status st = sr_integration_validate(&spec->integrator, err);
    if (st != SR_OK)
        return st;
    if (spec->integrator.frame != SR_FRAME_PLANAR)
        return sr_fail_rule(err, SR_ERR_RULE, "integrator.frame",
                            "a deflection table is traced in one orbit plane: integrator.frame must be "
                            "planar (mode direct traces frame global per pixel)", "%s", "");
    return SR_OK;
}

/* Lookup cells over the abscissa for n_iv intervals (nodes nd[0 .. n_iv]):
 * each cell holds the first interval that reaches it. */
static sr_status make_cells(const node *nd, long n_iv, const interval *iv, double *lo, double *inv_cell, long *n_cells,
                            int32_t **cell)
{
    double min_w = INFINITY;
    for (long i = 0; i < n_iv; i++)
        min_w = fmin(min_w, nd[i + 1].u - nd[i].u);
    double span = nd[n_iv].u - nd[0].u;
    double cells = fmin(ceil(span / min_w), CELLS_PER_INTERVAL * (double)n_iv);
    *n_cells = cells > MAX_CELLS ? MAX_CELLS : cells < 1 ? 1 : (long)cells;
    *cell = malloc((size_t)(*n_cells + 1) * sizeof **cell);
    if (!*cell)
        return SR_ENOMEM;
    *lo = nd[0].u;
    *inv_cell = *n_cells / span;
    long at = 0;
    for (long k = 0; k <= *n_cells; k++) {
        double u = *lo + k / *inv_cell;
        while (at + 1 < n_iv && iv[at + 1].u0 <= u)
            at++;
        (*cell)[k] = (int32_t)at;
    }
    (*cell)[*n_cells] = (int32_t)(n_iv - 1);
    return SR_OK;
}

/* The disk's cells and patches of every interval of one side. */
static sr_status finish_disk(const builder *b, const node *nd, long n, const long *run_lo, const long *run_hi,
                             const work_interval *wi, disk_span *spans)
{
    for (long i = 0; i + 1 < n; i++) {
        spans[i] = (disk_span){0, 0};
        if (wi[i].fit.status == (b->side == SIDE_ESCAPE ? SR_RAY_ESCAPED : SR_RAY_CAPTURED)) {
            sr_status st = disk_interval_finish(b, nd, run_lo[i], run_hi[i], i, &wi[i].mid, b->t, &spans[i]);
            if (st != SR_OK)
                return st;
        }
    }
    return SR_OK;
}

/* Orders the refined intervals of one side for lookup and sizes the lookup
 * cells; with a disk, its patches too. */
static sr_status finish_table(const builder *b, const node *nd, long n, const long *run_lo, const long *run_hi,
                              const work_interval *wi)
{
    sr_table *t = b->t;
    double err = 0, disk_err = 0;
    for (long i = 0; i + 1 < n; i++)
        if (wi[i].fit.status == SR_RAY_ESCAPED || wi[i].fit.status == SR_RAY_CAPTURED) {
            if (wi[i].err > err && b->side == SIDE_ESCAPE)
                err = wi[i].err;
            if (b->disk && wi[i].has_mid) {
                disk_error_memo memo = wi[i].disk_memo; /* the last round's: nothing changed since */
                double e = disk_interval_error(b, nd, run_lo[i], run_hi[i], i, &wi[i].mid, &memo);
                if (e > disk_err)
                    disk_err = e;
            }
        }
    if (b->side == SIDE_CAPTURE) {
        t->n_civ = n - 1;
        t->civ = malloc((size_t)t->n_civ * sizeof *t->civ);
        t->disk_civ = malloc((size_t)t->n_civ * sizeof *t->disk_civ);
        t->c_end = malloc((size_t)t->n_civ * sizeof *t->c_end);
        if (!t->civ || !t->disk_civ || !t->c_end)
            return SR_ENOMEM;
        for (long i = 0; i + 1 < n; i++) {
            t->civ[i] = wi[i].fit;
            t->c_end[i] = fmax(disk_curve_end(nd[i].curve), disk_curve_end(nd[i + 1].curve));
        }
        if (make_cells(nd, t->n_civ, t->civ, &t->c_lo, &t->c_inv_cell, &t->n_ccells, &t->ccell) != SR_OK)
            return SR_ENOMEM;
        t->info.capture_nodes = n;
        t->info.disk_error = fmax(t->info.disk_error, disk_err * DISK_TOLERANCE_SCALE);
        t->info.bytes += (size_t)t->n_civ * (sizeof *t->civ + sizeof *t->disk_civ + sizeof *t->c_end) +
                         (size_t)(t->n_ccells + 1) * sizeof *t->ccell;
        return finish_disk(b, nd, n, run_lo, run_hi, wi, t->disk_civ);
    }
    t->n_iv = n - 1;
    t->iv = malloc((size_t)t->n_iv * sizeof *t->iv);
    if (!t->iv)
        return SR_ENOMEM;
    for (long i = 0; i + 1 < n; i++)
        t->iv[i] = wi[i].fit;
    if (make_cells(nd, t->n_iv, t->iv, &t->u_lo, &t->inv_cell, &t->n_cells, &t->cell) != SR_OK)
        return SR_ENOMEM;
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
    if (!b->disk)
        return SR_OK;
    t->info.disk_error = fmax(t->info.disk_error, disk_err * DISK_TOLERANCE_SCALE);
    t->disk_iv = malloc((size_t)t->n_iv * sizeof *t->disk_iv);
    if (!t->disk_iv)
        return SR_ENOMEM;
    t->info.bytes += (size_t)t->n_iv * sizeof *t->disk_iv;
    return finish_disk(b, nd, n, run_lo, run_hi, wi, t->disk_iv);
}

/* Runs of nodes of one fate (the side's): run_lo[i], run_hi[i] bound the
 * run holding node i (for a node of another fate, itself). */
static void find_runs(const node *nd, long n, sr_ray_status fate, long *run_lo, long *run_hi)
{
    for (long i = 0; i < n; i++)
        run_lo[i] = (i > 0 && nd[i].status == fate && nd[i - 1].status == fate) ? run_lo[i - 1] : i;
    for (long i = n - 1; i >= 0; i--)
        run_hi[i] = (i + 1 < n && nd[i].status == fate && nd[i + 1].status == fate) ? run_hi[i + 1] : i;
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

/* The start grid, n nodes evenly over [u_lo, u_hi], and its intervals'
 * mid-points: traced in one batch. 0 if out of memory. */
static int trace_start_grid(const builder *b, build_arrays *a, long n, double u_lo, double u_hi, int threads,
                            sr_table_info *info)
{
    node **tg = malloc((size_t)(2 * n - 1) * sizeof *tg);
    double *us = malloc((size_t)(2 * n - 1) * sizeof *us);
    if (!tg || !us) {
        free(tg);
        free(us);
        return 0;
    }
    for (long i = 0; i < n; i++) {
        tg[i] = &a->nd[i];
        us[i] = u_lo + (u_hi - u_lo) * i / (n - 1);
    }
    for (long i = 0; i + 1 < n; i++) {
        a->wi[i] = (work_interval){.has_mid = 1, .depth = 0, .parent_err = -1, .err = -1};
        tg[n + i] = &a->wi[i].mid;
        us[n + i] = 0.5 * (us[i] + us[i + 1]);
    }
    trace_batch(b, tg, us, 2 * n - 1, threads);
    info->rays += 2 * n - 1;
    for (long i = 0; i < 2 * n - 1; i++)
        info->steps += tg[i]->steps;
    free(tg);
    free(us);
    return 1;
}

/* Traces the check rays still missing (of the halves a rebuild made). */
static void trace_missing_mids(const builder *b, build_arrays *a, long n, int threads, sr_table_info *info)
{
    long want = 0;
    for (long i = 0; i + 1 < n; i++)
        if (!a->wi[i].has_mid) {
            a->targets[want] = &a->wi[i].mid;
            a->us[want++] = 0.5 * (a->nd[i].u + a->nd[i + 1].u);
        }
    trace_batch(b, a->targets, a->us, want, threads);
    info->rays += want;
    for (long i = 0; i + 1 < n; i++)
        if (!a->wi[i].has_mid) {
            a->wi[i].has_mid = 1;
            info->steps += a->wi[i].mid.steps;
        }
}

/* A halving that left both halves worse than the whole, where the whole's
 * own halving had already stalled, is measuring noise and amplifying it
 * (close nodes, noisy values): marks the pair IV_MERGE, to be undone. (A
 * single worse halving is not enough: one mid-point can under-read the
 * whole's error by chance.) The node between the halves is the whole's own
 * mid-point check, so nothing is lost. Returns the pairs marked. */
static long mark_merges(work_interval *wi, long n)
{
    long merges = 0;
    for (long i = 0; i + 2 < n; i++) {
        work_interval *l = &wi[i], *r = &wi[i + 1];
        if (l->side == IV_LEFT && r->side == IV_RIGHT && l->depth == r->depth &&
            l->parent_err == r->parent_err && l->parent_stalls >= 1 && l->err >= 0 && r->err >= 0 &&
            fmin(l->err, r->err) > l->parent_err) {
            l->state = IV_MERGE;
            merges++;
            i++;
        }
    }
    return merges;
}

/* Marks IV_SPLIT every open interval that misses its check ray by more than
 * tol, unless it is as deep as MAX_DEPTH, its halvings have stalled
 * NOISE_STALLS times (judged on this round's error: a neighbour's halving
 * changes it) or the table would pass MAX_NODES. Returns the splits. */
static long mark_splits(work_interval *wi, long n, double tol)
{
    long splits = 0;
    for (long i = 0; i + 1 < n; i++) {
        work_interval *w = &wi[i];
        if (w->state == IV_MERGE) {
            i++;
            continue;
        }
        if (w->err < 0 || w->err <= tol || w->state != IV_OPEN)
            continue;
        int stalled = w->parent_err >= 0 && w->err > w->parent_err / NOISE_GAIN;
        w->stalls = stalled ? w->parent_stalls + 1 : 0;
        if (w->depth >= MAX_DEPTH || w->stalls >= NOISE_STALLS || n + splits + 1 > MAX_NODES)
            continue;
        w->state = IV_SPLIT;
        splits++;
    }
    return splits;
}

/* The next round's nodes and intervals from this round's marks: a split
 * interval's mid-point becomes a node between its ends; a merged pair's
 * middle node becomes their whole's mid-point. */
static void rebuild(const build_arrays *a, long n, build_arrays *next)
{
    long j = 0;
    for (long i = 0; i < n; i++) {
        next->nd[j] = a->nd[i];
        if (i + 1 == n)
            break;
        const work_interval *w = &a->wi[i];
        if (w->state == IV_SPLIT) {
            work_interval child = {.has_mid = 0,
                                   .depth = w->depth + 1,
                                   .state = IV_OPEN,
                                   .parent_stalls = w->stalls,
                                   .parent_err = w->err,
                                   .err = -1};
            next->wi[j] = child;
            next->wi[j].side = IV_LEFT;
            next->nd[j + 1] = w->mid;
            next->wi[j + 1] = child;
            next->wi[j + 1].side = IV_RIGHT;
            j += 2;
        } else if (w->state == IV_MERGE) {
            next->wi[j] = (work_interval){.mid = a->nd[i + 1],
                                          .has_mid = 1,
                                          .depth = w->depth - 1,
                                          .state = IV_STOPPED,
                                          .parent_err = -1,
                                          .err = -1};
            i++; /* skip the middle node */
            j++;
        } else {
            next->wi[j] = *w;
            j++;
        }
    }
}

/* The refinement loop: trace every interval's mid-point, fit, measure,
 * halve what fails (its mid-point becomes a node, already traced), undo
 * halvings that measure noise, repeat until nothing changes. */
static sr_status refine(const builder *b, double u_lo, double u_hi, double tol, int threads)
{
    sr_table *t = b->t;
    const sr_ray_status fate = b->side == SIDE_ESCAPE ? SR_RAY_ESCAPED : SR_RAY_CAPTURED;
    long n = (long)ceil((u_hi - u_lo) / START_SPACING) + 1;
    if (n < 2)
        n = 2;
    build_arrays a = {0}, next = {0};
    if (!alloc_arrays(&a, n) || !trace_start_grid(b, &a, n, u_lo, u_hi, threads, &t->info))
        goto oom;
    for (;;) {
        trace_missing_mids(b, &a, n, threads, &t->info);
        find_runs(a.nd, n, fate, a.run_lo, a.run_hi);
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads)
        for (long i = 0; i < n - 1; i++)
            fit_interval(b, a.nd, a.run_lo, a.run_hi, i, &a.wi[i]);
        long merges = mark_merges(a.wi, n);
        long splits = mark_splits(a.wi, n, tol);
        if (splits == 0 && merges == 0)
            break;
        long m = n + splits - merges;
        if (!alloc_arrays(&next, m))
            goto oom;
        rebuild(&a, n, &next);
        free_arrays(&a);
        a = next;
        memset(&next, 0, sizeof next);
        n = m;
    }
    sr_status st = finish_table(b, a.nd, n, a.run_lo, a.run_hi, a.wi);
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
    t->lapse0 = sqrt(1.0 - spec->rg / spec->observer_r);
    static _Atomic uint64_t made;
    t->serial = ++made;
    t->info.tolerance = spec->tolerance;
    t->info.bytes = sizeof *t;
    if (spec->rg == 0) { /* model only what the scene needs: no hole, no table */
        t->flat = 1;
        *out = t;
        return SR_OK;
    }
    /* the edge the nodes start from: beta_c, or where rays graze a sky below 1.5 rg */
    const double beta_c = sr_edge_angle(spec->rg, spec->observer_r, spec->sky_radius);
    t->sin_bc = sin(beta_c);
    t->cos_bc = cos(beta_c);
    t->info.beta_c = beta_c;
    curve_arena arena = {0};
    builder b = {.in = spec->integrator,
                 .rg = spec->rg,
                 .r0 = spec->observer_r,
                 .R = spec->sky_radius,
                 .beta_c = beta_c,
                 .t = t,
                 .side = SIDE_ESCAPE,
                 .disk = spec->disk,
                 .disk_inner = spec->disk_inner,
                 .disk_outer = spec->disk_outer,
                 .arena = &arena};
    /* u spans the first resolvable ray to the ray looking straight away (beta = pi) */
    double u_lo = log(tan(0.5 * first_epsilon(beta_c))), u_hi = log(tan(0.5 * (PI - beta_c)));
    if (threads <= 0)
        threads = omp_get_max_threads();
    st = refine(&b, u_lo, u_hi, spec->tolerance, threads);
    /* A disk also needs the rays that fall in: an inclined eye sees the
     * disk's near side in front of the shadow. From inside the photon sphere
     * they never rise above it, so never reach the disk. */
    if (st == SR_OK && spec->disk && spec->observer_r >= SR_PHOTON_SPHERE * spec->rg) {
        b.side = SIDE_CAPTURE;
        st = refine(&b, u_lo, log(tan(0.5 * beta_c)), spec->tolerance, threads);
    }
    disk_arena_free(&arena);
    t->info.bytes += (size_t)t->n_patches * sizeof *t->patch + (size_t)t->n_slots * sizeof *t->disk_slot;
    if (st != SR_OK) {
        sr_table_free(t);
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory building a deflection table");
    }
    sr_table_derive_inversion(t);
    *out = t;
    return SR_OK;
}

void sr_table_free(sr_table *t)
{
    if (!t)
        return;
    free(t->iv);
    free(t->cell);
    free(t->disk_iv);
    free(t->civ);
    free(t->ccell);
    free(t->disk_civ);
    free(t->c_end);
    free(t->disk_slot);
    free(t->patch);
    free(t);
}
