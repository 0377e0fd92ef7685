/* bench_growth.c — how a frame's cost grows (issue 16, item 5), in one run:
 * against pixels, zoom depth, the eye's distance and samples per pixel.
 *
 * Every row is the default scene (observer r = 20 rg on the equator, fov 60
 * deg, the embedded star sky, default integrator and table tolerance, mode
 * table) changed in one thing, and reports two frames, each the median of
 * --repeat runs on --threads (default 2):
 *   - cold: a new table cache, so the observer's table is built, then drawn;
 *   - pass: the per-pixel pass with the table cached (what a second request
 *     for the same eye costs);
 * with the table's nodes (both sides of the shadow's edge) and the rays and
 * steps its build traced. The four sweeps:
 *   pixels   256x256 .. 3840x2160 (the pass is the pixels; the table is not);
 *   zoom     ladder rungs 0..6 at 640x360 (sr_ladder_scene: each rung
 *            centres the next image order, so the table must resolve ever
 *            finer deflections near the edge: nodes grow);
 *   distance observer r = 1.01 .. 1e6 rg at 640x360 (the build's rays are
 *            longer near the hole and far from it; the step grows with r);
 *   samples  camera.samples 1..4 at 640x360 (n x n lookups a pixel).
 * Prints markdown tables (the README's "How cost grows" quotes them).
 *
 * Run: build/bench_growth [--threads N] [--repeat N]
 */
#include <stdio.h>
#include <stdlib.h>

#include "bench.h"

static int row(const char *label, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb, int threads, int repeat)
{
    bench_frame_timing t = {0};
    if (!bench_frames("bench_growth", scene, sky, rgb, threads, repeat, &t))
        return 0;
    const double px = (double)scene->camera.width * scene->camera.height;
    const double samples = px * scene->camera.samples * scene->camera.samples;
    printf("| %s | %.0f k | %.1f ms | %.1f ms | %.0f | %ld + %ld | %ld / %.2f M |\n", label, px / 1e3, 1e3 * t.cold,
           1e3 * t.pass, 1e9 * t.pass_cpu / samples, t.info.nodes, t.info.capture_nodes, t.info.rays,
           t.info.steps / 1e6);
    fflush(stdout);
    return 1;
}

static void header(const char *what)
{
    printf("\n| %s | pixels | cold | pass | ns / sample (pass CPU) | table nodes (escape + capture) | build rays / "
           "steps |\n|---|---:|---:|---:|---:|---:|---:|\n",
           what);
}

int main(int argc, char **argv)
{
    int threads = 2, repeat = 3;
    int rc = bench_frame_args(argc, argv, "bench_growth", &threads, &repeat);
    if (rc)
        return rc;
    char load_before[64], load_after[64], build[128];
    bench_load(load_before, sizeof load_before);
    bench_build(build, sizeof build);
    sr_sky *sky = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)3840 * 2160 * 3);
    if (!sky || !rgb)
        return 1;
    sr_scene base;
    sr_scene_defaults(&base);
    printf("## bench_growth: %d threads, median of %d (%s)\n", threads, repeat, build);

    static const int sizes[][2] = {{256, 256}, {512, 512}, {1024, 1024}, {1920, 1080}, {3840, 2160}};
    header("size");
    for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++) {
        sr_scene s = base;
        s.camera.width = sizes[k][0];
        s.camera.height = sizes[k][1];
        char label[32];
        snprintf(label, sizeof label, "%dx%d", sizes[k][0], sizes[k][1]);
        if (!row(label, &s, sky, rgb, threads, repeat))
            return 1;
    }

    header("ladder rung");
    for (int k = 0; k <= 6; k++) {
        sr_scene s;
        sr_ladder_rung rung;
        sr_error err = {0};
        if (sr_ladder_scene(&base, k, &s, &rung, &err) != SR_OK) {
            fprintf(stderr, "bench_growth: rung %d: %s\n", k, err.message);
            return 1;
        }
        char label[32];
        snprintf(label, sizeof label, "%d", k);
        if (!row(label, &s, sky, rgb, threads, repeat))
            return 1;
    }

    static const double distances[] = {1.01, 1.1, 1.5, 3, 10, 100, 1e3, 1e4, 1e6};
    header("observer r (rg)");
    for (size_t k = 0; k < sizeof distances / sizeof *distances; k++) {
        sr_scene s = base;
        s.observer.r = distances[k];
        sr_scene_sync_follows(&s);
        char label[32];
        snprintf(label, sizeof label, "%g", distances[k]);
        if (!row(label, &s, sky, rgb, threads, repeat))
            return 1;
    }

    header("samples");
    for (int n = 1; n <= 4; n++) {
        sr_scene s = base;
        s.camera.samples = n;
        char label[32];
        snprintf(label, sizeof label, "%d x %d", n, n);
        if (!row(label, &s, sky, rgb, threads, repeat))
            return 1;
    }
    bench_load(load_after, sizeof load_after);
    printf("\n(%s before, %s after)\n", load_before, load_after);
    sr_sky_free(sky);
    free(rgb);
    return 0;
}
