/* routes.c — THE route table, and the access handler that walks it: match
 * the path ({segment} patterns, then the static-file fallback outside /v1/),
 * answer OPTIONS, 404 and 405 + Allow itself, check a body's content type
 * (415) and size (413) before reading it, collect it with a cap, then call
 * the row's handler. The completion callback counts, logs and frees.
 * Must not: know what any endpoint does (handlers.c does).
 */
#include "routes.h"

#include <semaphore.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "auth.h"
#include "gate.h"
#include "handlers.h"
#include "head.h"
#include "util.h"

#define JSON "application/json"
#define NOT_MODIFIED {304, "Not Modified: If-None-Match matched the ETag (no body)", 0}
#define DEADLINE {504, "the render ran past --deadline (type " SRV_PROBLEM_TYPE_PREFIX "deadline)", 1}

/* clang-format off */
static const srv_route routes[] = {
    {.method = "GET", .pattern = "/healthz", .handler = h_healthz, .produces = JSON, .success = 200,
     .summary = "Liveness: 200 while the process answers; renders nothing"},
    {.method = "GET", .pattern = "/readyz", .handler = h_readyz, .produces = JSON, .success = 200,
     .summary = "Readiness: 503 while shutting down"},
    {.method = "GET", .pattern = "/metrics", .handler = h_metrics, .success = 200, .access = ACCESS_METRICS,
     .produces = "text/plain; version=0.0.4", .summary = "Prometheus metrics"},
    {.method = "GET", .pattern = "/openapi.json", .handler = h_openapi, .produces = JSON, .success = 200,
     .summary = "This document, generated from the parameter and settings tables"},
    {.method = "GET", .pattern = "/v1/version", .handler = h_version, .produces = JSON, .success = 200,
     .summary = "Engine and library versions"},
    {.method = "GET", .pattern = "/v1/integrators", .handler = h_integrators, .produces = JSON, .success = 200,
     .summary = "The integrator registry: name, order, flags, frames"},
    {.method = "GET", .pattern = "/v1/render.png", .handler = h_render_get, .scene_query = SCENE_QUERY_STILL, .produces = "image/png",
     .success = 200, .summary = "Render the scene given as query parameters (dotted paths; defaults for the rest)",
     .more = {NOT_MODIFIED, DEADLINE}},
    {.method = "GET", .pattern = "/v1/animation.webp", .handler = h_animation_get, .scene_query = SCENE_QUERY_FILM,
     .produces = "image/webp", .success = 200,
     .summary = "Render the film given as query parameters (the scene's dotted paths and animation.*) as an "
                "animated WebP that an <img> plays; over --film-frame-pixels or the cost limits: 422",
     .more = {NOT_MODIFIED, DEADLINE}},
    {.method = "POST", .pattern = "/v1/render", .handler = h_render_post, .body = BODY_JSON, .body_schema = "Scene",
     .produces = "image/png", .success = 200, .summary = "Render the scene in the JSON body",
     .more = {NOT_MODIFIED, DEADLINE}},
    {.method = "POST", .pattern = "/v1/trace", .handler = h_trace, .body = BODY_JSON, .body_schema = "TraceRequest", .produces = JSON,
     .success = 200, .summary = "Trace one ray (pixel or direction) with one or more methods"},
    {.method = "POST", .pattern = "/v1/estimate", .handler = h_estimate_post, .body = BODY_JSON, .body_schema = "Scene", .produces = JSON,
     .success = 200, .summary = "What rendering the scene in the body would cost, and whether a render or a job "
                                "of it would be admitted (nothing is rendered)"},
    {.method = "GET", .pattern = "/v1/estimate", .handler = h_estimate_get, .scene_query = SCENE_QUERY_FILM, .produces = JSON, .success = 200,
     .summary = "The same for the scene given as query parameters (as /v1/render.png)"},
    {.method = "POST", .pattern = "/v1/jobs", .handler = h_job_post, .body = BODY_JSON, .body_schema = "Scene", .produces = JSON,
     .success = 202, .summary = "Start a long render as a job; 202 with its URL in Location"},
    {.method = "GET", .pattern = "/v1/jobs/{id}", .handler = h_job_get, .produces = JSON, .success = 200,
     .summary = "A job's state (queued, running, done, failed) and progress 0-1"},
    {.method = "DELETE", .pattern = "/v1/jobs/{id}", .handler = h_job_delete, .success = 204,
     .summary = "Cancel a job (freeing its slot) and forget it"},
    {.method = "GET", .pattern = "/v1/jobs/{id}/image.png", .handler = h_job_image, .produces = "image/png",
     .success = 200, .summary = "A finished job's image (409 until it is done)", .more = {NOT_MODIFIED}},
    {.method = "GET", .pattern = "/v1/jobs/{id}/image.webp", .handler = h_job_image, .produces = "image/webp",
     .success = 200, .summary = "A finished film job's animated WebP (409 until it is done)", .more = {NOT_MODIFIED}},
    {.method = "GET", .pattern = "/v1/jobs/{id}/frames/{k}.png", .handler = h_job_frame, .produces = "image/png",
     .success = 200, .summary = "Frame k (0 .. animation.frames - 1) of a film job as a PNG: the still render of "
                                "the frame's scene (in its symray:scene chunk), rendered when asked",
     .more = {NOT_MODIFIED, DEADLINE}},
    {.method = "GET", .pattern = "/v1/skies", .handler = h_skies, .produces = JSON, .success = 200,
     .summary = "Built-in sky kinds and stored sky images"},
    {.method = "GET", .pattern = "/v1/skies/{name}", .handler = h_sky_get, .produces = "image/png",
     .success = 200, .summary = "A stored sky image as uploaded", .more = {NOT_MODIFIED}},
    {.method = "PUT", .pattern = "/v1/skies/{name}", .handler = h_sky_put, .body = BODY_PNG, .produces = JSON,
     .access = ACCESS_ADMIN,
     .precheck = h_sky_put_check,
     .success = 201, .summary = "Store an equirectangular PNG as sky NAME (201 new, 200 replaced)",
     .more = {{200, "an existing sky NAME was replaced", 0}}},
    {.method = "DELETE", .pattern = "/v1/skies/{name}", .handler = h_sky_delete, .success = 204,
     .access = ACCESS_ADMIN,
     .summary = "Delete stored sky NAME"},
    {.method = "GET", .pattern = "/*", .handler = h_static, .produces = "text/html", .success = 200,
     .summary = "The web page: / is index.html, other paths are files of --web-dir"},
};
/* clang-format on */

