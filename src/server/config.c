/* config.c — THE table of daemon settings (name, type, bounds, default,
 * help), and the one parser, help printer and JSON writer that read it.
 * A setting added here appears in `symray serve --help` and /openapi.json.
 * Must not: know about HTTP, start anything, or exit.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#ifndef SYMRAY_WEB_DIR
#define SYMRAY_WEB_DIR "web"
#endif

#define AT(member) offsetof(srv_config, member)
#define SIZE_OF(member) sizeof(((srv_config *)0)->member)

/* clang-format off */
static const srv_setting settings[] = {
    {.name = "port", .type = SET_INT, .metavar = "N", .min = 0, .max = 65535, .def = 8080,
     .help = "TCP port to listen on; 0 picks a free port (the URL is printed on stderr)",
     .offset = AT(port)},
    {.name = "bind", .type = SET_TEXT, .metavar = "ADDR", .def_text = "127.0.0.1",
     .help = "IPv4 or IPv6 address to bind (0.0.0.0 for every interface)",
     .offset = AT(bind), .size = SIZE_OF(bind)},
    {.name = "data-dir", .type = SET_TEXT, .metavar = "DIR", .def_text = "",
     .help = "where uploaded skies are stored (DIR/skies/NAME.png); empty: sky uploads are off",
     .offset = AT(data_dir), .size = SIZE_OF(data_dir)},
    {.name = "web-dir", .type = SET_TEXT, .metavar = "DIR", .def_text = SYMRAY_WEB_DIR,
     .help = "static files served at / (index.html) and /FILE; empty: none",
     .offset = AT(web_dir), .size = SIZE_OF(web_dir)},
    {.name = "slots", .type = SET_INT, .metavar = "N", .min = 0, .max = 256, .def = 0,
     .help = "renders that run at once; 0: half the usable CPUs, at least 1",
     .offset = AT(slots)},
    {.name = "threads", .type = SET_INT, .metavar = "N", .min = 0, .max = 1024, .def = 0,
     .help = "OpenMP threads per render; 0: usable CPUs (affinity and cgroup quota) / slots",
     .offset = AT(threads)},
    {.name = "trace-slots", .type = SET_INT, .metavar = "N", .min = 1, .max = 256, .def = 1,
     .help = "traces run in slots of their own, one thread each, queued like renders: a flood of traces "
             "never holds a render slot", .offset = AT(trace_slots)},
    {.name = "queue-depth", .type = SET_INT, .metavar = "N", .min = 0, .max = 4096, .def = 8,
     .help = "renders that may wait for a slot; beyond that: 503 + Retry-After",
     .offset = AT(queue_depth)},
    {.name = "queue-wait", .type = SET_SECONDS, .metavar = "S", .min = 0, .max = 3600, .def = 10,
     .help = "seconds a queued render waits for a slot before 503 + Retry-After",
     .offset = AT(queue_wait)},
    {.name = "renders-per-client", .type = SET_INT, .metavar = "N", .min = 1, .max = 4096, .def = 8,
     .help = "concurrent renders and jobs per client IP, and as many traces (an unread trace reply counts); "
             "beyond that: 429",
     .offset = AT(renders_per_client)},
    {.name = "max-connections", .type = SET_INT, .metavar = "N", .min = 1, .max = 65536, .def = 512,
     .help = "connections being served at once (one thread each), counted from a whole request head; "
             "beyond: 503", .offset = AT(max_connections)},
    {.name = "connections-per-ip", .type = SET_INT, .metavar = "N", .min = 0, .max = 65536, .def = 16,
     .help = "open connections per client IP (--trusted-proxy peers are not counted); beyond: 429; 0: no limit",
     .offset = AT(connections_per_ip)},
    {.name = "connection-timeout", .type = SET_INT, .metavar = "S", .min = 1, .max = 3600, .def = 30,
     .help = "seconds a connection may stay silent (between bytes of a head, a body or a reply)",
     .offset = AT(connection_timeout)},
    {.name = "connection-memory", .type = SET_INT, .metavar = "BYTES", .min = 8192, .max = 1048576,
     .def = 65536, .help = "memory per connection for the request line and headers; a head may use 3/4 "
                           "of it, each header line counting 80 bytes more (414/431 beyond)",
     .offset = AT(connection_memory)},
    {.name = "max-heads", .type = SET_INT, .metavar = "N", .min = 1, .max = 65536, .def = 4096,
     .help = "connections whose request head is still arriving (held by the gate, no thread); beyond: 503",
     .offset = AT(max_heads)},
    {.name = "head-timeout", .type = SET_SECONDS, .metavar = "S", .min = 0.1, .max = 3600, .def = 10,
     .help = "seconds from connecting to the end of the request head (line and headers as a whole, "
             "however it trickles); then the connection is closed", .offset = AT(head_timeout)},
    {.name = "trusted-proxy", .type = SET_TEXT, .metavar = "CIDR", .def_text = "",
     .help = "proxies (CIDRs, comma-separated) whose X-Forwarded-For names the client; their connections "
             "are not counted per IP and may be reused",
     .offset = AT(trusted_proxy), .size = SIZE_OF(trusted_proxy)},
    {.name = "max-body", .type = SET_INT, .metavar = "BYTES", .min = 256, .max = 16777216, .def = 65536,
     .help = "largest JSON request body; beyond: 413", .offset = AT(max_body)},
    {.name = "body-min-rate", .type = SET_INT, .metavar = "BYTES", .min = 1, .max = 1073741824, .def = 16384,
     .help = "bytes per second a request body must average once --body-grace has passed; slower: 408, and "
             "its upload place is freed",
     .offset = AT(body_min_rate)},
    {.name = "body-grace", .type = SET_SECONDS, .metavar = "S", .min = 0, .max = 3600, .def = 10,
     .help = "seconds a request body may take before --body-min-rate applies", .offset = AT(body_grace)},
    {.name = "max-pixels", .type = SET_INT, .metavar = "N", .min = 1, .max = 16777216, .def = 4194304,
     .help = "largest camera.width x camera.height (or crop.width x crop.height) per render; beyond: 422",
     .offset = AT(max_pixels)},
    {.name = "film-frame-pixels", .type = SET_INT, .metavar = "N", .min = 1, .max = 1e10, .def = 48000000,
     .help = "largest animation.frames x camera.width x camera.height of a film answered at once by GET "
             "/v1/animation.webp (the default holds 10 s at 30 fps of 480 x 270); beyond: 422, pointing to "
             "POST /v1/jobs",
     .offset = AT(film_frame_pixels)},
    {.name = "max-samples", .type = SET_INT, .metavar = "N", .min = 1, .max = 16, .def = 4,
     .help = "largest camera.samples (n x n rays per pixel); beyond: 422",
     .offset = AT(max_samples)},
    {.name = "max-steps", .type = SET_INT, .metavar = "N", .min = 1, .max = 100000000, .def = 1000000,
     .help = "largest integrator.max_steps; beyond: 422", .offset = AT(max_steps)},
    {.name = "max-cost", .type = SET_NUMBER, .metavar = "N", .min = 1, .max = 1e15, .def = 5e8,
     .help = "largest estimated cost of one render or trace in ray-steps "
             "(rays x expected steps per ray, at most max_steps); beyond: 422",
     .offset = AT(max_cost)},
    {.name = "deadline", .type = SET_SECONDS, .metavar = "S", .min = 0.01, .max = 86400, .def = 60,
     .help = "seconds a render or trace may run once it has a slot; then it is cancelled (inside a ray too): 504",
     .offset = AT(deadline)},
    {.name = "seconds-per-step", .type = SET_NUMBER, .metavar = "S", .min = 0, .max = 1e-3, .def = 0,
     .help = "seconds one estimated ray-step takes on one thread, for refusing up front what cannot finish "
             "before its deadline; 0: measured at start (a few ms of tracing)",
     .offset = AT(seconds_per_step)},
    {.name = "max-jobs", .type = SET_INT, .metavar = "N", .min = 1, .max = 4096, .def = 16,
     .help = "jobs kept at once (queued, running or finished); full: 503 + Retry-After",
     .offset = AT(max_jobs)},
    {.name = "jobs-per-client", .type = SET_INT, .metavar = "N", .min = 1, .max = 4096, .def = 2,
     .help = "unfinished jobs one client IP may have; beyond: 429", .offset = AT(jobs_per_client)},
    {.name = "client-job-cost", .type = SET_NUMBER, .metavar = "N", .min = 1, .max = 1e16, .def = 4e10,
     .help = "estimated ray-steps of one client's unfinished jobs together; beyond: 429",
     .offset = AT(client_job_cost)},
    {.name = "job-max-cost", .type = SET_NUMBER, .metavar = "N", .min = 1, .max = 1e15, .def = 2e10,
     .help = "max-cost for POST /v1/jobs", .offset = AT(job_max_cost)},
    {.name = "job-deadline", .type = SET_SECONDS, .metavar = "S", .min = 0.01, .max = 864000, .def = 900,
     .help = "seconds a job may render once it has a slot", .offset = AT(job_deadline)},
    {.name = "job-ttl", .type = SET_SECONDS, .metavar = "S", .min = 1, .max = 864000, .def = 600,
     .help = "seconds a finished job and its image are kept", .offset = AT(job_ttl)},
    {.name = "cache-bytes", .type = SET_INT, .metavar = "BYTES", .min = 0, .max = 68719476736.0,
     .def = 67108864, .help = "in-memory cache of recent PNGs (least recently used out); 0: off",
     .offset = AT(cache_bytes)},
    {.name = "table-cache-bytes", .type = SET_INT, .metavar = "BYTES", .min = 1048576, .max = 68719476736.0,
     .def = 67108864, .help = "deflection tables kept between renders (mode table; one per observer)",
     .offset = AT(table_cache_bytes)},
    {.name = "max-age", .type = SET_INT, .metavar = "S", .min = 0, .max = 31536000, .def = 86400,
     .help = "Cache-Control max-age of rendered images", .offset = AT(max_age)},
    {.name = "sky-max-bytes", .type = SET_INT, .metavar = "BYTES", .min = 67, .max = 1073741824,
     .def = 33554432, .help = "largest sky PNG upload; beyond: 413", .offset = AT(sky_max_bytes)},
    {.name = "sky-max-side", .type = SET_INT, .metavar = "N", .min = 1, .max = 16384, .def = 8192,
     .help = "largest sky width or height, checked before decoding; beyond: 422",
     .offset = AT(sky_max_side)},
    {.name = "sky-max-pixels", .type = SET_INT, .metavar = "N", .min = 1, .max = 67108864, .def = 8388608,
     .help = "largest sky width x height, checked before decoding; beyond: 422",
     .offset = AT(sky_max_pixels)},
    {.name = "max-skies", .type = SET_INT, .metavar = "N", .min = 0, .max = 100000, .def = 64,
     .help = "stored skies kept under --data-dir; full: 507", .offset = AT(max_skies)},
    {.name = "sky-store-bytes", .type = SET_INT, .metavar = "BYTES", .min = 0, .max = 1099511627776.0,
     .def = 268435456, .help = "bytes every stored sky may take together; beyond: 507",
     .offset = AT(sky_store_bytes)},
    {.name = "sky-quota-bytes", .type = SET_INT, .metavar = "BYTES", .min = 0, .max = 1099511627776.0, .def = 0,
     .help = "bytes the skies one credential stored may take; 0: the whole store's; beyond: 507",
     .offset = AT(sky_quota_bytes)},
    {.name = "admin-token-file", .type = SET_TEXT, .metavar = "FILE", .def_text = "",
     .help = "bearer tokens that may PUT and DELETE skies and read /metrics, one per line (TOKEN or LABEL TOKEN, "
             "16-255 characters); empty: uploads are off (403)",
     .offset = AT(admin_token_file), .size = SIZE_OF(admin_token_file)},
    {.name = "metrics-public", .type = SET_INT, .metavar = "0|1", .min = 0, .max = 1, .def = 0,
     .help = "1: /metrics answers without a credential; 0: it needs one (or, with no token file, is off: 403)",
     .offset = AT(metrics_public)},
    {.name = "uploads", .type = SET_INT, .metavar = "N", .min = 1, .max = 64, .def = 1,
     .help = "sky uploads received at once (each buffers up to sky-max-bytes); beyond: 503",
     .offset = AT(uploads)},
    {.name = "max-trace-states", .type = SET_INT, .metavar = "N", .min = 0, .max = 1000000, .def = 10000,
     .help = "states one POST /v1/trace may record in all (\"states\" x methods); beyond: 422",
     .offset = AT(max_trace_states)},
    {.name = "max-trace-bytes", .type = SET_INT, .metavar = "BYTES", .min = 65536, .max = 1073741824,
     .def = 4194304, .help = "largest reply a POST /v1/trace may need (its bound, from states and methods); "
                             "beyond: 422", .offset = AT(max_trace_bytes)},
    {.name = "reply-bytes", .type = SET_INT, .metavar = "BYTES", .min = 65536, .max = 68719476736.0,
     .def = 67108864, .help = "replies being made or not yet taken by their clients, in all: traces at their "
                              "bound, images (PNG, WebP) at their size; one that would pass it: 503",
     .offset = AT(reply_bytes)},
    {.name = "drain", .type = SET_SECONDS, .metavar = "S", .min = 0, .max = 3600, .def = 10,
     .help = "on SIGTERM/SIGINT: seconds in-flight requests may take to finish",
     .offset = AT(drain)},
    {.name = "cors-origins", .type = SET_TEXT, .metavar = "LIST", .def_text = "",
     .help = "web origins (comma-separated, e.g. https://a.example) whose pages may POST renders, traces, "
             "estimates and jobs; any origin may GET and HEAD (what <img> and fetch need)",
     .offset = AT(cors_origins), .size = SIZE_OF(cors_origins)},
    {.name = "access-log", .type = SET_INT, .metavar = "0|1", .min = 0, .max = 1, .def = 1,
     .help = "one line per request on stderr: client, method, path, status, bytes, ms",
     .offset = AT(access_log)},
};
/* clang-format on */

