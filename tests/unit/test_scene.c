/* test_scene.c — the scene as users write it: defaults, the strict JSON
 * parser, `--set` text, the canonical form, and the parameter table itself.
 * Expected values come from the scene contract (symray.h, symray_io.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "check.h"
#include "params_impl.h"
#include "symray_io.h"

/* Parses doc onto the defaults. */
static sr_status parse(const char *doc, sr_scene *s, sr_error *err)
{
    sr_scene_defaults(s);
    memset(err, 0, sizeof *err);
    return sr_scene_from_json(doc, strlen(doc), s, err);
}

static int contains(const char *haystack, const char *needle)
{
    return strstr(haystack, needle) != NULL;
}

/* Expects doc to fail with SR_EINVAL on field, the message holding each of the words. */
#define CHECK_REJECTS(doc, want_field, ...)                                                                  \
    do {                                                                                                     \
        sr_scene s_;                                                                                         \
        sr_error e_;                                                                                         \
        const char *words_[] = {__VA_ARGS__, NULL};                                                          \
        CHECK(parse(doc, &s_, &e_) == SR_EINVAL);                                                            \
        CHECK(strcmp(e_.field, want_field) == 0);                                                            \
        for (int w_ = 0; words_[w_]; w_++)                                                                   \
            if (!contains(e_.message, words_[w_])) {                                                         \
                fprintf(stderr, "  message \"%s\" lacks \"%s\"\n", e_.message, words_[w_]);                  \
                CHECK(contains(e_.message, words_[w_]));                                                     \
            }                                                                                                \
    } while (0)

/* ------------------------------------------------------------ defaults */

TEST(defaults_are_the_documented_scene)
{
    sr_scene s;
    sr_scene_defaults(&s);
    CHECK(s.rg == 1.0);
    CHECK(s.observer.r == 20.0 && s.observer.theta == 90.0 && s.observer.phi == 0.0);
    CHECK(s.camera.forward_set == 0);
    CHECK(s.camera.up[0] == 0.0 && s.camera.up[1] == 0.0 && s.camera.up[2] == 1.0);
    CHECK(s.camera.fov == 60.0);
    CHECK(s.camera.width == 640 && s.camera.height == 360 && s.camera.samples == 1);
    CHECK(s.sky.kind == SR_SKY_STARS);
    CHECK(isinf(s.sky.radius) && s.sky.radius > 0);
    CHECK(s.sky.image[0] == '\0');
    CHECK(s.integrator.method == sr_method_find("kahanli8-grouped"));
    CHECK(s.integrator.frame == SR_FRAME_PLANAR && s.integrator.step == SR_STEP_HYBRID);
}

TEST(defaults_are_valid)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_validate(&s, &e) == SR_OK);
}

TEST(empty_object_gives_the_defaults)
{
    sr_scene s, d;
    sr_error e;
    sr_scene_defaults(&d);
    CHECK(parse("{}", &s, &e) == SR_OK);
    CHECK(sr_param_scenes_equal(&s, &d));
}

/* ------------------------------------------------------------ parsing */

static const char *full_scene =
    "{\"rg\": 2, \"observer\": {\"r\": 30.5, \"theta\": 80, \"phi\": -45},"
    " \"camera\": {\"forward\": [-1, 0.5, 0], \"up\": [0, 1, 0], \"fov\": 45.25,"
    "  \"width\": 320, \"height\": 200, \"samples\": 3},"
    " \"sky\": {\"kind\": \"image\", \"radius\": 1000, \"image\": \"milky-way_2.png\"},"
    " \"integrator\": {\"method\": \"dopri5\", \"frame\": \"global\", \"tau\": 0.01,"
    "  \"step\": \"fixed\", \"tolerance\": 1e-9, \"iteration_tolerance\": 1e-12,"
    "  \"max_iterations\": 20, \"max_steps\": 5000000}}";

TEST(full_scene_sets_every_field)
{
    sr_scene s;
    sr_error e;
    CHECK(parse(full_scene, &s, &e) == SR_OK);
    CHECK(s.rg == 2.0);
    CHECK(s.observer.r == 30.5 && s.observer.theta == 80.0 && s.observer.phi == -45.0);
    CHECK(s.camera.forward_set == 1);
    CHECK(s.camera.forward[0] == -1.0 && s.camera.forward[1] == 0.5 && s.camera.forward[2] == 0.0);
    CHECK(s.camera.up[0] == 0.0 && s.camera.up[1] == 1.0 && s.camera.up[2] == 0.0);
    CHECK(s.camera.fov == 45.25);
    CHECK(s.camera.width == 320 && s.camera.height == 200 && s.camera.samples == 3);
    CHECK(s.sky.kind == SR_SKY_IMAGE && s.sky.radius == 1000.0);
    CHECK(strcmp(s.sky.image, "milky-way_2.png") == 0);
    CHECK(s.integrator.method == sr_method_find("dopri5"));
    CHECK(s.integrator.frame == SR_FRAME_GLOBAL && s.integrator.step == SR_STEP_FIXED);
    CHECK(s.integrator.tau == 0.01 && s.integrator.tolerance == 1e-9);
    CHECK(s.integrator.iteration_tolerance == 1e-12);
    CHECK(s.integrator.max_iterations == 20 && s.integrator.max_steps == 5000000L);
}

