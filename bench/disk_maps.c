/* disk_maps.c — a thin-disk camera's per-pixel answers as raw data, and its
 * frame's cost, for the comparison with GYOTO (bench/gyoto_disk.sh,
 * docs/disk-gyoto.md). Not a test: the comparison's numbers are computed by
 * the script from what this writes.
 *
 * The scene: symray's defaults with the assignments given (the CLI's
 * `--set` and the query's field names, e.g. observer.r=30); it must have a
 * disk. One sample per pixel (its centre), whatever camera.samples says.
 *
 *   disk_maps maps OUT [FIELD=VALUE]...
 *     writes OUT: doubles, native byte order, [mode][field][row][col] with
 *     rows top first; modes table, direct, exact (the crossings of the
 *     closed form, sr_exact_crossings); fields hit (1: the pixel shows the
 *     disk, 0: not, NaN: exact undecided at the knife edge), r (the scene's
 *     length unit) and g of the crossing that colours it (NaN without one),
 *     its order, and its bolometric brightness g^4 F(r) (F:
 *     sr_page_thorne_flux, largest 1; 0 without a hit).
 *   disk_maps time THREADS REPEAT all|table [FIELD=VALUE]...
 *     renders the frame (sr_render, output image) and prints CPU seconds of
 *     the whole process, each the median of REPEAT runs: mode table cold (a
 *     new table cache each run: the table built), mode table with the table
 *     cached (the per-pixel pass), and (all) mode direct. One line per mode:
 *     "<mode> <cpu seconds> <cpu ns per pixel>".
 *
 * Owns nothing the library does not: every answer comes from the public
 * API (sr_table_ray, sr_trace_ray, sr_exact_crossings, sr_disk_report_ray),
 * as the renderer asks it for one sample per pixel.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "symray.h"
#include "symray_io.h"

enum { MODE_TABLE, MODE_DIRECT, MODE_EXACT, MODES };
enum { FIELD_HIT, FIELD_R, FIELD_G, FIELD_ORDER, FIELD_BOLOMETRIC, FIELDS };

/* The scene from the assignments, which must give it a disk. */
static int disk_scene_from_args(sr_scene *s, char **args, int n)
{
    if (!bench_scene_from_args("disk_maps", s, args, n))
        return 0;
    if (s->disk.kind == SR_DISK_NONE)
        return fprintf(stderr, "disk_maps: the scene has no disk (disk.kind=thin)\n"), 0;
    return 1;
}

/* The ray's orbit-plane frame: e2, the unit direction across e1 the ray
 * turns toward, and how much of d lies along e1 (its outgoing part). */
static double plane_of(const double e1[3], const double d[3], double e2[3])
{
    double nr = d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2], np = 0;
    for (int k = 0; k < 3; k++)
        e2[k] = d[k] - nr * e1[k], np += e2[k] * e2[k];
    np = sqrt(np);
    for (int k = 0; k < 3; k++)
        e2[k] /= np;
    return nr;
}

/* The exact crossings of the ray along d as a result the disk report reads;
 * 0, or -1 at the knife edge. */
static int exact_result(const sr_scene *s, const double e1[3], const double d[3], sr_ray_result *res)
{
    double e2[3], nr = plane_of(e1, d, e2), r0 = s->observer.r;
    double np = sqrt(fmax(0.0, 1.0 - nr * nr)), psi[SR_MAX_CROSSINGS], r[SR_MAX_CROSSINGS];
    int m = sr_exact_crossings(s->rg, r0, s->sky.radius, r0 * np / sqrt(1 - s->rg / r0), nr >= 0,
                               sr_plane_first_crossing(e1[2], e2[2]), SR_MAX_CROSSINGS, psi, r);
    if (m < 0)
        return -1;
    memset(res, 0, sizeof *res);
    res->n_crossings = m;
    for (int k = 0; k < m; k++)
        res->crossing[k].psi = psi[k], res->crossing[k].r = r[k];
    return 0;
}

