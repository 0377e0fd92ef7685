/* test_crop.c — crop: a window of the full image rendered at its own size.
 * Tiles rendered separately stitch into exactly the whole render's pixels
 * (decoded from the PNGs, in mode table and mode direct, and with a legend
 * bar); a crop's traced rays are proportional to its area (mode direct); the
 * window is validated against the image, naming the field and the limit; a
 * crop of an image larger than one render may hold is allowed.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "symray_io.h"

enum { W = 49, H = 31, SPLIT_X = 20, SPLIT_Y = 13 }; /* odd sizes, uneven tiles */

static sr_scene base_scene(sr_mode mode, sr_output output, int samples)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.camera.width = W;
    s.camera.height = H;
    s.camera.samples = samples;
    s.camera.fov = 50;
    s.sky.kind = SR_SKY_GRID;
    s.sky.radius = 60;
    s.mode = mode;
    s.output = output;
    return s;
}

/* The scene's PNG decoded to floats (*w x *h); NULL on failure. */
static float *render_decoded(const sr_scene *s, const sr_sky *sky, int threads, int *w, int *h,
                             sr_render_stats *stats)
{
    sr_render_control ctl = {.threads = threads};
    sr_bytes png = {0};
    sr_error err = {0};
    sr_status st = sr_render_png(s, sky, &ctl, &png, stats, &err);
    if (st != SR_OK)
        fprintf(stderr, "render: %s: %s\n", err.field, err.message);
    CHECK(st == SR_OK);
    if (st != SR_OK)
        return NULL;
    float *rgb = NULL;
    st = sr_png_decode_rgbf(png.data, png.len, 16384, 16777216L, &rgb, w, h, &err);
    free(png.data);
    CHECK(st == SR_OK);
    return st == SR_OK ? rgb : NULL;
}

/* Renders the whole image and its four tiles; the tiles' decoded pixels,
 * put side by side, are exactly the whole image's. */
static void check_tiles_stitch(sr_mode mode, sr_output output, int samples, const char *what)
{
    sr_sky *sky = sr_sky_new_grid();
    CHECK(sky != NULL);
    sr_scene whole = base_scene(mode, output, samples);
    int ww = 0, wh = 0;
    sr_render_stats ws;
    float *full = render_decoded(&whole, sky, 2, &ww, &wh, &ws);
    CHECK(full && ww == W && wh == H);
    float *stitched = calloc((size_t)W * H * 3, sizeof *stitched);
    CHECK(stitched != NULL);
    const int xs[3] = {0, SPLIT_X, W}, ys[3] = {0, SPLIT_Y, H};
    long tile_rays = 0;
    for (int ty = 0; ty < 2; ty++)
        for (int tx = 0; tx < 2; tx++) {
            sr_scene tile = whole;
            tile.crop.x = xs[tx];
            tile.crop.y = ys[ty];
            tile.crop.width = xs[tx + 1] - xs[tx];
            tile.crop.height = ys[ty + 1] - ys[ty];
            int tw = 0, th = 0;
            sr_render_stats ts;
            float *px = render_decoded(&tile, sky, 1 + tx, &tw, &th, &ts); /* any thread count */
            CHECK(px && tw == tile.crop.width && th == tile.crop.height);
            CHECK(ts.samples == (long)tw * th * samples * samples);
            if (mode == SR_MODE_DIRECT)
                tile_rays += ts.rays;
            for (int y = 0; px && stitched && y < th; y++)
                memcpy(stitched + 3 * ((size_t)(tile.crop.y + y) * W + tile.crop.x), px + 3 * (size_t)y * tw,
                       3 * (size_t)tw * sizeof *px);
            free(px);
        }
    int same = full && stitched && memcmp(full, stitched, (size_t)W * H * 3 * sizeof *full) == 0;
    if (!same)
        fprintf(stderr, "  %s: the tiles differ from the whole image\n", what);
    CHECK(same);
    if (mode == SR_MODE_DIRECT)
        CHECK(tile_rays == ws.rays); /* the tiles traced exactly the whole image's rays */
    free(full);
    free(stitched);
    sr_sky_free(sky);
}

