/* render.h — the server's side of the shared request path: a scene from a
 * JSON body or from query parameters (through the io layer's
 * sr_scene_from_json / sr_scene_set), the daemon's limits, the render key
 * and ETag, the canonical URL, and one render into the cache. Used by the
 * render, trace and job handlers; knows nothing of MHD.
 */
#ifndef SR_SERVER_RENDER_H
#define SR_SERVER_RENDER_H

#include <stdint.h>

#include "app.h"

/* One query parameter, as received (already percent-decoded). */
typedef struct {
    const char *key;
    const char *value; /* NULL: "key" without "=" */
} srv_kv;

typedef struct {
    sr_scene scene;
    uint64_t sky_hash;   /* content hash of the stored sky it uses, 0 for built-ins */
    char *key;           /* version + canonical scene JSON + sky hash (malloc'd) */
    uint64_t key_hash;
    char etag[32];       /* "\"sr-<16 hex>\"" */
    char *canonical_url; /* /v1/render.png?<sorted non-default params> (malloc'd) */
} srv_render_req;

/* Defaults + JSON body -> validated scene; then render_req_finish. */
int render_req_from_json(srv_app *app, const char *body, size_t len, double max_cost, srv_render_req *rq,
                         srv_problem *pb);
/* Defaults + each parameter in order (sr_scene_set) -> validated scene; then render_req_finish. */
int render_req_from_query(srv_app *app, const srv_kv *kv, size_t n, srv_render_req *rq, srv_problem *pb);
/* Checks the daemon's limits, looks up the sky hash, computes key, ETag and canonical URL. */
int render_req_finish(srv_app *app, srv_render_req *rq, double max_cost, srv_problem *pb);
void render_req_free(srv_render_req *rq);

/* 422 when the scene is over max-pixels, max-samples, max-steps or max_cost. */
int srv_check_limits(const srv_app *app, const sr_scene *s, double max_cost, srv_problem *pb);
/* Estimated steps to trace one sample of the scene directly (scaled by the
 * step, or by the tolerance for adaptive methods; at most
 * integrator.max_steps); of one sample in a render (1 for a table lookup);
 * of building the deflection table the scene needs (0 for none); and of a
 * whole render (samples x steps, plus the table). */
double srv_ray_steps(const sr_scene *s);
double srv_steps_per_ray(const sr_scene *s);
double srv_table_cost(const sr_scene *s);
double srv_render_cost(const sr_scene *s);

/* Renders rq with the slot t holds; progress may be NULL. On success *out
 * is a referenced PNG, also put in the cache. On cancellation the problem
 * says why (504 deadline, 503 shutdown, status 0 client gone, 409 user). */
int render_run(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
               void *progress_ctx, srv_png **out, srv_problem *pb);

#endif
