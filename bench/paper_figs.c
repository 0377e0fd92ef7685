/* paper_figs.c — `symray bench paper`, the image half: the figures of Satoh
 * et al. (2001) that are pictures, rendered by the product's own path.
 *
 *   Fig. 5 / 6: the `stars` sky without and with the hole (rg = 0.5,
 *     tau = 0.01, the scene's defaults otherwise), the render time of the
 *     paper's three methods (s4, rk4, gl4 in the global frame at fixed tau)
 *     and of the product's default, each traced on a fixed lattice of the
 *     image's pixels and scaled to the full image, and each method's sky
 *     points against `exact` on that lattice (the "same picture" evidence);
 *   Fig. 8 / 9: the four-colour sky (the paper's Fig. 7) without and with the
 *     hole, and a count of the pixels showing the sky behind the observer;
 *   Fig. 10: the zoom ladder (sr_ladder_scene) on Fig. 6's scene, with each
 *     rung's magnification and a check that the same sky points return two
 *     rungs deeper.
 *
 * Uses only the public API (symray.h; symray_io.h for the PNG writer and the
 * canonical scene text each PNG carries). Every number the README sections
 * print is measured here. No globals; every buffer is allocated and freed.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "symray_io.h"

static const double PI = 3.14159265358979323846;

/* What the paper states for Fig. 5/6 (§4): rg = 0.5, step 0.01. */
#define FIG_RG 0.5
#define FIG_TAU 0.01
#define FIG_TAU_TEXT "0.01" /* as a scene assignment */
/* The timing lattice: pixel (s a + s/2, s b + s/2) for stride s. */
#define LATTICE_STRIDE 10
#define LATTICE_STRIDE_QUICK 16
/* Fig. 10's rungs (--quick too: they share one table and cost milliseconds)
 * and their size (small: the repository keeps them). */
#define LADDER_RUNGS 6
#define LADDER_W 256
#define LADDER_H 144
/* Tables one run keeps: every rung shares Fig. 6's observer, so one table. */
#define FIG_TABLE_BYTES (64u << 20)

/* ------------------------------------------------------------ the methods */

/* One way of tracing the figure. method NULL: the product's own integration
 * for the figure's scene (method, frame, step and tau; frame and step here
 * are then not read); tau 0: that scene's tau. */
typedef struct {
    const char *label;
    const char *tag; /* the short name the checklist uses */
    const char *method;
    sr_frame frame;
    sr_step_policy step;
    double tau;
} fig_config;

enum { CFG_S4 = 0, CFG_RK4, CFG_GL4, CFG_DEFAULT, CFG_DEFAULT_FIGTAU, N_CONFIGS };

static const fig_config CONFIGS[N_CONFIGS] = {
    [CFG_S4] = {"`s4` global fixed (the paper's explicit method)", "s4", "s4", SR_FRAME_GLOBAL, SR_STEP_FIXED,
                FIG_TAU},
    [CFG_RK4] = {"`rk4` global fixed (the paper's RK4)", "rk4", "rk4", SR_FRAME_GLOBAL, SR_STEP_FIXED, FIG_TAU},
    [CFG_GL4] = {"`gl4` global fixed (implicit symplectic)", "gl4", "gl4", SR_FRAME_GLOBAL, SR_STEP_FIXED,
                 FIG_TAU},
    [CFG_DEFAULT] = {"product default integrator, direct", "the default integrator", NULL, SR_FRAME_PLANAR,
                     SR_STEP_HYBRID, 0},
    [CFG_DEFAULT_FIGTAU] = {"product default integrator at τ = 0.01, direct", "the default at τ = 0.01", NULL,
                            SR_FRAME_PLANAR, SR_STEP_HYBRID, FIG_TAU},
};

static void config_integration(const fig_config *c, const sr_integration *product, sr_integration *in)
{
    *in = *product;
    if (c->method) {
        in->method = sr_method_find(c->method);
        in->frame = c->frame;
        in->step = c->step;
    }
    if (c->tau > 0)
        in->tau = c->tau;
}

/* ------------------------------------------------------------ the lattice */

/* The fixed subsample the methods are timed on, its rays set up once so
 * that the timed loop holds nothing but sr_trace_ray, and `exact`'s answer
 * for each. */
typedef struct {
    int stride, nx, ny, n;
    long pixels; /* of the full image: what a lattice time is scaled to */
    sr_ray_setup *setup;
    sr_ray_result *exact, *got;
} fig_lattice;

static void lattice_free(fig_lattice *lat)
{
    free(lat->setup);
    free(lat->exact);
    free(lat->got);
    memset(lat, 0, sizeof *lat);
}

