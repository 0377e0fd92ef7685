/* bench_pass.c — the 1080p per-pixel pass against its arithmetic floor, in
 * one run (issue 16: say what the floor is).
 *
 * The pass: sr_render of the default scene at 1920x1080 (observer r = 20 rg,
 * fov 60 deg, the embedded star sky) with the table cached, on one thread
 * (CPU time, median of --repeat) and on --threads (wall and CPU).
 *
 * The floor: what a pixel needs, and nothing else, in a loop over the
 * frame's pixels with no calls between the stages:
 *   direction  d = base + a right, normalised      3 fma, 3 mul, sqrt, div
 *   angle      n_r = d.e1, e2 = d - n_r e1, |e2|   6 fma, 3 mul, sqrt
 *   edge       t = sin eps / (1 + cos eps)          4 fma, div
 *   interval   u = ln t, a uniform cell             log, fma, convert
 *   polynomial degree 7 (Estrin)                    7 fma
 *   rotation   sky = cos(swept) e1 + sin(swept)/|e2| e2   sincos, div, 6 fma
 * (about 45 flops, 3 divides and 2 square roots, plus a log and a sincos),
 * each stage over a whole row before the next (the pixels' dependency chains
 * overlap, as in the table's batch), with libm's log and sincos; and apart,
 * the star sky's colour at each pixel's true sky point (sr_sky_sample: what
 * the sky kind costs; any renderer pays it) and the 8-bit store. Pass /
 * (floor + sky) says how far the pass is from what it must do. Prints a
 * markdown table.
 *
 * Run: build/bench_pass [--threads N] [--repeat N] [--pass-only]
 *
 * --pass-only: the pass alone on --threads, its CPU and wall, the fastest
 * and the median of --repeat, and a hash of the frame's bytes: the form to
 * alternate against another build's (the machine's speed drifts by up to
 * 2x within minutes, so compare two builds run turn about, and the hash
 * says whether they drew the same bytes).
 */
#define _GNU_SOURCE /* sincos */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"

#define WIDTH 1920
#define HEIGHT 1080
#define FLOOR_INTERVALS 138 /* the default table's */

typedef struct {
    double u0, inv_w, c[8];
} floor_interval;

/* One row of the floor: the stages above for W pixels, sky points into out,
 * stage by stage over the row (as the table's batch does: the pixels'
 * chains overlap), libm's log and sincos. */
static void floor_row(const sr_camera *cam, const double base[3], const double e1[3], double sin_bc, double cos_bc,
                      const floor_interval *iv, double u_lo, double inv_cell, double (*restrict out)[3])
{
    enum { W = WIDTH };
    static double d[W][3], e2[W][3], n_r[W], n_perp[W], u[W], swept[W];
    const double step = 2.0 * cam->tan_half_fov / cam->width;
    for (int i = 0; i < W; i++) {
        double a = (i + 0.5) * step - cam->tan_half_fov;
        for (int k = 0; k < 3; k++)
            d[i][k] = base[k] + a * cam->right[k];
        double inv = 1.0 / sqrt(d[i][0] * d[i][0] + d[i][1] * d[i][1] + d[i][2] * d[i][2]);
        for (int k = 0; k < 3; k++)
            d[i][k] *= inv;
        n_r[i] = d[i][0] * e1[0] + d[i][1] * e1[1] + d[i][2] * e1[2];
        for (int k = 0; k < 3; k++)
            e2[i][k] = d[i][k] - n_r[i] * e1[k];
        n_perp[i] = sqrt(e2[i][0] * e2[i][0] + e2[i][1] * e2[i][1] + e2[i][2] * e2[i][2]);
        double s = n_perp[i] * cos_bc + n_r[i] * sin_bc, c = n_perp[i] * sin_bc - n_r[i] * cos_bc;
        u[i] = fabs(s / (1.0 + c)) + 1e-300;
    }
    for (int i = 0; i < W; i++)
        u[i] = log(u[i]);
    for (int i = 0; i < W; i++) {
        long cell = (long)((u[i] - u_lo) * inv_cell);
        cell = cell < 0 ? 0 : cell >= FLOOR_INTERVALS ? FLOOR_INTERVALS - 1 : cell;
        const floor_interval *f = &iv[cell];
        double x = (u[i] - f->u0) * f->inv_w, x2 = x * x, x4 = x2 * x2;
        swept[i] = ((f->c[0] + f->c[1] * x) + (f->c[2] + f->c[3] * x) * x2) +
                   ((f->c[4] + f->c[5] * x) + (f->c[6] + f->c[7] * x) * x2) * x4;
    }
    for (int i = 0; i < W; i++) {
        double sn, cs;
        sincos(swept[i], &sn, &cs);
        sn = n_perp[i] > 0 ? sn / n_perp[i] : 0.0;
        for (int k = 0; k < 3; k++)
            out[i][k] = cs * e1[k] + sn * e2[i][k];
    }
}

