/* split.c — the explicit symplectic methods: the paper's five exactly
 * solvable flows (Satoh et al. 2001; docs/physics.md, §4 and §5), their symmetric
 * second-order step S2, and compositions of S2 (Yoshida 1990 triple jump
 * and order 6 "solution A", Suzuki 1990 fractal, Kahan-Li 1997 orders 6
 * and 8). Three families of S2:
 *   paper, global frame: H1 H2 H3 H4 H5 H4 H3 H2 H1 in (t, r, th, ph, p*);
 *   paper, planar frame: the same with H4 = 0 and sin th = 1;
 *   grouped, planar:     V H2 H3 H2 V with V = H1 + H5, the one kick that
 *                        depends on r only: applied at one r, its two
 *                        parts cancel on the photon sphere as they should
 *                        (docs/precision: the same triple jump reaches
 *                        1e-4 rad with a 16x larger step grouped).
 * Adjacent half-steps of the outer flow merge between stages. Everything
 * here is symplectic at constant step; the ray loop owns the step policy. */
#include <math.h>

#include "integrator.h"

/* (1+x)^(1/3) for the H3 flow, whose x is small on all but the coarsest
 * steps. |x| < 0.02 (most far-out steps): the series to x^8 in Estrin's
 * form, its error below 7e-18, no division on the stage's chain (to x^11
 * for |x| < 0.05 measured no faster).
 * |x| < 0.1: a short series plus one Halley step (within 7e-16 of libm).
 * Otherwise libm's cbrt. */
static inline double cbrt_one_plus(double x)
{
    if (fabs(x) < 0.02) {
        double x2 = x * x, x4 = x2 * x2;
        double lo = (1.0 + x * (1.0 / 3)) + x2 * (-1.0 / 9 + x * (5.0 / 81));
        double hi = (-10.0 / 243 + x * (22.0 / 729)) + x2 * (-154.0 / 6561 + x * (374.0 / 19683));
        return lo + x4 * (hi - x4 * (935.0 / 59049));
    }
    double k = 1.0 + x;
    if (fabs(x) >= 0.1)
        return cbrt(k);
    /* (1+x)^(1/3) = 1 + x/3 - x^2/9 + 5x^3/81 - 10x^4/243 + O(x^5) */
    double c = 1.0 + x * (1.0 / 3 + x * (-1.0 / 9 + x * (5.0 / 81 - x * (10.0 / 243))));
    double c3 = c * c * c; /* Halley: c <- c (c^3 + 2k) / (2c^3 + k) */
    return c * (c3 + 2.0 * k) / (2.0 * c3 + k);
}

/* ---- the five flows (docs/physics.md, §4), each exact for a step tau ---- */

/* H1 = pt^2/(2f): t += tau pt/f; pr += tau rg pt^2 / (2 (r - rg)^2). */
static inline int flow_h1(double rg, double y[SR_DIM], double tau, int with_t)
{
    double r = y[SR_R], pt = y[SR_PT], d = r - rg;
    if (!(d > 0))
        return SR_STEP_HORIZON;
    if (with_t)
        y[SR_T] += tau * pt * r / d;
    y[SR_PR] += tau * rg * pt * pt / (2.0 * d * d);
    return SR_STEP_OK;
}

/* H2 = -pr^2/2: r -= tau pr. */
static inline void flow_h2(double y[SR_DIM], double tau) { y[SR_R] -= tau * y[SR_PR]; }

/* H3 = rg pr^2/(2r): pr/sqrt(r) is constant and r^(3/2) moves linearly:
 * k = 1 + (3/2) rg pr tau / r^2; pr *= k^(1/3); r *= k^(2/3) (needs k > 0). */
static inline int flow_h3(double rg, double y[SR_DIM], double tau)
{
    double r = y[SR_R];
    double x = 1.5 * rg * y[SR_PR] * tau / (r * r);
    if (!(x > -1.0))
        return SR_STEP_H3_DOMAIN;
    double c = cbrt_one_plus(x);
    y[SR_PR] *= c;
    y[SR_R] = r * c * c;
    return SR_STEP_OK;
}

