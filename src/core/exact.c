/* exact.c — the closed-form reference `exact`: the in-plane angle a light ray
 * sweeps in Schwarzschild, reduced to one or two Carlson R_F per ray.
 * Owns R_F, the roots of the orbit cubic and the fates; no steps, no state,
 * no globals, no allocation, no I/O.
 *
 * With x = rg u = rg / r the orbit equation (du/dphi)^2 = 1/b^2 - u^2 + rg u^3
 * becomes (dx/dphi)^2 = Q(x) = x^3 - x^2 + c, c = rg^2 / b^2, so the angle is
 * the dimensionless integral of dx / sqrt(Q). Q has a double root at x = 2/3
 * (the photon sphere) when b = b_c; every difference of roots and every
 * distance from a root below is formed without cancellation (trigonometric
 * or hyperbolic forms, and s = 2/3 - x near the photon sphere). */
#include "symray.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* |b/b_c - 1| at or below this leaves the fate to rounding wherever the fate
 * hangs on the sign of b - b_c. b - b_c itself is formed exactly here, but a
 * caller's b (r sin(alpha) / sqrt(1 - rg/r)) carries ~4 roundings, ~4.4e-16;
 * 1e-15 covers that and still computes every ray with |b - b_c| >= 1e-12 rg. */
#define EXACT_KNIFE_EDGE 1e-15
/* b may exceed its largest value at r0, r0 / sqrt(1 - rg/r0), by rounding. */
#define EXACT_B_SLACK 1e-13
/* Below these the answer is the flat-space one to far better than 1e-16. */
#define EXACT_WEAK_FIELD 1e-18 /* rg / b */
#define EXACT_RADIAL 1e-20     /* b / rg */
/* R_F duplication stops when max|A0 - x_j| 4^-m < RF_STOP |A_m|; the
 * 7th-order series then leaves a truncation below 1e-17 relative. */
#define RF_STOP 0.008

#define SQRT3 1.7320508075688772935
#define PI_EXACT 3.14159265358979323846

/* ------------------------------------------------------------------ R_F */

/* Carlson's symmetric integral R_F(x, y, z), x, y, z >= 0, at most one zero:
 * duplication (Carlson 1995, Numer. Algorithms 10, 13-26; DLMF 19.36(i)) and
 * the 7th-order series of DLMF 19.36.1. Relative error ~4 eps at worst. */
static double carlson_rf(double x, double y, double z)
{
    const double x0 = x, y0 = y;
    const double a0 = (x + y + z) / 3.0;
    const double q = fmax(fabs(a0 - x), fmax(fabs(a0 - y), fabs(a0 - z))) / RF_STOP;
    double a = a0, f = 1.0; /* f = 4^-m */
    for (int m = 0; m < 64 && q * f >= fabs(a); m++) {
        const double sx = sqrt(x), sy = sqrt(y), sz = sqrt(z);
        const double lam = sx * (sy + sz) + sy * sz; /* DLMF 19.26.18-19 */
        a = 0.25 * (a + lam);
        x = 0.25 * (x + lam);
        y = 0.25 * (y + lam);
        z = 0.25 * (z + lam);
        f *= 0.25;
    }
    const double X = (a0 - x0) * f / a, Y = (a0 - y0) * f / a, Z = -(X + Y);
    const double e2 = X * Y - Z * Z, e3 = X * Y * Z;
    /* DLMF 19.36.1 */
    const double s = 1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0 -
                     5.0 * e2 * e2 * e2 / 208.0 + 3.0 * e3 * e3 / 104.0 + e2 * e2 * e3 / 16.0;
    return s / sqrt(a);
}

/* ------------------------------------------------------------ the cubic */

/* b^2 - (27/4) rg^2, exact to ~2 eps of itself + 1e-32 b^2 however close b
 * is to b_c: the rounding of (27/4) rg^2 is kept (two-product by fma) and
 * b^2 enters through one fma, so no rounded product ever meets an add that
 * a compiler could contract (gnu11 builds use -ffp-contract=fast). */
