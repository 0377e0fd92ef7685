/* http.h — the daemon's HTTP vocabulary over libmicrohttpd: one request's
 * context, the route row, and the reply helpers every handler answers with
 * (JSON, problem+json, PNG, files, empty), which add the common headers
 * (CORS, nosniff, no-store on errors, Connection: close unless a trusted
 * proxy may reuse the connection and the server is not draining)
 * and record status and bytes for the access log and metrics.
 */
#ifndef SR_SERVER_HTTP_H
#define SR_SERVER_HTTP_H

#include <jansson.h>
#include <microhttpd.h>
#include <stddef.h>

#include "app.h"
#include "problem.h"

enum { SCENE_QUERY_STILL = 1, SCENE_QUERY_FILM = 2 };

typedef enum { BODY_NONE, BODY_JSON, BODY_PNG } srv_body_kind;

/* Who may call a route: anyone; a holder of an --admin-token-file
 * credential (stored skies change); or the same, unless --metrics-public. */
typedef enum { ACCESS_ANYONE = 0, ACCESS_ADMIN, ACCESS_METRICS } srv_access;

struct srv_request;
typedef enum MHD_Result (*srv_handler)(struct srv_request *r);

/* An answer a route gives besides its success and the default problem. */
typedef struct {
    unsigned status;         /* 0 ends a list */
    const char *description; /* for /openapi.json */
    int problem;             /* the body is a problem (else the route's content, none for 304) */
} srv_response;

/* One row of the route table (routes.c). */
typedef struct srv_route {
    const char *method;   /* "GET" (answers HEAD too), "POST", "PUT", "DELETE" */
    const char *pattern;  /* "/v1/jobs/{id}": one {segment}; "/ *" (no space): any path outside /v1/ */
    srv_handler handler;
    srv_body_kind body;
    const char *body_schema; /* BODY_JSON: its schema in /openapi.json ("Scene", "TraceRequest") */
    /* The query parameters are a scene's dotted paths (/openapi.json lists
     * them): SCENE_QUERY_STILL without the film's (sr_param_is_film),
     * SCENE_QUERY_FILM with them. 0: none. */
    int scene_query;
    srv_access access;       /* who may call it */
    int (*precheck)(const struct srv_request *r, srv_problem *pb); /* before the body is read; may be NULL */
    const char *summary;  /* one line, for /openapi.json */
    const char *produces; /* success content type */
    unsigned success;     /* success status */
    srv_response more[3]; /* other answers worth documenting */
} srv_route;

#define SRV_PARAM_MAX 72

/* A render's worst ray error estimate (rad, sr_render_stats.error_estimate):
 * the one place its name is spelled (the reply sets it, CORS exposes it). */
#define SRV_ERROR_ESTIMATE_HEADER "X-Error-Estimate"

typedef struct srv_request {
    srv_app *app;
    struct MHD_Connection *conn;
    const srv_route *route;
    size_t label;             /* metrics route label index */
    char method[16];          /* "GET", ... (longer methods are cut: they match no route) */
    char path[512];           /* the URL path (decoded), for the log */
    char param[SRV_PARAM_MAX];/* the {segment} of the pattern */
    char client[64];          /* peer address */
    char credential[40];      /* the label of the credential the request presented ("" for none) */
    int fd;                   /* peer socket */
    int reuse;                /* the connection may carry another request (a --trusted-proxy peer's) */
    char *body;               /* BODY_JSON / BODY_PNG, NUL-terminated */
    size_t body_len, body_cap, body_max;
    size_t body_seen;         /* body bytes received, kept or not */
    int body_too_large;
    int holds_upload;         /* took an app->uploads place */
    unsigned status;          /* 0 until answered */
    size_t bytes;
    double started;
} srv_request;

typedef struct {
    const char *name, *value;
} srv_header;

/* Each queues a response (adding headers, NULL-terminated list) and
 * records it. They return MHD's result for the access handler. */
enum MHD_Result reply_json(srv_request *r, unsigned status, json_t *body, const srv_header *headers);
/* The same with every double to 17 digits (round-trips; for trace results). */
enum MHD_Result reply_json_exact(srv_request *r, unsigned status, json_t *body, const srv_header *headers);
/* JSON already written (takes text, malloc'd; NULL: a 503 for memory). */
enum MHD_Result reply_json_text(srv_request *r, unsigned status, char *text, const srv_header *headers);
enum MHD_Result reply_text(srv_request *r, unsigned status, const char *type, char *text,
                           const srv_header *headers); /* takes text (malloc'd) */
/* The budget of replies held (--reply-bytes): reply_reserve takes bytes
 * from it (0), or -1 when that would pass it; reply_unreserve gives them
 * back. reply_json_held is reply_json_text whose text keeps `reserved` of
 * them, and the client's place of ticket in lane (malloc'd,
 * admit_keep_place'd: admit_leave and free follow), until libmicrohttpd has sent (or dropped)
 * it, however slowly its client reads. */
int reply_reserve(srv_app *app, size_t bytes);
void reply_unreserve(srv_app *app, size_t bytes);
enum MHD_Result reply_json_held(srv_request *r, unsigned status, char *text, size_t reserved, srv_admit *lane,
                                srv_ticket *ticket, const srv_header *headers);
enum MHD_Result reply_problem(srv_request *r, const srv_problem *pb, const srv_header *headers);
/* A problem written on the socket at once and the connection closed: for
 * a request whose body is still arriving (libmicrohttpd sends a queued
 * reply only once the whole body is in, which a stalled client never
 * sends). Best effort: the client may be gone. */
enum MHD_Result reply_problem_now(srv_request *r, const srv_problem *pb);
enum MHD_Result reply_png(srv_request *r, unsigned status, srv_png *png, const srv_header *headers); /* takes png */
enum MHD_Result reply_fd(srv_request *r, unsigned status, int fd, size_t size, const char *type,
                         const srv_header *headers); /* takes fd */
enum MHD_Result reply_empty(srv_request *r, unsigned status, const srv_header *headers);

const char *request_header(const srv_request *r, const char *name);

/* Is origin one of --cors-origins (those whose pages may POST)? */
int srv_cors_origin_allowed(const srv_app *app, const char *origin);

#endif
