/* table_disk.c — the disk in the deflection table: each traced ray's
 * v(psi) = b / r cell by cell (from its own states, then the orbit equation
 * continued a little past its end so that neighbours can be interpolated),
 * and per interval and cell a patch of v over (u, psi) through the stencil's
 * nodes, kept only where the rays between the nodes come near the annulus;
 * the error of those patches measured against each interval's check ray
 * (docs/table.md, "The disk"). Owns the curves' memory (the builder's arena)
 * and appends the patches to the table. Must not: know pixels, colours or
 * the cache; trace rays (table_build.c does).
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "table_build.h"

static const double PI = 3.14159265358979323846;

/* The band of v / b = 1 / r a cell must reach to get a patch: the annulus
 * widened by this factor each way (the rays between two nodes lie between
 * theirs only roughly). The check compares within a narrower one. */
#define BAND_MARGIN 1.5
#define CHECK_MARGIN 1.2
/* A patch's span of 1/r (its three rays') is widened by this share of
 * itself: the lookup skips a patch whose span misses the annulus. */
#define PATCH_SPAN_PAD 0.25
/* The error of a cell the check ray finds near the annulus but the patches
 * skipped: large, so the interval is halved. */
#define MISSED 1e3
/* The orbit equation continued past a ray's end: escaped rays until psi is
 * CONTINUE_TURNS half turns on (or u falls to -CONTINUE_U_NEG / rg, where
 * the equation turns stiff for small b), captured ones until u = CONTINUE_U_POS / rg. */
#define CONTINUE_TURNS 2
#define CONTINUE_U_NEG 0.5
#define CONTINUE_U_POS 2.0
#define CONTINUE_MAX_STEPS 200000
/* Local interpolation in the states: degree 5 through the 6 nearest. */
#define LOCAL 6

struct disk_curve {
    disk_curve *next; /* the arena's list */
    double b;
    double end;  /* psi where the ray ends: escaped, its swept angle; captured, where it reaches r = 1.5 rg */
    double real; /* up to here the curve is the ray's own states; beyond, the orbit equation continued */
    int n;       /* cells [0, n) are covered */
    double (*poly)[DISK_DEG];
    double (*urange)[2]; /* per cell, the least and greatest 1/r sampled on it */
};

void disk_arena_free(curve_arena *a)
{
    while (a->head) {
        disk_curve *c = a->head;
        a->head = c->next;
        free(c->poly);
        free(c->urange);
        free(c);
    }
}

double disk_curve_end(const disk_curve *c)
{
    return c ? c->end : 0.0;
}

/* A growing list of (psi, v). */
typedef struct {
    double *psi, *v;
    long n, cap;
} samples;

static int push(samples *s, double psi, double v)
{
    if (s->n == s->cap) {
        long cap = s->cap ? 2 * s->cap : 1024;
        double *p = realloc(s->psi, (size_t)cap * sizeof *p);
        if (!p)
            return 0;
        s->psi = p;
        double *q = realloc(s->v, (size_t)cap * sizeof *q);
        if (!q)
            return 0;
        s->v = q;
        s->cap = cap;
    }
    s->psi[s->n] = psi;
    s->v[s->n] = v;
    s->n++;
    return 1;
}

/* The first of the LOCAL samples around index k (psi[k] <= x). */
static long local_window(const samples *s, long k)
{
    long a = k - LOCAL / 2 + 1;
    if (a > s->n - LOCAL)
        a = s->n - LOCAL;
    return a < 0 ? 0 : a;
}

/* Lagrange through the LOCAL samples around index k (psi[k] <= x), and its
 * derivative in *dv (NULL: not wanted). */
