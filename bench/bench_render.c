/* bench_render.c — whole frames, mode table against mode direct, in one run.
 *
 * The frame: 1920x1080, observer r = 20 rg, fov 60 deg, sky at infinity, the
 * embedded star sky, default integrator (the tracer issue's default method,
 * which meets the accuracy bar), default table_tolerance. Reports, wall time
 * on the threads asked for (default 2):
 *   - the cold table build (a fresh table every time),
 *   - the per-pixel pass with the table cached (sr_render, the table from a
 *     warm sr_table_cache),
 *   - the same with camera.samples = 2 (4 rays' worth of lookups per pixel),
 *   - PNG encode of the frame (on the same threads; bench_png compares encoders),
 *   - mode direct with the same integrator, timed on a fixed subsample of
 *     pixels (every 509th pixel in raster order) and scaled to the frame,
 * with the largest error against `exact` on that subsample for both modes
 * (in units of the bar 1e-8 max(1, 1e-5/delta) rad), and the ratios.
 * Each time is the median of several runs. Prints a markdown table.
 *
 * Run: build/bench_render [--threads N] [--repeat N]
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "symray_io.h"

#define WIDTH 1920
#define HEIGHT 1080
#define SUBSAMPLE_STRIDE 509 /* prime: the subsample does not line up with rows */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* CPU time of the whole process, all threads: on a shared machine wall time
 * also counts other people's work, CPU time much less so. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* The 1-minute load average (Linux), or -1. */
