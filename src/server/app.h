/* app.h — the daemon's shared state: its settings, the modules it is built
 * from (admission, cache, skies, jobs, metrics, the gate) and the numbers derived at
 * start (CPUs, slots, threads per render). One instance per `symray serve`,
 * passed to every handler; no globals.
 */
#ifndef SR_SERVER_APP_H
#define SR_SERVER_APP_H

#include <semaphore.h>
#include <stdatomic.h>

#include "admit.h"
#include "cache.h"
#include "config.h"
#include "metrics.h"
#include "skies.h"

typedef struct srv_jobs srv_jobs;
typedef struct srv_gate srv_gate;

typedef struct srv_app {
    srv_config cfg;
    int cpus;    /* usable CPUs */
    int slots;   /* render slots */
    int threads; /* OpenMP threads per render */
    double seconds_per_step; /* one ray-step on one thread: --seconds-per-step, or calibrated at start */
    char cpus_why[96];
    srv_admit *admit;       /* render slots: renders and job pieces */
    srv_admit *trace_admit; /* trace slots (--trace-slots), one thread each */
    srv_cache *cache;
    srv_skies *skies;
    srv_jobs *jobs;
    srv_gate *gate; /* the listening socket and the connections whose head is arriving */
    srv_metrics *metrics;
    struct srv_auth *auth;  /* --admin-token-file's credentials; NULL: none, writes are off */
    struct sr_table_cache *tables; /* deflection tables shared by every render (mode table) */
    sem_t uploads;     /* sky uploads being received */
    char *openapi;     /* the generated document, made once at start */
    atomic_int draining;
    atomic_long in_flight; /* requests between their first byte and completion */
    atomic_long reply_held; /* bytes of replies being made or not yet sent (--reply-bytes) */
} srv_app;

#endif