TEST(absent_fields_keep_the_values_already_in_the_scene)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    s.camera.width = 100;
    const char *doc = "{\"camera\": {\"fov\": 30}}";
    CHECK(sr_scene_from_json(doc, strlen(doc), &s, &e) == SR_OK);
    CHECK(s.camera.width == 100 && s.camera.fov == 30.0);
}

TEST(a_rejected_document_leaves_the_scene_unchanged)
{
    sr_scene s, before;
    sr_error e;
    sr_scene_defaults(&s);
    before = s;
    const char *doc = "{\"camera\": {\"fov\": 30, \"width\": 0}}";
    CHECK(sr_scene_from_json(doc, strlen(doc), &s, &e) == SR_EINVAL);
    CHECK(sr_param_scenes_equal(&s, &before));
    doc = "{\"rg\": 50}"; /* fine alone, fails validation: observer.r 20 <= rg */
    CHECK(sr_scene_from_json(doc, strlen(doc), &s, &e) == SR_EINVAL);
    CHECK(s.rg == 1.0);
}

TEST(only_len_bytes_are_read)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    const char *doc = "{\"rg\": 0.5}garbage";
    CHECK(sr_scene_from_json(doc, 11, &s, &e) == SR_OK);
    CHECK(s.rg == 0.5);
}

TEST(malformed_json_gives_line_column_and_byte_offset)
{
    sr_scene s;
    sr_error e;
    /* jansson stops after the offending token: the second comma is byte 10
     * (0-based), so 11 bytes have been read; it is column 9 of line 2 */
    CHECK(parse("{\n\"rg\": 1,,\n}", &s, &e) == SR_EINVAL);
    CHECK(strcmp(e.field, "") == 0);
    CHECK(contains(e.message, "malformed JSON"));
    CHECK(contains(e.message, "line 2"));
    CHECK(contains(e.message, "column 9"));
    CHECK(contains(e.message, "byte offset 11"));
}

TEST(truncated_json_is_malformed)
{
    CHECK_REJECTS("{\"rg\": 1", "", "malformed JSON", "unexpected end of input", "byte offset 8");
}

TEST(trailing_data_is_malformed)
{
    CHECK_REJECTS("{} {}", "", "malformed JSON", "byte offset");
}

TEST(the_document_must_be_an_object)
{
    CHECK_REJECTS("[1, 2]", "", "must be a JSON object", "array");
    CHECK_REJECTS("42", "", "must be a JSON object", "number");
}

TEST(duplicate_key_is_rejected)
{
    CHECK_REJECTS("{\"rg\": 1, \"rg\": 2}", "", "duplicate key", "byte offset");
    CHECK_REJECTS("{\"camera\": {\"fov\": 1, \"fov\": 2}}", "", "duplicate key");
}

TEST(unknown_top_level_field_names_its_path)
{
    CHECK_REJECTS("{\"modes\": \"table\"}", "modes", "unknown field", "modes");
    CHECK_REJECTS("{\"outputs\": {}}", "outputs", "unknown field");
    CHECK_REJECTS("{\"tile\": [0, 0, 1, 1]}", "tile", "unknown field");
    CHECK_REJECTS("{\"crop\": [0, 0, 1, 1]}", "crop", "must be an object"); /* crop is a group */
}

TEST(unknown_nested_field_names_the_dotted_path)
{
    CHECK_REJECTS("{\"camera\": {\"zoom\": 2}}", "camera.zoom", "unknown field \"camera.zoom\"");
    CHECK_REJECTS("{\"integrator\": {\"tau\": 0.1, \"order\": 4}}", "integrator.order", "unknown field");
}

TEST(dotted_keys_are_not_a_shortcut_for_nesting)
{
    CHECK_REJECTS("{\"camera.fov\": 30}", "camera.fov", "unknown field");
}

TEST(a_group_must_be_an_object)
{
    CHECK_REJECTS("{\"camera\": 3}", "camera", "camera must be an object");
    CHECK_REJECTS("{\"sky\": null}", "sky", "sky must be an object");
}

TEST(wrong_type_names_the_field_and_the_type)
{
    CHECK_REJECTS("{\"camera\": {\"fov\": \"wide\"}}", "camera.fov", "camera.fov must be a number", "string");
    CHECK_REJECTS("{\"camera\": {\"width\": true}}", "camera.width", "camera.width must be an integer");
    CHECK_REJECTS("{\"camera\": {\"up\": [0, 0]}}", "camera.up", "array of 3 numbers");
    CHECK_REJECTS("{\"camera\": {\"up\": [0, \"1\", 0]}}", "camera.up", "array of 3 numbers");
    CHECK_REJECTS("{\"sky\": {\"kind\": 3}}", "sky.kind", "sky.kind must be one of");
    CHECK_REJECTS("{\"sky\": {\"image\": 7}}", "sky.image", "must be a string");
}

TEST(null_is_only_allowed_where_the_table_says)
{
    CHECK_REJECTS("{\"camera\": {\"fov\": null}}", "camera.fov", "must be a number", "null");
    CHECK_REJECTS("{\"camera\": {\"up\": null}}", "camera.up", "array of 3 numbers");
}