static double load_average(void)
{
    FILE *f = fopen("/proc/loadavg", "r");
    double load = -1;
    if (f) {
        if (fscanf(f, "%lf", &load) != 1)
            load = -1;
        fclose(f);
    }
    return load;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double angle_between(const double a[3], const double b[3])
{
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

static double bar(double delta)
{
    double w = 1e-5 / fabs(delta);
    return 1e-8 * (w > 1 ? w : 1);
}

static int fail(const char *what, const sr_error *err)
{
    fprintf(stderr, "bench_render: %s: %s %s\n", what, err->field, err->message);
    return 1;
}

int main(int argc, char **argv)
{
    int threads = 2, repeat = 5;
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--threads") == 0 && k + 1 < argc)
            threads = atoi(argv[++k]);
        else if (strcmp(argv[k], "--repeat") == 0 && k + 1 < argc)
            repeat = atoi(argv[++k]);
        else {
            fprintf(stderr, "usage: bench_render [--threads N] [--repeat N]\n");
            return 2;
        }
    }
    if (repeat < 1 || repeat > 100 || threads < 1)
        return 2;
    double *times = malloc((size_t)repeat * sizeof *times), *cpu = malloc((size_t)repeat * sizeof *cpu);
    const double load_before = load_average();

    sr_scene scene;
    sr_scene_defaults(&scene);
    scene.camera.width = WIDTH;
    scene.camera.height = HEIGHT;
    sr_error err = {0};
    sr_sky *sky = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)WIDTH * HEIGHT * 3);
    if (!sky || !rgb || !times || !cpu)
        return 1;

    /* the cold build: a new table each time */
    sr_table_spec spec;
    sr_table_spec_from_scene(&scene, &spec);
    sr_table_info info = {0};
    for (int r = 0; r < repeat; r++) {
        sr_table *t;
        double t0 = now(), c0 = cpu_now();
        if (sr_table_build(&spec, threads, &t, &err) != SR_OK)
            return fail("table build", &err);
        times[r] = now() - t0;
        cpu[r] = cpu_now() - c0;
        sr_table_get_info(t, &info);
        sr_table_free(t);
    }
    double build = median(times, repeat), build_cpu = median(cpu, repeat), build_best = times[0];

    /* the per-pixel pass: the table already in the cache */
    sr_table_cache *cache = sr_table_cache_new(64u << 20);
    sr_render_control ctl = {.threads = threads, .tables = cache};
    sr_render_stats stats;
    if (sr_render(&scene, sky, rgb, &ctl, &stats, &err) != SR_OK) /* warms the cache */
        return fail("render", &err);
    for (int r = 0; r < repeat; r++) {
        double t0 = now(), c0 = cpu_now();
        if (sr_render(&scene, sky, rgb, &ctl, &stats, &err) != SR_OK)
            return fail("render", &err);
        times[r] = now() - t0;
        cpu[r] = cpu_now() - c0;
    }
    double pass = median(times, repeat), pass_cpu = median(cpu, repeat), pass_best = times[0];
    long pass_rays = stats.rays;

    sr_scene super = scene;
    super.camera.samples = 2;
    uint8_t *rgb2 = malloc((size_t)WIDTH * HEIGHT * 3);
    for (int r = 0; r < repeat; r++) {
        double t0 = now();
        if (sr_render(&super, sky, rgb2, &ctl, &stats, &err) != SR_OK)
            return fail("render", &err);
        times[r] = now() - t0;
    }
    double pass_ss = median(times, repeat), pass_ss_best = times[0];
    free(rgb2);

    /* PNG encode of the frame, with its canonical scene */
    char *scene_json = sr_scene_to_json(&scene);
    size_t png_bytes = 0;
    for (int r = 0; r < repeat; r++) {
        sr_bytes png = {0};
        double t0 = now();
        if (sr_png_encode_rgb8_threads(rgb, WIDTH, HEIGHT, scene_json, threads, &png, &err) != SR_OK)
            return fail("png", &err);
        times[r] = now() - t0;
        png_bytes = png.len;
        free(png.data);
    }
    double encode = median(times, repeat), encode_best = times[0];
    free(scene_json);

    /* direct mode on the subsample, and both modes against exact there */
    sr_camera cam;
    if (sr_camera_from_scene(&scene, &cam, &err) != SR_OK)
        return fail("camera", &err);
    const long n_pixels = (long)WIDTH * HEIGHT, n_sub = (n_pixels + SUBSAMPLE_STRIDE - 1) / SUBSAMPLE_STRIDE;
    const sr_table *table = NULL;
    if (sr_table_acquire(cache, &spec, threads, &table, NULL, &err) != SR_OK)
        return fail("table", &err);
    sr_integration exact;
    sr_integration_defaults(&exact);
    exact.method = sr_method_find("exact");
    double direct_sub = 0, worst_direct = 0, worst_table = 0;
    long direct_steps = 0;
    for (int r = 0; r < (repeat < 3 ? repeat : 3); r++) {
        long steps = 0;
        double t0 = now();
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads) reduction(+ : steps)
        for (long k = 0; k < n_sub; k++) {
            long p = k * SUBSAMPLE_STRIDE;
            sr_ray_setup su = {.rg = scene.rg, .sky_radius = scene.sky.radius};
            memcpy(su.position, cam.position, sizeof su.position);
            sr_camera_direction(&cam, p % WIDTH + 0.5, p / WIDTH + 0.5, su.direction);
            sr_ray_result res;
            sr_trace_ray(&scene.integrator, &su, &res, NULL, NULL, NULL);
            steps += res.steps;
        }
        times[r] = now() - t0;
        direct_steps = steps;
    }
    direct_sub = median(times, repeat < 3 ? repeat : 3);
    for (long k = 0; k < n_sub; k++) {
        long p = k * SUBSAMPLE_STRIDE;
        sr_ray_setup su = {.rg = scene.rg, .sky_radius = scene.sky.radius};
        memcpy(su.position, cam.position, sizeof su.position);
        sr_camera_direction(&cam, p % WIDTH + 0.5, p / WIDTH + 0.5, su.direction);
        sr_ray_result d, e, t;
        sr_trace_ray(&scene.integrator, &su, &d, NULL, NULL, NULL);
        sr_trace_ray(&exact, &su, &e, NULL, NULL, NULL);
        sr_table_ray(table, su.position, su.direction, &t);
        if (e.status != SR_RAY_ESCAPED || fabs(e.delta) < 1e-6)
            continue;
        if (d.status == SR_RAY_ESCAPED)
            worst_direct = fmax(worst_direct, angle_between(d.sky, e.sky) / bar(e.delta));
        if (t.status == SR_RAY_ESCAPED)
            worst_table = fmax(worst_table, angle_between(t.sky, e.sky) / bar(e.delta));
    }
    sr_table_release(cache, table);
    double direct_frame = direct_sub * (double)n_pixels / n_sub;

    printf("## Render benchmark: mode table against mode direct\n\n");
    printf("%dx%d, observer r = 20 rg, fov 60 deg, sky at infinity (stars), %s / %s step / tau %g, "
           "table_tolerance %g; %d threads (OMP max %d), median of %d runs; load average %.2f before, "
           "%.2f after.\n\n",
           WIDTH, HEIGHT, scene.integrator.method->name, sr_step_policy_name(scene.integrator.step),
           scene.integrator.tau, scene.table_tolerance, threads, omp_get_max_threads(), repeat, load_before,
           load_average());
    printf("| what | wall, median | wall, best | notes |\n|---|---|---|---|\n");
    printf("| table build, cold | %.1f ms | %.1f ms | CPU %.1f ms; %ld rays (%ld nodes + %ld mid-point "
           "checks), %ld steps; error estimate %.2g rad |\n",
           build * 1e3, build_best * 1e3, build_cpu * 1e3, info.rays, info.nodes, info.intervals, info.steps,
           info.error);
    printf("| per-pixel pass, table cached | %.1f ms | %.1f ms | CPU %.1f ms = %.1f ns a pixel; %ld rays "
           "traced |\n",
           pass * 1e3, pass_best * 1e3, pass_cpu * 1e3, pass_cpu * 1e9 / n_pixels, pass_rays);
    printf("| per-pixel pass, samples = 2 | %.1f ms | %.1f ms | 4 lookups a pixel; no extra rays |\n",
           pass_ss * 1e3, pass_ss_best * 1e3);
    printf("| PNG encode (%d threads) | %.1f ms | %.1f ms | %.2f MB |\n", threads, encode * 1e3, encode_best * 1e3,
           png_bytes / 1e6);
    printf("| mode direct, whole frame | %.2f s | | scaled from %ld pixels (%.3f s), %.0f steps a ray |\n",
           direct_frame, n_sub, direct_sub, (double)direct_steps / n_sub);
    printf("\n| ratio (medians) | value |\n|---|---|\n");
    printf("| direct / table pass (cached) | %.0fx |\n", direct_frame / pass);
    printf("| direct / (cold build + pass) | %.0fx |\n", direct_frame / (build + pass));
    printf(
        "| worst error vs exact on the subsample, delta >= 1e-6 (1 = the bar) | table %.3g, direct %.3g |\n",
        worst_table, worst_direct);
    printf("\nTargets (wall, %d threads, median / best): per-pixel pass <= 100 ms (%s / %s); cold build <= "
           "60 ms (%s / %s); direct/table >= 30x (%s). CPU time / %d = %.1f ms pass, %.1f ms build: what an "
           "idle machine would give if the threads scale.\n",
           threads, pass <= 0.1 ? "met" : "NOT met", pass_best <= 0.1 ? "met" : "NOT met",
           build <= 0.06 ? "met" : "NOT met", build_best <= 0.06 ? "met" : "NOT met",
           direct_frame / (build + pass) >= 30 ? "met" : "NOT met", threads, pass_cpu * 1e3 / threads,
           build_cpu * 1e3 / threads);
    printf("\nCommand: build/bench_render --threads %d --repeat %d\n", threads, repeat);

    sr_table_cache_free(cache);
    sr_sky_free(sky);
    free(rgb);
    free(times);
    free(cpu);
    return 0;
}
