/* metrics.c — counters in C11 atomics and their Prometheus text format
 * (version 0.0.4). Must not: block a request (no locks on the hot path) or
 * know where the numbers come from.
 */
#include "metrics.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "symray_io.h"

static const char *const methods[] = {"GET", "HEAD", "POST", "PUT", "DELETE", "OPTIONS", "other"};
#define N_METHODS (sizeof methods / sizeof methods[0])

static const unsigned statuses[] = {200, 201, 202, 204, 304, 400, 403, 404, 405, 409, 413, 414,
                                    415, 422, 429, 431, 500, 501, 503, 504, 0 /* other */};
#define N_STATUSES (sizeof statuses / sizeof statuses[0])

/* Render seconds buckets (upper bounds). */
static const double buckets[] = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 300};
#define N_BUCKETS (sizeof buckets / sizeof buckets[0])

static const char *const reject_names[REJECT_COUNT] = {
    [REJECT_BUSY] = "busy",           [REJECT_CLIENT] = "client_limit",
    [REJECT_LIMIT] = "limit",         [REJECT_BODY] = "body_too_large",
    [REJECT_DEADLINE] = "deadline",   [REJECT_CLIENT_GONE] = "client_gone",
    [REJECT_DRAINING] = "draining",   [REJECT_JOBS_FULL] = "jobs_full",
    [REJECT_UNAUTHORIZED] = "unauthorized",
    [REJECT_MALFORMED] = "malformed", [REJECT_CONNECTIONS] = "connections",
    [REJECT_HEAD_TIMEOUT] = "head_timeout",
};

struct srv_metrics {
    const char *const *routes;
    size_t n_routes;
    atomic_ulong *requests; /* [(n_routes + 1) * N_METHODS * N_STATUSES] */
    atomic_ulong render_buckets[N_BUCKETS + 1];
    atomic_ulong render_count;
    atomic_ullong render_micros; /* sum of seconds, in microseconds */
    atomic_ulong rays, steps, trace_rays, trace_steps;
    atomic_ulong cache_hits, cache_misses, not_modified;
    atomic_ulong rejections[REJECT_COUNT];
};

srv_metrics *metrics_new(const char *const *routes, size_t n_routes)
{
    srv_metrics *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->routes = routes;
    m->n_routes = n_routes;
    m->requests = calloc((n_routes + 1) * N_METHODS * N_STATUSES, sizeof *m->requests);
    if (!m->requests) {
        free(m);
        return NULL;
    }
    return m;
}

void metrics_free(srv_metrics *m)
{
    if (!m)
        return;
    free(m->requests);
    free(m);
}

static size_t method_index(const char *method)
{
    for (size_t i = 0; i + 1 < N_METHODS; i++)
        if (strcmp(method, methods[i]) == 0)
            return i;
    return N_METHODS - 1;
}

static size_t status_index(unsigned status)
{
    for (size_t i = 0; i + 1 < N_STATUSES; i++)
        if (statuses[i] == status)
            return i;
    return N_STATUSES - 1;
}

void metrics_request(srv_metrics *m, size_t route, const char *method, unsigned status)
{
    if (route > m->n_routes)
        route = m->n_routes;
    size_t k = (route * N_METHODS + method_index(method)) * N_STATUSES + status_index(status);
    atomic_fetch_add_explicit(&m->requests[k], 1, memory_order_relaxed);
}

void metrics_render(srv_metrics *m, double seconds, const sr_render_stats *stats)
{
    size_t b = 0;
    while (b < N_BUCKETS && seconds > buckets[b])
        b++;
    atomic_fetch_add_explicit(&m->render_buckets[b], 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->render_count, 1, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->render_micros, (unsigned long long)(seconds * 1e6 + 0.5),
                              memory_order_relaxed);
    if (stats) {
        atomic_fetch_add_explicit(&m->rays, (unsigned long)stats->rays, memory_order_relaxed);
        atomic_fetch_add_explicit(&m->steps, (unsigned long)stats->steps, memory_order_relaxed);
    }
}

void metrics_trace(srv_metrics *m, long rays, long steps)
{
    atomic_fetch_add_explicit(&m->trace_rays, (unsigned long)rays, memory_order_relaxed);
    atomic_fetch_add_explicit(&m->trace_steps, (unsigned long)steps, memory_order_relaxed);
}

