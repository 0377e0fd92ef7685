/* test_stars.c — stars as points: a star's images from the deflection table
 * (positions, magnification, shift) against the test's own inversion of
 * `exact` (bisection on the closed-form swept angle, the slope by central
 * differences, D = gamma (1 + v.d) from the static direction): the summed
 * bolometric flux of a star's images, sum s_i^4 |mu_i|, for static, orbiting,
 * falling and given-velocity eyes, skies at infinity and at a finite radius;
 * and the drawn point: its light, summed over the pixels, is its flux. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rays.h"
#include "stars.h"
#include "symray.h"
#include "table.h"

static const double PI = 3.14159265358979323846;

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void sphere_point(int k, int n, double d[3])
{
    double z = 1.0 - (2.0 * k + 1.0) / n, rho = sqrt(1.0 - z * z), a = 2.399963229728653 * k;
    d[0] = rho * cos(a);
    d[1] = rho * sin(a);
    d[2] = z;
}

/* exact's swept angle of the ray at beta from the direction to the hole; NaN unless it escapes */
static double exact_swept(const sr_scene *s, double beta)
{
    const double r0 = s->observer.r, b = r0 * sin(beta) / sqrt(1.0 - s->rg / r0);
    double swept;
    return sr_exact_swept(s->rg, r0, s->sky.radius, b, cos(beta) <= 0, &swept) == SR_RAY_ESCAPED ? swept : NAN;
}

/* The test's own image for a target swept angle: beta by bisection (swept
 * falls from the edge to pi), |mu| = sin beta / |sin swept dswept/dbeta|
 * with the slope by central differences and the caustic clamp, the static
 * direction toward side (1: toward the star's side of the plane). */
typedef struct {
    double beta, mu, d[3];
    int ok;
} exact_image;

static exact_image exact_image_for(const sr_scene *s, const double e1[3], const double w[3], int side, double target)
{
    exact_image im = {0};
    const double bc = sr_critical_angle(s->rg, s->observer.r);
    double lo = bc, hi = PI;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi), sw = exact_swept(s, mid);
        if (isnan(sw) || sw > target)
            lo = mid;
        else
            hi = mid;
    }
    im.beta = 0.5 * (lo + hi);
    const double h = 1e-5 * fmin(im.beta - bc, PI - im.beta);
    const double sw = exact_swept(s, im.beta);
    const double slope = (exact_swept(s, im.beta + h) - exact_swept(s, im.beta - h)) / (2 * h);
    im.ok = isfinite(sw) && isfinite(slope) && fabs(sw - target) < 1e-7; /* the knife edge: beta rounds to ~1e-16 where swept grows ~1/epsilon */
    im.mu = sin(im.beta) / (fmax(fabs(sin(sw)), SR_STAR_SIN_CAUSTIC) * fabs(slope));
    for (int k = 0; k < 3; k++)
        im.d[k] = -cos(im.beta) * e1[k] + sin(im.beta) * side * w[k];
    return im;
}

static sr_scene eye(sr_motion m, double r, double theta, double R)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.motion = m;
    s.observer.r = r;
    s.observer.theta = theta;
    s.observer.phi = 20;
    s.sky.radius = R;
    s.camera.fov = 120;
    return s;
}

/* Every star of a spread: the table's images against exact's, image by image
 * (order and side), and the flux sum. Returns the worst relative error of
 * sum s^4 |mu|; *worst_pos: the worst image direction error (rad). */