static int write_maps(const sr_scene *s, const char *out)
{
    const int w = s->camera.width, h = s->camera.height;
    const size_t n = (size_t)w * h;
    double *map = malloc(MODES * FIELDS * n * sizeof *map);
    sr_camera cam;
    sr_ray_setup su;
    sr_table_spec spec;
    sr_table *table = NULL;
    sr_error err = {0};
    if (!map || sr_camera_from_scene(s, &cam, &err) != SR_OK)
        return fprintf(stderr, "disk_maps: %s\n", map ? err.message : "out of memory"), 1;
    sr_table_spec_from_scene(s, &spec);
    if (sr_table_build(&spec, 0, &table, &err) != SR_OK)
        return fprintf(stderr, "disk_maps: %s\n", err.message), 1;
    sr_ray_setup_from_scene(s, &cam, &su);
    double e1[3];
    for (int k = 0; k < 3; k++)
        e1[k] = cam.position[k] / s->observer.r;
    long traced = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double d[3];
            sr_camera_direction(&cam, x + 0.5, y + 0.5, d);
            memcpy(su.direction, d, sizeof d);
            for (int mode = 0; mode < MODES; mode++) {
                sr_ray_result res;
                int known = 1;
                if (mode == MODE_EXACT)
                    known = exact_result(s, e1, d, &res) == 0;
                else if (mode == MODE_DIRECT || sr_table_ray(table, su.position, su.direction, &res) != 0) {
                    sr_trace_ray(&s->integrator, &su, &res, NULL, NULL, NULL);
                    traced += mode == MODE_TABLE;
                }
                double *f = map + (size_t)mode * FIELDS * n + (size_t)y * w + x;
                sr_disk_report rep = {.hit = -1};
                if (known)
                    sr_disk_report_ray(s, e1, d, &res, 1.0, &rep); /* a static eye: D = 1 */
                const sr_disk_crossing *c = rep.hit >= 0 ? &rep.crossing[rep.hit] : NULL;
                f[FIELD_HIT * n] = known ? c != NULL : NAN;
                f[FIELD_R * n] = c ? c->r : NAN;
                f[FIELD_G * n] = c ? c->g : NAN;
                f[FIELD_ORDER * n] = c ? c->order : NAN;
                f[FIELD_BOLOMETRIC * n] = c ? pow(c->g, 4) * sr_page_thorne_flux(2.0 * c->r / s->rg) : 0.0;
            }
        }
    sr_table_free(table);
    FILE *fp = fopen(out, "wb");
    if (!fp || fwrite(map, sizeof *map, MODES * FIELDS * n, fp) != MODES * FIELDS * n || fclose(fp) != 0)
        return perror(out), 1;
    free(map);
    fprintf(stderr, "disk_maps: %dx%d into %s (table mode traced %ld pixels)\n", w, h, out, traced);
    return 0;
}

/* CPU seconds (whole process) of one render; a new cache when cache is NULL. */
static double render_cpu(const sr_scene *s, const sr_sky *sky, uint8_t *rgb, int threads, sr_table_cache *cache)
{
    sr_render_control ctl = {.threads = threads, .tables = cache};
    sr_render_stats st;
    sr_error err = {0};
    double c0 = bench_process_cpu_seconds();
    if (sr_render(s, sky, rgb, &ctl, &st, &err) != SR_OK) {
        fprintf(stderr, "disk_maps: %s\n", err.message);
        exit(1);
    }
    return bench_process_cpu_seconds() - c0;
}

static int time_frame(sr_scene *s, int threads, int repeat, int with_direct)
{
    const double pixels = (double)s->camera.width * s->camera.height;
    sr_sky *sky = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)pixels * 3);
    double *cold = malloc(repeat * sizeof *cold), *pass = malloc(repeat * sizeof *pass),
           *direct = malloc(repeat * sizeof *direct);
    if (!sky || !rgb || !cold || !pass || !direct)
        return 1;
    sr_table_cache *cache = sr_table_cache_new(256u << 20);
    s->mode = SR_MODE_TABLE;
    render_cpu(s, sky, rgb, threads, cache); /* the table, cached */
    for (int k = 0; k < repeat; k++) {
        sr_table_cache *fresh = sr_table_cache_new(256u << 20);
        cold[k] = render_cpu(s, sky, rgb, threads, fresh);
        sr_table_cache_free(fresh);
        pass[k] = render_cpu(s, sky, rgb, threads, cache);
    }
    s->mode = SR_MODE_DIRECT;
    for (int k = 0; k < repeat && with_direct; k++)
        direct[k] = render_cpu(s, sky, rgb, threads, NULL);
    const char *name[3] = {"table-cold", "table-cached", "direct"};
    double *v[3] = {cold, pass, direct};
    for (int m = 0; m < 2 + with_direct; m++) {
        double c = bench_median(v[m], (size_t)repeat);
        printf("%s %.6f %.1f\n", name[m], c, 1e9 * c / pixels);
    }
    sr_table_cache_free(cache);
    sr_sky_free(sky);
    free(rgb), free(cold), free(pass), free(direct);
    return 0;
}

int main(int argc, char **argv)
{
    sr_scene s;
    if (argc >= 3 && strcmp(argv[1], "maps") == 0)
        return disk_scene_from_args(&s, argv + 3, argc - 3) ? write_maps(&s, argv[2]) : 2;
    if (argc >= 5 && strcmp(argv[1], "time") == 0) {
        int threads = atoi(argv[2]), repeat = atoi(argv[3]), all = strcmp(argv[4], "all") == 0;
        if (threads < 1 || repeat < 1 || repeat > 100 || (!all && strcmp(argv[4], "table") != 0))
            return fprintf(stderr, "disk_maps: THREADS >= 1, REPEAT in [1, 100], all or table\n"), 2;
        return disk_scene_from_args(&s, argv + 5, argc - 5) ? time_frame(&s, threads, repeat, all) : 2;
    }
    fprintf(stderr, "usage: disk_maps maps OUT [FIELD=VALUE]...\n"
                    "       disk_maps time THREADS REPEAT all|table [FIELD=VALUE]...\n");
    return 2;
}