/* H4 = -pth^2/(2r^2): pr -= tau pth^2/r^3; th -= tau pth/r^2. */
static inline void flow_h4(double y[SR_DIM], double tau)
{
    double r = y[SR_R], pth = y[SR_PTH], ir2 = 1.0 / (r * r);
    y[SR_PR] -= tau * pth * pth * ir2 / r;
    y[SR_TH] -= tau * pth * ir2;
}

/* H5 = -pph^2/(2 r^2 sin^2 th): pr -= tau pph^2/(r^3 sin^2 th);
 * pth -= tau pph^2 cos th/(r^2 sin^3 th); ph -= tau pph/(r^2 sin^2 th). */
static inline void flow_h5(double y[SR_DIM], double tau)
{
    double r = y[SR_R], pph = y[SR_PPH], s = sin(y[SR_TH]), c = cos(y[SR_TH]);
    double a = tau * pph / (r * r * s * s);
    y[SR_PR] -= a * pph / r;
    y[SR_PTH] -= a * pph * c / s;
    y[SR_PH] -= a;
}

/* H5 in the orbit plane (sin th = 1): the angular term -L^2/(2r^2). */
static inline void flow_h5_planar(double y[SR_DIM], double tau)
{
    double r = y[SR_R], pph = y[SR_PPH];
    double a = tau * pph / (r * r);
    y[SR_PR] -= a * pph / r;
    y[SR_PH] -= a;
}

/* V = H1 + H5 in the orbit plane: both depend on r only, so they commute
 * and are applied as one kick at the same r. */
static inline int flow_kick(double rg, double y[SR_DIM], double tau)
{
    double r = y[SR_R], d = r - rg, pt = y[SR_PT], pph = y[SR_PPH];
    if (!(d > 0))
        return SR_STEP_HORIZON;
    /* One division for 1/r and 1/d: each stage's kick sits on the step's
     * dependency chain, where a division is the slowest link. */
    double inv = 1.0 / (r * d), ir = d * inv, id = r * inv, ir2 = ir * ir;
    y[SR_PR] += tau * (0.5 * rg * pt * pt * id * id - pph * pph * ir2 * ir);
    y[SR_PH] -= tau * pph * ir2;
    return SR_STEP_OK;
}

/* ---- compositions: S(w1 h) S(w2 h) ... with merged outer half-steps ---- */

typedef enum { FAMILY_PAPER_GLOBAL, FAMILY_PAPER_PLANAR, FAMILY_GROUPED } family;

typedef struct {
    int stages;
    const double *w;
} composition;

/* The inner part of S2 (everything between the outer half-steps). */
static inline int inner(family fam, double rg, double y[SR_DIM], double h)
{
    int st;
    switch (fam) {
    case FAMILY_GROUPED:
        flow_h2(y, 0.5 * h);
        if ((st = flow_h3(rg, y, h)))
            return st;
        flow_h2(y, 0.5 * h);
        return SR_STEP_OK;
    case FAMILY_PAPER_PLANAR:
        flow_h2(y, 0.5 * h);
        if ((st = flow_h3(rg, y, 0.5 * h)))
            return st;
        flow_h5_planar(y, h);
        if ((st = flow_h3(rg, y, 0.5 * h)))
            return st;
        flow_h2(y, 0.5 * h);
        return SR_STEP_OK;
    case FAMILY_PAPER_GLOBAL:
        flow_h2(y, 0.5 * h);
        if ((st = flow_h3(rg, y, 0.5 * h)))
            return st;
        flow_h4(y, 0.5 * h);
        flow_h5(y, h);
        flow_h4(y, 0.5 * h);
        if ((st = flow_h3(rg, y, 0.5 * h)))
            return st;
        flow_h2(y, 0.5 * h);
        return SR_STEP_OK;
    }
    return SR_STEP_OK;
}

static inline int outer(family fam, double rg, double y[SR_DIM], double h)
{
    if (fam == FAMILY_GROUPED)
        return flow_kick(rg, y, h);
    return flow_h1(rg, y, h, fam == FAMILY_PAPER_GLOBAL);
}

