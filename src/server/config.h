/* config.h — the daemon's settings: every one declared once (name, type,
 * bounds, default, help) in config.c's table, which parses `symray serve`'s
 * flags, prints --help and lists the limits in /openapi.json. Knows nothing
 * of HTTP; never exits or prints except where a function says so.
 */
#ifndef SR_SERVER_CONFIG_H
#define SR_SERVER_CONFIG_H

#include <jansson.h>
#include <limits.h>
#include <stdio.h>

#include "symray.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

/* Every setting's value after parsing. Integers are long, seconds double. */
typedef struct {
    long port;
    char bind[64];
    char data_dir[PATH_MAX];
    char web_dir[PATH_MAX];
    long slots;              /* 0: auto */
    long threads;            /* per render; 0: usable CPUs / slots */
    long trace_slots;        /* traces' own slots (one thread each) */
    long queue_depth;        /* renders that may wait for a slot */
    double queue_wait;       /* seconds a render may wait for a slot */
    long renders_per_client; /* concurrent renders + traces + jobs per client IP */
    long max_connections;    /* served at once: a thread each */
    long connections_per_ip; /* 0: off */
    long connection_timeout; /* seconds silent */
    long connection_memory;  /* bytes: request line + headers */
    long max_heads;          /* connections whose head is arriving */
    double head_timeout;     /* seconds from accept to the end of the head */
    char trusted_proxy[256]; /* CIDR list; "" none */
    long max_body;           /* bytes of a JSON body */
    long body_min_rate;      /* bytes per second a body must average after body_grace */
    double body_grace;       /* seconds before the rate counts */
    long max_pixels;
    long film_frame_pixels; /* frames x pixels of one film answered at once (GET /v1/animation.webp) */
    long max_samples;
    long max_steps;
    double max_cost;         /* estimated ray-steps per request */
    double deadline;         /* seconds per render */
    double seconds_per_step; /* admission's time per ray-step on one thread; 0: calibrated at start */
    long max_jobs;
    long jobs_per_client;    /* unfinished jobs per client IP */
    double client_job_cost;  /* estimated cost of one client's unfinished jobs together */
    double job_max_cost;
    double job_deadline;
    double job_ttl;
    long cache_bytes;
    long table_cache_bytes;
    long max_age;
    long sky_max_bytes;
    long sky_max_side;
    long sky_max_pixels;
    long max_skies;
    long sky_store_bytes;    /* every stored sky together */
    long sky_quota_bytes;    /* the skies of one credential; 0: the store's */
    char admin_token_file[PATH_MAX];
    long metrics_public;     /* 0 / 1 */
    long uploads;            /* concurrent sky uploads */
    long max_trace_states;   /* states x methods of one trace */
    long max_trace_bytes;    /* the largest bound of one trace's reply */
    long reply_bytes;        /* replies held (traces at their bounds, images at their size), in all */
    double drain;            /* seconds to finish in-flight requests on SIGTERM */
    long access_log;         /* 0 / 1 */
    char cors_origins[1024]; /* origins (comma-separated) whose pages may POST; "" none */
} srv_config;

typedef enum { SET_INT, SET_SECONDS, SET_NUMBER, SET_TEXT } srv_setting_type;

typedef struct {
    const char *name;    /* the flag without "--": "max-pixels" */
    srv_setting_type type;
    const char *metavar; /* "N", "DIR" */
    double min, max;     /* SET_INT, SET_SECONDS, SET_NUMBER: inclusive */
    double def;          /* numeric default */
    const char *def_text;/* SET_TEXT default (NULL: "") */
    const char *help;
    size_t offset;       /* offsetof(srv_config, member) */
    size_t size;         /* SET_TEXT: capacity */
} srv_setting;

size_t srv_setting_count(void);
const srv_setting *srv_setting_at(size_t i);
const srv_setting *srv_setting_find(const char *name);

/* Fills every default. */
void srv_config_defaults(srv_config *cfg);

/* Parses argv (after "serve"). Returns 0 on success, 1 if --help or
 * --version was asked for (*help / *version set), -1 on a bad flag with a
 * message in err naming it and the rule. */
int srv_config_parse(srv_config *cfg, int argc, char **argv, int *help, int *version, sr_error *err);

void srv_config_print_help(FILE *out);

/* The setting's current value as JSON (a new reference). */
json_t *srv_setting_value_json(const srv_setting *s, const srv_config *cfg);
double srv_setting_number(const srv_setting *s, const srv_config *cfg);

#endif
