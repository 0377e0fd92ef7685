/* openapi.c — the OpenAPI 3.1 document (openapi.h). Walks the tables; holds
 * no field names, ranges or defaults of its own. Must not: be built per
 * request (it is made once and served as bytes).
 */
#include "openapi.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "symray_io.h"
#include "routes.h"
#include "util.h"

static json_t *type_of(const char *type, int nullable)
{
    return nullable ? json_pack("[s, s]", type, "null") : json_string(type);
}

/* The JSON Schema of one parameter-table row. */
static json_t *param_schema(const sr_param *p, const sr_scene *defaults, int in_query)
{
    json_t *s = json_object();
    char desc[2048]; /* the longest help (output's) whole, with its unit and query notes */
    snprintf(desc, sizeof desc, "%s%s%s%s", p->help ? p->help : "", p->unit && p->unit[0] ? " Unit: " : "",
             p->unit && p->unit[0] ? p->unit : "", p->unit && p->unit[0] ? "." : "");
    switch (p->type) {
    case SR_PARAM_NUMBER:
    case SR_PARAM_INT:
        json_object_set_new(s, "type", type_of(p->type == SR_PARAM_INT ? "integer" : "number", p->nullable));
        json_object_set_new(s, p->min_exclusive ? "exclusiveMinimum" : "minimum", srv_json_number(p->min));
        json_object_set_new(s, "maximum", srv_json_number(p->max));
        break;
    case SR_PARAM_VEC3:
        json_object_set_new(s, "type", type_of("array", p->nullable));
        json_object_set_new(s, "items", json_pack("{s:s, s:o, s:o}", "type", "number", "minimum",
                                                  srv_json_number(p->min), "maximum", srv_json_number(p->max)));
        json_object_set_new(s, "minItems", json_integer(3));
        json_object_set_new(s, "maxItems", json_integer(3));
        break;
    case SR_PARAM_ENUM: {
        json_t *values = json_array();
        for (size_t i = 0; i < sr_param_choice_count(p); i++)
            json_array_append_new(values, json_string(sr_param_choice_at(p, i)));
        json_object_set_new(s, "type", json_string("string"));
        json_object_set_new(s, "enum", values);
        if (p->labels) { /* a person's name for each choice: {"bsc": "Bright Star Catalogue", ...} */
            json_t *labels = json_object();
            for (size_t i = 0; i < sr_param_choice_count(p); i++)
                json_object_set_new(labels, sr_param_choice_at(p, i), json_string(sr_param_choice_label(p, i)));
            json_object_set_new(s, "x-symray-labels", labels);
        }
        break;
    }
    case SR_PARAM_BOOL: json_object_set_new(s, "type", json_string("boolean")); break;
    case SR_PARAM_STRING:
        json_object_set_new(s, "type", json_string("string"));
        json_object_set_new(s, "maxLength", srv_json_number(p->max));
        if (p->pattern) { /* empty, or a value matching the row's pattern */
            char either[256];
            snprintf(either, sizeof either, "^$|%s", p->pattern);
            json_object_set_new(s, "pattern", json_string(either));
        }
        break;
    }
    if (p->follows) { /* the rule a default follows, as data: value = per_unit x the field (when_zero at 0, at most maximum) */
        json_t *rule = json_pack("{s:s, s:f, s:f, s:o}", "field", p->follows, "per_unit", sr_param_follow_value(p, 1.0),
                                 "when_zero", sr_param_follow_value(p, 0.0), "maximum", srv_json_number(p->max));
        if (rule && p->per_unit_from) /* per_unit and when_zero are then the default choice's */
            json_object_set_new(rule, "per_unit_from",
                                json_pack("{s:s, s:s}", "field", p->per_unit_from, "key", SR_INTEGRATOR_TAU_KEY));
        json_object_set_new(s, "x-symray-follows", rule);
    }
    if (in_query) {
        char text[512];
        sr_param_get_text(p, defaults, text, sizeof text);
        json_object_set_new(s, "default", json_string(text));
        if (p->nullable && p->type == SR_PARAM_NUMBER)
            strncat(desc, " In a query: a number, or inf (or null) for infinity.", sizeof desc - strlen(desc) - 1);
        if (p->type == SR_PARAM_VEC3)
            strncat(desc, " In a query: x,y,z.", sizeof desc - strlen(desc) - 1);
    } else {
        json_t *def = sr_param_get_json(p, defaults);
        if (def)
            json_object_set_new(s, "default", def);
    }
    json_object_set_new(s, "description", json_string(desc));
    return s;
}