TEST(out_of_range_names_the_field_and_the_limit)
{
    CHECK_REJECTS("{\"camera\": {\"fov\": 200}}", "camera.fov",
                  "camera.fov must be greater than 0 and at most 179.9 degrees (got 200).");
    CHECK_REJECTS("{\"observer\": {\"theta\": -1}}", "observer.theta", "must be between 0 and 180 degrees", "(got -1).");
    CHECK_REJECTS("{\"camera\": {\"samples\": 17}}", "camera.samples", "must be between 1 and 16 (got 17).");
    CHECK_REJECTS("{\"integrator\": {\"max_steps\": 0}}", "integrator.max_steps", "must be between 1 and 1e+08 steps");
    CHECK_REJECTS("{\"integrator\": {\"tolerance\": 1}}", "integrator.tolerance", "must be between 1e-14 and 0.1");
}

TEST(fov_is_exclusive_at_zero_and_accepts_tiny_angles)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"camera\": {\"fov\": 1e-12}}", &s, &e) == SR_OK);
    CHECK(s.camera.fov == 1e-12);
    CHECK(parse("{\"camera\": {\"fov\": 179.9}}", &s, &e) == SR_OK);
    CHECK_REJECTS("{\"camera\": {\"fov\": 0}}", "camera.fov", "greater than 0 and at most 179.9");
}

TEST(huge_numbers_are_range_errors)
{
    CHECK_REJECTS("{\"camera\": {\"fov\": 1e308}}", "camera.fov", "greater than 0 and at most 179.9", "1e+308");
    CHECK_REJECTS("{\"camera\": {\"width\": 1e308}}", "camera.width", "between 1 and 16384 pixels");
    CHECK_REJECTS("{\"camera\": {\"width\": 9223372036854775807}}", "camera.width", "between 1 and 16384 pixels");
    CHECK_REJECTS("{\"camera\": {\"up\": [0, 0, -1e308]}}", "camera.up", "between -1e+06 and 1e+06 in each component");
    CHECK_REJECTS("{\"sky\": {\"radius\": 1e308}}", "sky.radius",
                  "sky.radius must be greater than 0 and at most 1e+12 (or null for infinity)");
}

TEST(numbers_beyond_double_are_malformed_json)
{
    CHECK_REJECTS("{\"rg\": 1e999}", "", "malformed JSON", "number out of range");
    CHECK_REJECTS("{\"camera\": {\"width\": 99999999999999999999}}", "", "malformed JSON");
}

TEST(integers_must_be_integral)
{
    CHECK_REJECTS("{\"camera\": {\"width\": 3.5}}", "camera.width", "camera.width must be an integer", "3.5");
}

TEST(integral_reals_are_accepted_as_integers)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"integrator\": {\"max_steps\": 2e6}, \"camera\": {\"width\": 64.0}}", &s, &e) == SR_OK);
    CHECK(s.integrator.max_steps == 2000000L && s.camera.width == 64);
}

TEST(observer_must_be_outside_rg)
{
    CHECK_REJECTS("{\"rg\": 20}", "observer.r", "observer.r must be greater than rg");
    CHECK_REJECTS("{\"rg\": 2, \"observer\": {\"r\": 1.5}}", "observer.r",
                  "observer.r must be greater than rg");
}

TEST(flat_space_allows_any_positive_observer_radius)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"rg\": 0, \"observer\": {\"r\": 0.5}}", &s, &e) == SR_OK);
    CHECK_REJECTS("{\"rg\": -1}", "rg", "between 0 and 1e+06");
}

TEST(sky_must_be_outside_the_observer)
{
    CHECK_REJECTS("{\"sky\": {\"radius\": 20}}", "sky.radius", "sky.radius must be greater than observer.r");
    CHECK_REJECTS("{\"sky\": {\"radius\": 5}}", "sky.radius", "greater than observer.r");
}

TEST(null_sky_radius_is_infinity)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"sky\": {\"radius\": 100}}", &s, &e) == SR_OK);
    CHECK(s.sky.radius == 100.0);
    const char *doc = "{\"sky\": {\"radius\": null}}";
    CHECK(sr_scene_from_json(doc, strlen(doc), &s, &e) == SR_OK);
    CHECK(isinf(s.sky.radius) && s.sky.radius > 0);
}

/* Lengths near the hole scale with rg, so must the default step: a tau not
 * given is the method's own step (0.15 rg for the default kahanli8-grouped,
 * 0.04 rg for rk4) whatever order the fields come in; a given one stays. */
