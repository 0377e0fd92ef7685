/* rays.h — what the ray tests share: the angle between two directions, a ray
 * from an eye on the x axis, `exact`'s answer for a ray (the reference), and
 * the deflection table of a scene.
 * Header-only (static inline): each test is its own executable. */
#ifndef SYMRAY_TEST_RAYS_H
#define SYMRAY_TEST_RAYS_H

#include <math.h>

#include "check.h"
#include "symray.h"

/* atan2(|a x b|, a . b): accurate at small and large angles alike. */
static inline double angle_between(const double a[3], const double b[3])
{
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

/* A ray from the eye at (r0, 0, 0) at angle alpha from the outward radial,
 * its orbit plane turned about the x axis by tilt. */
static inline sr_ray_setup ray_at(double rg, double r0, double alpha, double tilt, double R)
{
    sr_ray_setup s = {.rg = rg, .position = {r0, 0, 0}, .sky_radius = R};
    s.direction[0] = cos(alpha);
    s.direction[1] = sin(alpha) * cos(tilt);
    s.direction[2] = sin(alpha) * sin(tilt);
    return s;
}

/* The exact fate and sky point of a setup, through the `exact` method. */
static inline sr_ray_result exact_of(const sr_ray_setup *s)
{
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    sr_ray_result r;
    CHECK(sr_trace_ray(&ex, s, &r, NULL, NULL, NULL) == SR_OK);
    return r;
}

/* The deflection table scene s asks for, built for the test (NULL, and a
 * failed check, if it cannot be). */
static inline sr_table *table_of(const sr_scene *s)
{
    sr_table_spec spec;
    sr_table_spec_from_scene(s, &spec);
    sr_table *t = NULL;
    CHECK(sr_table_build(&spec, 0, &t, NULL) == SR_OK);
    return t;
}

#endif
