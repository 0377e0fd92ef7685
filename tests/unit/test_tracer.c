/* test_tracer.c — the ray loop's contract: straight lines without a hole,
 * exact landing on the sky sphere, capture, the two frames agreeing, the
 * default method meeting the accuracy bar, and the hard cases (observers
 * near the horizon and on the photon sphere, a pole passage in the global
 * frame, steps too large) ending honestly: right, or flagged. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "rays.h"
#include "symray.h"

static const double PI = 3.14159265358979323846;
static const double DEG = 3.14159265358979323846 / 180;

static sr_integration with_method(const char *name)
{
    sr_integration in;
    sr_integration_defaults(&in);
    in.method = sr_method_find(name);
    return in;
}

TEST(no_hole_means_straight_lines_and_no_steps)
{
    sr_integration in = with_method("yoshida6-grouped");
    sr_ray_setup s = ray_at(0, 5, 2.0, 0.3, INFINITY);
    sr_ray_result r;
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
    CHECK(r.status == SR_RAY_ESCAPED);
    CHECK(r.steps == 0);
    CHECK(angle_between(r.sky, s.direction) < 1e-14); /* at infinity: the direction itself */
    s.sky_radius = 12; /* finite sky: where P + t d meets |x| = 12 */
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
    double pd = 5 * s.direction[0], t = -pd + sqrt(pd * pd - 25 + 144), hit[3];
    for (int i = 0; i < 3; i++)
        hit[i] = s.position[i] + t * s.direction[i];
    CHECK(angle_between(r.sky, hit) < 1e-14);
}

static int last_state(void *ctx, const sr_ray_state *st)
{
    *(sr_ray_state *)ctx = *st;
    return 0;
}

TEST(a_ray_lands_exactly_on_a_finite_sky_sphere)
{
    sr_ray_setup s = ray_at(1, 10, 150 * DEG, 0.4, 37.5);
    const char *names[] = {"yoshida6-grouped", "s4", "rk4", "gl4", "dopri5"};
    for (int k = 0; k < 5; k++) {
        for (int fr = 0; fr < 2; fr++) {
            sr_integration in = with_method(names[k]);
            if (!(in.method->frames & (1u << fr)))
                continue;
            in.frame = (sr_frame)fr;
            sr_ray_state last = {0};
            sr_ray_result r;
            CHECK(sr_trace_ray(&in, &s, &r, last_state, &last, NULL) == SR_OK);
            CHECK(r.status == SR_RAY_ESCAPED && r.reason == SR_REASON_SKY);
            CHECK_NEAR(last.r, 37.5, 1e-12 * 37.5);
            CHECK(last.step == r.steps);
        }
    }
}

TEST(a_ray_aimed_at_the_hole_is_captured_and_one_aimed_away_escapes_radially)
{
    sr_integration in = with_method("yoshida6-grouped");
    sr_ray_setup s = ray_at(1, 20, PI, 0, INFINITY);
    sr_ray_result r;
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
    CHECK(r.status == SR_RAY_CAPTURED && r.reason == SR_REASON_PHOTON_SPHERE);
    s = ray_at(1, 20, 0, 0, INFINITY);
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
    CHECK(r.status == SR_RAY_ESCAPED);
    CHECK(angle_between(r.sky, s.position) < 1e-12);
}

TEST(global_and_planar_frames_agree_where_both_are_accurate)
{
    sr_ray_setup s = ray_at(1, 15, 140 * DEG, 35 * DEG, 200);
    const char *names[] = {"s4", "rk4", "gl4", "dopri5"};
    for (int k = 0; k < 4; k++) {
        sr_integration p = with_method(names[k]), g = p;
        p.step = g.step = SR_STEP_FIXED;
        p.tau = g.tau = 0.01;
        g.frame = SR_FRAME_GLOBAL;
        sr_ray_result rp, rgl;
        CHECK(sr_trace_ray(&p, &s, &rp, NULL, NULL, NULL) == SR_OK);
        CHECK(sr_trace_ray(&g, &s, &rgl, NULL, NULL, NULL) == SR_OK);
        CHECK(rp.status == SR_RAY_ESCAPED && rgl.status == SR_RAY_ESCAPED);
        double d = angle_between(rp.sky, rgl.sky);
        printf("  %-6s planar vs global: %.2e rad\n", names[k], d);
        CHECK(d < 1e-8);
        CHECK_NEAR(rp.swept, rgl.swept, 1e-8);
    }
}