#define N_ROUTES (sizeof routes / sizeof routes[0])
#define STATIC_PATTERN "/*"

static const char *labels[N_ROUTES];
static size_t n_labels;

size_t srv_route_count(void) { return N_ROUTES; }
const srv_route *srv_route_at(size_t i) { return i < N_ROUTES ? &routes[i] : NULL; }

/* Labels are the patterns; built on first use (before the daemon starts). */
size_t srv_route_labels(const char *const **out)
{
    if (n_labels == 0)
        for (size_t i = 0; i < N_ROUTES; i++) {
            size_t k = 0;
            while (k < n_labels && strcmp(labels[k], routes[i].pattern) != 0)
                k++;
            if (k == n_labels)
                labels[n_labels++] = routes[i].pattern;
        }
    *out = labels;
    return n_labels;
}

static size_t label_of(const char *pattern)
{
    for (size_t k = 0; k < n_labels; k++)
        if (strcmp(labels[k], pattern) == 0)
            return k;
    return n_labels;
}

/* ---------------------------------------------------------------- matching */

static int is_static_path(const char *path)
{
    return path[0] == '/' && strncmp(path, "/v1/", 4) != 0 && strcmp(path, "/v1") != 0;
}

/* Does path match pattern? A "{name}" takes a non-empty part of one
 * segment, up to the pattern's next character ("{k}.png" takes "3" of
 * "3.png"), into param; a second one is appended after a '/' (which no
 * segment holds): "/v1/jobs/{id}/frames/{k}.png" gives "ID/K". */