static double local_value(const samples *s, long k, double x, double *dv)
{
    long a = local_window(s, k);
    long z = a + LOCAL < s->n ? a + LOCAL : s->n;
    double v = 0, d = 0;
    for (long i = a; i < z; i++) {
        double li = 1, dli = 0;
        for (long j = a; j < z; j++) {
            if (j == i)
                continue;
            double w = 1.0 / (s->psi[i] - s->psi[j]);
            dli = dli * (x - s->psi[j]) * w + li * w;
            li *= (x - s->psi[j]) * w;
        }
        v += li * s->v[i];
        d += dli * s->v[i];
    }
    if (dv)
        *dv = d;
    return v;
}

/* The Taylor coefficients a[0..TAYLOR] of the orbit v'' = -v + k v^2
 * (k = (3/2) rg / b, v = b u) at a point where v and v' are given:
 * (n + 1)(n + 2) a[n + 2] = -a[n] + k sum_i a[i] a[n - i]. */
#define TAYLOR 16
static void taylor(double k, double v, double dv, double a[TAYLOR + 1])
{
    a[0] = v;
    a[1] = dv;
    for (int n = 0; n + 2 <= TAYLOR; n++) {
        double conv = 0;
        for (int i = 0; i <= n; i++)
            conv += a[i] * a[n - i];
        a[n + 2] = (-a[n] + k * conv) / ((n + 1.0) * (n + 2.0));
    }
}

static double taylor_at(const double a[TAYLOR + 1], double h, double *dv)
{
    double v = a[TAYLOR], d = TAYLOR * a[TAYLOR];
    for (int n = TAYLOR - 1; n >= 0; n--) {
        v = v * h + a[n];
        if (n >= 1)
            d = d * h + n * a[n];
    }
    *dv = d;
    return v;
}

/* Continues the orbit from the last sample until psi_stop, or until u
 * leaves [u_lo, u_hi] (1 / length), by its Taylor series (the equation is a
 * polynomial: the series is cheap and as exact as the step allows), pushing
 * samples a SUBSTEPS-th of a step apart for the local interpolation. */
#define SUBSTEPS 8
static void continue_orbit(samples *s, double b, double rg, double psi_stop, double u_lo, double u_hi)
{
    long last = s->n - 1;
    double psi = s->psi[last], v = s->v[last];
    double dv = 0; /* v' at the last sample: the local interpolant's, or the ray's invariant */
    if (s->n >= LOCAL)
        local_value(s, last, psi, &dv);
    else if (s->n >= 2)
        dv = (s->v[last] - s->v[last - 1]) / (s->psi[last] - s->psi[last - 1]);
    double w2 = 1.0 - v * v + rg / b * v * v * v; /* (v')^2 */
    if (w2 > 1e-4) /* away from a turning point the invariant is the sharper */
        dv = copysign(sqrt(w2), dv);
    const double k = 1.5 * rg / b;
    for (long step = 0; step < CONTINUE_MAX_STEPS && psi < psi_stop; step++) {
        double a[TAYLOR + 1];
        taylor(k, v, dv, a);
        /* the step whose last term is below rounding */
        double scale = fabs(a[0]) + fabs(a[1]) + 1e-300, h = DISK_H / 2;
        if (a[TAYLOR] != 0)
            h = fmin(h, 0.5 * pow(1e-16 * scale / fabs(a[TAYLOR]), 1.0 / TAYLOR));
        for (int j = 1; j <= SUBSTEPS; j++) {
            double dd, vv = taylor_at(a, h * j / SUBSTEPS, &dd), u = vv / b;
            if (!(u >= u_lo && u <= u_hi) || !push(s, psi + h * j / SUBSTEPS, vv))
                return;
            if (j == SUBSTEPS)
                v = vv, dv = dd;
        }
        psi += h;
    }
}

/* The barycentric form of the same interpolant (one window's weights,
 * worked out once for the many points a window serves). */
typedef struct {
    long a, z;
    double w[LOCAL];
} window;