static sr_step_status compose(family fam, const composition *c, double rg, double y[SR_DIM], double h,
                              sr_step_counts *counts)
{
    int st;
    if ((st = outer(fam, rg, y, 0.5 * c->w[0] * h)))
        return (sr_step_status)st;
    for (int i = 0; i < c->stages; i++) {
        if ((st = inner(fam, rg, y, c->w[i] * h)))
            return (sr_step_status)st;
        double next = i + 1 < c->stages ? c->w[i + 1] : 0.0;
        if ((st = outer(fam, rg, y, 0.5 * (c->w[i] + next) * h)))
            return (sr_step_status)st;
    }
    counts->evaluations += c->stages + 1;
    for (int i = 0; i < SR_DIM; i++)
        if (!isfinite(y[i]))
            return SR_STEP_NON_FINITE;
    return SR_STEP_OK;
}

/* Weights. Yoshida 1990, Phys. Lett. A 150, 262: triple jump
 * d1 = 1/(2 - 2^(1/3)), d2 = 1 - 2 d1 (docs/physics.md, §5.4), and order 6 solution A. */
static const double w_s2[] = {1.0};
static const double w_yoshida4[] = {1.3512071919596578, -1.7024143839193155, 1.3512071919596578};
/* Suzuki 1990, Phys. Lett. A 146, 319: p = 1/(4 - 4^(1/3)), stages p p (1-4p) p p. */
#define SUZUKI_P 0.41449077179437573714
static const double w_suzuki5[] = {SUZUKI_P, SUZUKI_P, 1.0 - 4.0 * SUZUKI_P, SUZUKI_P, SUZUKI_P};
/* Yoshida 1990 Table 1, order 6, solution A: w1..w3, w0 = 1 - 2(w1+w2+w3),
 * applied as w3 w2 w1 w0 w1 w2 w3. */
#define Y6_W1 (-1.17767998417887)
#define Y6_W2 0.235573213359357
#define Y6_W3 0.784513610477560
#define Y6_W0 (1.0 - 2.0 * (Y6_W1 + Y6_W2 + Y6_W3))
static const double w_yoshida6[] = {Y6_W3, Y6_W2, Y6_W1, Y6_W0, Y6_W1, Y6_W2, Y6_W3};

/* Kahan & Li 1997, Math. Comp. 66, 1089 (as tabulated in Hairer, Lubich,
 * Wanner, Geometric Numerical Integration, V.3.2): symmetric compositions
 * chosen for small error constants rather than few stages: s9odr6a, order 6
 * in 9 stages, and s17odr8a, order 8 in 17. */
static const double w_kahanli6[] = {
    0.39216144400731413928,  0.33259913678935943860, -0.70624617255763935981,
    0.082213596293550800230, 0.79854399093482996340, 0.082213596293550800230,
    -0.70624617255763935981, 0.33259913678935943860, 0.39216144400731413928};
static const double w_kahanli8[] = {
    0.13020248308889008088,  0.56116298177510838456,  -0.38947496264484728641, 0.15884190655515560090,
    -0.39590389413323757734, 0.18453964097831570709,  0.25837438768632204729,  0.29501172360931029887,
    -0.60550853383003451170, 0.29501172360931029887,  0.25837438768632204729,  0.18453964097831570709,
    -0.39590389413323757734, 0.15884190655515560090,  -0.38947496264484728641, 0.56116298177510838456,
    0.13020248308889008088};

/* The stage count is the weights' own length. */
#define COMPOSITION(w) {(int)(sizeof w / sizeof w[0]), w}
static const composition c_s2 = COMPOSITION(w_s2), c_y4 = COMPOSITION(w_yoshida4),
                         c_suzuki5 = COMPOSITION(w_suzuki5), c_y6 = COMPOSITION(w_yoshida6),
                         c_kl6 = COMPOSITION(w_kahanli6), c_kl8 = COMPOSITION(w_kahanli8);

/* ---- the registry rows ---- */

