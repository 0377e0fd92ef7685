/* trace.c — trace requests (trace.h). The scene part of the body goes
 * through sr_scene_from_json like any other scene; the trace members are
 * taken out first. A pixel is traced by sr_trace_pixel_json_ctl (the CLI's
 * path), a direction by sr_trace_direction_json_ctl, each under the
 * ticket's cancel flag; the reply is their texts joined, bounded before
 * tracing by sr_trace_json_bound (--max-trace-states, --max-trace-bytes).
 * Must not: read scene fields itself.
 */
#include "trace.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render.h"

static int member_error(srv_problem *pb, const char *field, const char *fmt, const char *got)
{
    return problem_set(pb, PB_WRONG_TYPE, field, fmt, got);
}

static const char *type_name(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER:
    case JSON_REAL: return "a number";
    case JSON_TRUE:
    case JSON_FALSE: return "a boolean";
    case JSON_NULL: return "null";
    }
    return "?";
}

static int take_pixel(const json_t *v, srv_trace_req *tr, srv_problem *pb)
{
    if (!json_is_array(v) || json_array_size(v) != 2)
        return member_error(pb, "pixel", "pixel must be an array of two integers [i, j] (got %s)", type_name(v));
    for (size_t k = 0; k < 2; k++) {
        const json_t *c = json_array_get(v, k);
        json_int_t x = json_is_integer(c) ? json_integer_value(c) : 0;
        if (!json_is_integer(c) || x < 0 || x > 16383)
            return problem_set(pb, PB_OUT_OF_RANGE, "pixel",
                               "pixel must be two integers in [0, 16383] inside the image, i from the left, j from the top");
        tr->pixel[k] = (int)x;
    }
    tr->has_pixel = 1;
    return 0;
}

static int take_direction(const json_t *v, srv_trace_req *tr, srv_problem *pb)
{
    if (!json_is_array(v) || json_array_size(v) != 3)
        return member_error(pb, "direction", "direction must be an array of three numbers [x, y, z] (got %s)",
                            type_name(v));
    double d[3], n2 = 0, scale = 0;
    for (size_t k = 0; k < 3; k++) {
        const json_t *c = json_array_get(v, k);
        if (!json_is_number(c))
            return member_error(pb, "direction", "direction must be an array of three numbers (got %s inside)",
                                type_name(c));
        d[k] = json_number_value(c);
        if (fabs(d[k]) > scale)
            scale = fabs(d[k]);
    }
    if (!(scale > 0) || !isfinite(scale))
        return problem_set(pb, PB_INVALID_VALUE, "direction",
                           "direction must be a finite non-zero vector");
    for (size_t k = 0; k < 3; k++)
        n2 += (d[k] / scale) * (d[k] / scale);
    for (size_t k = 0; k < 3; k++)
        tr->direction[k] = d[k] / scale / sqrt(n2);
    return 0;
}

/* The scene once per method: methods[k] set through sr_scene_set, then validated. */
static int take_methods(const json_t *v, const sr_scene *base, srv_trace_req *tr, srv_problem *pb)
{
    if (!v) {
        tr->scene[0] = *base;
        tr->n = 1;
        return 0;
    }
    if (!json_is_array(v) || json_array_size(v) == 0 || json_array_size(v) > TRACE_MAX_METHODS)
        return problem_set(pb, PB_WRONG_TYPE, "methods",
                           "methods must be an array of 1 to %d integrator names (see GET /v1/integrators)",
                           TRACE_MAX_METHODS);
    for (size_t k = 0; k < json_array_size(v); k++) {
        const json_t *name = json_array_get(v, k);
        char field[32]; /* "methods[k]" */
        snprintf(field, sizeof field, "methods[%zu]", k);
        if (!json_is_string(name))
            return member_error(pb, field, "methods must hold integrator names (got %s)", type_name(name));
        sr_scene s = *base;
        sr_error err = {0};
        if (sr_scene_set(&s, "integrator.method", json_string_value(name), &err) != SR_OK) {
            /* the member names no method: a problem about the member, with the choices of the row */
            problem_set(pb, PB_WRONG_TYPE, field, "%s: %s", field, err.message);
            pb->values_of = "integrator.method";
            return -1;
        }
        sr_status st = sr_scene_validate(&s, &err); /* the method with the scene's frame, say */
        if (st != SR_OK)
            return problem_from_sr(pb, st, &err);
        tr->scene[tr->n++] = s;
    }
    return 0;
}

