/* common.c — what the benchmarks share: the fixed ray set (bench.h
 * documents it), thread CPU time, medians, directories, running gnuplot, and
 * a bench tool's scene from its command line. Uses only the public libsymray
 * and io APIs. */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "bench.h"
#include "symray_io.h"

static const double PI = 3.14159265358979323846;
static const double DEG = 3.14159265358979323846 / 180;

const char *bench_kind_name(bench_kind k)
{
    switch (k) {
    case BENCH_ORDINARY: return "ordinary";
    case BENCH_CRITICAL: return "critical";
    case BENCH_CAPTURED: return "captured";
    case BENCH_POLE: return "pole";
    case BENCH_KINDS: break;
    }
    return "?";
}

/* A ray from the eye at (r0, 0, 0) at angle alpha from the outward radial,
 * its orbit plane turned about the x axis by tilt. */
static sr_ray_setup setup_at(double rg, double r0, double alpha, double tilt, double R)
{
    sr_ray_setup s = {.rg = rg, .position = {r0, 0, 0}, .sky_radius = R};
    s.direction[0] = cos(alpha);
    s.direction[1] = sin(alpha) * cos(tilt);
    s.direction[2] = sin(alpha) * sin(tilt);
    return s;
}

int bench_ray_set_build(bench_ray_set *set, unsigned kinds)
{
    const double rg = 1, r0 = 10, R = 100, f = 1 - rg / r0;
    const double beta_c = asin(SR_CRITICAL_B * sqrt(f) / r0); /* shadow half-angle seen from r0 */
    const int counts[BENCH_KINDS] = {BENCH_N_ORDINARY, BENCH_N_CRITICAL, BENCH_N_CAPTURED, BENCH_N_POLE};
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    memset(set, 0, sizeof *set);
    int serial = 0; /* position in the full set: fixes each ray's tilt whatever the mask */
    for (int kind = 0; kind < BENCH_KINDS; kind++) {
        set->first[kind] = set->n;
        for (int m = 0; m < counts[kind]; m++, serial++) {
            if (!(kinds & (1u << kind)))
                continue;
            double alpha, tilt = (10 + 70.0 * ((serial * 37) % 100) / 100.0) * PI / 180; /* 10..80 degrees */
            sr_ray_status want = SR_RAY_ESCAPED;
            if (kind == BENCH_ORDINARY) {
                alpha = (PI - beta_c) * (m + 0.5) / BENCH_N_ORDINARY;
            } else if (kind == BENCH_CRITICAL || kind == BENCH_CAPTURED) {
                int n = counts[kind];
                double delta = pow(10, -1 - 5.0 * m / (n - 1)); /* 1e-1 .. 1e-6 */
                if (kind == BENCH_CAPTURED) {
                    delta = -delta;
                    want = SR_RAY_CAPTURED;
                }
                alpha = PI - asin(SR_CRITICAL_B * (1 + delta) * sqrt(f) / r0);
            } else {
                const double miss[3] = {1.0, 0.1, 0.01}, alphas[4] = {100, 120, 140, 160};
                alpha = alphas[m % 4] * DEG;
                tilt = PI / 2 - miss[m / 4] * DEG; /* the plane passes miss from the z axis */
            }
            bench_ray *ray = &set->ray[set->n];
            ray->setup = setup_at(rg, r0, alpha, tilt, R);
            ray->kind = (bench_kind)kind;
            ray->want_status = want;
            sr_ray_result res;
            if (sr_trace_ray(&ex, &ray->setup, &res, NULL, NULL, NULL) != SR_OK || res.status != want) {
                fprintf(stderr, "bench: %s ray %d: exact says %s, want %s\n", bench_kind_name((bench_kind)kind), m,
                        sr_ray_status_name(res.status), sr_ray_status_name(want));
                return -1;
            }
            ray->delta = res.delta;
            memcpy(ray->want, res.sky, sizeof res.sky);
            set->n++;
        }
        set->count[kind] = set->n - set->first[kind];
    }
    return 0;
}

