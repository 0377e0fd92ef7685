/* webp_io.c — an animated WebP written frame by frame, through libwebp's
 * animation encoder (Debian's libwebp-dev: libwebpmux). Frame k is shown
 * from round(1000 k / fps) ms, so durations are whole milliseconds and the
 * film keeps its rate on average; it loops forever. Deterministic: the same
 * frames give the same bytes (one encoding thread, no time stamps of the
 * wall clock). Owns the encoder's settings; knows nothing of scenes.
 */
#include <stdlib.h>
#include <string.h>

#include <webp/encode.h>
#include <webp/mux.h>

#include "symray_io.h"

/* The encoder's speed against size (0 fast ... 6 small). At 2 the encoding
 * stays well under the frames' rendering: 10 ms of a 640x360 frame against
 * 39 ms for an orbit's (bench/bench_film; other methods not measured). */
#define FILM_WEBP_METHOD 2

struct sr_webp_film {
    WebPAnimEncoder *enc;
    WebPConfig config;
    int width, height, fps, frames;
};

static int timestamp_ms(int k, int fps) { return (int)((1000LL * k + fps / 2) / fps); }

sr_status sr_webp_film_begin(int width, int height, int fps, int quality, int lossless, sr_webp_film **out,
                             sr_error *err)
{
    *out = NULL;
    if (width < 1 || height < 1 || width > WEBP_MAX_DIMENSION || height > WEBP_MAX_DIMENSION)
        return sr_fail(err, SR_ERR_LIMIT, "camera.width", "a WebP film is at most %d pixels a side (got %dx%d)",
                       WEBP_MAX_DIMENSION, width, height);
    sr_webp_film *f = calloc(1, sizeof *f);
    WebPAnimEncoderOptions options;
    if (!f || !WebPAnimEncoderOptionsInit(&options) || !WebPConfigInit(&f->config)) {
        free(f);
        return sr_fail(err, SR_ERR_MEMORY, "", "cannot start the WebP encoder");
    }
    options.anim_params.loop_count = 0; /* forever */
    options.anim_params.bgcolor = 0xff000000u;
    f->config.lossless = lossless != 0;
    f->config.quality = (float)quality;
    f->config.method = FILM_WEBP_METHOD;
    if (!WebPValidateConfig(&f->config) || !(f->enc = WebPAnimEncoderNew(width, height, &options))) {
        free(f);
        return sr_fail(err, SR_ERR_MEMORY, "", "cannot start the WebP encoder");
    }
    f->width = width;
    f->height = height;
    f->fps = fps > 0 ? fps : 1;
    *out = f;
    return SR_OK;
}

sr_status sr_webp_film_add(sr_webp_film *f, const uint8_t *rgb, sr_error *err)
{
    WebPPicture pic;
    if (!WebPPictureInit(&pic))
        return sr_fail(err, SR_ERR_INTERNAL, "", "libwebp version mismatch");
    pic.width = f->width;
    pic.height = f->height;
    pic.use_argb = 1;
    int ok = WebPPictureImportRGB(&pic, rgb, 3 * f->width) &&
             WebPAnimEncoderAdd(f->enc, &pic, timestamp_ms(f->frames, f->fps), &f->config);
    WebPPictureFree(&pic);
    if (!ok)
        return sr_fail(err, SR_ERR_MEMORY, "", "WebP encoding of frame %d failed: %s", f->frames,
                       WebPAnimEncoderGetError(f->enc));
    f->frames++;
    return SR_OK;
}

sr_status sr_webp_film_finish(sr_webp_film *f, sr_bytes *out, sr_error *err)
{
    WebPData data;
    WebPDataInit(&data);
    int ok = WebPAnimEncoderAdd(f->enc, NULL, timestamp_ms(f->frames, f->fps), NULL) &&
             WebPAnimEncoderAssemble(f->enc, &data);
    sr_status st = SR_OK;
    out->data = NULL;
    out->len = out->cap = 0;
    if (!ok) {
        st = sr_fail(err, SR_ERR_MEMORY, "", "WebP assembly failed: %s", WebPAnimEncoderGetError(f->enc));
    } else if (!(out->data = malloc(data.size ? data.size : 1))) {
        st = sr_fail(err, SR_ERR_MEMORY, "", "out of memory for a %zu-byte film", data.size);
    } else {
        memcpy(out->data, data.bytes, data.size);
        out->len = out->cap = data.size;
    }
    WebPDataClear(&data);
    sr_webp_film_abort(f);
    return st;
}

void sr_webp_film_abort(sr_webp_film *f)
{
    if (!f)
        return;
    WebPAnimEncoderDelete(f->enc);
    free(f);
}
