/* step_control.h — private to src/core: step-size control, the one place
 * that decides how long a step is (GSL's gsl_odeiv2_control in spirit).
 * Owns: the fixed and hybrid step rules, the shrink-and-retry of a step found
 * too large, and the adaptive controller that accepts, rejects and resizes
 * the trial steps of an error-estimating method, with its error norm. Must
 * not: step (the steppers do, integrator.h) or decide a ray's fate (the ray
 * loop does, tracer.c). Never allocates, never prints.
 *
 * All of it is inline: each rule runs once a step or once a trial, and out
 * of line the calls (and the checks behind pointers) cost 3-8% of a step.
 */
#ifndef SR_STEP_CONTROL_H
#define SR_STEP_CONTROL_H

#include <math.h>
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
    int outgrow;   /* hybrid: the step outgrows r beyond SR_HYBRID_NEAR (sr_hybrid_outgrows) */
    double h_next; /* adaptive: the next step to try (tau at the start) */
} sr_step_control;

static inline void sr_control_start(sr_step_control *c, const sr_integration *in, double rg)
{
    c->policy = in->step;
    c->tau = in->tau;
    c->rg = rg;
    c->adaptive = (in->method->flags & SR_METHOD_ADAPTIVE) != 0;
    c->outgrow = sr_hybrid_outgrows(in->method);
    c->h_next = in->tau;
}

/* The step the rule gives at radius r. fixed: tau. hybrid: tau inside
 * SR_HYBRID_NEAR rg; beyond, growing like r, or (outgrow) like r^(3/2) out
 * to SR_HYBRID_FAR rg and like r from there (policy.h says why); shrinking inside the photon
 * sphere with f^2, f = 1 - rg/r: there pr ~ 1/f and the split flows H2, H3
 * each move r by ~ tau/f while r - rg ~ f, so a step shrinking only with f
 * would still be too coarse (measured: 1e-2 rad errors from r = 1.01 rg).
 * Not symplectic where it varies: far out, rays do not wind. */
static inline double sr_control_base_step(sr_step_policy policy, int outgrow, double tau, double rg, double r)
{
    if (policy == SR_STEP_FIXED)
        return tau;
    double q = r / (SR_HYBRID_NEAR * rg), g = q > 1.0 ? q : 1.0;
    if (q > 1.0 && outgrow) {
        const double q_far = SR_HYBRID_FAR / SR_HYBRID_NEAR;
        g = q * sqrt(q < q_far ? q : q_far);
    }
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
    double hh = c->adaptive ? c->h_next : sr_control_base_step(c->policy, c->outgrow, c->tau, c->rg, r);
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

/* The adaptive controller's error norm, one slot at a time: the max over
 * the slots a stepper adds of |err| / sc, sc = tol (1 + max(|y|, |y_out|)),
 * atol = rtol = tol (HNW I §II.4; the max norm, so planar and global measure
 * the same thing); infinite if anything is not finite. A stepper adds its
 * slots in the loop that forms its estimate. */
typedef struct {
    double tol;
    double max, all; /* a NaN or infinity anywhere shows in all */
} sr_error_norm;

static inline void sr_error_norm_add(sr_error_norm *n, double err, double y, double y_out)
{
    double ay = fabs(y), ay5 = fabs(y_out);
    double q = fabs(err) / (n->tol * (1.0 + (ay > ay5 ? ay : ay5)));
    n->max = q > n->max ? q : n->max;
    n->all += q;
}

static inline double sr_error_norm_value(const sr_error_norm *n)
{
    return isfinite(n->all) ? n->max : INFINITY;
}

/* An error-estimating method's trial step (the adaptive controller below
 * drives it): from y by exactly h into y_out; *err: its local error estimate
 * (the embedded pair's difference) in the norm above at tolerance tol, over
 * every slot but t (t decides nothing: the sky is static). It neither
 * accepts, rejects nor resizes. work: the method's own scratch, kept across
 * the trials of one step (first-same-as-last stages). Declare it static
 * inline: the controller is then compiled around it. */
typedef sr_step_status (*sr_trial_fn)(void *work, const double y[SR_DIM], double h, double tol,
                                      double y_out[SR_DIM], double *err, sr_step_counts *counts);

/* The adaptive controller (Hairer, Norsett & Wanner, Solving ODEs I, 1993,
 * §II.4): h_new = h * clamp(SAFETY err^(-1/q), FAC_MIN, FAC_MAX), the error
 * estimate being O(h^q), q = SR_ADAPTIVE_ERROR_ORDER; no growth right after
 * a rejection. */
#define SR_ADAPTIVE_SAFETY 0.9
#define SR_ADAPTIVE_FAC_MIN 0.2
#define SR_ADAPTIVE_FAC_MAX 5.0
#define SR_ADAPTIVE_FLOOR 1e-12 /* relative step floor: |h| < 1e-12 (1 + |r|) underflows */

/* Tries *h, shrinks it on rejection, sets *h to the step taken and *h_next
 * to the next one to try; y advanced on success. A trial that fails (a
 * stage at r <= rg, a non-finite state) is a step too large, not a fate: it
 * is rejected like a non-finite error, with the smallest factor (the floor
 * ends a real plunge). tolerance: of the error norm. */
static inline sr_step_status sr_control_adaptive(sr_trial_fn trial, void *work, double tolerance,
                                                 double y[SR_DIM], double *h_io, double *h_next,
                                                 sr_step_counts *counts)
{
    const double exponent = -1.0 / SR_ADAPTIVE_ERROR_ORDER;
    double y_out[SR_DIM], h = *h_io;
    int rejected = 0, last_non_finite = 0;
    for (;;) {
        if (!(fabs(h) >= SR_ADAPTIVE_FLOOR * (1.0 + fabs(y[SR_R]))))
            return last_non_finite ? SR_STEP_NON_FINITE : SR_STEP_UNDERFLOW;
        double err;
        if (trial(work, y, h, tolerance, y_out, &err, counts) != SR_STEP_OK)
            err = INFINITY;
        last_non_finite = !isfinite(err);
        if (err <= 1.0) {
            double fac = err > 0.0 ? SR_ADAPTIVE_SAFETY * pow(err, exponent) : SR_ADAPTIVE_FAC_MAX;
            if (fac > SR_ADAPTIVE_FAC_MAX)
                fac = SR_ADAPTIVE_FAC_MAX;
            if (fac < SR_ADAPTIVE_FAC_MIN)
                fac = SR_ADAPTIVE_FAC_MIN;
            if (rejected && fac > 1.0)
                fac = 1.0;
            memcpy(y, y_out, sizeof y_out);
            *h_io = h;
            *h_next = h * fac;
            return SR_STEP_OK;
        }
        double fac = last_non_finite ? SR_ADAPTIVE_FAC_MIN : SR_ADAPTIVE_SAFETY * pow(err, exponent);
        if (fac < SR_ADAPTIVE_FAC_MIN)
            fac = SR_ADAPTIVE_FAC_MIN;
        h *= fac;
        rejected = 1;
        counts->rejected++;
    }
}

#endif