static void window_at(const samples *s, long a, window *win)
{
    win->a = a;
    win->z = a + LOCAL < s->n ? a + LOCAL : s->n;
    for (long i = a; i < win->z; i++) {
        double p = 1;
        for (long j = a; j < win->z; j++)
            if (j != i)
                p *= s->psi[i] - s->psi[j];
        win->w[i - a] = 1.0 / p;
    }
}

static double window_value(const samples *s, const window *win, double x)
{
    double num = 0, den = 0;
    for (long i = win->a; i < win->z; i++) {
        double dx = x - s->psi[i];
        if (dx == 0)
            return s->v[i];
        double q = win->w[i - win->a] / dx;
        num += q * s->v[i];
        den += q;
    }
    return num / den;
}

/* Chebyshev points of the first kind on [0, 1], and the matrix that turns
 * values there into monomial coefficients in t (the same for every cell). */
static double CHEB_T[DISK_DEG], CHEB_FIT[DISK_DEG][DISK_DEG];
static pthread_once_t cheb_once = PTHREAD_ONCE_INIT;

static void cheb_init(void)
{
    for (int m = 0; m < DISK_DEG; m++)
        CHEB_T[m] = 0.5 * (1.0 - cos(PI * (m + 0.5) / DISK_DEG));
    for (int m = 0; m < DISK_DEG; m++) {
        double e[DISK_DEG] = {0}, col[DISK_DEG];
        e[m] = 1;
        fit_polynomial(CHEB_T, e, DISK_DEG, col);
        for (int p = 0; p < DISK_DEG; p++)
            CHEB_FIT[p][m] = col[p];
    }
}

disk_curve *disk_curve_new(const builder *bd, const node *nd, const sr_ray_result *res, const double *psi,
                           const double *r, long n)
{
    const double b = nd->b, rg = bd->rg;
    if (!(b > 0) || n < 1)
        return NULL;
    samples s = {0};
    int ok = 1;
    if (!(psi[0] <= 0))
        ok = push(&s, 0.0, b / bd->r0);
    long cross = -1; /* the last state at or above the photon sphere, before the ray fell below it */
    for (long k = 0; k < n && ok; k++) {
        if (s.n > 0 && !(psi[k] > s.psi[s.n - 1]))
            continue;
        ok = push(&s, psi[k], b / r[k]);
        if (r[k] >= SR_PHOTON_SPHERE * rg)
            cross = s.n - 1;
    }
    disk_curve *c = ok ? calloc(1, sizeof *c) : NULL;
    if (!c) {
        free(s.psi);
        free(s.v);
        return NULL;
    }
    c->b = b;
    c->real = s.psi[s.n - 1];
    if (res->status == SR_RAY_ESCAPED) {
        c->end = res->swept;
    } else if (res->status == SR_RAY_CAPTURED && cross >= 0 && cross + 1 < s.n) {
        /* where v / b crosses 1 / 1.5 rg, linearly between the two states */
        double v0 = s.v[cross], v1 = s.v[cross + 1], vc = b / (SR_PHOTON_SPHERE * rg);
        c->end = s.psi[cross] + (s.psi[cross + 1] - s.psi[cross]) * (vc - v0) / (v1 - v0);
    } else {
        c->end = c->real;
    }
    if (res->status == SR_RAY_ESCAPED)
        continue_orbit(&s, b, rg, fmax(c->end, c->real) + CONTINUE_TURNS * PI, -CONTINUE_U_NEG / rg, INFINITY);
    else if (res->status == SR_RAY_CAPTURED)
        continue_orbit(&s, b, rg, INFINITY, -INFINITY, CONTINUE_U_POS / rg);
    /* the cells the samples cover, each a degree-7 polynomial in t through
     * Chebyshev points valued by local interpolation in the samples */
    const double data_end = s.psi[s.n - 1];
    int cells = 0;
    for (;; cells++) {
        double lo, hi;
        disk_cell_bounds(cells, &lo, &hi);
        if (hi > data_end)
            break;
    }
    c->poly = cells > 0 ? malloc((size_t)cells * sizeof *c->poly) : NULL;
    c->urange = cells > 0 ? malloc((size_t)cells * sizeof *c->urange) : NULL;
    if (cells > 0 && (!c->poly || !c->urange))
        cells = 0;
    pthread_once(&cheb_once, cheb_init);
    long k = 0;
    window win = {.a = -1};
    for (int cell = 0; cell < cells; cell++) {
        double lo, hi, y[DISK_DEG];
        disk_cell_bounds(cell, &lo, &hi);
        for (int m = 0; m < DISK_DEG; m++) {
            double x = lo + CHEB_T[m] * (hi - lo);
            while (k + 1 < s.n && s.psi[k + 1] <= x)
                k++;
            long a = local_window(&s, k);
            if (a != win.a)
                window_at(&s, a, &win);
            y[m] = window_value(&s, &win, x);
        }
        for (int p = 0; p < DISK_DEG; p++) {
            double acc = 0;
            for (int m = 0; m < DISK_DEG; m++)
                acc += CHEB_FIT[p][m] * y[m];
            c->poly[cell][p] = acc;
        }
        c->urange[cell][0] = INFINITY;
        c->urange[cell][1] = -INFINITY;
        for (int q = 0; q <= DISK_DEG; q++) {
            const double *p = c->poly[cell], t = (double)q / DISK_DEG;
            double v = p[DISK_DEG - 1];
            for (int j = DISK_DEG - 2; j >= 0; j--)
                v = v * t + p[j];
            c->urange[cell][0] = fmin(c->urange[cell][0], v / b);
            c->urange[cell][1] = fmax(c->urange[cell][1], v / b);
        }
    }
    c->n = cells;
    free(s.psi);
    free(s.v);
#pragma omp critical(disk_arena)
    {
        c->next = bd->arena->head;
        bd->arena->head = c;
    }
    return c;
}

