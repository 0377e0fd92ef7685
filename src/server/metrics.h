/* metrics.h — the daemon's counters and the Prometheus text exposition of
 * them (GET /metrics): requests by route, method and status, the render
 * seconds histogram, rays and steps traced, cache hits and misses, 304s and
 * rejections by reason. Lock-free counters (C11 atomics); knows nothing of MHD.
 */
#ifndef SR_SERVER_METRICS_H
#define SR_SERVER_METRICS_H

#include <stddef.h>

#include "symray.h"

typedef enum {
    REJECT_BUSY,        /* 503: no slot and the queue full or timed out */
    REJECT_CLIENT,      /* 429: the client's concurrent-render cap */
    REJECT_LIMIT,       /* 422: pixels, samples, max steps or cost over a limit */
    REJECT_BODY,        /* 413: body over its cap */
    REJECT_DEADLINE,    /* 504: render ran past its deadline */
    REJECT_CLIENT_GONE, /* the client disconnected; the render was cancelled */
    REJECT_DRAINING,    /* 503: shutting down */
    REJECT_JOBS_FULL,   /* 503: job table full */
    REJECT_UNAUTHORIZED, /* 401: a write or /metrics without a valid credential */
    REJECT_MALFORMED,   /* 400, 414, 431, 505 from the gate: a head that is not strict HTTP/1.1 */
    REJECT_CONNECTIONS, /* 429 / 503 from the gate: --connections-per-ip or --max-connections */
    REJECT_HEAD_TIMEOUT,/* closed by the gate: no whole head within --head-timeout */
    REJECT_COUNT
} srv_reject;

/* Values sampled from the other modules when /metrics is scraped. */
typedef struct {
    long renders_in_progress, renders_queued, slots, threads_per_render;
    long cache_bytes, cache_entries;
    long jobs_queued, jobs_running, jobs_done, jobs_failed;
    long requests_in_flight;
    int draining;
    long table_lookups, table_hits, table_builds, table_evictions, tables, table_bytes;
    long sky_decodes;
} srv_gauges;

typedef struct srv_metrics srv_metrics;

/* routes: the distinct route patterns (label values), kept by pointer. */
srv_metrics *metrics_new(const char *const *routes, size_t n_routes);
void metrics_free(srv_metrics *m); /* NULL is a no-op */

/* route: an index into routes, or n_routes for "no route". */
void metrics_request(srv_metrics *m, size_t route, const char *method, unsigned status);
void metrics_render(srv_metrics *m, double seconds, const sr_render_stats *stats);
void metrics_trace(srv_metrics *m, long rays, long steps);
void metrics_cache(srv_metrics *m, int hit);
void metrics_not_modified(srv_metrics *m);
void metrics_reject(srv_metrics *m, srv_reject why);
double metrics_mean_render_seconds(const srv_metrics *m); /* 0 before the first render */

/* The exposition text (malloc'd; NULL on allocation failure). */
char *metrics_text(const srv_metrics *m, const srv_gauges *g);

#endif
