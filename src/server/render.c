/* render.c — the render pipeline (render.h): parse through the io layer,
 * check limits, key and ETag, canonical URL, render through sr_render_png
 * with the slot's thread count and cancel flag, record metrics, cache.
 * Must not: parse scene fields itself (the parameter table does), or render
 * without a slot.
 */
#include "render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params_impl.h"
#include "util.h"

/* The cost model behind --max-cost, calibrated on `symray trace --mode direct`
 * and on the X-Symray-Steps of direct renders (64 x 36, 2026-12):
 *
 * hybrid: the step is tau inside 4 rg and grows with r outside, so a ray
 * costs about (4 rg / tau) x (HYBRID_NEAR + ln(r_in / 4 rg) + ln(r_out / 4 rg)):
 * in from the observer and out to the sky sphere (or to the weak-field tail,
 * HYBRID_TAIL_R rg, when the sky is at infinity). Measured means: default
 * scene 489 steps (estimate 722), tau 0.004: 4877 (7220), tau 0.0004: 49216
 * (72200), rg 0.5: 496 (792), rg 0.5 with tau 0.01: 992 (1583), sky.radius
 * 1e6: 1390 (1804), observer.r 1e5 at fov 0.02: 1299 (1574); one pixel at
 * tau 1e-4: 229978 (288756). Mostly captured views cost less (fov 5: 225).
 *
 * adaptive (dopri5): the first step hardly matters; steps go as tol^(-1/5)
 * above a floor, with a milder growth per e-fold of distance. Measured
 * means: tolerance 1e-10: 141 (225), 1e-6: 27 (48), 1e-13: 552 (852), 1e-14:
 * 873 (1342), 0.1: 8.6 (18); sky.radius 1e6: 208 (441). */
#define HYBRID_NEAR 4.0
#define HYBRID_TAIL_R 20.0
#define ADAPTIVE_STEPS 150.0 /* at ADAPTIVE_TOLERANCE, before the distance factor */
#define ADAPTIVE_TOLERANCE 1e-10
#define ADAPTIVE_FLOOR 10.0
#define ADAPTIVE_PER_LOG 0.125 /* distance factor 1 + ADAPTIVE_PER_LOG x (the logs) */
/* Rays traced to build one deflection table (mode table): measured 275-600. */
#define TABLE_RAYS_ESTIMATE 1000.0

static double log_over(double r, double r0) { return r > r0 ? log(r / r0) : 0.0; }

double srv_ray_steps(const sr_scene *s)
{
    const sr_integration *in = &s->integrator;
    if (s->rg == 0 || !in->method || (in->method->flags & SR_METHOD_CLOSED_FORM))
        return 1;
    const double near = 4 * s->rg;
    const double out = isfinite(s->sky.radius) ? s->sky.radius : HYBRID_TAIL_R * s->rg;
    const double logs = log_over(s->observer.r, near) + log_over(out, near);
    double per;
    if (in->method->flags & SR_METHOD_ADAPTIVE) {
        per = (ADAPTIVE_STEPS * pow(in->tolerance / ADAPTIVE_TOLERANCE, -0.2) + ADAPTIVE_FLOOR) *
              (1 + ADAPTIVE_PER_LOG * logs);
    } else if (in->step == SR_STEP_FIXED) { /* the whole path at tau */
        double reach = isfinite(s->sky.radius) ? s->sky.radius : 4 * s->observer.r;
        per = 2 * (reach + s->observer.r) / in->tau;
    } else {
        per = near / in->tau * (HYBRID_NEAR + logs);
    }
    per = ceil(per);
    return per < (double)in->max_steps ? per : (double)in->max_steps;
}

double srv_steps_per_ray(const sr_scene *s)
{
#if SRV_HAVE_TABLES
    if (s->rg != 0 && sr_scene_effective_mode(s, NULL) == SR_MODE_TABLE)
        return 1; /* a lookup; the table's own rays are srv_table_cost */
#endif
    return srv_ray_steps(s);
}

double srv_table_cost(const sr_scene *s)
{
#if SRV_HAVE_TABLES
    if (s->rg != 0 && sr_scene_effective_mode(s, NULL) == SR_MODE_TABLE)
        return TABLE_RAYS_ESTIMATE * srv_ray_steps(s); /* a few hundred rays traced directly */
#endif
    (void)s;
    return 0;
}

double srv_render_cost(const sr_scene *s)
{
    int w, h; /* the pixels drawn: the crop's, or the whole image's */
    sr_scene_window(s, NULL, NULL, &w, &h);
    double rays = (double)w * h * s->camera.samples * s->camera.samples;
    return rays * srv_steps_per_ray(s) + srv_table_cost(s);
}

