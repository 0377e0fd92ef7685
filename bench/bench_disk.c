/* bench_disk.c — a thin-disk frame in mode table against the same camera's
 * sky-only frame, in one run (issue 13's speed targets).
 *
 * The frame: 1920x1080, the scene (observer r = 30 rg, theta = 80
 * deg, fov 70 deg, disk.kind thin with its defaults: Page-Thorne from 3 to
 * 15 rg, opaque), the embedded star sky, default integrator and
 * table_tolerance. Reports, wall and CPU time on the threads asked for
 * (default 2), each the median of several runs:
 *   - cold: a fresh table (sky and disk) built and the frame drawn,
 *   - the per-pixel pass with the table cached,
 *   - the same camera without the disk: its cold frame and its pass,
 *   - the table: nodes on both sides of the edge, patches, bytes, the disk's
 *     measured error, and how many samples the pass traced instead,
 * against the targets (pass <= 0.15 s, cold <= 0.3 s on 2 cores), and the
 * ratios disk / sky. Prints a markdown table.
 *
 * Run: build/bench_disk [--threads N] [--repeat N]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "symray_io.h"

#define WIDTH 1920
#define HEIGHT 1080

int main(int argc, char **argv)
{
    int threads = 2, repeat = 5;
    if (bench_frame_args(argc, argv, "bench_disk", &threads, &repeat) != 0)
        return 2;
    char load_before[64], load_after[64];
    bench_load(load_before, sizeof load_before);
    sr_scene disk;
    sr_scene_defaults(&disk);
    disk.camera.width = WIDTH;
    disk.camera.height = HEIGHT;
    disk.observer.r = 30;
    disk.observer.theta = 80;
    disk.camera.fov = 70;
    disk.disk.kind = SR_DISK_THIN;
    sr_scene_sync_follows(&disk);
    sr_scene sky_only = disk;
    sky_only.disk.kind = SR_DISK_NONE;
    sr_sky *sky = sr_sky_new_stars();
    uint8_t *rgb = malloc((size_t)WIDTH * HEIGHT * 3);
    bench_frame_timing d = {0}, s = {0};
    if (!sky || !rgb || !bench_frames("bench_disk", &disk, sky, rgb, threads, repeat, &d) ||
        !bench_frames("bench_disk", &sky_only, sky, rgb, threads, repeat, &s))
        return 1;
    bench_load(load_after, sizeof load_after);
    const long samples = (long)WIDTH * HEIGHT;
    printf("## bench_disk: %dx%d, r = 30 rg, theta = 80 deg, fov 70 deg, %d threads, median of %d "
           "(%s before, %s after)\n\n",
           WIDTH, HEIGHT, threads, repeat, load_before, load_after);
    printf("| frame | cold wall | cold CPU | pass wall | pass CPU | ns / pixel (pass CPU) |\n|---|---:|---:|---:|---:|---:|\n");
    printf("| disk | %.1f ms | %.1f ms | %.1f ms | %.1f ms | %.0f |\n", 1e3 * d.cold, 1e3 * d.cold_cpu, 1e3 * d.pass,
           1e3 * d.pass_cpu, 1e9 * d.pass_cpu / samples);
    printf("| sky only | %.1f ms | %.1f ms | %.1f ms | %.1f ms | %.0f |\n\n", 1e3 * s.cold, 1e3 * s.cold_cpu,
           1e3 * s.pass, 1e3 * s.pass_cpu, 1e9 * s.pass_cpu / samples);
    printf("disk table: %ld escape-side nodes, %ld capture-side nodes, %ld patches, %.2f MB, %ld rays / %ld steps to "
           "build; disk error %.2g of the bar (1e-7 relative), sky error %.2g rad; the pass traced %ld rays\n",
           d.info.nodes, d.info.capture_nodes, d.info.patches, d.info.bytes / 1e6, d.info.rays, d.info.steps,
           d.info.disk_error / 1e-7, d.info.error, d.stats.rays);
    printf("targets (2 cores): pass <= 150 ms: %s (%.1f ms); cold <= 300 ms: %s (%.1f ms); "
           "disk / sky pass %.2f, cold %.2f\n",
           d.pass <= 0.150 ? "met" : "missed", 1e3 * d.pass, d.cold <= 0.300 ? "met" : "missed", 1e3 * d.cold,
           d.pass / s.pass, d.cold / s.cold);
    sr_sky_free(sky);
    free(rgb);
    return 0;
}