#define N_SETTINGS (sizeof settings / sizeof settings[0])

size_t srv_setting_count(void) { return N_SETTINGS; }

const srv_setting *srv_setting_at(size_t i) { return i < N_SETTINGS ? &settings[i] : NULL; }

const srv_setting *srv_setting_find(const char *name)
{
    for (size_t i = 0; i < N_SETTINGS; i++)
        if (strcmp(settings[i].name, name) == 0)
            return &settings[i];
    return NULL;
}

static void *field(const srv_setting *s, srv_config *cfg) { return (char *)cfg + s->offset; }
static const void *cfield(const srv_setting *s, const srv_config *cfg)
{
    return (const char *)cfg + s->offset;
}

void srv_config_defaults(srv_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    for (size_t i = 0; i < N_SETTINGS; i++) {
        const srv_setting *s = &settings[i];
        switch (s->type) {
        case SET_INT: *(long *)field(s, cfg) = (long)s->def; break;
        case SET_SECONDS:
        case SET_NUMBER: *(double *)field(s, cfg) = s->def; break;
        case SET_TEXT: snprintf(field(s, cfg), s->size, "%s", s->def_text ? s->def_text : ""); break;
        }
    }
}

double srv_setting_number(const srv_setting *s, const srv_config *cfg)
{
    switch (s->type) {
    case SET_INT: return (double)*(const long *)cfield(s, cfg);
    case SET_SECONDS:
    case SET_NUMBER: return *(const double *)cfield(s, cfg);
    case SET_TEXT: break;
    }
    return NAN;
}