TEST(tau_follows_rg_and_the_method_until_given_in_any_order)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"rg\": 0.5, \"observer\": {\"r\": 10}}", &s, &e) == SR_OK);
    CHECK(s.integrator.tau == 0.15 * 0.5 && !s.tau_given);
    CHECK(sr_scene_set(&s, "rg", "0.001", &e) == SR_OK);
    CHECK(s.integrator.tau == 0.15 * 0.001);
    CHECK(sr_scene_set(&s, "integrator.method", "rk4", &e) == SR_OK);
    CHECK(s.integrator.tau == 0.04 * 0.001 && !s.tau_given);
    CHECK(parse("{\"integrator\": {\"method\": \"rk4\"}, \"rg\": 2}", &s, &e) == SR_OK);
    CHECK(s.integrator.tau == 0.04 * 2);
    CHECK(parse("{\"integrator\": {\"tau\": 0.01}, \"rg\": 0.5, \"observer\": {\"r\": 10}}", &s, &e) == SR_OK);
    CHECK(s.integrator.tau == 0.01 && s.tau_given);
    CHECK(sr_scene_set(&s, "rg", "2", &e) == SR_OK);
    CHECK(sr_scene_set(&s, "integrator.method", "rk4", &e) == SR_OK);
    CHECK(s.integrator.tau == 0.01);
    CHECK(parse("{\"rg\": 0}", &s, &e) == SR_OK); /* flat space: no steps, a valid tau */
    CHECK(s.integrator.tau == 0.15);
    CHECK(parse("{\"rg\": 1e6, \"observer\": {\"r\": 1e7}}", &s, &e) == SR_OK);
    CHECK(s.integrator.tau == 0.15 * 1e6 && sr_scene_validate(&s, &e) == SR_OK); /* valid at the largest rg */
    char *text = sr_scene_to_json(&s); /* the canonical scene says the step it used */
    sr_scene t;
    CHECK(text && parse(text, &t, &e) == SR_OK && t.integrator.tau == 0.15 * 1e6 && t.tau_given);
    free(text);
}

TEST(null_forward_looks_at_the_hole)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"camera\": {\"forward\": [0, 1, 0]}}", &s, &e) == SR_OK);
    CHECK(s.camera.forward_set == 1);
    const char *doc = "{\"camera\": {\"forward\": null}}";
    CHECK(sr_scene_from_json(doc, strlen(doc), &s, &e) == SR_OK);
    CHECK(s.camera.forward_set == 0);
}

TEST(zero_vectors_are_rejected)
{
    CHECK_REJECTS("{\"camera\": {\"forward\": [0, 0, 0]}}", "camera.forward", "non-zero");
    CHECK_REJECTS("{\"camera\": {\"up\": [0, 0, 0]}}", "camera.up", "non-zero");
}

TEST(up_parallel_to_forward_is_not_an_error)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"camera\": {\"forward\": [0, 0, 2], \"up\": [0, 0, 1]}}", &s, &e) == SR_OK);
}

TEST(pixel_count_is_capped)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"camera\": {\"width\": 4096, \"height\": 4096}}", &s, &e) == SR_OK);
    CHECK(parse("{\"camera\": {\"width\": 16384, \"height\": 1024}}", &s, &e) == SR_OK);
    CHECK_REJECTS("{\"camera\": {\"width\": 16384, \"height\": 1025}}", "camera.width", "16777216");
}

TEST(image_sky_needs_a_name)
{
    CHECK_REJECTS("{\"sky\": {\"kind\": \"image\"}}", "sky.image", "sky.image must name a stored sky");
}

TEST(sky_image_name_cannot_leave_the_sky_directory)
{
    CHECK_REJECTS("{\"sky\": {\"kind\": \"image\", \"image\": \"../x\"}}", "sky.image", "must match");
    CHECK_REJECTS("{\"sky\": {\"kind\": \"image\", \"image\": \"a/b\"}}", "sky.image", "must match");
    CHECK_REJECTS("{\"sky\": {\"kind\": \"image\", \"image\": \".hidden\"}}", "sky.image", "must match");
    CHECK_REJECTS("{\"sky\": {\"kind\": \"image\", \"image\": \"a..b\"}}", "sky.image", "\"..\"");
    CHECK_REJECTS("{\"sky\": {\"image\": \"sp ace\"}}", "sky.image", "must match");
    CHECK_REJECTS("{\"sky\": {\"kind\": \"image\", \"image\": \"caf\\u00e9\"}}", "sky.image", "must match");
}

TEST(sky_image_name_is_bounded)
{
    char doc[256];
    char name[65];
    memset(name, 'a', 64);
    name[64] = '\0';
    snprintf(doc, sizeof doc, "{\"sky\": {\"kind\": \"image\", \"image\": \"%s\"}}", name);
    CHECK_REJECTS(doc, "sky.image", "between 0 and 63 characters long");
    name[63] = '\0';
    snprintf(doc, sizeof doc, "{\"sky\": {\"kind\": \"image\", \"image\": \"%s\"}}", name);
    sr_scene s;
    sr_error e;
    CHECK(parse(doc, &s, &e) == SR_OK);
    CHECK(strlen(s.sky.image) == 63);
}

TEST(unknown_enum_name_lists_the_valid_ones)
{
    CHECK_REJECTS("{\"sky\": {\"kind\": \"nebula\"}}", "sky.kind", "stars, bsc, four-color, grid, image",
                  "\"nebula\"");
    CHECK_REJECTS("{\"integrator\": {\"frame\": \"polar\"}}", "integrator.frame", "planar, global");
}

TEST(unknown_integrator_lists_every_registry_name)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"integrator\": {\"method\": \"euler\"}}", &s, &e) == SR_EINVAL);
    CHECK(strcmp(e.field, "integrator.method") == 0);
    CHECK(contains(e.message, "\"euler\""));
    CHECK(sr_method_count() > 0);
    for (size_t i = 0; i < sr_method_count(); i++)
        CHECK(contains(e.message, sr_method_at(i)->name));
}