static uint8_t to_byte(float v)
{
    return v > 0 ? v < 1 ? (uint8_t)(v * 255.0f + 0.5f) : 255 : 0;
}

/* The pass alone, repeat times on threads: fastest and median CPU and wall,
 * and the frame's FNV-1a hash. */
static int pass_only(const sr_scene *scene, const sr_sky *sky, uint8_t *rgb, sr_table_cache *cache, int threads,
                     int repeat)
{
    const sr_render_control ctl = {.threads = threads, .tables = cache};
    double w[100], c[100];
    if (!bench_pass_runs("bench_pass", scene, sky, rgb, &ctl, repeat, w, c, NULL))
        return 1;
    uint64_t h = 1469598103934665603u;
    for (long i = 0; i < (long)WIDTH * HEIGHT * 3; i++)
        h = (h ^ rgb[i]) * 1099511628211u;
    double wmin = w[0], cmin = c[0];
    for (int r = 1; r < repeat; r++) {
        wmin = w[r] < wmin ? w[r] : wmin;
        cmin = c[r] < cmin ? c[r] : cmin;
    }
    printf("pass, %d thread(s), %d runs: CPU fastest %.1f ms, median %.1f ms; wall fastest %.1f ms, median %.1f ms; "
           "frame hash %016llx\n",
           threads, repeat, 1e3 * cmin, 1e3 * bench_median(c, (size_t)repeat), 1e3 * wmin,
           1e3 * bench_median(w, (size_t)repeat), (unsigned long long)h);
    return 0;
}

