/* test_table.c — mode table's contract: the deflection table meets the
 * tracer's accuracy bar against `exact` on the default scene and on every
 * ladder rung, agrees with direct tracing by the same method within twice its
 * own error estimate, carries its method's error (an rk4 table is rk4's), is
 * cached by everything it depends on, traces nothing it does not need (no
 * hole, the shadow, a second render), colours the order map by half-turns
 * with a legend, and gives the same bytes on any thread count.
 * Expected values come from `exact` or from physics, never from the table.
 */
#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rays.h"
#include "symray_io.h"
#include "table.h"

static const double PI = 3.14159265358979323846;

/* The tracer issue's accuracy bar: 1e-8 max(1, 1e-5/delta) rad. */
static double bar(double delta)
{
    double w = 1e-5 / fabs(delta);
    return 1e-8 * (w > 1 ? w : 1);
}

/* The same shape, per radian of tolerance: the unit of table errors. */
static double bar_unit(double delta)
{
    double w = 1e-5 / fabs(delta);
    return w > 1 ? w : 1;
}

static sr_scene scene_of(int width, int height)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.camera.width = width;
    s.camera.height = height;
    return s;
}

/* A pixel's centre direction and the ray setup for it. */
static sr_ray_setup pixel_setup(const sr_scene *s, const sr_camera *cam, int i, int j)
{
    sr_ray_setup su = {.rg = s->rg, .sky_radius = s->sky.radius};
    memcpy(su.position, cam->position, sizeof su.position);
    sr_camera_direction(cam, i + 0.5, j + 0.5, su.direction);
    return su;
}

static sr_ray_result trace_with(const sr_integration *in, const sr_ray_setup *su)
{
    sr_ray_result r;
    CHECK(sr_trace_ray(in, su, &r, NULL, NULL, NULL) == SR_OK);
    return r;
}

static sr_ray_result exact_ray(const sr_ray_setup *su)
{
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    return trace_with(&ex, su);
}

static sr_table *table_for(const sr_scene *s, int threads)
{
    sr_table_spec spec;
    sr_table_spec_from_scene(s, &spec);
    sr_table *t = NULL;
    sr_error err;
    CHECK(sr_table_build(&spec, threads, &t, &err) == SR_OK);
    return t;
}

/* Every `stride`-th pixel of the scene's image against `exact`: counts the
 * pixels checked, returns the worst error in units of the bar (<= 1 passes).
 * Fates must agree wherever exact decides and |delta| > 1e-12. */
static double worst_against_exact(const sr_scene *s, const sr_table *t, int stride, double delta_min,
                                  long *checked)
{
    sr_camera cam;
    CHECK(sr_camera_from_scene(s, &cam, NULL) == SR_OK);
    double worst = 0;
    *checked = 0;
    for (int j = 0; j < s->camera.height; j += stride)
        for (int i = 0; i < s->camera.width; i += stride) {
            sr_ray_setup su = pixel_setup(s, &cam, i, j);
            sr_ray_result want = exact_ray(&su), got;
            sr_table_ray(t, su.position, su.direction, &got);
            if (fabs(want.delta) > 1e-12 && want.status != SR_RAY_UNDECIDED && got.status != want.status) {
                fprintf(stderr, "  pixel (%d, %d) delta %.3g: table %s, exact %s\n", i, j, want.delta,
                        sr_ray_status_name(got.status), sr_ray_status_name(want.status));
                worst = INFINITY;
            }
            if (want.status != SR_RAY_ESCAPED || got.status != SR_RAY_ESCAPED || fabs(want.delta) < delta_min)
                continue;
            double e = angle_between(got.sky, want.sky) / bar(want.delta);
            if (e > worst)
                worst = e;
            (*checked)++;
        }
    return worst;
}

/* ------------------------------------------------------------ accuracy */

TEST(table_mode_meets_the_accuracy_bar_on_every_pixel_of_the_default_scene)
{
    sr_scene s = scene_of(640, 360);
    sr_table *t = table_for(&s, 2);
    long checked;
    double worst = worst_against_exact(&s, t, 1, 1e-6, &checked);
    printf("  default scene: %ld escaped pixels, worst %.3g of the bar\n", checked, worst);
    CHECK(checked > 200000);
    CHECK(worst <= 1.0);
    sr_table_free(t);
}