/* The bar: every escaped ray of the default method is within
 * 1e-8 max(1, 1e-5/delta) rad of the exact sky point where delta >= 1e-6. */
static double bar(double delta) { return 1e-8 * fmax(1.0, 1e-5 / fabs(delta)); }

/* A ray that starts exactly tangent (n_r = 0) starts at its turning point,
 * where the closed form's root u_p - u0 ~ 1e-16 makes it accurate only to
 * ~sqrt(eps) = 1e-8 rad: the fans avoid that one direction. */
static void default_method_meets_bar_from(double r0, double R, int *checked)
{
    sr_integration in;
    sr_integration_defaults(&in);
    double worst = 0;
    for (int k = 1; k < 400; k++) {
        double alpha = PI * (k - 0.37) / 400.0; /* no exactly tangent ray: see below */
        sr_ray_setup s = ray_at(1, r0, alpha, 0.7, R);
        sr_ray_result ex = exact_of(&s), r;
        CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
        if (ex.status != SR_RAY_ESCAPED || fabs(ex.delta) < 1e-6)
            continue;
        CHECK(r.status == SR_RAY_ESCAPED);
        double e = angle_between(r.sky, ex.sky);
        if (e / bar(ex.delta) > worst)
            worst = e / bar(ex.delta);
        CHECK(e <= bar(ex.delta));
        ++*checked;
    }
    printf("  r0 %-5g R %-5g: worst error / bar = %.3f\n", r0, R, worst);
}

TEST(default_method_meets_the_accuracy_bar_on_fans_of_rays)
{
    int n = 0;
    default_method_meets_bar_from(20, INFINITY, &n);
    default_method_meets_bar_from(2, INFINITY, &n);
    default_method_meets_bar_from(6, 50, &n);
    default_method_meets_bar_from(1000, INFINITY, &n);
    CHECK(n > 800);
}

/* Near-critical rays down to delta = 1e-6 on both sides. */
TEST(default_method_meets_the_bar_on_near_critical_rays)
{
    sr_integration in;
    sr_integration_defaults(&in);
    const double r0 = 20, f = 1 - 1 / r0;
    for (int k = 0; k <= 25; k++) {
        double delta = pow(10, -1 - 5.0 * k / 25); /* 1e-1 .. 1e-6 */
        double b = SR_CRITICAL_B * (1 + delta), sa = b * sqrt(f) / r0;
        sr_ray_setup s = ray_at(1, r0, PI - asin(sa), 0.2, INFINITY);
        sr_ray_result ex = exact_of(&s), r;
        CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
        CHECK(ex.status == SR_RAY_ESCAPED && r.status == SR_RAY_ESCAPED);
        double e = angle_between(r.sky, ex.sky);
        if (!(e <= bar(delta)))
            printf("  delta %.2e: error %.3e > bar %.3e\n", delta, e, bar(delta));
        CHECK(e <= bar(delta));
        /* and just below b_c: captured */
        b = SR_CRITICAL_B * (1 - delta);
        sa = b * sqrt(f) / r0;
        s = ray_at(1, r0, PI - asin(sa), 0.2, INFINITY);
        CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
        CHECK(r.status == SR_RAY_CAPTURED);
    }
}

/* Observers at 1.01 rg, 1.05 rg and inside the photon sphere: every fate
 * matches the exact one (no outgoing ray wrongly captured by a large step),
 * and escaped rays are accurate. */
TEST(observers_near_the_horizon_and_inside_the_photon_sphere_get_right_fates)
{
    const double radii[] = {1.01, 1.05, 1.3, 1.49};
    for (int k = 0; k < 4; k++) {
        sr_integration in;
        sr_integration_defaults(&in);
        int escaped = 0, wrong = 0;
        double worst = 0;
        for (int a = 0; a < 180; a++) {
            sr_ray_setup s = ray_at(1, radii[k], (a + 0.37) * DEG, 0.3, INFINITY);
            sr_ray_result ex = exact_of(&s), r;
            CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
            if (ex.status == SR_RAY_UNDECIDED || r.status == SR_RAY_UNDECIDED)
                continue;
            wrong += r.status != ex.status;
            if (r.status == SR_RAY_ESCAPED && ex.status == SR_RAY_ESCAPED) {
                escaped++;
                double e = angle_between(r.sky, ex.sky);
                worst = fmax(worst, e / bar(ex.delta));
            }
        }
        printf("  r0 %.2f: %d escaped, %d wrong fates, worst error / bar %.3f\n", radii[k], escaped, wrong, worst);
        CHECK(wrong == 0);
        CHECK(escaped > 0);
        CHECK(worst <= 10.0); /* the bar is promised from 2 rg out; here: within 10x of it */
    }
}

