/* test_exact.c — the closed-form reference `exact` (sr_exact_swept) against
 * an independent long-double quadrature of the same orbit integral, the
 * weak-field series, Bozza's strong-deflection limit and flat space; fates
 * against the physics. Prints its error table and the cost per call. */
#include "check.h"
#include "symray.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

typedef long double ld;

#define PI_L 3.141592653589793238462643383279502884L
/* The knife edge exact.c documents: |b/b_c - 1| <= 1e-15 is undecided where
 * the fate hangs on the sign of b - b_c. */
#define KNIFE 1e-15

/* ============================================================ quadrature
 *
 * The same integral, computed without elliptic integrals: in x = rg/r,
 * swept = integral of dx / sqrt(Q(x)), Q = x^3 - x^2 + c, c = rg^2/b^2.
 * Around the photon sphere, in s = 2/3 - x, Q = s^2 - s^3 - eta with
 * eta = 4/27 - c = (4 b^2 - 27 rg^2) / (27 b^2), formed exactly below.
 * With a turning point v1 (v = x or s), Q = |v - v1| H(v) exactly, with
 * H(v) = v (1 - v - v1) + v1 (1 - v1) (polynomial division, no c needed),
 * and v = v1 -+ w^2 removes the inverse square root: dv/sqrt(Q) = 2 dw/sqrt(H).
 * Near b_c, H(s1 + w^2) ~ 2 s1 + w^2 is nearly singular at w = 0; w = a sinh t
 * with a^2 = (2 s1 - 3 s1^2)/(1 - 3 s1) makes it smooth. Without a turning
 * point (b < b_c), s = kappa sinh t, kappa^2 = -eta, does the same:
 * ds/sqrt(Q) = dt / sqrt(1 - kappa sinh^3 t / cosh^2 t). The sky at infinity
 * is just x = 0: every integrand is bounded and analytic on a finite
 * interval, and tanh-sinh quadrature converges double-exponentially. */

typedef ld (*integrand_fn)(ld t, const void *ctx);

/* Integral of f over [a, b] by tanh-sinh quadrature (Takahashi & Mori 1974):
 * t = c + h tanh(pi/2 sinh tau), step halved until two levels agree.
 * *err gets the last difference between levels. */
static ld tanh_sinh(integrand_fn f, const void *ctx, ld a, ld b, ld *err)
{
    const ld TMAX = 4.0L; /* weights below 1e-37 beyond */
    const ld c = 0.5L * (a + b), hw = 0.5L * (b - a);
    if (hw == 0) {
        *err = 0;
        return 0;
    }
    ld step = 0.25L;
    ld sum = 0.5L * PI_L * f(c, ctx);
    for (int k = 1; k * step <= TMAX; k++) {
        const ld tau = k * step, u = 0.5L * PI_L * sinhl(tau);
        const ld w = 0.5L * PI_L * coshl(tau) / (coshl(u) * coshl(u));
        const ld d = hw * 2.0L / (expl(2.0L * u) + 1.0L); /* distance to the end */
        sum += w * (f(a + d, ctx) + f(b - d, ctx));
    }
    ld prev = hw * step * sum;
    for (int level = 1; level <= 10; level++) {
        step *= 0.5L;
        for (int k = 1; k * step <= TMAX; k += 2) {
            const ld tau = k * step, u = 0.5L * PI_L * sinhl(tau);
            const ld w = 0.5L * PI_L * coshl(tau) / (coshl(u) * coshl(u));
            const ld d = hw * 2.0L / (expl(2.0L * u) + 1.0L);
            sum += w * (f(a + d, ctx) + f(b - d, ctx));
        }
        const ld cur = hw * step * sum;
        *err = fabsl(cur - prev);
        if (level >= 3 && *err <= 1e-18L * fabsl(cur))
            return cur;
        prev = cur;
    }
    return prev;
}

typedef struct {
    ld v1;   /* turning point (x1 or s1) */
    ld sign; /* v = v1 + sign w^2 */
    ld a;    /* sinh scale (0: none) */
    ld kappa;
} quad_ctx;

static ld h_factor(ld v, ld v1)
{
    return v * (1 - v - v1) + v1 * (1 - v1);
}

static ld f_turn_w(ld w, const void *p) /* 2 / sqrt(H(v1 + sign w^2)) */
{
    const quad_ctx *q = p;
    return 2.0L / sqrtl(h_factor(q->v1 + q->sign * w * w, q->v1));
}

static ld f_turn_sinh(ld t, const void *p) /* w = a sinh t */
{
    const quad_ctx *q = p;
    const ld w = q->a * sinhl(t);
    return 2.0L * q->a * coshl(t) / sqrtl(h_factor(q->v1 + w * w, q->v1));
}

static ld f_plain(ld x, const void *p) /* 1/sqrt(Q(x)), Q = x^3 - x^2 + c, away from its roots */
{
    const quad_ctx *q = p;
    return 1.0L / sqrtl(x * x * x - x * x + q->kappa);
}

static ld f_free(ld t, const void *p) /* s = kappa sinh t, no turning point */
{
    const quad_ctx *q = p;
    const ld sh = sinhl(t), ch = coshl(t);
    return 1.0L / sqrtl(1.0L - q->kappa * sh * sh * sh / (ch * ch));
}

/* Root of v^2 (1 - v) = k in (0, 1/3] by Newton from sqrt(k) (convex there). */
static ld turning_root(ld k)
{
    ld v = sqrtl(k);
    for (int i = 0; i < 200; i++) {
        const ld g = v * v * (1 - v) - k, dg = v * (2 - 3 * v);
        const ld dv = g / dg;
        v -= dv;
        if (fabsl(dv) <= 1e-21L * v)
            break;
    }
    return v;
}

/* 4 b^2 - 27 rg^2 in long double, exact up to ~1e-27 b^2: each double is
 * split into its top 26 and low 27 mantissa bits (by masking, which no
 * compiler contraction can disturb, unlike Veltkamp's a*(2^27+1) trick), so
 * every partial product fits long double's 64 bits exactly. */
