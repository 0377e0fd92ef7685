/* http.c — the reply helpers of http.h: every response the daemon sends is
 * made and queued here, so the common headers exist once. Must not: decide
 * statuses (handlers do) or parse requests (routes.c does).
 */
#include "http.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#define EXPOSED_HEADERS                                                                      \
    "ETag, Content-Location, Location, Retry-After, Server-Timing, X-Cache, X-Table-Error, X-Disk-Error, " \
    SRV_ERROR_ESTIMATE_HEADER ", " \
    "X-Symray-Mode, X-Symray-Mode-Reason, X-Symray-Rays, X-Symray-Steps"

const char *request_header(const srv_request *r, const char *name)
{
    return MHD_lookup_connection_value(r->conn, MHD_HEADER_KIND, name);
}

int srv_cors_origin_allowed(const srv_app *app, const char *origin)
{
    if (!origin || !origin[0])
        return 0;
    size_t n = strlen(origin);
    for (const char *p = app->cfg.cors_origins; *p;) {
        while (*p == ' ' || *p == ',')
            p++;
        size_t k = strcspn(p, ", ");
        if (k == n && strncmp(p, origin, n) == 0)
            return 1;
        p += k;
    }
    return 0;
}

/* CORS: any origin may read what GET and HEAD answer (an <img>, a fetch of
 * an image or the docs); POST only the origins of --cors-origins (a page
 * elsewhere cannot start jobs or traces in its visitors' names); PUT and
 * DELETE no other origin at all. */
static void add_cors(srv_request *r, struct MHD_Response *resp)
{
    const char *m = r->method;
    if (strcmp(m, "GET") == 0 || strcmp(m, "HEAD") == 0 || strcmp(m, "OPTIONS") == 0) {
        MHD_add_response_header(resp, "Access-Control-Allow-Origin", "*");
    } else if (strcmp(m, "POST") == 0) {
        const char *origin = request_header(r, "Origin");
        if (!srv_cors_origin_allowed(r->app, origin))
            return;
        MHD_add_response_header(resp, "Access-Control-Allow-Origin", origin);
        MHD_add_response_header(resp, "Vary", "Origin");
    } else {
        return;
    }
    MHD_add_response_header(resp, "Access-Control-Expose-Headers", EXPOSED_HEADERS);
    MHD_add_response_header(resp, "Timing-Allow-Origin", "*");
}

static enum MHD_Result send_response(srv_request *r, unsigned status, struct MHD_Response *resp,
                                     size_t bytes, const srv_header *headers)
{
    if (!resp)
        return MHD_NO; /* out of memory: close the connection */
    MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
    add_cors(r, resp);
    if (status >= 400)
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    /* One request per connection, so every head passes the gate's checks
     * (libmicrohttpd would read a second one itself); a trusted proxy forms
     * its own requests and may keep its connection. */
    if (!r->reuse || atomic_load(&r->app->draining))
        MHD_add_response_header(resp, MHD_HTTP_HEADER_CONNECTION, "close");
    for (const srv_header *h = headers; h && h->name; h++)
        if (h->value)
            MHD_add_response_header(resp, h->name, h->value);
    enum MHD_Result ok = MHD_queue_response(r->conn, status, resp);
    MHD_destroy_response(resp);
    r->status = status;
    r->bytes = strcmp(r->method, "HEAD") == 0 ? 0 : bytes;
    return ok;
}

/* A response owning the malloc'd text (freed here on failure; NULL text is
 * an allocation that already failed), with its Content-Type. */
static struct MHD_Response *text_response(char *text, const char *type, size_t *len)
{
    if (!text)
        return NULL;
    *len = strlen(text);
    struct MHD_Response *resp = MHD_create_response_from_buffer(*len, text, MHD_RESPMEM_MUST_FREE);
    if (!resp) {
        free(text);
        return NULL;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, type);
    return resp;
}