/* {"results":[ ... ]}: 14 bytes, the results and the commas between them. */
#define RESULTS_FRAME 14

static size_t trace_reply_bound(size_t methods, int states)
{
    return RESULTS_FRAME + methods * (sr_trace_json_bound(states) + 1);
}

int trace_req_from_json(const srv_app *app, const char *body, size_t len, srv_trace_req *tr, srv_problem *pb)
{
    memset(tr, 0, sizeof *tr);
    sr_scene base;
    sr_scene_defaults(&base);
    sr_error err = {0};
    json_error_t je;
    json_t *root = json_loadb(body, len, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
    if (!root) { /* the io layer words malformed JSON (with the byte offset) */
        sr_status st = sr_scene_from_json(body, len, &base, &err);
        if (st == SR_OK)
            sr_fail(&err, SR_ERR_SYNTAX, "", "malformed JSON at byte offset %d: %s", je.position, je.text);
        return problem_from_sr(pb, SR_EINVAL, &err);
    }
    int rc = 0;
    json_t *pixel = NULL, *direction = NULL, *methods = NULL, *states = NULL;
    if (!json_is_object(root)) {
        rc = problem_set(pb, PB_WRONG_TYPE, "", "the request must be a JSON object (a scene plus \"pixel\" or \"direction\")");
    } else {
        pixel = json_incref(json_object_get(root, "pixel"));
        direction = json_incref(json_object_get(root, "direction"));
        methods = json_incref(json_object_get(root, "methods"));
        states = json_incref(json_object_get(root, "states"));
        json_object_del(root, "pixel");
        json_object_del(root, "direction");
        json_object_del(root, "methods");
        json_object_del(root, "states");
        char *scene = json_dumps(root, JSON_COMPACT);
        sr_status st = scene ? sr_scene_from_json(scene, strlen(scene), &base, &err) : SR_ENOMEM;
        free(scene);
        if (st != SR_OK)
            rc = problem_from_sr(pb, st, &err);
    }
    if (rc == 0 && !!pixel == !!direction)
        rc = problem_set(pb, PB_INVALID_VALUE, "pixel",
                         "a trace needs exactly one of \"pixel\": [i, j] or \"direction\": [x, y, z]");
    if (rc == 0)
        rc = pixel ? take_pixel(pixel, tr, pb) : take_direction(direction, tr, pb);
    if (rc == 0 && states) {
        json_int_t n = json_is_integer(states) ? json_integer_value(states) : -1;
        if (n < 0) /* not a count at all: the member's own rule, not the server's limit */
            rc = problem_set(pb, PB_WRONG_TYPE, "states", "states must be a whole number of states, 0 or more (got %s)",
                             json_is_number(states) ? "a negative or fractional number" : type_name(states));
        else if (n > app->cfg.max_trace_states)
            rc = problem_limit(pb, PB_LIMIT_EXCEEDED, "states", "max-trace-states", (double)app->cfg.max_trace_states,
                               "states must be an integer in [0, %ld] (--max-trace-states)", app->cfg.max_trace_states);
        else if (n > 0 && direction)
            rc = problem_set(pb, PB_INVALID_VALUE, "states",
                             "states are recorded for \"pixel\" traces only");
        tr->states = (int)n;
    }
    if (rc == 0)
        rc = take_methods(methods, &base, tr, pb);
    if (rc == 0 && (long)tr->states * (long)tr->n > app->cfg.max_trace_states)
        rc = problem_limit(pb, PB_LIMIT_EXCEEDED, "states", "max-trace-states", (double)app->cfg.max_trace_states,
                           "states x methods = %d x %zu; a trace records at most %ld states in all "
                           "(--max-trace-states)",
                           tr->states, tr->n, app->cfg.max_trace_states);
    if (rc == 0) {
        tr->reply_bound = trace_reply_bound(tr->n, tr->states);
        if (tr->reply_bound > (size_t)app->cfg.max_trace_bytes)
            rc = problem_limit(pb, PB_LIMIT_EXCEEDED, tr->states ? "states" : "methods", "max-trace-bytes",
                               (double)app->cfg.max_trace_bytes,
                               "this trace's reply could take %zu bytes; this server answers at most %ld "
                               "(--max-trace-bytes): fewer states or methods",
                               tr->reply_bound, app->cfg.max_trace_bytes);
    }
    for (size_t k = 0; rc == 0 && k < tr->n; k++)
        if (tr->scene[k].integrator.max_steps > app->cfg.max_steps)
            rc = problem_limit(pb, PB_LIMIT_EXCEEDED, "integrator.max_steps", "max-steps", (double)app->cfg.max_steps,
                               "integrator.max_steps = %ld; this server allows at most %ld (--max-steps)",
                               tr->scene[k].integrator.max_steps, app->cfg.max_steps);
    if (rc == 0) {
        double cost = 0;
        for (size_t k = 0; k < tr->n; k++) { /* a pixel in mode table builds the table (unless states) */
            sr_estimate e;
            sr_estimate_scene(&tr->scene[k], &e);
            cost += tr->has_pixel && tr->states == 0 ? e.steps_per_ray + e.table_steps : e.ray_steps;
        }
        rc = srv_check_cost(app, cost, 1, BUDGET_RENDER, "methods", NULL, pb); /* a trace runs on one thread */
    }
    json_decref(pixel);
    json_decref(direction);
    json_decref(methods);
    json_decref(states);
    json_decref(root);
    return rc;
}

char *trace_run(srv_app *app, const srv_trace_req *tr, srv_ticket *t, srv_problem *pb)
{
    char *out = malloc(RESULTS_FRAME + 1);
    size_t len = 0;
    if (!out) {
        problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
        return NULL;
    }
    len += (size_t)sprintf(out, "{\"results\":[");
    for (size_t k = 0; k < tr->n; k++) {
        sr_error err = {0};
        sr_trace_control ctl = {.tables = app->tables, .max_states = tr->states, .cancel = &t->cancel};
        char *text = NULL;
        sr_status st = tr->has_pixel ? sr_trace_pixel_json_ctl(&tr->scene[k], tr->pixel[0], tr->pixel[1], &ctl, &text, &err)
                                     : sr_trace_direction_json_ctl(&tr->scene[k], tr->direction, &ctl, &text, &err);
        size_t n = text ? strlen(text) : 0, need = len + (k > 0) + n + 2; /* then "]}" */
        char *grown = st == SR_OK ? realloc(out, need + 1) : NULL;
        if (st != SR_OK || !grown || need > tr->reply_bound) {
            free(text);
            free(grown ? grown : out);
            if (st == SR_ECANCELLED)
                srv_cancelled_problem(app, t, "trace", "a larger integrator.tau, fewer methods or states", pb);
            else if (st != SR_OK)
                problem_from_sr(pb, st, &err);
            else if (!grown)
                problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
            else /* sr_trace_json_bound is wrong: never answer past it */
                problem_set(pb, PB_INTERNAL, "", "a trace result passed its bound of %zu bytes", tr->reply_bound);
            return NULL;
        }
        out = grown;
        if (k > 0)
            out[len++] = ',';
        memcpy(out + len, text, n);
        len += n;
        free(text);
        metrics_trace(app->metrics, 1, ctl.steps);
    }
    memcpy(out + len, "]}", 3);
    return out;
}
