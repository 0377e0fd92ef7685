/* util.h — small pure helpers the daemon's modules share: the FNV-1a hash
 * behind ETags and sky content hashes, a monotonic clock, URL
 * percent-encoding, JSON numbers, the sky-name rule and the escaping of
 * logged fields. No state, no I/O.
 */
#ifndef SR_SERVER_UTIL_H
#define SR_SERVER_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#define SRV_FNV_SEED 0xcbf29ce484222325ULL

/* FNV-1a 64 over data, continuing from h (start with SRV_FNV_SEED). */
uint64_t srv_fnv1a(uint64_t h, const void *data, size_t n);

/* Seconds on the monotonic clock. */
double srv_now(void);


/* Appends text percent-encoded for a query component (unreserved and ',' kept)
 * to out[cap] at *len; returns 0, or -1 if it did not fit. */
int srv_url_encode(char *out, size_t cap, size_t *len, const char *text);

/* s[0, n) for a log line: every byte outside printable ASCII, the space and
 * the backslash become \xHH, so a field is one word of plain ASCII (no
 * forged lines, no terminal escapes, no extra fields). Writes whole escapes
 * only and always terminates out (cap >= 1); returns out. */
const char *srv_log_escape(const char *s, size_t n, char *out, size_t cap);
/* The same for a sentence: spaces are kept. */
const char *srv_log_text(const char *s, size_t n, char *out, size_t cap);

/* x as a JSON number: an integer when it is one (4194304, not 4194304.0). */
json_t *srv_json_number(double x);

/* What sky.image must be, for problem bodies. */
#define SRV_SKY_IMAGE_RULE "the name of a stored sky (GET /v1/skies)"

/* 1 if a scene may name this sky: the core's rule (sr_sky_name_valid), so
 * the names PUT /v1/skies/{name} stores are exactly the names sky.image
 * accepts. */
int srv_sky_name_ok(const char *name);

#endif