enum MHD_Result reply_text(srv_request *r, unsigned status, const char *type, char *text,
                           const srv_header *headers)
{
    size_t len;
    struct MHD_Response *resp = text_response(text, type, &len);
    return resp ? send_response(r, status, resp, len, headers) : MHD_NO;
}

int reply_reserve(srv_app *app, size_t bytes)
{
    long want = (long)bytes, held = atomic_load(&app->reply_held);
    do {
        if (held + want > app->cfg.reply_bytes)
            return -1;
    } while (!atomic_compare_exchange_weak(&app->reply_held, &held, held + want));
    return 0;
}

void reply_unreserve(srv_app *app, size_t bytes) { atomic_fetch_sub(&app->reply_held, (long)bytes); }

typedef struct {
    srv_app *app;
    char *text;
    size_t reserved;
    srv_admit *lane;
    srv_ticket *ticket;
} held_text;

static void release_held(void *cls)
{
    held_text *h = cls;
    reply_unreserve(h->app, h->reserved);
    if (h->ticket)
        admit_leave(h->lane, h->ticket);
    free(h->ticket);
    free(h->text);
    free(h);
}

/* The Cache-Control a JSON reply gets unless it brings its own: no-store. */
static void json_headers(unsigned status, const srv_header *headers, srv_header merged[16])
{
    int has_cache_control = 0;
    for (const srv_header *h = headers; h && h->name; h++)
        has_cache_control |= strcmp(h->name, MHD_HTTP_HEADER_CACHE_CONTROL) == 0;
    size_t n = 0;
    for (const srv_header *h = headers; h && h->name && n + 2 < 16; h++)
        merged[n++] = *h;
    if (!has_cache_control && status < 400)
        merged[n++] = (srv_header){MHD_HTTP_HEADER_CACHE_CONTROL, "no-store"};
    merged[n] = (srv_header){NULL, NULL};
}