static void split(double a, double *hi, double *lo)
{
    uint64_t u;
    memcpy(&u, &a, sizeof u);
    u &= ~((UINT64_C(1) << 27) - 1);
    memcpy(hi, &u, sizeof u);
    *lo = a - *hi; /* exact */
}

static ld critical_excess_ld(double b, double rg)
{
    double bh, bl, gh, gl;
    split(b, &bh, &bl);
    split(rg, &gh, &gl);
    const ld t0 = 4.0L * bh * bh - 27.0L * gh * gh;
    const ld t1 = 8.0L * bh * bl - 54.0L * gh * gl;
    const ld t2 = 4.0L * bl * bl - 27.0L * gl * gl;
    return t0 + t1 + t2;
}

enum { FATE_ESCAPED, FATE_CAPTURED, FATE_KNIFE };

typedef struct {
    int fate;
    ld swept;
    ld err;   /* quadrature's own estimate */
    ld delta; /* b/b_c - 1 */
    ld dq;    /* 1/sqrt(Q) at the observer: d swept / d x0 */
} quad_result;

static ld x_of(double rg, double r)
{
    return isinf(r) ? 0.0L : (ld)rg / (ld)r;
}
static ld s_of(double rg, double r) /* 2/3 - rg/r, exact numerator */
{
    return isinf(r) ? 2.0L / 3.0L : ((ld)2 * r - (ld)3 * rg) / ((ld)3 * r);
}

/* Fate by physics, swept by quadrature (valid inputs, rg > 0). */
static quad_result quad_swept(double rg, double r0, double R, double b, int outgoing)
{
    quad_result res = {FATE_ESCAPED, 0, 0, 0, 0};
    const ld n = critical_excess_ld(b, rg); /* 4 (b^2 - b_c^2) */
    const ld bc = sqrtl(27.0L) / 2.0L * rg;
    res.delta = n / (4.0L * bc * ((ld)b + bc));
    const int inside = (ld)2 * r0 <= (ld)3 * rg;
    const int sign_dependent = outgoing ? inside : !inside;
    if (sign_dependent && fabsl(res.delta) <= KNIFE) {
        res.fate = FATE_KNIFE;
        return res;
    }
    if (outgoing && inside && n > 0) {
        /* It turns at an apoapsis x_a inside the photon sphere (Q(2/3) =
         * c - 4/27 < 0 <= Q(x0), found by bisection) and falls, unless the
         * sky sphere lies below x_a: then the plain integrand is finite on
         * [xR, x0] (the tanh-sinh rule copes with an end near x_a). */
        const ld c = (ld)rg * rg / ((ld)b * b), x0 = x_of(rg, r0), xr = x_of(rg, R);
        ld lo = 2.0L / 3.0L, hi = x0;
        for (int i = 0; i < 200; i++) {
            const ld mid = 0.5L * (lo + hi);
            if (mid * mid * mid - mid * mid + c < 0)
                lo = mid;
            else
                hi = mid;
        }
        if (xr < hi) {
            res.fate = FATE_CAPTURED;
            return res;
        }
        quad_ctx q = {0, 0, 0, c};
        ld e1 = 0;
        res.swept = tanh_sinh(f_plain, &q, xr, x0, &e1);
        res.err = e1;
        res.dq = 1.0L / sqrtl(x0 * x0 * x0 - x0 * x0 + c);
        return res;
    }
    if (!outgoing && (inside || n < 0)) {
        res.fate = FATE_CAPTURED;
        return res;
    }
    const ld c = (ld)rg * rg / ((ld)b * b), eta = n / (27.0L * (ld)b * b);
    const ld x0 = x_of(rg, r0), xr = x_of(rg, R), s0 = s_of(rg, r0), sr = s_of(rg, R);
    res.dq = 1.0L / sqrtl(s0 * s0 * (1 - s0) - eta);
    quad_ctx q = {0, 0, 0, 0};
    ld e1 = 0, e2 = 0;
    if (n > 0 && c < 2.0L / 27.0L) { /* periapsis x1 < 1/3: x form, v = x1 - w^2 */
        q.v1 = turning_root(c);
        q.sign = -1;
        const ld w0 = sqrtl(fmaxl(q.v1 - x0, 0)), wr = sqrtl(fmaxl(q.v1 - xr, 0));
        if (outgoing)
            res.swept = tanh_sinh(f_turn_w, &q, w0, wr, &e1);
        else
            res.swept = tanh_sinh(f_turn_w, &q, 0, w0, &e1) + tanh_sinh(f_turn_w, &q, 0, wr, &e2);
    } else if (n > 0) { /* periapsis near the photon sphere: s form, v = s1 + w^2 */
        q.v1 = turning_root(eta);
        q.sign = 1;
        const ld w0 = sqrtl(fmaxl(s0 - q.v1, 0)), wr = sqrtl(fmaxl(sr - q.v1, 0));
        integrand_fn f = f_turn_w;
        ld t0 = w0, tr = wr;
        if (q.v1 < 0.05L) {
            q.a = sqrtl((2 * q.v1 - 3 * q.v1 * q.v1) / (1 - 3 * q.v1));
            f = f_turn_sinh;
            t0 = asinhl(w0 / q.a);
            tr = asinhl(wr / q.a);
        }
        if (outgoing)
            res.swept = tanh_sinh(f, &q, t0, tr, &e1);
        else
            res.swept = tanh_sinh(f, &q, 0, t0, &e1) + tanh_sinh(f, &q, 0, tr, &e2);
    } else { /* b < b_c, outgoing: no turning point */
        q.kappa = sqrtl(-eta);
        res.swept = tanh_sinh(f_free, &q, asinhl(s0 / q.kappa), asinhl(sr / q.kappa), &e1);
    }
    res.err = e1 + e2;
    return res;
}

/* ============================================================= helpers */

static double b_max(double rg, double r0)
{
    return r0 / sqrt(1.0 - rg / r0);
}

static int valid_b(double rg, double r0, double b)
{
    return (ld)b * b * ((ld)r0 - rg) <= (ld)r0 * r0 * r0;
}