static double curve_value(const disk_curve *c, int cell, double t)
{
    const double *p = c->poly[cell];
    double q = p[DISK_DEG - 1];
    for (int j = DISK_DEG - 2; j >= 0; j--)
        q = q * t + p[j];
    return q;
}

/* ------------------------------------------------------------ the cells */

typedef enum { CELL_OUT, CELL_TRACE, CELL_PATCH } cell_kind;

static int covers(const node *n, void *ctx)
{
    return n->curve && n->curve->n > *(const int *)ctx;
}

/* Cell c of interval i: nothing of the disk there, a patch (through the
 * stencil it returns in idx), or not answerable (some ray between the nodes
 * may be near the annulus there, but the nodes' curves do not cover it). */
static cell_kind classify_cell(const builder *b, const node *nd, long lo, long hi, long i, const node *mid, int c,
                               long idx[STENCIL])
{
    const node *rays[3] = {&nd[i], &nd[i + 1], mid};
    double clo, chi;
    disk_cell_bounds(c, &clo, &chi);
    int valid = 0, with_data = 0;
    for (int k = 0; k < 3; k++)
        if (rays[k]->curve && clo < rays[k]->curve->end)
            valid = 1;
    if (!valid)
        return CELL_OUT; /* every ray has ended by then */
    /* near the annulus: the span of 1/r the three rays cover on the cell meets the band */
    const double band_lo = 1.0 / (b->disk_outer * BAND_MARGIN), band_hi = BAND_MARGIN / b->disk_inner;
    double ulo = INFINITY, uhi = -INFINITY;
    for (int k = 0; k < 3; k++) {
        const disk_curve *cv = rays[k]->curve;
        if (!cv || cv->n <= c)
            continue;
        ulo = fmin(ulo, cv->urange[c][0]);
        uhi = fmax(uhi, cv->urange[c][1]);
        with_data = 1;
    }
    const int near = ulo <= band_hi && uhi >= band_lo;
    if (!with_data)
        return CELL_TRACE;
    if (!near)
        return CELL_OUT;
    return pick_stencil(nd, lo, hi, i, idx, covers, &c) < DISK_DEG ? CELL_TRACE : CELL_PATCH;
}