static int match(const char *pattern, const char *path, char *param, size_t cap)
{
    if (strcmp(pattern, STATIC_PATTERN) == 0)
        return 0; /* the fallback, tried last */
    const char *p = pattern, *u = path;
    size_t used = 0;
    while (*p && *u) {
        if (*p == '{') {
            const char *close = strchr(p, '}');
            if (!close)
                return 0;
            char stop[3] = {'/', close[1], '\0'};
            size_t n = strcspn(u, stop), sep = used > 0;
            if (n == 0 || used + sep + n >= cap)
                return 0;
            if (sep)
                param[used++] = '/';
            memcpy(param + used, u, n);
            used += n;
            param[used] = '\0';
            p = close + 1;
            u += n;
            continue;
        }
        if (*p++ != *u++)
            return 0;
    }
    return *p == '\0' && *u == '\0';
}

static int method_is(const srv_route *rt, const char *method)
{
    return strcmp(rt->method, method) == 0 || (strcmp(method, "HEAD") == 0 && strcmp(rt->method, "GET") == 0);
}

const srv_route *srv_route_resolve(const char *path, const char *method, char *param, char *allow, size_t cap,
                                   const char **pattern)
{
    const srv_route *found = NULL;
    size_t used = 0;
    allow[0] = param[0] = '\0'; /* param stays "" for a pattern without a {segment} */
    *pattern = NULL;
    char scratch[SRV_PARAM_MAX] = "";
    for (size_t i = 0; i < N_ROUTES; i++) {
        if (!match(routes[i].pattern, path, scratch, sizeof scratch))
            continue;
        *pattern = routes[i].pattern;
        if (used < cap)
            used += (size_t)snprintf(allow + used, cap - used, "%s%s%s", used ? ", " : "", routes[i].method,
                                     strcmp(routes[i].method, "GET") == 0 ? ", HEAD" : "");
        if (!found && method_is(&routes[i], method)) {
            found = &routes[i];
            memcpy(param, scratch, sizeof scratch);
        }
    }
    if (!*pattern && is_static_path(path)) {
        *pattern = STATIC_PATTERN;
        snprintf(allow, cap, "GET, HEAD");
        if (strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0)
            found = &routes[N_ROUTES - 1];
    }
    if (*pattern && used + 12 < cap)
        snprintf(allow + strlen(allow), cap - strlen(allow), ", OPTIONS");
    return found;
}

/* ----------------------------------------------------------------- bodies */

/* "application/json; charset=utf-8" is application/json. */
static int media_is(const char *ct, const char *want)
{
    if (!ct)
        return 0;
    while (*ct == ' ' || *ct == '\t')
        ct++;
    size_t n = strlen(want);
    return strncasecmp(ct, want, n) == 0 && (ct[n] == '\0' || ct[n] == ';' || ct[n] == ' ' || ct[n] == '\t');
}

static int body_append(srv_request *r, const char *data, size_t n)
{
    if (r->body_too_large || n > r->body_max - r->body_len) {
        r->body_too_large = 1; /* keep draining; answer 413 at the end */
        return 0;
    }
    if (r->body_len + n + 1 > r->body_cap) {
        size_t cap = r->body_cap ? r->body_cap : 4096;
        while (cap < r->body_len + n + 1)
            cap *= 2;
        if (cap > r->body_max + 1)
            cap = r->body_max + 1;
        char *p = realloc(r->body, cap);
        if (!p)
            return -1;
        r->body = p;
        r->body_cap = cap;
    }
    memcpy(r->body + r->body_len, data, n);
    r->body_len += n;
    r->body[r->body_len] = '\0';
    return 0;
}

static enum MHD_Result too_large(srv_request *r)
{
    srv_problem pb;
    metrics_reject(r->app->metrics, REJECT_BODY);
    int png = r->route->body == BODY_PNG;
    problem_limit(&pb, PB_BODY_TOO_LARGE, "body", png ? "sky-max-bytes" : "max-body", (double)r->body_max,
                  "the request body is larger than this server's limit of %zu bytes (--%s)", r->body_max,
                  png ? "sky-max-bytes" : "max-body");
    return reply_problem(r, &pb, NULL);
}

