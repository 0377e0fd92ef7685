/* fuzz_common.h — what the fuzz targets check beyond "no crash": a failed
 * check prints why and aborts, so libFuzzer (and the gcc replay under ctest)
 * records it as a crash. Private to tests/fuzz; uses only symray_io.h and the
 * io layer's params_impl.h (for scene equality as the canonical form sees it).
 */
#ifndef SR_FUZZ_COMMON_H
#define SR_FUZZ_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params_impl.h"

/* Always on (not assert: NDEBUG must not turn the property off). */
#define FUZZ_REQUIRE(cond, ...)                                                                              \
    do {                                                                                                     \
        if (!(cond)) {                                                                                       \
            fprintf(stderr, "%s:%d: fuzz property failed: %s\n  ", __FILE__, __LINE__, #cond);               \
            fprintf(stderr, __VA_ARGS__);                                                                    \
            fputc('\n', stderr);                                                                             \
            abort();                                                                                         \
        }                                                                                                    \
    } while (0)

/* Is s[0..n) well-formed UTF-8 (no overlongs, surrogates or > U+10FFFF)? */
static inline int fuzz_utf8_ok(const char *s, size_t n)
{
    static const unsigned least[] = {0, 0x80, 0x800, 0x10000}; /* shortest form per length */
    const unsigned char *p = (const unsigned char *)s;
    size_t i = 0;
    while (i < n) {
        unsigned c = p[i], cp;
        size_t k;
        if (c < 0x80) {
            i++;
            continue;
        } else if ((c & 0xe0) == 0xc0) {
            k = 1, cp = c & 0x1f;
        } else if ((c & 0xf0) == 0xe0) {
            k = 2, cp = c & 0x0f;
        } else if ((c & 0xf8) == 0xf0) {
            k = 3, cp = c & 0x07;
        } else {
            return 0;
        }
        if (n - i <= k)
            return 0;
        for (size_t j = 1; j <= k; j++) {
            if ((p[i + j] & 0xc0) != 0x80)
                return 0;
            cp = (cp << 6) | (p[i + j] & 0x3f);
        }
        if (cp < least[k] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
            return 0;
        i += k + 1;
    }
    return 1;
}

/* A rejected input: the error has a kind (what the server answers by) that
 * a bad input can cause (never internal, memory or I/O), a sentence
 * (NUL-terminated, non-empty) and a field path, both valid UTF-8, so the
 * server can put them in problem+json as they are; a rule, when given,
 * starts the message. */
static inline void fuzz_check_error(const sr_error *err)
{
    const char *m_end = memchr(err->message, '\0', sizeof err->message);
    const char *f_end = memchr(err->field, '\0', sizeof err->field);
    FUZZ_REQUIRE(m_end && f_end, "error message or field is not NUL-terminated");
    FUZZ_REQUIRE(err->message[0] != '\0', "rejected without a message (field \"%s\")", err->field);
    FUZZ_REQUIRE(err->kind >= SR_ERR_SYNTAX && err->kind <= SR_ERR_FORMAT, "rejected with kind %s: %s",
                 sr_error_kind_name(err->kind), err->message);
    FUZZ_REQUIRE(!err->rule[0] || strncmp(err->message, err->rule, strlen(err->rule)) == 0,
                 "the message does not start with the rule: %s | %s", err->rule, err->message);
    FUZZ_REQUIRE(fuzz_utf8_ok(err->message, (size_t)(m_end - err->message)), "message is not UTF-8: %s",
                 err->message);
    FUZZ_REQUIRE(fuzz_utf8_ok(err->field, (size_t)(f_end - err->field)), "field is not UTF-8: %s",
                 err->field);
}

/* An accepted scene: valid; its canonical JSON reads back (from defaults) to
 * an equal scene and the same text; and its canonical query text (every
 * field's sr_param_get_text through sr_scene_set, what the server's
 * canonical URL is made of) reads back to an equal, valid scene. */
static inline void fuzz_check_canonical(const sr_scene *s)
{
    sr_error err = {0};
    FUZZ_REQUIRE(sr_scene_validate(s, &err) == SR_OK, "accepted scene fails sr_scene_validate: %s: %s",
                 err.field, err.message);

    char *json = sr_scene_to_json(s);
    FUZZ_REQUIRE(json != NULL, "sr_scene_to_json returned NULL");
    sr_scene t;
    sr_scene_defaults(&t);
    sr_status st = sr_scene_from_json(json, strlen(json), &t, &err);
    FUZZ_REQUIRE(st == SR_OK, "canonical JSON is rejected: %s: %s\n  %s", err.field, err.message, json);
    FUZZ_REQUIRE(sr_param_scenes_equal(s, &t), "canonical JSON reads back to a different scene:\n  %s", json);
    char *again = sr_scene_to_json(&t);
    FUZZ_REQUIRE(again != NULL, "sr_scene_to_json returned NULL");
    FUZZ_REQUIRE(strcmp(json, again) == 0, "canonical JSON is not a fixed point:\n  %s\n  %s", json, again);
    free(again);

    sr_scene u;
    sr_scene_defaults(&u);
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        char text[512];
        int n = sr_param_get_text(p, s, text, sizeof text);
        FUZZ_REQUIRE(n >= 0 && (size_t)n < sizeof text, "%s: text form is %d bytes", p->path, n);
        st = sr_scene_set(&u, p->path, text, &err);
        FUZZ_REQUIRE(st == SR_OK, "%s=%s (its own text form) is rejected: %s", p->path, text, err.message);
    }
    FUZZ_REQUIRE(sr_scene_validate(&u, &err) == SR_OK, "canonical query text gives an invalid scene: %s: %s",
                 err.field, err.message);
    FUZZ_REQUIRE(sr_param_scenes_equal(s, &u), "canonical query text reads back to a different scene:\n  %s",
                 json);
    free(json);
}

#endif