static int lattice_build(const sr_scene *scene, int stride, fig_lattice *lat)
{
    sr_camera cam;
    sr_error err = {0};
    memset(lat, 0, sizeof *lat);
    if (sr_camera_from_scene(scene, &cam, &err) != SR_OK) {
        fprintf(stderr, "bench_paper: %s: %s\n", err.field, err.message);
        return -1;
    }
    lat->stride = stride;
    lat->nx = scene->camera.width / stride;
    lat->ny = scene->camera.height / stride;
    lat->n = lat->nx * lat->ny;
    lat->pixels = (long)scene->camera.width * scene->camera.height;
    lat->setup = calloc((size_t)lat->n, sizeof *lat->setup);
    lat->exact = calloc((size_t)lat->n, sizeof *lat->exact);
    lat->got = calloc((size_t)lat->n, sizeof *lat->got);
    if (lat->n <= 0 || !lat->setup || !lat->exact || !lat->got) {
        fprintf(stderr, "bench_paper: out of memory for a %d-pixel lattice\n", lat->n);
        lattice_free(lat);
        return -1;
    }
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    for (int b = 0, i = 0; b < lat->ny; b++)
        for (int a = 0; a < lat->nx; a++, i++) {
            sr_ray_setup *s = &lat->setup[i];
            s->rg = scene->rg;
            s->sky_radius = scene->sky.radius;
            memcpy(s->position, cam.position, sizeof s->position);
            sr_camera_direction(&cam, stride * a + 0.5 * stride, stride * b + 0.5 * stride, s->direction);
            if (sr_trace_ray(&ex, s, &lat->exact[i], NULL, NULL, &err) != SR_OK) {
                fprintf(stderr, "bench_paper: exact: %s: %s\n", err.field, err.message);
                lattice_free(lat);
                return -1;
            }
        }
    return 0;
}

/* ------------------------------------------------------- timing, checking */

typedef struct {
    double cpu;          /* s: the lattice (direct), or the whole render (table) */
    int whole_image;     /* 1: cpu is the full render's own time, not scaled */
    long rays, steps;    /* traced on the lattice (direct), or per render (table) */
    long iterations;
    long fate_diff;      /* lattice pixels whose fate differs from exact's */
    long diff_reason[SR_REASON_STEP_LIMIT + 1]; /* ... by the method's reason */
    long escaped_both;
    double max_angle;    /* rad, over pixels both escaped */
    long colour_diff;    /* lattice pixels whose 8-bit colour differs from exact's */
    int max_level;       /* the largest channel difference, in 8-bit levels */
} fig_timing;

static int to_level(float v) { return v <= 0 ? 0 : v >= 1 ? 255 : (int)(v * 255.0f + 0.5f); }

/* The lattice's answers in lat->got against exact's: fates, sky angles and
 * the colour the sky shows there. */
static void compare_with_exact(const fig_lattice *lat, const sr_sky *sky, fig_timing *t)
{
    t->fate_diff = t->escaped_both = t->colour_diff = 0;
    memset(t->diff_reason, 0, sizeof t->diff_reason);
    t->max_angle = 0;
    t->max_level = 0;
    for (int i = 0; i < lat->n; i++) {
        const sr_ray_result *g = &lat->got[i], *e = &lat->exact[i];
        if (g->status != e->status) {
            t->fate_diff++;
            if (g->reason >= 0 && g->reason <= SR_REASON_STEP_LIMIT)
                t->diff_reason[g->reason]++;
            continue;
        }
        if (g->status != SR_RAY_ESCAPED)
            continue;
        t->escaped_both++;
        t->max_angle = fmax(t->max_angle, bench_angle_between(g->sky, e->sky));
        float cg[3], ce[3];
        sr_sky_sample(sky, g->sky, cg);
        sr_sky_sample(sky, e->sky, ce);
        int worst = 0;
        for (int k = 0; k < 3; k++) {
            int d = abs(to_level(cg[k]) - to_level(ce[k]));
            worst = d > worst ? d : worst;
        }
        t->colour_diff += worst > 0;
        if (worst > t->max_level)
            t->max_level = worst;
    }
}

/* Lattice passes per method: the median of PASSES (one with --quick) on a
 * shared machine; a pass shorter than SHORT_PASS is repeated SHORT_REPEATS
 * times (at rg = 0 a pass is a few ms, and one alone measures the first
 * touch of the code and data more than the shortcut). */
#define PASSES 3
#define SHORT_PASS 0.2
#define SHORT_REPEATS 5

/* Traces the lattice with in, on this thread (thread CPU time). */
static int time_direct(const sr_integration *in, fig_lattice *lat, const sr_sky *sky, int passes_wanted,
                       fig_timing *t)
{
    sr_error err = {0};
    double passes[SHORT_REPEATS];
    int n_passes = 0;
    memset(t, 0, sizeof *t);
    do {
        double t0 = bench_cpu_seconds();
        for (int i = 0; i < lat->n; i++)
            if (sr_trace_ray(in, &lat->setup[i], &lat->got[i], NULL, NULL, &err) != SR_OK) {
                fprintf(stderr, "bench_paper: %s: %s: %s\n", in->method->name, err.field, err.message);
                return -1;
            }
        passes[n_passes++] = bench_cpu_seconds() - t0;
    } while (n_passes < (passes[0] < SHORT_PASS ? SHORT_REPEATS : passes_wanted));
    t->cpu = bench_median(passes, (size_t)n_passes);
    t->rays = lat->n;
    for (int i = 0; i < lat->n; i++) {
        t->steps += lat->got[i].steps;
        t->iterations += lat->got[i].iterations;
    }
    compare_with_exact(lat, sky, t);
    return 0;
}

/* Table mode's same-picture check: the lattice answered by the table the
 * render uses (same spec, so the same nodes). */
