/* test_methods.c — every registry entry, walked as GSL's test.c walks its
 * steppers: the convergence order it claims, measured against the closed
 * form; bounded energy error on a long bound orbit for the symplectic
 * methods; right fates on both sides of b_c. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "integrator.h"

static const double PI = 3.14159265358979323846;

/* A named reference ray: rg = 1, eye at r = 10, sky sphere R = 100, leaving
 * inward at 25 degrees from the hole's direction, so b = 10 sin25/sqrt(0.9)
 * = 4.455 rg: it passes at r ~ 3.7 rg and is deflected by about 60 degrees. */
static sr_ray_setup reference_ray(void)
{
    double a = 25.0 * PI / 180.0;
    sr_ray_setup s = {.rg = 1.0, .position = {10, 0, 0}, .direction = {-cos(a), sin(a), 0}, .sky_radius = 100};
    return s;
}

static double exact_swept(const sr_ray_setup *s)
{
    double r0 = s->position[0], d_r = s->direction[0], d_p = s->direction[1];
    double b = r0 * fabs(d_p) / sqrt(1 - s->rg / r0), sw = NAN;
    CHECK(sr_exact_swept(s->rg, r0, s->sky_radius, b, d_r >= 0, &sw) == SR_RAY_ESCAPED);
    return sw;
}

/* Angle between the traced sky point and the exact one (rad). */
static double sky_error(const sr_integration *in, const sr_ray_setup *s, double want_swept)
{
    sr_ray_result res;
    sr_error err;
    CHECK(sr_trace_ray(in, s, &res, NULL, NULL, &err) == SR_OK);
    if (res.status != SR_RAY_ESCAPED)
        return INFINITY;
    /* the exact sky point lies in the plane of e1 = x and e2 = y */
    double want[3] = {cos(want_swept), sin(want_swept), 0};
    double c[3] = {res.sky[1] * want[2] - res.sky[2] * want[1], res.sky[2] * want[0] - res.sky[0] * want[2],
                   res.sky[0] * want[1] - res.sky[1] * want[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]),
                 res.sky[0] * want[0] + res.sky[1] * want[1] + res.sky[2] * want[2]);
}

static sr_integration fixed(const sr_method *m, sr_frame frame, double tau)
{
    sr_integration in;
    sr_integration_defaults(&in);
    in.method = m;
    in.frame = frame;
    in.step = SR_STEP_FIXED;
    in.tau = tau;
    in.max_steps = 10000000;
    return in;
}

/* The observed order from errors at tau and tau/2 must match the claimed
 * one: a composition that silently drops to order 2 fails here. */
TEST(every_fixed_step_method_converges_at_its_claimed_order_in_every_frame)
{
    sr_ray_setup s = reference_ray();
    double want = exact_swept(&s);
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        if (m->flags & (SR_METHOD_ADAPTIVE | SR_METHOD_CLOSED_FORM))
            continue;
        for (int fr = 0; fr < 2; fr++) {
            if (!(m->frames & (1u << fr)))
                continue;
            /* a step where the error is well above rounding and in the
             * asymptotic regime: larger for higher orders */
            double tau = m->order >= 8 ? 1.0 : m->order >= 6 ? 0.4 : m->order >= 4 ? 0.2 : 0.05;
            sr_integration a = fixed(m, (sr_frame)fr, tau), b = fixed(m, (sr_frame)fr, tau / 2);
            double ea = sky_error(&a, &s, want), eb = sky_error(&b, &s, want);
            double p = log2(ea / eb);
            printf("  %-18s %-6s tau %.3g: err %.3e -> %.3e, order %.2f (claims %d)\n", m->name,
                   sr_frame_name((sr_frame)fr), tau, ea, eb, p, m->order);
            CHECK(ea > 1e-13 && eb > 1e-14); /* not at the rounding floor */
            CHECK(fabs(p - m->order) < 0.5);
        }
    }
}

