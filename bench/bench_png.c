/* bench_png.c — PNG encoding of a 1080p frame: symray's encoder against
 * libpng's own path, in one run (issue 16's encode target).
 *
 * The frames: 1920x1080 renders of the default scene (observer r = 20 rg,
 * fov 60 deg, the embedded star sky, table mode) and of the same camera
 * with the four-color and grid skies. For each frame, the time (median of
 * --repeat runs; wall and CPU of the process) and the bytes of:
 *   - libpng's default path: png_write_row with libpng's default level (6)
 *     and its adaptive choice among all five filters,
 *   - libpng's path at the settings symray used before the strips (level 1,
 *     the NONE/SUB/UP filters): the size target is 1.1x of these bytes,
 *   - sr_png_encode_rgb8_threads on 1 and on --threads threads,
 * and that each PNG decodes to the frame's pixels. --sweep adds, for the
 * default frame, libpng's path over zlib levels x filter sets x strategies
 * (how the level and filters were chosen). The target: <= 12 ms wall on 2
 * threads at <= 1.1x the bytes of the level-1 path.
 *
 * Run: build/bench_png [--threads N] [--repeat N] [--sweep]
 */
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

#include "bench.h"
#include "symray_io.h"

#define WIDTH 1920
#define HEIGHT 1080
#define TARGET_MS 12.0
#define TARGET_SIZE_RATIO 1.1

typedef struct {
    uint8_t *p;
    size_t len, cap;
} membuf;

static void mem_write(png_structp png, png_bytep d, size_t n)
{
    membuf *b = png_get_io_ptr(png);
    if (b->len + n > b->cap) {
        b->cap = 2 * (b->len + n);
        b->p = realloc(b->p, b->cap);
        if (!b->p)
            png_error(png, "out of memory");
    }
    memcpy(b->p + b->len, d, n);
    b->len += n;
}

static void mem_flush(png_structp png) { (void)png; }

/* libpng's row-by-row path at a level, filter set and zlib strategy (level
 * < 0: libpng's defaults for all three). Returns the byte count, 0 on error. */