static double critical_excess(double b, double rg)
{
    const double gg = rg * rg, gg_lo = fma(rg, rg, -gg);     /* rg^2 = gg + gg_lo */
    const double cc = 6.75 * gg, cc_lo = fma(6.75, gg, -cc); /* 6.75 gg = cc + cc_lo */
    return fma(b, b, -cc) - (cc_lo + 6.75 * gg_lo);
}

/* b > b_c: Q = (xa - x)(xb - x)(x - xc), xa > 2/3 > xb > 0 > xc.
 * Viete with cos(theta) = 1 - 27c/2: x_k = 1/3 + (2/3) cos((theta - 2 pi k)/3),
 * sin(theta/2) = b_c/b; phi = pi - theta has sin(phi/2) = sqrt(b^2 - b_c^2)/b.
 * Each difference below is a product of sines of theta/6 or phi/6. */
typedef struct {
    double xb;  /* periapsis, x_b = (4/3) cos(phi/6) sin(theta/6) */
    double sb;  /* 2/3 - x_b = (4/3) cos(theta/6) sin(phi/6) */
    double gap; /* x_a - x_b = (4/sqrt3) sin(phi/6) cos(phi/6) */
    double bc;  /* x_b - x_c = (4/sqrt3) sin(theta/6) cos(theta/6) */
    double nc;  /* -x_c = (4/3) sin(theta/6) sin(pi/6 + phi/6) */
} cubic_real3;

static void cubic_real3_init(cubic_real3 *k, double excess, double b, double bc_over_b)
{
    double sp, cp, st, ct;                 /* sin, cos of phi/6 and of theta/6 = pi/6 - phi/6 */
    if (bc_over_b <= 0.7071067811865476) { /* theta <= pi/2: theta is the accurate one */
        const double t6 = asin(bc_over_b) / 3.0;
        st = sin(t6);
        ct = cos(t6);
        sp = 0.5 * ct - 0.5 * SQRT3 * st;
        cp = 0.5 * SQRT3 * ct + 0.5 * st;
    } else {
        const double p6 = asin(sqrt(excess) / b) / 3.0;
        sp = sin(p6);
        cp = cos(p6);
        st = 0.5 * cp - 0.5 * SQRT3 * sp;
        ct = 0.5 * SQRT3 * cp + 0.5 * sp;
    }
    k->xb = (4.0 / 3.0) * cp * st;
    k->sb = (4.0 / 3.0) * ct * sp;
    k->gap = (4.0 / SQRT3) * sp * cp;
    k->bc = (4.0 / SQRT3) * st * ct;
    k->nc = (4.0 / 3.0) * st * (0.5 * cp + 0.5 * SQRT3 * sp);
}

/* x_b - x for a point (x, s = 2/3 - x) at or outside periapsis; clamped at
 * 0 for a b that exceeds its largest value at that radius by rounding. */
static double below_periapsis(const cubic_real3 *k, double x, double s)
{
    const double d = k->xb <= 1.0 / 3.0 ? k->xb - x : s - k->sb;
    return d > 0.0 ? d : 0.0;
}

/* Integral of dx/sqrt(Q) from y up to the periapsis x_b: the cubic case of
 * DLMF 19.29(ii) (Carlson 1989, Math. Comp. 53, eq. 2.3 and 2.21:
 * 2 R_F(U12^2, U13^2, U14^2)) with a4 = 1, b4 = 0 and X2 = 0, the common
 * 1/Y2^2 taken out by homogeneity, R_F(l x, l y, l z) = R_F(x, y, z)/sqrt(l). */
static double real3_to_periapsis(const cubic_real3 *k, double y, double sy)
{
    const double y2 = below_periapsis(k, y, sy); /* Y2^2 = x_b - y */
    if (y2 == 0.0)
        return 0.0;
    const double y1 = k->gap + y2;        /* Y1^2 = x_a - y */
    const double y3 = y + k->nc;          /* Y3^2 = y - x_c */
    const double x1 = k->gap, x3 = k->bc; /* X1^2, X3^2 at x = x_b */
    /* U12^2 = Y1^2 X3^2 / Y2^2, U13^2 = X1^2 X3^2 / Y2^2, U14^2 = X1^2 Y3^2 / Y2^2 */
    return 2.0 * sqrt(y2) * carlson_rf(y1 * x3, x1 * x3, x1 * y3);
}

