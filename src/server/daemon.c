/* daemon.c — symray_serve_main: settings, the modules, the gate (gate.c:
 * the listening socket, strict request heads, per-client connection caps)
 * and libmicrohttpd behind it in thread-per-connection mode (blocking
 * renders allowed) with no listening socket of its own, the listening line
 * on stderr, and the shutdown: SIGTERM/SIGINT are blocked before any thread
 * starts and taken with sigwait; then stop accepting (gate_quiesce), let
 * in-flight requests finish within --drain, cancel what is left, stop.
 * Must not: handle requests (routes.c) or exit the process.
 */
#define _GNU_SOURCE
#include "server.h"

#include <arpa/inet.h>
#include <errno.h>
#include <jansson.h>
#include <malloc.h>
#include <microhttpd.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "auth.h"
#include "cpus.h"
#include "gate.h"
#include "head.h"
#include "jobs.h"
#include "memory.h"
#include "openapi.h"
#include "render.h"
#include "routes.h"
#include "util.h"

/* Extra time renders get to notice a cancel after the drain deadline. */
#define CANCEL_GRACE_SECONDS 3.0

static void log_mhd(void *cls, const char *fmt, va_list ap)
{
    (void)cls;
    char line[512], safe[4 * 512];
    int n = vsnprintf(line, sizeof line, fmt, ap);
    size_t len = n < 0 ? 0 : (size_t)n < sizeof line ? (size_t)n : sizeof line - 1;
    while (len > 0 && line[len - 1] == '\n')
        len--;
    srv_log_text(line, len, safe, sizeof safe); /* its messages may quote a request's path */
    fprintf(stderr, "symray: libmicrohttpd: %s\n", safe);
}

static void sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

/* Builds the modules; 0, or -1 with a message on stderr. */
static int app_start(srv_app *app)
{
    app->cpus = srv_usable_cpus(app->cpus_why, sizeof app->cpus_why);
    app->slots = app->cfg.slots > 0 ? (int)app->cfg.slots : (app->cpus / 2 > 1 ? app->cpus / 2 : 1);
    app->threads = app->cfg.threads > 0 ? (int)app->cfg.threads : (app->cpus / app->slots > 1 ? app->cpus / app->slots : 1);
    app->seconds_per_step = app->cfg.seconds_per_step > 0 ? app->cfg.seconds_per_step : srv_calibrate_seconds_per_step();

    const char *const *labels;
    size_t n_labels = srv_route_labels(&labels);
    srv_problem pb = {0};
    srv_sky_limits lim = {.max_bytes = app->cfg.sky_max_bytes, .max_side = (int)app->cfg.sky_max_side,
                          .max_pixels = app->cfg.sky_max_pixels, .max_skies = app->cfg.max_skies,
                          .store_bytes = app->cfg.sky_store_bytes,
                          .quota_bytes = app->cfg.sky_quota_bytes > 0 ? app->cfg.sky_quota_bytes
                                                                      : app->cfg.sky_store_bytes};
    sr_error err = {0};
    app->auth = auth_load(app->cfg.admin_token_file, &err);
    if (!app->auth && app->cfg.admin_token_file[0]) {
        fprintf(stderr, "symray: %s\n", err.message);
        return -1;
    }
    app->metrics = metrics_new(labels, n_labels);
    app->cache = cache_new((size_t)app->cfg.cache_bytes);
    app->skies = skies_open(app->cfg.data_dir, &lim, &pb);
    if (!app->skies) {
        fprintf(stderr, "symray: %s\n", pb.detail[0] ? pb.detail : "cannot open the sky store");
        return -1;
    }
    app->admit = admit_new(app->slots, (int)app->cfg.queue_depth, app->cfg.queue_wait,
                           (int)app->cfg.renders_per_client);
    app->trace_admit = admit_new((int)app->cfg.trace_slots, (int)app->cfg.queue_depth, app->cfg.queue_wait,
                                 (int)app->cfg.renders_per_client);
    app->jobs = jobs_new(app);
    app->openapi = openapi_build(app);
    int tables_ok = 1;
    tables_ok = (app->tables = sr_table_cache_new((size_t)app->cfg.table_cache_bytes)) != NULL;
    if (sem_init(&app->uploads, 0, (unsigned)app->cfg.uploads) != 0 || !app->metrics || !app->cache || !app->admit || !app->trace_admit ||
        !app->jobs || !app->openapi || !tables_ok) {
        fprintf(stderr, "symray: out of memory starting the server\n");
        return -1;
    }
    return 0;
}

/* Frees what app_start made, unless a job worker is still running. */
static void app_stop(srv_app *app)
{
    if (jobs_free(app->jobs, CANCEL_GRACE_SECONDS) != 0) {
        fprintf(stderr, "symray: a job did not stop in time; exiting without freeing\n");
        return;
    }
    admit_free(app->admit);
    admit_free(app->trace_admit);
    skies_close(app->skies);
    cache_free(app->cache);
    metrics_free(app->metrics);
    sr_table_cache_free(app->tables); /* every render has released its table by now */
    free(app->openapi);
    auth_free(app->auth);
    sem_destroy(&app->uploads);
}