int bench_frame_args(int argc, char **argv, const char *name, int *threads, int *repeat)
{
    for (int k = 1; k < argc; k++) {
        if (strcmp(argv[k], "--threads") == 0 && k + 1 < argc)
            *threads = atoi(argv[++k]);
        else if (strcmp(argv[k], "--repeat") == 0 && k + 1 < argc)
            *repeat = atoi(argv[++k]);
        else
            *repeat = 0;
    }
    if (*repeat < 1 || *repeat > 100 || *threads < 1 || *threads > 64) {
        fprintf(stderr, "usage: %s [--threads N (1-64)] [--repeat N (1-100)]\n", name);
        return 2;
    }
    return 0;
}

double bench_wall_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double bench_cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double bench_process_cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double bench_angle_between(const double a[3], const double b[3])
{
    double c[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    return atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double bench_median(double *v, size_t n)
{
    if (n == 0)
        return NAN;
    qsort(v, n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int bench_pass_runs(const char *name, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb,
                    const sr_render_control *ctl, int repeat, double *wall, double *cpu, sr_render_stats *stats)
{
    sr_render_stats st;
    sr_error err = {0};
    if (repeat < 1 || repeat > 100)
        return 0;
    if (sr_render(scene, sky, rgb, ctl, &st, &err) != SR_OK) {
        fprintf(stderr, "%s: %s\n", name, err.message);
        return 0;
    }
    for (int r = 0; r < repeat; r++) {
        double t0 = bench_wall_seconds(), c0 = bench_process_cpu_seconds();
        if (sr_render(scene, sky, rgb, ctl, &st, &err) != SR_OK) {
            fprintf(stderr, "%s: %s\n", name, err.message);
            return 0;
        }
        wall[r] = bench_wall_seconds() - t0;
        cpu[r] = bench_process_cpu_seconds() - c0;
    }
    if (stats)
        *stats = st;
    return 1;
}

int bench_warm_pass(const char *name, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb,
                    const sr_render_control *ctl, int repeat, double *wall, double *cpu, sr_render_stats *stats)
{
    double w[100], c[100];
    if (!bench_pass_runs(name, scene, sky, rgb, ctl, repeat, w, c, stats))
        return 0;
    *wall = bench_median(w, (size_t)repeat);
    *cpu = bench_median(c, (size_t)repeat);
    return 1;
}

int bench_frames(const char *name, const sr_scene *scene, const sr_sky *sky, uint8_t *rgb, int threads, int repeat,
                 bench_frame_timing *out)
{
    double w[100], c[100];
    sr_error err = {0};
    if (repeat < 1 || repeat > 100)
        return 0;
    for (int r = 0; r < repeat; r++) {
        sr_table_cache *cache = sr_table_cache_new(256u << 20);
        sr_render_control ctl = {.threads = threads, .tables = cache};
        double t0 = bench_wall_seconds(), c0 = bench_process_cpu_seconds();
        sr_status st = sr_render(scene, sky, rgb, &ctl, &out->stats, &err);
        w[r] = bench_wall_seconds() - t0;
        c[r] = bench_process_cpu_seconds() - c0;
        sr_table_cache_free(cache);
        if (st != SR_OK) {
            fprintf(stderr, "%s: %s\n", name, err.message);
            return 0;
        }
    }
    out->cold = bench_median(w, (size_t)repeat);
    out->cold_cpu = bench_median(c, (size_t)repeat);
    sr_table_cache *cache = sr_table_cache_new(256u << 20);
    sr_render_control ctl = {.threads = threads, .tables = cache};
    memset(&out->info, 0, sizeof out->info);
    int ok = bench_warm_pass(name, scene, sky, rgb, &ctl, repeat, &out->pass, &out->pass_cpu, &out->stats);
    sr_table_spec spec;
    sr_table_spec_from_scene(scene, &spec);
    const sr_table *t = NULL;
    if (ok && sr_table_acquire(cache, &spec, threads, &t, NULL, &err) == SR_OK) { /* the cached table: its size */
        sr_table_get_info(t, &out->info);
        sr_table_release(cache, t);
    }
    sr_table_cache_free(cache);
    return ok;
}

int bench_mkdir_p(const char *dir)
{
    char buf[4096];
    size_t n = strlen(dir);
    if (n == 0 || n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, dir, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != '\0')
            continue;
        char c = buf[i];
        buf[i] = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return -1;
        buf[i] = c;
    }
    return 0;
}

char *bench_path(char *out, size_t cap, const char *dir, const char *name)
{
    size_t n = strlen(dir);
    snprintf(out, cap, "%s%s%s", dir, n && dir[n - 1] == '/' ? "" : "/", name);
    return out;
}

FILE *bench_open_out(const char *dir, const char *name)
{
    char path[4096];
    FILE *f = fopen(bench_path(path, sizeof path, dir, name), "w");
    if (!f)
        perror(path);
    return f;
}

int bench_gnuplot(const char *dir, const char *script)
{
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) {
        perror("bench: fork");
        return -1;
    }
    if (pid == 0) {
        if (chdir(dir) != 0)
            _exit(126);
        execlp("gnuplot", "gnuplot", script, (char *)NULL);
        _exit(127);
    }
    int status = 0;
    if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        fprintf(stderr, "bench: gnuplot %s %s (exit %d); the data files are written, the plots are not%s\n", script,
                code == 127 ? "is not installed" : "failed", code,
                code == 127 ? " (Debian: apt-get install gnuplot-nox)" : "");
        return -1;
    }
    return 0;
}

void bench_date(char *out, size_t cap)
{
    time_t t = time(NULL);
    struct tm tm;
    gmtime_r(&t, &tm);
    strftime(out, cap, "%Y-%m-%d %H:%M UTC", &tm);
}

void bench_machine(char *out, size_t cap)
{
    char model[256] = "unknown CPU";
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        char line[512];
        while (fgets(line, sizeof line, f)) {
            if (strncmp(line, "model name", 10) == 0) {
                const char *p = strchr(line, ':');
                if (p) {
                    p++;
                    while (*p == ' ' || *p == '\t')
                        p++;
                    snprintf(model, sizeof model, "%s", p);
                    model[strcspn(model, "\n")] = '\0';
                }
                break;
            }
        }
        fclose(f);
    }
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    snprintf(out, cap, "%s, %ld cores", model, cores);
}

