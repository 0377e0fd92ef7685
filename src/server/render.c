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

#include "symray_io.h"
#include "util.h"

/* What a kind of request may spend: its cost setting, its deadline setting
 * and the threads it renders with. */
typedef struct {
    const char *cost_flag, *deadline_flag;
    double max_cost, deadline;
} budget;

static budget budget_of(const srv_app *app, srv_budget b)
{
    const srv_config *c = &app->cfg;
    if (b == BUDGET_JOB)
        return (budget){"job-max-cost", "job-deadline", c->job_max_cost, c->job_deadline};
    return (budget){"max-cost", "deadline", c->max_cost, c->deadline};
}

double srv_estimated_seconds(const srv_app *app, double cost, int threads)
{
    return cost * app->seconds_per_step / (threads > 0 ? threads : 1);
}

int srv_check_cost(const srv_app *app, double cost, int threads, srv_budget which, const char *field,
                   const char *advice, srv_problem *pb)
{
    const budget b = budget_of(app, which);
    if (cost > b.max_cost)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, field, b.cost_flag, b.max_cost,
                             "the estimated cost is %.3g ray-steps; this server allows at most %.3g (--%s)%s", cost,
                             b.max_cost, b.cost_flag, advice ? advice : "");
    double seconds = srv_estimated_seconds(app, cost, threads);
    if (seconds > b.deadline)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, field, b.deadline_flag, b.deadline,
                             "the estimated time is %.3g s (%.3g ray-steps at %.3g ns each on %d threads), more than "
                             "this server's deadline of %g s (--%s), so it could not finish%s",
                             seconds, cost, app->seconds_per_step * 1e9, threads > 0 ? threads : 1, b.deadline,
                             b.deadline_flag, advice ? advice : "");
    return 0;
}

/* What one render (a still, or a film's frame) may hold: its pixels (a
 * crop's own), samples and step budget. */
static int check_render_size(const srv_app *app, const sr_scene *s, srv_problem *pb)
{
    const srv_config *c = &app->cfg;
    int w, h; /* a crop renders (and is limited by) its own pixels */
    sr_scene_window(s, NULL, NULL, &w, &h);
    const int cropped = s->crop.width > 0;
    long long pixels = (long long)w * h;
    if (pixels > c->max_pixels)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, cropped ? "crop.width" : "camera.width", "max-pixels",
                             (double)c->max_pixels,
                             "%s = %d x %d = %lld pixels; this server renders at most %ld pixels (--max-pixels)%s",
                             cropped ? "crop.width x crop.height" : "camera.width x camera.height", w, h, pixels,
                             c->max_pixels, cropped ? "" : "; render the image in tiles with crop");
    if (s->camera.samples > c->max_samples)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, "camera.samples", "max-samples", (double)c->max_samples,
                             "camera.samples = %d; this server allows at most %ld (--max-samples)",
                             s->camera.samples, c->max_samples);
    if (s->integrator.max_steps > c->max_steps)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, "integrator.max_steps", "max-steps", (double)c->max_steps,
                             "integrator.max_steps = %ld; this server allows at most %ld (--max-steps)",
                             s->integrator.max_steps, c->max_steps);
    return 0;
}

int srv_check_limits(const srv_app *app, const sr_scene *s, srv_budget which, srv_problem *pb)
{
    if (check_render_size(app, s, pb) != 0)
        return -1;
    sr_estimate e;
    sr_estimate_scene(s, &e);
    const budget b = budget_of(app, which);
    if (e.cost > b.max_cost)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, "", b.cost_flag, b.max_cost,
                             "the estimated cost is %.3g ray-steps (%.0f samples x %.0f steps each, plus any "
                             "table); this server allows at most %.3g (--%s); use fewer pixels or samples, or "
                             "POST /v1/jobs",
                             e.cost, e.rays, e.steps_per_ray, b.max_cost, b.cost_flag);
    return srv_check_cost(app, e.cost, app->threads, which, "",
                          which == BUDGET_RENDER ? "; use fewer pixels or samples, or POST /v1/jobs" : NULL, pb);
}

