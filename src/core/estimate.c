/* estimate.c — what a render or a trace will cost before it runs: rays and
 * expected steps per ray from the scene's mode, step rule and distances.
 * The one cost model: the server's admission (--max-cost), its estimate
 * endpoint and the page all read it through sr_estimate_scene. Must not:
 * trace anything (it is called on every request).
 *
 * Calibrated on `symray trace --mode direct` and on the X-Symray-Steps of
 * direct renders (64 x 36, 2026-12); tests/api/cost.test.mjs keeps it within
 * 1-3x of the measured cost on 15 scenes.
 *
 * hybrid: the step is tau inside SR_HYBRID_NEAR rg and grows with r outside,
 * so a ray costs about (4 rg / tau) x (HYBRID_NEAR_STEPS + u(r_in) +
 * u(r_out)), u the steps of the growing zone (hybrid_units): in from the
 * observer and out to the sky sphere (or to the weak-field tail,
 * SR_TAIL_MIN_R rg, when the sky is at infinity). Measured means (64 x 36,
 * mode direct, 2026-12-25, the rule whose step outgrows r): default scene
 * (kahanli8-grouped, tau 0.15) 79 steps (estimate 166), tau 0.015: 781
 * (1657), rg 0.5: 59 (173), rg 0.5 with tau 0.01: 437 (1295), sky.radius
 * 1e6: 132 (228), observer.r 1e5 at fov 0.02: 107 (216), yoshida6-grouped at
 * its 0.04: 294 (622). Mostly captured views cost less (fov 5: 46). Before
 * that rule (yoshida6-grouped at 0.04, growing like r): default 489 (722),
 * sky.radius 1e6 1390 (1804).
 *
 * adaptive (dopri5): the first step hardly matters; steps go as tol^(-1/5)
 * above a floor, with a milder growth per e-fold of distance. Measured
 * means: tolerance 1e-10: 141 (225), 1e-6: 27 (48), 1e-13: 552 (852), 1e-14:
 * 873 (1342), 0.1: 8.6 (18); sky.radius 1e6: 208 (441).
 */
#include <math.h>

#include "policy.h"
#include "symray.h"

#define HYBRID_NEAR_STEPS 4.0 /* the zone inside SR_HYBRID_NEAR rg, in units of its e-folds */
#define ADAPTIVE_STEPS 150.0  /* at ADAPTIVE_TOLERANCE, before the distance factor */
#define ADAPTIVE_TOLERANCE 1e-10
#define ADAPTIVE_FLOOR 10.0
#define ADAPTIVE_PER_LOG 0.125 /* distance factor 1 + ADAPTIVE_PER_LOG x (the logs) */
/* Rays traced to build one deflection table (mode table), in units of one
 * pixel's ray (the table's rays differ in length: its steps / ray_steps).
 * A clean table (the integrator's noise below table_tolerance) needs about
 * TABLE_RAYS[k] at table_tolerance 10^-(5 + 2k), between them by log
 * interpolation: the interpolation's h^8 error, then (below 1e-10) the
 * double-precision floor near the shadow's edge. An integrator whose own
 * noise in the swept angle passes the tolerance makes the refinement chase
 * it (until its halvings stall), so the table grows by a factor of
 * 3 + log10(noise / tolerance), 1 to 4. The noise of a fixed or hybrid step
 * of order p is about 10^(1 - 2.5 p) (tau / rg)^3.6; an adaptive method's
 * about its tolerance / 3000; the closed form has none. Fitted (2026-12)
 * to the tables built over tolerance 1e-5..1e-13 x seven methods (orders
 * 2-8, dopri5) x tau 0.01, 0.04, 0.1 rg at the default eye, and checked at
 * eyes 5-1000 rg: 1.05-2.8x the traced cost (tests/api/cost.test.mjs keeps
 * a grid of them within 1-3x). The last two raised 12 % (2026-12-25) when
 * the hybrid step of orders 6 and up began to outgrow r: yoshida6-grouped's
 * table at tau 0.1 and 1e-12 then traced 1.09x the old estimate. */
static const double TABLE_RAYS[] = {111, 148, 238, 1250, 2250};
#define TABLE_RAYS_N (sizeof TABLE_RAYS / sizeof TABLE_RAYS[0])
#define TABLE_NOISE_MAX_GROWTH 4.0

static double log_over(double r, double r0) { return r > r0 ? log(r / r0) : 0.0; }

/* Steps from SR_HYBRID_NEAR rg out to r, in units of near / tau: the
 * integral of dq / g(q), q = r / near, g the hybrid rule's growth
 * (step_control.h): ln q growing like r; 2 (1 - q^(-1/2)) growing like
 * r^(3/2), then ln(q / q_far) / sqrt(q_far) beyond q_far. */
static double hybrid_units(double r, double near, int outgrow)
{
    if (!outgrow)
        return log_over(r, near);
    const double q = r / near, q_far = SR_HYBRID_FAR / SR_HYBRID_NEAR;
    if (q <= 1.0)
        return 0.0;
    if (q <= q_far)
        return 2.0 * (1.0 - 1.0 / sqrt(q));
    return 2.0 * (1.0 - 1.0 / sqrt(q_far)) + log(q / q_far) / sqrt(q_far);
}

