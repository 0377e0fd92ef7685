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
    int film;            /* 1: an animated WebP of scene's film (/v1/animation.webp), 0: a still PNG */
} srv_render_req;

/* Defaults + JSON body (or query parameters, each in order through
 * sr_scene_set, none repeated) -> validated scene; nothing else. */
int srv_scene_from_json(const char *body, size_t len, sr_scene *scene, srv_problem *pb);
int srv_scene_from_query(const srv_kv *kv, size_t n, sr_scene *scene, srv_problem *pb);

/* What a kind of request may spend: renders and traces --max-cost and
 * --deadline, jobs --job-max-cost and --job-deadline. */
typedef enum { BUDGET_RENDER, BUDGET_JOB } srv_budget;

/* The same into rq, then render_req_finish. */
int render_req_from_json(srv_app *app, const char *body, size_t len, srv_budget which, srv_render_req *rq,
                         srv_problem *pb);
int render_req_from_query(srv_app *app, const srv_kv *kv, size_t n, srv_render_req *rq, srv_problem *pb);
/* The same for a film (GET /v1/animation.webp): the film's rules
 * (sr_film_validate), --film-frame-pixels, and its cost and time as one
 * render's (sr_estimate_film against --max-cost and --deadline). */
int film_req_from_query(srv_app *app, const srv_kv *kv, size_t n, srv_render_req *rq, srv_problem *pb);
/* Checks the daemon's limits, looks up the sky hash, computes key, ETag and
 * canonical URL; a still (rq->film 0) takes no animation field. */
int render_req_finish(srv_app *app, srv_render_req *rq, srv_budget which, srv_problem *pb);
void render_req_free(srv_render_req *rq);

/* 422 when the scene is over max-pixels, max-samples, max-steps, or the
 * budget's cost (the core's estimate, sr_estimate_scene) or time (that cost
 * at the calibrated seconds per step on the server's threads per render:
 * a render that cannot finish before its deadline is refused up front). */
int srv_check_limits(const srv_app *app, const sr_scene *s, srv_budget which, srv_problem *pb);
/* The same for a film: each frame's pixels, samples and steps, then (a film
 * answered at once) --film-frame-pixels over the whole, and
 * sr_estimate_film against the budget's cost and time. */
int srv_check_film_limits(const srv_app *app, const sr_scene *film, srv_budget which, srv_problem *pb);
/* The cost and time part alone, for work that is not one scene (a trace's
 * methods): field names the member to blame. */
int srv_check_cost(const srv_app *app, double cost, int threads, srv_budget which, const char *field,
                   const char *advice, srv_problem *pb);
/* Times a fixed small workload (rays of the default scene traced directly,
 * one thread) and returns its seconds per step: what --seconds-per-step 0
 * uses. Deterministic in its work, not in its time. */
double srv_calibrate_seconds_per_step(void);
/* Seconds that cost ray-steps take on threads threads (app->seconds_per_step). */
double srv_estimated_seconds(const srv_app *app, double cost, int threads);
/* What rendering s would cost (sr_estimate_scene) and whether a render or a
 * job of it would be admitted: {"mode", "rays", "steps_per_ray", "ray_steps",
 * "table_steps", "cost", "seconds" (the render's estimated time on this
 * server), "admitted", "limit": {"name", "value", "field"} or null (field: the scene
 * field to change, "" for the cost as a whole),
 * "job": {"admitted", "limit"}}. NULL with a problem when the scene's stored
 * sky does not exist (a render would refuse it too) or memory runs out. */
json_t *render_estimate_json(srv_app *app, const sr_scene *s, srv_problem *pb);

/* The problem of work cancelled under ticket t, by its reason: 504 naming
 * --deadline (with a hint how to fit), client gone, job cancelled, shutting
 * down; what is "render" or "trace". Returns -1. */
int srv_cancelled_problem(srv_app *app, const srv_ticket *t, const char *what, const char *hint, srv_problem *pb);

/* Renders rq (a still's PNG, or rq->film's WebP) with the slot t holds; progress may be NULL. On success *out
 * is a referenced PNG, also put in the cache. On cancellation the problem
 * says why (504 deadline, 503 shutdown, status 0 client gone, 409 user). */
int render_run(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
               void *progress_ctx, srv_png **out, srv_problem *pb);

/* A film job: each frame a piece (the slot given back and taken again
 * between frames), the WebP cached and into *out. */
int render_run_film_pieces(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
                           void *progress_ctx, srv_png **out, srv_problem *pb);

/* The same for a job: in pieces of about 0.05 s each (whole rows, or a run
 * of one row; sized from the estimate, then from what the last piece
 * took), each taking a slot as a job piece (behind every waiting render,
 * round robin with other clients' jobs) and giving it back, then the
 * legend over the whole and the encoding, which takes no slot. The bytes
 * are the one-piece render's. The ticket holds its client place but no
 * slot. */
int render_run_pieces(srv_app *app, srv_render_req *rq, srv_ticket *t, int (*progress)(void *, double),
                      void *progress_ctx, srv_png **out, srv_problem *pb);

#endif
