/* bench_film.c — issue 15's film benchmarks in one run: 640x360, 300
 * frames, the embedded star sky, default integrator and table tolerance,
 * WebP lossy at animation.quality 80 (libwebp method 2, one encoding
 * thread), renders on the threads asked for (default 2):
 *   - orbit at 6 rg (one table serves every frame: only the eye's place and
 *     velocity change), target <= 10 s;
 *   - infall from 20 rg to 1.1 rg (a new table every frame), <= 30 s;
 *   - zoom from rung 3 to 5 (one table), <= 10 s.
 * Each film is rendered frame by frame as sr_render_film does (frame
 * scene, render, encode), timing where the time goes: the frames whose
 * render built a table, the pixel passes of the others, and the encoding.
 * Prints a markdown table, each total against its target.
 *
 * Run: build/bench_film [--threads N] [--frames N]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "symray_io.h"

#define WIDTH 640
#define HEIGHT 360

typedef struct {
    const char *name;
    sr_film_path path;
    double r, to_r, target;
} film_case;

static const film_case CASES[] = {
    {"orbit at 6 rg", SR_FILM_ORBIT, 6, 0, 10},
    {"infall 20 -> 1.1 rg", SR_FILM_INFALL, 20, 1.1, 30},
    {"zoom rung 3 -> 5", SR_FILM_ZOOM, 20, 0, 10},
};

typedef struct {
    double tables, passes, encoding, total;
    int built;
    size_t bytes;
} film_timing;

static int run(const film_case *fc, int frames, int threads, const sr_sky *sky, uint8_t *rgb, film_timing *out)
{
    sr_scene film;
    sr_scene_defaults(&film);
    film.camera.width = WIDTH;
    film.camera.height = HEIGHT;
    film.observer.r = fc->r;
    film.animation.path = fc->path;
    film.animation.frames = frames;
    if (fc->to_r > 0) {
        film.animation.to_r = fc->to_r;
        film.animation.to_r_given = 1;
    }
    sr_error err = {0};
    sr_webp_film *enc = NULL;
    sr_table_cache *cache = sr_table_cache_new(64u << 20);
    sr_render_control ctl = {.threads = threads, .tables = cache};
    memset(out, 0, sizeof *out);
    double t_all = bench_wall_seconds();
    if (!cache || sr_webp_film_begin(WIDTH, HEIGHT, film.animation.fps, film.animation.quality, 0, &enc, &err) != SR_OK)
        return 0;
    for (int k = 0; k < frames; k++) {
        sr_scene frame;
        sr_render_stats st = {0};
        if (sr_film_frame(&film, k, &frame, &err) != SR_OK)
            break;
        double t0 = bench_wall_seconds();
        if (sr_render(&frame, sky, rgb, &ctl, &st, &err) != SR_OK)
            break;
        double t1 = bench_wall_seconds();
        if (sr_webp_film_add(enc, rgb, &err) != SR_OK)
            break;
        double t2 = bench_wall_seconds();
        if (st.table_nodes > 0 && !st.table_cached) {
            out->tables += t1 - t0;
            out->built++;
        } else {
            out->passes += t1 - t0;
        }
        out->encoding += t2 - t1;
    }
    sr_bytes webp = {0};
    double t3 = bench_wall_seconds();
    int ok = err.kind == SR_ERR_NONE && sr_webp_film_finish(enc, &webp, &err) == SR_OK;
    out->encoding += bench_wall_seconds() - t3;
    out->total = bench_wall_seconds() - t_all;
    out->bytes = webp.len;
    free(webp.data);
    sr_table_cache_free(cache);
    if (!ok)
        fprintf(stderr, "bench_film: %s: %s\n", fc->name, err.message);
    return ok;
}

int main(int argc, char **argv)
{
    int threads = 2, frames = 300;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--threads") == 0 && k + 1 < argc)
            threads = atoi(argv[++k]);
        else if (strcmp(argv[k], "--frames") == 0 && k + 1 < argc)
            frames = atoi(argv[++k]);
        else {
            fprintf(stderr, "usage: bench_film [--threads N] [--frames N]\n");
            return 2;
        }
    }
    if (threads < 1 || frames < 2 || frames > SR_FILM_MAX_FRAMES)
        return 2;
    char load_before[64], load_after[64];
    bench_load(load_before, sizeof load_before);
    sr_sky *sky = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)WIDTH * HEIGHT * 3);
    if (!sky || !rgb)
        return 1;
    film_timing t[3];
    for (int c = 0; c < 3; c++)
        if (!run(&CASES[c], frames, threads, sky, rgb, &t[c]))
            return 1;
    bench_load(load_after, sizeof load_after);
    printf("## bench_film: %dx%d, %d frames, WebP lossy q80 (method 2, one encoding thread), %d render threads "
           "(%s before, %s after)\n\n",
           WIDTH, HEIGHT, frames, threads, load_before, load_after);
    printf("| film | total | target | tables built | their frames | pixel passes | encoding | bytes |\n"
           "|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (int c = 0; c < 3; c++)
        printf("| %s | %.2f s | %s %.0f s | %d | %.2f s | %.2f s | %.2f s | %zu |\n", CASES[c].name, t[c].total,
               t[c].total <= CASES[c].target * frames / 300.0 ? "met," : "missed,", CASES[c].target * frames / 300.0,
               t[c].built, t[c].tables, t[c].passes, t[c].encoding, t[c].bytes);
    sr_sky_free(sky);
    free(rgb);
    return 0;
}