/* Integral of dx/sqrt(Q) from y to x, y < x <= x_b, dx = x - y: the same
 * reduction with U_ij = (Xi Xj Yk + Yi Yj Xk)/(x - y), Xi^2 the i-th linear
 * factor at x, Yi^2 at y; the 1/(x - y) taken out by homogeneity. */
static double real3_between(const cubic_real3 *k, double x, double sx, double y, double sy, double dx)
{
    const double x2q = below_periapsis(k, x, sx), y2q = below_periapsis(k, y, sy);
    const double X1 = sqrt(k->gap + x2q), X2 = sqrt(x2q), X3 = sqrt(x + k->nc);
    const double Y1 = sqrt(k->gap + y2q), Y2 = sqrt(y2q), Y3 = sqrt(y + k->nc);
    const double u12 = X1 * X2 * Y3 + Y1 * Y2 * X3;
    const double u13 = X1 * X3 * Y2 + Y1 * Y3 * X2;
    const double u14 = X1 * Y2 * Y3 + Y1 * X2 * X3;
    return 2.0 * dx * carlson_rf(u12 * u12, u13 * u13, u14 * u14);
}

/* b < b_c: Q = (x - xc) q(x), q(x) = (x - m)^2 + n^2, one real root xc < 0.
 * Cardano with cosh(Theta) = 27c/2 - 1, sinh(Theta/2) = sqrt(b_c^2 - b^2)/b:
 * xc = 1/3 - (2/3) cosh(Theta/3), m = 1/3 + (1/3) cosh(Theta/3),
 * n = sinh(Theta/3)/sqrt3; all in sh = sinh(Theta/6), ch = cosh(Theta/6). */
typedef struct {
    double nc; /* -x_c = 1/3 + (4/3) sh^2 */
    double mu; /* m - 2/3 = (2/3) sh^2 */
    double n2; /* n^2 = (4/3) sh^2 ch^2 */
    double cm; /* m - x_c = cosh(Theta/3) = 1 + 2 sh^2 */
    double a;  /* A = sqrt(q(x_c)) = sqrt((m - x_c)^2 + n^2) */
} cubic_real1;

static void cubic_real1_init(cubic_real1 *k, double deficit, double b)
{
    const double sh = sinh(asinh(sqrt(deficit) / b) / 3.0);
    const double sh2 = sh * sh;
    k->nc = 1.0 / 3.0 + (4.0 / 3.0) * sh2;
    k->mu = (2.0 / 3.0) * sh2;
    k->n2 = (4.0 / 3.0) * sh2 * (1.0 + sh2);
    k->cm = 1.0 + 2.0 * sh2;
    k->a = sqrt(k->cm * k->cm + k->n2);
}

/* Integral of dx/sqrt(Q) from y to x, 0 <= y < x, dx = x - y: Carlson 1991
 * ("one quadratic factor", Math. Comp. 56, eq. 2.3, 3.1, 3.2; DLMF 19.29.iii)
 * with a1 = -xc, b1 = 1, a4 = 1, b4 = 0, f + g t + h t^2 = q(t), h = 1:
 * 4 R_F(M^2, L-^2, L+^2), M^2 = (X1 + Y1)^2 ((xi + eta)^2 - (x - y)^2)/(x - y)^2,
 * L+-^2 = M^2 + c14^2 +- c11 c44 = M^2 + 2(m - xc) +- 2A. Near b_c the pair
 * becomes the double root 2/3, so (xi + eta) - (x - y) and L-^2 are formed
 * from xi - (x - m) = n^2/(xi + (x - m)) and A - (m - xc) = n^2/(A + m - xc). */
static double real1_between(const cubic_real1 *k, double x, double sx, double y, double sy, double dx)
{
    const double X1 = sqrt(x + k->nc), Y1 = sqrt(y + k->nc);
    const double dX = -(sx + k->mu), dY = -(sy + k->mu); /* x - m, y - m */
    const double xi = sqrt(dX * dX + k->n2), eta = sqrt(dY * dY + k->n2);
    const double lo = (dX >= 0.0 ? k->n2 / (xi + dX) : xi - dX) + (dY <= 0.0 ? k->n2 / (eta - dY) : eta + dY);
    const double hi = xi + eta + dx;
    const double s1 = X1 + Y1;
    const double m2 = lo * hi * s1 * s1; /* M^2 (x - y)^2 */
    const double dx2 = dx * dx;
    double lm2 = m2 - 2.0 * k->n2 / (k->a + k->cm) * dx2;
    const double lp2 = m2 + 2.0 * (k->a + k->cm) * dx2;
    if (lm2 < 0.0)
        lm2 = 0.0;
    return 4.0 * dx * carlson_rf(m2, lm2, lp2);
}

