/* trace_json.c — one traced ray as the JSON object of `symray trace` and
 * POST /v1/trace (sr_trace_to_json, and with the mode that answered it,
 * sr_trace_to_json_mode). Owns the key names, the degree conversions and the
 * non-finite -> null rule; it traces nothing itself.
 */
#include <jansson.h>
#include <math.h>
#include <stdlib.h>

#include "symray_io.h"

#define DEGREES_PER_RADIAN (180.0 / 3.14159265358979323846)

/* JSON has no NaN or infinity (json_real refuses them): write null. */
static json_t *number_or_null(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *name_or_null(const char *name)
{
    return name ? json_string(name) : json_null();
}

/* Adds key -> value; a NULL value (allocation failure) clears *ok.
 * json_object_set_new consumes value on every path. */
static void put(json_t *obj, const char *key, json_t *value, int *ok)
{
    if (json_object_set_new(obj, key, value) != 0)
        *ok = 0;
}

/* Colatitude in [0, 180] and longitude in [0, 360), degrees, of a unit vector. */
static void sky_angles_deg(const double v[3], double *theta, double *phi)
{
    double z = v[2];
    if (z > 1.0)
        z = 1.0;
    if (z < -1.0)
        z = -1.0;
    *theta = acos(z) * DEGREES_PER_RADIAN;

    double p = atan2(v[1], v[0]) * DEGREES_PER_RADIAN; /* (-180, 180] */
    if (p < 0.0)
        p += 360.0; /* a tiny negative angle can round to exactly 360 */
    if (p >= 360.0)
        p -= 360.0;
    if (p == 0.0)
        p = 0.0; /* never -0 */
    *phi = p;
}

static json_t *sky_object(const sr_ray_result *res)
{
    if (res->status != SR_RAY_ESCAPED)
        return json_null();
    json_t *sky = json_object();
    json_t *direction = json_array();
    if (!sky || !direction) {
        json_decref(sky);
        json_decref(direction);
        return NULL;
    }
    int ok = 1;
    double theta, phi;
    sky_angles_deg(res->sky, &theta, &phi);
    put(sky, "theta", number_or_null(theta), &ok);
    put(sky, "phi", number_or_null(phi), &ok);
    for (int k = 0; k < 3; k++)
        if (json_array_append_new(direction, number_or_null(res->sky[k])) != 0)
            ok = 0;
    put(sky, "direction", direction, &ok);
    if (!ok) {
        json_decref(sky);
        return NULL;
    }
    return sky;
}

/* Largest order written: 2^53, every integer below it exact in a double. A
 * wild step (tau near its limit) can report a finite swept angle whose half
 * turns overflow json_int_t, and that cast would be undefined. */
#define ORDER_MAX 9007199254740992.0

/* order = floor(swept / 180 deg): how many half turns the ray made (never
 * negative: a ray looking straight away sweeps 0, which may read -1e-17). */
static json_t *order_or_null(const sr_ray_result *res)
{
    if (res->status != SR_RAY_ESCAPED || !isfinite(res->swept))
        return json_null();
    double half_turns = floor(res->swept * DEGREES_PER_RADIAN / 180.0);
    if (!(half_turns > 0))
        half_turns = 0;
    return json_integer((json_int_t)(half_turns < ORDER_MAX ? half_turns : ORDER_MAX));
}

static json_t *state_object(const sr_ray_state *st)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    int ok = 1;
    put(o, "step", json_integer(st->step), &ok);
    put(o, "s", number_or_null(st->s), &ok);
    put(o, "r", number_or_null(st->r), &ok);
    put(o, "angle", number_or_null(st->angle * DEGREES_PER_RADIAN), &ok);
    put(o, "x", number_or_null(st->x), &ok);
    put(o, "y", number_or_null(st->y), &ok);
    put(o, "z", number_or_null(st->z), &ok);
    put(o, "H", number_or_null(st->h), &ok);
    if (!ok) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *states_array(const sr_ray_state *states, size_t n_states)
{
    json_t *arr = json_array();
    if (!arr)
        return NULL;
    for (size_t k = 0; k < n_states; k++) {
        if (json_array_append_new(arr, state_object(&states[k])) != 0) {
            json_decref(arr);
            return NULL;
        }
    }
    return arr;
}

static json_t *crossing_object(const sr_disk_crossing *c, int full)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    int ok = 1;
    put(o, "psi", number_or_null(c->psi * DEGREES_PER_RADIAN), &ok);
    put(o, "r", number_or_null(c->r), &ok);
    if (full)
        put(o, "inside", json_boolean(c->inside), &ok);
    put(o, "g", number_or_null(c->g), &ok);
    put(o, "order", json_integer(c->order), &ok);
    if (!ok) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static json_t *crossings_array(const sr_disk_report *d)
{
    if (!d)
        return json_null();
    json_t *arr = json_array();
    for (int k = 0; arr && k < d->n; k++)
        if (json_array_append_new(arr, crossing_object(&d->crossing[k], 1)) != 0) {
            json_decref(arr);
            return NULL;
        }
    return arr;
}

/* [x, y, z], or null on allocation failure. */
static json_t *vector_or_null(const double v[3])
{
    json_t *a = json_array();
    for (int k = 0; a && k < 3; k++)
        if (json_array_append_new(a, number_or_null(v[k])) != 0) {
            json_decref(a);
            return json_null();
        }
    return a ? a : json_null();
}

char *sr_trace_to_json(const sr_integration *in, const sr_ray_result *res,
                       const sr_ray_state *states, size_t n_states)
{
    return sr_trace_to_json_mode(in, res, states, n_states, NULL);
}

char *sr_trace_to_json_mode(const sr_integration *in, const sr_ray_result *res,
                            const sr_ray_state *states, size_t n_states, const sr_trace_mode *mode)
{
    const sr_trace_mode direct = {.mode = SR_MODE_DIRECT, .table_error = NAN, .disk_error = NAN};
    if (!mode)
        mode = &direct;
    const int table = mode->mode == SR_MODE_TABLE;
    json_t *root = json_object();
    if (!root)
        return NULL;
    int ok = 1;
    put(root, "status", name_or_null(sr_ray_status_name(res->status)), &ok);
    put(root, "reason", name_or_null(sr_ray_reason_name(res->reason)), &ok);
    put(root, "reason_text", name_or_null(sr_ray_reason_phrase(res->reason)), &ok);
    put(root, "sky", sky_object(res), &ok);
    put(root, "swept", number_or_null(res->swept * DEGREES_PER_RADIAN), &ok);
    put(root, "order", order_or_null(res), &ok);
    put(root, "method", name_or_null(in && in->method ? in->method->name : NULL), &ok);
    put(root, "frame", name_or_null(in ? sr_frame_name(in->frame) : NULL), &ok);
    put(root, "step", name_or_null(in ? sr_step_policy_name(in->step) : NULL), &ok);
    put(root, "tau", in ? number_or_null(in->tau) : json_null(), &ok);
    put(root, "direction", mode->has_direction ? vector_or_null(mode->direction) : json_null(), &ok);
    put(root, "static_direction", mode->has_direction ? vector_or_null(mode->static_direction) : json_null(), &ok);
    put(root, "doppler", mode->has_direction ? number_or_null(mode->doppler) : json_null(), &ok);
    put(root, "b", number_or_null(res->b), &ok);
    put(root, "delta", number_or_null(res->delta), &ok);
    put(root, "steps", json_integer(res->steps), &ok);
    put(root, "evaluations", json_integer(res->evaluations), &ok);
    put(root, "iterations", json_integer(res->iterations), &ok);
    put(root, "rejected", json_integer(res->rejected), &ok);
    put(root, "h_max", number_or_null(res->h_max), &ok);
    put(root, "h_final", number_or_null(res->h_final), &ok);
    put(root, "r_min", number_or_null(res->r_min), &ok);
    put(root, "error_estimate", number_or_null(res->error_estimate), &ok);
    put(root, "states", states_array(states, states ? n_states : 0), &ok);
    put(root, "mode", json_string(sr_mode_name(mode->mode)), &ok);
    put(root, "mode_reason", name_or_null(mode->mode_reason), &ok);
    put(root, "table_error", table ? number_or_null(mode->table_error) : json_null(), &ok);
    put(root, "table_nodes", table ? json_integer(mode->table_nodes) : json_null(), &ok);
    put(root, "disk_error", table && mode->disk ? number_or_null(mode->disk_error) : json_null(), &ok);
    put(root, "crossings", crossings_array(mode->disk), &ok);
    put(root, "disk_hit",
        mode->disk && mode->disk->hit >= 0 ? crossing_object(&mode->disk->crossing[mode->disk->hit], 0) : json_null(),
        &ok);

    char *text = ok ? json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(17)) : NULL;
    json_decref(root);
    return text;
}

/* A state is at most 48 bytes of keys and punctuation, a step of at most 20
 * characters, seven numbers of at most 24 ("-2.2250738585072014e-308") and
 * the comma before the next: 237 <= SR_TRACE_JSON_STATE_MAX. */
size_t sr_trace_json_bound(long n_states)
{
    return SR_TRACE_JSON_FIXED_MAX + (size_t)(n_states > 0 ? n_states : 0) * SR_TRACE_JSON_STATE_MAX;
}