/* {"type": "object", "additionalProperties": false, "properties": {...}} nested by dotted path. */
static json_t *scene_schema(const sr_scene *defaults)
{
    json_t *root = json_pack("{s:s, s:b, s:{}}", "type", "object", "additionalProperties", 0, "properties");
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        json_t *obj = root;
        const char *seg = p->path, *dot;
        while ((dot = strchr(seg, '.')) != NULL) {
            char name[64];
            size_t n = (size_t)(dot - seg) < sizeof name - 1 ? (size_t)(dot - seg) : sizeof name - 1;
            memcpy(name, seg, n);
            name[n] = '\0';
            json_t *props = json_object_get(obj, "properties");
            json_t *child = json_object_get(props, name);
            if (!child) {
                child = json_pack("{s:s, s:b, s:{}}", "type", "object", "additionalProperties", 0, "properties");
                json_object_set_new(props, name, child);
            }
            obj = child;
            seg = dot + 1;
        }
        json_object_set_new(json_object_get(obj, "properties"), seg, param_schema(p, defaults, 0));
    }
    return root;
}

static json_t *query_parameters(const sr_scene *defaults, int film)
{
    json_t *list = json_array();
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        if (!film && sr_param_is_film(p))
            continue; /* a still takes none */
        json_t *schema = param_schema(p, defaults, 1);
        json_t *desc = json_incref(json_object_get(schema, "description"));
        json_object_del(schema, "description");
        json_t *q = json_pack("{s:s, s:s, s:b, s:o, s:o}", "name", p->path, "in", "query", "required", 0,
                              "schema", schema, "description", desc);
        if (p->type == SR_PARAM_VEC3) {
            json_object_set_new(q, "style", json_string("form"));
            json_object_set_new(q, "explode", json_false());
        }
        json_array_append_new(list, q);
    }
    return list;
}

static json_t *trace_schema(const sr_scene *defaults)
{
    json_t *s = scene_schema(defaults);
    json_t *props = json_object_get(s, "properties");
    json_object_set_new(props, "pixel", json_pack("{s:s, s:{s:s, s:i}, s:i, s:i, s:s}", "type", "array", "items",
                                                  "type", "integer", "minimum", 0, "minItems", 2, "maxItems", 2,
                                                  "description", "[i, j]: the pixel centre, i = 0 left, j = 0 top"));
    json_object_set_new(props, "direction",
                        json_pack("{s:s, s:{s:s}, s:i, s:i, s:s}", "type", "array", "items", "type", "number",
                                  "minItems", 3, "maxItems", 3, "description",
                                  "[x, y, z]: a direction of the observer's frame in the hole's Cartesian axes "
                                  "(any length); instead of pixel"));
    json_t *method = param_schema(sr_param_find("integrator.method"), defaults, 0);
    json_object_del(method, "default");
    json_object_del(method, "description");
    json_object_set_new(props, "methods",
                        json_pack("{s:s, s:o, s:i, s:i, s:s}", "type", "array", "items", method, "minItems", 1,
                                  "maxItems", 32, "description",
                                  "integrators to trace with, one result each (default: integrator.method)"));
    json_object_set_new(props, "states", json_pack("{s:s, s:i, s:i, s:s}", "type", "integer", "minimum", 0, "default", 0,
                                                   "description", "record at most this many states per ray (pixel only)"));
    return s;
}

