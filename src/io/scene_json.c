/* scene_json.c — scene JSON in (strict), `--set` text in, canonical JSON out.
 * Owns the document's shape (nested objects named by the dotted paths) and
 * the malformed-JSON messages; every field's type, range and message come
 * from the parameter table (params.c), never from here. */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params_impl.h"

/* Longest dotted path we look up; anything longer cannot be a row. */
#define PATH_CAP 128

/* Printable ASCII copy of text for a message or err.field ('?' for other
 * bytes, "..." when cut), so errors stay valid UTF-8 for problem+json. */
static void printable(char *out, size_t cap, const char *text)
{
    size_t len = strlen(text);
    size_t keep = len < cap ? len : cap - 4; /* cut: room for "..." */
    for (size_t i = 0; i < keep; i++) {
        unsigned char c = (unsigned char)text[i];
        out[i] = (c >= 0x20 && c < 0x7f) ? (char)c : '?';
    }
    strcpy(out + keep, len < cap ? "" : "...");
}

static sr_status unknown_field(const char *path, sr_error *err)
{
    char shown[sizeof err->field];
    printable(shown, sizeof shown, path);
    return sr_fail(err, SR_ERR_UNKNOWN_FIELD, shown, "unknown field \"%s\"", shown);
}

/* Does some row live under prefix ("camera" for "camera.fov")? */
static int is_group(const char *prefix)
{
    size_t n = strlen(prefix);
    for (size_t i = 0; i < sr_param_count(); i++) {
        const char *path = sr_param_at(i)->path;
        if (strncmp(path, prefix, n) == 0 && path[n] == '.')
            return 1;
    }
    return 0;
}

/* Applies every member of obj, whose dotted path is prefix ("" at the top),
 * in document order: a row's key goes to the table, a group's key must hold
 * an object and recurses, anything else is an unknown field. */
static sr_status apply_object(json_t *obj, const char *prefix, sr_scene *s, sr_error *err)
{
    for (void *it = json_object_iter(obj); it; it = json_object_iter_next(obj, it)) {
        const char *key = json_object_iter_key(it);
        json_t *v = json_object_iter_value(it);
        char path[PATH_CAP];
        int n = snprintf(path, sizeof path, "%s%s%s", prefix, *prefix ? "." : "", key);
        if (n < 0 || (size_t)n >= sizeof path || key[0] == '\0' || strchr(key, '.'))
            return unknown_field(path, err);
        const sr_param *p = sr_param_find(path);
        sr_status st;
        if (p)
            st = sr_param_apply_json(p, v, s, err);
        else if (is_group(path) && json_is_object(v))
            st = apply_object(v, path, s, err);
        else if (is_group(path))
            st = sr_fail(err, SR_ERR_TYPE, path, "%s must be an object (got %s)", path, sr_json_type_name(v));
        else
            st = unknown_field(path, err);
        if (st != SR_OK)
            return st;
    }
    return SR_OK;
}

/* What went wrong in jansson's terms, in ours (its wording is not our API). */
static const char *syntax_problem(const json_error_t *je)
{
    switch (json_error_code(je)) {
    case json_error_invalid_utf8: return "invalid UTF-8";
    case json_error_premature_end_of_input: return "unexpected end of input";
    case json_error_end_of_input_expected: return "unexpected data after the document";
    case json_error_invalid_syntax: return "invalid syntax";
    case json_error_null_character:
    case json_error_null_byte_in_key: return "\\u0000 inside a string";
    case json_error_duplicate_key: return "duplicate key";
    case json_error_numeric_overflow: return "number out of range";
    case json_error_stack_overflow: return "nesting too deep";
    default: return "invalid JSON";
    }
}

static sr_status parse_json(const char *text, size_t len, sr_scene *scene, int validate, sr_error *err)
{
    if (!text || !scene)
        return sr_fail(err, SR_ERR_INTERNAL, "", "no scene text");
    json_error_t je;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES | JSON_DECODE_ANY, &je);
    if (!root) {
        if (json_error_code(&je) == json_error_out_of_memory)
            return sr_fail(err, SR_ERR_MEMORY, "", "out of memory parsing the scene JSON");
        char detail[sizeof je.text];
        printable(detail, sizeof detail, je.text);
        return sr_fail(err, SR_ERR_SYNTAX, "", "malformed JSON at line %d, column %d (byte offset %d): %s (%s)",
                       je.line, je.column, je.position, syntax_problem(&je), detail);
    }
    sr_status st;
    sr_scene work = *scene; /* *scene changes only if the whole document is good */
    if (!json_is_object(root))
        st = sr_fail(err, SR_ERR_TYPE, "", "the scene must be a JSON object (got %s)", sr_json_type_name(root));
    else
        st = apply_object(root, "", &work, err);
    json_decref(root);
    if (st == SR_OK && validate)
        st = sr_scene_validate(&work, err);
    if (st == SR_OK)
        *scene = work;
    return st;
}

sr_status sr_scene_apply_json(const char *text, size_t len, sr_scene *scene, sr_error *err)
{
    return parse_json(text, len, scene, 0, err);
}

sr_status sr_scene_from_json(const char *text, size_t len, sr_scene *scene, sr_error *err)
{
    return parse_json(text, len, scene, 1, err);
}

sr_status sr_scene_set(sr_scene *scene, const char *path, const char *value, sr_error *err)
{
    if (!scene || !path || !value)
        return sr_fail(err, SR_ERR_INTERNAL, path ? path : "", "no field or value");
    const sr_param *p = sr_param_find(path);
    if (!p)
        return unknown_field(path, err);
    return sr_param_apply_text(p, value, scene, err);
}

/* Puts value at the dotted path under root, creating the group objects.
 * Consumes value; 0 on allocation failure. */
static int put_path(json_t *root, const char *path, json_t *value)
{
    json_t *obj = root;
    const char *seg = path, *dot;
    if (!value)
        return 0;
    while ((dot = strchr(seg, '.')) != NULL) {
        char name[PATH_CAP];
        size_t n = (size_t)(dot - seg);
        if (n >= sizeof name)
            break;
        memcpy(name, seg, n);
        name[n] = '\0';
        json_t *child = json_object_get(obj, name);
        if (!child) {
            child = json_object();
            if (json_object_set_new(obj, name, child) != 0) {
                json_decref(value);
                return 0;
            }
        }
        obj = child;
        seg = dot + 1;
    }
    return json_object_set_new(obj, seg, value) == 0;
}

char *sr_scene_to_json(const sr_scene *scene)
{
    if (!scene)
        return NULL;
    json_t *root = json_object();
    int ok = root != NULL;
    for (size_t i = 0; ok && i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        ok = put_path(root, p->path, sr_param_get_json(p, scene));
    }
    char *text =
        ok ? json_dumps(root, JSON_COMPACT | JSON_SORT_KEYS | JSON_ENSURE_ASCII | JSON_REAL_PRECISION(17))
           : NULL;
    json_decref(root);
    return text;
}