static int check_table(const sr_scene *scene, fig_lattice *lat, const sr_sky *sky, fig_timing *t)
{
    sr_table_spec spec;
    sr_table *table = NULL;
    sr_error err = {0};
    sr_table_spec_from_scene(scene, &spec);
    if (sr_table_build(&spec, 1, &table, &err) != SR_OK) {
        fprintf(stderr, "bench_paper: table: %s: %s\n", err.field, err.message);
        return -1;
    }
    for (int i = 0; i < lat->n; i++)
        sr_table_ray(table, lat->setup[i].position, lat->setup[i].direction, &lat->got[i]);
    sr_table_free(table);
    compare_with_exact(lat, sky, t);
    return 0;
}

/* ---------------------------------------------------------------- images */

/* Renders scene on this thread (threads = 1, so the thread CPU time is the
 * render's own) into a new *rgb (caller frees) and writes it as dir/name
 * with the canonical scene in the PNG. tables may be NULL (a cold table). */
static int render_figure(const char *dir, const char *name, const sr_scene *scene, const sr_sky *sky,
                         sr_table_cache *tables, uint8_t **rgb, sr_render_stats *stats, double *cpu)
{
    sr_error err = {0};
    const int w = scene->camera.width, h = scene->camera.height;
    sr_render_control ctl = {.threads = 1, .tables = tables};
    sr_bytes png = {0};
    char *json = NULL;
    FILE *f = NULL;
    int ok = 0;
    *rgb = malloc((size_t)w * (size_t)h * 3);
    if (!*rgb) {
        fprintf(stderr, "bench_paper: out of memory for %s\n", name);
        return -1;
    }
    double t0 = bench_cpu_seconds();
    sr_status st = sr_render(scene, sky, *rgb, &ctl, stats, &err);
    if (cpu)
        *cpu = bench_cpu_seconds() - t0;
    if (st == SR_OK && !(json = sr_scene_to_json(scene)))
        st = sr_fail(&err, SR_ERR_MEMORY, "", "out of memory writing the canonical scene");
    if (st == SR_OK)
        st = sr_png_encode_rgb8(*rgb, w, h, json, &png, &err);
    if (st == SR_OK && (f = bench_open_out(dir, name)) != NULL) {
        ok = fwrite(png.data, 1, png.len, f) == png.len;
        ok &= fclose(f) == 0;
        if (!ok)
            fprintf(stderr, "bench_paper: could not write %s/%s\n", dir, name);
    } else if (st != SR_OK) {
        fprintf(stderr, "bench_paper: %s: %s: %s\n", name, err.field, err.message);
    }
    free(json);
    free(png.data);
    if (!ok) {
        free(*rgb);
        *rgb = NULL;
        return -1;
    }
    return 0;
}

/* The figures' scene: the product's defaults with what the paper states,
 * assigned through the io layer as `symray render --set` does, so that what
 * the product derives from a field (a default that follows rg) follows here
 * too. tau NULL: the product's own tau for the scene. Returns 0 or -1. */