/* Checks a body's headers before any of it is read; 0 to go on, or queues a refusal. */
static int check_body_headers(srv_request *r, enum MHD_Result *result)
{
    const char *want = r->route->body == BODY_JSON ? "application/json" : "image/png";
    srv_problem pb;
    r->body_max = (size_t)(r->route->body == BODY_JSON ? r->app->cfg.max_body : r->app->cfg.sky_max_bytes);
    if (!media_is(request_header(r, MHD_HTTP_HEADER_CONTENT_TYPE), want)) {
        problem_set(&pb, PB_UNSUPPORTED_MEDIA_TYPE, "Content-Type",
                    "%s %s takes Content-Type: %s", r->route->method, r->route->pattern, want);
        pb.accept = want;
        *result = reply_problem(r, &pb, NULL);
        return -1;
    }
    const char *cl = request_header(r, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl && strtoull(cl, NULL, 10) > r->body_max) {
        *result = too_large(r);
        return -1;
    }
    if (r->route->precheck && r->route->precheck(r, &pb) != 0) {
        *result = reply_problem(r, &pb, NULL);
        return -1;
    }
    if (r->route->body == BODY_PNG) {
        if (sem_trywait(&r->app->uploads) != 0) {
            problem_set(&pb, PB_BUSY, "", "another sky upload is being received (--uploads %ld)",
                        r->app->cfg.uploads);
            metrics_reject(r->app->metrics, REJECT_BUSY);
            *result = reply_problem(r, &pb, NULL);
            return -1;
        }
        r->holds_upload = 1;
    }
    return 0;
}

static void release_upload(srv_request *r);

/* A body must keep up: after --body-grace it averages --body-min-rate or
 * more since the request began, else 408 and its upload place is freed.
 * Checked as data arrives, and for a client that sends nothing more the
 * connection's idle timeout is set to the moment the rate would fail, so a
 * trickle or a stall cannot hold a place (or a thread) for long. */
static enum MHD_Result body_on_time(srv_request *r)
{
    const srv_config *c = &r->app->cfg;
    double elapsed = srv_now() - r->started;
    double due = c->body_grace + (double)r->body_seen / (double)c->body_min_rate; /* the latest the rate allows */
    if (elapsed <= due) {
        double left = due - elapsed;
        unsigned secs = left < 1 ? 1 : left > (double)c->connection_timeout ? (unsigned)c->connection_timeout
                                                                             : (unsigned)left;
        MHD_set_connection_option(r->conn, MHD_CONNECTION_OPTION_TIMEOUT, secs);
        return MHD_YES;
    }
    srv_problem pb;
    problem_set(&pb, PB_BODY_TOO_SLOW, "body",
                "the request body arrived at %.0f bytes/s; this server needs %ld bytes/s once %g s have passed "
                "(--body-min-rate, --body-grace)",
                (double)r->body_seen / elapsed, c->body_min_rate, c->body_grace);
    pb.limit = "body-min-rate";
    pb.limit_value = (double)c->body_min_rate;
    release_upload(r);
    return reply_problem_now(r, &pb);
}

static void release_upload(srv_request *r)
{
    if (r->holds_upload) {
        r->holds_upload = 0;
        sem_post(&r->app->uploads);
    }
}

/* ----------------------------------------------------------- the handler */

/* Every X-Forwarded-For line, in order, as one list; past 2 KB only the last
 * line is kept (the proxy nearest to us adds to the end). */
typedef struct {
    char text[2048];
    size_t len;
} forwarded_list;

static enum MHD_Result collect_forwarded(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    (void)kind;
    forwarded_list *f = cls;
    if (strcasecmp(key, "X-Forwarded-For") != 0 || !value)
        return MHD_YES;
    size_t n = strlen(value);
    if (f->len + n + 2 >= sizeof f->text)
        f->len = 0;
    if (n + 2 < sizeof f->text)
        f->len += (size_t)snprintf(f->text + f->len, sizeof f->text - f->len, "%s%s", f->len ? "," : "", value);
    return MHD_YES;
}

/* The client is the peer, or, from a --trusted-proxy peer, the address its
 * X-Forwarded-For names (so per-client limits still mean clients); only a
 * trusted proxy's connection may carry another request after this one. */