static sr_step_status step_s2(const sr_system *sys, const sr_step_params *par, double y[SR_DIM], double *h,
                              double *h_next, sr_step_counts *counts)
{
    family fam = sys->frame == SR_FRAME_GLOBAL ? FAMILY_PAPER_GLOBAL : FAMILY_PAPER_PLANAR;
    return compose(fam, &c_s2, sys->rg, y, *h, counts);
}

static sr_step_status step_s4(const sr_system *sys, const sr_step_params *par, double y[SR_DIM], double *h,
                              double *h_next, sr_step_counts *counts)
{
    family fam = sys->frame == SR_FRAME_GLOBAL ? FAMILY_PAPER_GLOBAL : FAMILY_PAPER_PLANAR;
    return compose(fam, &c_y4, sys->rg, y, *h, counts);
}

#define GROUPED_STEPPER(fn, comp)                                                                  \
    static sr_step_status fn(const sr_system *sys, const sr_step_params *par, double y[SR_DIM],   \
                             double *h, double *h_next, sr_step_counts *counts)                   \
    {                                                                                              \
        return compose(FAMILY_GROUPED, &comp, sys->rg, y, *h, counts);                             \
    }
GROUPED_STEPPER(step_yoshida4_grouped, c_y4)
GROUPED_STEPPER(step_suzuki5_grouped, c_suzuki5)
GROUPED_STEPPER(step_yoshida6_grouped, c_y6)
GROUPED_STEPPER(step_kahanli6_grouped, c_kl6)
GROUPED_STEPPER(step_kahanli8_grouped, c_kl8)

static const struct sr_method_ops ops_s2 = {NULL, NULL, step_s2}, ops_s4 = {NULL, NULL, step_s4},
                                  ops_y4g = {NULL, NULL, step_yoshida4_grouped},
                                  ops_s5g = {NULL, NULL, step_suzuki5_grouped},
                                  ops_y6g = {NULL, NULL, step_yoshida6_grouped},
                                  ops_kl6g = {NULL, NULL, step_kahanli6_grouped},
                                  ops_kl8g = {NULL, NULL, step_kahanli8_grouped};

const sr_method sr_method_s2 = {"s2", "the paper's symmetric 2nd-order split (H1..H5, paper order)", 2,
                                SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC,
                                SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL, &ops_s2, SR_TAU_RG_OTHERS};
const sr_method sr_method_s4 = {"s4", "the paper's 4th order: Yoshida triple jump of s2", 4,
                                SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC,
                                SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL, &ops_s4, SR_TAU_RG_OTHERS};
const sr_method sr_method_yoshida4_grouped = {
    "yoshida4-grouped", "Yoshida triple jump over the grouped planar split (kick H1+H5 at one r)", 4,
    SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC, SR_FRAMES_PLANAR, &ops_y4g, SR_TAU_RG_OTHERS};
const sr_method sr_method_suzuki5_grouped = {
    "suzuki5-grouped", "Suzuki 5-stage 4th order over the grouped planar split", 4,
    SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC, SR_FRAMES_PLANAR, &ops_s5g, SR_TAU_RG_OTHERS};
const sr_method sr_method_yoshida6_grouped = {
    "yoshida6-grouped", "Yoshida 6th order (solution A, 7 stages) over the grouped planar split", 6,
    SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC, SR_FRAMES_PLANAR, &ops_y6g, SR_TAU_RG_OTHERS};
const sr_method sr_method_kahanli6_grouped = {
    "kahanli6-grouped", "Kahan-Li 6th order (s9odr6a, 9 stages) over the grouped planar split", 6,
    SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC, SR_FRAMES_PLANAR, &ops_kl6g, SR_TAU_RG_OTHERS};
const sr_method sr_method_kahanli8_grouped = {
    "kahanli8-grouped", "Kahan-Li 8th order (s17odr8a, 17 stages) over the grouped planar split", 8,
    SR_METHOD_EXPLICIT | SR_METHOD_SYMPLECTIC, SR_FRAMES_PLANAR, &ops_kl8g, SR_TAU_RG_DEFAULT};