TEST(the_default_table_meets_its_tolerance_from_2_to_1000_rg)
{
    const double radii[] = {2, 3, 6, 20, 100, 1000};
    for (size_t k = 0; k < sizeof radii / sizeof radii[0]; k++) {
        sr_scene s = scene_of(64, 36);
        s.observer.r = radii[k];
        sr_table *t = table_for(&s, 2);
        sr_table_info info;
        sr_table_get_info(t, &info);
        if (!(info.error <= s.table_tolerance))
            fprintf(stderr, "  r = %g: table error %.3g > %.3g\n", radii[k], info.error, s.table_tolerance);
        CHECK(info.error <= s.table_tolerance);
        CHECK(info.rays == info.nodes + info.intervals); /* every interval checked at its mid-point */
        sr_table_free(t);
    }
}

/* The ladder's deep rungs live below delta = 1e-6, where the bar
 * stops; its formula is checked down to delta = 1e-9 all the same. */
TEST(table_mode_meets_the_accuracy_bar_on_every_ladder_rung)
{
    sr_scene base = scene_of(256, 144);
    sr_table *t = table_for(&base, 2); /* one observer: one table for every rung */
    for (int k = 0; k <= 5; k++) {
        sr_scene rung;
        sr_ladder_rung info;
        CHECK(sr_ladder_scene(&base, k, &rung, &info, NULL) == SR_OK);
        long checked;
        double worst = worst_against_exact(&rung, t, 1, 1e-9, &checked);
        printf("  rung %d (fov %.3g deg): %ld escaped pixels, worst %.3g of the bar\n", k, info.fov, checked,
               worst);
        CHECK(checked > 20000);
        CHECK(worst <= 1.0);
    }
    sr_table_free(t);
}

TEST(ladder_rung_k_is_centred_on_order_k_and_each_is_e_pi_closer)
{
    sr_scene base = scene_of(256, 144);
    double last_fov = 0;
    for (int k = 0; k <= 5; k++) {
        sr_scene rung;
        sr_ladder_rung info;
        CHECK(sr_ladder_scene(&base, k, &rung, &info, NULL) == SR_OK);
        sr_camera cam;
        CHECK(sr_camera_from_scene(&rung, &cam, NULL) == SR_OK);
        sr_ray_setup su = pixel_setup(&rung, &cam, 128, 72);
        sr_ray_result centre = exact_ray(&su);
        CHECK(centre.status == SR_RAY_ESCAPED);
        CHECK((int)floor(centre.swept / PI) == k);
        if (k > 0)
            CHECK_NEAR(last_fov / rung.camera.fov, exp(PI), 1e-9 * exp(PI));
        last_fov = rung.camera.fov;
        if (k == 5)
            CHECK(rung.camera.fov < 1e-4); /* far below 0.001 deg */
    }
}

/* Table nodes are rays of the same method, so a pixel's table answer and its
 * direct trace differ by interpolation alone: what the estimate measures. */
static void check_table_against_direct(const sr_scene *s, int stride, double *worst_ratio)
{
    sr_table *t = table_for(s, 2);
    sr_table_info info;
    sr_table_get_info(t, &info);
    sr_camera cam;
    CHECK(sr_camera_from_scene(s, &cam, NULL) == SR_OK);
    *worst_ratio = 0;
    long fates = 0, compared = 0;
    for (int j = 0; j < s->camera.height; j += stride)
        for (int i = (j / stride) % stride; i < s->camera.width; i += stride) {
            sr_ray_setup su = pixel_setup(s, &cam, i, j);
            sr_ray_result direct = trace_with(&s->integrator, &su), table;
            sr_table_ray(t, su.position, su.direction, &table);
            if (direct.status != table.status)
                fates++;
            if (direct.status != SR_RAY_ESCAPED || table.status != SR_RAY_ESCAPED)
                continue;
            double d = angle_between(direct.sky, table.sky) / bar_unit(direct.delta);
            if (d > *worst_ratio * info.error)
                *worst_ratio = d / info.error;
            compared++;
        }
    CHECK(compared > 500);
    CHECK(fates == 0);
    CHECK(*worst_ratio <= 2.0);
    sr_table_free(t);
}

TEST(table_agrees_with_direct_tracing_by_the_same_method_within_twice_its_estimate)
{
    sr_scene s = scene_of(640, 360);
    double ratio;
    check_table_against_direct(&s, 9, &ratio);
    printf("  default method: worst |table - direct| = %.3g x the estimate\n", ratio);
}

TEST(table_agrees_with_direct_tracing_inside_the_photon_sphere)
{
    sr_scene s = scene_of(160, 90);
    s.observer.r = 1.2;
    s.camera.fov = 120;
    s.camera.forward_set = 1; /* look outward: the escape cone is behind the hole */
    s.camera.forward[0] = 1;
    double ratio;
    check_table_against_direct(&s, 3, &ratio);
    printf("  r = 1.2 rg: worst |table - direct| = %.3g x the estimate\n", ratio);
}