static sr_ray_status expected_status(int fate)
{
    return fate == FATE_ESCAPED ? SR_RAY_ESCAPED : fate == FATE_CAPTURED ? SR_RAY_CAPTURED : SR_RAY_UNDECIDED;
}

/* ======================================================= the broad grid */

/* Error table: direction x (b < b_c, b > b_c) x |delta| band x sky. */
enum { BANDS = 5 };
static const char *band_name[BANDS] = {"|d|>0.1", "1e-1..1e-4", "1e-4..1e-8", "1e-8..1e-13", "cond(r0)"};

typedef struct {
    long n;
    double max_err;
    double at_rg, at_r0, at_R, at_b;
} cell;

/* launches whose bound the r0-conditioning widens by > 1e-13 (nearly tangent
 * ones, see grid_tolerance) get their own row: "cond(r0)" */
static ld tangent_term(const quad_result *q, double rg, double r0)
{
    return 8.0L * DBL_EPSILON * ((ld)rg / r0) * q->dq;
}

static int band_of(const quad_result *q, double rg, double r0)
{
    const ld d = fabsl(q->delta);
    if (tangent_term(q, rg, r0) > 1e-13L)
        return 4;
    return d > 0.1L ? 0 : d > 1e-4L ? 1 : d > 1e-8L ? 2 : 3;
}

/* The bound asserted per ray. exact.c forms b^2 - b_c^2 exactly and the
 * quadrature to ~1e-27 b^2, so both evaluate the same function of the same
 * double b: the ~1/delta condition number in b never multiplies an input
 * rounding here, only the quadrature's residual error in 4 b^2 - 27 rg^2,
 * which changes swept by about |d swept / d ln delta| <= ~1 times its
 * relative size (the cond term below; < 1e-14 for |delta| >= 1e-13).
 * What does remain is the conditioning in the observer's radius: swept
 * starts at x0 = rg/r0, d swept/d x0 = 1/sqrt(Q(x0)), which grows without
 * bound for a launch nearly tangent to the orbit (b -> b_max(r0)), and each
 * side forms x_b - x0 with its own rounding (exact.c's ~2 eps x0). So the
 * honest bound is 1e-12 + 8 eps x0 / sqrt(Q(x0)) + quadrature estimate. */
static double grid_tolerance(const quad_result *q, double rg, double r0, double b)
{
    const ld n_err = 1e-27L * (ld)b * b / fabsl(4.0L * ((ld)b * b - 6.75L * rg * rg));
    return (double)(1e-12L + n_err + tangent_term(q, rg, r0) + 10 * q->err);
}

TEST(matches_quadrature_on_a_broad_grid)
{
    static const double rgs[] = {1.0, 10.0, 0.37};
    static const double r0s[] = {1.05, 1.2, 1.4, 1.49, 1.5,  1.51,  1.6,
                                 2.0,  3.0, 5.0, 10.0, 30.0, 100.0, 1000.0};
    static const double deltas[] = {1e-1, 3e-2, 1e-2, 1e-3,  1e-4,  1e-5,  1e-6,
                                    1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13};
    static const double plain_b[] = {1e-3, 0.5, 1.0, 2.0, 2.5, 2.7, 3.0, 4.0, 6.0, 10.0, 30.0, 100.0, 1000.0};
    cell table[2][2][BANDS][2] = {0};
    long rays = 0, escaped = 0, captured = 0, undecided = 0, fate_bad = 0;
    double worst_ratio = 0;
    ld worst_quad = 0; /* the quadrature's own convergence estimate */
    for (size_t ig = 0; ig < sizeof rgs / sizeof *rgs; ig++)
        for (size_t io = 0; io < sizeof r0s / sizeof *r0s; io++) {
            const double rg = rgs[ig], r0 = r0s[io] * rg;
            const double skies[] = {r0 * 1.01, r0 * 2.0, 1000.0 * rg, INFINITY};
            double bs[64];
            int nb = 0;
            const double bc = SR_CRITICAL_B * rg;
            for (size_t i = 0; i < sizeof deltas / sizeof *deltas; i++) {
                bs[nb++] = bc * (1.0 + deltas[i]);
                bs[nb++] = bc * (1.0 - deltas[i]);
            }
            for (size_t i = 0; i < sizeof plain_b / sizeof *plain_b; i++)
                bs[nb++] = plain_b[i] * rg;
            bs[nb++] = b_max(rg, r0) * (1.0 - 1e-3); /* nearly tangent launches */
            bs[nb++] = b_max(rg, r0) * (1.0 - 1e-9);
            for (int ib = 0; ib < nb; ib++)
                for (int is = 0; is < 4; is++)
                    for (int out = 0; out <= 1; out++) {
                        const double b = bs[ib], R = skies[is];
                        if (!(R > r0) || !valid_b(rg, r0, b))
                            continue;
                        const quad_result q = quad_swept(rg, r0, R, b, out);
                        double swept = -1.0;
                        const sr_ray_status st = sr_exact_swept(rg, r0, R, b, out, &swept);
                        rays++;
                        if (st != expected_status(q.fate)) {
                            fate_bad++;
                            fprintf(stderr,
                                    "fate: rg %g r0 %.17g R %g b %.17g out %d: %s, want %s (delta %Lg)\n", rg,
                                    r0, R, b, out, sr_ray_status_name(st), sr_ray_status_name(expected_status(q.fate)),
                                    q.delta);
                            continue;
                        }
                        if (st == SR_RAY_CAPTURED)
                            captured++;
                        if (st == SR_RAY_UNDECIDED)
                            undecided++;
                        if (st != SR_RAY_ESCAPED)
                            continue;
                        escaped++;
                        if (q.err > worst_quad)
                            worst_quad = q.err;
                        const double err = fabs((double)((ld)swept - q.swept));
                        const double tol = grid_tolerance(&q, rg, r0, b);
                        if (!(err <= tol))
                            fprintf(stderr,
                                    "rg %g r0 %.17g R %.17g b %.17g out %d delta %Lg: "
                                    "exact %.17g quad %.17Lg err %.3g tol %.3g\n",
                                    rg, r0, R, b, out, q.delta, swept, q.swept, err, tol);
                        CHECK(err <= tol);
                        if (err / tol > worst_ratio)
                            worst_ratio = err / tol;
                        cell *c = &table[out][q.delta > 0][band_of(&q, rg, r0)][isinf(R)];
                        c->n++;
                        if (err > c->max_err) {
                            c->max_err = err;
                            c->at_rg = rg;
                            c->at_r0 = r0;
                            c->at_R = R;
                            c->at_b = b;
                        }
                    }
        }
    CHECK(fate_bad == 0);
    CHECK(worst_quad < 1e-15L); /* the reference converged */
    printf("  %ld rays: %ld escaped, %ld captured, %ld undecided; max err/bound %.3f; "
           "quadrature converged to %.1Le; |exact - quadrature|:\n",
           rays, escaped, captured, undecided, worst_ratio, worst_quad);
    printf("  %-8s %-7s %-12s %-6s %6s %10s   worst at (rg, r0, R, b)\n", "dir", "b", "|delta|", "sky",
           "rays", "max err");
    for (int out = 0; out <= 1; out++)
        for (int above = 0; above <= 1; above++)
            for (int band = 0; band < BANDS; band++)
                for (int inf = 0; inf <= 1; inf++) {
                    const cell *c = &table[out][above][band][inf];
                    if (!c->n)
                        continue;
                    printf("  %-8s %-7s %-12s %-6s %6ld %10.2e   (%g, %g, %g, %.12g)\n", out ? "out" : "in",
                           above ? "> b_c" : "< b_c", band_name[band], inf ? "inf" : "finite", c->n,
                           c->max_err, c->at_rg, c->at_r0, c->at_R, c->at_b);
                }
}