int srv_check_film_limits(const srv_app *app, const sr_scene *film, srv_budget which, srv_problem *pb)
{
    const srv_config *c = &app->cfg;
    if (check_render_size(app, film, pb) != 0) /* each frame is a render */
        return -1;
    int w, h;
    sr_scene_window(film, NULL, NULL, &w, &h);
    const double frame_pixels = (double)film->animation.frames * w * h;
    if (which == BUDGET_RENDER && frame_pixels > (double)c->film_frame_pixels)
        return problem_limit(pb, PB_LIMIT_EXCEEDED, "animation.frames", "film-frame-pixels",
                             (double)c->film_frame_pixels,
                             "animation.frames x camera.width x camera.height = %d x %d x %d = %.0f; this server "
                             "answers films of at most %ld at once (--film-frame-pixels): use fewer frames or "
                             "pixels, or POST /v1/jobs with the film (an <img> cannot follow a job)",
                             film->animation.frames, w, h, frame_pixels, c->film_frame_pixels);
    sr_estimate e;
    sr_estimate_film(film, &e);
    return srv_check_cost(app, e.cost, app->threads, which, "animation.frames",
                          which == BUDGET_RENDER ? "; use fewer frames or pixels, or POST /v1/jobs with the film" : NULL,
                          pb);
}

/* The calibration workload: rays across the default scene's image, traced
 * directly with the default integrator (what a ray-step of the cost model
 * is), the fastest of a few passes (the least disturbed by other work). */
#define CALIBRATION_RAYS 48
#define CALIBRATION_PASSES 3

double srv_calibrate_seconds_per_step(void)
{
    sr_scene s;
    sr_scene_defaults(&s);
    sr_camera cam;
    if (sr_camera_from_scene(&s, &cam, NULL) != SR_OK)
        return 2e-7;
    sr_ray_setup su;
    sr_ray_setup_from_scene(&s, &cam, &su);
    double best = INFINITY;
    long steps = 0;
    for (int pass = 0; pass < CALIBRATION_PASSES; pass++) {
        steps = 0;
        double t0 = srv_now();
        for (int k = 0; k < CALIBRATION_RAYS; k++) {
            double x = (k + 0.5) / CALIBRATION_RAYS;
            sr_camera_direction(&cam, x * cam.width, x * cam.height, su.direction);
            sr_ray_result res;
            if (sr_trace_ray(&s.integrator, &su, &res, NULL, NULL, NULL) == SR_OK)
                steps += res.steps;
        }
        double t = srv_now() - t0;
        if (t < best)
            best = t;
    }
    return steps > 0 && best > 0 ? best / (double)steps : 2e-7;
}

/* ------------------------------------------------------------ key, URL */

static int by_path(const void *a, const void *b)
{
    return strcmp((*(const sr_param *const *)a)->path, (*(const sr_param *const *)b)->path);
}

/* base?k=v&... (base /v1/render.png, or /v1/animation.webp for a film):
 * the parameters whose text differs from the default's, sorted by path,
 * percent-encoded. */
static char *canonical_url(const sr_scene *s, const char *base)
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
    len = (size_t)snprintf(url, cap, "%s", base);
    int first = 1, ok = 1;
    for (size_t i = 0; ok && i < n; i++) {
        char value[512];
        if (sr_param_is_default(rows[i], s))
            continue;
        sr_param_get_text(rows[i], s, value, sizeof value);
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
    snprintf(key, need, "symray %s%s\n%s\nsky %016llx", SYMRAY_VERSION, rq->film ? " film" : "", json,
             (unsigned long long)rq->sky_hash);
    free(json);
    free(rq->key);
    rq->key = key;
    rq->key_hash = srv_fnv1a(SRV_FNV_SEED, key, strlen(key));
    snprintf(rq->etag, sizeof rq->etag, "\"sr-%016llx\"", (unsigned long long)rq->key_hash);
    return 0;
}

static int out_of_memory(srv_problem *pb)
{
    problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
    return -1;
}

