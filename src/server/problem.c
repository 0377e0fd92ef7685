/* problem.c — the table of problem kinds (status, slug, title), the one
 * mapping from a library error's kind to a problem, and the RFC 9457 JSON,
 * with the allowed range or values read from the io layer's parameter
 * table. Must not: include microhttpd.h, decide how a problem is sent, or
 * read an error message's text to classify it.
 */
#include "problem.h"

#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "symray_io.h"
#include "util.h"

/* THE table: a kind's status, type slug and title, each said once. */
static const srv_problem_type TYPES[PB_KINDS] = {
    [PB_MALFORMED_JSON] = {400, "malformed-json", "Malformed JSON"},
    [PB_MALFORMED_QUERY] = {400, "malformed-query", "Malformed query"},
    [PB_MALFORMED_REQUEST] = {400, "malformed-request", "Malformed request"},
    [PB_UNKNOWN_FIELD] = {422, "unknown-field", "Unknown field"},
    [PB_WRONG_TYPE] = {422, "wrong-type", "Wrong type or value"},
    [PB_OUT_OF_RANGE] = {422, "out-of-range", "Value out of range"},
    [PB_INVALID_SCENE] = {422, "invalid-scene", "Invalid scene"},
    [PB_INVALID_VALUE] = {422, "invalid-value", "Invalid value"},
    [PB_UNKNOWN_SKY] = {422, "unknown-sky", "Unknown sky"},
    [PB_LIMIT_EXCEEDED] = {422, "limit-exceeded", "Request exceeds a server limit"},
    [PB_INVALID_SKY_NAME] = {422, "invalid-sky-name", "Invalid sky name"},
    [PB_NOT_PNG] = {422, "not-png", "Not a PNG"},
    [PB_INVALID_PNG] = {422, "invalid-png", "Invalid sky image"},
    [PB_UNAUTHORIZED] = {401, "unauthorized", "A valid credential is needed"},
    [PB_FORBIDDEN] = {403, "forbidden", "Not offered by this server"},
    [PB_BODY_TOO_SLOW] = {408, "body-too-slow", "Request body too slow"},
    [PB_BODY_TOO_LARGE] = {413, "body-too-large", "Request body too large"},
    [PB_UNSUPPORTED_MEDIA_TYPE] = {415, "unsupported-media-type", "Unsupported media type"},
    [PB_NOT_FOUND] = {404, "not-found", "Not found"},
    [PB_METHOD_NOT_ALLOWED] = {405, "method-not-allowed", "Method not allowed"},
    [PB_URI_TOO_LONG] = {414, "uri-too-long", "Request line too long"},
    [PB_HEADERS_TOO_LARGE] = {431, "headers-too-large", "Request headers too large"},
    [PB_HTTP_VERSION] = {505, "http-version-not-supported", "HTTP version not supported"},
    [PB_NOT_READY] = {409, "not-ready", "Not finished"},
    [PB_CANCELLED] = {409, "cancelled", "Cancelled"},
    [PB_TOO_MANY_REQUESTS] = {429, "too-many-requests", "Too many concurrent requests from this client", 1},
    [PB_BUSY] = {503, "busy", "Server busy", 1},
    [PB_DRAINING] = {503, "draining", "Shutting down", 5},
    [PB_OUT_OF_MEMORY] = {503, "out-of-memory", "Server out of memory", 1},
    [PB_DEADLINE] = {504, "deadline", "The render took longer than the deadline"},
    [PB_STORAGE_FULL] = {507, "storage-full", "Sky storage is full"},
    [PB_IO_ERROR] = {500, "io-error", "Server I/O error"},
    [PB_INTERNAL] = {500, "internal-error", "Internal server error"},
    [PB_CLIENT_GONE] = {0, "client-gone", "Client disconnected"},
};

const srv_problem_type *problem_type(srv_problem_kind kind)
{
    return &TYPES[(unsigned)kind < PB_KINDS ? kind : PB_INTERNAL];
}