TEST(every_registry_method_is_accepted_by_name)
{
    for (size_t i = 0; i < sr_method_count(); i++) {
        sr_scene s;
        sr_error e;
        char doc[128];
        snprintf(doc, sizeof doc, "{\"integrator\": {\"method\": \"%s\"}}", sr_method_at(i)->name);
        CHECK(parse(doc, &s, &e) == SR_OK);
        CHECK(s.integrator.method == sr_method_at(i));
    }
}

TEST(messages_stay_printable_ascii)
{
    sr_scene s;
    sr_error e;
    CHECK(parse("{\"camera\": {\"\\u00e9\\n\": 1}}", &s, &e) == SR_EINVAL);
    for (const char *c = e.message; *c; c++)
        CHECK(*c >= 0x20 && *c < 0x7f);
    for (const char *c = e.field; *c; c++)
        CHECK(*c >= 0x20 && *c < 0x7f);
    CHECK(parse("{\"sky\": {\"kind\": \"\\u00e9\\u0001\"}}", &s, &e) == SR_EINVAL);
    for (const char *c = e.message; *c; c++)
        CHECK(*c >= 0x20 && *c < 0x7f);
}

TEST(a_long_unknown_key_is_cut_but_still_named)
{
    char doc[400];
    char key[300];
    memset(key, 'k', sizeof key - 1);
    key[sizeof key - 1] = '\0';
    snprintf(doc, sizeof doc, "{\"camera\": {\"%s\": 1}}", key);
    sr_scene s;
    sr_error e;
    CHECK(parse(doc, &s, &e) == SR_EINVAL);
    CHECK(strncmp(e.field, "camera.kkk", 10) == 0);
    CHECK(contains(e.message, "unknown field"));
}

/* ----------------------------------------------------------- sr_scene_set */

TEST(set_parses_a_number)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "camera.fov", "45.5", &e) == SR_OK);
    CHECK(s.camera.fov == 45.5);
    CHECK(sr_scene_set(&s, "observer.phi", " -1e1 ", &e) == SR_OK);
    CHECK(s.observer.phi == -10.0);
    CHECK(sr_scene_set(&s, "camera.width", "1024", &e) == SR_OK);
    CHECK(s.camera.width == 1024);
}

TEST(set_parses_a_vector)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "camera.forward", "-1,0.5, 2", &e) == SR_OK);
    CHECK(s.camera.forward_set == 1);
    CHECK(s.camera.forward[0] == -1.0 && s.camera.forward[1] == 0.5 && s.camera.forward[2] == 2.0);
    CHECK(sr_scene_set(&s, "camera.up", "[1,0,0]", &e) == SR_OK);
    CHECK(s.camera.up[0] == 1.0 && s.camera.up[2] == 0.0);
    CHECK(sr_scene_set(&s, "camera.up", "1,0", &e) == SR_EINVAL);
    CHECK(strcmp(e.field, "camera.up") == 0);
    CHECK(sr_scene_set(&s, "camera.up", "1,0,0,0", &e) == SR_EINVAL);
    CHECK(sr_scene_set(&s, "camera.up", "1,,0", &e) == SR_EINVAL);
}

TEST(set_parses_an_enum)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "sky.kind", "grid", &e) == SR_OK);
    CHECK(s.sky.kind == SR_SKY_GRID);
    CHECK(sr_scene_set(&s, "integrator.method", "rk4", &e) == SR_OK);
    CHECK(s.integrator.method == sr_method_find("rk4"));
    CHECK(sr_scene_set(&s, "integrator.method", "RK4", &e) == SR_EINVAL);
    CHECK(contains(e.message, "yoshida6-grouped"));
}

TEST(set_takes_inf_and_null_for_the_sky_radius)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "sky.radius", "500", &e) == SR_OK && s.sky.radius == 500.0);
    CHECK(sr_scene_set(&s, "sky.radius", "inf", &e) == SR_OK && isinf(s.sky.radius));
    s.sky.radius = 500;
    CHECK(sr_scene_set(&s, "sky.radius", "null", &e) == SR_OK && isinf(s.sky.radius));
    s.sky.radius = 500;
    CHECK(sr_scene_set(&s, "sky.radius", "Infinity", &e) == SR_OK && isinf(s.sky.radius));
    CHECK(sr_scene_set(&s, "sky.radius", "-inf", &e) == SR_EINVAL);
    CHECK(sr_scene_set(&s, "camera.fov", "inf", &e) == SR_EINVAL);
    CHECK(strcmp(e.field, "camera.fov") == 0);
}

TEST(set_takes_null_for_the_forward_vector)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "camera.forward", "1,0,0", &e) == SR_OK && s.camera.forward_set);
    CHECK(sr_scene_set(&s, "camera.forward", "null", &e) == SR_OK && !s.camera.forward_set);
    CHECK(sr_scene_set(&s, "camera.up", "null", &e) == SR_EINVAL);
}

TEST(set_rejects_what_json_cannot_spell)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    const char *bad[] = {"nan", "0x10", "", "1e", "--1", "1.5.2", "12abc", ". ", "1 2"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        CHECK(sr_scene_set(&s, "camera.fov", bad[i], &e) == SR_EINVAL);
        CHECK(contains(e.message, "camera.fov must be a number"));
    }
    CHECK(s.camera.fov == 60.0);
}