TEST(an_observer_on_the_photon_sphere_looking_tangentially_is_not_given_a_fate)
{
    sr_integration in;
    sr_integration_defaults(&in);
    in.max_steps = 20000;
    sr_ray_setup s = ray_at(1, 1.5, PI / 2, 0, INFINITY);
    sr_ray_result r;
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
    CHECK(r.status == SR_RAY_MAX_STEPS || r.status == SR_RAY_UNDECIDED);
}

/* A pole passage in the global frame: orbit planes through the z axis,
 * missing the pole by 1, 0.1 and 0.01 degrees. Accurate (within 10x the
 * same method's planar-frame error, which has no pole, plus 1e-9), or
 * flagged failed (pole, or gl4's no_convergence): never a silently wrong
 * escape. */
TEST(a_pole_passage_in_the_global_frame_is_accurate_or_flagged)
{
    const char *names[] = {"s2", "s4", "rk4", "gl4", "dopri5"};
    for (int k = 0; k < 5; k++) {
        sr_integration in = with_method(names[k]), planar;
        in.step = SR_STEP_FIXED;
        in.tau = 0.05;
        planar = in;
        in.frame = SR_FRAME_GLOBAL;
        int ok = 0, flagged = 0, wrong = 0;
        for (int m = 0; m < 3; m++) {
            double miss = (m == 0 ? 1.0 : m == 1 ? 0.1 : 0.01) * DEG;
            /* eye on the x axis, ray heading over the north pole, its plane
             * turned by `miss` about the x axis so it passes beside the pole */
            sr_ray_setup s = ray_at(1, 10, 120 * DEG, PI / 2 - miss, INFINITY);
            sr_ray_result ex = exact_of(&s), r, rp;
            CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
            CHECK(sr_trace_ray(&planar, &s, &rp, NULL, NULL, NULL) == SR_OK);
            CHECK(rp.status == SR_RAY_ESCAPED);
            double e_planar = angle_between(rp.sky, ex.sky);
            if (r.status == SR_RAY_ESCAPED) {
                double e = angle_between(r.sky, ex.sky);
                if (e <= 10 * e_planar + 1e-9)
                    ok++;
                else
                    wrong++, printf("  %-6s miss %.2f deg: escaped with error %.3e (planar %.3e)\n", names[k],
                                    miss / DEG, e, e_planar);
            } else {
                flagged++;
                /* gl4's fixed-point iteration may give up first: also a flag */
                CHECK(r.status == SR_RAY_FAILED &&
                      (r.reason == SR_REASON_POLE || r.reason == SR_REASON_NO_CONVERGENCE));
            }
        }
        printf("  %-6s pole passages: %d accurate, %d flagged\n", names[k], ok, flagged);
        CHECK(wrong == 0);
    }
}

/* Steps far too large: large errors are allowed (and reported in h_max),
 * a wrong fate is not, and nothing may be NaN or hang. */
TEST(a_step_that_breaks_a_method_never_gives_a_wrong_escape)
{
    const char *names[] = {"s2", "s4", "yoshida4-grouped", "yoshida6-grouped", "rk4", "gl4"};
    const double taus[] = {0.5, 5};
    for (int k = 0; k < 6; k++)
        for (int t = 0; t < 2; t++) {
            sr_integration in = with_method(names[k]);
            in.step = SR_STEP_FIXED;
            in.tau = taus[t];
            int wrong = 0;
            for (int a = 1; a < 180; a += 2) {
                sr_ray_setup s = ray_at(1, 10, a * DEG, 0.5, INFINITY);
                sr_ray_result ex = exact_of(&s), r;
                CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, NULL) == SR_OK);
                if (r.status == SR_RAY_ESCAPED) {
                    CHECK(isfinite(r.sky[0]) && isfinite(r.sky[1]) && isfinite(r.sky[2]));
                    wrong += ex.status != SR_RAY_ESCAPED;
                }
            }
            if (wrong)
                printf("  %-18s tau %g: %d wrong escapes\n", names[k], taus[t], wrong);
            CHECK(wrong == 0);
        }
}