/* ------------------------------------------------------------ the sweep */

/* rg = 0 (or negligible): straight lines, periapsis at r = b. Outgoing:
 * asin(b/r0) - asin(b/R); ingoing: (pi/2 - asin(b/r0)) + (pi/2 - asin(b/R)). */
static double flat_swept(double r0, double R, double b, int outgoing)
{
    double s0 = b / r0;
    if (s0 > 1.0)
        s0 = 1.0;
    const double sr = isinf(R) ? 0.0 : b / R;
    if (outgoing)
        return asin(s0) - asin(sr);
    return acos(s0) + acos(sr);
}

/* s = 2/3 - rg/r, from a correctly rounded 2r - 3rg near the photon sphere. */
static double photon_offset(double rg, double r, double x)
{
    if (x < 0.5)
        return 2.0 / 3.0 - x;
    return fma(-3.0, rg, 2.0 * r) / (3.0 * r);
}

/* Integral of dx/sqrt(Q) over [y, x] with y >= x_a, the apoapsis inside
 * the photon sphere (a ray from inside it that reaches a sky sphere below
 * its turning point): Q = (t - x_a)(t - x_b)(t - x_c) > 0 there, so
 * DLMF 19.29.4 (Carlson 1988): 2 R_F(U_ab^2, U_ac^2, U_bc^2) with
 * U_ij = (X_i X_j Y_k + Y_i Y_j X_k)/(x - y), X_i = sqrt(x - x_i). */
static double real3_above_apoapsis(const cubic_real3 *k, double xa, double x, double y)
{
    if (!(x > y))
        return 0.0;
    const double xb = k->xb, xc = -k->nc;
    const double Xa = sqrt(x - xa), Xb = sqrt(x - xb), Xc = sqrt(x - xc);
    const double Ya = sqrt(y - xa), Yb = sqrt(y - xb), Yc = sqrt(y - xc);
    const double d = x - y;
    const double uab = (Xa * Xb * Yc + Ya * Yb * Xc) / d, uac = (Xa * Xc * Yb + Ya * Yc * Xb) / d,
                 ubc = (Xb * Xc * Ya + Yb * Yc * Xa) / d;
    return 2.0 * carlson_rf(uab * uab, uac * uac, ubc * ubc);
}

/* Fates (exact for Schwarzschild, photon sphere r = 1.5 rg):
 *   outgoing, r0 > 1.5 rg: escapes, whatever b (x = 2/3 is not on the path);
 *   outgoing, r0 <= 1.5 rg: escapes iff b < b_c, else turns and falls (unless
 *     the sky sphere lies below the turning point);
 *   ingoing, r0 > 1.5 rg: escapes past a periapsis iff b > b_c;
 *   ingoing, r0 <= 1.5 rg: captured.
 * SR_RAY_UNDECIDED only where the fate hangs on the sign of b - b_c and
 * |b/b_c - 1| <= EXACT_KNIFE_EDGE. SR_RAY_FAILED for arguments outside the
 * contract (NaN, rg < 0, r0 <= rg, R <= r0, b < 0, or b above its largest
 * value at r0 beyond rounding). *swept is written only for SR_RAY_ESCAPED
 * and may be NULL. */
