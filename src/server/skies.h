/* skies.h — the sky store: uploaded equirectangular PNGs under
 * DATA_DIR/skies/NAME.png (written atomically: temporary file, fsync,
 * rename, fsync of the directory), their content hashes for ETags, and the
 * decoded skies renders use (the procedural ones built once, images decoded
 * through the io layer's sr_sky_from_scene and kept for reuse, reference
 * counted so a DELETE never pulls a sky from under a render).
 * Thread-safe; knows nothing of HTTP. Scenes name skies, never paths.
 */
#ifndef SR_SERVER_SKIES_H
#define SR_SERVER_SKIES_H

#include <jansson.h>
#include <stddef.h>
#include <stdint.h>

#include "problem.h"
#include "symray_io.h"

typedef struct {
    long max_bytes;   /* upload size */
    int max_side;     /* width or height, checked before decoding */
    long max_pixels;  /* width x height, checked before decoding */
    long max_skies;   /* stored skies */
    long store_bytes; /* every stored sky's bytes together */
    long quota_bytes; /* the stored bytes of the skies one credential stored */
} srv_sky_limits;

/* Decoded image skies kept for reuse (each can be hundreds of MB of floats). */
#define SKY_KEEP_DECODED 2

typedef struct srv_skies srv_skies;
typedef struct srv_sky_ref srv_sky_ref;

/* data_dir "" turns storage off (image skies are then unknown). Creates
 * DATA_DIR/skies, removes temporary files a crash left, hashes what is
 * there. NULL + problem on failure. */
srv_skies *skies_open(const char *data_dir, const srv_sky_limits *lim, srv_problem *pb);
void skies_close(srv_skies *s); /* NULL is a no-op */
int skies_enabled(const srv_skies *s);
const char *skies_dir(const srv_skies *s); /* "" when off */

/* Content hash of the sky a scene uses (0 for the built-in kinds).
 * 0, or -1 with a 422 problem when sky.image names no stored sky. */
int skies_scene_hash(srv_skies *s, const sr_scene *scene, uint64_t *hash, srv_problem *pb);

/* The decoded sky for a scene, referenced, and the content hash of exactly
 * what was decoded. */
int skies_acquire(srv_skies *s, const sr_scene *scene, srv_sky_ref **ref, uint64_t *hash,
                  srv_problem *pb);
const sr_sky *sky_ref_sky(const srv_sky_ref *r);
/* Stored skies decoded for renders so far: once each while it stays among
 * the decoded ones kept, not once a render. */
long skies_decodes(const srv_skies *s);
void sky_ref_release(srv_sky_ref *r); /* NULL is a no-op */

/* Stores a PNG under name after checking the name, the PNG signature and
 * the limits (before decoding) and decoding it once, for the credential
 * owner (its label: the store quota and the owner's quota count it).
 * *created = 1 if new. */
int skies_put(srv_skies *s, const char *name, const uint8_t *data, size_t len, const char *owner, int *created,
              json_t **info, srv_problem *pb);
int skies_delete(srv_skies *s, const char *name, srv_problem *pb);
/* What skies_put checks first, so an upload can be refused before it is read. */
int skies_check_name(const srv_skies *s, const char *name, srv_problem *pb);

/* Opens the stored file for reading (the caller closes fd). */
int skies_open_file(srv_skies *s, const char *name, int *fd, size_t *size, uint64_t *hash,
                    srv_problem *pb);

/* {"storage": bool, "builtin": [...], "stored": [{name, bytes, width, height, etag, url}],
 * "store_bytes": used, "store_limit": --sky-store-bytes} */
json_t *skies_list_json(srv_skies *s);

#endif
