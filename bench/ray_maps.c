/* ray_maps.c — a camera's per-pixel sky points from the closed form, as raw
 * data, and the cost and sky error of the scene's integrator tracing every
 * pixel in direct mode on one thread, for the ray comparison with GYOTO
 * (bench/gyoto_ray.sh). Not a test: the comparison's numbers are computed by
 * the script from what this writes and prints.
 *
 * The scene: symray's defaults with the assignments given (the CLI's
 * `--set` and the query's field names, e.g. observer.r=20 sky.radius=1000
 * integrator.method=kahanli8-grouped; a lone "--set" before one is
 * skipped). One sample per pixel (its centre), whatever camera.samples says.
 *
 *   ray_maps maps OUT [FIELD=VALUE]...
 *     writes OUT: doubles, native byte order, [field][row][col] with rows
 *     top first; fields fate (the sr_ray_status of `exact`: 0 escaped, 1
 *     captured, 4 undecided), sky x, y, z (`exact`'s unit vector to where
 *     the ray meets the sky sphere, in the hole's Cartesian axes; NaN unless
 *     escaped), direction x, y, z (the ray's unit direction at the eye in
 *     the static frame, the one it is traced along), b (impact parameter)
 *     and swept (exact's in-plane angle, NaN unless escaped).
 *   ray_maps time REPEAT [--stride STRIDE] [FIELD=VALUE]...
 *     traces every pixel's ray (every STRIDE-th pixel each way, from the
 *     top-left one) with the scene's integrator (sr_trace_ray, as mode
 *     direct does) REPEAT times on this one thread and prints one line
 *     of key=value pairs: the thread CPU µs per ray (median and fastest
 *     pass; the closed form is computed before, untimed), the largest,
 *     median and 99th-percentile sky error against `exact` (rad) over the
 *     rays both call escaped and the worst one's pixel, the fate
 *     disagreements, and steps and evaluations per ray.
 *
 * Owns nothing the library does not: every answer comes from the public API
 * (sr_camera_direction, sr_observer_frame_direction, sr_trace_ray), as the
 * renderer asks it for one sample per pixel in mode direct. Must not reach
 * into src/core's private headers: the bench measures what a caller gets.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "symray.h"
#include "symray_io.h"

enum { F_FATE, F_SX, F_SY, F_SZ, F_DX, F_DY, F_DZ, F_B, F_SWEPT, FIELDS };

/* Every pixel's ray, centres only, rows top first: the setup (its direction
 * the static-frame one, as a traced sample starts it) into su[y * w + x]. */
static sr_ray_setup *pixel_rays(const sr_scene *s)
{
    const int w = s->camera.width, h = s->camera.height;
    sr_ray_setup *su = malloc((size_t)w * h * sizeof *su), base;
    sr_camera cam;
    sr_observer_frame frame;
    sr_error err = {0};
    if (!su || sr_camera_from_scene(s, &cam, &err) != SR_OK) {
        fprintf(stderr, "ray_maps: %s\n", su ? err.message : "out of memory");
        free(su);
        return NULL;
    }
    sr_ray_setup_from_scene(s, &cam, &base);
    sr_observer_frame_from_scene(s, &frame);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double d[3];
            sr_ray_setup *r = &su[(size_t)y * w + x];
            sr_camera_direction(&cam, x + 0.5, y + 0.5, d);
            *r = base;
            if (cam.moving) /* the eye's frame to the static one, as the renderer's traced samples do */
                sr_observer_frame_direction(&frame, d, r->direction);
            else
                memcpy(r->direction, d, sizeof d);
        }
    return su;
}

/* exact's answer for every ray (the reference both subcommands compare with). */
static sr_ray_result *exact_rays(const sr_ray_setup *su, size_t n)
{
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    sr_ray_result *res = malloc(n * sizeof *res);
    for (size_t i = 0; res && i < n; i++)
        if (sr_trace_ray(&ex, &su[i], &res[i], NULL, NULL, NULL) != SR_OK)
            return fprintf(stderr, "ray_maps: exact failed on ray %zu\n", i), free(res), NULL;
    return res;
}

static int write_maps(const sr_scene *s, const char *out)
{
    const size_t n = (size_t)s->camera.width * s->camera.height;
    sr_ray_setup *su = pixel_rays(s);
    sr_ray_result *ex = su ? exact_rays(su, n) : NULL;
    double *map = malloc(FIELDS * n * sizeof *map);
    if (!ex || !map)
        return 1;
    long escaped = 0, captured = 0, other = 0;
    for (size_t i = 0; i < n; i++) {
        const int esc = ex[i].status == SR_RAY_ESCAPED;
        map[F_FATE * n + i] = ex[i].status;
        for (int k = 0; k < 3; k++) {
            map[(F_SX + k) * n + i] = esc ? ex[i].sky[k] : NAN;
            map[(F_DX + k) * n + i] = su[i].direction[k];
        }
        map[F_B * n + i] = ex[i].b;
        map[F_SWEPT * n + i] = esc ? ex[i].swept : NAN;
        escaped += esc, captured += ex[i].status == SR_RAY_CAPTURED;
        other += !esc && ex[i].status != SR_RAY_CAPTURED;
    }
    FILE *fp = fopen(out, "wb");
    if (!fp || fwrite(map, sizeof *map, FIELDS * n, fp) != FIELDS * n || fclose(fp) != 0)
        return perror(out), 1;
    fprintf(stderr, "ray_maps: %dx%d into %s (exact: %ld escaped, %ld captured, %ld undecided)\n",
            s->camera.width, s->camera.height, out, escaped, captured, other);
    free(map), free(ex), free(su);
    return 0;
}

