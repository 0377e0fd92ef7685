/* scene_input.c — the CLI's scene input: a size-capped read of a scene file
 * or stdin, and the fixed assembly order defaults -> JSON -> --set -> validate.
 * Parsing and validation rules belong to the io layer; nothing here repeats them.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene_input.h"
#include "symray_io.h"

sr_status cli_assignment_parse(const char *text, cli_assignment *out, sr_error *err)
{
    const char *equals = strchr(text, '=');
    if (!equals)
        return sr_fail(err, SR_ERR_TYPE, "--set", "expected PATH=VALUE, e.g. camera.fov=30 (got \"%.80s\")",
                            text);
    size_t path_len = (size_t)(equals - text);
    if (path_len == 0)
        return sr_fail(err, SR_ERR_TYPE, "--set", "the field path before '=' is empty");
    if (path_len >= sizeof out->path)
        return sr_fail(err, SR_ERR_LIMIT, "--set", "the field path \"%.40s...\" is too long", text);
    memcpy(out->path, text, path_len);
    out->path[path_len] = '\0';
    out->value = equals + 1;
    return SR_OK;
}

sr_status cli_read_scene_text(const char *path, size_t max_bytes, char **text, size_t *len,
                              sr_error *err)
{
    *text = NULL;
    *len = 0;
    int from_stdin = strcmp(path, "-") == 0;
    const char *shown = from_stdin ? "standard input" : path;
    FILE *in = from_stdin ? stdin : fopen(path, "rb");
    if (!in)
        return sr_fail(err, SR_ERR_IO, "", "cannot open scene %s: %s", shown, strerror(errno));

    /* One byte past the cap tells "exactly max_bytes" from "too long". */
    size_t cap = max_bytes + 2, used = 0;
    char *buf = malloc(cap);
    sr_status st = SR_OK;
    if (!buf) {
        st = sr_fail(err, SR_ERR_MEMORY, "", "out of memory reading the scene");
    } else {
        size_t got;
        while (used <= max_bytes && (got = fread(buf + used, 1, cap - 1 - used, in)) > 0)
            used += got;
        if (ferror(in))
            st = sr_fail(err, SR_ERR_IO, "", "cannot read scene %s: %s", shown, strerror(errno));
        else if (used > max_bytes)
            st = sr_fail(err, SR_ERR_LIMIT, "", "the scene in %s is larger than the limit of %zu bytes",
                              shown, max_bytes);
    }
    if (!from_stdin)
        fclose(in);
    if (st != SR_OK) {
        free(buf);
        return st;
    }
    buf[used] = '\0';
    *text = buf;
    *len = used;
    return SR_OK;
}

sr_status cli_scene_assemble(const char *scene_path, const cli_assignment *assignments,
                             size_t n_assignments, sr_scene *scene, sr_error *err)
{
    sr_scene_defaults(scene);
    if (scene_path) {
        char *text;
        size_t len;
        sr_status st = cli_read_scene_text(scene_path, CLI_SCENE_MAX_BYTES, &text, &len, err);
        if (st != SR_OK)
            return st;
        st = sr_scene_apply_json(text, len, scene, err);
        free(text);
        if (st != SR_OK)
            return st;
    }
    for (size_t k = 0; k < n_assignments; k++) {
        sr_status st = sr_scene_set(scene, assignments[k].path, assignments[k].value, err);
        if (st != SR_OK)
            return st;
    }
    return sr_scene_validate(scene, err);
}
