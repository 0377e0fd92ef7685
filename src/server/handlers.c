/* handlers.c — the endpoints (handlers.h). Each is short: take the request
 * apart, call the io request path or a daemon module (render.c, trace.c,
 * jobs.c, skies.c, static_files.c), answer with a reply_* helper. Must not:
 * parse scene fields, hold locks, or render without admission.
 */
#include "handlers.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "jobs.h"
#include "render.h"
#include "static_files.h"
#include "trace.h"

/* -------------------------------------------------------------- helpers */

/* Does If-None-Match (a list of entity tags, or "*") match etag? Weak
 * comparison, as RFC 9110 prescribes for If-None-Match. */
static int if_none_match(const srv_request *r, const char *etag)
{
    const char *h = request_header(r, MHD_HTTP_HEADER_IF_NONE_MATCH);
    if (!h)
        return 0;
    size_t n = strlen(etag);
    while (*h) {
        while (*h == ' ' || *h == '\t' || *h == ',')
            h++;
        if (*h == '*')
            return 1;
        if (strncmp(h, "W/", 2) == 0)
            h += 2;
        if (strncmp(h, etag, n) == 0 && (h[n] == '\0' || h[n] == ',' || h[n] == ' ' || h[n] == '\t'))
            return 1;
        h += strcspn(h, ",");
    }
    return 0;
}

/* Retry-After for a busy server: about one mean render, 1 to 60 s. */
static void retry_hint(const srv_app *app, srv_problem *pb)
{
    if (pb->kind == PB_BUSY) {
        double mean = metrics_mean_render_seconds(app->metrics);
        int s = (int)ceil(mean);
        pb->retry_after = s < 1 ? 1 : s > 60 ? 60 : s;
    }
}

static enum MHD_Result problem(srv_request *r, srv_problem *pb)
{
    retry_hint(r->app, pb);
    if (pb->status == 0) /* the client is gone: nothing to answer */
        return MHD_NO;
    return reply_problem(r, pb, NULL);
}

/* Admission for one render or trace of this request in its lane (the
 * render slots or the trace slots): the client's cap, then a slot (or the
 * bounded queue). */
static int admit(srv_request *r, srv_admit *lane, srv_ticket *t, srv_problem *pb)
{
    srv_app *app = r->app;
    ticket_init(t, r->client, r->fd, app->cfg.deadline);
    if (admit_client(lane, t, pb) != 0) {
        metrics_reject(app->metrics, REJECT_CLIENT);
        return -1;
    }
    if (admit_slot(lane, t, ADMIT_QUEUE, pb) != 0) {
        admit_leave(lane, t);
        if (t->cancel && t->reason == CANCEL_CLIENT_GONE) { /* hung up while queued */
            metrics_reject(app->metrics, REJECT_CLIENT_GONE);
            problem_set(pb, PB_CLIENT_GONE, "", "the client disconnected while queued");
        } else {
            metrics_reject(app->metrics, pb->kind == PB_DRAINING ? REJECT_DRAINING : REJECT_BUSY);
        }
        return -1;
    }
    return 0;
}

/* A rendered image with what made it: ETag, caching, the canonical URL and
 * the render's own headers (mode, rays, steps, table error, timing). Render
 * and job images answer alike. */
