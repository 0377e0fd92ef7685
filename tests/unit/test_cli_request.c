/* test_cli_request.c — the trace JSON and the shared request path that the
 * CLI and the server both call: key names, degrees, non-finite -> null,
 * evenly spread states, pixel bounds, PNG bytes and sky errors.
 * Expected values come from the contract (symray_io.h, the issue), not from
 * the code under test.
 */
#include <jansson.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "symray_io.h"

#define PI 3.14159265358979323846

static sr_ray_result captured_ray(void)
{
    sr_ray_result r;
    memset(&r, 0, sizeof r);
    r.status = SR_RAY_CAPTURED;
    r.reason = SR_REASON_PHOTON_SPHERE;
    r.swept = 2.0;
    r.b = 2.0;
    r.delta = 2.0 / SR_CRITICAL_B - 1.0;
    r.steps = 120;
    r.evaluations = 840;
    r.h_max = 1e-14;
    r.h_final = -2e-15;
    r.r_min = 1.49;
    return r;
}

static sr_ray_result escaped_ray(double x, double y, double z, double swept)
{
    sr_ray_result r = captured_ray();
    r.status = SR_RAY_ESCAPED;
    r.reason = SR_REASON_TAIL;
    r.sky[0] = x;
    r.sky[1] = y;
    r.sky[2] = z;
    r.swept = swept;
    r.b = 6.0;
    r.r_min = 5.0;
    return r;
}

/* Parses the text (and frees it); NULL if it is not a JSON object. */
static json_t *parse_object(char *text)
{
    if (!text)
        return NULL;
    json_error_t e;
    json_t *root = json_loads(text, 0, &e);
    free(text);
    if (root && !json_is_object(root)) {
        json_decref(root);
        return NULL;
    }
    return root;
}

static json_t *trace_json_of(const sr_ray_result *res, const sr_ray_state *states, size_t n)
{
    sr_integration in;
    sr_integration_defaults(&in);
    return parse_object(sr_trace_to_json(&in, res, states, n));
}

static double number_at(const json_t *obj, const char *key)
{
    const json_t *v = json_object_get(obj, key);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

static int string_is(const json_t *obj, const char *key, const char *want)
{
    const json_t *v = json_object_get(obj, key);
    return json_is_string(v) && want && strcmp(json_string_value(v), want) == 0;
}

/* ------------------------------------------------------------ trace JSON */

TEST(trace_json_of_a_captured_ray_names_every_key_and_has_no_sky)
{
    sr_ray_result res = captured_ray();
    json_t *root = trace_json_of(&res, NULL, 0);
    CHECK(root != NULL);
    if (!root)
        return;
    static const char *const keys[] = {"status", "reason", "sky", "swept", "order", "method",
                                       "frame", "step", "tau", "b", "delta", "steps",
                                       "evaluations", "iterations", "rejected", "h_max",
                                       "h_final", "r_min", "states"};
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
        int present = json_object_get(root, keys[k]) != NULL;
        if (!present)
            fprintf(stderr, "missing key %s\n", keys[k]);
        CHECK(present);
    }
    CHECK(string_is(root, "status", "captured"));
    CHECK(string_is(root, "reason", sr_ray_reason_name(SR_REASON_PHOTON_SPHERE)));
    CHECK(string_is(root, "reason_text", sr_ray_reason_phrase(SR_REASON_PHOTON_SPHERE)));
    CHECK(json_is_null(json_object_get(root, "sky")));
    CHECK(json_is_null(json_object_get(root, "order")));
    CHECK(string_is(root, "method", "kahanli8-grouped"));
    CHECK(string_is(root, "frame", "planar"));
    CHECK(string_is(root, "step", "hybrid"));
    CHECK_NEAR(number_at(root, "swept"), 2.0 * 180.0 / PI, 1e-12);
    CHECK_NEAR(number_at(root, "steps"), 120, 0);
    CHECK_NEAR(number_at(root, "evaluations"), 840, 0);
    CHECK_NEAR(number_at(root, "r_min"), 1.49, 0);
    CHECK(json_array_size(json_object_get(root, "states")) == 0);
    json_decref(root);
}

