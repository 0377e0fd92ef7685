/* fuzz_scene.c — libFuzzer target: the scene JSON parser (sr_scene_from_json),
 * as POST /v1/render and `symray render SCENE.json` call it.
 * Properties: never crash, leak or hit undefined behaviour; a rejected
 * document leaves the scene untouched and says why in valid UTF-8; an
 * accepted one is valid and its canonical JSON and query text read back to
 * an equal scene (fuzz_common.h). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    sr_scene s, before;
    sr_error err = {0};
    sr_scene_defaults(&s);
    before = s;
    if (sr_scene_from_json((const char *)data, size, &s, &err) != SR_OK) {
        FUZZ_REQUIRE(memcmp(&s, &before, sizeof s) == 0, "a rejected document changed the scene (%s)",
                     err.message);
        fuzz_check_error(&err);
        return 0;
    }
    fuzz_check_canonical(&s);
    return 0;
}