TEST(tiles_stitch_in_mode_table)
{
    check_tiles_stitch(SR_MODE_TABLE, SR_OUTPUT_IMAGE, 2, "table");
}

TEST(tiles_stitch_in_mode_direct)
{
    check_tiles_stitch(SR_MODE_DIRECT, SR_OUTPUT_IMAGE, 1, "direct");
}

TEST(tiles_stitch_with_a_legend_bar)
{
    check_tiles_stitch(SR_MODE_DIRECT, SR_OUTPUT_STEPS, 1, "steps"); /* the bar is laid out on the whole image */
}

/* Renders the scene whole and again in row bands of `band` rows (each a
 * crop, without its legend), the legend drawn once over the whole from the
 * bands' stats: the same bytes. (How the service renders a job in pieces.) */
static void check_bands(sr_mode mode, sr_output output, int band, const char *what)
{
    sr_sky *sky = sr_sky_new_grid();
    sr_scene whole = base_scene(mode, output, 1);
    size_t bytes = (size_t)W * H * 3;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    sr_error err = {0};
    sr_render_control ctl = {.threads = 2};
    CHECK(sr_render(&whole, sky, a, &ctl, NULL, &err) == SR_OK);
    sr_render_control piece = {.threads = 2, .skip_legend = 1};
    uint64_t orders = 0, reasons = 0;
    for (int y0 = 0; y0 < H; y0 += band) {
        sr_scene s = whole;
        s.crop.x = 0;
        s.crop.y = y0;
        s.crop.width = W;
        s.crop.height = y0 + band <= H ? band : H - y0;
        sr_render_stats st;
        CHECK(sr_render(&s, sky, b + (size_t)y0 * W * 3, &piece, &st, &err) == SR_OK);
        orders |= st.orders;
        reasons |= st.reasons;
    }
    sr_render_legend(&whole, orders, reasons, b);
    int same = memcmp(a, b, bytes) == 0;
    if (!same)
        fprintf(stderr, "  %s: bands of %d rows differ from the whole\n", what, band);
    CHECK(same);
    free(a);
    free(b);
    sr_sky_free(sky);
}

TEST(an_image_rendered_in_row_bands_is_the_whole_image_legend_included)
{
    check_bands(SR_MODE_TABLE, SR_OUTPUT_IMAGE, 4, "table image");
    check_bands(SR_MODE_TABLE, SR_OUTPUT_ORDER, 3, "table order map");
    check_bands(SR_MODE_DIRECT, SR_OUTPUT_STATUS, 5, "direct status map");
    check_bands(SR_MODE_DIRECT, SR_OUTPUT_STEPS, 7, "direct steps map");
}

TEST(traced_rays_are_proportional_to_the_crop_area)
{
    sr_scene s = base_scene(SR_MODE_DIRECT, SR_OUTPUT_IMAGE, 2);
    s.sky.kind = SR_SKY_FOUR_COLOR;
    sr_sky *sky = sr_sky_new_four_color();
    uint8_t *px = malloc((size_t)W * H * 3);
    CHECK(sky && px);
    sr_render_control ctl = {.threads = 2};
    sr_error err;
    sr_render_stats whole, part;
    CHECK(sr_render(&s, sky, px, &ctl, &whole, &err) == SR_OK);
    s.crop.x = 7;
    s.crop.y = 5;
    s.crop.width = 12;
    s.crop.height = 9;
    CHECK(sr_render(&s, sky, px, &ctl, &part, &err) == SR_OK);
    CHECK(whole.rays == (long)W * H * 4);
    CHECK(part.rays == 12L * 9 * 4);
    CHECK(part.rays * W * H == whole.rays * 12 * 9);
    CHECK(part.samples == 12L * 9 * 4);
    free(px);
    sr_sky_free(sky);
}

