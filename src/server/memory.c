/* memory.c — the daemon's memory bound (memory.h). Each part is a setting
 * times what one unit of it may hold; the per-unit sizes are said here
 * once. Must not: allocate, or be used to refuse work (the settings do
 * that; this only adds them up).
 */
#include "memory.h"
#include "symray.h"
#include "symray_io.h"

/* A render of P pixels holds its 8-bit image (3 P) and its PNG while it is
 * written (the buffer doubles as it grows: at most 2 x ~3 P). */
#define RENDER_BYTES_PER_PIXEL 9.0
/* The largest PNG of P pixels: the raw rows (3 P + a filter byte a row),
 * zlib's stored blocks and the chunks around them. */
#define PNG_BYTES_PER_PIXEL 3.01
#define PNG_OVERHEAD 65536.0
/* A decoded image sky: float RGB, 12 bytes a pixel. */
#define SKY_BYTES_PER_PIXEL 12.0
/* A deflection table being built beside the cache's (nodes, stencils, cells). */
#define TABLE_BUILD_BYTES (16.0 * 1048576)
/* The program, its libraries, the star field and the catalogue, thread
 * stacks as touched, allocator slack. */
#define FIXED_MARGIN (64.0 * 1048576)

double srv_memory_bound(const srv_app *app, srv_memory_part parts[SRV_MEMORY_PARTS])
{
    const srv_config *c = &app->cfg;
    const double png_max = (double)c->max_pixels * PNG_BYTES_PER_PIXEL + PNG_OVERHEAD;
    const int skies = c->data_dir[0] != '\0';
    long skies_in_use = SKY_KEEP_DECODED + app->slots + c->max_jobs; /* kept, plus one per render and job */
    if (skies_in_use > c->max_skies)
        skies_in_use = c->max_skies;
    const srv_memory_part p[SRV_MEMORY_PARTS] = {
        {"png cache", (double)c->cache_bytes},
        {"tables", (double)c->table_cache_bytes + app->slots * TABLE_BUILD_BYTES},
        {"renders", app->slots * (double)c->max_pixels * RENDER_BYTES_PER_PIXEL},
        /* a film answered at once (GET /v1/animation.webp): its frames pass one by one through the
         * render's buffers; its WebP grows to at most about a PNG's bytes for all its pixels */
        {"films", app->slots * (double)c->film_frame_pixels * PNG_BYTES_PER_PIXEL},
        {"jobs", (double)c->max_jobs * (double)c->max_pixels * RENDER_BYTES_PER_PIXEL},
        {"decoded skies", skies ? skies_in_use * (double)c->sky_max_pixels * SKY_BYTES_PER_PIXEL : 0},
        {"uploads",
         skies ? c->uploads * ((double)c->sky_max_bytes + c->sky_max_pixels * SKY_BYTES_PER_PIXEL) : 0},
        {"requests", (double)c->max_connections * (double)(c->connection_memory + c->max_body)},
        /* the star rays of the last few eyes, and one more a render (the largest star sky: the catalogue's
           bound) */
        {"star rays", sr_star_rays_bound(SR_BSC_MAX_STARS, app->slots)},
        {"replies not yet taken (traces, images)", (double)c->reply_bytes},
        /* an image larger than the whole budget is let through alone, holding it all */
        {"the one image past that", png_max > (double)c->reply_bytes ? png_max - (double)c->reply_bytes : 0},
        {"fixed", FIXED_MARGIN},
    };
    double sum = 0;
    for (int k = 0; k < SRV_MEMORY_PARTS; k++) {
        parts[k] = p[k];
        sum += p[k].bytes;
    }
    return sum;
}