/* An eye inside the photon sphere with the sky sphere below it too: an
 * outgoing ray with b > b_c turns back at its apoapsis, but reaches the sky
 * first when the apoapsis is above R. The frame looks sideways, across the
 * edge and beta_c, so it holds captured rays, escaped ones with b < b_c and escaped
 * ones with b > b_c; table and direct must agree with exact on each. */
static void check_sky_below_the_photon_sphere(double r0, double R)
{
    sr_scene s = scene_of(96, 64);
    s.observer.r = r0;
    s.sky.radius = R;
    s.camera.fov = 120;
    /* aimed between the new edge and beta_c, from the direction to the hole (-x) */
    double aim = 0.5 * (sr_edge_angle(s.rg, r0, R) + sr_critical_angle(s.rg, r0));
    s.camera.forward_set = 1;
    s.camera.forward[0] = -cos(aim);
    s.camera.forward[1] = sin(aim);
    sr_table *t = table_for(&s, 2);
    long checked;
    double worst = worst_against_exact(&s, t, 1, 1e-6, &checked);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    long captured = 0, past_bc = 0, below_bc = 0, direct_fates = 0;
    for (int j = 0; j < s.camera.height; j++)
        for (int i = 0; i < s.camera.width; i++) {
            sr_ray_setup su = pixel_setup(&s, &cam, i, j);
            sr_ray_result want = exact_ray(&su);
            captured += want.status == SR_RAY_CAPTURED;
            past_bc += want.status == SR_RAY_ESCAPED && want.delta > 0;
            below_bc += want.status == SR_RAY_ESCAPED && want.delta < 0;
            if ((i + j) % 7 == 0)
                direct_fates += trace_with(&s.integrator, &su).status != want.status;
        }
    printf("  r = %g rg, sky at %g rg: %ld captured, %ld escaped with b > b_c, %ld with b < b_c; "
           "table worst %.3g of the bar\n", r0, R, captured, past_bc, below_bc, worst);
    CHECK(captured > 100 && past_bc > 100 && below_bc > 100);
    CHECK(checked == past_bc + below_bc);
    CHECK(worst <= 1.0);
    CHECK(direct_fates == 0);
    sr_table_free(t);
}

TEST(outgoing_rays_past_b_c_that_reach_a_sky_below_the_photon_sphere_escape_in_table_mode)
{
    check_sky_below_the_photon_sphere(1.2, 1.3);
    check_sky_below_the_photon_sphere(1.01, 1.011);
}

TEST(an_rk4_table_at_tau_0_3_carries_rk4s_error_not_exacts)
{
    sr_scene s = scene_of(320, 180);
    s.integrator.method = sr_method_find("rk4");
    s.integrator.tau = 0.3;
    double ratio;
    check_table_against_direct(&s, 5, &ratio);
    printf("  rk4 tau 0.3: worst |table - direct| = %.3g x the estimate\n", ratio);
    sr_table *t = table_for(&s, 2);
    sr_table_info info;
    sr_table_get_info(t, &info);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    double table_worst = 0, direct_worst = 0;
    for (int j = 0; j < 180; j += 5)
        for (int i = 0; i < 320; i += 5) {
            sr_ray_setup su = pixel_setup(&s, &cam, i, j);
            sr_ray_result want = exact_ray(&su), direct = trace_with(&s.integrator, &su), table;
            sr_table_ray(t, su.position, su.direction, &table);
            if (want.status != SR_RAY_ESCAPED || direct.status != SR_RAY_ESCAPED ||
                table.status != SR_RAY_ESCAPED)
                continue;
            double te = angle_between(table.sky, want.sky), de = angle_between(direct.sky, want.sky);
            /* each pixel's table error is direct rk4's, up to the interpolation */
            CHECK(fabs(te - de) <= 2 * info.error * bar_unit(direct.delta) + 1e-15);
            table_worst = fmax(table_worst, te / bar(want.delta));
            direct_worst = fmax(direct_worst, de / bar(want.delta));
        }
    printf("  rk4 tau 0.3: worst vs exact %.3g (table) and %.3g (direct) of the bar\n", table_worst,
           direct_worst);
    CHECK(direct_worst > 100);                         /* rk4 at tau 0.3 misses the bar by far... */
    CHECK_NEAR(table_worst / direct_worst, 1.0, 0.05); /* ...and so does its table */
    sr_table_free(t);
}

/* ---------------------------------------------------- model only what's needed */