int render_req_finish(srv_app *app, srv_render_req *rq, srv_budget which, srv_problem *pb)
{
    sr_error err = {0};
    sr_status st = rq->film ? sr_film_validate(&rq->scene, &err) : sr_scene_check_still(&rq->scene, &err);
    if (st != SR_OK)
        return problem_from_sr(pb, st, &err);
    if ((rq->film ? srv_check_film_limits(app, &rq->scene, which, pb) : srv_check_limits(app, &rq->scene, which, pb)) != 0)
        return -1;
    if (skies_scene_hash(app->skies, &rq->scene, &rq->sky_hash, pb) != 0)
        return -1;
    if (make_key(rq) != 0 ||
        !(rq->canonical_url = canonical_url(&rq->scene, rq->film ? "/v1/animation.webp" : "/v1/render.png")))
        return out_of_memory(pb);
    return 0;
}

int srv_scene_from_json(const char *body, size_t len, sr_scene *scene, srv_problem *pb)
{
    sr_scene_defaults(scene);
    sr_error err = {0};
    sr_status st = sr_scene_from_json(body, len, scene, &err);
    return st == SR_OK ? 0 : problem_from_sr(pb, st, &err);
}

int srv_scene_from_query(const srv_kv *kv, size_t n, sr_scene *scene, srv_problem *pb)
{
    sr_scene_defaults(scene);
    sr_error err = {0};
    for (size_t i = 0; i < n; i++) {
        /* the name as the client decoded it may hold any byte: quoted escaped, as in the log */
        char key[4 * 60 + 1];
        srv_log_escape(kv[i].key, strnlen(kv[i].key, 60), key, sizeof key);
        if (!kv[i].value)
            return problem_set(pb, PB_MALFORMED_QUERY, key, "query parameter \"%s\" needs a value (%s=VALUE)", key,
                               key);
        for (size_t j = 0; j < i; j++) /* as a JSON body may not repeat a key */
            if (strcmp(kv[j].key, kv[i].key) == 0) {
                problem_set(pb, PB_MALFORMED_QUERY, key, "query parameter \"%s\" is given more than once; give it once",
                            key);
                snprintf(pb->allowed, sizeof pb->allowed, "each parameter at most once");
                return -1;
            }
        sr_status st = sr_scene_set(scene, kv[i].key, kv[i].value, &err);
        if (st != SR_OK)
            return problem_from_sr(pb, st, &err);
    }
    sr_status st = sr_scene_validate(scene, &err);
    return st == SR_OK ? 0 : problem_from_sr(pb, st, &err);
}

int render_req_from_json(srv_app *app, const char *body, size_t len, srv_budget which, srv_render_req *rq,
                         srv_problem *pb)
{
    memset(rq, 0, sizeof *rq);
    if (srv_scene_from_json(body, len, &rq->scene, pb) != 0)
        return -1;
    rq->film = which == BUDGET_JOB && !sr_scene_is_still(&rq->scene); /* a job may be a film; a render not */
    return render_req_finish(app, rq, which, pb);
}

int render_req_from_query(srv_app *app, const srv_kv *kv, size_t n, srv_render_req *rq, srv_problem *pb)
{
    memset(rq, 0, sizeof *rq);
    if (srv_scene_from_query(kv, n, &rq->scene, pb) != 0)
        return -1;
    return render_req_finish(app, rq, BUDGET_RENDER, pb);
}

int film_req_from_query(srv_app *app, const srv_kv *kv, size_t n, srv_render_req *rq, srv_problem *pb)
{
    memset(rq, 0, sizeof *rq);
    rq->film = 1;
    if (srv_scene_from_query(kv, n, &rq->scene, pb) != 0)
        return -1;
    return render_req_finish(app, rq, BUDGET_RENDER, pb);
}

/* Whether a request of this cost budget would be admitted: {"admitted", "limit"}. */
static json_t *admission_json(const srv_app *app, const sr_scene *s, int film, srv_budget which)
{
    srv_problem pb;
    if ((film ? srv_check_film_limits(app, s, which, &pb) : srv_check_limits(app, s, which, &pb)) == 0)
        return json_pack("{s:b, s:n}", "admitted", 1, "limit");
    return json_pack("{s:b, s:{s:s, s:o, s:s}}", "admitted", 0, "limit", "name", pb.limit ? pb.limit : "", "value",
                     srv_json_number(pb.limit_value), "field", pb.field);
}