TEST(trace_json_gives_the_sky_point_in_degrees_and_the_order_in_half_turns)
{
    /* -y axis: colatitude 90, longitude 270; swept 1.5 pi = 270 deg: order 1 */
    sr_ray_result res = escaped_ray(0.0, -1.0, 0.0, 1.5 * PI);
    json_t *root = trace_json_of(&res, NULL, 0);
    CHECK(root != NULL);
    if (!root)
        return;
    const json_t *sky = json_object_get(root, "sky");
    CHECK(json_is_object(sky));
    CHECK_NEAR(number_at(sky, "theta"), 90.0, 1e-12);
    CHECK_NEAR(number_at(sky, "phi"), 270.0, 1e-12);
    const json_t *dir = json_object_get(sky, "direction");
    CHECK(json_array_size(dir) == 3);
    CHECK_NEAR(json_number_value(json_array_get(dir, 1)), -1.0, 0);
    CHECK_NEAR(number_at(root, "swept"), 270.0, 1e-12);
    CHECK(json_integer_value(json_object_get(root, "order")) == 1);
    CHECK(json_is_integer(json_object_get(root, "order")));
    json_decref(root);
}

TEST(trace_json_keeps_longitude_below_360_and_colatitude_at_the_pole)
{
    /* atan2 of a tiny negative y is -0 or a negative that rounds to 360 */
    sr_ray_result res = escaped_ray(1.0, -1e-20, 0.0, 0.5);
    char *text = NULL;
    sr_integration in;
    sr_integration_defaults(&in);
    text = sr_trace_to_json(&in, &res, NULL, 0);
    CHECK(text != NULL && strstr(text, "-0.0") == NULL);
    json_t *root = parse_object(text);
    CHECK(root != NULL);
    if (root) {
        double phi = number_at(json_object_get(root, "sky"), "phi");
        CHECK(phi >= 0.0 && phi < 360.0);
        CHECK_NEAR(phi, 0.0, 1e-12);
        CHECK(json_integer_value(json_object_get(root, "order")) == 0);
        json_decref(root);
    }
    /* +z, slightly over-long from rounding: theta exactly 0, not NaN */
    res = escaped_ray(0.0, 0.0, 1.0 + 1e-16, 0.5);
    root = trace_json_of(&res, NULL, 0);
    CHECK(root != NULL);
    if (root) {
        CHECK_NEAR(number_at(json_object_get(root, "sky"), "theta"), 0.0, 0);
        json_decref(root);
    }
}

TEST(trace_json_writes_non_finite_numbers_as_null)
{
    sr_ray_result res = escaped_ray(0.0, 1.0, 0.0, NAN);
    res.b = INFINITY;
    res.delta = NAN;
    res.h_max = -INFINITY;
    res.h_final = NAN;
    sr_ray_state st = {.step = 3, .s = NAN, .r = INFINITY, .angle = NAN, .x = 1, .y = 2, .z = 3, .h = NAN};
    json_t *root = trace_json_of(&res, &st, 1);
    CHECK(root != NULL); /* jansson's strict parser would refuse a bare NaN */
    if (!root)
        return;
    static const char *const nulls[] = {"swept", "order", "b", "delta", "h_max", "h_final"};
    for (size_t k = 0; k < sizeof nulls / sizeof nulls[0]; k++)
        CHECK(json_is_null(json_object_get(root, nulls[k])));
    const json_t *state = json_array_get(json_object_get(root, "states"), 0);
    CHECK(json_is_null(json_object_get(state, "s")));
    CHECK(json_is_null(json_object_get(state, "r")));
    CHECK(json_is_null(json_object_get(state, "angle")));
    CHECK(json_is_null(json_object_get(state, "H")));
    CHECK_NEAR(number_at(state, "z"), 3.0, 0);
    json_decref(root);
}