static double flux_against_exact(const sr_scene *s, int n_stars, double *worst_pos, double *worst_single)
{
    sr_camera cam;
    CHECK(sr_camera_from_scene(s, &cam, NULL) == SR_OK);
    sr_table *t = table_of(s);
    double v[3];
    sr_observer_velocity(s, v);
    const double gamma = 1.0 / sqrt(1.0 - dot3(v, v));
    double e1[3], worst = 0;
    *worst_pos = *worst_single = 0;
    for (int k = 0; k < 3; k++)
        e1[k] = cam.position[k] / s->observer.r;
    for (int q = 0; q < n_stars; q++) {
        double star[3], w[3];
        sphere_point(q, n_stars, star);
        const double ca = dot3(star, e1);
        for (int k = 0; k < 3; k++)
            w[k] = star[k] - ca * e1[k];
        const double sa = sqrt(dot3(w, w));
        if (sa < 0.01)
            continue; /* on the eye's axis: the caustic */
        for (int k = 0; k < 3; k++)
            w[k] /= sa;
        const double alpha = atan2(sa, ca);
        sr_star_image im[SR_STAR_MAX_IMAGES];
        const int n = sr_star_images(s, &cam, t, star, im);
        CHECK(n >= 2); /* the direct image and the one round the other side */
        double got = 0, want = 0;
        for (int i = 0; i < n; i++) {
            const int side = im[i].order % 2 == 0 ? 1 : -1, turn = im[i].order / 2;
            const double target = side > 0 ? alpha + 2 * PI * turn : 2 * PI - alpha + 2 * PI * turn;
            exact_image ex = exact_image_for(s, e1, w, side, target);
            if (!ex.ok)
                fprintf(stderr, "  order %d: exact bisection off by %.3g\n", im[i].order, exact_swept(s, ex.beta) - target);
            CHECK(ex.ok);
            /* the test's own shift: D = gamma (1 + v.d) from the static direction */
            const double D = gamma * (1.0 + dot3(v, ex.d));
            const double shift = D * (isinf(s->sky.radius) ? 1.0 : sqrt(1.0 - s->rg / s->sky.radius)) /
                                 sqrt(1.0 - s->rg / s->observer.r);
            const double f_want = pow(shift, 4) * ex.mu / (D * D), f_got = pow(im[i].shift, 4) * im[i].magnification;
            got += f_got;
            want += f_want;
            *worst_single = fmax(*worst_single, fabs(f_got / f_want - 1.0));
            *worst_pos = fmax(*worst_pos, angle_between(ex.d, im[i].static_direction));
        }
        worst = fmax(worst, fabs(got / want - 1.0));
    }
    sr_table_free(t);
    return worst;
}

TEST(the_summed_flux_of_a_star_s_images_matches_exact_s_magnification)
{
    sr_scene eyes[5] = {eye(SR_MOTION_STATIC, 10, 90, INFINITY), eye(SR_MOTION_ORBIT, 6, 90, INFINITY),
                        eye(SR_MOTION_INFALL, 4, 60, INFINITY), eye(SR_MOTION_VELOCITY, 10, 70, INFINITY),
                        eye(SR_MOTION_STATIC, 3, 90, 50)};
    const char *names[5] = {"static 10 rg", "orbit 6 rg", "infall 4 rg", "velocity 10 rg", "static 3 rg, sky at 50"};
    eyes[3].observer.velocity_set = 1;
    eyes[3].observer.velocity[0] = 0.5;
    eyes[3].observer.velocity[2] = -0.4;
    for (int q = 0; q < 5; q++) {
        double pos, single;
        double worst = flux_against_exact(&eyes[q], 60, &pos, &single);
        printf("  %-24s sum s^4|mu|: worst relative error %.3g (one image %.3g), positions %.3g rad\n", names[q],
               worst, single, pos);
        CHECK(worst < 1e-5);
        CHECK(pos < 1e-7);
    }
}

/* The inversion: the beta found for any swept angle from 0.01 rad to as
 * deep as the table resolves sweeps it, as the table itself answers that
 * beta (to beta's rounding near the edge, where swept grows like
 * -ln(beta - beta_c)). */