/* Percent-decoding of the path and of query keys and values: MHD's own,
 * except that %00 stays as the three characters "%00" (srv_unescape_no_nul):
 * a decoded NUL would cut the C string short, so "/index.html%00.png" would
 * serve index.html and PUT /v1/skies/a%00b would store sky "a". Kept literal,
 * the '%' makes such a name or path invalid (422 / 404) instead. A raw NUL
 * never gets here: the gate refuses control bytes in the target. */
static size_t unescape_no_nul(void *cls, struct MHD_Connection *c, char *s)
{
    (void)cls;
    (void)c;
    return srv_unescape_no_nul(s);
}

/* The gate's heads that passed go to libmicrohttpd, which reads them again. */
static int hand_to_mhd(void *ctx, int fd, const struct sockaddr *sa, socklen_t len)
{
    return MHD_add_connection(ctx, fd, sa, len) == MHD_YES ? 0 : -1;
}

/* libmicrohttpd tells the gate when it takes and closes a connection, so a
 * client's connection count covers the request, its body and its reply. */
static void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                          enum MHD_ConnectionNotificationCode code)
{
    (void)socket_context;
    srv_app *app = cls;
    const union MHD_ConnectionInfo *ci = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
    if (!ci || !ci->client_addr)
        return;
    if (code == MHD_CONNECTION_NOTIFY_STARTED)
        gate_connection_opened(app->gate, ci->client_addr);
    else
        gate_connection_closed(app->gate, ci->client_addr);
}

/* libmicrohttpd's own connection limit closes without a word, so it sits
 * above --max-connections, which the gate applies (counting what it has
 * handed over and libmicrohttpd has not yet reported): only the gate refuses. */
#define MHD_LIMIT_SLACK 64

static struct MHD_Daemon *start_daemon(srv_app *app)
{
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION | MHD_USE_POLL |
                     MHD_USE_ITC | MHD_USE_ERROR_LOG | MHD_USE_NO_LISTEN_SOCKET;
    const srv_config *c = &app->cfg;
    return MHD_start_daemon(flags, 0, NULL, NULL, &srv_dispatch, app,
                            MHD_OPTION_EXTERNAL_LOGGER, &log_mhd, (void *)app,
                            MHD_OPTION_CONNECTION_LIMIT, (unsigned int)(c->max_connections + MHD_LIMIT_SLACK),
                            MHD_OPTION_CONNECTION_TIMEOUT, (unsigned int)c->connection_timeout,
                            MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)c->connection_memory,
                            MHD_OPTION_NOTIFY_COMPLETED, &srv_request_completed, (void *)app,
                            MHD_OPTION_NOTIFY_CONNECTION, &on_connection, (void *)app,
                            MHD_OPTION_UNESCAPE_CALLBACK, &unescape_no_nul, (void *)NULL,
                            MHD_OPTION_END);
}

/* The gate, listening (not yet accepting): its settings from the table. */
static srv_gate *open_gate(srv_app *app, char *why, size_t cap)
{
    const srv_config *c = &app->cfg;
    srv_gate_config gc = {.bind = c->bind,
                          .port = c->port,
                          .max_connections = c->max_connections,
                          .max_heads = c->max_heads,
                          .per_client = c->connections_per_ip,
                          .head_timeout = c->head_timeout,
                          .idle_timeout = (double)c->connection_timeout,
                          .head_budget = (size_t)c->connection_memory / 4 * 3,
                          .trusted = c->trusted_proxy,
                          .access_log = (int)c->access_log,
                          .metrics = app->metrics};
    return gate_open(&gc, why, cap);
}

/* After SIGTERM/SIGINT: refuse new renders, stop accepting, wait for the
 * requests in flight (up to --drain), then cancel what is left. */
static void drain(srv_app *app, struct MHD_Daemon *d, int sig)
{
    atomic_store(&app->draining, 1);
    admit_set_draining(app->admit);
    admit_set_draining(app->trace_admit);
    jobs_cancel_all(app->jobs); /* jobs live in memory only: nobody could fetch them */
    fprintf(stderr, "symray: %s: shutting down, %ld requests in flight (up to %g s)\n", strsignal(sig),
            atomic_load(&app->in_flight), app->cfg.drain);
    gate_quiesce(app->gate); /* new connections are refused at once, not left in the backlog */
    double until = srv_now() + app->cfg.drain;
    while (atomic_load(&app->in_flight) > 0 && srv_now() < until)
        sleep_ms(20);
    if (atomic_load(&app->in_flight) > 0) {
        fprintf(stderr, "symray: %ld requests still in flight after %g s: cancelling them\n",
                atomic_load(&app->in_flight), app->cfg.drain);
        admit_cancel_all(app->admit, CANCEL_SHUTDOWN);
        admit_cancel_all(app->trace_admit, CANCEL_SHUTDOWN);
        double grace = srv_now() + CANCEL_GRACE_SECONDS;
        while (atomic_load(&app->in_flight) > 0 && srv_now() < grace)
            sleep_ms(20);
    }
    MHD_stop_daemon(d);
}

