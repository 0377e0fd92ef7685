/* test_film.c — films (src/core/film.c, src/io/webp_io.c, sr_render_film):
 * frames are stills, the paths move the camera as documented, the zoom
 * loops without a jump (traced with `exact`), and the WebP holds exactly
 * the stills' pixels, the same bytes for any thread count. */
#include <stdlib.h>
#include <string.h>

#include <webp/demux.h>

#include "rays.h"
#include "symray_io.h"

static sr_scene film_of(sr_film_path path, int frames)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.animation.path = path;
    s.animation.frames = frames;
    s.camera.width = 64;
    s.camera.height = 36;
    return s;
}

TEST(a_films_frames_are_stills_and_its_first_frame_is_the_film_itself)
{
    sr_scene film = film_of(SR_FILM_TURN, 8), frame;
    CHECK(!sr_scene_is_still(&film));
    CHECK(sr_film_frame(&film, 0, &frame, NULL) == SR_OK);
    CHECK(sr_scene_is_still(&frame));
    sr_camera a, b;
    sr_scene still = film;
    sr_scene d;
    sr_scene_defaults(&d);
    still.animation = d.animation;
    CHECK(sr_camera_from_scene(&still, &a, NULL) == SR_OK && sr_camera_from_scene(&frame, &b, NULL) == SR_OK);
    CHECK(angle_between(a.forward, b.forward) < 1e-15 && angle_between(a.up, b.up) < 1e-15);

    film = film_of(SR_FILM_ZOOM, 8);
    sr_scene rung;
    CHECK(sr_film_frame(&film, 0, &frame, NULL) == SR_OK);
    CHECK(sr_ladder_scene(&still, SR_FILM_MIN_RUNG, &rung, NULL, NULL) == SR_OK);
    CHECK_NEAR(frame.camera.fov / rung.camera.fov, 1, 0.05); /* the ladder's rung, anchored on its own swept angle */
    CHECK(sr_film_frame(&film, 8, &frame, NULL) != SR_OK); /* frames are 0 .. n-1 */
}

TEST(a_turn_goes_once_round_the_cameras_up)
{
    const int n = 12;
    sr_scene film = film_of(SR_FILM_TURN, n), frame;
    sr_camera c0, ck;
    CHECK(sr_film_frame(&film, 0, &frame, NULL) == SR_OK && sr_camera_from_scene(&frame, &c0, NULL) == SR_OK);
    for (int k = 1; k < n; k++) {
        CHECK(sr_film_frame(&film, k, &frame, NULL) == SR_OK && sr_camera_from_scene(&frame, &ck, NULL) == SR_OK);
        double turn = 2 * M_PI * k / n, want = turn <= M_PI ? turn : 2 * M_PI - turn;
        CHECK_NEAR(angle_between(c0.forward, ck.forward), want, 1e-12);
        CHECK(angle_between(c0.up, ck.up) < 1e-12); /* a yaw keeps up */
        double side = ck.forward[0] * c0.right[0] + ck.forward[1] * c0.right[1] + ck.forward[2] * c0.right[2];
        CHECK_NEAR(side, sin(turn), 1e-12); /* toward the right first */
    }
}

/* The sky point `exact` gives pixel (x, y) of scene s, or 0 if it does not escape. */
static int sky_point(const sr_scene *s, double x, double y, double sky[3])
{
    sr_camera cam;
    sr_ray_setup su;
    CHECK(sr_camera_from_scene(s, &cam, NULL) == SR_OK);
    sr_ray_setup_from_scene(s, &cam, &su);
    sr_camera_direction(&cam, x, y, su.direction);
    sr_ray_result r = exact_of(&su);
    memcpy(sky, r.sky, sizeof r.sky);
    return r.status == SR_RAY_ESCAPED;
}

TEST(the_zoom_loops_without_a_jump)
{
    /* the frame after the last is two rungs deeper than the first: its light
     * went round once more, so it shows the same sky points */
    for (int from = SR_FILM_MIN_RUNG; from <= 5; from++)
        for (double r = 3; r <= 300; r *= r < 20 ? 20.0 / 3 : 15) {
        sr_scene film = film_of(SR_FILM_ZOOM, 30), first, wrap, still;
        film.animation.from_rung = from;
        film.observer.r = r;
        CHECK(sr_film_frame(&film, 0, &first, NULL) == SR_OK);
        still = first;
        still.camera.forward_set = 0;
        CHECK(sr_zoom_scene(&still, from, from + film.animation.rungs, 1.0, &wrap, NULL) == SR_OK);
        double worst = 0;
        int compared = 0;
        for (int j = 0; j < 9; j++)
            for (int i = 0; i < 16; i++) {
                double x = (i + 0.5) * first.camera.width / 16, y = (j + 0.5) * first.camera.height / 9, a[3], b[3];
                int ea = sky_point(&first, x, y, a), eb = sky_point(&wrap, x, y, b);
                if (!ea || !eb)
                    continue; /* the shadow's edge, where the pixel straddles it */
                compared++;
                double d = angle_between(a, b);
                if (d > worst)
                    worst = d;
            }
        printf("  r = %g, rung %d -> %d: %d pixels, worst %.2g rad\n", r, from, from + film.animation.rungs, compared,
               worst);
        /* from rung 4 the loop is seamless to 1e-4; at rung 3 the e^pi ratio
         * has not quite converged at a frame's corners: 1e-3 up to the
         * default eye (20 rg), 1.1e-3 measured for distant ones */
        CHECK(compared > 100 && worst < (from >= 4 ? 1e-4 : r <= 20 ? 1e-3 : 1.5e-3));
    }
}