sr_ray_status sr_exact_swept(double rg, double r0, double R, double b, int outgoing, double *swept)
{
    if (!(rg >= 0.0) || !isfinite(rg) || !(r0 > rg) || !isfinite(r0) || !(R > r0) || !(b >= 0.0) ||
        !isfinite(b))
        return SR_RAY_FAILED;
    /* b <= r0 / sqrt(1 - rg/r0): Q(x0) >= 0 */
    const double br = b / r0;
    if (br * br * (1.0 - rg / r0) > 1.0 + EXACT_B_SLACK)
        return SR_RAY_FAILED;

    double out;
    if (rg == 0.0 || rg <= EXACT_WEAK_FIELD * b) {
        out = flat_swept(r0, R, b, outgoing);
        if (swept)
            *swept = out;
        return SR_RAY_ESCAPED;
    }

    const int inside = fma(-3.0, rg, 2.0 * r0) <= 0.0; /* r0 <= 1.5 rg */
    if (b <= EXACT_RADIAL * rg) {                      /* radial: b < b_c, no turning point */
        if (!outgoing)
            return SR_RAY_CAPTURED;
        out = b * (1.0 / r0 - (isinf(R) ? 0.0 : 1.0 / R)); /* (1 + O(b^2/r0^2)) */
        if (swept)
            *swept = out;
        return SR_RAY_ESCAPED;
    }

    /* scale by a power of two (exact) so b^2, rg^2 cannot overflow */
    const int e = ilogb(rg);
    const double bs = ldexp(b, -e), gs = ldexp(rg, -e);
    const double excess = critical_excess(bs, gs); /* b^2 - b_c^2, scaled */
    const double bcs = SR_CRITICAL_B * gs;
    const double delta = excess / (bcs * (bs + bcs)); /* b/b_c - 1 */

    if (outgoing) {
        if (inside) {
            if (fabs(delta) <= EXACT_KNIFE_EDGE)
                return SR_RAY_UNDECIDED;
            if (delta > 0.0) { /* turns at an apoapsis inside the photon sphere and falls... */
                cubic_real3 k;
                cubic_real3_init(&k, excess, bs, bcs / bs);
                const double xa = k.xb + k.gap, xr = isinf(R) ? 0.0 : rg / R;
                if (!(xr >= xa))
                    return SR_RAY_CAPTURED;
                /* ...unless the sky sphere lies below the apoapsis */
                out = real3_above_apoapsis(&k, xa, rg / r0, xr);
                if (swept)
                    *swept = out;
                return SR_RAY_ESCAPED;
            }
        }
    } else {
        if (inside)
            return SR_RAY_CAPTURED;
        if (fabs(delta) <= EXACT_KNIFE_EDGE)
            return SR_RAY_UNDECIDED;
        if (delta < 0.0)
            return SR_RAY_CAPTURED;
    }

    const double x0 = rg / r0, s0 = photon_offset(rg, r0, x0);
    const double xr = isinf(R) ? 0.0 : rg / R;
    const double sr = isinf(R) ? 2.0 / 3.0 : photon_offset(rg, R, xr);
    const double dx = isinf(R) ? x0 : x0 * ((R - r0) / R); /* x0 - xR */

    if (excess >= 0.0) {
        cubic_real3 k;
        cubic_real3_init(&k, excess, bs, bcs / bs);
        if (outgoing && below_periapsis(&k, x0, s0) == 0.0)
            /* launched tangentially (b at its largest at r0, up to rounding):
             * the observer is the periapsis */
            out = real3_to_periapsis(&k, xr, sr);
        else if (outgoing) /* r0 > 1.5 rg: out to the sky, no turning point */
            out = real3_between(&k, x0, s0, xr, sr, dx);
        else /* in to periapsis, then out to the sky */
            out = real3_to_periapsis(&k, x0, s0) + real3_to_periapsis(&k, xr, sr);
    } else {
        cubic_real1 k;
        cubic_real1_init(&k, -excess, bs);
        out = real1_between(&k, x0, s0, xr, sr, dx);
    }
    if (swept)
        *swept = out;
    return SR_RAY_ESCAPED;
}

/* ------------------------------------------------------- along the path
 * Where a ray is at a given swept angle: the inverse of the sweep, for the
 * crossings of a plane (a disk). The path from the eye runs in up to two
 * legs, each monotone in x = rg / r: the first in the launch direction, to
 * the periapsis (ingoing, b > b_c), the capture radius 1.5 rg (ingoing,
 * b < b_c) or the sky (outgoing); then, after a periapsis, out to the sky.
 * (From inside the photon sphere, an outgoing ray with b > b_c turns at an
 * apoapsis inside it and falls back: its first leg runs to the apoapsis, its
 * second back to x0, below which it is captured.) */