static int figure_scene(sr_scene *s, double rg, sr_sky_kind kind, const char *tau, int quick)
{
    char rg_text[32];
    sr_error err = {0};
    snprintf(rg_text, sizeof rg_text, "%.17g", rg);
    sr_scene_defaults(s);
    sr_status st = sr_scene_set(s, "rg", rg_text, &err);
    if (st == SR_OK)
        st = sr_scene_set(s, "sky.kind", sr_sky_kind_name(kind), &err);
    if (st == SR_OK && tau)
        st = sr_scene_set(s, "integrator.tau", tau, &err);
    if (st == SR_OK && quick) {
        s->camera.width /= 2;
        s->camera.height /= 2;
    }
    if (st == SR_OK)
        st = sr_scene_validate(s, &err);
    if (st != SR_OK) {
        fprintf(stderr, "bench_paper: the figure's scene: %s: %s\n", err.field, err.message);
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------- Fig. 5 and 6 */

typedef struct {
    double rg;
    sr_integration figure;  /* the figure's own: the product's, at the paper's tau */
    sr_integration product; /* the product's for the same scene, its own tau */
    fig_timing direct[N_CONFIGS];
    fig_timing table;
    sr_render_stats stats; /* the product render of the figure */
    int lattice_n, nx, ny, stride;
    int width, height, passes;
    long pixels;
} fig_starfield;

/* One figure: the product render (timed: the table row) and every config
 * on the lattice. */
static int starfield_figure(const char *dir, const char *name, double rg, int quick, const sr_sky *sky,
                            fig_starfield *out)
{
    sr_scene scene, product;
    memset(out, 0, sizeof *out);
    if (figure_scene(&scene, rg, SR_SKY_STARS, FIG_TAU_TEXT, quick) != 0 ||
        figure_scene(&product, rg, SR_SKY_STARS, NULL, quick) != 0)
        return -1;
    out->rg = rg;
    out->figure = scene.integrator;
    out->product = product.integrator;
    uint8_t *rgb = NULL;
    double cpu = 0;
    if (render_figure(dir, name, &scene, sky, NULL, &rgb, &out->stats, &cpu) != 0)
        return -1;
    free(rgb);
    fig_lattice lat;
    if (lattice_build(&scene, quick ? LATTICE_STRIDE_QUICK : LATTICE_STRIDE, &lat) != 0)
        return -1;
    out->lattice_n = lat.n;
    out->nx = lat.nx;
    out->ny = lat.ny;
    out->stride = lat.stride;
    out->pixels = lat.pixels;
    out->width = scene.camera.width;
    out->height = scene.camera.height;
    out->passes = quick ? 1 : PASSES;
    int code = 0;
    for (int c = 0; c < N_CONFIGS && code == 0; c++) {
        sr_integration in;
        config_integration(&CONFIGS[c], &out->product, &in);
        fprintf(stderr, "bench_paper: %s, %s on %d pixels\n", name, CONFIGS[c].label, lat.n);
        code = time_direct(&in, &lat, sky, quick ? 1 : PASSES, &out->direct[c]);
    }
    out->table.cpu = cpu;
    out->table.whole_image = 1;
    out->table.rays = out->stats.rays;
    out->table.steps = out->stats.steps;
    if (code == 0)
        code = check_table(&scene, &lat, sky, &out->table);
    lattice_free(&lat);
    return code;
}

static double full_ms(const fig_starfield *f, const fig_timing *t)
{
    return t->whole_image ? 1e3 * t->cpu : 1e3 * t->cpu / t->rays * f->pixels;
}

/* "0", or "52 (pole 52)": the differing pixels by the method's reason. */
static void fate_diff_text(const fig_timing *t, char *out, size_t cap)
{
    size_t used = (size_t)snprintf(out, cap, "%ld", t->fate_diff);
    int first = 1;
    for (int r = 0; r <= SR_REASON_STEP_LIMIT && used < cap; r++)
        if (t->diff_reason[r]) {
            used += (size_t)snprintf(out + used, cap - used, "%s%s %ld", first ? " (" : ", ",
                                     sr_ray_reason_name((sr_ray_reason)r), t->diff_reason[r]);
            first = 0;
        }
    if (!first && used < cap)
        snprintf(out + used, cap - used, ")");
}

static void timing_row(FILE *md, const fig_starfield *f, const char *label, const sr_integration *in,
                       const fig_timing *t, const fig_timing *s4)
{
    char diff[256];
    fate_diff_text(t, diff, sizeof diff);
    double per = t->whole_image ? t->cpu / f->pixels : t->cpu / t->rays;
    double steps = t->whole_image ? (double)t->steps / f->pixels : (double)t->steps / t->rays;
    fprintf(md, "| %s | %s | %s | %s | %g | %.0f | %.2f | %.0f | %.2g | %s | %.1e | %ld (max %d levels) |\n", label,
            in->method->name, sr_frame_name(in->frame), sr_step_policy_name(in->step), in->tau, full_ms(f, t),
            1e6 * per, steps, full_ms(f, t) / full_ms(f, s4), diff, t->max_angle, t->colour_diff, t->max_level);
}

static void timing_table(FILE *md, const fig_starfield *f)
{
    fprintf(md, "| what | method | frame | step | τ | ms per full image | µs/ray | steps/ray | / s4 | fate ≠ exact "
                "| max angle vs exact (rad) | colour ≠ exact |\n"
                "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (int c = 0; c < N_CONFIGS; c++) {
        sr_integration in;
        config_integration(&CONFIGS[c], &f->product, &in);
        timing_row(md, f, CONFIGS[c].label, &in, &f->direct[c], &f->direct[CFG_S4]);
    }
    timing_row(md, f, "**the product: mode table**, the whole render (per pixel)", &f->figure, &f->table,
               &f->direct[CFG_S4]);
}

/* Lattice times vary by about this much between runs on a shared machine
 * (measured: s4 from 15.2 to 18.0 min across runs): a ratio closer to 1
 * than this says "about the same", not "faster" or "slower". */
#define TIMING_NOISE 0.15

/* The verdict on a claim "slow/fast > 1" given the measured ratio. */
static const char *slower_verdict(double measured)
{
    if (measured > 1 + TIMING_NOISE)
        return "holds";
    if (measured > 1 / (1 + TIMING_NOISE))
        return "does not hold here: about the same time (within the ±15% run-to-run noise of these timings)";
    return "does not hold here";
}

static void write_starfield(FILE *md, const fig_starfield *f5, const fig_starfield *f6, const char *machine)
{
    const fig_timing *s4 = &f6->direct[CFG_S4], *rk = &f6->direct[CFG_RK4], *gl = &f6->direct[CFG_GL4];
    const fig_timing *df = &f6->direct[CFG_DEFAULT];
    fprintf(md, "\n## Fig. 5 and 6: the sky without and with the hole\n\n"
                "The paper (§4) maps a Hubble picture on the sky sphere and renders it without (Fig. 5) and "
                "with (Fig. 6) a hole of rg = 0.5, step 0.01; we have no Hubble picture and use the product's "
                "embedded `stars` sky (deterministic, with a Milky Way glow; the Yale catalogue `bsc` needs "
                "xplanet's file and shows fewer, fainter stars). Everything else is the product's default scene "
                "(observer at r = 20, sky at infinity, fov 60°, %dx%d) with τ = 0.01, rendered by `sr_render` "
                "in the mode the product picks (`table`):\n\n",
            f6->width, f6->height);
    fprintf(md, "| Fig. 5: no hole (rg = 0) | Fig. 6: rg = 0.5 |\n|---|---|\n| ![Fig. 5](fig5.png) | "
                "![Fig. 6](fig6.png) |\n\n");
    fprintf(md, "**Render times per method.** Each method traces a fixed lattice of the image's pixels — every "
                "%dth pixel in x and y, pixel centres (%d a + %d, %d b + %d), %d × %d = %d rays — with "
                "`sr_trace_ray` on one thread (thread CPU time, %s, the median of %d passes), and the lattice's "
                "time is scaled to the full image's %ld pixels. The table row is the product's whole render, measured, not scaled "
                "(one thread: the table build plus the per-pixel pass). *fate ≠ exact*: lattice pixels whose "
                "fate (escaped, captured, failed, ...) differs from `exact`'s; *max angle*: the largest angle "
                "between a method's sky point and `exact`'s over the lattice pixels both call escaped; "
                "*colour ≠ exact*: lattice pixels whose 8-bit sky colour differs from the one `exact`'s sky "
                "point shows (the same picture, pixel for pixel, when 0).\n\n",
            f6->stride, f6->stride, f6->stride / 2, f6->stride, f6->stride / 2, f6->nx, f6->ny, f6->lattice_n,
            machine, f6->passes, f6->pixels);
    fprintf(md, "### Fig. 6 (rg = 0.5)\n\n");
    timing_table(md, f6);
    fprintf(md, "\n### Fig. 5 (no hole): no integration happens\n\n"
                "With rg = 0 the product integrates nothing: `sr_trace_ray` answers a scene with no hole in closed "
                "form (straight lines, through the same code as `exact`) whatever method it is given, and "
                "`sr_render`'s table for rg = 0 is empty and traces nothing. The public API has no way to force "
                "an integration at rg = 0, so the rows below time that shortcut (0 steps per ray for every "
                "method): the paper's Fig. 5 comparison of integrators is **not meaningful here**, because "
                "there is no integration to compare. The product renders Fig. 5 in %.1f ms (one thread, the "
                "whole image, %ld rays traced).\n\n",
            1e3 * f5->table.cpu, f5->stats.rays);
    timing_table(md, f5);

    double rk_s4 = full_ms(f6, rk) / full_ms(f6, s4), gl_s4 = full_ms(f6, gl) / full_ms(f6, s4);
    fprintf(md, "\n### Does each claim hold here?\n\n");
    fprintf(md, "- **Fig. 5: RK4 ≈ 39 min vs explicit ≈ 27 min (RK4 1.44× slower)**: **does not hold here: not testable**. "
                "At rg = 0 no method integrates (s4 %.1f ms, rk4 %.1f ms per full image, %.0f and %.0f steps a "
                "ray: the closed-form shortcut's time), so no method can be slower than another.\n",
            full_ms(f5, &f5->direct[CFG_S4]), full_ms(f5, &f5->direct[CFG_RK4]),
            (double)f5->direct[CFG_S4].steps / f5->direct[CFG_S4].rays,
            (double)f5->direct[CFG_RK4].steps / f5->direct[CFG_RK4].rays);
    fprintf(md, "- **Fig. 6: RK4 ≈ 39 min vs explicit ≈ 33 min (RK4 1.18× slower)**: %s. RK4 %.1f min, S4 %.1f min "
                "per full image on one thread (the paper: 16 CPUs): RK4/S4 = **%.2f×**, at the same τ and the "
                "same %.0f steps a ray (%.0f vs %.0f ns a step). In the paper's 8-D chart an S4 step is 3 × 9 exact flows with their "
                "sines, cosines and cube roots; an RK4 step is 4 evaluations of the geodesic equation.\n",
            slower_verdict(rk_s4), full_ms(f6, rk) / 6e4, full_ms(f6, s4) / 6e4, rk_s4, (double)s4->steps / s4->rays,
            1e9 * rk->cpu / rk->steps, 1e9 * s4->cpu / s4->steps);
    fprintf(md, "- **Fig. 6: implicit ≈ 30 h vs explicit ≈ 33 min (≈ 55×)**: %s. GL4 %.1f min vs S4 %.1f min: "
                "gl4/s4 = **%.2f×** (paper: 55×), %.1f fixed-point sweeps a step. A 2-stage Gauss–Legendre step "
                "from a good predictor converges to 1e-14 in a few sweeps of cheap evaluations; the paper's "
                "implicit timings came from Mathematica.\n",
            gl_s4 >= 55.0 / 2                ? "holds"
            : gl_s4 > 1 + TIMING_NOISE       ? "partly: slower, but far less"
                                             : slower_verdict(gl_s4),
            full_ms(f6, gl) / 6e4, full_ms(f6, s4) / 6e4, gl_s4, gl->steps ? (double)gl->iterations / gl->steps : 0.0);
    long poles = 0;
    fprintf(md, "- **The same picture** (against `exact` on the %d lattice pixels):", f6->lattice_n);
    for (int c = 0; c <= N_CONFIGS; c++) {
        const fig_timing *t = c < N_CONFIGS ? &f6->direct[c] : &f6->table;
        char diff[256];
        fate_diff_text(t, diff, sizeof diff);
        fprintf(md, "%s %s: fate differs at %s, worst sky angle %.1e rad over the %ld both call escaped, colour "
                    "differs at %ld",
                c ? ";" : "", c < N_CONFIGS ? CONFIGS[c].tag : "mode table", diff, t->max_angle, t->escaped_both,
                t->colour_diff);
        poles += t->diff_reason[SR_REASON_POLE];
    }
    fprintf(md, ".%s\n",
            poles ? " A `pole` pixel is a ray of the global frame that passed near the pole (the orbit planes of "
                    "the image's vertical centre line contain the pole axis) and was flagged failed rather than "
                    "given a sky point the tracer cannot vouch for; the planar frame has no pole."
                  : "");
    fprintf(md, "- **What the product does instead**: its own integration for this scene (%s, %s, %s "
                "step, τ = %g) traces a pixel in %.0f steps, %.0f× fewer than S4 at τ = 0.01, and would render "
                "the whole image direct in %.0f ms (%.2g× S4); mode table (at τ = 0.01) renders it in %.0f ms (%.2g× S4), "
                "tracing %ld rays for the whole image.\n",
            f6->product.method->name, sr_frame_name(f6->product.frame), sr_step_policy_name(f6->product.step),
            f6->product.tau, (double)df->steps / df->rays, ((double)s4->steps / s4->rays) / ((double)df->steps / df->rays),
            full_ms(f6, df), full_ms(f6, df) / full_ms(f6, s4), full_ms(f6, &f6->table),
            full_ms(f6, &f6->table) / full_ms(f6, s4), f6->stats.rays);
}

/* ---------------------------------------------------------- Fig. 8 and 9 */

/* The four-colour sky's quadrant colours, read from the sky itself (well
 * inside each quadrant, off its 30-degree net), and which quadrants lie
 * behind the observer (the hemisphere on the observer's side of the hole). */
typedef struct {
    float ref[4][3];
    int behind[4];
    long count[4][2]; /* pixels of each colour: [q][0] no hole, [q][1] with the hole */
    long dark[2];     /* too dark to classify: the shadow */
    long pixels;
} fig_four;

static void four_reference(const sr_sky *sky, const sr_scene *scene, fig_four *f)
{
    const double DEG = PI / 180, th = 75 * DEG;
    double P[3] = {sin(scene->observer.theta * DEG) * cos(scene->observer.phi * DEG),
                   sin(scene->observer.theta * DEG) * sin(scene->observer.phi * DEG),
                   cos(scene->observer.theta * DEG)};
    for (int q = 0; q < 4; q++) {
        double ph = (45 + 90 * q) * DEG, d[3] = {sin(th) * cos(ph), sin(th) * sin(ph), cos(th)};
        sr_sky_sample(sky, d, f->ref[q]);
        f->behind[q] = cos(ph) * P[0] + sin(ph) * P[1] > 0;
    }
}

/* Each pixel to the quadrant colour nearest in hue (cosine of the RGB
 * vectors: the net's lines only darken a colour), or dark. */
static void four_count(const uint8_t *rgb, long n, fig_four *f, int which)
{
    for (long i = 0; i < n; i++) {
        const uint8_t *p = rgb + 3 * i;
        double len = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
        if (len < 30) {
            f->dark[which]++;
            continue;
        }
        int best = 0;
        double best_c = -2;
        for (int q = 0; q < 4; q++) {
            const float *r = f->ref[q];
            double c = (p[0] * r[0] + p[1] * r[1] + p[2] * r[2]) /
                       (len * sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]));
            if (c > best_c)
                best_c = c, best = q;
        }
        f->count[best][which]++;
    }
}

