/* util.h — small pure helpers the daemon's modules share: the FNV-1a hash
 * behind ETags and sky content hashes, a monotonic clock, URL
 * percent-encoding and the sky-name rule. No state, no I/O.
 */
#ifndef SR_SERVER_UTIL_H
#define SR_SERVER_UTIL_H

#include <stddef.h>
#include <stdint.h>

#define SRV_FNV_SEED 0xcbf29ce484222325ULL

/* FNV-1a 64 over data, continuing from h (start with SRV_FNV_SEED). */
uint64_t srv_fnv1a(uint64_t h, const void *data, size_t n);

/* Seconds on the monotonic clock. */
double srv_now(void);

/* Appends text percent-encoded for a query component (unreserved and ',' kept)
 * to out[cap] at *len; returns 0, or -1 if it did not fit. */
int srv_url_encode(char *out, size_t cap, size_t *len, const char *text);

/* A stored sky's name: the scene rule for sky.image (src/core/scene.c),
 * as an ECMA-262 pattern for /openapi.json. No '/' and no leading '.', so a
 * name cannot leave the sky directory. */
#define SRV_SKY_NAME_PATTERN "^(?!.*\\.\\.)[A-Za-z0-9][A-Za-z0-9_.-]{0,62}$"
/* What sky.image must be, for problem bodies. */
#define SRV_SKY_IMAGE_RULE "the name of a stored sky (GET /v1/skies)"

/* 1 if a scene may name this sky: the core's rule (sr_sky_name_valid), so
 * the names PUT /v1/skies/{name} stores are exactly the names sky.image
 * accepts. */
int srv_sky_name_ok(const char *name);

#endif