void bench_load(char *out, size_t cap)
{
    double l[3] = {NAN, NAN, NAN};
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf %lf %lf", &l[0], &l[1], &l[2]) != 3)
            l[0] = l[1] = l[2] = NAN;
        fclose(f);
    }
    snprintf(out, cap, "load average %.2f %.2f %.2f", l[0], l[1], l[2]);
}

void bench_build(char *out, size_t cap)
{
#ifndef SYMRAY_BUILD_FLAGS
#define SYMRAY_BUILD_FLAGS "flags unknown"
#endif
#ifdef __OPTIMIZE__
    const char *opt = "optimised (" SYMRAY_BUILD_FLAGS ")";
#else
    const char *opt = "NOT optimised (a debug build: these times mean little)";
#endif
#if defined(__clang__)
    snprintf(out, cap, "clang %s, %s", __clang_version__, opt);
#elif defined(__GNUC__)
    snprintf(out, cap, "gcc %s, %s", __VERSION__, opt);
#else
    snprintf(out, cap, "%s", opt);
#endif
}

int bench_scene_from_args(const char *tool, sr_scene *s, char **args, int n)
{
    sr_error err = {0};
    sr_scene_defaults(s);
    for (int k = 0; k < n; k++) {
        char path[128];
        if (strcmp(args[k], "--set") == 0)
            continue;
        const char *eq = strchr(args[k], '=');
        if (!eq || eq - args[k] >= (long)sizeof path)
            return fprintf(stderr, "%s: %s: not FIELD=VALUE\n", tool, args[k]), 0;
        memcpy(path, args[k], (size_t)(eq - args[k]));
        path[eq - args[k]] = 0;
        if (sr_scene_set(s, path, eq + 1, &err) != SR_OK)
            return fprintf(stderr, "%s: %s\n", tool, err.message), 0;
    }
    sr_scene_sync_follows(s);
    s->camera.samples = 1;
    if (sr_scene_validate(s, &err) != SR_OK)
        return fprintf(stderr, "%s: %s\n", tool, err.message), 0;
    return 1;
}
