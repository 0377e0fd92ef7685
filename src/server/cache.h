/* cache.h — a bounded in-memory cache of rendered PNGs, least recently used
 * out, keyed by the full render key (canonical scene + sky content hash +
 * engine version), so a hash collision can never serve the wrong image.
 * Entries are reference counted: a response keeps its bytes alive after
 * eviction. Thread-safe; knows nothing of HTTP.
 */
#ifndef SR_SERVER_CACHE_H
#define SR_SERVER_CACHE_H

#include <stddef.h>
#include <stdint.h>

#include "symray_io.h"

typedef struct srv_cache srv_cache;
typedef struct srv_png srv_png; /* one PNG and what made it; read-only once made */

srv_cache *cache_new(size_t max_bytes);
void cache_free(srv_cache *c); /* NULL is a no-op; entries still referenced live on */

/* A referenced entry for key, or NULL. */
srv_png *cache_get(srv_cache *c, const char *key, uint64_t hash);

/* Takes png's bytes (png is emptied) and returns a referenced entry; it is
 * cached too unless larger than the whole cache. NULL on allocation failure
 * (png's bytes freed). */
srv_png *cache_put(srv_cache *c, const char *key, uint64_t hash, sr_bytes *png, double render_ms,
                   const sr_render_stats *stats);

/* An entry for bytes that must not be cached (a job's image, for instance):
 * referenced once, owned by nobody else. */
srv_png *png_new(sr_bytes *png, double render_ms, const sr_render_stats *stats);

void png_retain(srv_png *p);
void png_release(srv_png *p); /* NULL is a no-op */
const uint8_t *png_data(const srv_png *p);
size_t png_size(const srv_png *p);
/* "image/webp" for a film (its RIFF/WEBP signature), else "image/png". */
const char *png_content_type(const srv_png *p);
double png_render_ms(const srv_png *p);
const sr_render_stats *png_stats(const srv_png *p);

void cache_usage(srv_cache *c, long *bytes, long *entries);

#endif