static enum MHD_Result reply_image(srv_request *r, const char *etag, const char *canonical_url,
                                   const char *cache_control_value, srv_png *png, const char *cache)
{
    const sr_render_stats *st = png_stats(png);
    char cache_control[48], timing[128], rays[24], steps[24], table_error[32] = "", disk_error[32] = "",
                                                                           estimate[32] = "";
    const char *mode = NULL, *mode_reason = NULL; /* why the scene's mode was not kept */
    if (cache_control_value)
        snprintf(cache_control, sizeof cache_control, "%s", cache_control_value);
    else
        snprintf(cache_control, sizeof cache_control, "public, max-age=%ld", r->app->cfg.max_age);
    snprintf(timing, sizeof timing, "render;dur=%.1f, cache;desc=\"%s\"", png_render_ms(png), cache);
    snprintf(rays, sizeof rays, "%ld", st->rays);
    snprintf(steps, sizeof steps, "%ld", st->steps);
    mode = sr_mode_name(st->mode);
    mode_reason = st->mode_reason;
    if (isfinite(st->table_error))
        snprintf(table_error, sizeof table_error, "%.3g", st->table_error);
    if (isfinite(st->disk_error))
        snprintf(disk_error, sizeof disk_error, "%.3g", st->disk_error);
    if (isfinite(st->error_estimate))
        snprintf(estimate, sizeof estimate, "%.3g", st->error_estimate);
    if (st->mode == SR_MODE_TABLE) {
        size_t n = strlen(timing);
        snprintf(timing + n, sizeof timing - n, ", table;desc=\"%s\"", st->table_cached ? "cached" : "built");
    }
    const srv_header h[] = {{MHD_HTTP_HEADER_ETAG, etag},
                            {MHD_HTTP_HEADER_CACHE_CONTROL, cache_control},
                            {MHD_HTTP_HEADER_CONTENT_LOCATION, canonical_url},
                            {"Server-Timing", timing},
                            {"X-Cache", cache},
                            {"X-Symray-Rays", rays},
                            {"X-Symray-Steps", steps},
                            {"X-Symray-Mode", mode},
                            {"X-Symray-Mode-Reason", mode_reason},
                            {"X-Table-Error", table_error[0] ? table_error : NULL},
                            {"X-Disk-Error", disk_error[0] ? disk_error : NULL},
                            {SRV_ERROR_ESTIMATE_HEADER, estimate[0] ? estimate : NULL},
                            {NULL, NULL}};
    return reply_png(r, 200, png, h);
}

/* The render path both render routes share: 304, cache, admission, render. */
static enum MHD_Result serve_render(srv_request *r, srv_render_req *rq)
{
    srv_app *app = r->app;
    srv_problem pb;
    if (if_none_match(r, rq->etag)) {
        metrics_not_modified(app->metrics);
        char cache_control[48];
        snprintf(cache_control, sizeof cache_control, "public, max-age=%ld", app->cfg.max_age);
        const srv_header h[] = {{MHD_HTTP_HEADER_ETAG, rq->etag},
                                {MHD_HTTP_HEADER_CACHE_CONTROL, cache_control},
                                {MHD_HTTP_HEADER_CONTENT_LOCATION, rq->canonical_url},
                                {NULL, NULL}};
        return reply_empty(r, 304, h);
    }
    srv_png *png = cache_get(app->cache, rq->key, rq->key_hash);
    metrics_cache(app->metrics, png != NULL);
    if (png)
        return reply_image(r, rq->etag, rq->canonical_url, NULL, png, "hit");
    srv_ticket t;
    if (admit(r, app->admit, &t, &pb) != 0)
        return problem(r, &pb);
    int rc = render_run(app, rq, &t, NULL, NULL, &png, &pb);
    admit_leave(app->admit, &t);
    return rc == 0 ? reply_image(r, rq->etag, rq->canonical_url, NULL, png, "miss") : problem(r, &pb);
}

/* ------------------------------------------------------------- renders */

typedef struct {
    srv_kv kv[256];
    size_t n;
    int overflow;
} kv_list;

static enum MHD_Result collect_kv(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    (void)kind;
    kv_list *l = cls;
    if (l->n == sizeof l->kv / sizeof l->kv[0]) {
        l->overflow = 1;
        return MHD_NO;
    }
    l->kv[l->n++] = (srv_kv){key, value};
    return MHD_YES;
}

/* A still or a film from the query parameters, then the render path. */
static enum MHD_Result serve_query(srv_request *r,
                                   int (*from_query)(srv_app *, const srv_kv *, size_t, srv_render_req *, srv_problem *))
{
    kv_list *q = calloc(1, sizeof *q);
    srv_render_req rq = {0};
    srv_problem pb;
    if (!q)
        return MHD_NO;
    MHD_get_connection_values(r->conn, MHD_GET_ARGUMENT_KIND, collect_kv, q);
    int rc = q->overflow ? problem_set(&pb, PB_MALFORMED_QUERY, "",
                                       "at most %zu query parameters", sizeof q->kv / sizeof q->kv[0])
                         : from_query(r->app, q->kv, q->n, &rq, &pb);
    free(q);
    if (rc != 0) {
        render_req_free(&rq);
        return problem(r, &pb);
    }
    enum MHD_Result res = serve_render(r, &rq);
    render_req_free(&rq);
    return res;
}

enum MHD_Result h_render_get(srv_request *r) { return serve_query(r, render_req_from_query); }

/* GET /v1/animation.webp: a film answered at once, as renders are. */
enum MHD_Result h_animation_get(srv_request *r) { return serve_query(r, film_req_from_query); }