TEST(trace_json_states_carry_step_s_r_angle_in_degrees_xyz_and_H)
{
    sr_ray_result res = escaped_ray(1.0, 0.0, 0.0, PI);
    sr_ray_state states[2] = {
        {.step = 0, .s = 0.0, .r = 20.0, .angle = 0.0, .x = 20.0, .y = 0.0, .z = 0.0, .h = 0.0},
        {.step = 7, .s = 1.25, .r = 6.0, .angle = PI / 2, .x = 0.0, .y = 6.0, .z = 0.0, .h = -1e-15},
    };
    json_t *root = trace_json_of(&res, states, 2);
    CHECK(root != NULL);
    if (!root)
        return;
    const json_t *arr = json_object_get(root, "states");
    CHECK(json_array_size(arr) == 2);
    const json_t *last = json_array_get(arr, 1);
    CHECK(json_integer_value(json_object_get(last, "step")) == 7);
    CHECK_NEAR(number_at(last, "s"), 1.25, 0);
    CHECK_NEAR(number_at(last, "r"), 6.0, 0);
    CHECK_NEAR(number_at(last, "angle"), 90.0, 1e-12);
    CHECK_NEAR(number_at(last, "y"), 6.0, 0);
    CHECK_NEAR(number_at(last, "H"), -1e-15, 0);
    CHECK(json_integer_value(json_object_get(root, "order")) == 1);
    json_decref(root);
}

/* The widest numbers JSON gets from a double at 17 digits. */
static const double WIDE = -2.2250738585072014e-308;

TEST(trace_json_stays_within_its_declared_bound_at_its_widest)
{
    sr_ray_result res = escaped_ray(WIDE, WIDE, WIDE, 1e300);
    res.b = res.delta = res.h_max = res.h_final = res.r_min = WIDE;
    res.steps = res.evaluations = res.iterations = res.rejected = LONG_MIN;
    enum { N = 100 };
    sr_ray_state states[N];
    for (int k = 0; k < N; k++)
        states[k] = (sr_ray_state){.step = LONG_MIN, .s = WIDE, .r = WIDE, .angle = -1e300, .x = WIDE, .y = WIDE,
                                   .z = WIDE, .h = WIDE};
    sr_disk_report disk = {.n = SR_MAX_CROSSINGS, .hit = 0};
    for (int k = 0; k < SR_MAX_CROSSINGS; k++)
        disk.crossing[k] = (sr_disk_crossing){.psi = -1e300, .r = WIDE, .g = WIDE, .inside = 1, .order = INT_MIN};
    char reason[256];
    memset(reason, 'x', sizeof reason - 1); /* longer than any mode_reason the library writes */
    reason[sizeof reason - 1] = '\0';
    sr_trace_mode mode = {.mode = SR_MODE_TABLE, .mode_reason = reason, .table_error = WIDE, .table_nodes = LONG_MIN,
                          .disk = &disk, .disk_error = WIDE};
    sr_integration in;
    sr_integration_defaults(&in);
    in.tau = WIDE;
    char *fixed = sr_trace_to_json_mode(&in, &res, NULL, 0, &mode);
    char *all = sr_trace_to_json_mode(&in, &res, states, N, &mode);
    CHECK(fixed && all);
    if (fixed && all) {
        CHECK(strlen(fixed) <= sr_trace_json_bound(0));
        CHECK(strlen(all) <= sr_trace_json_bound(N));
        CHECK((strlen(all) - strlen(fixed)) / N <= SR_TRACE_JSON_STATE_MAX); /* each state within its part */
    }
    free(fixed);
    free(all);
}

/* ------------------------------------------------------ the request path */

static sr_scene tiny_scene(void)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.camera.width = 32;
    s.camera.height = 18;
    return s;
}

