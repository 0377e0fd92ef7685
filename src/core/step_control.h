/* step_control.h — private to src/core: step-size control, the one place
 * that decides how long a step is (GSL's gsl_odeiv2_control in spirit).
 * Owns: the fixed and hybrid step rules and the shrink-and-retry of a step
 * found too large. Must not: step (the steppers do, integrator.h) or decide
 * a ray's fate (the ray loop does, tracer.c). Never allocates, never prints.
 *
 * All of it is inline: each rule runs once a step, and out of line the call
 * (and the check behind a pointer) cost ~8% of a step.
 */
#ifndef SR_STEP_CONTROL_H
#define SR_STEP_CONTROL_H

#include <string.h>

#include "integrator.h"
#include "policy.h"

/* A step too large (k <= 0, or a forbidden turn) is halved at most this
 * often before the ray fails with SR_REASON_STEP_TOO_LARGE. */
#define SR_MAX_SHRINKS 12

/* The step rule of one ray, and the adaptive controller's proposal. */
typedef struct {
    sr_step_policy policy; /* fixed or hybrid (methods that do not size their own steps) */
    double tau;            /* the step (fixed), the base step (hybrid) */
    double rg;
    int adaptive;  /* the method sizes its own steps (SR_METHOD_ADAPTIVE) */
    double h_next; /* adaptive: the next step to try (tau at the start) */
} sr_step_control;

static inline void sr_control_start(sr_step_control *c, const sr_integration *in, double rg)
{
    c->policy = in->step;
    c->tau = in->tau;
    c->rg = rg;
    c->adaptive = (in->method->flags & SR_METHOD_ADAPTIVE) != 0;
    c->h_next = in->tau;
}

/* The step the rule gives at radius r. fixed: tau. hybrid: tau inside
 * SR_HYBRID_NEAR rg, growing with r outside (not symplectic where it varies:
 * far out, rays do not wind), shrinking inside the photon sphere with f^2,
 * f = 1 - rg/r: there pr ~ 1/f and the split flows H2, H3 each move r by
 * ~ tau/f while r - rg ~ f, so a step shrinking only with f would still be
 * too coarse (measured: 1e-2 rad errors from r = 1.01 rg). */
static inline double sr_control_base_step(sr_step_policy policy, double tau, double rg, double r)
{
    if (policy == SR_STEP_FIXED)
        return tau;
    double g = r > SR_HYBRID_NEAR * rg ? r / (SR_HYBRID_NEAR * rg) : 1.0;
    double f3 = 3.0 * (1.0 - rg / r); /* 1 on the photon sphere */
    return tau * g * (f3 < 1.0 ? f3 * f3 : 1.0);
}

/* Nonzero if a step the stepper took is still too large (for the ray loop:
 * a turn the metric forbids, tracer.c). y: the state it reached. */
typedef int (*sr_step_check)(const void *ctx, const double y[SR_DIM]);

/* One step of s from y0 at radius r (y holds y0 on entry), sized by the rule
 * (adaptive: by the method's own error control from c->h_next, which it
 * updates). A step too large (SR_STEP_H3_DOMAIN: k <= 0 in the H3 flow; or
 * too_large(ctx, y)) is taken again from y0 with half the step, at most
 * SR_MAX_SHRINKS times, each counted as a rejection. *h: the step taken. On
 * a non-OK return y is unspecified; SR_STEP_H3_DOMAIN: the shrinks ran out. */
static inline sr_step_status sr_control_step(sr_step_control *c, sr_stepper *s, const double y0[SR_DIM],
                                             double r, double y[SR_DIM], double *h, sr_step_check too_large,
                                             const void *ctx)
{
    double hh = c->adaptive ? c->h_next : sr_control_base_step(c->policy, c->tau, c->rg, r);
    sr_step_status st;
    for (int shrinks = 0;; shrinks++) {
        st = s->ops->step(&s->sys, &s->par, y, &hh, c->adaptive ? &c->h_next : NULL, &s->counts);
        if (st == SR_STEP_OK && too_large(ctx, y))
            st = SR_STEP_H3_DOMAIN; /* the same remedy: the step was too large */
        if (st != SR_STEP_H3_DOMAIN || shrinks >= SR_MAX_SHRINKS)
            break;
        /* k <= 0: captured inside the photon sphere moving inward (the ray
         * loop catches that before the next step), else a step too large:
         * shrink it. */
        memcpy(y, y0, sizeof(double) * SR_DIM);
        hh *= 0.5;
        s->counts.rejected++;
    }
    *h = hh;
    return st;
}

#endif
