/* dopri5.c — adaptive explicit Runge–Kutta: Dormand–Prince 5(4) with local
 * extrapolation on Hamilton's equations in canonical variables. Owns the
 * tableau, the stages and the trial step with its error estimate; must not
 * size steps: accepting, rejecting and the next step are the controller's
 * (step_control.h). References: Dormand & Prince (1980), J. Comput. Appl.
 * Math. 6, 19–26; Hairer, Norsett & Wanner, Solving ODEs I (1993) §II.5. */
#include <math.h>

#include "integrator.h"
#include "step_control.h"

/* Tableau (Dormand & Prince 1980; HNW I §II.5). The system is autonomous, so
 * the nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1) are not needed. The 5th-order
 * weights b are the last row of A (FSAL: stage 7 is F at the new point);
 * e = b - b* (b* the 4th-order weights) gives the error estimate. */
static const double a21 = 1.0 / 5;
static const double a31 = 3.0 / 40, a32 = 9.0 / 40;
static const double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
static const double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
static const double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                    a65 = -5103.0 / 18656;
static const double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84;
static const double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                    e6 = 22.0 / 525, e7 = -1.0 / 40;

/* One explicit Dormand–Prince step of size h from y with k[0] = F(y) given:
 * fills k[1..5] (stages 2..6) and y5, the 5th-order result. The sums run over
 * all SR_DIM slots: F is 0 in the slots a frame does not move (pt, pph;
 * planar also t, th, pth), so those keep their values exactly. */
static sr_step_status dp5_stages(const sr_system *sys, const double y[SR_DIM], double h, double k[7][SR_DIM],
                                 double y5[SR_DIM], long *evaluations)
{
    const double rg = sys->rg;
    double u[SR_DIM];
#define DP5_STAGE(s, expr)                                                                                   \
    do {                                                                                                     \
        for (int c = 0; c < SR_DIM; c++)                                                                     \
            u[c] = y[c] + h * (expr);                                                                        \
        if (u[SR_R] <= rg)                                                                                   \
            return SR_STEP_HORIZON;                                                                          \
        sr_hamilton_rhs(sys, u, k[s]);                                                                       \
        ++*evaluations;                                                                                      \
    } while (0)
    DP5_STAGE(1, a21 * k[0][c]);
    DP5_STAGE(2, a31 * k[0][c] + a32 * k[1][c]);
    DP5_STAGE(3, a41 * k[0][c] + a42 * k[1][c] + a43 * k[2][c]);
    DP5_STAGE(4, a51 * k[0][c] + a52 * k[1][c] + a53 * k[2][c] + a54 * k[3][c]);
    DP5_STAGE(5, a61 * k[0][c] + a62 * k[1][c] + a63 * k[2][c] + a64 * k[3][c] + a65 * k[4][c]);
#undef DP5_STAGE
    double sum = 0.0;
    for (int c = 0; c < SR_DIM; c++) {
        y5[c] = y[c] + h * (b1 * k[0][c] + b3 * k[2][c] + b4 * k[3][c] + b5 * k[4][c] + b6 * k[5][c]);
        sum += y5[c];
    }
    if (!isfinite(sum))
        return SR_STEP_NON_FINITE;
    return y5[SR_R] <= rg ? SR_STEP_HORIZON : SR_STEP_OK;
}

/* The stages of one step, kept across its trials: k[0] = F(y) is computed
 * once per call, and reused by every trial after a rejection (FSAL across
 * rejections only: no state survives between calls, so an accepted step
 * costs 7 evaluations, 6 more per rejection). */
typedef struct {
    const sr_system *sys;
    double k[7][SR_DIM];
} dp5_work;

/* The trial step the controller drives (step_control.h): y5 = the 5th-order
 * result of a step h from y, its error estimate h sum e_i k_i, with
 * k[6] = F(y5). */
static inline sr_step_status dp5_trial(void *work, const double y[SR_DIM], double h, double tol,
                                       double y5[SR_DIM], double *err, sr_step_counts *counts)
{
    dp5_work *w = work;
    double(*k)[SR_DIM] = w->k;
    sr_step_status st = dp5_stages(w->sys, y, h, k, y5, &counts->evaluations);
    if (st != SR_STEP_OK)
        return st;
    sr_hamilton_rhs(w->sys, y5, k[6]);
    counts->evaluations++;
    sr_error_norm norm = {tol, 0.0, 0.0};
    for (int c = SR_T + 1; c < SR_DIM; c++) {
        double e =
            h * (e1 * k[0][c] + e3 * k[2][c] + e4 * k[3][c] + e5 * k[4][c] + e6 * k[5][c] + e7 * k[6][c]);
        sr_error_norm_add(&norm, e, y[c], y5[c]);
    }
    *err = sr_error_norm_value(&norm);
    return SR_STEP_OK;
}

/* Adaptive: the controller (sr_control_adaptive) tries *h, shrinks it on
 * rejection, sets *h to the step taken and *h_next to the proposal. With
 * h_next == NULL it takes exactly *h with no error control (the ray loop
 * lands on the sky sphere this way). */
static sr_step_status dopri5_step(const sr_system *sys, const sr_step_params *par, double y[SR_DIM],
                                  double *h, double *h_next, sr_step_counts *counts)
{
    dp5_work w; /* not zeroed: every stage is written before it is read */
    w.sys = sys;
    double(*k)[SR_DIM] = w.k;
    if (y[SR_R] <= sys->rg)
        return SR_STEP_HORIZON;
    sr_hamilton_rhs(sys, y, k[0]);
    counts->evaluations++;
    double sum = 0.0;
    for (int c = 0; c < SR_DIM; c++)
        sum += y[c] + k[0][c];
    if (!isfinite(sum)) /* no step size can help */
        return SR_STEP_NON_FINITE;
    if (h_next)
        return sr_control_adaptive(dp5_trial, &w, par->tolerance, y, h, h_next, counts);

    double y5[SR_DIM]; /* the landing contract: exactly *h, no error control */
    sr_step_status st = dp5_stages(sys, y, *h, k, y5, &counts->evaluations);
    if (st == SR_STEP_OK)
        for (int c = 0; c < SR_DIM; c++)
            y[c] = y5[c];
    return st;
}

static const struct sr_method_ops dopri5_ops = {NULL, NULL, dopri5_step};

const sr_method sr_method_dopri5 = {
    .name = "dopri5",
    .summary = "adaptive Dormand-Prince 5(4) on Hamilton's equations",
    .order = 5,
    .flags = SR_METHOD_EXPLICIT | SR_METHOD_ADAPTIVE,
    .frames = SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL,
    .ops = &dopri5_ops,
    .tau_rg = SR_TAU_RG_OTHERS,
};