TEST(dopri5_error_falls_with_its_tolerance)
{
    sr_ray_setup s = reference_ray();
    double want = exact_swept(&s);
    sr_integration in;
    sr_integration_defaults(&in);
    in.method = sr_method_find("dopri5");
    in.tau = 0.1;
    in.tolerance = 1e-6;
    double e6 = sky_error(&in, &s, want);
    in.tolerance = 1e-10;
    double e10 = sky_error(&in, &s, want);
    printf("  dopri5: tol 1e-6 err %.3e, tol 1e-10 err %.3e\n", e6, e10);
    CHECK(e6 < 1e-3);
    CHECK(e10 < 1e-7);
    CHECK(e10 < e6 / 100);
}

TEST(exact_method_is_the_closed_form_and_takes_no_steps)
{
    sr_ray_setup s = reference_ray();
    sr_integration in;
    sr_integration_defaults(&in);
    in.method = sr_method_find("exact");
    sr_ray_result res;
    CHECK(sr_trace_ray(&in, &s, &res, NULL, NULL, NULL) == SR_OK);
    CHECK(res.status == SR_RAY_ESCAPED);
    CHECK(res.steps == 0);
    CHECK(sky_error(&in, &s, exact_swept(&s)) < 1e-15);
}

/* A bound timelike orbit (H = 1/2, unit mass; the flows are the same) between
 * r = 10 and 20 rg: E^2 = f(r)(1 + L^2/r^2) at both turning points. */
static void bound_orbit(double y[SR_DIM])
{
    double fp = 1 - 1 / 10.0, fa = 1 - 1 / 20.0;
    double L2 = (fa - fp) / (fp / 100.0 - fa / 400.0), E = sqrt(fp * (1 + L2 / 100.0));
    memset(y, 0, sizeof(double) * SR_DIM);
    y[SR_R] = 10;
    y[SR_TH] = PI / 2;
    y[SR_PT] = E;
    y[SR_PPH] = -sqrt(L2);
}

/* ~50 steps per radial period (~190 orbits in 25,000 steps): coarse enough
 * for rk4's secular drift to dominate its oscillation. */
#define TAU_ORBIT 10.0

/* Max |H - 1/2| over the first and the last quarter of 25,000 steps. */
static void energy_error(const sr_method *m, double tau, double *first, double *last)
{
    sr_system sys = {SR_FRAME_PLANAR, 1.0};
    sr_step_params par = {1e-10, 1e-15, 100};
    sr_step_counts cnt = {0};
    double ph[SR_DIM], y[SR_DIM];
    bound_orbit(ph);
    if (m->ops->to_native)
        m->ops->to_native(&sys, ph, y);
    else
        memcpy(y, ph, sizeof y);
    const int N = 25000;
    *first = *last = 0;
    for (int n = 1; n <= N; n++) {
        double h = tau;
        CHECK(m->ops->step(&sys, &par, y, &h, NULL, &cnt) == SR_STEP_OK);
        if (m->ops->to_phase)
            m->ops->to_phase(&sys, y, ph);
        else
            memcpy(ph, y, sizeof ph);
        double e = fabs(sr_hamiltonian(&sys, ph) - 0.5);
        if (n <= N / 4 && e > *first)
            *first = e;
        if (n > 3 * N / 4 && e > *last)
            *last = e;
    }
}

TEST(symplectic_energy_error_stays_bounded_while_rk4_drifts_on_a_bound_orbit)
{
    double tau = TAU_ORBIT;
    double rk_first, rk_last;
    energy_error(sr_method_find("rk4"), tau, &rk_first, &rk_last);
    printf("  rk4: max|H-1/2| first quarter %.3e, last quarter %.3e\n", rk_first, rk_last);
    CHECK(rk_last > 2.0 * rk_first); /* secular drift */
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        if (!(m->flags & SR_METHOD_SYMPLECTIC))
            continue;
        double first, last;
        energy_error(m, tau, &first, &last);
        printf("  %-18s max|H-1/2| first quarter %.3e, last quarter %.3e\n", m->name, first, last);
        CHECK(last < 1.1 * first + 1e-14); /* bounded: no growth */
    }
}