json_t *render_estimate_json(srv_app *app, const sr_scene *s, srv_problem *pb)
{
    uint64_t sky_hash;
    if (skies_scene_hash(app->skies, s, &sky_hash, pb) != 0) /* a render would refuse it as well */
        return NULL;
    sr_estimate e;
    const int film = !sr_scene_is_still(s);
    if (film) {
        sr_error err = {0};
        sr_status st = sr_film_validate(s, &err);
        if (st != SR_OK) {
            problem_from_sr(pb, st, &err);
            return NULL;
        }
        sr_estimate_film(s, &e);
    } else {
        sr_estimate_scene(s, &e);
    }
    json_t *render = admission_json(app, s, film, BUDGET_RENDER);
    json_t *job = admission_json(app, s, film, BUDGET_JOB);
    json_t *o = json_pack("{s:s, s:o, s:o, s:o, s:o, s:o, s:f, s:O, s:O, s:o}", "mode", sr_mode_name(e.mode), "rays",
                          srv_json_number(e.rays), "steps_per_ray", srv_json_number(e.steps_per_ray), "ray_steps",
                          srv_json_number(e.ray_steps), "table_steps", srv_json_number(e.table_steps), "cost",
                          srv_json_number(e.cost), "seconds", srv_estimated_seconds(app, e.cost, app->threads),
                          "admitted", json_object_get(render, "admitted"), "limit",
                          json_object_get(render, "limit"), "job", job);
    json_decref(render);
    if (!o)
        out_of_memory(pb);
    return o;
}

void render_req_free(srv_render_req *rq)
{
    free(rq->key);
    free(rq->canonical_url);
    rq->key = rq->canonical_url = NULL;
}

/* ---------------------------------------------------------------- render */

int srv_cancelled_problem(srv_app *app, const srv_ticket *t, const char *what, const char *hint, srv_problem *pb)
{
    switch ((srv_cancel_reason)t->reason) {
    case CANCEL_DEADLINE:
        metrics_reject(app->metrics, REJECT_DEADLINE);
        problem_limit(pb, PB_DEADLINE, "", "deadline", t->run_seconds,
                      "the %s ran past this server's deadline of %g s and was cancelled (--deadline; %s)",
                      what, t->run_seconds, hint);
        return -1;
    case CANCEL_CLIENT_GONE:
        metrics_reject(app->metrics, REJECT_CLIENT_GONE);
        return problem_set(pb, PB_CLIENT_GONE, "", "the client disconnected");
    case CANCEL_USER: return problem_set(pb, PB_CANCELLED, "", "the job was cancelled");
    case CANCEL_SHUTDOWN:
    case CANCEL_NONE: break;
    }
    problem_set(pb, PB_DRAINING, "", "the server is shutting down; the %s was cancelled", what);
    return -1;
}

static int cancelled(srv_app *app, const srv_ticket *t, srv_problem *pb)
{
    return srv_cancelled_problem(app, t, "render", "use fewer pixels, or POST /v1/jobs", pb);
}

/* The sky the render of rq uses, re-keying rq when the stored sky changed
 * since its ETag was made. */
static int acquire_sky(srv_app *app, srv_render_req *rq, srv_sky_ref **sky, srv_problem *pb)
{
    uint64_t hash = 0;
    if (skies_acquire(app->skies, &rq->scene, sky, &hash, pb) != 0)
        return -1;
    if (hash != rq->sky_hash) {
        rq->sky_hash = hash;
        if (make_key(rq) != 0) {
            sky_ref_release(*sky);
            *sky = NULL;
            return out_of_memory(pb);
        }
    }
    return 0;
}

/* A finished render's PNG into the cache and *out (metrics recorded). */
static int publish(srv_app *app, srv_render_req *rq, srv_ticket *t, sr_bytes *png, double seconds,
                   const sr_render_stats *stats, srv_png **out, srv_problem *pb)
{
    metrics_render(app->metrics, seconds, stats);
    *out = cache_put(app->cache, rq->key, rq->key_hash, png, seconds * 1e3, stats);
    if (*out && t->cancel && t->reason == CANCEL_CLIENT_GONE) { /* finished as they left: keep it cached */
        png_release(*out);
        *out = NULL;
        return cancelled(app, t, pb);
    }
    return *out ? 0 : out_of_memory(pb);
}