TEST(set_rejects_a_non_integral_integer)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "camera.height", "2.5", &e) == SR_EINVAL);
    CHECK(contains(e.message, "camera.height must be an integer"));
    CHECK(s.camera.height == 360);
}

TEST(set_and_json_give_the_same_range_message)
{
    sr_scene s;
    sr_error from_set, from_json;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "camera.fov", "200", &from_set) == SR_EINVAL);
    CHECK(parse("{\"camera\": {\"fov\": 200}}", &s, &from_json) == SR_EINVAL);
    CHECK(strcmp(from_set.message, from_json.message) == 0);
    CHECK(strcmp(from_set.field, from_json.field) == 0);
}

TEST(set_names_an_unknown_path)
{
    sr_scene s;
    sr_error e;
    sr_scene_defaults(&s);
    CHECK(sr_scene_set(&s, "camera.zoom", "2", &e) == SR_EINVAL);
    CHECK(strcmp(e.field, "camera.zoom") == 0 && contains(e.message, "unknown field"));
    CHECK(sr_scene_set(&s, "camera", "2", &e) == SR_EINVAL);
}

/* ------------------------------------------------------ canonical form */

/* A scene away from the defaults in every field, with the sentinel values. */
static void odd_scene(sr_scene *s)
{
    sr_error e;
    CHECK(parse(full_scene, s, &e) == SR_OK);
    s->observer.phi = 0.1; /* not exact in binary */
    s->camera.fov = 1e-12;
    s->integrator.tau = 1.0 / 3.0;
}

TEST(canonical_json_round_trips_to_an_equal_scene)
{
    sr_scene s, t;
    sr_error e;
    odd_scene(&s);
    char *text = sr_scene_to_json(&s);
    CHECK(text != NULL);
    sr_scene_defaults(&t);
    CHECK(sr_scene_from_json(text, strlen(text), &t, &e) == SR_OK);
    CHECK(sr_param_scenes_equal(&s, &t));
    CHECK(t.observer.phi == 0.1 && t.integrator.tau == 1.0 / 3.0 && t.camera.fov == 1e-12);
    free(text);

    sr_scene_defaults(&s); /* null radius and null forward */
    text = sr_scene_to_json(&s);
    sr_scene_defaults(&t);
    t.sky.radius = 50;
    t.camera.forward_set = 1;
    t.camera.forward[0] = 1;
    CHECK(sr_scene_from_json(text, strlen(text), &t, &e) == SR_OK);
    CHECK(sr_param_scenes_equal(&s, &t));
    free(text);
}

TEST(canonical_json_is_stable)
{
    sr_scene a, b;
    sr_error e;
    odd_scene(&a);
    odd_scene(&b);
    char *x = sr_scene_to_json(&a), *y = sr_scene_to_json(&b);
    CHECK(x && y && strcmp(x, y) == 0);
    /* the same scene written in another order and spelling */
    sr_scene c;
    sr_scene_defaults(&c);
    CHECK(parse("{\"camera\": {\"height\": 360.0, \"fov\": 6e1}, \"rg\": 1.0}", &c, &e) == SR_OK);
    sr_scene d;
    sr_scene_defaults(&d);
    char *u = sr_scene_to_json(&c), *v = sr_scene_to_json(&d);
    CHECK(u && v && strcmp(u, v) == 0);
    /* and its text is a fixed point */
    sr_scene_defaults(&c);
    CHECK(sr_scene_from_json(u, strlen(u), &c, &e) == SR_OK);
    char *w = sr_scene_to_json(&c);
    CHECK(w && strcmp(u, w) == 0);
    free(x), free(y), free(u), free(v), free(w);
}

TEST(canonical_json_writes_minus_zero_as_zero)
{
    sr_scene a, b;
    sr_scene_defaults(&a);
    sr_scene_defaults(&b);
    b.observer.phi = -0.0;
    char *x = sr_scene_to_json(&a), *y = sr_scene_to_json(&b);
    CHECK(x && y && strcmp(x, y) == 0);
    free(x), free(y);
}

/* Keys of every object in the document are strictly ascending (jansson
 * keeps the document's order on load). */
static int keys_sorted(json_t *obj)
{
    const char *prev = NULL;
    for (void *it = json_object_iter(obj); it; it = json_object_iter_next(obj, it)) {
        const char *key = json_object_iter_key(it);
        json_t *v = json_object_iter_value(it);
        if (prev && strcmp(prev, key) >= 0)
            return 0;
        if (json_is_object(v) && !keys_sorted(v))
            return 0;
        prev = key;
    }
    return 1;
}

/* Number of leaves: every non-object value. */
static size_t count_leaves(json_t *obj)
{
    size_t n = 0;
    for (void *it = json_object_iter(obj); it; it = json_object_iter_next(obj, it)) {
        json_t *v = json_object_iter_value(it);
        n += json_is_object(v) ? count_leaves(v) : 1;
    }
    return n;
}