/* Rays at delta = b/b_c - 1 = +-1e-6 from an eye at r = 10: with a step
 * that resolves delta the fate must be right (escaped above b_c, captured
 * below); with the default step it is right or honestly undecided — never
 * the wrong fate. */
static void check_fates_near_critical(int resolving_step)
{
    const double rg = 1, r0 = 10, f = 1 - rg / r0;
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        for (int fr = 0; fr < 2; fr++) {
            if (!(m->frames & (1u << fr)))
                continue;
            for (int side = -1; side <= 1; side += 2) {
                double b = SR_CRITICAL_B * rg * (1 + side * 1e-6);
                double sa = b * sqrt(f) / r0; /* sin of the angle from the outward radial */
                sr_ray_setup s = {.rg = rg, .position = {r0, 0, 0}, .direction = {-sqrt(1 - sa * sa), sa, 0},
                                  .sky_radius = INFINITY};
                sr_integration in;
                sr_integration_defaults(&in);
                in.method = m;
                in.frame = (sr_frame)fr;
                if (resolving_step && !(m->flags & SR_METHOD_ADAPTIVE))
                    in.tau = m->order <= 2 ? 0.0003 : m->order <= 4 ? 0.01 : in.tau;
                if (fr == SR_FRAME_GLOBAL) { /* tilt the orbit plane 40 degrees off the equator */
                    double dy = s.direction[1];
                    s.direction[1] = dy * cos(40 * PI / 180);
                    s.direction[2] = dy * sin(40 * PI / 180);
                }
                sr_ray_result res;
                CHECK(sr_trace_ray(&in, &s, &res, NULL, NULL, NULL) == SR_OK);
                sr_ray_status want = side > 0 ? SR_RAY_ESCAPED : SR_RAY_CAPTURED;
                if (res.status != want)
                    printf("  %-18s %-6s tau %g delta %+.0e: %s (%s), h_max %.1e\n", m->name,
                           sr_frame_name((sr_frame)fr), in.tau, side * 1e-6, sr_ray_status_name(res.status),
                           sr_ray_reason_name(res.reason), res.h_max);
                if (resolving_step)
                    CHECK(res.status == want);
                else
                    CHECK(res.status == want || res.status == SR_RAY_UNDECIDED);
            }
        }
    }
}

TEST(fates_are_right_on_both_sides_of_the_critical_impact_parameter)
{
    check_fates_near_critical(1);
}

TEST(fates_at_the_default_step_are_right_or_undecided_never_wrong)
{
    check_fates_near_critical(0);
}

TEST(registry_names_are_unique_and_found)
{
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        CHECK(sr_method_find(m->name) == m);
        CHECK((m->flags & SR_METHOD_CLOSED_FORM) ? m->ops == NULL : m->order >= 2);
        CHECK(m->frames & SR_FRAMES_PLANAR);
        CHECK(m->summary && strlen(m->summary) > 10);
    }
    CHECK(sr_method_find("no-such-method") == NULL);
    CHECK(sr_method_at(sr_method_count()) == NULL);
}

int main(void)
{
    RUN(registry_names_are_unique_and_found);
    RUN(every_fixed_step_method_converges_at_its_claimed_order_in_every_frame);
    RUN(dopri5_error_falls_with_its_tolerance);
    RUN(exact_method_is_the_closed_form_and_takes_no_steps);
    RUN(symplectic_energy_error_stays_bounded_while_rk4_drifts_on_a_bound_orbit);
    RUN(fates_are_right_on_both_sides_of_the_critical_impact_parameter);
    RUN(fates_at_the_default_step_are_right_or_undecided_never_wrong);
    return CHECK_EXIT();
}