int render_run(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
               void *progress_ctx, srv_png **out, srv_problem *pb)
{
    *out = NULL;
    srv_sky_ref *sky = NULL;
    if (acquire_sky(app, rq, &sky, pb) != 0)
        return -1;
    sr_render_control ctl = {.progress = progress, .ctx = progress_ctx, .cancel = &t->cancel,
                             .threads = app->threads, .tables = app->tables};
    sr_render_stats stats = {0};
    sr_bytes png = {0};
    sr_error err = {0};
    double started = srv_now();
    sr_status st = rq->film ? sr_render_film(&rq->scene, sky_ref_sky(sky), &ctl, NULL, NULL, &png, &stats, &err)
                            : sr_render_png(&rq->scene, sky_ref_sky(sky), &ctl, &png, &stats, &err);
    double seconds = srv_now() - started;
    sky_ref_release(sky);
    if (st != SR_OK) {
        free(png.data);
        return st == SR_ECANCELLED ? cancelled(app, t, pb) : problem_from_sr(pb, st, &err);
    }
    return publish(app, rq, t, &png, seconds, &stats, out, pb);
}

/* ------------------------------------------------------- jobs, in pieces */

typedef struct {
    srv_app *app;
    srv_ticket *t;
    srv_problem *pb;
    int failed;
} film_pieces;

/* Between a film job's frames: give the slot back and wait for it behind
 * every waiting render and trace (each frame is a piece). */
static int yield_between_frames(void *ctx, int k, const sr_scene *frame, const uint8_t *rgb, int w, int h)
{
    (void)k, (void)frame, (void)rgb, (void)w, (void)h;
    film_pieces *fp = ctx;
    admit_release_slot(fp->app->admit, fp->t);
    if (admit_slot(fp->app->admit, fp->t, ADMIT_PIECE, fp->pb) != 0) {
        fp->failed = 1;
        return 1;
    }
    return 0;
}

int render_run_film_pieces(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
                           void *progress_ctx, srv_png **out, srv_problem *pb)
{
    *out = NULL;
    srv_sky_ref *sky = NULL;
    if (acquire_sky(app, rq, &sky, pb) != 0)
        return -1;
    if (admit_slot(app->admit, t, ADMIT_PIECE, pb) != 0) {
        sky_ref_release(sky);
        return t->cancel ? cancelled(app, t, pb) : -1;
    }
    film_pieces fp = {app, t, pb, 0};
    sr_render_control ctl = {.progress = progress, .ctx = progress_ctx, .cancel = &t->cancel,
                             .threads = app->threads, .tables = app->tables};
    sr_render_stats stats = {0};
    sr_bytes webp = {0};
    sr_error err = {0};
    double started = srv_now();
    sr_status st = sr_render_film(&rq->scene, sky_ref_sky(sky), &ctl, yield_between_frames, &fp, &webp, &stats, &err);
    double seconds = srv_now() - started;
    if (!fp.failed)
        admit_release_slot(app->admit, t);
    sky_ref_release(sky);
    if (st != SR_OK) {
        free(webp.data);
        if (fp.failed)
            return t->cancel ? cancelled(app, t, pb) : -1;
        return st == SR_ECANCELLED ? cancelled(app, t, pb) : problem_from_sr(pb, st, &err);
    }
    return publish(app, rq, t, &webp, seconds, &stats, out, pb);
}

/* A job's piece aims at about this long, so a render that arrives waits at
 * most about this for the slot a job holds. */
#define PIECE_SECONDS 0.05
/* ... but never fewer pixels than this: a piece's wall time includes the
 * machine's other work, and shrinking to it would leave a crawl of tiny
 * pieces, each paying the slot's and the render's fixed costs. */
#define PIECE_MIN_PIXELS 256.0

typedef struct {
    int (*progress)(void *, double);
    void *ctx;
    double done, share; /* the fraction of the image before this piece, and the piece's */
} piece_progress;

static int progress_of_piece(void *ctx, double fraction)
{
    piece_progress *p = ctx;
    return p->progress ? p->progress(p->ctx, p->done + p->share * fraction) : 0;
}