/* Seeded random rays over the whole domain (log-uniform rg, r0 - rg,
 * R - r0, |delta|, distance from tangency), same bound as the grid. */
static unsigned long long rng_state = 0x9e3779b97f4a7c15ull;
static double uniform(void) /* xorshift64*, [0, 1) */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
}
static double log_uniform(double lo, double hi)
{
    return pow(10.0, lo + (hi - lo) * uniform());
}

TEST(matches_quadrature_on_random_rays)
{
    long n = 0, escaped = 0;
    double worst = 0, worst_tangent = 0, worst_ratio = 0;
    for (int i = 0; i < 6000; i++) {
        const double rg = log_uniform(-3, 3);
        const double r0 = rg * (1.0 + log_uniform(-3, 3));
        const double R = uniform() < 0.25 ? INFINITY : r0 * (1.0 + log_uniform(-6, 3));
        const double bc = SR_CRITICAL_B * rg, bm = b_max(rg, r0);
        const double pick = uniform();
        double b;
        if (pick < 0.4)
            b = bc * (1.0 + (uniform() < 0.5 ? -1 : 1) * log_uniform(-13, 0));
        else if (pick < 0.8)
            b = bm * uniform();
        else
            b = bm * (1.0 - log_uniform(-12, -1));
        const int out = uniform() < 0.5;
        if (!(R > r0) || !valid_b(rg, r0, b))
            continue;
        n++;
        const quad_result q = quad_swept(rg, r0, R, b, out);
        double swept = -1;
        const sr_ray_status st = sr_exact_swept(rg, r0, R, b, out, &swept);
        CHECK(st == expected_status(q.fate));
        if (st != SR_RAY_ESCAPED || q.fate != FATE_ESCAPED)
            continue;
        escaped++;
        const double err = fabs((double)((ld)swept - q.swept));
        const double tol = grid_tolerance(&q, rg, r0, b);
        if (!(err <= tol))
            fprintf(stderr, "random: rg %.17g r0 %.17g R %.17g b %.17g out %d: err %.3g tol %.3g\n", rg, r0,
                    R, b, out, err, tol);
        CHECK(err <= tol);
        if (tangent_term(&q, rg, r0) > 1e-13L) {
            if (err > worst_tangent)
                worst_tangent = err;
        } else if (err > worst)
            worst = err;
        if (err / tol > worst_ratio)
            worst_ratio = err / tol;
    }
    printf("  %ld random rays, %ld escaped: max |exact - quadrature| %.2e (cond(r0) "
           "> 1e-13: %.2e), max err/bound %.3f\n",
           n, escaped, worst, worst_tangent, worst_ratio);
}

/* The two quadrature forms (x near 0, s near the photon sphere) agree where
 * both are accurate: a check of the reference itself. */
TEST(quadrature_forms_agree)
{
    /* c = 2/27 is the switch; b = sqrt(27/2) rg. Compare x-form and s-form
     * by nudging b across it (the integral is smooth in b there). */
    const double rg = 1.0, r0 = 50.0;
    const double b_lo = sqrt(13.5) * (1.0 - 1e-9), b_hi = sqrt(13.5) * (1.0 + 1e-9);
    const quad_result lo = quad_swept(rg, r0, INFINITY, b_lo, 0);
    const quad_result hi = quad_swept(rg, r0, INFINITY, b_hi, 0);
    /* d swept / d b is O(1) here: 2e-9 apart in b */
    CHECK_NEAR((double)lo.swept, (double)hi.swept, 1e-8);
    double e_lo = 0, e_hi = 0;
    sr_exact_swept(rg, r0, INFINITY, b_lo, 0, &e_lo);
    sr_exact_swept(rg, r0, INFINITY, b_hi, 0, &e_hi);
    CHECK_NEAR(e_lo, (double)lo.swept, 1e-13);
    CHECK_NEAR(e_hi, (double)hi.swept, 1e-13);
}

/* ==================================================== weak-field limit */

/* Observer and source at infinity (r0 = 1e300 rg: its own flat-space share,
 * ~b/r0, is 1e-297): deflection swept - pi = 2x + (15 pi/16) x^2
 * + (16/3) x^3 + A4 x^4 + ..., x = rg/b, i.e. 4M/b + 15 pi M^2/(4 b^2)
 * + 128 M^3/(3 b^3) + 3465 pi M^4/(64 b^4) with rg = 2M (Keeton & Petters
 * 2005), A4 = 3465 pi / 1024. The residual after three terms must scale as
 * x^4 and approach A4 x^4. */