TEST(canonical_json_is_compact_sorted_and_complete)
{
    sr_scene s;
    sr_scene_defaults(&s);
    char *text = sr_scene_to_json(&s);
    CHECK(text != NULL);
    CHECK(strchr(text, ' ') == NULL && strchr(text, '\n') == NULL);
    json_t *doc = json_loads(text, 0, NULL);
    CHECK(doc != NULL);
    CHECK(keys_sorted(doc));
    CHECK(count_leaves(doc) == sr_param_count());
    CHECK(json_is_null(json_object_get(json_object_get(doc, "sky"), "radius")));
    CHECK(json_is_null(json_object_get(json_object_get(doc, "camera"), "forward")));
    CHECK(json_integer_value(json_object_get(json_object_get(doc, "camera"), "width")) == 640);
    CHECK(strcmp(json_string_value(json_object_get(json_object_get(doc, "integrator"), "method")),
                 "kahanli8-grouped") == 0);
    json_decref(doc);
    CHECK(strncmp(text, "{\"animation\":{\"fps\":30,\"frames\":120,\"from_rung\":3,\"lossless\":false,", 64) == 0);
    CHECK(strstr(text, ",\"camera\":{\"exposure\":0.0,\"forward\":null,\"fov\":60.0,") != NULL);
    free(text);
}

/* ------------------------------------------------------------- the table */

TEST(every_row_has_a_path_help_and_a_sane_range)
{
    CHECK(sr_param_count() == 46);
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        CHECK(p && p->path && p->path[0] && p->help && strlen(p->help) > 10 && p->unit);
        CHECK(sr_param_find(p->path) == p);
        switch (p->type) {
        case SR_PARAM_NUMBER:
        case SR_PARAM_INT:
        case SR_PARAM_VEC3:
            CHECK(isfinite(p->min) && isfinite(p->max) && p->min < p->max);
            if (p->type == SR_PARAM_INT)
                CHECK(p->min == floor(p->min) && p->max == floor(p->max) && p->max <= 2147483647.0);
            break;
        case SR_PARAM_ENUM:
            CHECK(sr_param_choice_count(p) > 0);
            for (size_t c = 0; c < sr_param_choice_count(p); c++)
                CHECK(sr_param_choice_at(p, c) && sr_param_choice_at(p, c)[0]);
            break;
        case SR_PARAM_STRING: CHECK(p->min == 0 && p->max >= 1 && p->max < 64); break;
        case SR_PARAM_BOOL: break;
        }
    }
    CHECK(sr_param_at(sr_param_count()) == NULL);
    CHECK(sr_param_find("camera") == NULL && sr_param_find(NULL) == NULL);
}

TEST(every_row_has_a_default_inside_its_range)
{
    sr_scene d;
    sr_scene_defaults(&d);
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        char text[128];
        CHECK(sr_param_default_text(p, text, sizeof text) < (int)sizeof text);
        sr_scene s;
        sr_error e;
        sr_scene_defaults(&s);
        if (sr_param_apply_text(p, text, &s, &e) != SR_OK)
            fprintf(stderr, "  default of %s (\"%s\") rejected: %s\n", p->path, text, e.message);
        CHECK(sr_param_apply_text(p, text, &s, &e) == SR_OK);
        CHECK(sr_param_equal(p, &s, &d));
    }
}

TEST(every_row_reads_back_what_it_writes)
{
    sr_scene odd, s;
    odd_scene(&odd);
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        char text[128];
        sr_error e;
        sr_param_get_text(p, &odd, text, sizeof text);
        sr_scene_defaults(&s);
        CHECK(sr_scene_set(&s, p->path, text, &e) == SR_OK);
        CHECK(sr_param_equal(p, &s, &odd));
        json_t *j = sr_param_get_json(p, &odd);
        sr_scene_defaults(&s);
        CHECK(j && sr_param_apply_json(p, j, &s, &e) == SR_OK);
        CHECK(sr_param_equal(p, &s, &odd));
        json_decref(j);
    }
}

TEST(enum_choices_are_the_core_names)
{
    const sr_param *kind = sr_param_find("sky.kind");
    CHECK(sr_param_choice_count(kind) == SR_SKY_KINDS);
    for (int k = SR_SKY_STARS; k < SR_SKY_KINDS; k++)
        CHECK(strcmp(sr_param_choice_at(kind, (size_t)k), sr_sky_kind_name((sr_sky_kind)k)) == 0);
    const sr_param *motion = sr_param_find("observer.motion");
    CHECK(sr_param_choice_count(motion) == SR_MOTION_VELOCITY + 1);
    for (int m = SR_MOTION_STATIC; m <= SR_MOTION_VELOCITY; m++)
        CHECK(strcmp(sr_param_choice_at(motion, (size_t)m), sr_motion_name((sr_motion)m)) == 0);
    const sr_param *frame = sr_param_find("integrator.frame");
    CHECK(sr_param_choice_count(frame) == SR_FRAME_GLOBAL + 1);
    for (int f = SR_FRAME_PLANAR; f <= SR_FRAME_GLOBAL; f++)
        CHECK(strcmp(sr_param_choice_at(frame, (size_t)f), sr_frame_name((sr_frame)f)) == 0);
    const sr_param *step = sr_param_find("integrator.step");
    CHECK(sr_param_choice_count(step) == SR_STEP_HYBRID + 1);
    for (int p = SR_STEP_FIXED; p <= SR_STEP_HYBRID; p++)
        CHECK(strcmp(sr_param_choice_at(step, (size_t)p), sr_step_policy_name((sr_step_policy)p)) == 0);
    const sr_param *method = sr_param_find("integrator.method");
    CHECK(sr_param_choice_count(method) == sr_method_count());
    for (size_t i = 0; i < sr_method_count(); i++)
        CHECK(strcmp(sr_param_choice_at(method, i), sr_method_at(i)->name) == 0);
}