/* --bind and --trusted-proxy are read before anything starts: 0, or -1
 * with the reason on stderr (a bad option, exit code 2). */
static int check_addresses(const srv_config *cfg)
{
    unsigned char scratch[16];
    if (inet_pton(AF_INET, cfg->bind, scratch) != 1 && inet_pton(AF_INET6, cfg->bind, scratch) != 1) {
        fprintf(stderr, "symray: --bind must be an IPv4 or IPv6 address (got \"%s\")\n", cfg->bind);
        return -1;
    }
    srv_cidrs trusted;
    char why[160];
    if (srv_cidrs_parse(cfg->trusted_proxy, &trusted, why, sizeof why) != 0) {
        fprintf(stderr, "symray: --trusted-proxy: %s\n", why);
        return -1;
    }
    return 0;
}

/* A render's large buffers (its image, its PNG, the star layer's images)
 * come and go with every request, on whichever thread serves it. glibc
 * raises its mmap threshold each time such a block is freed, so later ones
 * come from per-thread heaps that keep the memory: RSS then grows with the
 * number of connection threads. A fixed threshold (which turns the raising
 * off) sends every block past it to mmap and back to the system on free. */
#define LARGE_BLOCK_BYTES (256 * 1024)

int symray_serve_main(int argc, char **argv)
{
    mallopt(M_MMAP_THRESHOLD, LARGE_BLOCK_BYTES);
    srv_app *app = calloc(1, sizeof *app);
    if (!app) {
        fprintf(stderr, "symray: out of memory\n");
        return 1;
    }
    srv_config_defaults(&app->cfg);
    int help, version;
    sr_error err = {0};
    int parsed = srv_config_parse(&app->cfg, argc, argv, &help, &version, &err);
    if (parsed != 0) {
        free(app);
        if (parsed < 0) {
            fprintf(stderr, "symray: %s\n", err.message);
            return 2;
        }
        if (help)
            srv_config_print_help(stdout);
        else
            printf("symray %s\n", SYMRAY_VERSION);
        return 0;
    }
    if (check_addresses(&app->cfg) != 0) {
        free(app);
        return 2;
    }

    /* Before any thread exists (MHD's, the watchdog, OpenMP's), so they all inherit the mask. */
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGTERM);
    sigaddset(&stop, SIGINT);
    pthread_sigmask(SIG_BLOCK, &stop, NULL);
    signal(SIGPIPE, SIG_IGN);
    json_object_seed(0);

    if (app_start(app) != 0) {
        app_stop(app);
        free(app);
        return 1;
    }
    char why[256];
    app->gate = open_gate(app, why, sizeof why);
    struct MHD_Daemon *d = app->gate ? start_daemon(app) : NULL;
    if (!d || gate_start(app->gate, hand_to_mhd, d) != 0) {
        fprintf(stderr, "symray: %s\n", app->gate ? "cannot start libmicrohttpd" : why);
        if (d)
            MHD_stop_daemon(d);
        gate_close(app->gate);
        app_stop(app);
        free(app);
        return 1;
    }
    unsigned port = gate_port(app->gate);
    int ipv6 = gate_ipv6(app->gate);
    fprintf(stderr, "symray: %d render slots x %d threads (usable CPUs %s); %.0f ns per ray-step (%s); data dir %s\n",
            app->slots, app->threads, app->cpus_why, app->seconds_per_step * 1e9,
            app->cfg.seconds_per_step > 0 ? "--seconds-per-step" : "measured", app->cfg.data_dir[0] ? app->cfg.data_dir : "(none: sky uploads off)");
    srv_memory_part parts[SRV_MEMORY_PARTS];
    double bound = srv_memory_bound(app, parts);
    char line[512];
    size_t used = (size_t)snprintf(line, sizeof line, "memory bound %.0f MiB:", bound / 1048576);
    for (int k = 0; k < SRV_MEMORY_PARTS && used < sizeof line; k++)
        used += (size_t)snprintf(line + used, sizeof line - used, "%s %s %.0f", k ? "," : "", parts[k].name,
                                 parts[k].bytes / 1048576);
    fprintf(stderr, "symray: %s (MiB; docs/reliability.md)\n", line);
    if (app->auth && skies_enabled(app->skies))
        fprintf(stderr, "symray: sky uploads on for %zu credential%s (--admin-token-file)\n", auth_count(app->auth),
                auth_count(app->auth) == 1 ? "" : "s");
    else
        fprintf(stderr, "symray: sky uploads off (%s)\n", app->auth ? "no --data-dir" : "no --admin-token-file");
    fprintf(stderr, "symray: listening on http://%s%s%s:%u/\n", ipv6 ? "[" : "", app->cfg.bind, ipv6 ? "]" : "",
            port);

    int sig = 0;
    while (sigwait(&stop, &sig) != 0) {
    }
    drain(app, d, sig);
    gate_close(app->gate);
    app_stop(app);
    free(app);
    fprintf(stderr, "symray: stopped\n");
    return 0;
}