/* The patch of cell c through the stencil idx of interval i (mid: its
 * check ray), with the span of 1/r its rays cover. */
static void fit_patch(const node *nd, long i, const node *mid, const long idx[STENCIL], int c, disk_patch *patch)
{
    const node *rays[3] = {&nd[i], &nd[i + 1], mid};
    patch->u_lo = INFINITY;
    patch->u_hi = -INFINITY;
    for (int k = 0; k < 3; k++)
        if (rays[k]->curve && rays[k]->curve->n > c) {
            patch->u_lo = fmin(patch->u_lo, rays[k]->curve->urange[c][0]);
            patch->u_hi = fmax(patch->u_hi, rays[k]->curve->urange[c][1]);
        }
    /* the rays between the three stray a little beyond their span */
    double pad = PATCH_SPAN_PAD * (patch->u_hi - patch->u_lo) + PATCH_SPAN_PAD * fabs(patch->u_hi);
    patch->u_lo -= pad;
    patch->u_hi += pad;
    const double u0 = nd[i].u, inv_w = 1.0 / (nd[i + 1].u - nd[i].u);
    double x[STENCIL], y[STENCIL], a[STENCIL];
    for (int k = 0; k < STENCIL; k++)
        x[k] = (nd[idx[k]].u - u0) * inv_w;
    for (int p = 0; p < DISK_DEG; p++) {
        for (int k = 0; k < STENCIL; k++)
            y[k] = nd[idx[k]].curve->poly[c][p];
        fit_polynomial(x, y, STENCIL, a);
        for (int k = 0; k < DISK_DEG; k++)
            patch->c[p][k] = a[k];
    }
}

/* The cells interval i may need: as far as its rays' curves reach. */
static int interval_cells(const node *nd, long i, const node *mid)
{
    int n = 0;
    const node *rays[3] = {&nd[i], &nd[i + 1], mid};
    for (int k = 0; k < 3; k++)
        if (rays[k]->curve && rays[k]->curve->n > n)
            n = rays[k]->curve->n;
    return n;
}

/* FNV-1a over a double's bits. */
static uint64_t mix(uint64_t h, double x)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    for (int k = 0; k < 8; k++) {
        h ^= (bits >> (8 * k)) & 0xff;
        h *= 1099511628211ull;
    }
    return h;
}

