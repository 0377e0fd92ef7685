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
TEST(every_frame_of_a_lossless_film_is_its_still_render)
{
    sr_scene film = film_of(SR_FILM_TURN, 5);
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
}

int main(void)
{
    RUN(a_films_frames_are_stills_and_its_first_frame_is_the_film_itself);
    RUN(a_turn_goes_once_round_the_cameras_up);
    RUN(the_zoom_loops_without_a_jump);
    RUN(every_frame_of_a_lossless_film_is_its_still_render);
    RUN(a_film_that_breaks_a_rule_names_its_field);
    return CHECK_EXIT();
}