void metrics_cache(srv_metrics *m, int hit)
{
    atomic_fetch_add_explicit(hit ? &m->cache_hits : &m->cache_misses, 1, memory_order_relaxed);
}

void metrics_not_modified(srv_metrics *m)
{
    atomic_fetch_add_explicit(&m->not_modified, 1, memory_order_relaxed);
}

void metrics_reject(srv_metrics *m, srv_reject why)
{
    if (why < REJECT_COUNT)
        atomic_fetch_add_explicit(&m->rejections[why], 1, memory_order_relaxed);
}

double metrics_mean_render_seconds(const srv_metrics *m)
{
    unsigned long n = atomic_load_explicit(&m->render_count, memory_order_relaxed);
    unsigned long long us = atomic_load_explicit(&m->render_micros, memory_order_relaxed);
    return n ? (double)us / 1e6 / (double)n : 0.0;
}

/* ------------------------------------------------------------ exposition */

typedef struct {
    sr_bytes b;
    int failed;
} text_buf;

static void put(text_buf *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(text_buf *t, const char *fmt, ...)
{
    if (t->failed)
        return;
    for (;;) {
        size_t room = t->b.cap - t->b.len;
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(t->b.cap ? (char *)t->b.data + t->b.len : NULL, room, fmt, ap);
        va_end(ap);
        if (n < 0) {
            t->failed = 1;
            return;
        }
        if ((size_t)n < room) {
            t->b.len += (size_t)n;
            return;
        }
        size_t cap = t->b.cap ? t->b.cap * 2 : 8192;
        while (cap - t->b.len <= (size_t)n)
            cap *= 2;
        uint8_t *p = realloc(t->b.data, cap);
        if (!p) {
            t->failed = 1;
            return;
        }
        t->b.data = p;
        t->b.cap = cap;
    }
}

static void header(text_buf *t, const char *name, const char *type, const char *help)
{
    put(t, "# HELP %s %s\n# TYPE %s %s\n", name, help, name, type);
}

static unsigned long load(const atomic_ulong *a) { return atomic_load_explicit(a, memory_order_relaxed); }

char *metrics_text(const srv_metrics *m, const srv_gauges *g)
{
    text_buf t = {{0}, 0};
    header(&t, "symray_http_requests_total", "counter", "HTTP requests by route pattern, method and status.");
    for (size_t r = 0; r <= m->n_routes; r++)
        for (size_t k = 0; k < N_METHODS; k++)
            for (size_t s = 0; s < N_STATUSES; s++) {
                unsigned long v = load(&m->requests[(r * N_METHODS + k) * N_STATUSES + s]);
                if (!v)
                    continue;
                char code[16];
                if (statuses[s])
                    snprintf(code, sizeof code, "%u", statuses[s]);
                else
                    snprintf(code, sizeof code, "other");
                put(&t, "symray_http_requests_total{route=\"%s\",method=\"%s\",code=\"%s\"} %lu\n",
                    r < m->n_routes ? m->routes[r] : "none", methods[k], code, v);
            }

    header(&t, "symray_render_duration_seconds", "histogram", "Wall time of renders that ran (cache misses).");
    unsigned long cum = 0;
    for (size_t b = 0; b < N_BUCKETS; b++) {
        cum += load(&m->render_buckets[b]);
        put(&t, "symray_render_duration_seconds_bucket{le=\"%g\"} %lu\n", buckets[b], cum);
    }
    cum += load(&m->render_buckets[N_BUCKETS]);
    put(&t, "symray_render_duration_seconds_bucket{le=\"+Inf\"} %lu\n", cum);
    put(&t, "symray_render_duration_seconds_sum %.6f\n",
        (double)atomic_load_explicit(&m->render_micros, memory_order_relaxed) / 1e6);
    put(&t, "symray_render_duration_seconds_count %lu\n", load(&m->render_count));

    header(&t, "symray_rays_total", "counter", "Rays traced, by request kind.");
    put(&t, "symray_rays_total{kind=\"render\"} %lu\nsymray_rays_total{kind=\"trace\"} %lu\n",
        load(&m->rays), load(&m->trace_rays));
    header(&t, "symray_steps_total", "counter", "Integrator steps taken, by request kind.");
    put(&t, "symray_steps_total{kind=\"render\"} %lu\nsymray_steps_total{kind=\"trace\"} %lu\n",
        load(&m->steps), load(&m->trace_steps));
    header(&t, "symray_cache_hits_total", "counter", "Renders answered from the in-memory cache.");
    put(&t, "symray_cache_hits_total %lu\n", load(&m->cache_hits));
    header(&t, "symray_cache_misses_total", "counter", "Renders not in the cache.");
    put(&t, "symray_cache_misses_total %lu\n", load(&m->cache_misses));
    header(&t, "symray_not_modified_total", "counter", "304 answers to If-None-Match (nothing rendered).");
    put(&t, "symray_not_modified_total %lu\n", load(&m->not_modified));
    header(&t, "symray_rejections_total", "counter", "Requests refused or cut short, by reason.");
    for (int r = 0; r < REJECT_COUNT; r++)
        put(&t, "symray_rejections_total{reason=\"%s\"} %lu\n", reject_names[r], load(&m->rejections[r]));

    header(&t, "symray_table_cache_lookups_total", "counter", "Deflection-table lookups (mode table renders).");
    put(&t, "symray_table_cache_lookups_total %ld\n", g->table_lookups);
    header(&t, "symray_table_cache_hits_total", "counter", "Deflection tables found in the table cache.");
    put(&t, "symray_table_cache_hits_total %ld\n", g->table_hits);
    header(&t, "symray_table_cache_builds_total", "counter", "Deflection tables built.");
    put(&t, "symray_table_cache_builds_total %ld\n", g->table_builds);
    header(&t, "symray_table_cache_evictions_total", "counter", "Deflection tables evicted.");
    put(&t, "symray_table_cache_evictions_total %ld\n", g->table_evictions);
    header(&t, "symray_table_cache_tables", "gauge", "Deflection tables held.");
    put(&t, "symray_table_cache_tables %ld\n", g->tables);
    header(&t, "symray_table_cache_bytes", "gauge", "Bytes of deflection tables held.");
    put(&t, "symray_table_cache_bytes %ld\n", g->table_bytes);
    header(&t, "symray_renders_in_progress", "gauge", "Renders and traces holding a slot.");
    put(&t, "symray_renders_in_progress %ld\n", g->renders_in_progress);
    header(&t, "symray_render_queue_depth", "gauge", "Renders waiting for a slot.");
    put(&t, "symray_render_queue_depth %ld\n", g->renders_queued);
    header(&t, "symray_render_slots", "gauge", "Render slots.");
    put(&t, "symray_render_slots %ld\n", g->slots);
    header(&t, "symray_render_threads", "gauge", "OpenMP threads per render.");
    put(&t, "symray_render_threads %ld\n", g->threads_per_render);
    header(&t, "symray_sky_decodes_total", "counter", "Stored skies decoded for renders (kept decoded between them).");
    put(&t, "symray_sky_decodes_total %ld\n", g->sky_decodes);
    header(&t, "symray_cache_bytes", "gauge", "Bytes of PNGs in the cache.");
    put(&t, "symray_cache_bytes %ld\n", g->cache_bytes);
    header(&t, "symray_cache_entries", "gauge", "PNGs in the cache.");
    put(&t, "symray_cache_entries %ld\n", g->cache_entries);
    header(&t, "symray_jobs", "gauge", "Jobs in the table, by state.");
    put(&t, "symray_jobs{state=\"queued\"} %ld\nsymray_jobs{state=\"running\"} %ld\n"
            "symray_jobs{state=\"done\"} %ld\nsymray_jobs{state=\"failed\"} %ld\n",
        g->jobs_queued, g->jobs_running, g->jobs_done, g->jobs_failed);
    header(&t, "symray_requests_in_flight", "gauge", "Requests being received or answered.");
    put(&t, "symray_requests_in_flight %ld\n", g->requests_in_flight);
    header(&t, "symray_draining", "gauge", "1 while shutting down.");
    put(&t, "symray_draining %d\n", g->draining);
    header(&t, "symray_build_info", "gauge", "The engine version.");
    put(&t, "symray_build_info{version=\"%s\"} 1\n", SYMRAY_VERSION);
    if (t.failed) {
        free(t.b.data);
        return NULL;
    }
    put(&t, "%s", ""); /* NUL-terminated by vsnprintf */
    return (char *)t.b.data;
}