TEST(weak_field_series)
{
    const double xs[] = {3e-2, 1e-2, 3e-3, 1e-3};
    double res[4];
    const double a4 = 3465.0 * M_PI / 1024.0;
    for (int i = 0; i < 4; i++) {
        const double x = xs[i], rg = 1.0, b = rg / x;
        double swept = 0;
        CHECK(sr_exact_swept(rg, 1e300, INFINITY, b, 0, &swept) == SR_RAY_ESCAPED);
        const double series = 2 * x + 15 * M_PI / 16 * x * x + 16.0 / 3.0 * x * x * x;
        res[i] = (swept - M_PI) - series;
        printf("  x = %-6g deflection %.15f  residual/x^4 = %.5f (A4 = %.5f)\n", x, swept - M_PI,
               res[i] / pow(x, 4), a4);
    }
    for (int i = 0; i + 1 < 4; i++) {
        const double slope = log(res[i] / res[i + 1]) / log(xs[i] / xs[i + 1]);
        CHECK(fabs(slope - 4.0) < 0.05);
    }
    /* the next term is O(x^5): residual/x^4 - A4 = O(x) */
    CHECK(fabs(res[3] / pow(xs[3], 4) - a4) < 0.01 * a4);
    CHECK(fabs(res[2] / pow(xs[2], 4) - a4) < 0.03 * a4);
}

/* ================================================ strong-deflection limit */

/* Bozza 2002 (PRD 66, 103001): for b -> b_c+ with observer and source at
 * infinity, deflection = -abar ln(b/b_c - 1) + bbar + O(delta ln delta); for
 * Schwarzschild abar = 1, bbar = -pi + ln(216 (7 - 4 sqrt 3)) = -0.40023.
 * Bozza writes it in u/u_m - 1 with u the impact parameter: the same delta. */
TEST(strong_deflection_limit)
{
    const double rg = 1.0, bc = SR_CRITICAL_B * rg;
    const double bbar = -M_PI + log(216.0 * (7.0 - 4.0 * sqrt(3.0)));
    double defl[5], lnd[5];
    for (int i = 0; i < 5; i++) {
        const double b = bc * (1.0 + pow(10.0, -4 - i));
        double swept = 0;
        CHECK(sr_exact_swept(rg, 1e300, INFINITY, b, 0, &swept) == SR_RAY_ESCAPED);
        /* the delta this double b really has */
        const quad_result q = quad_swept(rg, 1e300, INFINITY, b, 0);
        defl[i] = swept - M_PI;
        lnd[i] = log((double)q.delta);
        printf("  delta = %.3e  deflection %.12f  deflection + ln(delta) = %.8f (bbar %.8f)\n",
               (double)q.delta, defl[i], defl[i] + lnd[i], bbar);
    }
    for (int i = 0; i + 1 < 5; i++) {
        const double slope = (defl[i + 1] - defl[i]) / (lnd[i + 1] - lnd[i]);
        CHECK_NEAR(slope, -1.0, 3e-3);
    }
    CHECK_NEAR(defl[4] + lnd[4], bbar, 1e-4);
    CHECK_NEAR(defl[2] + lnd[2], bbar, 1e-3);
}

/* ========================================================= flat space */

/* rg = 0: a ray from P = (r0, 0) leaving at angle alpha from the inward
 * radial, d = (-cos alpha, sin alpha), b = r0 sin alpha. It meets |X| = R at
 * the larger root t of |P + t d|^2 = R^2, and swept is the angle at the hole
 * between P and that point: by the triangle (angles alpha at P, asin(b/R) at
 * the sky point) pi - alpha - asin(b/R). Outgoing (alpha > pi/2 from inward,
 * i.e. alpha' = pi - alpha from outward): alpha' - asin(b/R). */
static double flat_geometry(double r0, double R, double alpha_in)
{
    const double px = r0, dx = -cos(alpha_in), dy = sin(alpha_in);
    if (isinf(R)) /* the direction itself */
        return atan2(dy, dx);
    /* t^2 + 2 (P.d) t + r0^2 - R^2 = 0 */
    const double pd = px * dx, t = -pd + sqrt(pd * pd - (r0 * r0 - R * R));
    return atan2(t * dy, px + t * dx);
}

TEST(flat_space_is_straight_lines)
{
    const double r0 = 7.0;
    const double skies[] = {7.5, 20.0, 1e6, INFINITY};
    for (int is = 0; is < 4; is++)
        for (int k = 0; k <= 36; k++) {
            const double alpha = M_PI * k / 36.0; /* from the inward radial */
            const double b = r0 * sin(alpha), R = skies[is];
            const int outgoing = alpha > M_PI / 2;
            double swept = -1;
            CHECK(sr_exact_swept(0.0, r0, R, b, outgoing, &swept) == SR_RAY_ESCAPED);
            const double want = flat_geometry(r0, R, alpha);
            CHECK_NEAR(swept, want, 1e-13);
            const double formula = outgoing ? (M_PI - alpha) - (isinf(R) ? 0 : asin(b / R))
                                            : M_PI - alpha - (isinf(R) ? 0 : asin(b / R));
            CHECK_NEAR(swept, formula, 1e-14);
        }
    /* a negligible hole (rg = 1e-25 b) is flat to ~1e-25 */
    double a = 0, f = 0;
    CHECK(sr_exact_swept(1e-25, 7.0, 20.0, 3.0, 0, &a) == SR_RAY_ESCAPED);
    CHECK(sr_exact_swept(0.0, 7.0, 20.0, 3.0, 0, &f) == SR_RAY_ESCAPED);
    CHECK_NEAR(a, f, 1e-15);
    /* through the centre: the antipode */
    CHECK(sr_exact_swept(0.0, 7.0, INFINITY, 0.0, 0, &a) == SR_RAY_ESCAPED);
    CHECK_NEAR(a, M_PI, 0);
}

/* ================================================================ fates */