TEST(each_choice_label_belongs_to_one_choice_of_its_row)
{
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        if (!p->labels)
            continue;
        size_t n = 0;
        while (p->labels[n])
            n++;
        CHECK(p->type == SR_PARAM_ENUM && n == sr_param_choice_count(p));
        for (size_t c = 0; c < n; c++)
            CHECK(sr_param_choice_label(p, c) == p->labels[c] && p->labels[c][0]);
    }
    CHECK(strcmp(sr_param_choice_label(sr_param_find("sky.kind"), 1), "Bright Star Catalogue") == 0);
    CHECK(strcmp(sr_param_choice_label(sr_param_find("mode"), 0), "Deflection table") == 0);
    CHECK(sr_param_choice_label(sr_param_find("integrator.method"), 0) == NULL);
    CHECK(sr_param_choice_label(sr_param_find("camera.fov"), 0) == NULL);
}

TEST(range_text_uses_interval_notation)
{
    char buf[64];
    sr_param_range_text(sr_param_find("camera.fov"), buf, sizeof buf);
    CHECK(strcmp(buf, "(0, 179.9]") == 0);
    sr_param_range_text(sr_param_find("camera.width"), buf, sizeof buf);
    CHECK(strcmp(buf, "[1, 16384]") == 0);
}

int main(void)
{
    RUN(defaults_are_the_documented_scene);
    RUN(defaults_are_valid);
    RUN(empty_object_gives_the_defaults);
    RUN(full_scene_sets_every_field);
    RUN(absent_fields_keep_the_values_already_in_the_scene);
    RUN(a_rejected_document_leaves_the_scene_unchanged);
    RUN(only_len_bytes_are_read);
    RUN(malformed_json_gives_line_column_and_byte_offset);
    RUN(truncated_json_is_malformed);
    RUN(trailing_data_is_malformed);
    RUN(the_document_must_be_an_object);
    RUN(duplicate_key_is_rejected);
    RUN(unknown_top_level_field_names_its_path);
    RUN(unknown_nested_field_names_the_dotted_path);
    RUN(dotted_keys_are_not_a_shortcut_for_nesting);
    RUN(a_group_must_be_an_object);
    RUN(wrong_type_names_the_field_and_the_type);
    RUN(null_is_only_allowed_where_the_table_says);
    RUN(out_of_range_names_the_field_and_the_limit);
    RUN(fov_is_exclusive_at_zero_and_accepts_tiny_angles);
    RUN(huge_numbers_are_range_errors);
    RUN(numbers_beyond_double_are_malformed_json);
    RUN(integers_must_be_integral);
    RUN(integral_reals_are_accepted_as_integers);
    RUN(observer_must_be_outside_rg);
    RUN(flat_space_allows_any_positive_observer_radius);
    RUN(sky_must_be_outside_the_observer);
    RUN(null_sky_radius_is_infinity);
    RUN(tau_follows_rg_and_the_method_until_given_in_any_order);
    RUN(null_forward_looks_at_the_hole);
    RUN(zero_vectors_are_rejected);
    RUN(up_parallel_to_forward_is_not_an_error);
    RUN(pixel_count_is_capped);
    RUN(image_sky_needs_a_name);
    RUN(sky_image_name_cannot_leave_the_sky_directory);
    RUN(sky_image_name_is_bounded);
    RUN(unknown_enum_name_lists_the_valid_ones);
    RUN(unknown_integrator_lists_every_registry_name);
    RUN(every_registry_method_is_accepted_by_name);
    RUN(messages_stay_printable_ascii);
    RUN(a_long_unknown_key_is_cut_but_still_named);
    RUN(set_parses_a_number);
    RUN(set_parses_a_vector);
    RUN(set_parses_an_enum);
    RUN(set_takes_inf_and_null_for_the_sky_radius);
    RUN(set_takes_null_for_the_forward_vector);
    RUN(set_rejects_what_json_cannot_spell);
    RUN(set_rejects_a_non_integral_integer);
    RUN(set_and_json_give_the_same_range_message);
    RUN(set_names_an_unknown_path);
    RUN(canonical_json_round_trips_to_an_equal_scene);
    RUN(canonical_json_is_stable);
    RUN(canonical_json_writes_minus_zero_as_zero);
    RUN(canonical_json_is_compact_sorted_and_complete);
    RUN(every_row_has_a_path_help_and_a_sane_range);
    RUN(every_row_has_a_default_inside_its_range);
    RUN(every_row_reads_back_what_it_writes);
    RUN(enum_choices_are_the_core_names);
    RUN(each_choice_label_belongs_to_one_choice_of_its_row);
    RUN(range_text_uses_interval_notation);
    return CHECK_EXIT();
}