static int count_states(void *ctx, const sr_ray_state *st)
{
    ++*(long *)ctx;
    return 0;
}

TEST(the_state_callback_sees_the_start_and_every_step)
{
    sr_integration in;
    sr_integration_defaults(&in);
    sr_ray_setup s = ray_at(1, 20, 160 * DEG, 0, INFINITY);
    long n = 0;
    sr_ray_result r;
    CHECK(sr_trace_ray(&in, &s, &r, count_states, &n, NULL) == SR_OK);
    CHECK(n == r.steps + 1);
}

TEST(bad_setups_are_errors_naming_the_field)
{
    sr_integration in;
    sr_integration_defaults(&in);
    sr_ray_result r;
    sr_error err;
    sr_ray_setup s = ray_at(1, 0.5, 1, 0, INFINITY);
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "observer.r") == 0);
    s = ray_at(1, 10, 1, 0, 5);
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "sky.radius") == 0);
    in.method = sr_method_find("yoshida6-grouped");
    in.frame = SR_FRAME_GLOBAL;
    s = ray_at(1, 10, 1, 0, INFINITY);
    CHECK(sr_trace_ray(&in, &s, &r, NULL, NULL, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "integrator.frame") == 0);
}

TEST(every_reason_has_its_own_phrase_for_a_person)
{
    for (int a = SR_REASON_NONE; a <= SR_REASON_INACCURATE; a++) {
        const char *pa = sr_ray_reason_phrase((sr_ray_reason)a);
        CHECK(pa && strlen(pa) > 10 && strcmp(pa, "unknown") != 0 && !strchr(pa, '_'));
        for (int b = a + 1; b <= SR_REASON_INACCURATE; b++)
            CHECK(strcmp(pa, sr_ray_reason_phrase((sr_ray_reason)b)) != 0);
    }
}

/* Raises the flag once the ray has taken `after` steps. */
typedef struct {
    volatile int *flag;
    long after;
} raise_at;

static int raise_flag(void *ctx, const sr_ray_state *st)
{
    raise_at *r = ctx;
    if (st->step >= r->after)
        *r->flag = 1;
    return 0;
}

TEST(a_raised_cancel_flag_stops_the_ray_within_its_polling_interval)
{
    sr_integration in = with_method("rk4");
    in.tau = 1e-4; /* about 1e6 steps to the tail */
    volatile int flag = 0;
    sr_ray_setup s = ray_at(1, 10, 150 * DEG, 0.4, INFINITY);
    s.cancel = &flag;
    sr_ray_result whole, cut;
    CHECK(sr_trace_ray(&in, &s, &whole, NULL, NULL, NULL) == SR_OK); /* never raised: the whole ray */
    CHECK(whole.steps > 10 * SR_CANCEL_POLL_STEPS);
    raise_at at = {&flag, 3000};
    sr_error err = {0};
    long seen = 0;
    CHECK(sr_trace_ray(&in, &s, &cut, raise_flag, &at, &err) == SR_ECANCELLED);
    CHECK(err.kind == SR_ERR_CANCELLED);
    CHECK(sscanf(err.message, "the ray was cancelled after %ld steps", &seen) == 1);
    CHECK(seen >= 3000 && seen <= 3000 + SR_CANCEL_POLL_STEPS);
}

/* Eyes near the horizon, rays just inside the escape cone (delta < 0: an
 * outgoing ray with b < b_c): the default method is off there by up to
 * ~1e-2 rad. Whatever it gets wrong, no escaped ray may be more than
 * SR_INACCURATE_RAD off `exact` without saying so (reason inaccurate), in
 * direct tracing and in a table's answer for the same direction. */