TEST(fates_follow_the_photon_sphere)
{
    const double rg = 1.0, bc = SR_CRITICAL_B;
    const double sentinel = 12345.0;
    double swept = sentinel;
    /* ingoing at or inside the photon sphere: captured, whatever b */
    CHECK(sr_exact_swept(rg, 1.5, 10, 2.0, 0, &swept) == SR_RAY_CAPTURED);
    CHECK(sr_exact_swept(rg, 1.2, 10, 0.5, 0, &swept) == SR_RAY_CAPTURED);
    /* ingoing outside with b < b_c: captured; b > b_c: escapes */
    CHECK(sr_exact_swept(rg, 10, INFINITY, bc * (1 - 1e-6), 0, &swept) == SR_RAY_CAPTURED);
    CHECK(swept == sentinel); /* untouched unless escaped */
    CHECK(sr_exact_swept(rg, 10, INFINITY, bc * (1 + 1e-6), 0, &swept) == SR_RAY_ESCAPED);
    /* outgoing inside: b > b_c turns back and falls, b < b_c escapes */
    swept = sentinel;
    CHECK(sr_exact_swept(rg, 1.4, 10, bc * (1 + 1e-6), 1, &swept) == SR_RAY_CAPTURED);
    CHECK(swept == sentinel);
    CHECK(sr_exact_swept(rg, 1.4, 10, bc * (1 - 1e-6), 1, &swept) == SR_RAY_ESCAPED);
    /* radial: outgoing sweeps nothing, ingoing falls */
    CHECK(sr_exact_swept(rg, 1.1, INFINITY, 0.0, 1, &swept) == SR_RAY_ESCAPED);
    CHECK(swept == 0.0);
    CHECK(sr_exact_swept(rg, 100, INFINITY, 0.0, 0, &swept) == SR_RAY_CAPTURED);
    /* NULL swept is allowed */
    CHECK(sr_exact_swept(rg, 10, 100, 3.0, 0, NULL) == SR_RAY_ESCAPED);
}

TEST(knife_edge_is_undecided_only_where_the_sign_decides)
{
    const double rg = 1.0, bc = SR_CRITICAL_B * rg;
    const double sentinel = 12345.0;
    /* b within a few ulps of b_c: |delta| < 1e-15 */
    const double near[] = {bc, nextafter(bc, 0), nextafter(bc, 10), bc * (1 + 6e-16), bc * (1 - 6e-16)};
    for (int i = 0; i < 5; i++) {
        const ld d = quad_swept(rg, 10, INFINITY, near[i], 0).delta;
        CHECK(fabsl(d) <= KNIFE);
        double swept = sentinel;
        CHECK(sr_exact_swept(rg, 10, INFINITY, near[i], 0, &swept) == SR_RAY_UNDECIDED);
        CHECK(sr_exact_swept(rg, 1.4, INFINITY, near[i], 1, &swept) == SR_RAY_UNDECIDED);
        CHECK(swept == sentinel);
        /* outgoing from outside the photon sphere escapes whatever the sign
         * (the double root x = 2/3 is not on its path): computed, and
         * continuous across b = b_c */
        double a = 0, ref = 0;
        CHECK(sr_exact_swept(rg, 2.0, INFINITY, near[i], 1, &a) == SR_RAY_ESCAPED);
        CHECK(sr_exact_swept(rg, 2.0, INFINITY, bc * (1 + 1e-12), 1, &ref) == SR_RAY_ESCAPED);
        CHECK_NEAR(a, ref, 1e-11);
    }
    /* |b - b_c| = 1e-12 rg (delta = 3.8e-13) is decided and computed */
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        const double b = bc + sgn * 1e-12 * rg;
        double swept = sentinel;
        const sr_ray_status st = sr_exact_swept(rg, 10, INFINITY, b, 0, &swept);
        CHECK(st == (sgn > 0 ? SR_RAY_ESCAPED : SR_RAY_CAPTURED));
        if (sgn > 0) {
            const quad_result q = quad_swept(rg, 10, INFINITY, b, 0);
            CHECK_NEAR(swept, (double)q.swept, 1e-12);
        }
        swept = sentinel;
        const sr_ray_status so = sr_exact_swept(rg, 1.4, 100, b, 1, &swept);
        CHECK(so == (sgn > 0 ? SR_RAY_CAPTURED : SR_RAY_ESCAPED));
        if (sgn < 0) {
            const quad_result q = quad_swept(rg, 1.4, 100, b, 1);
            CHECK_NEAR(swept, (double)q.swept, 1e-12);
        }
    }
}

TEST(broken_inputs_fail)
{
    double swept = 0;
    CHECK(sr_exact_swept(1, 1.0, 10, 1, 1, &swept) == SR_RAY_FAILED); /* r0 = rg */
    CHECK(sr_exact_swept(1, 5, 5, 1, 1, &swept) == SR_RAY_FAILED);    /* R = r0 */
    CHECK(sr_exact_swept(1, 5, 10, -1, 1, &swept) == SR_RAY_FAILED);  /* b < 0 */
    CHECK(sr_exact_swept(-1, 5, 10, 1, 1, &swept) == SR_RAY_FAILED);  /* rg < 0 */
    CHECK(sr_exact_swept(1, 5, NAN, 1, 1, &swept) == SR_RAY_FAILED);
    CHECK(sr_exact_swept(1, 5, 10, NAN, 1, &swept) == SR_RAY_FAILED);
    CHECK(sr_exact_swept(1, INFINITY, INFINITY, 1, 1, &swept) == SR_RAY_FAILED);
    /* b beyond r0 / sqrt(1 - rg/r0): no such ray at r0 */
    CHECK(sr_exact_swept(1, 5, 10, b_max(1, 5) * (1 + 1e-9), 0, &swept) == SR_RAY_FAILED);
    CHECK(sr_exact_swept(0, 5, 10, 5.001, 0, &swept) == SR_RAY_FAILED);
    /* ... but a tangent launch whose b is off by rounding is the periapsis */
    double tangent = 0, just_in = 0;
    CHECK(sr_exact_swept(1, 5, 10, b_max(1, 5) * (1 + 4e-16), 0, &tangent) == SR_RAY_ESCAPED);
    CHECK(sr_exact_swept(1, 5, 10, b_max(1, 5) * (1 - 1e-15), 0, &just_in) == SR_RAY_ESCAPED);
    CHECK_NEAR(tangent, just_in, 1e-6);
}