static int four_colour_figures(const char *dir, int quick, fig_four *f)
{
    static const char *const names[2] = {"fig8.png", "fig9.png"};
    memset(f, 0, sizeof *f);
    sr_sky *sky = sr_sky_new_four_color();
    if (!sky) {
        fprintf(stderr, "bench_paper: out of memory for the four-colour sky\n");
        return -1;
    }
    int code = 0;
    for (int which = 0; which < 2 && code == 0; which++) {
        sr_scene scene;
        if ((code = figure_scene(&scene, which ? FIG_RG : 0.0, SR_SKY_FOUR_COLOR, FIG_TAU_TEXT, quick)) != 0)
            break;
        if (which == 0)
            four_reference(sky, &scene, f);
        uint8_t *rgb = NULL;
        sr_render_stats stats;
        if ((code = render_figure(dir, names[which], &scene, sky, NULL, &rgb, &stats, NULL)) != 0)
            break;
        f->pixels = (long)scene.camera.width * scene.camera.height;
        four_count(rgb, f->pixels, f, which);
        free(rgb);
    }
    sr_sky_free(sky);
    return code;
}

static const char *const QUADRANT_NAMES[4] = {"φ 0–90°", "φ 90–180°", "φ 180–270°", "φ 270–360°"};

static void write_four(FILE *md, const fig_four *f)
{
    long behind[2] = {0, 0};
    for (int q = 0; q < 4; q++)
        for (int w = 0; w < 2; w++)
            behind[w] += f->behind[q] ? f->count[q][w] : 0;
    fprintf(md, "\n## Fig. 8 and 9: the four-colour sky\n\n"
                "The paper's Fig. 7 paints the sky sphere in four plain colours, one per quadrant of longitude; "
                "looking at the hole with no hole there (Fig. 8) shows only the two colours in front, and with "
                "the hole (Fig. 9) \"the blue and green that should be behind the observer are seen in front\". "
                "The product's `four-color` sky (30° net lines), the same scene as Fig. 5/6:\n\n"
                "| Fig. 8: no hole | Fig. 9: rg = 0.5 |\n|---|---|\n| ![Fig. 8](fig8.png) | ![Fig. 9](fig9.png) "
                "|\n\nEach pixel of the rendered images classified by the nearest quadrant colour (by hue, read "
                "from the sky itself; pixels darker than 30/441 of white are the shadow):\n\n"
                "| quadrant | behind the observer? | pixels, no hole | pixels, with the hole |\n"
                "|---|---|---:|---:|\n");
    for (int q = 0; q < 4; q++)
        fprintf(md, "| %s (RGB %.2f %.2f %.2f) | %s | %ld | %ld |\n", QUADRANT_NAMES[q], f->ref[q][0], f->ref[q][1],
                f->ref[q][2], f->behind[q] ? "yes" : "no", f->count[q][0], f->count[q][1]);
    fprintf(md, "| dark (shadow) | | %ld | %ld |\n\n", f->dark[0], f->dark[1]);
    fprintf(md, "- **\"Colours from behind the observer appear in front\"**: %s. Without the hole %ld of %ld "
                "pixels show a colour from behind the observer; with the hole %ld do (%.1f%% of the image), in "
                "the ring around the shadow where light has turned by more than 90°.\n",
            behind[1] > 0 && behind[0] == 0 ? "holds" : "does not hold here", behind[0], f->pixels, behind[1],
            100.0 * behind[1] / f->pixels);
}