TEST(the_table_inverted_sweeps_every_angle_asked)
{
    sr_scene s = eye(SR_MOTION_STATIC, 10, 90, INFINITY);
    sr_table *t = table_of(&s);
    double worst = 0, worst_at = 0;
    long n = 0;
    for (double target = 0.01; target < 12 * PI; target += 7.3e-4) {
        double beta, swept, slope;
        if (sr_table_beta_for_swept(t, target, &beta) != 0)
            continue;
        CHECK(sr_table_swept_slope(t, beta, &swept, &slope) == 0);
        CHECK(slope < 0);
        /* in units of what beta's own rounding allows: 1e-9 max(1, swept) plus
         * a few ulps of beta times the slope (which grows like 1/(beta - beta_c)) */
        const double unit = 1e-9 * fmax(1.0, target) + 4 * 2.220446049250313e-16 * beta * fabs(slope);
        if (fabs(swept - target) / unit > worst) {
            worst = fabs(swept - target) / unit;
            worst_at = target;
        }
        n++;
    }
    printf("  %ld angles: worst |swept(beta) - asked| %.3g of 1e-9 max(1, swept) + 4 ulp(beta) |dswept/dbeta|, at "
           "%.6g rad\n", n, worst, worst_at);
    CHECK(n > 40000); /* to about 9.8 turns: the table's first decided node */
    CHECK(worst <= 1.0);
    sr_table_free(t);
}

/* In flat space a star's one image has |mu| = 1 and no shift. */
TEST(without_a_hole_a_star_is_seen_once_unmagnified)
{
    sr_scene s = eye(SR_MOTION_STATIC, 10, 90, INFINITY);
    s.rg = 0;
    sr_scene_sync_follows(&s);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    sr_table *t = table_of(&s);
    const double star[3] = {0.3, -0.8, 0.52};
    sr_star_image im[SR_STAR_MAX_IMAGES];
    double n = sqrt(dot3(star, star)), u[3] = {star[0] / n, star[1] / n, star[2] / n};
    CHECK(sr_star_images(&s, &cam, t, u, im) == 1);
    CHECK_NEAR(im[0].magnification, 1.0, 1e-6);
    CHECK_NEAR(im[0].shift, 1.0, 1e-15);
    CHECK(angle_between(im[0].static_direction, u) < 1e-9);
    sr_table_free(t);
}

/* A drawn point deposits exactly its flux: one star's light summed over
 * every row's pixels, against gain x brightness x |mu| x Y(s T)/Y(T) of its
 * images (Y by the CIE integration), and spread over about a pixel. */
TEST(a_drawn_point_s_light_summed_over_its_pixels_is_its_flux)
{
    sr_scene s = eye(SR_MOTION_ORBIT, 8, 90, INFINITY);
    s.camera.width = 64;
    s.camera.height = 48;
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    sr_table *t = table_of(&s);
    sr_star one = {.theta = PI / 2 + 0.25, .phi = PI + 0.4, .magnitude = 3}; /* off the hole, in the frame */
    sr_sky *sky = sr_sky_new_catalogue(&one, 1);
    double dir[3], T, brightness;
    sr_sky_star_at(sky, 0, dir, &T, &brightness);
    sr_star_image im[SR_STAR_MAX_IMAGES];
    const int n = sr_star_images(&s, &cam, t, dir, im);
    double want = 0, ref[3], xyz[3];
    sr_blackbody_xyz(T, ref);
    int in_frame = 0;
    for (int i = 0; i < n; i++)
        if (im[i].in_front && im[i].x > 3 && im[i].x < 61 && im[i].y > 3 && im[i].y < 45) {
            sr_blackbody_xyz(im[i].shift * T, xyz);
            want += STAR_GAIN * brightness * im[i].magnification * xyz[1] / ref[1];
            in_frame++;
        }
    CHECK(in_frame >= 1);
    star_field f;
    CHECK(stars_prepare(&s, sky, &cam, t, 1, &f, NULL) == SR_OK);
    CHECK(f.n == in_frame);
    double got = 0;
    int lit = 0;
    for (int j = 0; j < s.camera.height; j++) {
        float light[64 * 3] = {0};
        int lo, hi;
        stars_row_light(&f, j, light, &lo, &hi);
        for (int i = 0; i < 64; i++) {
            got += 0.2126729 * light[3 * i] + 0.7151522 * light[3 * i + 1] + 0.0721750 * light[3 * i + 2];
            lit += light[3 * i + 1] > 1e-3 * want;
        }
    }
    printf("  %d image(s) in the frame: deposited luminance %.6g, flux %.6g (relative %.2g), %d pixels lit\n",
           in_frame, got, want, got / want - 1, lit);
    CHECK(fabs(got / want - 1) < 1e-3); /* float light, the colour table's interpolation */
    CHECK(lit >= 1 && lit <= 12 * in_frame); /* about a pixel's spread, not a streak */
    stars_free(&f);
    sr_sky_free(sky);
    sr_table_free(t);
}