typedef struct {
    double rg, x0, s0, xr, sr; /* the eye's and the sky's x = rg / r and 2/3 - x */
    int kind;                  /* 3: three real roots (b > b_c), 1: one (b < b_c) */
    cubic_real3 k3;
    cubic_real1 k1;
    double xa;                 /* apoapsis (kind 3, inside the photon sphere) */
    /* leg l (0, 1): x runs from x_from[l] to x_to[l], swept from psi_from[l] to psi_to[l] */
    int legs;
    double x_from[2], x_to[2], psi_from[2], psi_to[2];
    int up[2];                 /* 1: x grows along the leg (inward), 0: x falls */
} exact_path;

/* The integral of dx / sqrt(Q) between two points of one leg, xlo < xhi. */
static double path_integral(const exact_path *p, int leg, double xlo, double xhi)
{
    if (!(xhi > xlo))
        return 0.0;
    const double slo = 2.0 / 3.0 - xlo, shi = 2.0 / 3.0 - xhi;
    if (p->kind == 1)
        return real1_between(&p->k1, xhi, shi, xlo, slo, xhi - xlo);
    if (p->xa > 0 && leg == 0 && !p->up[0]) /* above the apoapsis inside the photon sphere */
        return real3_above_apoapsis(&p->k3, p->xa, xhi, xlo);
    /* below the periapsis: the integral up to x_b of each end, as a difference when far from x_b */
    return real3_between(&p->k3, xhi, shi, xlo, slo, xhi - xlo);
}

/* The swept angle at x on leg l. */
static double path_angle(const exact_path *p, int leg, double x)
{
    double a = p->up[leg] ? path_integral(p, leg, p->x_from[leg], x) : path_integral(p, leg, x, p->x_from[leg]);
    return p->psi_from[leg] + a;
}

/* Builds the legs; 0, or -1 when the ray is undecided or outside the contract. */
static int path_init(exact_path *p, double rg, double r0, double R, double b, int outgoing)
{
    memset(p, 0, sizeof *p);
    p->rg = rg;
    p->x0 = rg / r0;
    p->s0 = photon_offset(rg, r0, p->x0);
    p->xr = isinf(R) ? 0.0 : rg / R;
    p->sr = isinf(R) ? 2.0 / 3.0 : photon_offset(rg, R, p->xr);
    const int e = ilogb(rg);
    const double bs = ldexp(b, -e), gs = ldexp(rg, -e);
    const double excess = critical_excess(bs, gs);
    const double bcs = SR_CRITICAL_B * gs;
    if (fabs(excess / (bcs * (bs + bcs))) <= EXACT_KNIFE_EDGE)
        return -1;
    const double x_capture = 2.0 / 3.0; /* r = 1.5 rg: the tracer's capture radius, inward */
    if (excess > 0.0) {
        p->kind = 3;
        cubic_real3_init(&p->k3, excess, bs, bcs / bs);
    } else {
        p->kind = 1;
        cubic_real1_init(&p->k1, -excess, bs);
    }
    const int inside = fma(-3.0, rg, 2.0 * r0) <= 0.0;
    if (outgoing) {
        p->up[0] = 0;
        p->x_from[0] = p->x0;
        if (inside && p->kind == 3) { /* to the apoapsis, then back in */
            p->xa = p->k3.xb + p->k3.gap;
            p->x_to[0] = fmax(p->xa, p->xr);
            p->legs = 1;
            p->psi_to[0] = path_angle(p, 0, p->x_to[0]);
            return 0;
        }
        p->x_to[0] = p->xr;
        p->legs = 1;
    } else {
        p->up[0] = 1;
        p->x_from[0] = p->x0;
        if (p->kind == 1 || inside) {
            p->x_to[0] = fmax(p->x0, x_capture);
            p->legs = 1;
        } else {
            p->x_to[0] = p->k3.xb;
            p->legs = 2;
            p->up[1] = 0;
            p->x_from[1] = p->k3.xb;
            p->x_to[1] = p->xr;
        }
    }
    p->psi_to[0] = p->up[0] ? p->psi_from[0] + (p->kind == 3 && p->legs == 2
                                                     ? real3_to_periapsis(&p->k3, p->x0, p->s0)
                                                     : path_integral(p, 0, p->x0, p->x_to[0]))
                            : path_angle(p, 0, p->x_to[0]);
    if (p->legs == 2) {
        p->psi_from[1] = p->psi_to[0];
        p->psi_to[1] = p->psi_from[1] + real3_to_periapsis(&p->k3, p->xr, p->sr);
    }
    return 0;
}