/* The scene JSON is rejected, the error naming field and containing text. */
static void check_rejects(const char *json, const char *field, const char *text)
{
    sr_scene s;
    sr_scene_defaults(&s);
    sr_error err = {0};
    sr_status st = sr_scene_from_json(json, strlen(json), &s, &err);
    if (st == SR_OK)
        st = sr_scene_validate(&s, &err);
    int ok = st == SR_EINVAL && strcmp(err.field, field) == 0 && strstr(err.message, text);
    if (!ok)
        fprintf(stderr, "  %s: got [%s] %s\n", json, err.field, err.message);
    CHECK(ok);
}

TEST(the_window_must_lie_inside_the_image)
{
    check_rejects("{\"camera\":{\"width\":100,\"height\":50},\"crop\":{\"x\":90,\"width\":20,\"height\":5}}",
                  "crop.width", "camera.width = 100");
    check_rejects("{\"camera\":{\"width\":100,\"height\":50},\"crop\":{\"y\":40,\"width\":20,\"height\":11}}",
                  "crop.height", "camera.height = 50");
    check_rejects("{\"camera\":{\"width\":100,\"height\":50},\"crop\":{\"x\":100,\"width\":1,\"height\":1}}",
                  "crop.x", "99");
    check_rejects("{\"camera\":{\"width\":100,\"height\":50},\"crop\":{\"y\":50,\"width\":1,\"height\":1}}",
                  "crop.y", "49");
    check_rejects("{\"crop\":{\"width\":20}}", "crop.height", "both");
    check_rejects("{\"crop\":{\"x\":3}}", "crop.x", "without a crop");
    check_rejects("{\"crop\":{\"width\":-1}}", "crop.width", "between 0 and 16384 pixels");
    check_rejects("{\"crop\":[1,2,3,4]}", "crop", "object");
    check_rejects("{\"camera\":{\"width\":16384,\"height\":16384},\"crop\":{\"width\":16384,\"height\":1025}}",
                  "crop.width", "16777216");
    check_rejects("{\"camera\":{\"width\":16384,\"height\":1025}}", "camera.width", "16777216");
}

TEST(a_crop_of_a_huge_image_is_one_small_render)
{
    sr_scene s;
    sr_scene_defaults(&s);
    sr_error err = {0};
    const char *json = "{\"camera\":{\"width\":16384,\"height\":16384},"
                       "\"crop\":{\"x\":8000,\"y\":8100,\"width\":64,\"height\":32}}";
    CHECK(sr_scene_from_json(json, strlen(json), &s, &err) == SR_OK);
    CHECK(sr_scene_validate(&s, &err) == SR_OK);
    int x, y, w, h;
    sr_scene_window(&s, &x, &y, &w, &h);
    CHECK(x == 8000 && y == 8100 && w == 64 && h == 32);
    /* the URL form sets the same fields */
    sr_scene q;
    sr_scene_defaults(&q);
    CHECK(sr_scene_set(&q, "camera.width", "16384", &err) == SR_OK);
    CHECK(sr_scene_set(&q, "camera.height", "16384", &err) == SR_OK);
    CHECK(sr_scene_set(&q, "crop.x", "8000", &err) == SR_OK);
    CHECK(sr_scene_set(&q, "crop.y", "8100", &err) == SR_OK);
    CHECK(sr_scene_set(&q, "crop.width", "64", &err) == SR_OK);
    CHECK(sr_scene_set(&q, "crop.height", "32", &err) == SR_OK);
    CHECK(memcmp(&q.crop, &s.crop, sizeof q.crop) == 0);
    /* no crop: the whole image */
    sr_scene_defaults(&q);
    sr_scene_window(&q, &x, &y, &w, &h);
    CHECK(x == 0 && y == 0 && w == 640 && h == 360);
}

int main(void)
{
    RUN(tiles_stitch_in_mode_table);
    RUN(tiles_stitch_in_mode_direct);
    RUN(tiles_stitch_with_a_legend_bar);
    RUN(an_image_rendered_in_row_bands_is_the_whole_image_legend_included);
    RUN(traced_rays_are_proportional_to_the_crop_area);
    RUN(the_window_must_lie_inside_the_image);
    RUN(a_crop_of_a_huge_image_is_one_small_render);
    return CHECK_EXIT();
}
