/* rk4.c — the paper's baseline: classical 4th-order Runge–Kutta on the
 * geodesic equation d^2x/ds^2 = -Gamma k k, in positions and contravariant
 * k^mu = dx^mu/ds (not Hamilton's equations). References: Hairer, Norsett &
 * Wanner, Solving ODEs I (1993) §II.1; Misner, Thorne & Wheeler (1973) ch. 25. */
#include <math.h>

#include "integrator.h"

/* Schwarzschild, ds^2 = f dt^2 - dr^2/f - r^2 (dth^2 + sin^2 th dph^2),
 * f = 1 - rg/r, f' = rg/r^2. The non-zero Christoffel symbols (symmetric in
 * the lower pair), from Gamma^m_ab = g^mn (d_a g_nb + d_b g_na - d_n g_ab)/2:
 *   Gamma^t_tr  =  f'/(2f)   =  rg/(2 r^2 f)
 *   Gamma^r_tt  =  f f'/2    =  rg f/(2 r^2)
 *   Gamma^r_rr  = -f'/(2f)   = -rg/(2 r^2 f)
 *   Gamma^r_thth = -r f,      Gamma^r_phph = -r f sin^2 th
 *   Gamma^th_rth = Gamma^ph_rph = 1/r
 *   Gamma^th_phph = -sin th cos th,  Gamma^ph_thph = cot th
 * so dk^m/ds = -Gamma^m_ab k^a k^b reads (d = r - rg, so r f = d and
 * rg/(r^2 f) = rg/(r d)):
 *   dk^t  = -rg/(r d) k^t k^r
 *   dk^r  = -rg d/(2 r^3) (k^t)^2 + rg/(2 r d) (k^r)^2 + d ((k^th)^2 + sin^2 th (k^ph)^2)
 *   dk^th = -(2/r) k^r k^th + sin th cos th (k^ph)^2
 *   dk^ph = -(2/r) k^r k^ph - 2 cot th k^th k^ph
 * Native state: the q slots as in the phase space, and k^t, k^r, k^th, k^ph
 * in the SR_PT, SR_PR, SR_PTH, SR_PPH slots. Planar: th = pi/2, k^th = 0;
 * the state is (r, ph, k^t, k^r, k^ph) and t is not integrated. */

/* ---- phase space <-> native: k^mu = g^mu nu p_nu, signature (+,-,-,-) ---- */

static void rk4_to_native(const sr_system *sys, const double p[SR_DIM], double y[SR_DIM])
{
    const double r = p[SR_R], f = 1.0 - sys->rg / r, ir2 = 1.0 / (r * r);
    for (int i = 0; i < SR_DIM; i++)
        y[i] = p[i];
    y[SR_PT] = p[SR_PT] / f;  /* k^t = pt/f */
    y[SR_PR] = -f * p[SR_PR]; /* k^r = -f pr */
    if (sys->frame == SR_FRAME_PLANAR) {
        y[SR_PPH] = -p[SR_PPH] * ir2; /* k^ph = -pph/r^2; the TH, PTH slots pass through */
        return;
    }
    const double s = sin(p[SR_TH]);
    y[SR_PTH] = -p[SR_PTH] * ir2;           /* k^th = -pth/r^2 */
    y[SR_PPH] = -p[SR_PPH] * ir2 / (s * s); /* k^ph = -pph/(r^2 sin^2 th) */
}

static void rk4_to_phase(const sr_system *sys, const double y[SR_DIM], double p[SR_DIM])
{
    const double r = y[SR_R], f = 1.0 - sys->rg / r, r2 = r * r;
    for (int i = 0; i < SR_DIM; i++)
        p[i] = y[i];
    p[SR_PT] = f * y[SR_PT];
    p[SR_PR] = -y[SR_PR] / f;
    if (sys->frame == SR_FRAME_PLANAR) {
        p[SR_PPH] = -r2 * y[SR_PPH];
        return;
    }
    const double s = sin(y[SR_TH]);
    p[SR_PTH] = -r2 * y[SR_PTH];
    p[SR_PPH] = -r2 * s * s * y[SR_PPH];
}

/* ---- planar: five scalars, no trigonometry ---- */

typedef struct {
    double r, ph, kt, kr, kph;
} planar_state;

static inline planar_state geodesic_planar(double rg, planar_state u)
{
    const double d = u.r - rg, q = 1.0 / (u.r * d), ir = d * q;
    planar_state du;
    du.r = u.kr;
    du.ph = u.kph;
    du.kt = -rg * q * u.kt * u.kr;
    du.kr = -0.5 * rg * d * ir * ir * ir * u.kt * u.kt + 0.5 * rg * q * u.kr * u.kr + d * u.kph * u.kph;
    du.kph = -2.0 * ir * u.kr * u.kph;
    return du;
}

static inline planar_state axpy_planar(planar_state u, double h, planar_state k)
{
    planar_state v = {u.r + h * k.r, u.ph + h * k.ph, u.kt + h * k.kt, u.kr + h * k.kr, u.kph + h * k.kph};
    return v;
}