TEST(no_hole_gives_straight_lines_and_traces_nothing)
{
    sr_scene s = scene_of(32, 18);
    s.rg = 0;
    sr_table *t = table_for(&s, 1);
    sr_table_info info;
    sr_table_get_info(t, &info);
    CHECK(info.rays == 0 && info.nodes == 0);
    const double P[3] = {20, 0, 0}, d[3] = {-0.6, 0.8, 0};
    sr_ray_result r;
    sr_table_ray(t, P, d, &r);
    CHECK(r.status == SR_RAY_ESCAPED);
    CHECK(angle_between(r.sky, d) < 1e-15); /* the sky at infinity: the direction itself */
    sr_table_free(t);

    s.sky.radius = 50; /* a finite sky: where P + l d meets |x| = 50 */
    t = table_for(&s, 1);
    sr_table_ray(t, P, d, &r);
    double pd = 20 * d[0], l = -pd + sqrt(pd * pd - 400 + 2500), hit[3];
    for (int k = 0; k < 3; k++)
        hit[k] = P[k] + l * d[k];
    CHECK(angle_between(r.sky, hit) < 1e-15);
    sr_table_free(t);
}

static long render_rays(const sr_scene *s, sr_table_cache *cache, sr_render_stats *stats)
{
    sr_sky *sky = sr_sky_new_grid();
    uint8_t *rgb = malloc((size_t)s->camera.width * s->camera.height * 3);
    sr_render_control ctl = {.threads = 2, .tables = cache};
    CHECK(sr_render(s, sky, rgb, &ctl, stats, NULL) == SR_OK);
    free(rgb);
    sr_sky_free(sky);
    return stats->rays;
}

TEST(a_frame_inside_the_shadow_traces_no_ray)
{
    sr_scene s = scene_of(48, 27);
    s.camera.fov = 5; /* the shadow's half-angle from r = 20 is 7.27 deg */
    sr_render_stats stats;
    CHECK(render_rays(&s, NULL, &stats) == 0);
    CHECK(stats.table_nodes == 0);
    CHECK(stats.captured == 48 * 27);
}

TEST(table_mode_traces_only_the_table_however_many_samples)
{
    sr_scene s = scene_of(48, 27);
    sr_render_stats one, nine;
    long table_rays = render_rays(&s, NULL, &one);
    s.camera.samples = 3;
    CHECK(render_rays(&s, NULL, &nine) == table_rays);
    sr_table *t = table_for(&s, 2);
    sr_table_info info;
    sr_table_get_info(t, &info);
    CHECK(table_rays == info.rays); /* nothing traced per pixel, shadow or not */
    CHECK(one.captured > 0);
    CHECK(nine.samples == 9L * 48 * 27);
    sr_table_free(t);
    s.mode = SR_MODE_DIRECT; /* the paper's way: a ray per sample */
    s.camera.samples = 1;
    CHECK(render_rays(&s, NULL, &one) == 48 * 27);
}

TEST(a_second_render_of_the_same_observer_builds_no_table)
{
    sr_table_cache *cache = sr_table_cache_new(1u << 20);
    sr_scene s = scene_of(48, 27);
    sr_render_stats first, second;
    CHECK(render_rays(&s, cache, &first) > 0);
    CHECK(!first.table_cached);
    s.camera.fov = 20; /* another camera, same observer: same table */
    s.output = SR_OUTPUT_ORDER;
    s.observer.phi = 40;
    CHECK(render_rays(&s, cache, &second) == 0);
    CHECK(second.table_cached);
    CHECK(second.table_error == first.table_error);
    sr_table_cache_stats cs;
    sr_table_cache_get_stats(cache, &cs);
    CHECK(cs.builds == 1 && cs.hits == 1 && cs.tables == 1);
    sr_table_cache_free(cache);
}