TEST(scales_with_rg)
{
    /* every length times a power of two: the same angle to the last bit,
     * also near b_c where the sign of b - b_c must survive the scaling */
    const double cases[][3] = {
        {3.0, 100, 2.7}, {1.3, INFINITY, 2.5}, {2.0, 1e3, SR_CRITICAL_B * (1 + 1e-11)}};
    for (int i = 0; i < 3; i++) {
        const double r0 = cases[i][0], R = cases[i][1], b = cases[i][2];
        double ref = 0, scaled = 0;
        const sr_ray_status s0 = sr_exact_swept(1.0, r0, R, b, 0, &ref);
        for (int k = -600; k <= 600; k += 300) {
            const sr_ray_status s1 =
                sr_exact_swept(ldexp(1.0, k), ldexp(r0, k), ldexp(R, k), ldexp(b, k), 0, &scaled);
            CHECK(s0 == s1);
            if (s0 == SR_RAY_ESCAPED)
                CHECK(scaled == ref);
        }
        /* rg = 10 vs rg = 1: 10 b is rounded, which moves delta by ~1e-16
         * and swept by ~1e-16 / |delta| (d swept / d ln delta ~ -1 near b_c) */
        const double delta = b / SR_CRITICAL_B - 1.0;
        const sr_ray_status s2 = sr_exact_swept(10.0, 10 * r0, 10 * R, 10 * b, 0, &scaled);
        CHECK(s0 == s2);
        if (s0 == SR_RAY_ESCAPED && s2 == SR_RAY_ESCAPED)
            CHECK_NEAR(scaled, ref, 1e-12 + 4e-16 / fabs(delta));
    }
}

/* Every magnitude a double allows: an escaped ray always has a finite,
 * non-negative angle (no overflow in b^2, no 0/0 in R_F), including a
 * tangential launch just outside the photon sphere with the sky one ulp
 * further out, where both ends sit on the periapsis up to rounding. */
TEST(extreme_inputs_stay_finite)
{
    const double rgs[] = {0, 1e-300, 1e-150, 1e-10, 1, 1e10, 1e150, 1e300};
    const double r0f[] = {1 + 2.3e-16, 1 + 1e-12, 1.2, 1.5, 1.5000000001, 2, 1e5, 1e15, 1e100};
    const double bf[] = {0,
                         1e-310,
                         1e-200,
                         1e-21,
                         1e-10,
                         0.5,
                         SR_CRITICAL_B * (1 - 1e-14),
                         SR_CRITICAL_B,
                         SR_CRITICAL_B * (1 + 1e-14),
                         3,
                         1e5,
                         1e17,
                         1e19,
                         1e50};
    long n = 0, bad = 0;
    for (size_t a = 0; a < sizeof rgs / sizeof *rgs; a++)
        for (size_t i = 0; i < sizeof r0f / sizeof *r0f; i++)
            for (size_t j = 0; j < sizeof bf / sizeof *bf; j++)
                for (int k = 0; k < 4; k++)
                    for (int out = 0; out <= 1; out++) {
                        const double rg = rgs[a], unit = rg > 0 ? rg : 1e-3;
                        const double r0 = unit * r0f[i];
                        if (!isfinite(r0))
                            continue;
                        const double skies[] = {nextafter(r0, INFINITY), r0 * 1.5, r0 * 1e10, INFINITY};
                        const double bm = r0 / sqrt(1 - rg / r0);
                        double b = bf[j] * unit;
                        if (b > bm)
                            b = bm * (1 - 1e-15);
                        double swept = NAN;
                        const sr_ray_status st = sr_exact_swept(rg, r0, skies[k], b, out, &swept);
                        n++;
                        if (st == SR_RAY_FAILED || (st == SR_RAY_ESCAPED && !(swept >= 0 && swept < 100))) {
                            bad++;
                            fprintf(stderr, "rg %g r0 %.17g R %.17g b %.17g out %d: %s %g\n", rg, r0,
                                    skies[k], b, out, sr_ray_status_name(st), swept);
                        }
                    }
    CHECK(bad == 0);
    CHECK(n > 7000);
    double swept = NAN; /* the tangent-at-the-photon-sphere case on its own */
    const double r0 = 1.5000000001e-10;
    CHECK(sr_exact_swept(1e-10, r0, nextafter(r0, 1), SR_CRITICAL_B * 1e-10, 1, &swept) == SR_RAY_ESCAPED);
    CHECK(swept >= 0 && swept < 1e-3);
}

/* =============================================================== timing */

/* Information only: machines are noisy, so nothing is asserted. */
TEST(cost_per_call)
{
    enum { N = 64 };
    double r0[N], R[N], b[N];
    int out[N];
    for (int i = 0; i < N; i++) { /* a mix like one image: both fates, all kinds */
        r0[i] = (i % 4 == 0) ? 1.3 : (i % 4 == 1) ? 3.0 : (i % 4 == 2) ? 20.0 : 1000.0;
        R[i] = (i % 3 == 0) ? INFINITY : 2000.0;
        const double frac = (i + 0.5) / N;
        b[i] = b_max(1.0, r0[i]) * frac;
        out[i] = (i % 5) < 2;
    }
    volatile double sink = 0;
    const long reps = 20000;
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < reps; k++)
        for (int i = 0; i < N; i++) {
            double s = 0;
            sr_exact_swept(1.0, r0[i], R[i], b[i], out[i], &s);
            sink += s;
        }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    const double ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)(reps * N);
    /* the expensive kind: ingoing, near-critical (two R_F with spread arguments) */
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (long k = 0; k < reps * 4; k++)
        for (int i = 0; i < 16; i++) {
            double s = 0;
            sr_exact_swept(1.0, 20.0, INFINITY, SR_CRITICAL_B * (1 + pow(10, -1 - (i % 12))), 0, &s);
            sink += s;
        }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    const double ns2 = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / (double)(reps * 4 * 16);
    printf("  %.3f us per call (image-like mix), %.3f us (near-critical, incl. pow) [not asserted]\n",
           ns / 1000.0, ns2 / 1000.0);
    (void)sink;
}