enum MHD_Result reply_json_held(srv_request *r, unsigned status, char *text, size_t reserved, srv_admit *lane,
                                srv_ticket *ticket, const srv_header *headers)
{
    held_text *h = text ? malloc(sizeof *h) : NULL;
    struct MHD_Response *resp = NULL;
    if (h) {
        *h = (held_text){r->app, text, reserved, lane, ticket};
        resp = MHD_create_response_from_buffer_with_free_callback_cls(strlen(text), text, release_held, h);
    }
    if (!resp) { /* the reply is not made: give back what it holds now */
        free(h);
        free(text);
        reply_unreserve(r->app, reserved);
        if (ticket)
            admit_leave(lane, ticket);
        free(ticket);
        srv_problem pb;
        problem_set(&pb, PB_OUT_OF_MEMORY, "", "out of memory writing JSON");
        return reply_problem(r, &pb, NULL);
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    srv_header merged[16];
    json_headers(status, headers, merged);
    return send_response(r, status, resp, strlen(text), merged);
}

enum MHD_Result reply_json_text(srv_request *r, unsigned status, char *text, const srv_header *headers)
{
    if (!text) {
        srv_problem pb;
        problem_set(&pb, PB_OUT_OF_MEMORY, "", "out of memory writing JSON");
        return reply_problem(r, &pb, NULL);
    }
    srv_header merged[16];
    json_headers(status, headers, merged);
    return reply_text(r, status, "application/json", text, merged);
}

static enum MHD_Result json_reply(srv_request *r, unsigned status, json_t *body, const srv_header *headers,
                                  int precision)
{
    char *text = body ? json_dumps(body, JSON_COMPACT | JSON_ENSURE_ASCII | JSON_REAL_PRECISION(precision)) : NULL;
    json_decref(body);
    return reply_json_text(r, status, text, headers);
}

enum MHD_Result reply_json(srv_request *r, unsigned status, json_t *body, const srv_header *headers)
{
    return json_reply(r, status, body, headers, 15);
}

enum MHD_Result reply_json_exact(srv_request *r, unsigned status, json_t *body, const srv_header *headers)
{
    return json_reply(r, status, body, headers, 17);
}

enum MHD_Result reply_problem(srv_request *r, const srv_problem *pb, const srv_header *headers)
{
    size_t len;
    struct MHD_Response *resp = text_response(problem_json(pb, r->path), "application/problem+json", &len);
    if (!resp)
        return MHD_NO;
    char retry[24];
    if (pb->retry_after > 0) {
        snprintf(retry, sizeof retry, "%d", pb->retry_after);
        MHD_add_response_header(resp, MHD_HTTP_HEADER_RETRY_AFTER, retry);
    }
    if (pb->accept)
        MHD_add_response_header(resp, "Accept-Post", pb->accept);
    return send_response(r, (unsigned)pb->status, resp, len, headers);
}

enum MHD_Result reply_problem_now(srv_request *r, const srv_problem *pb)
{
    char *body = problem_json(pb, r->path);
    if (body && r->fd >= 0) {
        char head[512];
        size_t n = strlen(body);
        int k = snprintf(head, sizeof head,
                         "HTTP/1.1 %d %s\r\nContent-Type: application/problem+json\r\nContent-Length: %zu\r\n"
                         "Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
                         pb->status, pb->title ? pb->title : "Error", n);
        if (k > 0 && (size_t)k < sizeof head && send(r->fd, head, (size_t)k, MSG_NOSIGNAL | MSG_DONTWAIT) == k)
            send(r->fd, body, n, MSG_NOSIGNAL | MSG_DONTWAIT);
        r->status = (unsigned)pb->status;
        r->bytes = n;
    }
    free(body);
    return MHD_NO; /* MHD closes the connection */
}

typedef struct {
    srv_app *app;
    srv_png *png;
    size_t reserved;
} held_png;

static void release_png(void *cls)
{
    held_png *h = cls;
    reply_unreserve(h->app, h->reserved);
    png_release(h->png);
    free(h);
}

enum MHD_Result reply_png(srv_request *r, unsigned status, srv_png *png, const srv_header *headers)
{
    size_t len = png_size(png);
    held_png *h = malloc(sizeof *h);
    /* an image reply holds its bytes (a cached one's too: the cache may let
     * them go) until its client takes them, in the same budget as traces;
     * one larger than the whole budget (a long lossless film) needs it all */
    const size_t reserved = len < (size_t)r->app->cfg.reply_bytes ? len : (size_t)r->app->cfg.reply_bytes;
    if (!h || reply_reserve(r->app, reserved) != 0) {
        free(h);
        png_release(png);
        srv_problem pb;
        problem_set(&pb, PB_BUSY, "", "replies not yet taken by their clients fill this server's %ld bytes "
                                      "(--reply-bytes)", r->app->cfg.reply_bytes);
        pb.retry_after = 1;
        return reply_problem(r, &pb, NULL);
    }
    *h = (held_png){r->app, png, reserved};
    struct MHD_Response *resp =
        MHD_create_response_from_buffer_with_free_callback_cls(len, (void *)png_data(png), release_png, h);
    if (!resp) {
        release_png(h);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, png_content_type(png));
    return send_response(r, status, resp, len, headers);
}

enum MHD_Result reply_fd(srv_request *r, unsigned status, int fd, size_t size, const char *type,
                         const srv_header *headers)
{
    struct MHD_Response *resp = MHD_create_response_from_fd(size, fd);
    if (!resp) {
        close(fd);
        return MHD_NO;
    }
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, type);
    return send_response(r, status, resp, size, headers);
}

enum MHD_Result reply_empty(srv_request *r, unsigned status, const srv_header *headers)
{
    struct MHD_Response *resp = MHD_create_response_from_buffer(0, "", MHD_RESPMEM_PERSISTENT);
    return send_response(r, status, resp, 0, headers);
}