static void peer_of(struct MHD_Connection *c, srv_request *r)
{
    const union MHD_ConnectionInfo *ci = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    r->client[0] = '\0';
    if (ci && ci->client_addr) {
        r->reuse = gate_trusts(r->app->gate, ci->client_addr);
        forwarded_list f = {.len = 0};
        if (r->reuse)
            MHD_get_connection_values(c, MHD_HEADER_KIND, collect_forwarded, &f);
        gate_client(r->app->gate, ci->client_addr, f.len ? f.text : NULL, r->client, sizeof r->client);
    }
    const union MHD_ConnectionInfo *fi = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    r->fd = fi ? fi->connect_fd : -1;
}

static enum MHD_Result preflight(srv_request *r, const char *allow)
{
    /* Other origins may read (GET, HEAD); POST only those of --cors-origins;
     * PUT and DELETE none (http.c, add_cors). */
    char methods[128];
    size_t used = 0;
    methods[0] = '\0';
    static const char *const offered[] = {"GET", "HEAD", "POST"};
    const int post = srv_cors_origin_allowed(r->app, request_header(r, "Origin"));
    for (size_t k = 0; k < 3; k++)
        if (strstr(allow, offered[k]) && (k < 2 || post))
            used += (size_t)snprintf(methods + used, sizeof methods - used, "%s, ", offered[k]);
    snprintf(methods + used, sizeof methods - used, "OPTIONS");
    const srv_header h[] = {{"Allow", allow},
                            {"Access-Control-Allow-Methods", methods},
                            {"Access-Control-Allow-Headers", "Content-Type, If-None-Match"},
                            {"Access-Control-Max-Age", "86400"},
                            {NULL, NULL}};
    return reply_empty(r, 204, h);
}

/* The route's access rule: 0 to go on, or queues 403 (not offered here:
 * no credentials, or no sky store) or 401 + WWW-Authenticate (no valid
 * bearer token), before any body is read. */
static int check_access(srv_request *r, enum MHD_Result *result)
{
    const srv_app *app = r->app;
    const srv_access need = r->route->access;
    if (need == ACCESS_ANYONE || (need == ACCESS_METRICS && app->cfg.metrics_public))
        return 0;
    srv_problem pb;
    if (!app->auth || (need == ACCESS_ADMIN && !skies_enabled(app->skies))) {
        if (need == ACCESS_METRICS)
            problem_set(&pb, PB_FORBIDDEN, "", "/metrics is off on this server: start it with --admin-token-file "
                                                 "FILE (then send its token) or --metrics-public 1");
        else
            problem_set(&pb, PB_FORBIDDEN, "", "sky uploads are off on this server: it needs --data-dir DIR and "
                                                 "--admin-token-file FILE");
        *result = reply_problem(r, &pb, NULL);
        return -1;
    }
    const char *label = NULL;
    srv_auth_result a = auth_check(app->auth, request_header(r, MHD_HTTP_HEADER_AUTHORIZATION), &label);
    if (a == AUTH_OK) {
        snprintf(r->credential, sizeof r->credential, "%s", label);
        return 0;
    }
    metrics_reject(app->metrics, REJECT_UNAUTHORIZED);
    problem_set(&pb, PB_UNAUTHORIZED, "Authorization",
                a == AUTH_MISSING ? "%s %s needs a credential: Authorization: Bearer TOKEN (a token of --admin-token-file)"
                                  : "%s %s: the bearer token matches no credential of this server",
                r->route->method, r->route->pattern);
    const srv_header h[] = {{"WWW-Authenticate", a == AUTH_MISSING ? "Bearer realm=\"symray\""
                                                                   : "Bearer realm=\"symray\", error=\"invalid_token\""},
                            {NULL, NULL}};
    *result = reply_problem(r, &pb, h);
    return -1;
}