int main(int argc, char **argv)
{
    int threads = 2, repeat = 5, only = 0, n = 0;
    for (int k = 0; k < argc; k++) /* --pass-only, then the frame benches' common flags */
        if (k > 0 && strcmp(argv[k], "--pass-only") == 0)
            only = 1;
        else
            argv[n++] = argv[k];
    if (bench_frame_args(n, argv, "bench_pass", &threads, &repeat) != 0) {
        fprintf(stderr, "       and --pass-only: the pass alone, fastest and median, and the frame's hash\n");
        return 2;
    }
    const long pixels = (long)WIDTH * HEIGHT;
    sr_scene scene;
    sr_scene_defaults(&scene);
    scene.camera.width = WIDTH;
    scene.camera.height = HEIGHT;
    sr_sky *sky = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)pixels * 3);
    double(*sky_pt)[3] = malloc((size_t)pixels * sizeof *sky_pt);
    int *escaped = malloc((size_t)pixels * sizeof *escaped);
    double *w = malloc((size_t)repeat * sizeof *w), *c = malloc((size_t)repeat * sizeof *c);
    sr_table_cache *cache = sr_table_cache_new(64u << 20);
    sr_error err = {0};
    if (!sky || !rgb || !sky_pt || !escaped || !w || !c || !cache)
        return 1;
    if (only) {
        const int rc = pass_only(&scene, sky, rgb, cache, threads, repeat);
        sr_table_cache_free(cache);
        sr_sky_free(sky);
        free(rgb), free(sky_pt), free(escaped), free(w), free(c);
        return rc;
    }

    /* the pass, table cached: one thread (CPU), then N (wall, CPU) */
    double pass1 = 0, passn = 0, passn_cpu = 0;
    for (int pass = 0; pass < 2; pass++) {
        sr_render_control ctl = {.threads = pass ? threads : 1, .tables = cache};
        double wall, cpu;
        if (!bench_warm_pass("bench_pass", &scene, sky, rgb, &ctl, repeat, &wall, &cpu, NULL))
            return 1;
        if (pass == 0) {
            pass1 = cpu;
        } else {
            passn = wall;
            passn_cpu = cpu;
        }
    }

    /* each pixel's true sky point (through the table's public form), for the sky's share */
    sr_camera cam;
    if (sr_camera_from_scene(&scene, &cam, &err) != SR_OK)
        return 1;
    sr_table_spec spec;
    sr_table_spec_from_scene(&scene, &spec);
    const sr_table *table = NULL;
    if (sr_table_acquire(cache, &spec, threads, &table, NULL, &err) != SR_OK)
        return 1;
    sr_table_info info;
    sr_table_get_info(table, &info);
    for (int j = 0; j < HEIGHT; j++)
        for (int i = 0; i < WIDTH; i++) {
            double d[3];
            sr_ray_result res;
            sr_camera_direction(&cam, i + 0.5, j + 0.5, d);
            sr_table_ray(table, cam.position, d, &res);
            long p = (long)j * WIDTH + i;
            escaped[p] = res.status == SR_RAY_ESCAPED;
            memcpy(sky_pt[p], res.sky, sizeof sky_pt[p]);
        }
    sr_table_release(cache, table);

    /* the floor's geometry: the default table's size, a smooth polynomial per interval */
    floor_interval iv[FLOOR_INTERVALS];
    double e1[3], r0 = sqrt(cam.position[0] * cam.position[0] + cam.position[1] * cam.position[1] +
                            cam.position[2] * cam.position[2]);
    for (int k = 0; k < 3; k++)
        e1[k] = cam.position[k] / r0;
    const double u_lo = -33, inv_cell = FLOOR_INTERVALS / 36.0;
    for (int k = 0; k < FLOOR_INTERVALS; k++) {
        iv[k].u0 = u_lo + k / inv_cell;
        iv[k].inv_w = inv_cell;
        for (int m = 0; m < 8; m++)
            iv[k].c[m] = (m == 0 ? 3.0 - 0.2 * k : -1.0) / (1 + m * m);
    }
    double(*row)[3] = malloc((size_t)WIDTH * sizeof *row), sink = 0;
    for (int r = 0; r < repeat; r++) {
        double c0 = bench_cpu_seconds();
        for (int j = 0; j < HEIGHT; j++) {
            double base[3], b = cam.tan_half_fov * ((double)HEIGHT / WIDTH) * (1.0 - 2.0 * (j + 0.5) / HEIGHT);
            for (int k = 0; k < 3; k++)
                base[k] = cam.forward[k] + b * cam.up[k];
            floor_row(&cam, base, e1, sin(info.beta_c), cos(info.beta_c), iv, u_lo, inv_cell, row);
            sink += row[j % WIDTH][0];
        }
        c[r] = bench_cpu_seconds() - c0;
    }
    double floor_geom = bench_median(c, (size_t)repeat);
    /* the sky's colour and the store, for the escaped pixels, on one thread */
    for (int r = 0; r < repeat; r++) {
        double c0 = bench_cpu_seconds();
        for (long p = 0; p < pixels; p++) {
            float px[3] = {0, 0, 0};
            if (escaped[p])
                sr_sky_sample(sky, sky_pt[p], px);
            for (int k = 0; k < 3; k++)
                rgb[3 * p + k] = to_byte(px[k]);
        }
        c[r] = bench_cpu_seconds() - c0;
    }
    double sky_cost = bench_median(c, (size_t)repeat);

    char date[64], machine[160], load[96], build[96];
    bench_date(date, sizeof date);
    bench_machine(machine, sizeof machine);
    bench_build(build, sizeof build);
    bench_load(load, sizeof load);
    const double ns = 1e9 / pixels;
    printf("## bench_pass: the %dx%d per-pixel pass (table cached) against its floor, median of %d\n\n", WIDTH,
           HEIGHT, repeat);
    printf("%s; %s; %s; %s\n\n", date, machine, build, load);
    printf("| what | CPU ms | ns a pixel |\n|---|---:|---:|\n");
    printf("| pass, 1 thread | %.1f | %.1f |\n", 1e3 * pass1, pass1 * ns);
    printf("| pass, %d threads: wall %.1f ms | %.1f | %.1f |\n", threads, 1e3 * passn, 1e3 * passn_cpu,
           passn_cpu * ns);
    printf("| floor: direction, angle, interval, polynomial, rotation | %.1f | %.1f |\n", 1e3 * floor_geom,
           floor_geom * ns);
    printf("| floor: the star sky's colour and the 8-bit store | %.1f | %.1f |\n", 1e3 * sky_cost, sky_cost * ns);
    printf("| floor, all | %.1f | %.1f |\n", 1e3 * (floor_geom + sky_cost), (floor_geom + sky_cost) * ns);
    printf("\npass / floor (1 thread, CPU): %.2f; the sky's share of the floor: %.0f %%; target pass <= 50 ms wall on "
           "%d threads: %.1f ms (%s). (checksum %.3g)\n",
           pass1 / (floor_geom + sky_cost), 100 * sky_cost / (floor_geom + sky_cost), threads, 1e3 * passn,
           passn <= 0.05 ? "met" : "missed", sink);
    free(row);
    free(rgb);
    free(sky_pt);
    free(escaped);
    free(w);
    free(c);
    sr_table_cache_free(cache);
    sr_sky_free(sky);
    return 0;
}
