/* fuzz_query.c — libFuzzer target: scene assignments as a URL query carries
 * them (GET /v1/render.png?camera.fov=30&sky.kind=grid) and as `--set` does.
 * The input is split on '&' into key=value pairs, each percent-decoded ('+'
 * is a blank; a decoded NUL ends the C string, as for the daemon's parser),
 * fed to sr_scene_set in order from the defaults, then sr_scene_validate —
 * the order the server's render_req_from_query uses. A pair without '=' is
 * rejected there with a 400, so it ends the input here.
 * Properties: as fuzz_scene.c (a failed assignment leaves the scene as it
 * was and says why; an accepted scene round-trips canonically). */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int hex(int c)
{
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : -1;
}

/* Percent-decodes s in place ("%zz" stays as it is). */
static void unescape(char *s)
{
    char *o = s;
    for (char *i = s; *i; i++) {
        int h, l;
        if (*i == '+') {
            *o++ = ' ';
        } else if (*i == '%' && (h = hex((unsigned char)i[1])) >= 0 && (l = hex((unsigned char)i[2])) >= 0) {
            *o++ = (char)(h * 16 + l);
            i += 2;
        } else {
            *o++ = *i;
        }
    }
    *o = '\0';
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0'; /* an embedded NUL ends the query, as in a C string */

    sr_scene s;
    sr_error err = {0};
    sr_scene_defaults(&s);
    int accepted = 1;
    char *save = NULL;
    for (char *pair = strtok_r(text, "&", &save); pair; pair = strtok_r(NULL, "&", &save)) {
        char *eq = strchr(pair, '=');
        if (!eq) {
            accepted = 0;
            break;
        }
        *eq = '\0';
        unescape(pair);
        unescape(eq + 1);
        sr_scene before = s;
        if (sr_scene_set(&s, pair, eq + 1, &err) != SR_OK) {
            FUZZ_REQUIRE(memcmp(&s, &before, sizeof s) == 0, "a rejected assignment changed the scene (%s)",
                         err.message);
            fuzz_check_error(&err);
            accepted = 0;
            break;
        }
    }
    if (accepted) {
        if (sr_scene_validate(&s, &err) == SR_OK)
            fuzz_check_canonical(&s);
        else
            fuzz_check_error(&err);
    }
    free(text);
    return 0;
}
