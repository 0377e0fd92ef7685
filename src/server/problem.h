/* problem.h — errors as values for the daemon: an RFC 9457 problem that any
 * module fills and the HTTP layer turns into application/problem+json. A
 * problem has a kind; the kind's status, type slug and title come from one
 * table (problem.c), so a slug has one title and one status everywhere. A
 * library error (sr_error) becomes a problem by its kind, its field, its
 * rule and its bounds, never by reading its message. Knows nothing of MHD.
 */
#ifndef SR_SERVER_PROBLEM_H
#define SR_SERVER_PROBLEM_H

#include "symray.h"

/* Problem types are "urn:symray:problem:<slug>". */
#define SRV_PROBLEM_TYPE_PREFIX "urn:symray:problem:"

/* Every kind of answer that is not a success. Add a kind here and a row to
 * problem.c's table; /openapi.json lists them from the table. */
typedef enum {
    PB_MALFORMED_JSON,         /* 400: the body is not JSON */
    PB_MALFORMED_QUERY,        /* 400: a query parameter without a value, or given twice */
    PB_MALFORMED_REQUEST,      /* 400: the request itself is not well-formed HTTP/1.1 */
    PB_UNKNOWN_FIELD,          /* 422 */
    PB_WRONG_TYPE,             /* 422: wrong type, or not one of the choices */
    PB_OUT_OF_RANGE,           /* 422: outside the field's bounds */
    PB_INVALID_SCENE,          /* 422: a rule between fields */
    PB_INVALID_VALUE,          /* 422: a request member (not a scene field) that makes no sense */
    PB_UNKNOWN_SKY,            /* 422: sky.image names no stored sky */
    PB_LIMIT_EXCEEDED,         /* 422: over a server limit (named in limit) */
    PB_INVALID_SKY_NAME,       /* 422: an upload's name breaks the sky-name rule */
    PB_NOT_PNG,                /* 422: an upload that is not a PNG */
    PB_INVALID_PNG,            /* 422: a PNG that does not decode, or is over the sky limits */
    PB_UNAUTHORIZED,           /* 401 (+ WWW-Authenticate: Bearer): a write or /metrics without a valid credential */
    PB_FORBIDDEN,              /* 403: uploads (or /metrics) are not configured on this server */
    PB_BODY_TOO_SLOW,          /* 408: a body that arrives slower than --body-min-rate */
    PB_BODY_TOO_LARGE,         /* 413 */
    PB_UNSUPPORTED_MEDIA_TYPE, /* 415 */
    PB_NOT_FOUND,              /* 404 */
    PB_METHOD_NOT_ALLOWED,     /* 405 (+ Allow) */
    PB_URI_TOO_LONG,           /* 414: the request line is over the head's budget */
    PB_HEADERS_TOO_LARGE,      /* 431: the request head is over its budget */
    PB_HTTP_VERSION,           /* 505: a request that is not HTTP/1.0 or HTTP/1.1 */
    PB_NOT_READY,              /* 409: a job's image before the job is done */
    PB_CANCELLED,              /* 409: a job cancelled by its client */
    PB_TOO_MANY_REQUESTS,      /* 429: this client's concurrent work is at its cap */
    PB_BUSY,                   /* 503 (+ Retry-After): slots, the queue, jobs or uploads are full */
    PB_DRAINING,               /* 503: the server is shutting down */
    PB_OUT_OF_MEMORY,          /* 503 */
    PB_DEADLINE,               /* 504: a render ran past --deadline (named in limit) */
    PB_STORAGE_FULL,           /* 507: --max-skies stored skies */
    PB_IO_ERROR,               /* 500 */
    PB_INTERNAL,               /* 500: a bug; the detail says where */
    PB_CLIENT_GONE,            /* status 0: the client hung up; nothing is sent */
    PB_KINDS
} srv_problem_kind;

/* One row of the kinds' table. */
typedef struct {
    int status;
    const char *slug;
    const char *title;
    int retry_after; /* the Retry-After a problem of this kind sends, seconds (0: none); callers may set another */
} srv_problem_type;

const srv_problem_type *problem_type(srv_problem_kind kind);

typedef struct {
    srv_problem_kind kind;
    int status;          /* HTTP status: the kind's */
    const char *slug;    /* the kind's */
    const char *title;   /* the kind's */
    char field[64];      /* dotted scene path or request member, or "" */
    char detail[400];    /* one sentence naming the rule or limit */
    const char *limit;   /* the daemon setting that was exceeded ("max-pixels"), or NULL */
    double limit_value;
    int retry_after;     /* seconds for Retry-After; 0: none */
    const char *accept;  /* 415: the content type wanted */
    char allowed[192];   /* the rule broken, when it is not the field's own range ("": the row's) */
    const char *values_of; /* parameter row whose range applies to a member that is none ("methods[0]") */
} srv_problem;

/* Fills p for kind and returns -1 (so `return problem_set(...)` reads as failure). */
int problem_set(srv_problem *p, srv_problem_kind kind, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

/* The same for a server limit, naming the setting and its value. */
int problem_limit(srv_problem *p, srv_problem_kind kind, const char *field, const char *limit, double value,
                  const char *fmt, ...) __attribute__((format(printf, 6, 7)));

/* A library error as a problem, by its kind (one switch): syntax 400; an
 * unknown field, a wrong type, a range, a rule, a missing sky or a library
 * limit 422; memory 503; I/O and format 500. The error's rule becomes
 * `allowed`. Returns -1. */
int problem_from_sr(srv_problem *p, sr_status st, const sr_error *err);

/* The problem+json body (malloc'd, NULL on allocation failure): type,
 * title, status, detail, field, pointer, instance, and what is allowed when
 * the field is a parameter-table row (allowed, minimum, maximum,
 * exclusive_minimum, allowed_values; only `allowed` when p->allowed names
 * another rule) or a limit (limit {name, value}). */
char *problem_json(const srv_problem *p, const char *instance);

#endif