/* Builds per acquire of each variant of the scene, with `exact` (cheap). */
TEST(the_cache_key_holds_everything_a_table_depends_on)
{
    sr_table_cache *cache = sr_table_cache_new(16u << 20);
    sr_scene base = scene_of(16, 9);
    base.integrator.method = sr_method_find("exact");
    sr_scene variants[12];
    int n = 0;
    variants[n++] = base;
    for (int k = 1; k < 11; k++)
        variants[k] = base;
    variants[n++].rg = 2;
    variants[n++].observer.r = 25;
    variants[n++].sky.radius = 500;
    variants[n].integrator.method = sr_method_find("rk4");
    variants[n++].integrator.tau = 0.3;
    variants[n++].integrator.tolerance = 1e-9;
    variants[n++].integrator.iteration_tolerance = 1e-12;
    variants[n++].integrator.max_iterations = 20;
    variants[n++].integrator.max_steps = 5000;
    variants[n++].integrator.step = SR_STEP_FIXED;
    variants[n++].table_tolerance = 1e-7;
    for (int k = 0; k < n; k++) {
        sr_table_spec spec;
        sr_table_spec_from_scene(&variants[k], &spec);
        const sr_table *t;
        int built = 0;
        CHECK(sr_table_acquire(cache, &spec, 2, &t, &built, NULL) == SR_OK);
        if (!built)
            fprintf(stderr, "  variant %d reused another's table\n", k);
        CHECK(built);
        sr_table_release(cache, t);
    }
    /* what a table does not depend on: the camera, the observer's direction, the sky's look */
    sr_scene same = base;
    same.observer.theta = 30;
    same.camera.fov = 10;
    same.sky.kind = SR_SKY_FOUR_COLOR;
    same.output = SR_OUTPUT_ORDER;
    sr_table_spec spec;
    sr_table_spec_from_scene(&same, &spec);
    const sr_table *t;
    int built = 1;
    CHECK(sr_table_acquire(cache, &spec, 2, &t, &built, NULL) == SR_OK);
    CHECK(!built);
    sr_table_release(cache, t);
    sr_table_cache_free(cache);
}

TEST(the_cache_evicts_the_least_recently_used_table_beyond_its_budget)
{
    sr_scene a = scene_of(16, 9);
    a.integrator.method = sr_method_find("exact");
    sr_scene b = a, c = a;
    b.observer.r = 30;
    c.observer.r = 40;
    sr_table_spec sa, sb, sc;
    sr_table_spec_from_scene(&a, &sa);
    sr_table_spec_from_scene(&b, &sb);
    sr_table_spec_from_scene(&c, &sc);
    sr_table *probe = NULL;
    CHECK(sr_table_build(&sa, 1, &probe, NULL) == SR_OK);
    sr_table_info info;
    sr_table_get_info(probe, &info);
    sr_table_free(probe);
    sr_table_cache *cache = sr_table_cache_new(info.bytes * 5 / 2); /* room for two */
    const sr_table *t;
    int built;
    CHECK(sr_table_acquire(cache, &sa, 1, &t, &built, NULL) == SR_OK);
    sr_table_release(cache, t);
    CHECK(sr_table_acquire(cache, &sb, 1, &t, &built, NULL) == SR_OK);
    sr_table_release(cache, t);
    CHECK(sr_table_acquire(cache, &sa, 1, &t, &built, NULL) == SR_OK && !built); /* a is now the newest */
    sr_table_release(cache, t);
    CHECK(sr_table_acquire(cache, &sc, 1, &t, &built, NULL) == SR_OK && built); /* evicts b */
    sr_table_release(cache, t);
    sr_table_cache_stats cs;
    sr_table_cache_get_stats(cache, &cs);
    CHECK(cs.evictions >= 1 && cs.bytes <= info.bytes * 5 / 2);
    CHECK(sr_table_acquire(cache, &sa, 1, &t, &built, NULL) == SR_OK && !built);
    sr_table_release(cache, t);
    CHECK(sr_table_acquire(cache, &sb, 1, &t, &built, NULL) == SR_OK && built);
    sr_table_release(cache, t);
    sr_table_cache_free(cache);
}

/* --------------------------------------------------------------- output order */

TEST(the_order_map_colours_the_centre_row_by_exact_half_turns)
{
    sr_scene s = scene_of(640, 360);
    s.output = SR_OUTPUT_ORDER;
    sr_sky *sky = sr_sky_new_grid();
    uint8_t *rgb = malloc(640 * 360 * 3);
    CHECK(sr_render(&s, sky, rgb, NULL, NULL, NULL) == SR_OK);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    int seen[4] = {0, 0, 0, 0};
    for (int i = 0; i < 640; i++) {
        sr_ray_setup su = pixel_setup(&s, &cam, i, 180);
        sr_ray_result want = exact_ray(&su);
        const uint8_t *px = rgb + 3 * (180 * 640 + i);
        uint8_t c[3] = {0, 0, 0};
        if (want.status == SR_RAY_ESCAPED) {
            double half_turns = want.swept / PI;
            if (fabs(half_turns - round(half_turns)) < 1e-6)
                continue; /* on an order boundary: either side is right */
            int order = (int)floor(half_turns);
            sr_order_colour(order, c);
            if (order < 4)
                seen[order]++;
        }
        CHECK(memcmp(px, c, 3) == 0);
    }
    printf("  centre row: %d, %d, %d, %d pixels of orders 0-3\n", seen[0], seen[1], seen[2], seen[3]);
    CHECK(seen[0] > 0 && seen[1] > 0 && seen[2] > 0); /* the sky, the Einstein ring's inside, the ring */
    free(rgb);
    sr_sky_free(sky);
}