/* A lossless film's frames, decoded, against each frame's still render. */
static void check_lossless_film(sr_film_path path)
{
    sr_scene film = film_of(path, 5);
    film.observer.r = 6;
    film.animation.lossless = 1;
    film.sky.kind = SR_SKY_FOUR_COLOR;
    sr_sky *sky = NULL;
    CHECK(sr_sky_from_scene(&film, NULL, &sky, NULL) == SR_OK);
    sr_bytes one = {0}, two = {0};
    sr_render_control c1 = {.threads = 1}, c2 = {.threads = 2};
    CHECK(sr_render_film(&film, sky, &c1, NULL, NULL, &one, NULL, NULL) == SR_OK);
    CHECK(sr_render_film(&film, sky, &c2, NULL, NULL, &two, NULL, NULL) == SR_OK);
    CHECK(one.len > 0 && one.len == two.len && memcmp(one.data, two.data, one.len) == 0);

    WebPData data = {one.data, one.len};
    WebPAnimDecoderOptions opt;
    CHECK(WebPAnimDecoderOptionsInit(&opt));
    opt.color_mode = MODE_RGBA;
    WebPAnimDecoder *dec = WebPAnimDecoderNew(&data, &opt);
    WebPAnimInfo info;
    CHECK(dec && WebPAnimDecoderGetInfo(dec, &info));
    CHECK(info.frame_count == 5 && info.canvas_width == 64 && info.canvas_height == 36 && info.loop_count == 0);
    uint8_t rgb[64 * 36 * 3];
    int k = 0, last_ms = 0;
    while (dec && WebPAnimDecoderHasMoreFrames(dec)) {
        uint8_t *rgba;
        int ms;
        CHECK(WebPAnimDecoderGetNext(dec, &rgba, &ms));
        sr_scene frame;
        CHECK(sr_film_frame(&film, k, &frame, NULL) == SR_OK);
        CHECK(sr_render(&frame, sky, rgb, &c1, NULL, NULL) == SR_OK);
        int same = 1;
        for (int p = 0; p < 64 * 36; p++)
            same &= rgba[4 * p] == rgb[3 * p] && rgba[4 * p + 1] == rgb[3 * p + 1] && rgba[4 * p + 2] == rgb[3 * p + 2];
        CHECK(same);
        CHECK(ms == (int)((1000LL * (k + 1) + 15) / 30)); /* each frame shown until round(1000 (k + 1) / fps) */
        last_ms = ms;
        k++;
    }
    CHECK(k == 5 && last_ms > 0);
    WebPAnimDecoderDelete(dec);
    free(one.data);
    free(two.data);
    sr_sky_free(sky);
}

TEST(every_frame_of_a_lossless_film_is_its_still_render)
{
    check_lossless_film(SR_FILM_TURN);
    check_lossless_film(SR_FILM_ORBIT);
    check_lossless_film(SR_FILM_INFALL);
}

static double dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void eye_position(const sr_scene *s, double p[3])
{
    const double th = s->observer.theta * M_PI / 180, ph = s->observer.phi * M_PI / 180;
    p[0] = s->observer.r * sin(th) * cos(ph), p[1] = s->observer.r * sin(th) * sin(ph), p[2] = s->observer.r * cos(th);
}

