/* fuzz_png.c — libFuzzer target: the PNG sky loader (sr_png_decode_rgbf), as
 * a sky upload and sky.kind "image" reach it, with small limits (64 pixels
 * per side, 2048 pixels: a 64 x 64 image passes the first and not the
 * second) so that a header claiming more must be refused before anything is
 * decoded or allocated for it, and each input decodes in microseconds.
 * Properties: never crash, leak or hit undefined behaviour; a decoded image
 * is within the limits and every sample is a finite float in [0, 1]; a
 * refused one returns no pixels and says why in valid UTF-8. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "fuzz_common.h"

#define MAX_SIDE 64
#define MAX_PIXELS 2048L

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static float sentinel;
    float *rgb = &sentinel; /* not NULL: the decoder must set it */
    int w = -1, h = -1;
    sr_error err = {0};
    sr_status st = sr_png_decode_rgbf(data, size, MAX_SIDE, MAX_PIXELS, &rgb, &w, &h, &err);
    if (st != SR_OK) {
        FUZZ_REQUIRE(rgb == NULL && w == 0 && h == 0, "refused PNG left output: %p %dx%d", (void *)rgb, w, h);
        fuzz_check_error(&err);
        return 0;
    }
    FUZZ_REQUIRE(rgb != NULL, "decoded PNG without pixels");
    FUZZ_REQUIRE(w >= 1 && h >= 1 && w <= MAX_SIDE && h <= MAX_SIDE && (long)w * h <= MAX_PIXELS,
                 "decoded %dx%d past the limits %d per side, %ld pixels", w, h, MAX_SIDE, MAX_PIXELS);
    for (size_t i = 0; i < (size_t)w * (size_t)h * 3; i++)
        FUZZ_REQUIRE(isfinite(rgb[i]) && rgb[i] >= 0.0f && rgb[i] <= 1.0f, "sample %zu of %dx%d is %g", i, w,
                     h, (double)rgb[i]);
    free(rgb);
    return 0;
}
