/* bench.h — the benchmarks' entry points and the helpers they share.
 *
 * Owns: the two report commands (`symray bench precision`, `symray bench
 * paper`; the bench_precision and bench_paper executables run the same
 * functions), the fixed ray set, thread CPU timing and the small
 * file and gnuplot helpers. The reports declare their options as rows of
 * the CLI's option table (src/cli/options.h) and parse them with it. Uses only the public libsymray API (and
 * symray_io.h's PNG writer for the paper's image figures), except the Fig.
 * 2/3 half of bench_paper, which drives the steppers of the registry
 * directly (integrator.h) because those figures step past escape and capture.
 */
#ifndef SYMRAY_BENCH_H
#define SYMRAY_BENCH_H

#include <stddef.h>
#include <stdio.h>

#include "symray.h"

/* `symray bench precision [--quick] [--out DIR] [--only NAME]...`: the
 * work-precision report (docs/precision/). argv[0] names the report (the
 * program or "precision"); the options follow. Returns a process exit code:
 * 2, with the option and its rule on stderr, for bad usage. */
int symray_bench_precision_main(int argc, char **argv);

/* `symray bench paper [--quick] [--no-figures] [--out DIR] [--delta D]
 * [--inclination DEG]`: the paper's Fig. 2/3, the Hamiltonian over 25,000
 * steps (bench/paper.c), and its image figures 5/6, 8/9 and 10
 * (bench/paper_figs.c), into docs/paper/. argv as for the precision report.
 * Returns a process exit code. */
int symray_bench_paper_main(int argc, char **argv);

/* The image figures (bench/paper_figs.c): renders Fig. 5/6 (with per-method
 * render times and a same-picture check against `exact`), Fig. 8/9 and the
 * Fig. 10 ladder into dir as PNGs and appends their README sections to md.
 * quick: half-size images, a sparser lattice, one timing pass. Returns 0, or -1
 * with a message on stderr. */
int bench_paper_figures(const char *dir, int quick, FILE *md);

/* ------------------------------------------------------------ the ray set */

/* The fixed ray set (rg = 1, eye at r = 10 on the x axis, sky sphere
 * R = 100; the angle alpha is measured from the outward radial direction):
 *   ordinary: 140 escaping rays, alpha uniform over (0, alpha_c),
 *             alpha_c = pi - beta_c the critical angle (beta_c: the shadow's
 *             half-angle seen from the eye);
 *   critical:  60 escaping rays, delta = b/b_c - 1 log-spaced 1e-1 .. 1e-6;
 *   captured:  20 rays, delta = -(1e-1 .. 1e-6) log-spaced;
 *   pole:      12 escaping rays whose orbit planes pass 1, 0.1 and 0.01
 *              degrees from the north pole, alpha = 100, 120, 140, 160
 *              degrees (the global frame's hard case; planar has no pole).
 * Orbit planes of the first three kinds are inclined 10..80 degrees (none
 * within 10 degrees of a pole), so the global frame is used off its equator. */
typedef enum { BENCH_ORDINARY = 0, BENCH_CRITICAL, BENCH_CAPTURED, BENCH_POLE, BENCH_KINDS } bench_kind;

#define BENCH_N_ORDINARY 140
#define BENCH_N_CRITICAL 60
#define BENCH_N_CAPTURED 20
#define BENCH_N_POLE 12
#define BENCH_MAX_RAYS (BENCH_N_ORDINARY + BENCH_N_CRITICAL + BENCH_N_CAPTURED + BENCH_N_POLE)

typedef struct {
    sr_ray_setup setup;
    bench_kind kind;
    double delta;              /* b/b_c - 1 (exact's) */
    sr_ray_status want_status; /* exact's fate: escaped or captured */
    double want[3];            /* exact's sky point (escaped) */
} bench_ray;

typedef struct {
    int n;
    int first[BENCH_KINDS], count[BENCH_KINDS]; /* rays of each kind: contiguous */
    bench_ray ray[BENCH_MAX_RAYS];
} bench_ray_set;

/* Builds the rays of the kinds in `kinds` (a mask of 1u << bench_kind), in
 * kind order, with exact's fates and sky points. Returns 0, or -1 (with a
 * message on stderr) if exact disagrees with the kind a ray was built as. */
int bench_ray_set_build(bench_ray_set *set, unsigned kinds);
const char *bench_kind_name(bench_kind k);

/* ---------------------------------------------------------------- helpers */

/* The frame benches' options, --threads N (1-64) and --repeat N (1-100),
 * over the defaults in *threads and *repeat. Returns 0, or 2 with the
 * usage line (for program name) on stderr. */
int bench_frame_args(int argc, char **argv, const char *name, int *threads, int *repeat);

double bench_cpu_seconds(void);  /* CLOCK_THREAD_CPUTIME_ID */
/* CPU time of the whole process, all threads (CLOCK_PROCESS_CPUTIME_ID): on
 * a shared machine wall time also counts other people's work, CPU time much less. */
double bench_process_cpu_seconds(void);
double bench_wall_seconds(void); /* CLOCK_MONOTONIC */
double bench_angle_between(const double a[3], const double b[3]);
/* Median of n values (sorts v in place). */
double bench_median(double *v, size_t n);
/* The per-pixel pass of scene through ctl: one render that fills ctl's
 * table cache, then repeat (1-100) timed ones, their wall and process CPU
 * seconds into wall[repeat] and cpu[repeat], the last one's stats (stats
 * may be NULL). Returns 1, or 0 with the error on stderr after name. */
int bench_pass_runs(const char *name, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb,
                    const sr_render_control *ctl, int repeat, double *wall, double *cpu, sr_render_stats *stats);
/* bench_pass_runs' medians. */
int bench_warm_pass(const char *name, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb,
                    const sr_render_control *ctl, int repeat, double *wall, double *cpu, sr_render_stats *stats);
/* A frame cold (a new table cache each run: the table built, then the
 * pass) and warm (bench_warm_pass), medians of repeat (1-100) runs each, and
 * the cached table's info (zeros where the frame needs no table). */
typedef struct {
    double cold, cold_cpu, pass, pass_cpu; /* seconds */
    sr_render_stats stats;                 /* the last warm pass's */
    sr_table_info info;
} bench_frame_timing;
int bench_frames(const char *name, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb, int threads, int repeat,
                 bench_frame_timing *out);
/* mkdir -p. Returns 0 or -1 (errno set). */
int bench_mkdir_p(const char *dir);
/* dir + "/" + name into out (cap bytes). Returns out. */
char *bench_path(char *out, size_t cap, const char *dir, const char *name);
/* Opens DIR/NAME for writing; on failure prints why (perror) and returns NULL. */
FILE *bench_open_out(const char *dir, const char *name);
/* Runs `gnuplot SCRIPT` with working directory dir (no shell). Returns 0 on
 * success, -1 if gnuplot is missing or failed (message on stderr). */
int bench_gnuplot(const char *dir, const char *script);
/* "2025-01-31 12:34 UTC" and the machine line ("model name, N cores"). */
void bench_date(char *out, size_t cap);
void bench_machine(char *out, size_t cap);
/* "load average 1.23 1.45 1.50" (the shared machine's load), and the
 * compiler and optimisation this bench was built with. */
void bench_load(char *out, size_t cap);
void bench_build(char *out, size_t cap);

/* The scene of a bench tool's command line: the defaults, then each
 * "path=value" of args (n of them; a "--set" before one is skipped), one
 * sample a pixel, validated. 0 (after saying why on stderr, as tool): not
 * a valid scene. */
int bench_scene_from_args(const char *tool, sr_scene *s, char **args, int n);

#endif