TEST(an_orbit_goes_once_round_its_great_circle_at_the_orbits_speed_keeping_the_camera_in_the_eyes_frame)
{
    for (double theta = 90; theta >= 30; theta -= 60) {
        const int n = 8;
        sr_scene film = film_of(SR_FILM_ORBIT, n), f0, fk;
        film.observer.r = 6;
        film.observer.theta = theta;
        film.camera.forward_set = 1; /* a camera looking ahead of the hole and tilted */
        film.camera.forward[0] = -1, film.camera.forward[1] = 0.4, film.camera.forward[2] = 0.2;
        film.camera.up[0] = 0.1, film.camera.up[1] = 0, film.camera.up[2] = 1;
        CHECK(sr_film_frame(&film, 0, &f0, NULL) == SR_OK);
        double p0[3], v0[3];
        eye_position(&f0, p0);
        sr_observer_velocity(&f0, v0);
        const double speed = sqrt(0.5 / (6 - 1.0));
        CHECK_NEAR(sqrt(dot(v0, v0)), speed, 1e-15);
        sr_camera c0, ck;
        CHECK(sr_camera_from_scene(&f0, &c0, NULL) == SR_OK);
        for (int k = 1; k < n; k++) {
            CHECK(sr_film_frame(&film, k, &fk, NULL) == SR_OK);
            double pk[3], vk[3];
            eye_position(&fk, pk);
            sr_observer_velocity(&fk, vk);
            CHECK_NEAR(fk.observer.r, 6, 0);
            CHECK_NEAR(angle_between(p0, pk), fabs(remainder(2 * M_PI * k / n, 2 * M_PI)), 1e-12);
            CHECK_NEAR(sqrt(dot(vk, vk)), speed, 1e-15);
            CHECK(fabs(dot(vk, pk)) < 1e-12);                         /* along the circle */
            double n0[3] = {p0[1] * v0[2] - p0[2] * v0[1], p0[2] * v0[0] - p0[0] * v0[2], p0[0] * v0[1] - p0[1] * v0[0]};
            CHECK(fabs(dot(vk, n0)) < 1e-12 && fabs(dot(pk, n0)) < 1e-9); /* in one plane */
            CHECK(sr_camera_from_scene(&fk, &ck, NULL) == SR_OK);
            /* the camera's angles to the eye's radial and motion stay put */
            CHECK_NEAR(dot(ck.forward, pk) / 6, dot(c0.forward, p0) / 6, 1e-12);
            CHECK_NEAR(dot(ck.forward, vk) / speed, dot(c0.forward, v0) / speed, 1e-12);
            CHECK_NEAR(dot(ck.up, pk) / 6, dot(c0.up, p0) / 6, 1e-12);
        }
    }
}

TEST(a_fall_is_spaced_evenly_in_the_eyes_proper_time_and_ends_at_to_r)
{
    const int n = 10;
    sr_scene film = film_of(SR_FILM_INFALL, n), f;
    film.observer.r = 20;
    film.animation.to_r = 1.5;
    film.animation.to_r_given = 1;
    double tau[10];
    for (int k = 0; k < n; k++) {
        CHECK(sr_film_frame(&film, k, &f, NULL) == SR_OK);
        CHECK(f.observer.motion == SR_MOTION_INFALL && f.observer.theta == film.observer.theta);
        tau[k] = 2.0 / 3.0 * (pow(20, 1.5) - pow(f.observer.r, 1.5)); /* from rest at infinity, rg = 1 */
        if (k == 0)
            CHECK(f.observer.r == 20);
        if (k == n - 1)
            CHECK(f.observer.r == 1.5);
    }
    for (int k = 1; k < n; k++)
        CHECK_NEAR(tau[k] - tau[k - 1], tau[n - 1] / (n - 1), 1e-9 * tau[n - 1]);
}

TEST(a_film_that_breaks_a_rule_names_its_field)
{
    sr_scene film = film_of(SR_FILM_ZOOM, 10);
    sr_error err = {0};
    film.animation.rungs = 3;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "animation.rungs") == 0);
    film.animation.rungs = 4;
    film.animation.from_rung = 6;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "animation.rungs") == 0);
    film = film_of(SR_FILM_INFALL, 10);
    film.animation.to_r = film.observer.r;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "animation.to_r") == 0);
    film.animation.to_r = film.rg;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "animation.to_r") == 0);
    film.animation.to_r = 2;
    film.observer.motion = SR_MOTION_ORBIT;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "observer.motion") == 0);
    film = film_of(SR_FILM_INFALL, 10);
    film.disk.kind = SR_DISK_THIN;
    film.observer.r = 40; /* falling in the plane through the annulus 3 - 15 rg */
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "animation.to_r") == 0);
    film.observer.theta = 80; /* beside it: never in the plane */
    CHECK(sr_film_validate(&film, &err) == SR_OK);
    film = film_of(SR_FILM_ORBIT, 10);
    film.disk.kind = SR_DISK_THIN;
    film.observer.r = 10;
    film.observer.theta = 60; /* the orbit crosses z = 0 at 10 rg, inside the annulus */
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "animation.path") == 0);
    film.observer.r = 1.4; /* inside the photon sphere: no orbit */
    film.disk.kind = SR_DISK_NONE;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "observer.motion") == 0);
    film = film_of(SR_FILM_ZOOM, 10);
    film.observer.motion = SR_MOTION_INFALL;
    CHECK(sr_film_validate(&film, &err) != SR_OK && strcmp(err.field, "observer.motion") == 0);
}

int main(void)
{
    RUN(a_films_frames_are_stills_and_its_first_frame_is_the_film_itself);
    RUN(a_turn_goes_once_round_the_cameras_up);
    RUN(the_zoom_loops_without_a_jump);
    RUN(every_frame_of_a_lossless_film_is_its_still_render);
    RUN(an_orbit_goes_once_round_its_great_circle_at_the_orbits_speed_keeping_the_camera_in_the_eyes_frame);
    RUN(a_fall_is_spaced_evenly_in_the_eyes_proper_time_and_ends_at_to_r);
    RUN(a_film_that_breaks_a_rule_names_its_field);
    return CHECK_EXIT();
}