static enum MHD_Result first_call(srv_request *r, const char *url)
{
    char allow[160];
    const char *pattern;
    r->route = srv_route_resolve(url, r->method, r->param, allow, sizeof allow, &pattern);
    r->label = pattern ? label_of(pattern) : n_labels;
    srv_problem pb;
    if (strcmp(r->method, "OPTIONS") == 0) {
        if (strcmp(url, "*") == 0)
            return preflight(r, "GET, HEAD, POST, PUT, DELETE, OPTIONS");
        if (pattern)
            return preflight(r, allow);
    }
    if (!r->route && pattern) {
        problem_set(&pb, PB_METHOD_NOT_ALLOWED, "", "%s does not take %s; it takes %s",
                    pattern, r->method, allow);
        const srv_header h[] = {{"Allow", allow}, {NULL, NULL}};
        return reply_problem(r, &pb, h);
    }
    if (!r->route) {
        problem_set(&pb, PB_NOT_FOUND, "", "no resource at %.200s (see /openapi.json)", url);
        return reply_problem(r, &pb, NULL);
    }
    enum MHD_Result result = MHD_YES;
    if (check_access(r, &result) != 0)
        return result;
    if (r->route->body != BODY_NONE && check_body_headers(r, &result) != 0)
        return result;
    return MHD_YES;
}

enum MHD_Result srv_dispatch(void *cls, struct MHD_Connection *c, const char *url, const char *method,
                             const char *version, const char *upload_data, size_t *upload_data_size,
                             void **con_cls)
{
    (void)version;
    srv_app *app = cls;
    srv_request *r = *con_cls;
    if (!r) {
        r = calloc(1, sizeof *r);
        if (!r)
            return MHD_NO;
        *con_cls = r;
        r->app = app;
        r->conn = c;
        snprintf(r->method, sizeof r->method, "%s", method);
        r->started = srv_now();
        /* The gate has read the head strictly (one Host, framing, no control
         * bytes); an absolute-form target is routed by its path (RFC 9112 3.2.2). */
        url = srv_target_path(url);
        snprintf(r->path, sizeof r->path, "%s", url);
        peer_of(c, r);
        atomic_fetch_add(&app->in_flight, 1);
        return first_call(r, url);
    }
    if (r->status) { /* answered already (an early refusal): drop any body */
        *upload_data_size = 0;
        return MHD_YES;
    }
    if (*upload_data_size) {
        if (r->route->body == BODY_NONE) {
            r->body_max = 0;
            r->body_too_large = 1; /* a GET with a body: ignore it */
        } else if (body_append(r, upload_data, *upload_data_size) != 0) {
            return MHD_NO;
        }
        r->body_seen += *upload_data_size;
        *upload_data_size = 0;
        return body_on_time(r);
    }
    enum MHD_Result result =
        r->body_too_large && r->route->body != BODY_NONE ? too_large(r) : r->route->handler(r);
    release_upload(r); /* the body is done with: the next upload may start */
    return result;
}

void srv_request_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                           enum MHD_RequestTerminationCode toe)
{
    (void)c;
    srv_app *app = cls;
    srv_request *r = *con_cls;
    if (!r)
        return;
    *con_cls = NULL;
    unsigned status = toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? r->status : 0;
    metrics_request(app->metrics, r->label, r->method, status);
    if (app->cfg.access_log) {
        /* every field escaped: a decoded path may hold any byte (%0A, %1b) */
        double ms = (srv_now() - r->started) * 1e3;
        char client[4 * sizeof r->client], m[4 * sizeof r->method], path[4 * sizeof r->path];
        srv_log_escape(r->client, strlen(r->client), client, sizeof client);
        srv_log_escape(r->method, strlen(r->method), m, sizeof m);
        srv_log_escape(r->path, strlen(r->path), path, sizeof path);
        const char *who = client[0] ? client : "-";
        if (status)
            fprintf(stderr, "symray: %s %s %s %u %zu B %.1f ms\n", who, m, path, status, r->bytes, ms);
        else if (r->status)
            fprintf(stderr, "symray: %s %s %s - (connection closed before the reply was sent; would be %u) %.1f ms\n",
                    who, m, path, r->status, ms);
        else /* a render it asked for was cancelled (admit.c's watchdog) */
            fprintf(stderr, "symray: %s %s %s - (the client hung up before the reply; a half-close counts) %.1f ms\n",
                    who, m, path, ms);
    }
    release_upload(r); /* an upload cut off mid-body */
    free(r->body);
    free(r);
    atomic_fetch_sub(&app->in_flight, 1);
}