static int time_rays(const sr_scene *s, int repeat, int stride)
{
    const int w = s->camera.width, h = s->camera.height;
    sr_ray_setup *su = pixel_rays(s);
    long *pixel = malloc((size_t)w * h * sizeof *pixel);
    if (!su || !pixel)
        return 1;
    /* Every stride-th pixel each way from the top-left one, as gyoto_ray.py takes GYOTO's, so a subset
     * compares the same pixels; packed in place (the kept index never passes the pixel's). */
    size_t n = 0;
    for (int y = 0; y < h; y += stride)
        for (int x = 0; x < w; x += stride)
            pixel[n] = (long)y * w + x, su[n] = su[pixel[n]], n++;
    sr_ray_result *ex = exact_rays(su, n), *res = malloc(n * sizeof *res);
    double *pass = malloc(repeat * sizeof *pass), *err = malloc(n * sizeof *err);
    if (!ex || !res || !pass || !err)
        return 1;
    for (int k = 0; k < repeat; k++) {
        /* Only the tracing is timed, into an array read after the clock stops. */
        double c0 = bench_cpu_seconds();
        for (size_t i = 0; i < n; i++)
            if (sr_trace_ray(&s->integrator, &su[i], &res[i], NULL, NULL, NULL) != SR_OK)
                return fprintf(stderr, "ray_maps: sr_trace_ray failed on ray %zu\n", i), 1;
        pass[k] = bench_cpu_seconds() - c0;
    }
    long both = 0, disagree = 0, unresolved = 0, steps = 0, evals = 0, worst = -1;
    double max_err = NAN;
    for (size_t i = 0; i < n; i++) {
        steps += res[i].steps, evals += res[i].evaluations;
        if (ex[i].status != SR_RAY_ESCAPED && ex[i].status != SR_RAY_CAPTURED)
            continue; /* exact undecided: nothing to compare */
        if (res[i].status != SR_RAY_ESCAPED && res[i].status != SR_RAY_CAPTURED)
            unresolved++; /* failed, out of steps or undecided: no fate to compare */
        else if (res[i].status != ex[i].status)
            disagree++;
        else if (res[i].status == SR_RAY_ESCAPED) {
            err[both] = bench_angle_between(res[i].sky, ex[i].sky);
            if (worst < 0 || err[both] > max_err)
                max_err = err[both], worst = pixel[i];
            both++;
        }
    }
    double fastest = pass[0];
    for (int k = 1; k < repeat; k++)
        fastest = fmin(fastest, pass[k]);
    double med_err = both ? bench_median(err, (size_t)both) : NAN, med = bench_median(pass, (size_t)repeat);
    /* err is sorted now; the 99th percentile interpolated as numpy's default does, so the script's
     * percentiles of GYOTO's errors mean the same */
    double p99 = NAN;
    if (both) {
        double at = 0.99 * (double)(both - 1);
        long lo = (long)floor(at);
        p99 = lo + 1 < both ? err[lo] + (at - lo) * (err[lo + 1] - err[lo]) : err[lo];
    }
    printf("method=%s stride=%d rays=%zu repeat=%d us_per_ray=%.3f us_per_ray_min=%.3f escaped=%ld "
           "max_error=%.6e "
           "median_error=%.6e p99_error=%.6e fate_disagreements=%ld unresolved=%ld steps_per_ray=%.2f "
           "evaluations_per_ray=%.2f worst_x=%ld worst_y=%ld\n",
           s->integrator.method->name, stride, n, repeat, 1e6 * med / n, 1e6 * fastest / n, both, max_err,
           med_err, p99, disagree, unresolved, (double)steps / n, (double)evals / n,
           worst < 0 ? -1 : worst % w, worst < 0 ? -1 : worst / w);
    free(su), free(pixel), free(ex), free(res), free(pass), free(err);
    return 0;
}

int main(int argc, char **argv)
{
    sr_scene s;
    if (argc >= 3 && strcmp(argv[1], "maps") == 0)
        return bench_scene_from_args("ray_maps", &s, argv + 3, argc - 3) ? write_maps(&s, argv[2]) : 2;
    if (argc >= 3 && strcmp(argv[1], "time") == 0) {
        int repeat = atoi(argv[2]), stride = 1, first = 3;
        if (argc >= 5 && strcmp(argv[3], "--stride") == 0)
            stride = atoi(argv[4]), first = 5;
        if (repeat < 1 || repeat > 100 || stride < 1)
            return fprintf(stderr, "ray_maps: REPEAT in [1, 100], STRIDE >= 1\n"), 2;
        return bench_scene_from_args("ray_maps", &s, argv + first, argc - first) ? time_rays(&s, repeat, stride) : 2;
    }
    fprintf(stderr, "usage: ray_maps maps OUT [FIELD=VALUE]...\n"
                    "       ray_maps time REPEAT [--stride STRIDE] [FIELD=VALUE]...\n");
    return 2;
}