int srv_check_limits(const srv_app *app, const sr_scene *s, double max_cost, srv_problem *pb)
{
    const srv_config *c = &app->cfg;
    int w, h; /* a crop renders (and is limited by) its own pixels */
    sr_scene_window(s, NULL, NULL, &w, &h);
    const int cropped = s->crop.width > 0;
    long long pixels = (long long)w * h;
    if (pixels > c->max_pixels)
        return problem_limit(pb, 422, cropped ? "crop.width" : "camera.width", "max-pixels", (double)c->max_pixels,
                             "%s = %d x %d = %lld pixels; this server renders at most %ld pixels (--max-pixels)%s",
                             cropped ? "crop.width x crop.height" : "camera.width x camera.height", w, h, pixels,
                             c->max_pixels, cropped ? "" : "; render the image in tiles with crop");
    if (s->camera.samples > c->max_samples)
        return problem_limit(pb, 422, "camera.samples", "max-samples", (double)c->max_samples,
                             "camera.samples = %d; this server allows at most %ld (--max-samples)",
                             s->camera.samples, c->max_samples);
    if (s->integrator.max_steps > c->max_steps)
        return problem_limit(pb, 422, "integrator.max_steps", "max-steps", (double)c->max_steps,
                             "integrator.max_steps = %ld; this server allows at most %ld (--max-steps)",
                             s->integrator.max_steps, c->max_steps);
    double rays = (double)pixels * s->camera.samples * s->camera.samples;
    double cost = srv_render_cost(s);
    if (cost > max_cost)
        return problem_limit(pb, 422, "", max_cost == c->max_cost ? "max-cost" : "job-max-cost", max_cost,
                             "the estimated cost is %.3g ray-steps (%.0f samples x %.0f steps each, plus any "
                             "table); this server allows at most %.3g (--%s); use fewer pixels or samples, or "
                             "POST /v1/jobs",
                             cost, rays, srv_steps_per_ray(s), max_cost,
                             max_cost == c->max_cost ? "max-cost" : "job-max-cost");
    return 0;
}

/* ------------------------------------------------------------ key, URL */

static int by_path(const void *a, const void *b)
{
    return strcmp((*(const sr_param *const *)a)->path, (*(const sr_param *const *)b)->path);
}

/* /v1/render.png?k=v&... : the parameters whose text differs from the
 * default's, sorted by path, percent-encoded. */
static char *canonical_url(const sr_scene *s)
{
    size_t n = sr_param_count();
    const sr_param **rows = malloc(n * sizeof *rows);
    size_t cap = 4096, len = 0;
    char *url = malloc(cap);
    if (!rows || !url) {
        free(rows);
        free(url);
        return NULL;
    }
    for (size_t i = 0; i < n; i++)
        rows[i] = sr_param_at(i);
    qsort(rows, n, sizeof *rows, by_path);
    sr_scene d;
    sr_scene_defaults(&d);
    len = (size_t)snprintf(url, cap, "/v1/render.png");
    int first = 1, ok = 1;
    for (size_t i = 0; ok && i < n; i++) {
        char value[512], def[512];
        sr_param_get_text(rows[i], s, value, sizeof value);
        sr_param_get_text(rows[i], &d, def, sizeof def);
        if (strcmp(value, def) == 0)
            continue;
        ok = len + 2 < cap;
        if (ok) {
            url[len++] = first ? '?' : '&';
            first = 0;
        }
        ok = ok && srv_url_encode(url, cap, &len, rows[i]->path) == 0 && len + 2 < cap;
        if (ok)
            url[len++] = '=';
        ok = ok && srv_url_encode(url, cap, &len, value) == 0;
    }
    free(rows);
    if (!ok) {
        free(url);
        return NULL;
    }
    url[len] = '\0';
    return url;
}

/* key = version, canonical scene JSON and sky hash; ETag = its FNV-1a 64. */
static int make_key(srv_render_req *rq)
{
    char *json = sr_scene_to_json(&rq->scene);
    if (!json)
        return -1;
    size_t need = strlen(json) + 96;
    char *key = malloc(need);
    if (!key) {
        free(json);
        return -1;
    }
    snprintf(key, need, "symray %s\n%s\nsky %016llx", SYMRAY_VERSION, json, (unsigned long long)rq->sky_hash);
    free(json);
    free(rq->key);
    rq->key = key;
    rq->key_hash = srv_fnv1a(SRV_FNV_SEED, key, strlen(key));
    snprintf(rq->etag, sizeof rq->etag, "\"sr-%016llx\"", (unsigned long long)rq->key_hash);
    return 0;
}

static int out_of_memory(srv_problem *pb)
{
    problem_set(pb, 503, "out-of-memory", "Server out of memory", "", "out of memory");
    pb->retry_after = 1;
    return -1;
}

int render_req_finish(srv_app *app, srv_render_req *rq, double max_cost, srv_problem *pb)
{
    if (srv_check_limits(app, &rq->scene, max_cost, pb) != 0)
        return -1;
    if (skies_scene_hash(app->skies, &rq->scene, &rq->sky_hash, pb) != 0)
        return -1;
    if (make_key(rq) != 0 || !(rq->canonical_url = canonical_url(&rq->scene)))
        return out_of_memory(pb);
    return 0;
}