/* "urn:symray:problem:<slug>. The slugs: malformed-json (400), ...": from
 * problem.c's table of kinds, so the document lists every type there is. */
static json_t *problem_types_text(void)
{
    char text[2048];
    size_t n = (size_t)snprintf(text, sizeof text, "%s<slug>. The slugs (status):", SRV_PROBLEM_TYPE_PREFIX);
    for (int k = 0; k < PB_KINDS && n < sizeof text; k++) {
        const srv_problem_type *t = problem_type((srv_problem_kind)k);
        if (t->status > 0)
            n += (size_t)snprintf(text + n, sizeof text - n, "%s %s (%d)", k ? "," : "", t->slug, t->status);
    }
    if (n < sizeof text)
        snprintf(text + n, sizeof text - n, ". limit-exceeded, deadline, busy and too-many-requests name the "
                                            "setting in limit {name, value}.");
    return json_string(text);
}

/* The same table as data: [{"type", "status", "title"}] of every kind a
 * reply can carry (components.x-problem-types), and the types as the enum
 * of Problem.type. */
static json_t *problem_types(int urns_only)
{
    json_t *list = json_array();
    for (int k = 0; list && k < PB_KINDS; k++) {
        const srv_problem_type *t = problem_type((srv_problem_kind)k);
        if (t->status <= 0)
            continue;
        char urn[96];
        snprintf(urn, sizeof urn, "%s%s", SRV_PROBLEM_TYPE_PREFIX, t->slug);
        json_array_append_new(list, urns_only ? json_string(urn)
                                              : json_pack("{s:s, s:i, s:s}", "type", urn, "status", t->status,
                                                          "title", t->title));
    }
    return list;
}

static json_t *problem_schema(void)
{
    json_t *schema = json_pack("{s:s, s:[s, s, s, s], s:{s:{s:s, s:o}, s:{s:s}, s:{s:s}, s:{s:s}, s:{s:s, s:s}, s:{s:s}, "
                     "s:{s:s}, s:{s:s}, s:{s:s}}}",
                     "type", "object", "required", "type", "title", "status", "detail", "properties", "type", "type",
                     "string", "description", problem_types_text(), "title", "type", "string", "status", "type", "integer",
                     "detail", "type", "string",
                     "field", "type", "string", "description", "dotted path of the offending field", "pointer",
                     "type", "string", "allowed", "type", "string", "allowed_values", "type", "array", "limit",
                     "type", "object");
    json_t *type = schema ? json_object_get(json_object_get(schema, "properties"), "type") : NULL;
    if (type)
        json_object_set_new(type, "enum", problem_types(1));
    return schema;
}

static json_t *limits(const srv_app *app)
{
    json_t *list = json_array();
    for (size_t i = 0; i < srv_setting_count(); i++) {
        const srv_setting *s = srv_setting_at(i);
        const char *type = s->type == SET_INT ? "integer" : s->type == SET_TEXT ? "string" : "number";
        json_t *o = json_pack("{s:s, s:s, s:s}", "name", s->name, "type", type, "help", s->help);
        if (s->type != SET_TEXT) {
            json_object_set_new(o, "minimum", srv_json_number(s->min));
            json_object_set_new(o, "maximum", srv_json_number(s->max));
            json_object_set_new(o, "default", srv_json_number(s->def));
            json_object_set_new(o, "value", srv_json_number(srv_setting_number(s, &app->cfg)));
            if (s->type == SET_SECONDS)
                json_object_set_new(o, "unit", json_string("s"));
        } else {
            json_object_set_new(o, "default", json_string(s->def_text ? s->def_text : ""));
        }
        json_array_append_new(list, o);
    }
    return list;
}

/* Does the route need a credential on this server (its access rule with --metrics-public)? */
static int needs_credential(const srv_app *app, const srv_route *rt)
{
    return rt->access == ACCESS_ADMIN || (rt->access == ACCESS_METRICS && !app->cfg.metrics_public);
}