static void fill(srv_problem *p, srv_problem_kind kind, const char *field)
{
    const srv_problem_type *t = problem_type(kind);
    memset(p, 0, sizeof *p);
    p->kind = (unsigned)kind < PB_KINDS ? kind : PB_INTERNAL;
    p->status = t->status;
    p->slug = t->slug;
    p->title = t->title;
    snprintf(p->field, sizeof p->field, "%s", field ? field : "");
    p->retry_after = t->retry_after;
}

/* Every detail is a sentence: ends with a full stop (the library's
 * messages already do, error.c; the service's own get theirs here). */
static void end_sentence(char *detail, size_t cap)
{
    size_t n = strlen(detail);
    if (n > 0 && n + 1 < cap && !strchr(".?!", detail[n - 1])) {
        detail[n] = '.';
        detail[n + 1] = '\0';
    }
}

int problem_set(srv_problem *p, srv_problem_kind kind, const char *field, const char *fmt, ...)
{
    fill(p, kind, field);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->detail, sizeof p->detail, fmt, ap);
    va_end(ap);
    end_sentence(p->detail, sizeof p->detail);
    return -1;
}

int problem_limit(srv_problem *p, srv_problem_kind kind, const char *field, const char *limit, double value,
                  const char *fmt, ...)
{
    fill(p, kind, field);
    p->limit = limit;
    p->limit_value = value;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->detail, sizeof p->detail, fmt, ap);
    va_end(ap);
    end_sentence(p->detail, sizeof p->detail);
    return -1;
}

/* A library error's kind as the service answers it: the one switch. */
static srv_problem_kind kind_of(sr_error_kind k)
{
    switch (k) {
    case SR_ERR_SYNTAX: return PB_MALFORMED_JSON;
    case SR_ERR_UNKNOWN_FIELD: return PB_UNKNOWN_FIELD;
    case SR_ERR_TYPE: return PB_WRONG_TYPE;
    case SR_ERR_RANGE: return PB_OUT_OF_RANGE;
    case SR_ERR_RULE: return PB_INVALID_SCENE;
    case SR_ERR_NOT_FOUND: return PB_UNKNOWN_SKY; /* the one thing a scene names by name is a stored sky */
    case SR_ERR_LIMIT: return PB_LIMIT_EXCEEDED;
    case SR_ERR_MEMORY: return PB_OUT_OF_MEMORY;
    case SR_ERR_CANCELLED: return PB_CANCELLED;
    case SR_ERR_FORMAT: /* only the server's own files reach here (uploads are checked first) */
    case SR_ERR_IO: return PB_IO_ERROR;
    case SR_ERR_NONE:
    case SR_ERR_INTERNAL: break;
    }
    return PB_INTERNAL;
}

/* Fields whose rule the server states in its own words, whatever rule the
 * library broke on them: sky.image names a stored sky, which only the
 * server can list. */
static const struct {
    const char *field;
    const char *allowed;
} SERVER_RULES[] = {{"sky.image", SRV_SKY_IMAGE_RULE}};

int problem_from_sr(srv_problem *p, sr_status st, const sr_error *err)
{
    sr_error_kind k = err->kind != SR_ERR_NONE ? err->kind
                      : st == SR_ENOMEM       ? SR_ERR_MEMORY
                      : st == SR_EIO          ? SR_ERR_IO
                      : st == SR_ECANCELLED   ? SR_ERR_CANCELLED
                                              : SR_ERR_INTERNAL;
    const srv_problem_kind kind = kind_of(k);
    problem_set(p, kind, kind == PB_MALFORMED_JSON ? "" : err->field, "%s",
                err->message[0] ? err->message : sr_status_name(st));
    snprintf(p->allowed, sizeof p->allowed, "%s", err->rule);
    if (k == SR_ERR_RANGE || k == SR_ERR_RULE || k == SR_ERR_NOT_FOUND)
        for (size_t i = 0; i < sizeof SERVER_RULES / sizeof SERVER_RULES[0]; i++)
            if (strcmp(p->field, SERVER_RULES[i].field) == 0)
                snprintf(p->allowed, sizeof p->allowed, "%s", SERVER_RULES[i].allowed);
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
        json_object_set_new(
            o, "limit", json_pack("{s:s, s:o}", "name", p->limit, "value", srv_json_number(p->limit_value)));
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
