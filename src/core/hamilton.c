/* hamilton.c — the ray Hamiltonian H(q, p) in Schwarzschild coordinates and
 * Hamilton's equations dq/ds = dH/dp, dp/ds = -dH/dq (integrator.h), shared
 * by gl4 and dopri5. Reference: Misner, Thorne & Wheeler (1973) ch. 25
 * (geodesics as a Hamiltonian flow); H is docs/physics.md's (§2), signature (+,-,-,-). */
#include <math.h>

#include "integrator.h"

/* H = pt^2/(2f) - f pr^2/2 - pth^2/(2 r^2) - pph^2/(2 r^2 sin^2 th). */
double sr_hamiltonian(const sr_system *sys, const double y[SR_DIM])
{
    const double r = y[SR_R], f = 1.0 - sys->rg / r;
    const double pt = y[SR_PT], pr = y[SR_PR], pph = y[SR_PPH];
    const double r2 = r * r;
    if (sys->frame == SR_FRAME_PLANAR)
        return 0.5 * (pt * pt / f - f * pr * pr - pph * pph / r2);
    const double s = sin(y[SR_TH]), pth = y[SR_PTH];
    return 0.5 * (pt * pt / f - f * pr * pr - pth * pth / r2 - pph * pph / (r2 * s * s));
}

/* With d = r - rg and q = 1/(r d), one division gives 1/r = d q, f = d/r and
 * 1/f = r^2 q (global: plus 1/sin th, a second division kept independent of
 * the first so that the two overlap). Then
 *   dt   =  pt/f                 dr   = -f pr
 *   dth  = -pth/r^2              dph  = -pph/(r^2 sin^2 th)
 *   dpr  =  rg (pt^2/f^2 + pr^2)/(2 r^2) - (pth^2 + pph^2/sin^2 th)/r^3
 *   dpth = -pph^2 cos th/(r^2 sin^3 th)
 *   dpt  =  dpph = 0             (t and ph are cyclic).
 * Planar: th = pi/2, pth = 0, so dt, dth, dpth are set to 0 (t is not
 * integrated there): a stepper that sweeps all SR_DIM slots leaves the slots
 * the planar frame does not use untouched. */
void sr_hamilton_rhs(const sr_system *sys, const double y[SR_DIM], double dy[SR_DIM])
{
    const double rg = sys->rg, r = y[SR_R], d = r - rg, rd = r * d;
    const double pt = y[SR_PT], pr = y[SR_PR], pph = y[SR_PPH];

    if (sys->frame == SR_FRAME_PLANAR) {
        const double q = 1.0 / rd;
        const double ir = d * q, ir2 = ir * ir, inv_f = r * r * q;
        dy[SR_T] = 0.0;
        dy[SR_R] = -d * ir * pr;
        dy[SR_TH] = 0.0;
        dy[SR_PH] = -pph * ir2;
        dy[SR_PT] = 0.0;
        dy[SR_PR] = 0.5 * rg * ir2 * (pt * pt * inv_f * inv_f + pr * pr) - pph * pph * ir2 * ir;
        dy[SR_PTH] = 0.0;
        dy[SR_PPH] = 0.0;
        return;
    }
    const double th = y[SR_TH], s = sin(th), c = cos(th), pth = y[SR_PTH];
    const double q = 1.0 / rd, inv_s = 1.0 / s;
    const double ir = d * q, ir2 = ir * ir, inv_f = r * r * q;
    const double a = pph * ir2 * inv_s * inv_s; /* pph/(r^2 sin^2 th) = -dph */
    dy[SR_T] = pt * inv_f;
    dy[SR_R] = -d * ir * pr;
    dy[SR_TH] = -pth * ir2;
    dy[SR_PH] = -a;
    dy[SR_PT] = 0.0;
    dy[SR_PR] = 0.5 * rg * ir2 * (pt * pt * inv_f * inv_f + pr * pr) - (pth * pth * ir2 + a * pph) * ir;
    dy[SR_PTH] = -a * pph * c * inv_s;
    dy[SR_PPH] = 0.0;
}