int render_req_from_json(srv_app *app, const char *body, size_t len, double max_cost, srv_render_req *rq,
                         srv_problem *pb)
{
    memset(rq, 0, sizeof *rq);
    sr_scene_defaults(&rq->scene);
    sr_error err = {{0}, {0}};
    sr_status st = sr_scene_from_json(body, len, &rq->scene, &err);
    if (st != SR_OK)
        return problem_from_sr(pb, st, &err);
    return render_req_finish(app, rq, max_cost, pb);
}

int render_req_from_query(srv_app *app, const srv_kv *kv, size_t n, srv_render_req *rq, srv_problem *pb)
{
    memset(rq, 0, sizeof *rq);
    sr_scene_defaults(&rq->scene);
    sr_error err = {{0}, {0}};
    for (size_t i = 0; i < n; i++) {
        if (!kv[i].value)
            return problem_set(pb, 400, "malformed-query", "Malformed query", kv[i].key,
                               "query parameter \"%.60s\" needs a value (%.60s=VALUE)", kv[i].key, kv[i].key);
        for (size_t j = 0; j < i; j++) /* as a JSON body may not repeat a key */
            if (strcmp(kv[j].key, kv[i].key) == 0) {
                problem_set(pb, 400, "malformed-query", "Malformed query", kv[i].key,
                            "query parameter \"%.60s\" is given more than once; give it once", kv[i].key);
                snprintf(pb->allowed, sizeof pb->allowed, "each parameter at most once");
                return -1;
            }
        sr_status st = sr_scene_set(&rq->scene, kv[i].key, kv[i].value, &err);
        if (st != SR_OK)
            return problem_from_sr(pb, st, &err);
    }
    sr_status st = sr_scene_validate(&rq->scene, &err);
    if (st != SR_OK)
        return problem_from_sr(pb, st, &err);
    return render_req_finish(app, rq, app->cfg.max_cost, pb);
}

void render_req_free(srv_render_req *rq)
{
    free(rq->key);
    free(rq->canonical_url);
    rq->key = rq->canonical_url = NULL;
}

/* ---------------------------------------------------------------- render */

static int cancelled(srv_app *app, const srv_ticket *t, srv_problem *pb)
{
    switch ((srv_cancel_reason)t->reason) {
    case CANCEL_DEADLINE:
        metrics_reject(app->metrics, REJECT_DEADLINE);
        problem_limit(pb, 504, "", "deadline", t->run_seconds,
                      "the render ran past this server's deadline of %g s and was cancelled "
                      "(--deadline; use fewer pixels, or POST /v1/jobs)",
                      t->run_seconds);
        pb->slug = SRV_DEADLINE_SLUG;
        pb->title = SRV_DEADLINE_TITLE;
        return -1;
    case CANCEL_CLIENT_GONE:
        metrics_reject(app->metrics, REJECT_CLIENT_GONE);
        return problem_set(pb, 0, "client-gone", "Client disconnected", "", "the client disconnected");
    case CANCEL_USER: return problem_set(pb, 409, "cancelled", "Cancelled", "", "the job was cancelled");
    case CANCEL_SHUTDOWN:
    case CANCEL_NONE: break;
    }
    problem_set(pb, 503, "draining", "Shutting down", "", "the server is shutting down; the render was cancelled");
    pb->retry_after = 5;
    return -1;
}

int render_run(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
               void *progress_ctx, srv_png **out, srv_problem *pb)
{
    *out = NULL;
    srv_sky_ref *sky = NULL;
    uint64_t hash = 0;
    if (skies_acquire(app->skies, &rq->scene, &sky, &hash, pb) != 0)
        return -1;
    if (hash != rq->sky_hash) { /* the stored sky changed since the ETag was made */
        rq->sky_hash = hash;
        if (make_key(rq) != 0) {
            sky_ref_release(sky);
            return out_of_memory(pb);
        }
    }
    sr_render_control ctl = {.progress = progress, .ctx = progress_ctx, .cancel = &t->cancel,
                             .threads = app->threads};
#if SRV_HAVE_TABLES
    ctl.tables = app->tables;
#endif
    sr_render_stats stats = {0};
    sr_bytes png = {0};
    sr_error err = {{0}, {0}};
    double started = srv_now();
    sr_status st = sr_render_png(&rq->scene, sky_ref_sky(sky), &ctl, &png, &stats, &err);
    double seconds = srv_now() - started;
    sky_ref_release(sky);
    if (st == SR_ECANCELLED) {
        free(png.data);
        return cancelled(app, t, pb);
    }
    if (st != SR_OK) {
        free(png.data);
        return problem_from_sr(pb, st, &err);
    }
    metrics_render(app->metrics, seconds, &stats);
    *out = cache_put(app->cache, rq->key, rq->key_hash, &png, seconds * 1e3, &stats);
    if (*out && t->cancel && t->reason == CANCEL_CLIENT_GONE) { /* finished as they left: keep it cached */
        png_release(*out);
        *out = NULL;
        return cancelled(app, t, pb);
    }
    return *out ? 0 : out_of_memory(pb);
}
