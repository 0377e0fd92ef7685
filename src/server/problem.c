/* problem.c — building problems (problem.h) and writing them as RFC 9457
 * JSON, with the allowed range or values read from the io layer's parameter
 * table. Must not: include microhttpd.h or decide how a problem is sent.
 */
#include "problem.h"

#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "params_impl.h"
#include "util.h"

static void fill(srv_problem *p, int status, const char *slug, const char *title, const char *field)
{
    memset(p, 0, sizeof *p);
    p->status = status;
    p->slug = slug;
    p->title = title;
    snprintf(p->field, sizeof p->field, "%s", field ? field : "");
}

int problem_set(srv_problem *p, int status, const char *slug, const char *title, const char *field,
                const char *fmt, ...)
{
    fill(p, status, slug, title, field);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->detail, sizeof p->detail, fmt, ap);
    va_end(ap);
    return -1;
}

int problem_limit(srv_problem *p, int status, const char *field, const char *limit, double value,
                  const char *fmt, ...)
{
    fill(p, status, "limit-exceeded", "Request exceeds a server limit", field);
    p->limit = limit;
    p->limit_value = value;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->detail, sizeof p->detail, fmt, ap);
    va_end(ap);
    return -1;
}

/* The rule a scene error broke, when it is not the field's own range: the
 * message up to " (got" or ";" ("camera.width x camera.height must be at
 * most 16777216 pixels"). sky.image has one rule for its format, a missing
 * and an unknown name. */
static void rule_broken(srv_problem *p, const char *msg)
{
    const sr_param *prm = sr_param_find(p->field);
    if (!prm)
        return;
    if (strcmp(p->field, "sky.image") == 0) {
        snprintf(p->allowed, sizeof p->allowed, "%s", SRV_SKY_IMAGE_RULE);
        return;
    }
    char range[512];
    sr_param_range_text(prm, range, sizeof range);
    if (strstr(msg, range))
        return; /* the row's own range: problem_json gives it */
    size_t n = strcspn(msg, ";");
    const char *got = strstr(msg, " (got");
    if (got && (size_t)(got - msg) < n)
        n = (size_t)(got - msg);
    snprintf(p->allowed, sizeof p->allowed, "%.*s", (int)n, msg);
}

int problem_from_sr(srv_problem *p, sr_status st, const sr_error *err)
{
    const char *msg = err->message[0] ? err->message : sr_status_name(st);
    switch (st) {
    case SR_ENOMEM:
        problem_set(p, 503, "out-of-memory", "Server out of memory", err->field, "%s", msg);
        p->retry_after = 1;
        return -1;
    case SR_EIO: return problem_set(p, 500, "io-error", "Server I/O error", err->field, "%s", msg);
    case SR_ECANCELLED:
        return problem_set(p, 503, "cancelled", "Render cancelled", err->field, "%s", msg);
    case SR_OK:
    case SR_EINVAL: break;
    }
    if (strncmp(msg, "malformed JSON", 14) == 0)
        return problem_set(p, 400, "malformed-json", "Malformed JSON", "", "%s", msg);
    if (strncmp(msg, "unknown field", 13) == 0)
        return problem_set(p, 422, "unknown-field", "Unknown field", err->field, "%s", msg);
    if (strstr(msg, " must be in ") || strstr(msg, " components must be in ") ||
        strstr(msg, " must be at most "))
        problem_set(p, 422, "out-of-range", "Value out of range", err->field, "%s", msg);
    else if (strstr(msg, " must be ") && strstr(msg, "(got "))
        return problem_set(p, 422, "wrong-type", "Wrong type or value", err->field, "%s", msg);
    else
        problem_set(p, 422, "invalid-scene", "Invalid scene", err->field, "%s", msg);
    rule_broken(p, msg);
    return -1;
}

/* "/camera/fov" for "camera.fov", "/methods/1" for "methods[1]" (RFC 6901;
 * our paths hold no '~' or '/'). */
static void pointer_of(const char *dotted, char *out, size_t cap)
{
    size_t o = 0;
    if (cap == 0)
        return;
    if (*dotted && o + 1 < cap)
        out[o++] = '/';
    for (const char *c = dotted; *c && o + 1 < cap; c++)
        if (*c != ']')
            out[o++] = *c == '.' || *c == '[' ? '/' : *c;
    out[o] = '\0';
}

static void add_allowed(json_t *o, const sr_param *prm)
{
    char range[512];
    sr_param_range_text(prm, range, sizeof range);
    json_object_set_new(o, "allowed", json_string(range));
    if (prm->type == SR_PARAM_NUMBER || prm->type == SR_PARAM_INT || prm->type == SR_PARAM_VEC3) {
        json_object_set_new(o, "minimum", srv_json_number(prm->min));
        json_object_set_new(o, "maximum", srv_json_number(prm->max));
        if (prm->min_exclusive)
            json_object_set_new(o, "exclusive_minimum", json_true());
    } else if (prm->type == SR_PARAM_ENUM) {
        json_t *values = json_array();
        for (size_t i = 0; i < sr_param_choice_count(prm); i++)
            json_array_append_new(values, json_string(sr_param_choice_at(prm, i)));
        json_object_set_new(o, "allowed_values", values);
    } else if (prm->type == SR_PARAM_STRING) {
        json_object_set_new(o, "max_length", json_integer((json_int_t)prm->max));
    }
    if (prm->nullable)
        json_object_set_new(o, "nullable", json_true());
}

/* json_string refuses invalid UTF-8: messages quote user text as ASCII, but be safe. */
static json_t *text_json(const char *s)
{
    json_t *j = json_string(s);
    if (j)
        return j;
    char safe[512];
    size_t i = 0;
    for (; s[i] && i + 1 < sizeof safe; i++)
        safe[i] = ((unsigned char)s[i] < 0x80) ? s[i] : '?';
    safe[i] = '\0';
    return json_string(safe);
}

char *problem_json(const srv_problem *p, const char *instance)
{
    json_t *o = json_object();
    if (!o)
        return NULL;
    char type[128], pointer[80];
    snprintf(type, sizeof type, "%s%s", SRV_PROBLEM_TYPE_PREFIX, p->slug ? p->slug : "about-blank");
    json_object_set_new(o, "type", json_string(type));
    json_object_set_new(o, "title", text_json(p->title ? p->title : "Error"));
    json_object_set_new(o, "status", json_integer(p->status));
    json_object_set_new(o, "detail", text_json(p->detail));
    if (p->field[0]) {
        json_object_set_new(o, "field", text_json(p->field));
        pointer_of(p->field, pointer, sizeof pointer);
        json_object_set_new(o, "pointer", text_json(pointer));
        const sr_param *prm = sr_param_find(p->values_of ? p->values_of : p->field);
        if (p->allowed[0])
            json_object_set_new(o, "allowed", text_json(p->allowed));
        else if (prm && !p->limit)
            add_allowed(o, prm);
    }
    if (p->limit) {
        json_object_set_new(o, "limit", json_pack("{s:s, s:o}", "name", p->limit, "value",
                                                  srv_json_number(p->limit_value)));
        json_object_set_new(o, "maximum", srv_json_number(p->limit_value));
    }
    if (p->accept)
        json_object_set_new(o, "accept", json_string(p->accept));
    if (p->retry_after > 0)
        json_object_set_new(o, "retry_after", json_integer(p->retry_after));
    if (instance)
        json_object_set_new(o, "instance", text_json(instance));
    char *text = json_dumps(o, JSON_COMPACT | JSON_ENSURE_ASCII | JSON_REAL_PRECISION(15));
    json_decref(o);
    return text;
}
