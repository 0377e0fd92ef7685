/* problem.h — errors as values for the daemon: an RFC 9457 problem (status,
 * type, title, detail, field, limit) that any module can fill and the HTTP
 * layer turns into application/problem+json. Knows nothing of MHD.
 */
#ifndef SR_SERVER_PROBLEM_H
#define SR_SERVER_PROBLEM_H

#include "symray.h"

/* Problem types are "urn:symray:problem:<slug>". */
#define SRV_PROBLEM_TYPE_PREFIX "urn:symray:problem:"
/* A render cancelled at --deadline (504): its own type, not limit-exceeded
 * (a 422 refusal before any work). */
#define SRV_DEADLINE_SLUG "deadline"
#define SRV_DEADLINE_TITLE "The render took longer than the deadline"

typedef struct {
    int status;          /* HTTP status */
    const char *slug;    /* "out-of-range" */
    const char *title;   /* short, the same for every problem of a slug */
    char field[64];      /* dotted scene path or request member, or "" */
    char detail[400];    /* one sentence naming the rule or limit */
    const char *limit;   /* the daemon setting that was exceeded ("max-pixels"), or NULL */
    double limit_value;
    int retry_after;     /* seconds for Retry-After; 0: none */
    const char *accept;  /* 415: the content type wanted */
    char allowed[160];   /* the rule broken, when it is not the field's own range ("": the row's) */
    const char *values_of; /* parameter row whose range applies to a member that is none ("methods[0]") */
} srv_problem;

/* Fills p and returns -1 (so `return problem_set(...)` reads as failure). */
int problem_set(srv_problem *p, int status, const char *slug, const char *title, const char *field,
                const char *fmt, ...) __attribute__((format(printf, 6, 7)));

/* A limit problem: 422 (or status) naming the setting and its value. */
int problem_limit(srv_problem *p, int status, const char *field, const char *limit, double value,
                  const char *fmt, ...) __attribute__((format(printf, 6, 7)));

/* Classifies an io/core error: malformed JSON 400; unknown field, wrong
 * type, out of range, other scene rules 422; memory 503; I/O 500. A rule
 * other than the field's own range (camera.width x camera.height, rg <
 * observer.r) becomes `allowed`. Returns -1. */
int problem_from_sr(srv_problem *p, sr_status st, const sr_error *err);

/* The problem+json body (malloc'd, NULL on allocation failure): type,
 * title, status, detail, field, pointer, instance, and what is allowed when
 * the field is a parameter-table row (allowed, minimum, maximum,
 * exclusive_minimum, allowed_values; only `allowed` when p->allowed names
 * another rule) or a limit (limit {name, value}). */
char *problem_json(const srv_problem *p, const char *instance);

#endif