TEST(the_order_map_has_a_legend_swatch_for_each_order_present)
{
    sr_scene s = scene_of(640, 360);
    s.output = SR_OUTPUT_ORDER;
    sr_sky *sky = sr_sky_new_grid();
    uint8_t *rgb = malloc(640 * 360 * 3);
    CHECK(sr_render(&s, sky, rgb, NULL, NULL, NULL) == SR_OK);
    /* bottom-left, on a black strip: its title (sr_output_legend), then
     * swatches of orders 0, 1, 2, ... each with its digit, 9 font pixels
     * high; a font pixel is height / 72 image pixels, at most 4 */
    const int scale = 4,
              y = 360 - 2 * scale - 9 * scale + scale; /* a row inside the swatches, above the digit */
    int x = 2 * scale + (4 * (int)strlen(sr_output_legend(SR_OUTPUT_ORDER)) + 2) * scale;
    for (int order = 0; order < 3; order++) {
        uint8_t c[3];
        sr_order_colour(order, c);
        CHECK(memcmp(rgb + 3 * (y * 640 + x + scale / 2), c, 3) == 0);
        x += 7 * scale + scale;
    }
    const uint8_t black[3] = {0, 0, 0};
    CHECK(memcmp(rgb + 3 * ((360 - 2 * scale + 2) * 640 + x / 2), black, 3) == 0); /* the strip below */
    free(rgb);
    sr_sky_free(sky);
}

/* ------------------------------------------------------------ determinism */

TEST(table_renders_are_the_same_bytes_on_1_and_2_threads)
{
    sr_scene s = scene_of(160, 90);
    s.camera.samples = 2;
    sr_sky *sky = sr_sky_new_stars();
    for (int out = 0; out < 2; out++) {
        s.output = out ? SR_OUTPUT_ORDER : SR_OUTPUT_IMAGE;
        uint8_t *a = malloc(160 * 90 * 3), *b = malloc(160 * 90 * 3);
        sr_render_control one = {.threads = 1}, two = {.threads = 2};
        sr_render_stats sa, sb;
        CHECK(sr_render(&s, sky, a, &one, &sa, NULL) == SR_OK); /* each builds its own table */
        CHECK(sr_render(&s, sky, b, &two, &sb, NULL) == SR_OK);
        CHECK(memcmp(a, b, 160 * 90 * 3) == 0);
        CHECK(sa.table_error == sb.table_error && sa.rays == sb.rays);
        free(a);
        free(b);
    }
    sr_sky_free(sky);
}

/* ------------------------------------------------------------ modes */

TEST(frame_global_renders_direct_and_says_why)
{
    sr_scene s = scene_of(8, 6);
    s.integrator.method = sr_method_find("s4");
    s.integrator.frame = SR_FRAME_GLOBAL;
    const char *why = NULL;
    CHECK(sr_scene_effective_mode(&s, &why) == SR_MODE_DIRECT);
    CHECK(why && strstr(why, "global"));
    sr_render_stats stats;
    CHECK(render_rays(&s, NULL, &stats) == 8 * 6);
    CHECK(stats.mode == SR_MODE_DIRECT && stats.mode_reason && isnan(stats.table_error));
}

TEST(a_table_refuses_the_global_frame)
{
    sr_scene s = scene_of(8, 6);
    s.integrator.method = sr_method_find("s4");
    s.integrator.frame = SR_FRAME_GLOBAL;
    sr_table_spec spec;
    sr_table_spec_from_scene(&s, &spec);
    sr_table *t = NULL;
    sr_error err = {0};
    CHECK(sr_table_build(&spec, 1, &t, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "integrator.frame") == 0 && t == NULL);
}

TEST(mode_output_and_table_tolerance_are_scene_fields)
{
    sr_scene s;
    sr_scene_defaults(&s);
    CHECK(s.mode == SR_MODE_TABLE && s.output == SR_OUTPUT_IMAGE && s.table_tolerance == 1e-9);
    const char *doc = "{\"mode\": \"direct\", \"output\": \"order\", \"table_tolerance\": 1e-7}";
    sr_error err = {0};
    CHECK(sr_scene_from_json(doc, strlen(doc), &s, &err) == SR_OK);
    CHECK(s.mode == SR_MODE_DIRECT && s.output == SR_OUTPUT_ORDER && s.table_tolerance == 1e-7);
    const char *bad[][2] = {{"{\"mode\": \"fast\"}", "mode"},
                            {"{\"output\": \"picture\"}", "output"},
                            {"{\"table_tolerance\": 0}", "table_tolerance"}};
    for (size_t k = 0; k < 3; k++) {
        CHECK(sr_scene_from_json(bad[k][0], strlen(bad[k][0]), &s, &err) == SR_EINVAL);
        CHECK(strcmp(err.field, bad[k][1]) == 0);
    }
}