/* ------------------------------------------------------ crossings */

/* The orbit equation in its second-order form, u'' = -u + (3/2) rg u^2
 * (u = 1/r, ' = d/dpsi), has no square root and no turning-point trouble:
 * integrated in long double by classical RK4 at a fine step from the eye
 * (u' = -+ sqrt(1/b^2 - u^2 + rg u^3)), it gives r(psi) independently of
 * the elliptic integrals. Returns r at psi_target, or NaN once u passes
 * 2/(3 rg) moving inward (captured) or 1/R. */
static double orbit_radius_at(double rg, double r0, double b, int outgoing, double R, double psi_target)
{
    ld u = 1.0L / r0, du = sqrtl(fmaxl(0.0L, 1.0L / ((ld)b * b) - u * u + (ld)rg * u * u * u));
    if (outgoing)
        du = -du;
    const ld h = 2e-5L;
    ld psi = 0;
    while (psi < psi_target) {
        ld step = psi_target - psi < h ? psi_target - psi : h;
#define ACC(uu) (-(uu) + 1.5L * (ld)rg * (uu) * (uu))
        ld k1u = du, k1v = ACC(u);
        ld k2u = du + 0.5L * step * k1v, k2v = ACC(u + 0.5L * step * k1u);
        ld k3u = du + 0.5L * step * k2v, k3v = ACC(u + 0.5L * step * k2u);
        ld k4u = du + step * k3v, k4v = ACC(u + step * k3u);
#undef ACC
        u += step / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
        du += step / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
        psi += step;
        if ((u * rg > 2.0L / 3.0L && du > 0) || (isfinite(R) && u < 1.0L / R) || u <= 0)
            return NAN;
    }
    return (double)(1.0L / u);
}

TEST(plane_crossings_match_the_orbit_equation_integrated_in_long_double)
{
    const double rg = 1.0;
    /* eyes at 2, 6, 20 rg; rays out and in, below and above b_c, some winding */
    const struct { double r0, b; int outgoing; double psi0; } rays[] = {
        {20, 6.0, 0, 0.7},   {20, 3.0, 0, 0.2},   {20, 2.62, 0, 1.3},  {20, 2.5, 0, 0.4},
        {6, 4.5, 1, 0.3},    {6, 2.7, 0, 0.1},    {6, 2.2, 0, 0.3},    {2, 2.75, 0, 0.5},
        {2, 1.5, 1, 0.3},    {20, 2.598177, 0, 0.05},
    };
    double worst = 0;
    int checked = 0;
    for (size_t i = 0; i < sizeof rays / sizeof rays[0]; i++) {
        double psi[8], r[8];
        int n = sr_exact_crossings(rg, rays[i].r0, 1000, rays[i].b, rays[i].outgoing, rays[i].psi0, 8, psi, r);
        CHECK(n >= 1);
        CHECK(sr_exact_crossings(rg, rays[i].r0, 1000, rays[i].r0 / sqrt(1 - rg / rays[i].r0) * 1.01,
                                 rays[i].outgoing, rays[i].psi0, 4, psi + 4, r + 4) == -1); /* b too large there */
        for (int k = 0; k < n; k++) {
            CHECK_NEAR(psi[k], rays[i].psi0 + k * 3.14159265358979323846, 1e-15);
            double want = orbit_radius_at(rg, rays[i].r0, rays[i].b, rays[i].outgoing, 1000, psi[k]);
            if (isnan(want) || want < 1.5 * rg)
                continue;
            worst = fmax(worst, fabs(r[k] / want - 1));
            checked++;
        }
    }
    if (worst > 1e-11)
        fprintf(stderr, "  worst relative difference %.3g over %d crossings\n", worst, checked);
    CHECK(checked >= 12);
    CHECK(worst < 1e-11);
}

TEST(crossings_end_where_the_ray_ends)
{
    const double rg = 1.0, R = 100;
    double swept, psi[16], r[16];
    /* an escaping ray: the last crossing lies before its swept angle */
    CHECK(sr_exact_swept(rg, 20, R, 5.0, 0, &swept) == SR_RAY_ESCAPED);
    int n = sr_exact_crossings(rg, 20, R, 5.0, 0, 0.3, 16, psi, r);
    CHECK(n >= 1 && psi[n - 1] < swept && psi[n - 1] + 3.14159265358979323846 > swept);
    for (int k = 0; k < n; k++)
        CHECK(r[k] > 0 && r[k] <= R);
    /* a captured ray: none at or inside the capture radius */
    n = sr_exact_crossings(rg, 20, R, 2.0, 0, 0.3, 16, psi, r);
    CHECK(n >= 0);
    for (int k = 0; k < n; k++)
        CHECK(r[k] >= 1.5 * rg * (1 - 1e-12));
    /* knife edge: undecided */
    CHECK(sr_exact_crossings(rg, 20, R, SR_CRITICAL_B * rg, 0, 0.3, 16, psi, r) == -1);
}

int main(void)
{
    RUN(matches_quadrature_on_a_broad_grid);
    RUN(matches_quadrature_on_random_rays);
    RUN(quadrature_forms_agree);
    RUN(weak_field_series);
    RUN(strong_deflection_limit);
    RUN(flat_space_is_straight_lines);
    RUN(fates_follow_the_photon_sphere);
    RUN(knife_edge_is_undecided_only_where_the_sign_decides);
    RUN(broken_inputs_fail);
    RUN(scales_with_rg);
    RUN(extreme_inputs_stay_finite);
    RUN(plane_crossings_match_the_orbit_equation_integrated_in_long_double);
    RUN(crossings_end_where_the_ray_ends);
    RUN(cost_per_call);
    return CHECK_EXIT();
}