/* One frame of scene s drawn through sr_render into a new buffer (the caller frees it). */
static uint8_t *render_with(const sr_scene *s, const sr_sky *sky, sr_table_cache *cache)
{
    uint8_t *rgb = malloc((size_t)s->camera.width * s->camera.height * 3);
    sr_render_control ctl = {.threads = 2, .tables = cache};
    sr_error err = {0};
    CHECK(rgb && sr_render(s, sky, rgb, &ctl, NULL, &err) == SR_OK);
    return rgb;
}

/* The star rays an eye's renders share (kept between them, keyed by table,
 * sky and eye position) draw what they would draw computed afresh: sky b
 * has the same stars as sky a but has never been drawn, so its renders
 * compute every star's rays anew. */
TEST(renders_from_a_kept_eye_draw_what_a_fresh_one_draws)
{
    sr_sky *a = sr_sky_new_stars(), *b = sr_sky_new_stars();
    CHECK(a && b && sr_sky_serial(a) != sr_sky_serial(b));
    sr_table_cache *cache = sr_table_cache_new(64u << 20);
    sr_scene s;
    sr_scene_defaults(&s);
    s.camera.width = 160;
    s.camera.height = 90;
    free(render_with(&s, a, cache)); /* keeps a's rays from this eye */
    /* a new camera at the kept eye, zoomed, then turned; then another eye
     * position of the same table (same r, another direction): not a's kept
     * rays; then an opaque disk that hides some images, and the same disk
     * transparent (hiding none) */
    for (int k = 0; k < 5; k++) {
        sr_scene v = s;
        v.camera.fov = k < 2 ? 20 : 60;
        if (k == 1) {
            const double forward[3] = {-1, 0.4, 0.1};
            memcpy(v.camera.forward, forward, sizeof forward);
            v.camera.forward_set = 1;
        }
        if (k == 2)
            v.observer.phi = 40;
        if (k >= 3) {
            v.observer.theta = 80;
            v.disk.kind = SR_DISK_THIN;
            v.disk.opacity = k == 3 ? SR_OPACITY_OPAQUE : SR_OPACITY_TRANSPARENT;
            sr_scene_sync_follows(&v);
        }
        uint8_t *kept = render_with(&v, a, cache), *fresh = render_with(&v, b, cache);
        CHECK(memcmp(kept, fresh, (size_t)v.camera.width * v.camera.height * 3) == 0);
        free(kept);
        free(fresh);
        sr_sky_free(b);
        b = sr_sky_new_stars(); /* never drawn: the next view's fresh one */
    }
    sr_table_cache_free(cache);
    sr_sky_free(a);
    sr_sky_free(b);
}

int main(void)
{
    RUN(the_summed_flux_of_a_star_s_images_matches_exact_s_magnification);
    RUN(the_table_inverted_sweeps_every_angle_asked);
    RUN(without_a_hole_a_star_is_seen_once_unmagnified);
    RUN(a_drawn_point_s_light_summed_over_its_pixels_is_its_flux);
    RUN(renders_from_a_kept_eye_draw_what_a_fresh_one_draws);
    return CHECK_EXIT();
}