enum MHD_Result h_render_post(srv_request *r)
{
    srv_render_req rq;
    srv_problem pb;
    if (render_req_from_json(r->app, r->body ? r->body : "", r->body_len, BUDGET_RENDER, &rq, &pb) != 0) {
        render_req_free(&rq);
        return problem(r, &pb);
    }
    enum MHD_Result res = serve_render(r, &rq);
    render_req_free(&rq);
    return res;
}

enum MHD_Result h_trace(srv_request *r)
{
    srv_app *app = r->app;
    srv_trace_req *tr = malloc(sizeof *tr);
    srv_ticket *t = malloc(sizeof *t); /* outlives the handler while its reply is unsent */
    srv_problem pb;
    if (!tr || !t) {
        free(tr);
        free(t);
        return MHD_NO;
    }
    char *out = NULL;
    size_t held = 0;
    if (trace_req_from_json(app, r->body ? r->body : "", r->body_len, tr, &pb) == 0) {
        /* its reply's bound is held from before the trace until the reply is sent */
        if (reply_reserve(app, tr->reply_bound) != 0) {
            metrics_reject(app->metrics, REJECT_BUSY);
            problem_set(&pb, PB_BUSY, "", "trace replies not yet taken by their clients fill this server's "
                                          "%ld bytes (--reply-bytes)", app->cfg.reply_bytes);
        } else {
            held = tr->reply_bound;
            if (admit(r, app->trace_admit, t, &pb) == 0) {
                out = trace_run(app, tr, t, &pb);
                if (out)
                    admit_keep_place(app->trace_admit, t); /* the client's place until the reply is sent */
                else
                    admit_leave(app->trace_admit, t);
            }
        }
    }
    free(tr);
    if (out)
        return reply_json_held(r, 200, out, held, app->trace_admit, t, NULL);
    free(t);
    if (held)
        reply_unreserve(app, held);
    return problem(r, &pb);
}

/* ------------------------------------------------------------ estimate */

static enum MHD_Result reply_estimate(srv_request *r, const sr_scene *scene)
{
    srv_problem pb;
    json_t *o = render_estimate_json(r->app, scene, &pb);
    return o ? reply_json(r, 200, o, NULL) : problem(r, &pb);
}

enum MHD_Result h_estimate_get(srv_request *r)
{
    kv_list *q = calloc(1, sizeof *q);
    sr_scene scene;
    srv_problem pb;
    if (!q)
        return MHD_NO;
    MHD_get_connection_values(r->conn, MHD_GET_ARGUMENT_KIND, collect_kv, q);
    int rc = q->overflow ? problem_set(&pb, PB_MALFORMED_QUERY, "",
                                       "at most %zu query parameters", sizeof q->kv / sizeof q->kv[0])
                         : srv_scene_from_query(q->kv, q->n, &scene, &pb);
    free(q);
    return rc == 0 ? reply_estimate(r, &scene) : problem(r, &pb);
}

enum MHD_Result h_estimate_post(srv_request *r)
{
    sr_scene scene;
    srv_problem pb;
    if (srv_scene_from_json(r->body ? r->body : "", r->body_len, &scene, &pb) != 0)
        return problem(r, &pb);
    return reply_estimate(r, &scene);
}

/* ---------------------------------------------------------------- jobs */

enum MHD_Result h_job_post(srv_request *r)
{
    srv_render_req rq;
    srv_problem pb;
    json_t *job = NULL;
    char location[96];
    if (render_req_from_json(r->app, r->body ? r->body : "", r->body_len, BUDGET_JOB, &rq, &pb) != 0 ||
        jobs_submit(r->app->jobs, &rq, r->client, &job, location, sizeof location, &pb) != 0) {
        render_req_free(&rq);
        return problem(r, &pb);
    }
    const srv_header h[] = {{MHD_HTTP_HEADER_LOCATION, location}, {MHD_HTTP_HEADER_RETRY_AFTER, "1"}, {NULL, NULL}};
    return reply_json(r, 202, job, h);
}

enum MHD_Result h_job_get(srv_request *r)
{
    srv_problem pb;
    json_t *job = jobs_get(r->app->jobs, r->param, &pb);
    return job ? reply_json(r, 200, job, NULL) : problem(r, &pb);
}

enum MHD_Result h_job_delete(srv_request *r)
{
    srv_problem pb;
    return jobs_delete(r->app->jobs, r->param, &pb) == 0 ? reply_empty(r, 204, NULL) : problem(r, &pb);
}