TEST(trace_pixel_json_keeps_exactly_n_states_both_ends_included)
{
    sr_scene scene = tiny_scene();
    char *text = NULL;
    sr_error err = {0};
    CHECK(sr_trace_pixel_json(&scene, 5, 4, 5, &text, &err) == SR_OK);
    json_t *root = parse_object(text);
    CHECK(root != NULL);
    if (!root)
        return;
    const json_t *states = json_object_get(root, "states");
    CHECK(json_array_size(states) == 5);
    json_int_t steps = json_integer_value(json_object_get(root, "steps"));
    CHECK(steps >= 4); /* a ray from r = 20 takes more than a handful of steps */
    CHECK(json_integer_value(json_object_get(json_array_get(states, 0), "step")) == 0);
    CHECK(json_integer_value(json_object_get(json_array_get(states, 4), "step")) == steps);
    CHECK_NEAR(number_at(json_array_get(states, 0), "r"), scene.observer.r, 1e-9);
    for (size_t k = 1; k < json_array_size(states); k++)
        CHECK(json_integer_value(json_object_get(json_array_get(states, k), "step")) >
              json_integer_value(json_object_get(json_array_get(states, k - 1), "step")));
    json_decref(root);
}

TEST(trace_pixel_json_with_no_states_asked_gives_an_empty_list)
{
    sr_scene scene = tiny_scene();
    char *text = NULL;
    sr_error err = {0};
    CHECK(sr_trace_pixel_json(&scene, 16, 9, 0, &text, &err) == SR_OK);
    json_t *root = parse_object(text);
    CHECK(root != NULL);
    if (root) {
        CHECK(json_is_array(json_object_get(root, "states")));
        CHECK(json_array_size(json_object_get(root, "states")) == 0);
        json_decref(root);
    }
}

TEST(trace_pixel_json_refuses_a_pixel_outside_the_image)
{
    sr_scene scene = tiny_scene();
    const int outside[][2] = {{32, 0}, {0, 18}, {-1, 0}, {0, -1}};
    for (size_t k = 0; k < sizeof outside / sizeof outside[0]; k++) {
        char *text = (char *)"untouched";
        sr_error err = {0};
        CHECK(sr_trace_pixel_json(&scene, outside[k][0], outside[k][1], 5, &text, &err) == SR_EINVAL);
        CHECK(strcmp(err.field, "pixel") == 0);
        CHECK(err.message[0] != '\0');
        CHECK(text == NULL);
    }
}

/* Walks the PNG chunks (PNG spec 5.3) for the tEXt with this keyword. */
static int png_has_text(const uint8_t *png, size_t len, const char *keyword, const char *text)
{
    size_t at = 8, klen = strlen(keyword), tlen = strlen(text);
    while (at + 12 <= len) {
        size_t n = ((size_t)png[at] << 24) | ((size_t)png[at + 1] << 16) | ((size_t)png[at + 2] << 8) | png[at + 3];
        const uint8_t *type = png + at + 4, *data = png + at + 8;
        if (n > len - at - 12)
            return 0;
        if (memcmp(type, "tEXt", 4) == 0 && n == klen + 1 + tlen && memcmp(data, keyword, klen) == 0 &&
            data[klen] == 0 && memcmp(data + klen + 1, text, tlen) == 0)
            return 1;
        at += 12 + n;
    }
    return 0;
}

TEST(render_png_of_a_tiny_scene_is_a_png_carrying_the_canonical_scene)
{
    sr_scene scene = tiny_scene();
    sr_error err = {0};
    sr_sky *sky = NULL;
    CHECK(sr_sky_from_scene(&scene, NULL, &sky, &err) == SR_OK);
    sr_bytes png = {0};
    sr_render_stats stats;
    sr_render_control ctl = {.threads = 2};
    CHECK(sr_render_png(&scene, sky, &ctl, &png, &stats, &err) == SR_OK);
    static const uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    CHECK(png.data != NULL && png.len > 33);
    if (png.data && png.len > 33) {
        CHECK(memcmp(png.data, signature, 8) == 0);
        CHECK(memcmp(png.data + 12, "IHDR", 4) == 0);
        uint32_t w = (uint32_t)png.data[16] << 24 | (uint32_t)png.data[17] << 16 | (uint32_t)png.data[18] << 8 | png.data[19];
        uint32_t h = (uint32_t)png.data[20] << 24 | (uint32_t)png.data[21] << 16 | (uint32_t)png.data[22] << 8 | png.data[23];
        CHECK(w == 32 && h == 18);
        char *canonical = sr_scene_to_json(&scene);
        CHECK(canonical != NULL);
        if (canonical)
            CHECK(png_has_text(png.data, png.len, "symray:scene", canonical));
        free(canonical);
    }
    free(png.data);
    sr_sky_free(sky);
}