double disk_interval_error(const builder *b, const node *nd, long lo, long hi, long i, const node *mid,
                           disk_error_memo *memo)
{
    const disk_curve *mc = mid->curve;
    if (!mc)
        return -1;
    /* what the error depends on: the cells' kinds and stencils, the check
     * ray: the same as last round, the same error */
    int n = interval_cells(nd, i, mid);
    if (n > mc->n)
        n = mc->n;
    cell_kind *kinds = malloc((size_t)(n > 0 ? n : 1) * sizeof *kinds);
    long (*sten)[STENCIL] = malloc((size_t)(n > 0 ? n : 1) * sizeof *sten);
    if (!kinds || !sten) {
        free(kinds);
        free(sten);
        return MISSED; /* out of memory: the interval is halved, never passed unchecked */
    }
    uint64_t key = mix(mix(mix(14695981039346656037ull, mid->u), nd[i].u), nd[i + 1].u);
    for (int c = 0; c < n; c++) {
        kinds[c] = classify_cell(b, nd, lo, hi, i, mid, c, sten[c]);
        key = mix(key, (double)kinds[c]);
        if (kinds[c] == CELL_PATCH)
            for (int k = 0; k < STENCIL; k++)
                key = mix(key, nd[sten[c][k]].u);
    }
    if (memo && memo->valid && memo->key == key) {
        free(kinds);
        free(sten);
        return memo->err;
    }
    /* the patch at the check ray's abscissa is the stencil's Lagrange
     * combination of the nodes' own cells: no patch need be fitted */
    const double X = (mid->u - nd[i].u) / (nd[i + 1].u - nd[i].u), unit = bar_weight(mid->delta);
    const double inv_w = 1.0 / (nd[i + 1].u - nd[i].u);
    const double check_lo = 1.0 / (b->disk_outer * CHECK_MARGIN), check_hi = CHECK_MARGIN / b->disk_inner;
    double err = -1;
    for (int c = 0; c < n; c++) {
        double clo, chi, L[STENCIL];
        disk_cell_bounds(c, &clo, &chi);
        if (kinds[c] == CELL_PATCH) {
            double x[STENCIL];
            for (int k = 0; k < STENCIL; k++)
                x[k] = (nd[sten[c][k]].u - nd[i].u) * inv_w;
            for (int k = 0; k < STENCIL; k++) {
                L[k] = 1;
                for (int j = 0; j < STENCIL; j++)
                    if (j != k)
                        L[k] *= (X - x[j]) / (x[k] - x[j]);
            }
        }
        for (int s = 0; s < DISK_DEG; s++) {
            double t = (s + 0.5) / DISK_DEG, psi = clo + t * (chi - clo);
            if (psi >= mc->end || psi > mc->real)
                break;
            double v = curve_value(mc, c, t), u = v / mc->b;
            if (!(u >= check_lo && u <= check_hi))
                continue;
            /* a cell the check ray finds near the annulus must be answered */
            double e = 0; /* traced: as good as the tracer */
            if (kinds[c] == CELL_OUT) {
                e = MISSED;
            } else if (kinds[c] == CELL_PATCH) {
                double got = 0;
                for (int k = 0; k < STENCIL; k++)
                    got += L[k] * curve_value(nd[sten[c][k]].curve, c, t);
                e = fabs(got - v) / fabs(v);
            }
            e = e / unit / DISK_TOLERANCE_SCALE;
            if (e > err)
                err = e;
        }
    }
    free(kinds);
    free(sten);
    if (memo) {
        memo->valid = 1;
        memo->key = key;
        memo->err = err;
    }
    return err;
}

sr_status disk_interval_finish(const builder *b, const node *nd, long lo, long hi, long i, const node *mid,
                               sr_table *t, disk_span *span)
{
    int n = interval_cells(nd, i, mid);
    int32_t *slots = n > 0 ? malloc((size_t)n * sizeof *slots) : NULL;
    if (n > 0 && !slots)
        return SR_ENOMEM;
    int used = 0;
    for (int c = 0; c < n; c++) {
        disk_patch p;
        long idx[STENCIL];
        cell_kind kind = classify_cell(b, nd, lo, hi, i, mid, c, idx);
        slots[c] = kind == CELL_OUT ? DISK_OUT : DISK_TRACE;
        if (kind == CELL_PATCH) {
            fit_patch(nd, i, mid, idx, c, &p);
            if (t->n_patches % 256 == 0) {
                disk_patch *np = realloc(t->patch, (size_t)(t->n_patches + 256) * sizeof *np);
                if (!np) {
                    free(slots);
                    return SR_ENOMEM;
                }
                t->patch = np;
            }
            t->patch[t->n_patches] = p;
            slots[c] = (int32_t)t->n_patches++;
        }
        if (kind != CELL_OUT)
            used = c + 1;
    }
    if (used > 0) {
        int32_t *ns = realloc(t->disk_slot, (size_t)(t->n_slots + used) * sizeof *ns);
        if (!ns) {
            free(slots);
            return SR_ENOMEM;
        }
        t->disk_slot = ns;
        memcpy(t->disk_slot + t->n_slots, slots, (size_t)used * sizeof *slots);
    }
    *span = (disk_span){(int32_t)t->n_slots, used};
    t->n_slots += used;
    t->info.patches = t->n_patches;
    free(slots);
    return SR_OK;
}