enum MHD_Result h_job_image(srv_request *r)
{
    srv_problem pb;
    srv_png *png;
    char etag[32], canonical[SRV_JOB_URL_MAX];
    sr_scene scene;
    int film = 0;
    if (jobs_scene(r->app->jobs, r->param, &scene, &film, &pb) != 0)
        return problem(r, &pb);
    if (film != (strstr(r->route->pattern, ".webp") != NULL)) { /* a film's image is its WebP, a still's its PNG */
        problem_set(&pb, PB_NOT_FOUND, "", "job %s is %s: its image is /v1/jobs/%s/image.%s", r->param,
                    film ? "a film" : "a still", r->param, film ? "webp" : "png");
        return problem(r, &pb);
    }
    if (jobs_image(r->app->jobs, r->param, &png, etag, canonical, sizeof canonical, &pb) != 0)
        return problem(r, &pb);
    if (if_none_match(r, etag)) {
        png_release(png);
        const srv_header h[] = {{MHD_HTTP_HEADER_ETAG, etag}, {NULL, NULL}};
        return reply_empty(r, 304, h);
    }
    return reply_image(r, etag, canonical, "private, max-age=60", png, "job");
}

/* GET /v1/jobs/{id}/frames/{k}.png: the still of frame k's scene, served as
 * any render (its ETag, the cache, admission), so no frame is kept. */
enum MHD_Result h_job_frame(srv_request *r)
{
    srv_problem pb;
    char id[SRV_PARAM_MAX];
    snprintf(id, sizeof id, "%s", r->param);
    char *slash = strchr(id, '/'), *end = NULL;
    long k = slash ? strtol(slash + 1, &end, 10) : -1;
    if (slash)
        *slash = '\0';
    sr_scene film;
    int is_film = 0;
    if (jobs_scene(r->app->jobs, id, &film, &is_film, &pb) != 0)
        return problem(r, &pb);
    if (!is_film) {
        problem_set(&pb, PB_NOT_FOUND, "", "job %s is a still: it has no frames", id);
        return problem(r, &pb);
    }
    if (!end || *end != '\0' || end == slash + 1 || k < 0 || k >= film.animation.frames) {
        problem_set(&pb, PB_NOT_FOUND, "", "job %s has frames 0 to %d", id, film.animation.frames - 1);
        return problem(r, &pb);
    }
    srv_render_req rq = {0};
    sr_error err = {0};
    sr_status st = sr_film_frame(&film, (int)k, &rq.scene, &err);
    if (st != SR_OK || render_req_finish(r->app, &rq, BUDGET_RENDER, &pb) != 0) {
        if (st != SR_OK)
            problem_from_sr(&pb, st, &err);
        render_req_free(&rq);
        return problem(r, &pb);
    }
    enum MHD_Result res = serve_render(r, &rq);
    render_req_free(&rq);
    return res;
}

/* --------------------------------------------------------------- skies */

/* The sky list, and whether uploads are on here (a store and credentials):
 * the page asks for a token, or says they are off. */
enum MHD_Result h_skies(srv_request *r)
{
    json_t *o = skies_list_json(r->app->skies);
    if (o)
        json_object_set_new(o, "uploads", json_boolean(r->app->auth && skies_enabled(r->app->skies)));
    return reply_json(r, 200, o, NULL);
}