TEST(render_png_refuses_an_invalid_scene_before_rendering)
{
    sr_scene scene = tiny_scene();
    scene.observer.r = 0.5; /* inside the horizon */
    sr_error err = {0};
    sr_sky *sky = sr_sky_new_grid();
    sr_bytes png = {(uint8_t *)"stale", 5, 5};
    CHECK(sr_render_png(&scene, sky, NULL, &png, NULL, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "observer.r") == 0);
    CHECK(png.data == NULL && png.len == 0);
    sr_sky_free(sky);
}

TEST(builtin_skies_need_no_files)
{
    const sr_sky_kind kinds[] = {SR_SKY_STARS, SR_SKY_FOUR_COLOR, SR_SKY_GRID};
    for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
        sr_scene scene = tiny_scene();
        scene.sky.kind = kinds[k];
        sr_sky *sky = NULL;
        sr_error err = {0};
        CHECK(sr_sky_from_scene(&scene, NULL, &sky, &err) == SR_OK);
        CHECK(sky != NULL);
        sr_sky_free(sky);
    }
}

TEST(image_sky_without_a_sky_dir_names_sky_image)
{
    sr_scene scene = tiny_scene();
    scene.sky.kind = SR_SKY_IMAGE;
    strcpy(scene.sky.image, "milkyway");
    sr_sky *sky = (sr_sky *)&scene; /* must be reset */
    sr_error err = {0};
    CHECK(sr_sky_from_scene(&scene, NULL, &sky, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "sky.image") == 0);
    CHECK(sky == NULL);
}

TEST(image_sky_missing_from_the_sky_dir_names_sky_image)
{
    sr_scene scene = tiny_scene();
    scene.sky.kind = SR_SKY_IMAGE;
    strcpy(scene.sky.image, "no-such-sky-anywhere");
    sr_sky *sky = NULL;
    sr_error err = {0};
    CHECK(sr_sky_from_scene(&scene, "/nonexistent-symray-sky-dir", &sky, &err) != SR_OK);
    CHECK(strcmp(err.field, "sky.image") == 0);
    CHECK(sky == NULL);
}

TEST(image_sky_name_cannot_climb_out_of_the_sky_dir)
{
    sr_scene scene = tiny_scene();
    scene.sky.kind = SR_SKY_IMAGE;
    strcpy(scene.sky.image, "../etc/passwd");
    sr_sky *sky = NULL;
    sr_error err = {0};
    CHECK(sr_sky_from_scene(&scene, "/tmp", &sky, &err) == SR_EINVAL);
    CHECK(strcmp(err.field, "sky.image") == 0);
    CHECK(sky == NULL);
}

int main(void)
{
    RUN(trace_json_of_a_captured_ray_names_every_key_and_has_no_sky);
    RUN(trace_json_gives_the_sky_point_in_degrees_and_the_order_in_half_turns);
    RUN(trace_json_keeps_longitude_below_360_and_colatitude_at_the_pole);
    RUN(trace_json_writes_non_finite_numbers_as_null);
    RUN(trace_json_states_carry_step_s_r_angle_in_degrees_xyz_and_H);
    RUN(trace_json_stays_within_its_declared_bound_at_its_widest);
    RUN(trace_pixel_json_keeps_exactly_n_states_both_ends_included);
    RUN(trace_pixel_json_with_no_states_asked_gives_an_empty_list);
    RUN(trace_pixel_json_refuses_a_pixel_outside_the_image);
    RUN(render_png_of_a_tiny_scene_is_a_png_carrying_the_canonical_scene);
    RUN(render_png_refuses_an_invalid_scene_before_rendering);
    RUN(builtin_skies_need_no_files);
    RUN(image_sky_without_a_sky_dir_names_sky_image);
    RUN(image_sky_missing_from_the_sky_dir_names_sky_image);
    RUN(image_sky_name_cannot_climb_out_of_the_sky_dir);
    return CHECK_EXIT();
}
