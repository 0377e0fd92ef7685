/* fuzz_trace.c — libFuzzer target: an accepted scene JSON traced, as
 * `symray trace` and POST /v1/trace do (sr_trace_pixel_json), so that extreme
 * but valid parameters (tau up to 100, rg 0, observer.r 1e9, any method and
 * frame) reach the integrators, the ray loop and the trace JSON under the
 * sanitizers. The budget is clamped so one input stays in milliseconds:
 * at most 8 x 8 pixels, 1 sample, mode direct, 3000 steps, 30 iterations.
 * Properties: never crash or hit undefined behaviour; the trace is a JSON
 * object whose "status" is a string and whose "order" is null or an integer
 * in [0, max(0, swept / 180 deg) + 1]. (Whether a ray's status is right is
 * the physics tests' business, not this one's.) */
#include <jansson.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_trace(const char *text)
{
    json_error_t je;
    json_t *o = json_loads(text, 0, &je);
    FUZZ_REQUIRE(json_is_object(o), "trace is not a JSON object: %s", je.text);
    FUZZ_REQUIRE(json_is_string(json_object_get(o, "status")), "trace has no status");
    const json_t *order = json_object_get(o, "order"), *swept = json_object_get(o, "swept");
    FUZZ_REQUIRE(order != NULL, "trace has no order");
    if (!json_is_null(order)) {
        FUZZ_REQUIRE(json_is_integer(order) && json_integer_value(order) >= 0, "order is %s",
                     json_is_integer(order) ? "negative" : "not an integer");
        FUZZ_REQUIRE(json_is_number(swept), "an order without a swept angle");
        /* order = max(0, floor(swept / 180 deg)) (trace_json.c) */
        double half_turns = json_number_value(swept) / 180.0;
        FUZZ_REQUIRE((double)json_integer_value(order) <= (half_turns > 0 ? half_turns : 0.0) + 1.0,
                     "order %lld for a swept angle of %g deg", (long long)json_integer_value(order),
                     json_number_value(swept));
    }
    json_decref(o);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    sr_scene s;
    sr_error err = {0};
    sr_scene_defaults(&s);
    if (sr_scene_from_json((const char *)data, size, &s, &err) != SR_OK)
        return 0;
    if (s.camera.width > 8)
        s.camera.width = 8;
    if (s.camera.height > 8)
        s.camera.height = 8;
    s.camera.samples = 1;
    s.mode = SR_MODE_DIRECT;
    if (s.integrator.max_steps > 3000)
        s.integrator.max_steps = 3000;
    if (s.integrator.max_iterations > 30)
        s.integrator.max_iterations = 30;
    FUZZ_REQUIRE(sr_scene_validate(&s, &err) == SR_OK, "a smaller budget made the scene invalid: %s",
                 err.message);
    /* the centre pixel (toward the hole) and a corner (a wide, escaping ray) */
    const int pixels[2][2] = {{s.camera.width / 2, s.camera.height / 2}, {s.camera.width - 1, 0}};
    for (int k = 0; k < 2; k++) {
        char *json = NULL;
        sr_status st = sr_trace_pixel_json(&s, pixels[k][0], pixels[k][1], 3, &json, &err);
        if (st == SR_OK) {
            FUZZ_REQUIRE(json != NULL, "trace OK without JSON");
            check_trace(json);
        } else {
            fuzz_check_error(&err);
        }
        free(json);
    }
    return 0;
}
