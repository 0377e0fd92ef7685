/* bench_motion.c — what a moving eye and light with a spectrum cost, in
 * one run: the per-pixel pass (the table cached) of one 1920x1080 frame
 * (r = 10 rg, fov 90 deg, default integrator and table_tolerance) for
 *   - a static eye and an orbiting one against the grid (a painted sky:
 *     the difference is the aberration per sample),
 *   - the uniform sky (a blackbody per sample at its shift), static and orbiting,
 *   - the embedded star field (point stars: the images found and drawn once
 *     per frame) against the grid, static and orbiting,
 * each the median of several runs, CPU time per pixel. Prints a markdown table.
 *
 * Run: build/bench_motion [--threads N] [--repeat N]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "symray_io.h"

#define WIDTH 1920
#define HEIGHT 1080

/* The warm pass of scene (its table built once first): CPU and wall seconds. */
static int time_pass(const sr_scene *scene, const sr_sky *sky, uint8_t *rgb, int threads, int repeat, double *cpu,
                     double *wall)
{
    sr_table_cache *cache = sr_table_cache_new(256u << 20);
    sr_render_control ctl = {.threads = threads, .tables = cache};
    int ok = cache && bench_warm_pass("bench_motion", scene, sky, rgb, &ctl, repeat, wall, cpu, NULL);
    sr_table_cache_free(cache);
    return ok;
}

int main(int argc, char **argv)
{
    int threads = 2, repeat = 5;
    if (bench_frame_args(argc, argv, "bench_motion", &threads, &repeat) != 0)
        return 2;
    char load_before[64], load_after[64];
    bench_load(load_before, sizeof load_before);
    sr_scene base;
    sr_scene_defaults(&base);
    base.camera.width = WIDTH;
    base.camera.height = HEIGHT;
    base.observer.r = 10;
    base.camera.fov = 90;
    sr_sky *grid = sr_sky_new_grid(), *uniform = sr_sky_new_uniform(), *stars = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)WIDTH * HEIGHT * 3);
    if (!grid || !uniform || !stars || !rgb)
        return 1;
    struct {
        const char *name;
        sr_sky_kind kind;
        const sr_sky *sky;
        sr_motion motion;
    } rows[] = {
        {"grid, static", SR_SKY_GRID, grid, SR_MOTION_STATIC},
        {"grid, orbit", SR_SKY_GRID, grid, SR_MOTION_ORBIT},
        {"uniform, static", SR_SKY_UNIFORM, uniform, SR_MOTION_STATIC},
        {"uniform, orbit", SR_SKY_UNIFORM, uniform, SR_MOTION_ORBIT},
        {"stars (points), static", SR_SKY_STARS, stars, SR_MOTION_STATIC},
        {"stars (points), orbit", SR_SKY_STARS, stars, SR_MOTION_ORBIT},
    };
    const int n = sizeof rows / sizeof rows[0];
    double cpu[8], wall[8];
    for (int q = 0; q < n; q++) {
        sr_scene s = base;
        s.sky.kind = rows[q].kind;
        s.observer.motion = rows[q].motion;
        if (!time_pass(&s, rows[q].sky, rgb, threads, repeat, &cpu[q], &wall[q]))
            return 1;
    }
    bench_load(load_after, sizeof load_after);
    const double px = (double)WIDTH * HEIGHT;
    printf("## bench_motion: %dx%d, r = 10 rg, fov 90 deg, %d threads, median of %d (%s before, %s after)\n\n", WIDTH,
           HEIGHT, threads, repeat, load_before, load_after);
    printf("| frame | pass wall | pass CPU | ns / pixel (CPU) | / grid, static |\n|---|---:|---:|---:|---:|\n");
    for (int q = 0; q < n; q++)
        printf("| %s | %.1f ms | %.1f ms | %.0f | %.2f |\n", rows[q].name, 1e3 * wall[q], 1e3 * cpu[q],
               1e9 * cpu[q] / px, cpu[q] / cpu[0]);
    sr_sky_free(grid);
    sr_sky_free(uniform);
    sr_sky_free(stars);
    free(rgb);
    return 0;
}
