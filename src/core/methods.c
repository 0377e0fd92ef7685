/* methods.c — the integrator registry and the integration settings.
 * One table, walked by the CLI, the API, the tests and the benchmarks:
 * adding a method adds a row here and the tests pick it up. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "integrator.h"

/* The closed form (exact.c) has no stepper: the ray loop calls
 * sr_exact_swept directly. Order 0: there is no step to converge in. */
const sr_method sr_method_exact = {"exact", "closed-form swept angle via Carlson's R_F (the reference)", 0,
                                   SR_METHOD_CLOSED_FORM, SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL, NULL,
                                   SR_TAU_RG_OTHERS};

/* The first row is the default method. */
static const sr_method *const registry[] = {
    &sr_method_kahanli8_grouped,
    &sr_method_yoshida6_grouped,
    &sr_method_yoshida4_grouped,
    &sr_method_suzuki5_grouped,
    &sr_method_kahanli6_grouped,
    &sr_method_s2,
    &sr_method_s4,
    &sr_method_rk4,
    &sr_method_gl4,
    &sr_method_dopri5,
    &sr_method_exact,
};

size_t sr_method_count(void) { return sizeof registry / sizeof registry[0]; }

const sr_method *sr_method_at(size_t i) { return i < sr_method_count() ? registry[i] : NULL; }

const sr_method *sr_method_find(const char *name)
{
    if (!name)
        return NULL;
    for (size_t i = 0; i < sr_method_count(); i++)
        if (strcmp(registry[i]->name, name) == 0)
            return registry[i];
    return NULL;
}

const char *sr_frame_name(sr_frame f) { return f == SR_FRAME_GLOBAL ? "global" : "planar"; }

const char *sr_step_policy_name(sr_step_policy p) { return p == SR_STEP_HYBRID ? "hybrid" : "fixed"; }

double sr_method_default_tau(const sr_method *m, double rg)
{
    double tau = (m ? m->tau_rg : registry[0]->tau_rg) * (rg > 0 ? rg : 1.0);
    return tau < SR_MAX_TAU ? tau : SR_MAX_TAU;
}

double sr_default_tau(double rg) { return sr_method_default_tau(registry[0], rg); }

void sr_integration_defaults(sr_integration *in)
{
    in->method = registry[0];
    in->frame = SR_FRAME_PLANAR;
    in->step = SR_STEP_HYBRID;
    in->tau = sr_default_tau(1.0);
    in->tolerance = 1e-10;
    in->iteration_tolerance = 1e-14;
    in->max_iterations = 50;
    in->max_steps = 1000000;
}

sr_status sr_integration_validate(const sr_integration *in, sr_error *err)
{
    if (!in->method)
        return sr_fail_rule(err, SR_ERR_RULE, "integrator.method", "integrator.method is not set", "%s", "");
    if (!(in->method->frames & (1u << in->frame))) {
        char rule[160];
        snprintf(rule, sizeof rule, "integrator.frame %s is not supported by method %s (it supports: %s)",
                 sr_frame_name(in->frame), in->method->name,
                 (in->method->frames & SR_FRAMES_GLOBAL) ? "planar, global" : "planar");
        return sr_fail_rule(err, SR_ERR_RULE, "integrator.frame", rule, "%s", "");
    }
    if (!(in->tau > 0 && in->tau <= SR_MAX_TAU))
        return sr_fail_range(err, "integrator.tau", 0, SR_MAX_TAU, 1, "", "%g", in->tau);
    if (!(in->tolerance >= SR_TOLERANCE_MIN && in->tolerance <= SR_TOLERANCE_MAX))
        return sr_fail_range(err, "integrator.tolerance", SR_TOLERANCE_MIN, SR_TOLERANCE_MAX, 0, "", "%g",
                             in->tolerance);
    if (!(in->iteration_tolerance >= SR_ITERATION_TOLERANCE_MIN && in->iteration_tolerance <= SR_ITERATION_TOLERANCE_MAX))
        return sr_fail_range(err, "integrator.iteration_tolerance", SR_ITERATION_TOLERANCE_MIN,
                             SR_ITERATION_TOLERANCE_MAX, 0, "", "%g", in->iteration_tolerance);
    if (in->max_iterations < 1 || in->max_iterations > SR_MAX_ITERATIONS)
        return sr_fail_range(err, "integrator.max_iterations", 1, SR_MAX_ITERATIONS, 0, "", "%d", in->max_iterations);
    if (in->max_steps < 1 || in->max_steps > SR_MAX_STEPS)
        return sr_fail_range(err, "integrator.max_steps", 1, (double)SR_MAX_STEPS, 0, "steps", "%ld", in->max_steps);
    return SR_OK;
}