enum MHD_Result h_sky_get(srv_request *r)
{
    srv_problem pb;
    int fd;
    size_t size;
    uint64_t hash;
    if (skies_open_file(r->app->skies, r->param, &fd, &size, &hash, &pb) != 0)
        return problem(r, &pb);
    char etag[24];
    snprintf(etag, sizeof etag, "\"%016llx\"", (unsigned long long)hash);
    const srv_header h[] = {{MHD_HTTP_HEADER_ETAG, etag}, {MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache"}, {NULL, NULL}};
    if (if_none_match(r, etag)) {
        close(fd);
        return reply_empty(r, 304, h);
    }
    return reply_fd(r, 200, fd, size, "image/png", h);
}

int h_sky_put_check(const srv_request *r, srv_problem *pb)
{
    return skies_check_name(r->app->skies, r->param, pb);
}

enum MHD_Result h_sky_put(srv_request *r)
{
    srv_problem pb;
    int created;
    json_t *info;
    if (skies_put(r->app->skies, r->param, (const uint8_t *)(r->body ? r->body : ""), r->body_len, r->credential,
                  &created, &info, &pb) != 0)
        return problem(r, &pb);
    const char *url = json_string_value(json_object_get(info, "url"));
    char location[96];
    snprintf(location, sizeof location, "%s", url ? url : "");
    const srv_header h[] = {{MHD_HTTP_HEADER_LOCATION, location}, {NULL, NULL}};
    return reply_json(r, created ? 201 : 200, info, h);
}

enum MHD_Result h_sky_delete(srv_request *r)
{
    srv_problem pb;
    return skies_delete(r->app->skies, r->param, &pb) == 0 ? reply_empty(r, 204, NULL) : problem(r, &pb);
}

/* ------------------------------------------------------- about the server */

enum MHD_Result h_healthz(srv_request *r)
{
    long running, queued, tracing, trace_queued;
    admit_usage(r->app->admit, &running, &queued);
    admit_usage(r->app->trace_admit, &tracing, &trace_queued);
    running += tracing;
    queued += trace_queued;
    json_t *o = json_pack("{s:s, s:s, s:b, s:i, s:i, s:i}", "status", "ok", "version", SYMRAY_VERSION, "draining",
                          atomic_load(&r->app->draining), "renders_in_progress", (int)running, "renders_queued",
                          (int)queued, "slots", r->app->slots);
    return reply_json(r, 200, o, NULL);
}

enum MHD_Result h_readyz(srv_request *r)
{
    if (atomic_load(&r->app->draining)) {
        srv_problem pb;
        problem_set(&pb, PB_DRAINING, "", "the server is shutting down");
        return reply_problem(r, &pb, NULL);
    }
    return reply_json(r, 200, json_pack("{s:s}", "status", "ready"), NULL);
}

enum MHD_Result h_metrics(srv_request *r)
{
    srv_app *app = r->app;
    srv_gauges g = {.slots = app->slots, .threads_per_render = app->threads,
                    .requests_in_flight = atomic_load(&app->in_flight), .draining = atomic_load(&app->draining)};
    long tracing, trace_queued;
    admit_usage(app->admit, &g.renders_in_progress, &g.renders_queued);
    admit_usage(app->trace_admit, &tracing, &trace_queued);
    g.renders_in_progress += tracing;
    g.renders_queued += trace_queued;
    cache_usage(app->cache, &g.cache_bytes, &g.cache_entries);
    g.sky_decodes = skies_decodes(app->skies);
    jobs_counts(app->jobs, &g.jobs_queued, &g.jobs_running, &g.jobs_done, &g.jobs_failed);
    sr_table_cache_stats ts;
    sr_table_cache_get_stats(app->tables, &ts);
    g.table_lookups = ts.lookups;
    g.table_hits = ts.hits;
    g.table_builds = ts.builds;
    g.table_evictions = ts.evictions;
    g.tables = ts.tables;
    g.table_bytes = (long)ts.bytes;
    const srv_header h[] = {{MHD_HTTP_HEADER_CACHE_CONTROL, "no-store"}, {NULL, NULL}};
    return reply_text(r, 200, "text/plain; version=0.0.4; charset=utf-8", metrics_text(app->metrics, &g), h);
}

enum MHD_Result h_openapi(srv_request *r)
{
    const srv_header h[] = {{MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache"}, {NULL, NULL}};
    return reply_text(r, 200, "application/json", strdup(r->app->openapi), h);
}

enum MHD_Result h_version(srv_request *r)
{
    srv_app *app = r->app;
    json_t *o = json_pack("{s:s, s:s, s:s, s:s, s:s, s:i, s:s, s:i, s:i}", "name", "symray", "version", SYMRAY_VERSION,
                          "api", "v1", "libmicrohttpd", MHD_get_version(), "jansson", JANSSON_VERSION, "cpus",
                          app->cpus, "cpus_detail", app->cpus_why, "slots", app->slots, "threads_per_render",
                          app->threads);
    return reply_json(r, 200, o, NULL);
}

enum MHD_Result h_integrators(srv_request *r)
{
    return reply_json_text(r, 200, sr_integrators_to_json(), NULL);
}

enum MHD_Result h_static(srv_request *r)
{
    srv_problem pb;
    int fd;
    size_t size;
    const char *type;
    if (strlen(r->path) + 1 >= sizeof r->path) { /* cut when copied: never guess the rest */
        problem_set(&pb, PB_NOT_FOUND, "", "no file at that path");
        return problem(r, &pb);
    }
    if (static_open(r->app->cfg.web_dir, r->path, &fd, &size, &type, &pb) != 0)
        return problem(r, &pb);
    const srv_header h[] = {{MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache"}, {NULL, NULL}};
    return reply_fd(r, 200, fd, size, type, h);
}