/* ------------------------------------------------------------- Fig. 10 */

typedef struct {
    sr_ladder_rung rung[LADDER_RUNGS];
    double cpu[LADDER_RUNGS];
    long rays[LADDER_RUNGS];
    int table_cached[LADDER_RUNGS];
    int n, width, height;
    /* exact sky points along each rung's centre row: the same star two
     * rungs deeper (median and largest angle, rad), and the control, one
     * rung deeper */
    double same2_median[LADDER_RUNGS], same2_max[LADDER_RUNGS], next_median[LADDER_RUNGS];
} fig_ladder;

/* exact's sky point for each pixel of the centre row (NaN: not escaped). */
static int centre_row(const sr_scene *scene, double (*sky)[3])
{
    sr_camera cam;
    sr_error err = {0};
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    if (sr_camera_from_scene(scene, &cam, &err) != SR_OK) {
        fprintf(stderr, "bench_paper: %s: %s\n", err.field, err.message);
        return -1;
    }
    sr_ray_setup s = {.rg = scene->rg, .sky_radius = scene->sky.radius};
    memcpy(s.position, cam.position, sizeof s.position);
    for (int i = 0; i < scene->camera.width; i++) {
        sr_ray_result r;
        sr_camera_direction(&cam, i + 0.5, 0.5 * scene->camera.height, s.direction);
        if (sr_trace_ray(&ex, &s, &r, NULL, NULL, &err) != SR_OK) {
            fprintf(stderr, "bench_paper: exact: %s: %s\n", err.field, err.message);
            return -1;
        }
        for (int k = 0; k < 3; k++)
            sky[i][k] = r.status == SR_RAY_ESCAPED ? r.sky[k] : NAN;
    }
    return 0;
}

