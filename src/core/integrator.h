/* integrator.h — private contract between the ray loop and the steppers.
 *
 * Owns: the phase-space layout, the per-ray system constants, the stepper
 * function table and the Hamiltonian helpers every stepper shares. A stepper
 * advances one state by one step and reports what went wrong as a value;
 * step_control.h sizes the steps, the loop (tracer.c) owns stop conditions
 * and counters.
 */
#ifndef SR_INTEGRATOR_H
#define SR_INTEGRATOR_H

#include "symray.h"

/* Canonical phase space, covariant momenta, signature (+,-,-,-):
 * H = pt^2/(2f) - f pr^2/2 - pth^2/(2 r^2) - pph^2/(2 r^2 sin^2 th),
 * f = 1 - rg/r; H = 0 on a light ray (docs/physics.md, §2 The Hamiltonian for light rays). */
enum { SR_T, SR_R, SR_TH, SR_PH, SR_PT, SR_PR, SR_PTH, SR_PPH, SR_DIM };

/* Planar frame: the ray's own orbit plane; th = pi/2 and pth = 0 always,
 * SR_PH holds the in-plane angle, pph = -L is constant, t is not integrated
 * (the sky is static). Steppers may leave SR_T, SR_TH, SR_PTH untouched. */

typedef struct {
    sr_frame frame;
    double rg;
} sr_system;

typedef enum {
    SR_STEP_OK = 0,
    SR_STEP_H3_DOMAIN,      /* k = 1 + 3 rg pr tau / (2 r^2) <= 0 */
    SR_STEP_NO_CONVERGENCE, /* implicit iteration cap reached */
    SR_STEP_NON_FINITE,
    SR_STEP_UNDERFLOW,      /* adaptive: h below its floor */
    SR_STEP_HORIZON         /* r <= rg reached inside a step */
} sr_step_status;

typedef struct {
    long evaluations; /* right-hand side or kick evaluations */
    long iterations;  /* implicit fixed-point iterations */
    long rejected;    /* adaptive rejections */
} sr_step_counts;

typedef struct {
    double tolerance;           /* adaptive */
    double iteration_tolerance; /* implicit */
    int max_iterations;         /* implicit */
} sr_step_params;

/* A stepper works on y[SR_DIM]. Steppers that prefer other variables
 * (RK4 on the geodesic equation uses contravariant k^mu in the momentum
 * slots) convert with to_native / to_phase; NULL means canonical.
 *
 * step: advance y by *h. Fixed-step methods use *h as given and leave it.
 * Adaptive methods may shrink *h to what they took and set *h_next (their
 * error control is step_control.h's). On a non-OK return y is unspecified
 * (the loop restores its copy). */
struct sr_method_ops {
    void (*to_native)(const sr_system *sys, const double phase[SR_DIM], double y[SR_DIM]);
    void (*to_phase)(const sr_system *sys, const double y[SR_DIM], double phase[SR_DIM]);
    sr_step_status (*step)(const sr_system *sys, const sr_step_params *par,
                           double y[SR_DIM], double *h, double *h_next,
                           sr_step_counts *counts);
};

/* One method bound to one ray: its steps, its system, its parameters and
 * what its steps cost. */
typedef struct {
    const struct sr_method_ops *ops;
    sr_system sys;
    sr_step_params par;
    sr_step_counts counts;
} sr_stepper;

/* H at a canonical state (either frame; planar uses th = pi/2, pth = 0). */
double sr_hamiltonian(const sr_system *sys, const double y[SR_DIM]);

/* Hamilton's equations dy/ds = (dH/dp, -dH/dq) at a canonical state.
 * Planar: dth = dpth = 0 and the pole terms vanish. Shared by gl4 and dopri5. */
void sr_hamilton_rhs(const sr_system *sys, const double y[SR_DIM], double dy[SR_DIM]);

/* The default method's default step (sr_method.tau_rg), chosen by
 * bench/bench_methods (README, "Default method"): the largest base step at
 * which kahanli8-grouped with the hybrid step meets the accuracy bar
 * 1e-8 max(1, 1e-5/delta) rad on the ray set and on every test that holds
 * the default to it, eyes at 1.01 rg included, with a margin. */
#define SR_TAU_RG_DEFAULT 0.15
/* The default step (sr_method.tau_rg) of every method but the default:
 * 0.04 rg, the step chosen for the default before kahanli8-grouped
 * (yoshida6-grouped), kept so their pictures and accuracy stay as they were. */
#define SR_TAU_RG_OTHERS 0.04

/* The registry rows, one exported per method (methods.c collects them). */
extern const sr_method sr_method_s2, sr_method_s4;
extern const sr_method sr_method_yoshida4_grouped, sr_method_suzuki5_grouped,
    sr_method_yoshida6_grouped, sr_method_kahanli6_grouped, sr_method_kahanli8_grouped;
extern const sr_method sr_method_rk4, sr_method_gl4, sr_method_dopri5;
extern const sr_method sr_method_exact;

#endif