static json_t *trace_json(const sr_scene *s, int i, int j, int states)
{
    char *text = NULL;
    CHECK(sr_trace_pixel_json(s, i, j, states, &text, NULL) == SR_OK);
    json_t *root = text ? json_loads(text, 0, NULL) : NULL;
    free(text);
    CHECK(root != NULL);
    return root;
}

TEST(trace_answers_one_pixel_either_way_and_says_which)
{
    sr_scene s = scene_of(64, 36);
    json_t *table = trace_json(&s, 45, 18, 0);
    s.mode = SR_MODE_DIRECT;
    json_t *direct = trace_json(&s, 45, 18, 0);
    if (table && direct) {
        CHECK(strcmp(json_string_value(json_object_get(table, "mode")), "table") == 0);
        CHECK(strcmp(json_string_value(json_object_get(direct, "mode")), "direct") == 0);
        double err = json_number_value(json_object_get(table, "table_error"));
        CHECK(err > 0 && err <= s.table_tolerance);
        CHECK(json_is_null(json_object_get(direct, "table_error")));
        CHECK(json_integer_value(json_object_get(table, "steps")) == 0); /* the pixel was not traced */
        CHECK(json_integer_value(json_object_get(direct, "steps")) > 0);
        double a = json_number_value(json_object_get(table, "swept")) * PI / 180;
        double b = json_number_value(json_object_get(direct, "swept")) * PI / 180;
        CHECK(fabs(a - b) <= 2 * err * bar_unit(json_number_value(json_object_get(direct, "delta"))));
    }
    json_decref(table);
    json_decref(direct);
}

TEST(trace_with_states_traces_the_pixel_and_says_why)
{
    sr_scene s = scene_of(64, 36);
    json_t *root = trace_json(&s, 45, 18, 3);
    if (root) {
        CHECK(strcmp(json_string_value(json_object_get(root, "mode")), "direct") == 0);
        CHECK(json_is_string(json_object_get(root, "mode_reason")));
        CHECK(json_array_size(json_object_get(root, "states")) == 3);
    }
    json_decref(root);
}

/* A line sky's footprint (render.c) reads how far the sky point moves as a
 * sample's direction does: |dswept/dbeta| when d turns in its ray's plane
 * and |sin swept| / sin beta when the plane turns about the eye's axis.
 * Both against the table's own sky points a small turn apart (central
 * differences), from far out to 1e-6 rad of the shadow's edge. */
TEST(the_tables_stretch_is_how_far_its_sky_point_moves)
{
    sr_scene s = scene_of(16, 9);
    sr_table *t = table_of(&s);
    const double e1[3] = {1, 0, 0}, bc = sr_critical_angle(s.rg, s.observer.r);
    const double eps[] = {1.0, 0.3, 1e-2, 1e-4, 1e-6};
    double worst = 0;
    for (int k = 0; k < 5; k++) {
        const double beta = bc + eps[k], tilt = 0.4; /* a plane tilted 0.4 rad about e1 */
        /* d at beta from the hole (-e1); r_hat turns it in its plane, t_hat across it */
        const double n[3] = {0, cos(tilt), sin(tilt)};
        double d[1][3], r_hat[3], t_hat[3] = {0, -sin(tilt), cos(tilt)};
        for (int i = 0; i < 3; i++) {
            d[0][i] = -cos(beta) * e1[i] + sin(beta) * n[i];
            r_hat[i] = sin(beta) * e1[i] + cos(beta) * n[i];
        }
        double sky[1][3], swept[1], st[1][2], est = -1;
        sr_ray_status fate[1];
        sr_table_sample_batch(t, e1, 1, (const double (*)[3])d, sky, swept, fate, &est, st);
        CHECK(fate[0] == SR_RAY_ESCAPED);
        const double h = 1e-3 * eps[k];
        const double *dir[2] = {r_hat, t_hat};
        for (int a = 0; a < 2; a++) {
            double p[3], m[3], sp[3], sm[3], sw;
            sr_ray_reason why;
            for (int i = 0; i < 3; i++) {
                p[i] = cos(h) * d[0][i] + sin(h) * dir[a][i];
                m[i] = cos(h) * d[0][i] - sin(h) * dir[a][i];
            }
            CHECK(sr_table_sample(t, e1, p, sp, &sw, &why) == SR_RAY_ESCAPED);
            CHECK(sr_table_sample(t, e1, m, sm, &sw, &why) == SR_RAY_ESCAPED);
            double chord = 0;
            for (int i = 0; i < 3; i++)
                chord += (sp[i] - sm[i]) * (sp[i] - sm[i]);
            const double moved = 2 * asin(0.5 * sqrt(chord)) / (2 * h);
            const double rel = fabs(st[0][a] / moved - 1);
            worst = rel > worst ? rel : worst;
            CHECK(rel < 1e-3);
        }
    }
    fprintf(stderr, "  stretch against differences: worst %.1e relative\n", worst);
    sr_table_free(t);
}