static sr_status set_value(const srv_setting *s, const char *text, srv_config *cfg, sr_error *err)
{
    char flag[64];
    snprintf(flag, sizeof flag, "--%s", s->name);
    if (s->type == SET_TEXT) {
        if (strlen(text) >= s->size)
            return sr_fail(err, SR_ERR_RANGE, flag, "%s must be at most %zu characters", flag, s->size - 1);
        snprintf(field(s, cfg), s->size, "%s", text);
        return SR_OK;
    }
    char *end;
    errno = 0;
    double x = strtod(text, &end);
    int bad = end == text || *end != '\0' || errno == ERANGE || !isfinite(x);
    if (!bad && s->type == SET_INT && x != floor(x))
        bad = 1;
    if (bad || x < s->min || x > s->max)
        return sr_fail(err, SR_ERR_RANGE, flag, "%s must be %s in [%.15g, %.15g] (got \"%.40s\")", flag,
                            s->type == SET_INT ? "an integer" : "a number", s->min, s->max, text);
    if (s->type == SET_INT)
        *(long *)field(s, cfg) = (long)x;
    else
        *(double *)field(s, cfg) = x;
    return SR_OK;
}

int srv_config_parse(srv_config *cfg, int argc, char **argv, int *help, int *version, sr_error *err)
{
    *help = *version = 0;
    for (int k = 0; k < argc; k++) {
        const char *arg = argv[k];
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) {
            *help = 1;
            return 1;
        }
        if (strcmp(arg, "--version") == 0) {
            *version = 1;
            return 1;
        }
        if (strncmp(arg, "--", 2) != 0) {
            sr_fail(err, SR_ERR_UNKNOWN_FIELD, "", "serve takes no positional argument (got \"%.80s\")", arg);
            return -1;
        }
        char name[64];
        const char *eq = strchr(arg + 2, '=');
        size_t n = eq ? (size_t)(eq - (arg + 2)) : strlen(arg + 2);
        if (n >= sizeof name) n = sizeof name - 1;
        memcpy(name, arg + 2, n);
        name[n] = '\0';
        const srv_setting *s = srv_setting_find(name);
        if (!s) {
            sr_fail(err, SR_ERR_UNKNOWN_FIELD, "", "unknown option %.80s (see symray serve --help)", arg);
            return -1;
        }
        const char *value = eq ? eq + 1 : NULL;
        if (!value) {
            if (k + 1 >= argc) {
                sr_fail(err, SR_ERR_TYPE, "", "--%s needs a value (--%s %s)", s->name, s->name, s->metavar);
                return -1;
            }
            value = argv[++k];
        }
        if (set_value(s, value, cfg, err) != SR_OK)
            return -1;
    }
    return 0;
}

