/* test_camera.c — the camera convention of the tracer issue, checked by
 * hand-computed directions, and the whole chain pixel -> ray -> sky point
 * checked against the closed form. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "rays.h"
#include "symray.h"

TEST(the_image_centre_looks_at_the_hole)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.theta = 70;
    s.observer.phi = 200;
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    double d[3], to_hole[3];
    sr_camera_direction(&cam, s.camera.width / 2.0, s.camera.height / 2.0, d);
    for (int i = 0; i < 3; i++)
        to_hole[i] = -cam.position[i];
    CHECK(angle_between(d, to_hole) < 1e-14);
    CHECK_NEAR(sqrt(cam.position[0] * cam.position[0] + cam.position[1] * cam.position[1] +
                    cam.position[2] * cam.position[2]),
               20, 1e-13);
}

/* W = 4, H = 2, fov 90 (t = 1), eye at (20, 0, 0) looking along -x with up z:
 * right = f x up = (0, 1, 0), u = right x f = (0, 0, 1). Pixel (3, 0):
 * x = 3.5 -> a = 0.75; y = 0.5 -> b = (2/4)(1 - 0.5) = 0.25. */
TEST(a_known_pixel_looks_where_the_convention_says)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.theta = 90;
    s.observer.phi = 0;
    s.camera.fov = 90;
    s.camera.width = 4;
    s.camera.height = 2;
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    double d[3], want[3] = {-1, 0.75, 0.25}, n = sqrt(1 + 0.5625 + 0.0625);
    sr_camera_direction(&cam, 3.5, 0.5, d);
    for (int i = 0; i < 3; i++)
        CHECK_NEAR(d[i], want[i] / n, 1e-15);
}

TEST(up_parallel_to_forward_falls_back_to_x)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.theta = 0; /* on the z axis, looking down -z with up = z */
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    double fx = cam.forward[0] * cam.up[0] + cam.forward[1] * cam.up[1] + cam.forward[2] * cam.up[2];
    CHECK(fabs(fx) < 1e-15);
    CHECK(fabs(cam.up[0]) > 0.99 || fabs(cam.right[0]) > 0.99);
}

/* Pixel -> ray -> sky point, against the closed form computed from the
 * pixel's angle to the hole alone. */
TEST(an_off_axis_pixel_lands_where_exact_says)
{
    sr_scene s;
    sr_scene_defaults(&s);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    double d[3];
    sr_camera_direction(&cam, 100.5, 80.5, d);
    sr_ray_setup su = {.rg = 1, .sky_radius = INFINITY};
    memcpy(su.position, cam.position, sizeof su.position);
    memcpy(su.direction, d, sizeof su.direction);
    sr_ray_result r;
    CHECK(sr_trace_ray(&s.integrator, &su, &r, NULL, NULL, NULL) == SR_OK);
    CHECK(r.status == SR_RAY_ESCAPED);
    /* the exact sky point: rotate e1 toward e2 by the exact swept angle */
    double r0 = 20, e1[3], n_r = 0, e2[3], n2 = 0;
    for (int i = 0; i < 3; i++)
        e1[i] = cam.position[i] / r0, n_r += d[i] * e1[i];
    for (int i = 0; i < 3; i++)
        e2[i] = d[i] - n_r * e1[i], n2 += e2[i] * e2[i];
    double b = r0 * sqrt(n2) / sqrt(1 - 1 / r0), sw;
    CHECK(sr_exact_swept(1, r0, INFINITY, b, n_r >= 0, &sw) == SR_RAY_ESCAPED);
    double want[3];
    for (int i = 0; i < 3; i++)
        want[i] = cos(sw) * e1[i] + sin(sw) * e2[i] / sqrt(n2);
    double e = angle_between(r.sky, want);
    printf("  pixel (100, 80): swept %.6f deg, error %.2e rad\n", sw * 180 / M_PI, e);
    CHECK(e < 1e-8);
}

/* The tracer issue's bar on whole scenes: every escaped pixel (a 1-in-7
 * lattice of the image) within 1e-8 max(1, 1e-5/delta) rad of the exact sky
 * point where delta >= 1e-6, for the default scene and two closer eyes. */
TEST(escaped_pixels_of_default_scenes_meet_the_accuracy_bar)
{
    const double radii[] = {20, 6, 2};
    const double fovs[] = {60, 120, 150};
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    for (int k = 0; k < 3; k++) {
        sr_scene s;
        sr_scene_defaults(&s);
        s.observer.r = radii[k];
        s.camera.fov = fovs[k];
        s.camera.width = 160;
        s.camera.height = 90;
        sr_camera cam;
        CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
        int checked = 0, failed = 0;
        double worst = 0;
        for (int n = 0; n < s.camera.width * s.camera.height; n += 7) {
            sr_ray_setup su = {.rg = s.rg, .sky_radius = s.sky.radius};
            memcpy(su.position, cam.position, sizeof su.position);
            sr_camera_direction(&cam, n % s.camera.width + 0.5, n / s.camera.width + 0.5, su.direction);
            sr_ray_result r, e;
            CHECK(sr_trace_ray(&s.integrator, &su, &r, NULL, NULL, NULL) == SR_OK);
            CHECK(sr_trace_ray(&ex, &su, &e, NULL, NULL, NULL) == SR_OK);
            if (e.status != SR_RAY_ESCAPED || fabs(e.delta) < 1e-6)
                continue;
            checked++;
            double bar = 1e-8 * fmax(1.0, 1e-5 / fabs(e.delta));
            double err = r.status == SR_RAY_ESCAPED ? angle_between(r.sky, e.sky) : INFINITY;
            worst = fmax(worst, err / bar);
            failed += !(err <= bar);
        }
        printf("  eye at %g rg, fov %g: %d escaped pixels, worst error / bar %.3f\n", radii[k], fovs[k], checked,
               worst);
        CHECK(checked > 500);
        CHECK(failed == 0);
    }
}

int main(void)
{
    RUN(the_image_centre_looks_at_the_hole);
    RUN(a_known_pixel_looks_where_the_convention_says);
    RUN(up_parallel_to_forward_falls_back_to_x);
    RUN(an_off_axis_pixel_lands_where_exact_says);
    RUN(escaped_pixels_of_default_scenes_meet_the_accuracy_bar);
    return CHECK_EXIT();
}