static sr_step_status rk4_step_planar(double rg, double y[SR_DIM], double h)
{
    const planar_state u = {y[SR_R], y[SR_PH], y[SR_PT], y[SR_PR], y[SR_PPH]};
    if (u.r <= rg)
        return SR_STEP_HORIZON;
    const planar_state k1 = geodesic_planar(rg, u);
    const planar_state u2 = axpy_planar(u, 0.5 * h, k1);
    if (u2.r <= rg)
        return SR_STEP_HORIZON;
    const planar_state k2 = geodesic_planar(rg, u2);
    const planar_state u3 = axpy_planar(u, 0.5 * h, k2);
    if (u3.r <= rg)
        return SR_STEP_HORIZON;
    const planar_state k3 = geodesic_planar(rg, u3);
    const planar_state u4 = axpy_planar(u, h, k3);
    if (u4.r <= rg)
        return SR_STEP_HORIZON;
    const planar_state k4 = geodesic_planar(rg, u4);
    const double w = h / 6.0;
    y[SR_R] = u.r + w * (k1.r + 2.0 * (k2.r + k3.r) + k4.r);
    y[SR_PH] = u.ph + w * (k1.ph + 2.0 * (k2.ph + k3.ph) + k4.ph);
    y[SR_PT] = u.kt + w * (k1.kt + 2.0 * (k2.kt + k3.kt) + k4.kt);
    y[SR_PR] = u.kr + w * (k1.kr + 2.0 * (k2.kr + k3.kr) + k4.kr);
    y[SR_PPH] = u.kph + w * (k1.kph + 2.0 * (k2.kph + k3.kph) + k4.kph);
    if (!isfinite(y[SR_R] + y[SR_PH] + y[SR_PT] + y[SR_PR] + y[SR_PPH]))
        return SR_STEP_NON_FINITE;
    return y[SR_R] <= rg ? SR_STEP_HORIZON : SR_STEP_OK;
}

/* ---- global: all eight slots ---- */

static inline void geodesic_global(double rg, const double y[SR_DIM], double dy[SR_DIM])
{
    const double r = y[SR_R], d = r - rg, s = sin(y[SR_TH]), c = cos(y[SR_TH]);
    const double q = 1.0 / (r * d), ir = d * q, cot = c / s;
    const double kt = y[SR_PT], kr = y[SR_PR], kth = y[SR_PTH], kph = y[SR_PPH];
    dy[SR_T] = kt;
    dy[SR_R] = kr;
    dy[SR_TH] = kth;
    dy[SR_PH] = kph;
    dy[SR_PT] = -rg * q * kt * kr;
    dy[SR_PR] =
        -0.5 * rg * d * ir * ir * ir * kt * kt + 0.5 * rg * q * kr * kr + d * (kth * kth + s * s * kph * kph);
    dy[SR_PTH] = -2.0 * ir * kr * kth + s * c * kph * kph;
    dy[SR_PPH] = -2.0 * kph * (ir * kr + cot * kth);
}

static sr_step_status rk4_step_global(double rg, double y[SR_DIM], double h)
{
    double k1[SR_DIM], k2[SR_DIM], k3[SR_DIM], k4[SR_DIM], u[SR_DIM];
    if (y[SR_R] <= rg)
        return SR_STEP_HORIZON;
    geodesic_global(rg, y, k1);
    for (int i = 0; i < SR_DIM; i++)
        u[i] = y[i] + 0.5 * h * k1[i];
    if (u[SR_R] <= rg)
        return SR_STEP_HORIZON;
    geodesic_global(rg, u, k2);
    for (int i = 0; i < SR_DIM; i++)
        u[i] = y[i] + 0.5 * h * k2[i];
    if (u[SR_R] <= rg)
        return SR_STEP_HORIZON;
    geodesic_global(rg, u, k3);
    for (int i = 0; i < SR_DIM; i++)
        u[i] = y[i] + h * k3[i];
    if (u[SR_R] <= rg)
        return SR_STEP_HORIZON;
    geodesic_global(rg, u, k4);
    const double w = h / 6.0;
    double sum = 0.0;
    for (int i = 0; i < SR_DIM; i++) {
        y[i] += w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        sum += y[i];
    }
    if (!isfinite(sum))
        return SR_STEP_NON_FINITE;
    return y[SR_R] <= rg ? SR_STEP_HORIZON : SR_STEP_OK;
}

/* Fixed step: *h is used as given and left alone; h_next is not touched. */
static sr_step_status rk4_step(const sr_system *sys, const sr_step_params *par, double y[SR_DIM], double *h,
                               double *h_next, sr_step_counts *counts)
{
    (void)par;
    (void)h_next;
    counts->evaluations += 4;
    if (sys->frame == SR_FRAME_PLANAR)
        return rk4_step_planar(sys->rg, y, *h);
    return rk4_step_global(sys->rg, y, *h);
}

static const struct sr_method_ops rk4_ops = {rk4_to_native, rk4_to_phase, rk4_step};

const sr_method sr_method_rk4 = {
    .name = "rk4",
    .summary = "classical Runge-Kutta 4 on the geodesic equation (the 2001 paper's baseline)",
    .order = 4,
    .flags = SR_METHOD_EXPLICIT,
    .frames = SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL,
    .ops = &rk4_ops,
    .tau_rg = SR_TAU_RG_OTHERS,
};