/* Median and max angle between two rows' sky points where both escaped. */
static void row_angles(const double (*a)[3], const double (*b)[3], int w, double *work, double *median, double *max)
{
    size_t n = 0;
    *max = 0;
    for (int i = 0; i < w; i++)
        if (!isnan(a[i][0]) && !isnan(b[i][0])) {
            work[n] = bench_angle_between(a[i], b[i]);
            *max = fmax(*max, work[n++]);
        }
    *median = bench_median(work, n);
    if (n == 0)
        *max = NAN;
}

static int ladder_figures(const char *dir, int quick, const sr_sky *sky, fig_ladder *L)
{
    memset(L, 0, sizeof *L);
    L->n = LADDER_RUNGS;
    L->width = quick ? LADDER_W / 2 : LADDER_W;
    L->height = quick ? LADDER_H / 2 : LADDER_H;
    sr_scene base;
    if (figure_scene(&base, FIG_RG, SR_SKY_STARS, FIG_TAU_TEXT, 0) != 0)
        return -1;
    base.camera.width = L->width;
    base.camera.height = L->height;
    sr_table_cache *tables = sr_table_cache_new(FIG_TABLE_BYTES);
    double(*rows)[3] = calloc((size_t)L->n * (size_t)L->width, sizeof *rows);
    double *work = calloc((size_t)L->width, sizeof *work);
    int code = tables && rows && work ? 0 : -1;
    if (code)
        fprintf(stderr, "bench_paper: out of memory for the ladder\n");
    for (int k = 0; k < L->n && code == 0; k++) {
        sr_scene rung;
        sr_error err = {0};
        if (sr_ladder_scene(&base, k, &rung, &L->rung[k], &err) != SR_OK) {
            fprintf(stderr, "bench_paper: ladder rung %d: %s: %s\n", k, err.field, err.message);
            code = -1;
            break;
        }
        char name[64];
        snprintf(name, sizeof name, "fig10_rung%d.png", k);
        uint8_t *rgb = NULL;
        sr_render_stats stats;
        code = render_figure(dir, name, &rung, sky, tables, &rgb, &stats, &L->cpu[k]);
        free(rgb);
        L->rays[k] = stats.rays;
        L->table_cached[k] = stats.table_cached;
        if (code == 0)
            code = centre_row(&rung, rows + (size_t)k * L->width);
    }
    for (int k = 0; k + 1 < L->n && code == 0; k++) {
        double unused;
        const double(*a)[3] = (const double(*)[3])(rows + (size_t)k * L->width);
        row_angles(a, a + L->width, L->width, work, &L->next_median[k], &unused);
        if (k + 2 < L->n)
            row_angles(a, a + 2 * (size_t)L->width, L->width, work, &L->same2_median[k], &L->same2_max[k]);
    }
    free(work);
    free(rows);
    sr_table_cache_free(tables);
    return code;
}