TEST(no_escaped_ray_near_the_horizon_is_off_by_more_than_1e_4_unmarked)
{
    static const double eyes[] = {1.0001, 1.001, 1.01, 1.05, 1.2};
    static const double deltas[] = {-1e-3, -3e-4, -1e-4, -3e-5, -1e-5, -3e-6, -1e-6};
    sr_integration in;
    sr_integration_defaults(&in);
    long rays = 0, marked = 0, unmarked_bad = 0, table_rays = 0, table_marked = 0, table_unmarked_bad = 0;
    double worst_unmarked = 0, worst_table_unmarked = 0;
    for (size_t e = 0; e < sizeof eyes / sizeof *eyes; e++) {
        const double r0 = eyes[e], f0 = 1.0 - 1.0 / r0;
        sr_table_spec spec = {.rg = 1, .observer_r = r0, .sky_radius = INFINITY, .integrator = in, .tolerance = 1e-9};
        sr_table *t = NULL;
        CHECK(sr_table_build(&spec, 2, &t, NULL) == SR_OK);
        printf("  r0 %-6g direct, error_estimate by delta (* marked):", r0);
        for (size_t k = 0; k < sizeof deltas / sizeof *deltas; k++) {
            double b = SR_CRITICAL_B * (1.0 + deltas[k]), n_perp = b * sqrt(f0) / r0;
            sr_ray_setup su = ray_at(1, r0, asin(n_perp), 0.4, INFINITY); /* outgoing: alpha < 90 deg */
            sr_ray_result want = exact_of(&su), got, looked;
            CHECK(want.status == SR_RAY_ESCAPED);
            CHECK(sr_trace_ray(&in, &su, &got, NULL, NULL, NULL) == SR_OK);
            if (got.status == SR_RAY_ESCAPED) {
                double off = angle_between(got.sky, want.sky);
                int flagged = got.reason == SR_REASON_INACCURATE;
                rays++;
                marked += flagged;
                CHECK(fabs(got.error_estimate - off) <= 1e-9 + 1e-6 * off); /* the estimate is the miss */
                if (!flagged && off > SR_INACCURATE_RAD) {
                    unmarked_bad++;
                    fprintf(stderr, "  r0 %g delta %g: %.3g rad off, reason %s\n", r0, deltas[k], off,
                            sr_ray_reason_name(got.reason));
                }
                if (!flagged && off > worst_unmarked)
                    worst_unmarked = off;
                printf(" %.2g%s", got.error_estimate, flagged ? "*" : "");
            } else {
                printf(" %s", sr_ray_status_name(got.status));
            }
            if (t && sr_table_ray(t, su.position, su.direction, &looked) == 0 && looked.status == SR_RAY_ESCAPED) {
                double off = angle_between(looked.sky, want.sky);
                int flagged = looked.reason == SR_REASON_INACCURATE;
                table_rays++;
                table_marked += flagged;
                table_unmarked_bad += !flagged && off > SR_INACCURATE_RAD;
                if (!flagged && off > worst_table_unmarked)
                    worst_table_unmarked = off;
            }
        }
        printf("\n");
        sr_table_free(t);
    }
    printf("  traced: %ld escaped, %ld marked inaccurate, worst unmarked %.3g rad; table: %ld escaped, %ld "
           "marked, worst unmarked %.3g rad\n", rays, marked, worst_unmarked, table_rays, table_marked,
           worst_table_unmarked);
    CHECK(rays > 20 && table_rays > 20);
    CHECK(marked > 0); /* the default method does miss there: the check has something to catch */
    CHECK(unmarked_bad == 0);
    CHECK(table_unmarked_bad == 0);
}

int main(void)
{
    RUN(every_reason_has_its_own_phrase_for_a_person);
    RUN(no_hole_means_straight_lines_and_no_steps);
    RUN(no_escaped_ray_near_the_horizon_is_off_by_more_than_1e_4_unmarked);
    RUN(a_ray_lands_exactly_on_a_finite_sky_sphere);
    RUN(a_ray_aimed_at_the_hole_is_captured_and_one_aimed_away_escapes_radially);
    RUN(global_and_planar_frames_agree_where_both_are_accurate);
    RUN(default_method_meets_the_accuracy_bar_on_fans_of_rays);
    RUN(default_method_meets_the_bar_on_near_critical_rays);
    RUN(observers_near_the_horizon_and_inside_the_photon_sphere_get_right_fates);
    RUN(an_observer_on_the_photon_sphere_looking_tangentially_is_not_given_a_fate);
    RUN(a_pole_passage_in_the_global_frame_is_accurate_or_flagged);
    RUN(a_step_that_breaks_a_method_never_gives_a_wrong_escape);
    RUN(the_state_callback_sees_the_start_and_every_step);
    RUN(bad_setups_are_errors_naming_the_field);
    RUN(a_raised_cancel_flag_stops_the_ray_within_its_polling_interval);
    return CHECK_EXIT();
}