double sr_estimate_ray_steps(const sr_scene *s)
{
    const sr_integration *in = &s->integrator;
    if (s->rg == 0 || !in->method || (in->method->flags & SR_METHOD_CLOSED_FORM))
        return 1;
    const double near = SR_HYBRID_NEAR * s->rg;
    const double out = isfinite(s->sky.radius) ? s->sky.radius : SR_TAIL_MIN_R * s->rg;
    const double logs = log_over(s->observer.r, near) + log_over(out, near);
    double per;
    if (in->method->flags & SR_METHOD_ADAPTIVE) {
        double at_tol =
            ADAPTIVE_STEPS * pow(in->tolerance / ADAPTIVE_TOLERANCE, -1.0 / SR_ADAPTIVE_ERROR_ORDER);
        per = (at_tol + ADAPTIVE_FLOOR) * (1 + ADAPTIVE_PER_LOG * logs);
    } else if (in->step == SR_STEP_FIXED) { /* the whole path at tau */
        double reach = isfinite(s->sky.radius) ? s->sky.radius : 4 * s->observer.r;
        per = 2 * (reach + s->observer.r) / in->tau;
    } else {
        const int outgrow = sr_hybrid_outgrows(in->method);
        per = near / in->tau *
              (HYBRID_NEAR_STEPS + hybrid_units(s->observer.r, near, outgrow) + hybrid_units(out, near, outgrow));
    }
    per = ceil(per);
    return per < (double)in->max_steps ? per : (double)in->max_steps;
}

/* The integrator's own noise in a table ray's swept angle (rad). */
static double table_noise(const sr_scene *s)
{
    const sr_integration *in = &s->integrator;
    if (!in->method || (in->method->flags & SR_METHOD_CLOSED_FORM))
        return 0;
    if (in->method->flags & SR_METHOD_ADAPTIVE)
        return in->tolerance / 3000;
    return pow(10, 1 - 2.5 * in->method->order) * pow(in->tau / s->rg, 3.6);
}

/* Rays (in pixel-ray units) the table of s traces: see TABLE_RAYS. */
double sr_estimate_table_rays(const sr_scene *s)
{
    if (!(s->rg > 0))
        return 0;
    double x = (-log10(s->table_tolerance) - 5) / 2; /* 0 at 1e-5, 4 at 1e-13 */
    if (x < 0)
        x = 0;
    if (x > TABLE_RAYS_N - 1)
        x = TABLE_RAYS_N - 1;
    size_t k = (size_t)x < TABLE_RAYS_N - 1 ? (size_t)x : TABLE_RAYS_N - 2;
    double t = x - (double)k;
    double clean = exp(log(TABLE_RAYS[k]) * (1 - t) + log(TABLE_RAYS[k + 1]) * t);
    double noise = table_noise(s);
    double growth = noise > 0 ? 3 + log10(noise / s->table_tolerance) : 1;
    if (growth < 1)
        growth = 1;
    if (growth > TABLE_NOISE_MAX_GROWTH)
        growth = TABLE_NOISE_MAX_GROWTH;
    return clean * growth;
}

void sr_estimate_scene(const sr_scene *s, sr_estimate *out)
{
    int w, h; /* the pixels drawn: the crop's, or the whole image's */
    sr_scene_window(s, NULL, NULL, &w, &h);
    out->mode = sr_scene_effective_mode(s, NULL);
    out->rays = (double)w * h * s->camera.samples * s->camera.samples;
    out->ray_steps = sr_estimate_ray_steps(s);
    const int table = s->rg != 0 && out->mode == SR_MODE_TABLE;
    out->steps_per_ray = table ? 1 : out->ray_steps; /* a lookup; the table's own rays are table_steps */
    out->table_steps = table ? sr_estimate_table_rays(s) * out->ray_steps : 0;
    out->cost = out->rays * out->steps_per_ray + out->table_steps;
}

/* A film's pixel costs its frame's share and, beyond that, its encoding:
 * lossy WebP measured ~43 ns a pixel here (bench/bench_film) against the
 * ~350 ns a ray-step the daemon calibrates on this machine, an eighth of a
 * step; counted as half, leaving room for lossless frames. */
#define FILM_ENCODE_STEPS_PER_PIXEL 0.5

void sr_estimate_film(const sr_scene *film, sr_estimate *out)
{
    sr_scene first;
    if (sr_film_frame(film, 0, &first, NULL) != SR_OK)
        first = *film; /* an invalid film is refused before it costs anything: any figure will do */
    sr_estimate_scene(&first, out);
    const double frames = film->animation.frames;
    int w, h;
    sr_scene_window(film, NULL, NULL, &w, &h);
    /* one table serves every frame from one eye; a fall needs one a frame */
    const double tables = film->animation.path == SR_FILM_INFALL ? frames : 1;
    out->rays *= frames;
    out->table_steps *= tables;
    out->cost = out->rays * out->steps_per_ray + out->table_steps + frames * w * h * FILM_ENCODE_STEPS_PER_PIXEL;
}