/* The render looks samples up a batch at a time (its divides and square
 * roots paired); each answer must be the single lookup's, bit for bit:
 * fate, swept angle and sky point, for batches of odd and even length,
 * over directions that escape, graze the shadow's edge and fall in. */
TEST(a_batch_of_lookups_gives_the_single_lookups_bits)
{
    sr_scene s = scene_of(16, 9);
    sr_table *t = table_of(&s);
    const double e1[3] = {1, 0, 0}, bc = sr_critical_angle(s.rg, s.observer.r);
    enum { N = SR_TABLE_BATCH };
    double d[N][3], sky[N][3], swept[N];
    sr_ray_status fate[N];
    const int lengths[] = {1, 2, 3, 17, N - 1, N};
    int same = 1, kinds[SR_RAY_UNDECIDED + 1] = {0};
    for (int r = 0; r < 6; r++) {
        const int n = lengths[r];
        for (int k = 0; k < N; k++) { /* beta from well inside the shadow to far outside it */
            const double beta = bc + (k % 2 ? 1 : -1) * pow(10.0, -12.0 + 12.0 * k / N), tilt = 0.3 * k + r;
            d[k][0] = -cos(beta);
            d[k][1] = sin(beta) * cos(tilt);
            d[k][2] = sin(beta) * sin(tilt);
        }
        double worst = -1;
        sr_table_sample_batch(t, e1, n, (const double (*)[3])d, sky, swept, fate, &worst, NULL);
        for (int k = 0; k < n; k++) {
            double one[3], sw;
            sr_ray_reason why;
            sr_ray_status st = sr_table_sample(t, e1, d[k], one, &sw, &why);
            kinds[st]++;
            if (st != fate[k] || (st == SR_RAY_ESCAPED && (memcmp(&sw, &swept[k], sizeof sw) != 0 ||
                                                           memcmp(one, sky[k], sizeof one) != 0)))
                same = 0;
        }
    }
    CHECK(same);
    CHECK(kinds[SR_RAY_ESCAPED] > 0 && kinds[SR_RAY_CAPTURED] > 0);
    sr_table_free(t);
}

int main(void)
{
    RUN(a_batch_of_lookups_gives_the_single_lookups_bits);
    RUN(the_tables_stretch_is_how_far_its_sky_point_moves);
    RUN(table_mode_meets_the_accuracy_bar_on_every_pixel_of_the_default_scene);
    RUN(the_default_table_meets_its_tolerance_from_2_to_1000_rg);
    RUN(table_mode_meets_the_accuracy_bar_on_every_ladder_rung);
    RUN(ladder_rung_k_is_centred_on_order_k_and_each_is_e_pi_closer);
    RUN(table_agrees_with_direct_tracing_by_the_same_method_within_twice_its_estimate);
    RUN(table_agrees_with_direct_tracing_inside_the_photon_sphere);
    RUN(outgoing_rays_past_b_c_that_reach_a_sky_below_the_photon_sphere_escape_in_table_mode);
    RUN(an_rk4_table_at_tau_0_3_carries_rk4s_error_not_exacts);
    RUN(no_hole_gives_straight_lines_and_traces_nothing);
    RUN(a_frame_inside_the_shadow_traces_no_ray);
    RUN(table_mode_traces_only_the_table_however_many_samples);
    RUN(a_second_render_of_the_same_observer_builds_no_table);
    RUN(the_cache_key_holds_everything_a_table_depends_on);
    RUN(the_cache_evicts_the_least_recently_used_table_beyond_its_budget);
    RUN(the_order_map_colours_the_centre_row_by_exact_half_turns);
    RUN(the_order_map_has_a_legend_swatch_for_each_order_present);
    RUN(table_renders_are_the_same_bytes_on_1_and_2_threads);
    RUN(frame_global_renders_direct_and_says_why);
    RUN(a_table_refuses_the_global_frame);
    RUN(mode_output_and_table_tolerance_are_scene_fields);
    RUN(trace_answers_one_pixel_either_way_and_says_which);
    RUN(trace_with_states_traces_the_pixel_and_says_why);
    return CHECK_EXIT();
}