static void write_ladder(FILE *md, const fig_ladder *L)
{
    fprintf(md, "\n## Fig. 10: the nested spacetime, zoomed\n\n"
                "The paper zooms Fig. 6 toward the shadow's edge three times and finds the same stars again in "
                "the innermost frame (its red frame), \"stretched vertically\": so stretched that it is shown "
                "compressed 200× vertically against the first zoom. `sr_ladder_scene` on Fig. 6's scene (%dx%d, "
                "mode table, one table for every rung) frames rung k on the image of order k + ½, "
                "e^(−πk) closer to the edge; the shadow's edge is near each frame's left border:\n\n"
                "| rung | image | fov (deg) | magnification | aim ε outside the edge (rad) | centre order | render "
                "ms (1 thread) |\n|---:|---|---:|---:|---:|---:|---:|\n",
            L->width, L->height);
    for (int k = 0; k < L->n; k++)
        fprintf(md, "| %d | ![rung %d](fig10_rung%d.png) | %.3g | %.3g | %.3g | %.2f | %.1f%s |\n", k, k, k,
                L->rung[k].fov, L->rung[0].fov / L->rung[k].fov, L->rung[k].epsilon, L->rung[k].centre_order,
                1e3 * L->cpu[k], L->table_cached[k] ? " (table cached)" : "");
    fprintf(md, "\n**The same stars, two rungs deeper.** Along each rung's centre row (the line through the aim "
                "point, in one orbit plane) the angle between `exact`'s sky point at pixel i of rung k and at "
                "pixel i of rung k + 2 (two more half-turns, e^(2π) closer), and, as a control, of rung "
                "k + 1 (one more half-turn: the other side of the sky):\n\n"
                "| rungs | median angle (rad) | max angle (rad) | control k, k + 1: median (rad) |\n"
                "|---|---:|---:|---:|\n");
    for (int k = 0; k + 2 < L->n; k++)
        fprintf(md, "| %d, %d | %.2e | %.2e | %.2f |\n", k, k + 2, L->same2_median[k], L->same2_max[k],
                L->next_median[k]);
    int deep = L->n - 3;
    if (deep < 0) {
        fprintf(md, "\n(Too few rungs for the two-rung comparison.)\n");
        return;
    }
    /* the same stars: the sky points two rungs apart agree to under 1%% of
     * the distance between those one rung apart (the control) */
    int same = L->same2_median[deep] < 0.01 * L->next_median[deep];
    fprintf(md, "\n- **\"The same stars repeat\"**: %s. From rung %d to %d the centre row shows the same sky "
                "points to a median %.1e rad, %.2g%% of the control's %.2f rad (the criterion: under 1%%); the "
                "agreement improves with depth (the table above) as each half-turn's shrinking approaches e^π.\n",
            same ? "holds" : "does not hold here", deep, deep + 2, L->same2_median[deep],
            100 * L->same2_median[deep] / L->next_median[deep], L->next_median[deep]);
    fprintf(md, "- **\"The innermost zoom compressed 200× vertically\"**: our rungs are not compressed: each keeps "
                "the camera's aspect, so rung %d spans %.0f× less of the sky along the edge (vertically) than rung "
                "%d while radially it shows the same stars, which become vertical streaks — the stretching the "
                "paper compressed away. The paper's 200× between its first and innermost zoom lies between one "
                "rung (e^π = %.1f) and two (e^(2π) = %.0f); it does not state its zoom factors.\n",
            deep + 2, L->rung[deep].fov / L->rung[deep + 2].fov, deep, exp(PI), exp(2 * PI));
}

/* ---------------------------------------------------------------- entry */


int bench_paper_figures(const char *out, int quick, FILE *md)
{
    const double started = bench_wall_seconds();
    char machine[320];
    bench_machine(machine, sizeof machine);
    sr_sky *stars = sr_sky_new_stars();
    fig_starfield *sf = calloc(2, sizeof *sf);
    fig_four four;
    fig_ladder ladder;
    int code = stars && sf ? 0 : -1;
    if (code)
        fprintf(stderr, "bench_paper: out of memory for the figures\n");
    if (code == 0)
        code = starfield_figure(out, "fig5.png", 0.0, quick, stars, &sf[0]);
    if (code == 0)
        code = starfield_figure(out, "fig6.png", FIG_RG, quick, stars, &sf[1]);
    if (code == 0)
        code = four_colour_figures(out, quick, &four);
    if (code == 0) {
        fprintf(stderr, "bench_paper: the zoom ladder\n");
        code = ladder_figures(out, quick, stars, &ladder);
    }
    if (code == 0) {
        write_starfield(md, &sf[0], &sf[1], machine);
        write_four(md, &four);
        write_ladder(md, &ladder);
        fprintf(md, "\nMaking these image figures took %.0f s of wall time in this run (Fig. 2/3 above: the "
                    "rest of the run).\n", bench_wall_seconds() - started);
    }
    free(sf);
    sr_sky_free(stars);
    return code;
}