static json_t *operation(const srv_app *app, const srv_route *rt, const sr_scene *defaults)
{
    json_t *op = json_pack("{s:s}", "summary", rt->summary);
    char code[8];
    snprintf(code, sizeof code, "%u", rt->success);
    json_t *ok = json_pack("{s:s}", "description", rt->summary);
    if (rt->success != 204 && rt->produces)
        json_object_set_new(ok, "content", json_pack("{s:{}}", rt->produces));
    json_t *problem = json_pack("{s:s, s:{s:{s:{s:s}}}}", "description", "an RFC 9457 problem", "content",
                                "application/problem+json", "schema", "$ref", "#/components/schemas/Problem");
    json_t *responses = json_pack("{s:o, s:o}", code, ok, "default", problem);
    for (const srv_response *m = rt->more; m < rt->more + sizeof rt->more / sizeof rt->more[0] && m->status; m++) {
        json_t *one = json_pack("{s:s}", "description", m->description);
        if (m->problem)
            json_object_set(one, "content", json_object_get(problem, "content"));
        else if (m->status != 304 && rt->produces)
            json_object_set_new(one, "content", json_pack("{s:{}}", rt->produces));
        snprintf(code, sizeof code, "%u", m->status);
        json_object_set_new(responses, code, one);
    }
    if (needs_credential(app, rt)) {
        json_object_set_new(op, "security", json_pack("[{s:[]}]", "bearer"));
        json_object_set_new(responses, "401", json_pack("{s:s, s:O}", "description",
                                                        "no valid bearer token (WWW-Authenticate: Bearer)", "content",
                                                        json_object_get(problem, "content")));
        json_object_set_new(responses, "403", json_pack("{s:s, s:O}", "description",
                                                        "not offered by this server (no --admin-token-file, or no "
                                                        "--data-dir for skies)",
                                                        "content", json_object_get(problem, "content")));
    }
    json_object_set_new(op, "responses", responses);
    json_t *params = json_array();
    if (strstr(rt->pattern, "{id}"))
        json_array_append_new(params, json_pack("{s:s, s:s, s:b, s:{s:s}}", "name", "id", "in", "path", "required", 1,
                                                "schema", "type", "string"));
    if (strstr(rt->pattern, "{name}"))
        json_array_append_new(params, json_pack("{s:s, s:s, s:b, s:{s:s, s:s}}", "name", "name", "in", "path",
                                                "required", 1, "schema", "type", "string", "pattern",
                                                SR_SKY_NAME_PATTERN));
    if (rt->scene_query) {
        json_t *query = query_parameters(defaults, rt->scene_query == SCENE_QUERY_FILM);
        json_array_extend(params, query);
        json_decref(query);
    }
    if (json_array_size(params))
        json_object_set_new(op, "parameters", params);
    else
        json_decref(params);
    if (rt->body == BODY_JSON) {
        char ref[96];
        snprintf(ref, sizeof ref, "#/components/schemas/%s", rt->body_schema ? rt->body_schema : "Scene");
        json_object_set_new(op, "requestBody", json_pack("{s:b, s:{s:{s:{s:s}}}}", "required", 1, "content",
                                                         "application/json", "schema", "$ref", ref));
    }
    if (rt->body == BODY_PNG)
        json_object_set_new(op, "requestBody", json_pack("{s:b, s:{s:{s:{s:s, s:s}}}}", "required", 1, "content",
                                                         "image/png", "schema", "type", "string", "format", "binary"));
    return op;
}

static void lower(const char *in, char *out, size_t cap)
{
    size_t i = 0;
    for (; in[i] && i + 1 < cap; i++)
        out[i] = (char)(in[i] >= 'A' && in[i] <= 'Z' ? in[i] + 32 : in[i]);
    out[i] = '\0';
}

