/* table_lookup.c — the deflection table's per-sample path: a direction's
 * edge tangent, its interval (a uniform cell over u, then a short binary
 * search), the interval's polynomial and one sincos, then the rotation in
 * the ray's own plane; and the fuller public form (sr_table_ray). Owns no
 * state. Must not: allocate, trace or lock (render.c calls it per sample;
 * docs/table.md, "The per-pixel pass").
 */
#include <math.h>
#include <string.h>

#include "pairs.h"
#include "table_impl.h"

#define PI_TABLE 3.14159265358979323846

/* The interval holding u among iv's, through its uniform lookup cells. */
static long find_in(const interval *iv, const int32_t *cell, long n_cells, double lo_u, double inv_cell, double u)
{
    long k = (long)((u - lo_u) * inv_cell);
    if (!(k >= 0))
        k = 0;
    if (k >= n_cells)
        k = n_cells - 1;
    long lo = cell[k], hi = cell[k + 1];
    while (lo < hi) { /* the last interval starting at or below u */
        long mid = (lo + hi + 1) / 2;
        if (iv[mid].u0 <= u)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

static const interval *find_interval(const sr_table *t, double u)
{
    return &t->iv[find_in(t->iv, t->cell, t->n_cells, t->u_lo, t->inv_cell, u)];
}

/* swept (and fate) as the table knows it at edge tangent tt, and the error
 * estimate of an escaped answer (NaN otherwise). */
static sr_ray_status table_swept(const sr_table *t, double tt, double *swept, sr_ray_reason *reason,
                                 double *estimate)
{
    *estimate = NAN;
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
    *estimate = iv->estimate;
    *reason = iv->estimate > SR_INACCURATE_RAD ? SR_REASON_INACCURATE
              : isinf(t->spec.sky_radius)      ? SR_REASON_TAIL
                                               : SR_REASON_SKY;
    return SR_RAY_ESCAPED;
}

/* sin and cos of a swept angle (swept angles stay below ~40 rad; beyond
 * 1e6, libm's): Cody-Waite reduction by pi/2 in two parts (fdlibm's
 * pio2_1, pio2_1t: exact to ~1e-25 here), then fdlibm's __kernel_sin and
 * __kernel_cos polynomials on |r| <= pi/4. Matches libm to 1.1e-16 over
 * [-50, 50] (measured on 2e7 points) in ~60% of its time: one sincos is a
 * sizeable share of a pixel. */
static inline __attribute__((always_inline)) void sincos_swept(double x, double *sin_x, double *cos_x)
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

/* sr_table_sample with the answer's error estimate. */
static sr_ray_status sample_one(const sr_table *t, const double e1[3], const double d[3], double sky[3],
                                double *swept, sr_ray_reason *reason, double *estimate)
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
        *estimate = 0; /* straight lines are exact */
        st = SR_RAY_ESCAPED;
    } else {
        st = table_swept(t, edge_tangent(t, n_r, n_perp), swept, reason, estimate);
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

sr_ray_status sr_table_sample(const sr_table *t, const double e1[3], const double d[3], double sky[3],
                              double *swept, sr_ray_reason *reason)
{
    double estimate;
    return sample_one(t, e1, d, sky, swept, reason, &estimate);
}

/* The batched form of sr_table_sample, stage by stage over the batch: a
 * sample is one long chain of dependent steps (sqrt, divide, log, search,
 * polynomial, sincos, divide) that keeps the CPU waiting; run one stage for
 * many samples at once and their chains overlap. Same results, bit for bit. */
static int crossings_of(const sr_table *t, const double e1[3], double e2z, double tt, sr_ray_status status,
                        double swept, double u, long k, double b, sr_crossing *out);
static double impact_of(const sr_table *t, double n_perp);

/* Does a ray that swept less than half a turn end on the eye's side of the
 * plane z = 0? Its height along the path, z(psi) = e1z cos psi + e2z sin psi,
 * is a sinusoid, whose zeros lie half a turn apart: at most one falls within
 * the path, and then the two ends differ in sign. Same sign, clear of
 * rounding at both ends: no crossing, and no atan2 to find it (most sky
 * samples of an inclined eye; sr_plane_first_crossing decides the rest). */
static int stays_on_eyes_side(double e1z, double end_z, double swept)
{
    const double clear = 1e-9;
    return swept < 3.0 && ((e1z > clear && end_z > clear) || (e1z < -clear && end_z < -clear));
}

/* The batch's stages; disk non-NULL adds the crossings stage (its inputs,
 * the geometry and edge tangents, already at hand). */
static void sample_batch(const sr_table *t, const double e1[3], int n, const double (*d)[3], double (*sky)[3],
                         double *swept, sr_ray_status *status, double *worst, sr_table_disk_batch *disk,
                         double (*stretch)[2])
{
    double n_r[SR_TABLE_BATCH], n_perp[SR_TABLE_BATCH], e2[SR_TABLE_BATCH][3], u[SR_TABLE_BATCH];
    double tt[SR_TABLE_BATCH];
    long ivk[SR_TABLE_BATCH];
    for (int k = 0; k < n; k++) {
        n_r[k] = dot3(d[k], e1);
        for (int i = 0; i < 3; i++)
            e2[k][i] = d[k][i] - n_r[k] * e1[i];
    }
    for (int k = 0; k < n; k += 2) {
        const int j = k + 1 < n ? k + 1 : k; /* an odd batch's last pair: the same sample twice */
        sqrt2(dot3(e2[k], e2[k]), dot3(e2[j], e2[j]), &n_perp[k], &n_perp[j]);
    }
    if (t->flat) {
        for (int k = 0; k < n; k++) {
            swept[k] = flat_swept(t, n_r[k], n_perp[k]);
            status[k] = SR_RAY_ESCAPED;
            if (stretch) /* exact for a sky at infinity; a near sky's is taken as the same */
                stretch[k][0] = 1.0;
        }
        if (n > 0 && !(*worst >= 0))
            *worst = 0; /* straight lines are exact */
    } else {
        for (int k = 0; k < n; k += 2) { /* edge_tangent, two at a time */
            const int j = k + 1 < n ? k + 1 : k;
            double a0, b0, a1, b1;
            edge_tangent_parts(t, n_r[k], n_perp[k], &a0, &b0);
            edge_tangent_parts(t, n_r[j], n_perp[j], &a1, &b1);
            divide2(a0, b0, a1, b1, &tt[k], &tt[j]);
        }
        for (int k = 0; k < n; k++) {
            status[k] = !(tt[k] > -t->t_decided) ? SR_RAY_CAPTURED
                        : tt[k] < t->t_first     ? SR_RAY_UNDECIDED
                                                 : SR_RAY_ESCAPED;
            u[k] = tt[k];
        }
        for (int k = 0; k < n; k++)
            if (status[k] == SR_RAY_ESCAPED)
                u[k] = log(u[k]);
        for (int k = 0; k < n; k++)
            if (status[k] == SR_RAY_ESCAPED) {
                ivk[k] = find_in(t->iv, t->cell, t->n_cells, t->u_lo, t->inv_cell, u[k]);
                const interval *iv = &t->iv[ivk[k]];
                status[k] = iv->status;
                if (iv->status == SR_RAY_ESCAPED) {
                    const double x = (u[k] - iv->u0) * iv->inv_w;
                    swept[k] = poly_eval(iv, x);
                    if (iv->estimate > *worst)
                        *worst = iv->estimate;
                    if (stretch) /* |dswept/dbeta| = |dswept/du| / sin eps, sin eps = 2 tt / (1 + tt^2) */
                        stretch[k][0] = fabs(poly_slope(iv, x) * iv->inv_w * (1.0 + tt[k] * tt[k]) / (2.0 * tt[k]));
                }
            }
    }
    double sn[SR_TABLE_BATCH], cs[SR_TABLE_BATCH], np[SR_TABLE_BATCH];
    for (int k = 0; k < n; k++) {
        sn[k] = cs[k] = 0;
        np[k] = 1; /* a lane the rotation ignores */
        if (status[k] != SR_RAY_ESCAPED) {
            swept[k] = 0; /* defined, though nothing reads it */
            if (stretch)
                stretch[k][0] = stretch[k][1] = 0.0;
        } else {
            sincos_swept(swept[k], &sn[k], &cs[k]);
            if (n_perp[k] > 0)
                np[k] = n_perp[k];
            else
                sn[k] = 0.0;
        }
    }
    for (int k = 0; k < n; k += 2) { /* s / n_perp, two at a time */
        const int j = k + 1 < n ? k + 1 : k;
        divide2(sn[k], np[k], sn[j], np[j], &sn[k], &sn[j]);
    }
    for (int k = 0; k < n; k++)
        if (status[k] == SR_RAY_ESCAPED) {
            for (int i = 0; i < 3; i++)
                sky[k][i] = cs[k] * e1[i] + sn[k] * e2[k][i];
            if (stretch) /* turning the plane about e1 moves d by sin beta, the sky point by |sin swept| */
                stretch[k][1] = fabs(sn[k]);
        }
    if (!disk)
        return;
    for (int k = 0; k < n; k++) {
        disk->b[k] = impact_of(t, n_perp[k]);
        disk->n[k] = t->flat || !t->spec.disk || !(n_perp[k] > 0) ||
                             (status[k] == SR_RAY_ESCAPED && stays_on_eyes_side(e1[2], sky[k][2], swept[k]))
                         ? 0
                         : crossings_of(t, e1, e2[k][2] / n_perp[k], tt[k], status[k], swept[k], u[k], ivk[k],
                                        disk->b[k], disk->crossing[k]);
    }
}

/* The crossings of a ray whose geometry is known: e1 and e2z (the z part
 * of its unit direction across e1), its edge tangent tt, fate, swept angle
 * and impact parameter b; escaped, also its abscissa u and interval k (the
 * sky's lookup found them). See sr_table_crossings. */
static int crossings_of(const sr_table *t, const double e1[3], double e2z, double tt, sr_ray_status status,
                        double swept, double u, long k, double b, sr_crossing *out)
{
    const double psi0 = sr_plane_first_crossing(e1[2], e2z);
    if (isnan(psi0))
        return 0;
    double end;
    const interval *iv;
    const disk_span *span;
    int captured = 0;
    if (status == SR_RAY_ESCAPED) {
        if (!(psi0 < swept))
            return 0;
        iv = &t->iv[k];
        span = &t->disk_iv[k];
        end = swept;
    } else if (status == SR_RAY_CAPTURED && t->n_civ > 0 && tt < -t->t_decided) {
        u = log(-tt);
        k = find_in(t->civ, t->ccell, t->n_ccells, t->c_lo, t->c_inv_cell, u);
        iv = &t->civ[k];
        if (iv->status != SR_RAY_CAPTURED)
            return 0;
        span = &t->disk_civ[k];
        end = t->c_end[k];
        captured = 1;
    } else {
        return 0; /* the knife edge, failed rays: no disk is claimed */
    }
    const double X = (u - iv->u0) * iv->inv_w, v_photon = b / (SR_PHOTON_SPHERE * t->spec.rg);
    const double u_outer = 1.0 / t->spec.disk_outer, u_inner = 1.0 / t->spec.disk_inner;
    int n = 0;
    for (double psi = psi0; psi < end && n < SR_MAX_CROSSINGS; psi += 3.14159265358979323846) {
        double tc;
        int c = disk_cell(psi, &tc);
        int32_t slot = c < span->n ? t->disk_slot[span->first + c] : DISK_OUT;
        if (slot == DISK_TRACE)
            return -1;
        double r = NAN;
        if (slot >= 0 && t->patch[slot].u_hi >= u_outer && t->patch[slot].u_lo <= u_inner) {
            double v = disk_patch_eval(&t->patch[slot], X, tc);
            if (captured && v > v_photon)
                break; /* the ray fell below the photon sphere before it got here */
            r = b / v;
        }
        out[n++] = (sr_crossing){psi, r};
    }
    return n;
}

static double impact_of(const sr_table *t, double n_perp)
{
    return t->r0 * n_perp / t->lapse0;
}

void sr_table_sample_batch(const sr_table *t, const double e1[3], int n, const double (*d)[3],
                           double (*sky)[3], double *swept, sr_ray_status *status, double *worst,
                           double (*stretch)[2])
{
    sample_batch(t, e1, n, d, sky, swept, status, worst, NULL, stretch);
}

void sr_table_sample_batch_disk(const sr_table *t, const double e1[3], int n, const double (*d)[3],
                                double (*sky)[3], double *swept, sr_ray_status *status, double *worst,
                                sr_table_disk_batch *disk, double (*stretch)[2])
{
    sample_batch(t, e1, n, d, sky, swept, status, worst, disk, stretch);
}

int sr_table_crossings(const sr_table *t, const double e1[3], const double d[3], sr_ray_status status,
                       double swept, sr_crossing *out, double *b)
{
    double n_r = dot3(d, e1), e2[3];
    for (int i = 0; i < 3; i++)
        e2[i] = d[i] - n_r * e1[i];
    double n_perp = sqrt(dot3(e2, e2));
    *b = impact_of(t, n_perp);
    if (!t->spec.disk || t->flat || !(n_perp > 0))
        return 0;
    double tt = edge_tangent(t, n_r, n_perp), u = 0;
    long k = 0;
    if (status == SR_RAY_ESCAPED) {
        u = log(tt);
        k = find_in(t->iv, t->cell, t->n_cells, t->u_lo, t->inv_cell, u);
    }
    return crossings_of(t, e1, e2[2] / n_perp, tt, status, swept, u, k, *b, out);
}

int sr_table_ray(const sr_table *t, const double position[3], const double direction[3], sr_ray_result *out)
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
    out->status = sample_one(t, e1, d, out->sky, &out->swept, &out->reason, &out->error_estimate);
    if (out->status != SR_RAY_ESCAPED)
        out->sky[0] = out->sky[1] = out->sky[2] = NAN;
    if (t->spec.disk) {
        double b;
        int n = sr_table_crossings(t, e1, d, out->status, out->swept, out->crossing, &b);
        out->n_crossings = n > 0 ? n : 0;
        if (n < 0)
            return -1;
    }
    return 0;
}

void sr_table_derive_inversion(sr_table *t)
{
    t->beta_c_of_lookups = atan2(t->sin_bc, t->cos_bc);
    t->u_decided = log(t->t_decided);
    long k = 0;
    while (k < t->n_iv && (t->iv[k].status != SR_RAY_ESCAPED || !(t->iv[k].u0 >= t->u_decided)))
        k++;
    t->first_decided = k;
}

void sr_table_get_info(const sr_table *t, sr_table_info *info)
{
    *info = t->info;
}

const sr_table_spec *sr_table_get_spec(const sr_table *t)
{
    return &t->spec;
}

/* ------------------------------------------------------- point stars
 * A star is a point, so its images are found by inverting the table: the
 * beta whose ray sweeps a given angle, and there the slope dswept/dbeta that
 * the magnification needs (stars.c). */

/* Straight lines: swept and its slope by central differences (swept is
 * smooth and the answer is only a magnification). */
static void flat_swept_slope(const sr_table *t, double beta, double *swept, double *slope)
{
    const double h = 1e-7;
    *swept = flat_swept(t, -cos(beta), sin(beta));
    *slope = (flat_swept(t, -cos(beta + h), sin(beta + h)) - flat_swept(t, -cos(beta - h), sin(beta - h))) / (2 * h);
}

/* swept and dswept/du at u = ln tan((beta - beta_c)/2); -1 unless escaped. */
static int swept_at_u(const sr_table *t, double u, double *swept, double *dswept_du)
{
    if (!(u >= t->u_decided) || !(exp(u) >= t->t_first))
        return -1;
    const interval *iv = find_interval(t, u);
    if (iv->status != SR_RAY_ESCAPED)
        return -1;
    const double x = (u - iv->u0) * iv->inv_w;
    *swept = poly_eval(iv, x);
    *dswept_du = poly_slope(iv, x) * iv->inv_w;
    return 0;
}

int sr_table_swept_slope(const sr_table *t, double beta, double *swept, double *slope)
{
    if (t->flat) {
        flat_swept_slope(t, beta, swept, slope);
        return 0;
    }
    const double beta_c = t->beta_c_of_lookups, eps = beta - beta_c;
    double dsdu;
    if (!(eps > 0) || swept_at_u(t, log(tan(0.5 * eps)), swept, &dsdu) != 0)
        return -1;
    *slope = dsdu / sin(eps); /* du/dbeta = 1 / sin eps */
    return 0;
}

int sr_table_beta_for_swept(const sr_table *t, double target, double *beta)
{
    if (t->flat) { /* swept falls from pi (beta = 0) to 0 (beta = pi): bisect */
        double lo = 0, hi = PI_TABLE;
        for (int it = 0; it < 200 && hi - lo > 1e-15; it++) {
            double mid = 0.5 * (lo + hi), s, d;
            flat_swept_slope(t, mid, &s, &d);
            if (s > target)
                lo = mid;
            else
                hi = mid;
        }
        *beta = 0.5 * (lo + hi);
        return target > 0 && target < PI_TABLE ? 0 : -1;
    }
    /* swept falls with u, interval by interval: the interval whose start is
     * at or above target and whose end below it, by bisection on the
     * intervals' first coefficients (swept at their starts), then Newton's
     * steps on its polynomial over x in [0, 1], kept inside a bracket */
    const long k0 = t->first_decided, n = t->n_iv;
    if (k0 >= n || !(target < t->iv[k0].c[0]) || !(target >= 0))
        return -1; /* nearer the edge than the table resolves, or not a swept angle */
    long lo_k = k0, hi_k = n - 1;
    while (lo_k < hi_k) { /* the last escaped interval starting at or above target */
        long mid = (lo_k + hi_k + 1) / 2;
        if (t->iv[mid].status == SR_RAY_ESCAPED && t->iv[mid].c[0] >= target)
            lo_k = mid;
        else
            hi_k = mid - 1;
    }
    const interval *iv = &t->iv[lo_k];
    const double start = iv->c[0], end = poly_eval(iv, 1.0);
    /* from the chord's root: swept is nearly linear in u across one interval */
    double a = 0, b = 1, x = start > end ? (start - target) / (start - end) : 0.5;
    if (!(x > 0 && x < 1))
        x = 0.5;
    if (end > target) /* past the last interval's end (beta = pi sweeps 0): the end itself */
        x = 1, a = b = 1;
    for (int it = 0; it < 60 && b - a > 1e-15; it++) {
        double sw = poly_eval(iv, x), d = 0;
        for (int k = STENCIL - 1; k >= 1; k--)
            d = d * x + k * iv->c[k];
        if (sw == target)
            break;
        if (sw > target)
            a = x;
        else
            b = x;
        double next = d < 0 ? x - (sw - target) / d : 0.5 * (a + b);
        if (!(next > a && next < b))
            next = 0.5 * (a + b);
        const double step = fabs(next - x);
        x = next;
        if (step <= 1e-15) /* converged: Newton's last step is below x's rounding */
            break;
    }
    const double beta_c = t->beta_c_of_lookups, u = iv->u0 + x / iv->inv_w;
    *beta = beta_c + 2.0 * atan(exp(u));
    return 0;
}

uint64_t sr_table_serial(const sr_table *t) { return t->serial; }
