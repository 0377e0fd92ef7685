/* trace.h — POST /v1/trace without the HTTP: the request object (a scene
 * plus "pixel" [i, j] or "direction" [x, y, z], optional "methods" and
 * "states"), checked through the io layer and the daemon's limits, and its
 * results, one sr_trace JSON object per method. Knows nothing of MHD.
 */
#ifndef SR_SERVER_TRACE_H
#define SR_SERVER_TRACE_H

#include <jansson.h>

#include "app.h"

#define TRACE_MAX_METHODS 32

typedef struct {
    sr_scene scene[TRACE_MAX_METHODS]; /* one per method, validated */
    size_t n;
    int has_pixel;
    int pixel[2];
    double direction[3]; /* unit, in the hole's Cartesian axes */
    int states;
    size_t reply_bound; /* the most bytes its reply can take (sr_trace_json_bound per method) */
} srv_trace_req;

/* 0, or -1 with a problem (400 malformed JSON, 422 invalid or past
 * --max-trace-states, --max-trace-bytes or --max-cost). */
int trace_req_from_json(const srv_app *app, const char *body, size_t len, srv_trace_req *tr, srv_problem *pb);
/* The text {"results": [...]} (malloc'd, at most tr->reply_bound bytes),
 * traced under the ticket t (its deadline and hang-up cancel the ray inside
 * its steps), or NULL with a problem. */
char *trace_run(srv_app *app, const srv_trace_req *tr, srv_ticket *t, srv_problem *pb);

#endif