int render_run_pieces(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
                      void *progress_ctx, srv_png **out, srv_problem *pb)
{
    *out = NULL;
    const sr_scene *scene = &rq->scene;
    int x0, y0, w, h;
    sr_scene_window(scene, &x0, &y0, &w, &h);
    sr_estimate e;
    sr_estimate_scene(scene, &e);
    /* pixels a piece should take: first from the estimate, then from what
     * the last piece took (the machine's load, the estimate's error) */
    double seconds = srv_estimated_seconds(app, e.cost, app->threads);
    double per_piece = seconds > 0 ? fmax(PIECE_MIN_PIXELS, (double)w * h * PIECE_SECONDS / seconds) : (double)w * h;

    srv_sky_ref *sky = NULL;
    if (acquire_sky(app, rq, &sky, pb) != 0)
        return -1;
    uint8_t *rgb8 = malloc((size_t)w * h * 3); /* w x h within --max-pixels */
    if (!rgb8) {
        sky_ref_release(sky);
        return out_of_memory(pb);
    }
    piece_progress pp = {.progress = progress, .ctx = progress_ctx};
    sr_render_control ctl = {.progress = progress_of_piece, .ctx = &pp, .cancel = &t->cancel,
                             .threads = app->threads, .tables = app->tables, .skip_legend = 1};
    sr_render_stats sum = {.table_error = NAN, .disk_error = NAN, .error_estimate = NAN};
    double rendering = 0;
    int rc = 0;
    /* a piece: whole rows from the start of a row, or a run of one row
     * (a wide direct row alone can take longer than a piece should) */
    for (int y = 0, x = 0; rc == 0 && y < h;) {
        if (admit_slot(app->admit, t, ADMIT_PIECE, pb) != 0) {
            rc = t->cancel ? cancelled(app, t, pb) : -1;
            break;
        }
        sr_scene band = *scene;
        band.crop.x = x0 + x;
        band.crop.y = y0 + y;
        if (x == 0 && per_piece >= w) {
            band.crop.width = w;
            band.crop.height = (int)fmin(per_piece / w, h - y);
        } else {
            band.crop.width = (int)fmax(1, fmin(per_piece, w - x));
            band.crop.height = 1;
        }
        const size_t pixels = (size_t)band.crop.width * band.crop.height;
        pp.done = ((double)y * w + x) / ((double)w * h);
        pp.share = (double)pixels / ((double)w * h);
        sr_render_stats st = {0};
        sr_error err = {0};
        double started = srv_now();
        sr_status s = sr_render(&band, sky_ref_sky(sky), rgb8 + ((size_t)y * w + x) * 3, &ctl, &st, &err);
        double took = srv_now() - started;
        rendering += took;
        admit_release_slot(app->admit, t);
        if (s != SR_OK)
            rc = s == SR_ECANCELLED ? cancelled(app, t, pb) : problem_from_sr(pb, s, &err);
        else
            sr_render_stats_add(&sum, &st);
        if (took > 0) /* aim the next piece at PIECE_SECONDS, changing by at most 4x at a time */
            per_piece = fmax(PIECE_MIN_PIXELS, (double)pixels * fmin(4, fmax(0.25, PIECE_SECONDS / took)));
        x += band.crop.width;
        if (x >= w) {
            x = 0;
            y += band.crop.height;
        }
    }
    sky_ref_release(sky);
    sr_bytes png = {0};
    if (rc == 0 && t->cancel)
        rc = cancelled(app, t, pb);
    if (rc == 0) { /* the encoding takes no slot: no render waits behind it */
        sr_render_legend(scene, sum.orders, sum.reasons, rgb8);
        char *json = sr_scene_to_json(scene);
        sr_error err = {0};
        double started = srv_now();
        sr_status s = json ? sr_png_encode_rgb8_threads(rgb8, w, h, json, app->threads, &png, &err) : SR_ENOMEM;
        rendering += srv_now() - started;
        free(json);
        if (s != SR_OK)
            rc = s == SR_ENOMEM ? out_of_memory(pb) : problem_from_sr(pb, s, &err);
    }
    free(rgb8);
    if (rc != 0) {
        free(png.data);
        return -1;
    }
    return publish(app, rq, t, &png, rendering, &sum, out, pb);
}