void srv_config_print_help(FILE *out)
{
    fprintf(out, "usage: symray serve [options]\n\n"
                 "Serves renders and traces over HTTP (see GET /openapi.json). Stops on SIGTERM or\n"
                 "SIGINT after in-flight requests finish (--drain). Exit codes: 0 stopped, 1 could\n"
                 "not start, 2 bad option.\n\noptions:\n");
    for (size_t i = 0; i < N_SETTINGS; i++) {
        const srv_setting *s = &settings[i];
        char left[64], rule[96];
        snprintf(left, sizeof left, "--%s %s", s->name, s->metavar);
        if (s->type == SET_TEXT)
            snprintf(rule, sizeof rule, "at most %zu characters, default \"%.56s\"", s->size - 1,
                     s->def_text ? s->def_text : "");
        else
            snprintf(rule, sizeof rule, "[%.15g, %.15g], default %.15g", s->min, s->max, s->def);
        fprintf(out, "  %-28s %s\n  %-28s   %s\n", left, s->help, "", rule);
    }
}

json_t *srv_setting_value_json(const srv_setting *s, const srv_config *cfg)
{
    switch (s->type) {
    case SET_INT: return json_integer((json_int_t) * (const long *)cfield(s, cfg));
    case SET_SECONDS:
    case SET_NUMBER: return json_real(*(const double *)cfield(s, cfg));
    case SET_TEXT: return json_string((const char *)cfield(s, cfg));
    }
    return json_null();
}
