/* gl4.c — the paper's implicit symplectic baseline: 2-stage Gauss–Legendre
 * (order 4) on Hamilton's equations in canonical variables, the stages solved
 * by fixed-point iteration. References: Butcher (1964), "Implicit Runge-Kutta
 * processes"; Hairer, Norsett & Wanner, Solving ODEs I (1993) §II.7. */
#include <math.h>

#include "integrator.h"

/* Butcher tableau: c = 1/2 -+ sqrt(3)/6, A = [[1/4, 1/4 - sqrt(3)/6],
 * [1/4 + sqrt(3)/6, 1/4]], b = (1/2, 1/2). */
#define GL4_SQRT3_6 0.28867513459481288225 /* sqrt(3)/6 */
static const double a11 = 0.25, a12 = 0.25 - GL4_SQRT3_6;
static const double a21 = 0.25 + GL4_SQRT3_6, a22 = 0.25;

/* Fixed step (*h is used as given and left alone). The stage equations
 * K_i = F(y + h sum_j a_ij K_j), i = 1, 2, are solved by fixed-point (Jacobi)
 * sweeps from the predictor K_1 = K_2 = F(y); each sweep gains about one
 * power of h. The change of sweep m, in units of the tolerance,
 *     delta_m = max over slots c and stages i of
 *               |h| |K_i,m[c] - K_i,m-1[c]| / (iteration_tolerance (1 + |y[c]|)),
 * is how far the stage values Y_i moved. Converged when delta_m <= 1, or,
 * from the second sweep on, when the geometric estimate of what is left,
 * theta/(1 - theta) delta_m with theta = delta_m/delta_m-1 < 1, is <= 1
 * (Hairer & Wanner, Solving ODEs II (1996) §IV.8): this saves the last,
 * merely confirming sweep. The step then uses the last K. A sweep that turns
 * non-finite ends the iteration early as SR_STEP_NO_CONVERGENCE. The sweeps
 * run over all SR_DIM slots: F is 0 in the slots a frame does not move (pt,
 * pph; planar also t, th, pth), so those stay exactly as they were.
 * Evaluations: 1 (predictor) + 2 per sweep. */
static sr_step_status gl4_step(const sr_system *sys, const sr_step_params *par, double y[SR_DIM],
                               double *h_io, double *h_next, sr_step_counts *counts)
{
    (void)h_next; /* fixed step: *h is used as given and left alone */
    const double h = *h_io;
    const double rg = sys->rg;
    double k1[SR_DIM], k2[SR_DIM], y1[SR_DIM], y2[SR_DIM], n1[SR_DIM], n2[SR_DIM];
    double inv_tol[SR_DIM];

    if (y[SR_R] <= rg)
        return SR_STEP_HORIZON;
    sr_hamilton_rhs(sys, y, k1);
    counts->evaluations++;
    double sum = 0.0;
    for (int c = 0; c < SR_DIM; c++) {
        k2[c] = k1[c];
        sum += y[c] + k1[c];
        inv_tol[c] = fabs(h) / (par->iteration_tolerance * (1.0 + fabs(y[c])));
    }
    if (!isfinite(sum))
        return SR_STEP_NON_FINITE;

    sr_step_status st = SR_STEP_NO_CONVERGENCE;
    double delta_old = INFINITY;
    int it = 0;
    while (it < par->max_iterations) {
        it++;
        for (int c = 0; c < SR_DIM; c++) {
            y1[c] = y[c] + h * (a11 * k1[c] + a12 * k2[c]);
            y2[c] = y[c] + h * (a21 * k1[c] + a22 * k2[c]);
        }
        if (y1[SR_R] <= rg || y2[SR_R] <= rg) {
            it--; /* this sweep evaluated nothing */
            st = SR_STEP_HORIZON;
            break;
        }
        sr_hamilton_rhs(sys, y1, n1);
        sr_hamilton_rhs(sys, y2, n2);
        double delta = 0.0, all = 0.0; /* all: a NaN or infinity anywhere shows here */
        for (int c = 0; c < SR_DIM; c++) {
            double d1 = fabs(n1[c] - k1[c]), d2 = fabs(n2[c] - k2[c]);
            double d = (d1 > d2 ? d1 : d2) * inv_tol[c];
            delta = d > delta ? d : delta;
            all += d1 + d2;
            k1[c] = n1[c];
            k2[c] = n2[c];
        }
        if (!isfinite(all))
            break;
        double theta = delta / delta_old; /* 0 on the first sweep: not used */
        if (delta <= 1.0 || (it >= 2 && theta < 1.0 && theta * delta <= 1.0 - theta)) {
            st = SR_STEP_OK;
            break;
        }
        delta_old = delta;
    }
    counts->iterations += it;
    counts->evaluations += 2 * it;
    if (st != SR_STEP_OK)
        return st;

    sum = 0.0;
    for (int c = 0; c < SR_DIM; c++) {
        y[c] += 0.5 * h * (k1[c] + k2[c]);
        sum += y[c];
    }
    if (!isfinite(sum))
        return SR_STEP_NON_FINITE;
    return y[SR_R] <= rg ? SR_STEP_HORIZON : SR_STEP_OK;
}

static const struct sr_method_ops gl4_ops = {NULL, NULL, gl4_step};

const sr_method sr_method_gl4 = {
    .name = "gl4",
    .summary = "2-stage Gauss-Legendre, implicit symplectic order 4 (fixed-point iteration)",
    .order = 4,
    .flags = SR_METHOD_IMPLICIT | SR_METHOD_SYMPLECTIC,
    .frames = SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL,
    .ops = &gl4_ops,
    .tau_rg = SR_TAU_RG_OTHERS,
};