static size_t libpng_encode(const uint8_t *rgb, int w, int h, int level, int filters, int strategy)
{
    membuf b = {0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    size_t n = 0;
    if (info && !setjmp(png_jmpbuf(png))) {
        png_set_write_fn(png, &b, mem_write, mem_flush);
        png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                     PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        if (level >= 0) {
            png_set_compression_level(png, level);
            png_set_filter(png, PNG_FILTER_TYPE_BASE, filters);
            png_set_compression_strategy(png, strategy);
        }
        png_write_info(png, info);
        for (int j = 0; j < h; j++)
            png_write_row(png, rgb + (size_t)j * (size_t)w * 3);
        png_write_end(png, info);
        n = b.len;
    }
    png_destroy_write_struct(&png, &info);
    free(b.p);
    return n;
}

typedef struct {
    double wall_ms, cpu_ms;
    size_t bytes;
} encode_time;

typedef struct {
    const uint8_t *rgb;
    int level, filters, strategy; /* libpng's path */
    int threads;                  /* symray's encoder (0: libpng's path) */
    const char *scene_json;
    uint8_t *last;                /* symray's encoder: the last PNG, for the decode check */
    size_t last_len;
} encode_job;

static size_t run_job(encode_job *job)
{
    if (!job->threads)
        return libpng_encode(job->rgb, WIDTH, HEIGHT, job->level, job->filters, job->strategy);
    sr_bytes png = {0};
    sr_error err = {0};
    if (sr_png_encode_rgb8_threads(job->rgb, WIDTH, HEIGHT, job->scene_json, job->threads, &png, &err) != SR_OK) {
        fprintf(stderr, "bench_png: %s\n", err.message);
        free(png.data);
        return 0;
    }
    free(job->last);
    job->last = png.data;
    job->last_len = png.len;
    return png.len;
}

static int time_job(encode_job *job, int repeat, encode_time *out)
{
    double w[100], c[100];
    for (int r = 0; r < repeat; r++) {
        double t0 = bench_wall_seconds(), c0 = bench_process_cpu_seconds();
        out->bytes = run_job(job);
        w[r] = bench_wall_seconds() - t0;
        c[r] = bench_process_cpu_seconds() - c0;
        if (!out->bytes)
            return 0;
    }
    out->wall_ms = 1e3 * bench_median(w, (size_t)repeat);
    out->cpu_ms = 1e3 * bench_median(c, (size_t)repeat);
    return 1;
}

/* 1 if the PNG decodes to exactly the 8-bit frame. */
static int decodes_to(const uint8_t *png, size_t len, const uint8_t *rgb)
{
    float *back = NULL;
    int w = 0, h = 0;
    sr_error err = {0};
    if (sr_png_decode_rgbf(png, len, WIDTH, (long)WIDTH * HEIGHT, &back, &w, &h, &err) != SR_OK)
        return 0;
    int same = w == WIDTH && h == HEIGHT;
    for (size_t i = 0; same && i < (size_t)WIDTH * HEIGHT * 3; i++)
        same = (int)(back[i] * 255.0f + 0.5f) == rgb[i];
    free(back);
    return same;
}

static void sweep(const uint8_t *rgb, int repeat)
{
    static const struct {
        const char *name;
        int mask;
    } filters[] = {{"none", PNG_FILTER_NONE}, {"sub", PNG_FILTER_SUB}, {"up", PNG_FILTER_UP},
                   {"paeth", PNG_FILTER_PAETH}, {"fast (none/sub/up)", PNG_FAST_FILTERS},
                   {"all five", PNG_ALL_FILTERS}};
    static const struct {
        const char *name;
        int z;
    } strategies[] = {{"default", Z_DEFAULT_STRATEGY}, {"filtered", Z_FILTERED}, {"rle", Z_RLE}};
    static const int levels[] = {1, 2, 3, 6};
    printf("\n### libpng's path: level x filters x strategy (default frame, 1 thread)\n\n");
    printf("| level | filters | strategy | CPU ms | bytes |\n|---:|---|---|---:|---:|\n");
    for (size_t l = 0; l < sizeof levels / sizeof *levels; l++)
        for (size_t f = 0; f < sizeof filters / sizeof *filters; f++)
            for (size_t s = 0; s < sizeof strategies / sizeof *strategies; s++) {
                if (strategies[s].z == Z_RLE && levels[l] != 1)
                    continue; /* rle ignores the level */
                encode_job job = {.rgb = rgb, .level = levels[l], .filters = filters[f].mask,
                                  .strategy = strategies[s].z};
                encode_time t;
                if (!time_job(&job, repeat, &t))
                    continue;
                printf("| %d | %s | %s | %.1f | %zu |\n", levels[l], filters[f].name, strategies[s].name, t.cpu_ms,
                       t.bytes);
                fflush(stdout);
            }
}

int main(int argc, char **argv)
{
    int threads = 2, repeat = 9, do_sweep = 0;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--threads") == 0 && k + 1 < argc)
            threads = atoi(argv[++k]);
        else if (strcmp(argv[k], "--repeat") == 0 && k + 1 < argc)
            repeat = atoi(argv[++k]);
        else if (strcmp(argv[k], "--sweep") == 0)
            do_sweep = 1;
        else {
            fprintf(stderr, "usage: bench_png [--threads N] [--repeat N] [--sweep]\n");
            return 2;
        }
    }
    if (repeat < 1 || repeat > 100 || threads < 1 || threads > 64)
        return 2;
    char date[64], machine[160], load[96], build[96];
    bench_date(date, sizeof date);
    bench_machine(machine, sizeof machine);
    bench_build(build, sizeof build);

    struct {
        const char *name;
        sr_sky *(*make)(void);
    } frames[] = {{"stars (default)", sr_sky_new_stars}, {"four-color", sr_sky_new_four_color},
                  {"grid", sr_sky_new_grid}};
    const int n_frames = (int)(sizeof frames / sizeof *frames);
    uint8_t *rgb[3];
    sr_scene scene;
    sr_scene_defaults(&scene);
    scene.camera.width = WIDTH;
    scene.camera.height = HEIGHT;
    char *scene_json = sr_scene_to_json(&scene);
    sr_table_cache *cache = sr_table_cache_new(64u << 20);
    for (int f = 0; f < n_frames; f++) {
        sr_sky *sky = frames[f].make();
        rgb[f] = malloc((size_t)WIDTH * HEIGHT * 3);
        sr_render_control ctl = {.threads = threads, .tables = cache};
        sr_render_stats stats;
        sr_error err = {0};
        if (!sky || !rgb[f] || sr_render(&scene, sky, rgb[f], &ctl, &stats, &err) != SR_OK) {
            fprintf(stderr, "bench_png: render: %s\n", err.message);
            return 1;
        }
        sr_sky_free(sky);
    }
    sr_table_cache_free(cache);

    printf("## bench_png: %dx%d frames, %d threads, median of %d\n\n", WIDTH, HEIGHT, threads, repeat);
    printf("%s; %s; %s\n\n", date, machine, build);
    printf("| frame | encoder | wall ms | CPU ms | bytes | size / level-1 path | decodes to the frame |\n");
    printf("|---|---|---:|---:|---:|---:|---|\n");
    int ok = 1;
    double main_ms = 0, main_ratio = 0;
    for (int f = 0; f < n_frames; f++) {
        encode_job jobs[4] = {
            {.rgb = rgb[f], .level = -1},
            {.rgb = rgb[f], .level = 1, .filters = PNG_FAST_FILTERS, .strategy = Z_DEFAULT_STRATEGY},
            {.rgb = rgb[f], .threads = 1, .scene_json = scene_json},
            {.rgb = rgb[f], .threads = threads, .scene_json = scene_json},
        };
        char names[4][64] = {"libpng defaults (level 6, all filters)", "libpng, level 1, none/sub/up",
                             "symray, 1 thread", ""};
        snprintf(names[3], sizeof names[3], "symray, %d threads", threads);
        encode_time t[4];
        int same[4] = {1, 1, 1, 1};
        for (int j = 0; j < 4; j++) {
            if (!time_job(&jobs[j], repeat, &t[j]))
                return 1;
            if (jobs[j].threads) /* the pixels back, and the same bytes on any thread count */
                same[j] = decodes_to(jobs[j].last, jobs[j].last_len, rgb[f]) &&
                          (j == 2 || (jobs[j].last_len == jobs[2].last_len &&
                                      memcmp(jobs[j].last, jobs[2].last, jobs[2].last_len) == 0));
            ok = ok && same[j];
        }
        for (int j = 0; j < 4; j++) {
            double ratio = (double)t[j].bytes / (double)t[1].bytes;
            printf("| %s | %s | %.1f | %.1f | %zu | %.3f | %s |\n", frames[f].name, names[j], t[j].wall_ms,
                   t[j].cpu_ms, t[j].bytes, ratio,
                   !jobs[j].threads ? "-" : !same[j] ? "NO" : j == 3 ? "yes, the 1-thread bytes" : "yes");
            if (f == 0 && j == 3)
                main_ms = t[j].wall_ms, main_ratio = ratio;
        }
        for (int j = 0; j < 4; j++)
            free(jobs[j].last);
    }
    bench_load(load, sizeof load);
    printf("\nTarget (default frame, %d threads): <= %.0f ms wall: %.1f ms (%s); <= %.1fx the level-1 path's "
           "bytes: %.3fx (%s). %s.\n",
           threads, TARGET_MS, main_ms, main_ms <= TARGET_MS ? "met" : "missed", TARGET_SIZE_RATIO, main_ratio,
           main_ratio <= TARGET_SIZE_RATIO ? "met" : "missed", load);
    if (do_sweep)
        for (int f = 0; f < n_frames; f++) {
            printf("\n#### %s\n", frames[f].name);
            sweep(rgb[f], repeat);
        }
    for (int f = 0; f < n_frames; f++)
        free(rgb[f]);
    free(scene_json);
    return ok ? 0 : 1;
}
