/* jobs.h — long renders as resources: a bounded in-memory table of jobs,
 * each rendered by its own worker thread once it gets a slot, with progress
 * (sr_render_control.progress), cancellation (the ticket's flag) and a
 * finished image kept for job-ttl. Thread-safe; knows nothing of MHD.
 */
#ifndef SR_SERVER_JOBS_H
#define SR_SERVER_JOBS_H

#include <jansson.h>

#include "render.h"

srv_jobs *jobs_new(srv_app *app);
/* Cancels every job, waits up to wait_seconds for the workers, frees.
 * Returns the workers still running; then nothing is freed (they use it). */
int jobs_free(srv_jobs *j, double wait_seconds);

/* Takes rq (emptied) and starts a job for it. *job gets its JSON, location
 * its URL. 0, or -1 with a problem (429 client cap, 503 table full). */
int jobs_submit(srv_jobs *j, srv_render_req *rq, const char *client, json_t **job, char *location,
                size_t cap, srv_problem *pb);
/* The job's JSON (a new reference) or NULL with a 404 problem. */
json_t *jobs_get(srv_jobs *j, const char *id, srv_problem *pb);
/* A job's scene (a copy) and whether it is a film; 404 if there is no such job. */
int jobs_scene(srv_jobs *j, const char *id, sr_scene *scene, int *film, srv_problem *pb);
/* The longest canonical URL jobs_image copies out. */
#define SRV_JOB_URL_MAX 4096
/* A referenced finished image, its ETag and the canonical URL of its scene
 * (cap bytes), or -1 with 404 / 409 (not finished) / the job's own failure. */
int jobs_image(srv_jobs *j, const char *id, srv_png **png, char etag[32], char *canonical, size_t cap,
               srv_problem *pb);
/* Cancels the job if it runs and forgets it. 0, or -1 with a 404 problem. */
int jobs_delete(srv_jobs *j, const char *id, srv_problem *pb);
void jobs_cancel_all(srv_jobs *j);
void jobs_counts(srv_jobs *j, long *queued, long *running, long *done, long *failed);

#endif