/* For the second leg (after a periapsis) the angle at x is psi_peri plus the
 * integral from x up to x_b, formed without the difference of two. */
static double leg_angle(const exact_path *p, int leg, double x)
{
    if (leg == 1)
        return p->psi_from[1] + real3_to_periapsis(&p->k3, x, 2.0 / 3.0 - x);
    if (p->kind == 3 && p->legs == 2) /* the first leg of a ray with a periapsis: psi_peri - int_x^{x_b} */
        return p->psi_to[0] - real3_to_periapsis(&p->k3, x, 2.0 / 3.0 - x);
    return path_angle(p, 0, x);
}

/* The x on leg l where the swept angle is psi (psi within the leg's span):
 * bisection on x down to rounding (the angle is monotone along a leg; near
 * a turning point r hardly changes with the angle, so x is what converges). */
static double leg_solve(const exact_path *p, int leg, double psi)
{
    double lo = fmin(p->x_from[leg], p->x_to[leg]), hi = fmax(p->x_from[leg], p->x_to[leg]);
    const int up = p->up[leg];
    for (int it = 0; it < 200 && hi - lo > 2e-16 * hi; it++) {
        double x = 0.5 * (lo + hi);
        if ((leg_angle(p, leg, x) < psi) == up)
            lo = x;
        else
            hi = x;
    }
    return 0.5 * (lo + hi);
}

int sr_exact_crossings(double rg, double r0, double R, double b, int outgoing, double psi0, int max,
                       double *psi, double *r)
{
    if (!(rg > 0) || !(r0 > rg) || !(R > r0) || !(b >= 0) || !isfinite(b) || max <= 0)
        return -1;
    const double br = b / r0;
    if (br * br * (1.0 - rg / r0) > 1.0 + EXACT_B_SLACK) /* b beyond its largest value at r0 */
        return -1;
    exact_path p;
    if (path_init(&p, rg, r0, R, b, outgoing) != 0)
        return -1;
    const double end = p.psi_to[p.legs - 1];
    int n = 0;
    for (int k = 0; n < max; k++) {
        double a = psi0 + PI_EXACT * k;
        if (!(a > 0))
            continue;
        if (!(a < end))
            break;
        int leg = p.legs == 2 && a > p.psi_to[0] ? 1 : 0;
        double x = leg_solve(&p, leg, a);
        psi[n] = a;
        r[n] = rg / x;
        n++;
    }
    return n;
}

/* cos(psi) e1_z + sin(psi) e2_z = 0: an eye in the plane crosses it again
 * after half a turn. The root in (0, pi] is pi/2 + atan(e2z / e1z); taken
 * through the smaller of the two ratios, so that no branch subtracts nearly
 * equal angles (near 0 the answer keeps its relative precision, which
 * atan2 plus a half turn loses),
 * and with one atan (every sample of a disk frame asks: atan2 was a tenth
 * of the pass). */
double sr_plane_first_crossing(double e1z, double e2z)
{
    if (e1z == 0.0 && e2z == 0.0)
        return NAN;
    const double a1 = fabs(e1z), a2 = fabs(e2z);
    if (a2 <= a1) /* pi/2 + atan(e2z / e1z), the atan in [-pi/4, pi/4] */
        return 0.5 * PI_EXACT + atan(e2z / e1z);
    const double t = atan(a1 / a2); /* in [0, pi/4): atan(e2z / e1z) = +-pi/2 - +-t */
    if (e1z == 0.0 || (e1z > 0) == (e2z > 0))
        return PI_EXACT - t; /* the height first moves away from the plane */
    return t > 0 ? t : DBL_MIN; /* toward it: an eye all but in the plane meets it at once */
}