/* Why a ray ends, for the status map's legend (its names, or on a narrow image its codes):
 * [{"code": 1, "name": "sky", "text": "it reached the sky sphere", "colour": "#4477aa"}, ...]. */
static json_t *ray_reasons(void)
{
    json_t *list = json_array();
    for (int k = SR_REASON_NONE + 1; k <= SR_REASON_INACCURATE; k++) {
        uint8_t c[3];
        char hex[8];
        sr_status_colour((sr_ray_reason)k, c);
        snprintf(hex, sizeof hex, "#%02x%02x%02x", c[0], c[1], c[2]);
        json_array_append_new(list, json_pack("{s:i, s:s, s:s, s:s}", "code", k, "name", sr_ray_reason_name((sr_ray_reason)k),
                                              "text", sr_ray_reason_phrase((sr_ray_reason)k), "colour", hex));
    }
    return list;
}

/* What each output's legend says it shows (sr_output_legend):
 * {"order": "order", "hamiltonian": "log10 |H|", ...}; an output without one is absent. */
static json_t *output_legends(void)
{
    json_t *map = json_object();
    for (int o = SR_OUTPUT_IMAGE; o <= SR_OUTPUT_REDSHIFT; o++) {
        const char *title = sr_output_legend((sr_output)o);
        if (title)
            json_object_set_new(map, sr_output_name((sr_output)o), json_string(title));
    }
    return map;
}

char *openapi_build(const srv_app *app)
{
    sr_scene defaults;
    sr_scene_defaults(&defaults);
    json_t *paths = json_object();
    for (size_t i = 0; i < srv_route_count(); i++) {
        const srv_route *rt = srv_route_at(i);
        const char *path = strcmp(rt->pattern, "/*") == 0 ? "/{file}" : rt->pattern;
        json_t *item = json_object_get(paths, path);
        if (!item) {
            item = json_object();
            json_object_set_new(paths, path, item);
        }
        char method[16];
        lower(rt->method, method, sizeof method);
        json_t *op = operation(app, rt, &defaults);
        if (strcmp(path, "/{file}") == 0) {
            json_object_set_new(op, "parameters", json_pack("[{s:s, s:s, s:b, s:{s:s}}]", "name", "file", "in", "path",
                                                            "required", 1, "schema", "type", "string"));
            json_object_set_new(paths, "/", json_pack("{s:{s:s, s:{s:{s:s}}}}", "get", "summary", "index.html of --web-dir",
                                                      "responses", "200", "description", "the page"));
        }
        json_object_set_new(item, method, op);
    }
    json_t *doc = json_pack(
        "{s:s, s:{s:s, s:s, s:s}, s:o, s:{s:{s:o, s:o, s:o}, s:{s:{s:s, s:s, s:s}}}, s:o}", "openapi", "3.1.0",
        "info", "title", "symray", "version", SYMRAY_VERSION, "description",
        "Renders what an observer sees near a Schwarzschild black hole. Errors are RFC 9457 problems.", "paths",
        paths, "components", "schemas", "Scene", scene_schema(&defaults), "TraceRequest", trace_schema(&defaults),
        "Problem", problem_schema(), "securitySchemes", "bearer", "type", "http", "scheme", "bearer", "description",
        "a token of the server's --admin-token-file (Authorization: Bearer TOKEN): storing and deleting skies, "
        "and /metrics unless --metrics-public",
        "x-symray-limits", limits(app));
    if (doc) {
        json_object_set_new(doc, "x-symray-ray-reasons", ray_reasons());
        json_object_set_new(doc, "x-symray-legends", output_legends());
    }
    json_t *components = doc ? json_object_get(doc, "components") : NULL;
    if (components)
        json_object_set_new(components, "x-problem-types", problem_types(0));
    char *text = doc ? json_dumps(doc, JSON_COMPACT | JSON_ENSURE_ASCII | JSON_REAL_PRECISION(15)) : NULL;
    json_decref(doc);
    return text;
}
