/* jobs.c — the job table and its workers (jobs.h). A job is reference
 * counted (the table, its worker, a response in flight); one mutex guards
 * the table and the states; the render itself runs outside it. Must not:
 * let the table grow past max-jobs, or run a job without a slot.
 */
#define _GNU_SOURCE
#include "jobs.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include "util.h"

typedef enum { JOB_QUEUED, JOB_RUNNING, JOB_DONE, JOB_FAILED } job_state;

static const char *const state_names[] = {"queued", "running", "done", "failed"};

typedef struct job {
    char id[33];
    double cost; /* the scene's estimated cost, for its client's budget */
    job_state state;
    atomic_long progress_ppm; /* millionths */
    srv_render_req rq;
    srv_ticket ticket;
    srv_png *png;        /* done */
    srv_problem problem; /* failed */
    double created, finished;
    int refs;
    srv_jobs *owner;
} job;

struct srv_jobs {
    srv_app *app;
    pthread_mutex_t lock;
    pthread_cond_t idle;
    job **table;
    size_t n, max;
    int workers;
};

srv_jobs *jobs_new(srv_app *app)
{
    srv_jobs *j = calloc(1, sizeof *j);
    if (!j)
        return NULL;
    j->app = app;
    j->max = (size_t)app->cfg.max_jobs;
    j->table = calloc(j->max, sizeof *j->table);
    if (!j->table) {
        free(j);
        return NULL;
    }
    pthread_mutex_init(&j->lock, NULL);
    pthread_cond_init(&j->idle, NULL);
    return j;
}

static void job_unref_locked(job *jb)
{
    if (--jb->refs > 0)
        return;
    render_req_free(&jb->rq);
    png_release(jb->png);
    free(jb);
}

static void remove_at(srv_jobs *j, size_t i)
{
    job *jb = j->table[i];
    j->table[i] = j->table[--j->n];
    j->table[j->n] = NULL;
    admit_cancel(j->app->admit, &jb->ticket, CANCEL_USER);
    job_unref_locked(jb);
}

void jobs_cancel_all(srv_jobs *j)
{
    pthread_mutex_lock(&j->lock);
    for (size_t i = 0; i < j->n; i++)
        admit_cancel(j->app->admit, &j->table[i]->ticket, CANCEL_SHUTDOWN);
    pthread_mutex_unlock(&j->lock);
}

int jobs_free(srv_jobs *j, double wait_seconds)
{
    if (!j)
        return 0;
    jobs_cancel_all(j);
    double until = srv_now() + wait_seconds;
    pthread_mutex_lock(&j->lock);
    while (j->workers > 0 && srv_now() < until) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += 50000000L;
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&j->idle, &j->lock, &ts);
    }
    int stuck = j->workers;
    while (j->n)
        remove_at(j, j->n - 1);
    pthread_mutex_unlock(&j->lock);
    if (stuck) /* a worker still runs and holds its job: leave everything to it */
        return stuck;
    pthread_mutex_destroy(&j->lock);
    pthread_cond_destroy(&j->idle);
    free(j->table);
    free(j);
    return 0;
}

static job *find_locked(srv_jobs *j, const char *id)
{
    for (size_t i = 0; i < j->n; i++)
        if (strcmp(j->table[i]->id, id) == 0)
            return j->table[i];
    return NULL;
}

static int not_found(const char *id, srv_problem *pb)
{
    return problem_set(pb, PB_NOT_FOUND, "id", "no job with id \"%.40s\"", id);
}

/* -------------------------------------------------------------- workers */

static int job_progress(void *ctx, double fraction)
{
    job *jb = ctx;
    atomic_store(&jb->progress_ppm, (long)(fraction * 1e6));
    return 0;
}

static void *worker_main(void *arg)
{
    job *jb = arg;
    srv_jobs *j = jb->owner;
    srv_app *app = j->app;
    srv_problem pb;
    srv_png *png = cache_get(app->cache, jb->rq.key, jb->rq.key_hash);
    int rc = 0;
    if (png) {
        metrics_cache(app->metrics, 1);
    } else {
        metrics_cache(app->metrics, 0);
        pthread_mutex_lock(&j->lock);
        jb->state = JOB_RUNNING;
        pthread_mutex_unlock(&j->lock);
        /* the render may re-key (a stored sky changed): work on a copy that
         * readers of the job do not see, and publish the key under the lock. */
        srv_render_req rq = jb->rq;
        rq.key = strdup(jb->rq.key);
        rq.canonical_url = NULL;
        rc = rq.key ? (rq.film ? render_run_film_pieces : render_run_pieces)(app, &rq, &jb->ticket, job_progress,
                                                                             jb, &png, &pb)
                    : problem_set(&pb, PB_OUT_OF_MEMORY, "", "out of memory");
        pthread_mutex_lock(&j->lock);
        char *old = jb->rq.key;
        jb->rq.key = rq.key;
        jb->rq.key_hash = rq.key_hash;
        jb->rq.sky_hash = rq.sky_hash;
        memcpy(jb->rq.etag, rq.etag, sizeof rq.etag);
        pthread_mutex_unlock(&j->lock);
        free(old);
    }
    admit_leave(app->admit, &jb->ticket);

    pthread_mutex_lock(&j->lock);
    jb->finished = srv_now();
    if (rc == 0) {
        jb->state = JOB_DONE;
        jb->png = png;
        atomic_store(&jb->progress_ppm, 1000000L);
    } else {
        jb->state = JOB_FAILED;
        jb->problem = pb;
    }
    job_unref_locked(jb);
    if (--j->workers == 0)
        pthread_cond_broadcast(&j->idle);
    pthread_mutex_unlock(&j->lock);
    return NULL;
}

/* ----------------------------------------------------------------- table */

static void new_id(char id[33])
{
    unsigned char b[16];
    size_t got = 0;
    while (got < sizeof b) {
        ssize_t n = getrandom(b + got, sizeof b - got, 0);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        got += (size_t)n;
    }
    if (got < sizeof b) { /* no getrandom: time and address, unique if guessable */
        unsigned long long x = (unsigned long long)(srv_now() * 1e9) ^ (unsigned long long)(uintptr_t)id;
        for (size_t i = got; i < sizeof b; i++, x = x * 6364136223846793005ULL + 1442695040888963407ULL)
            b[i] = (unsigned char)(x >> 56);
    }
    for (size_t i = 0; i < sizeof b; i++)
        snprintf(id + 2 * i, 3, "%02x", b[i]);
}

/* Drops finished jobs past their TTL; if still full, the oldest finished one. */
static void make_room_locked(srv_jobs *j)
{
    double now = srv_now(), ttl = j->app->cfg.job_ttl;
    for (size_t i = 0; i < j->n;)
        if (j->table[i]->state >= JOB_DONE && now - j->table[i]->finished > ttl)
            remove_at(j, i);
        else
            i++;
    if (j->n < j->max)
        return;
    size_t oldest = j->n;
    for (size_t i = 0; i < j->n; i++)
        if (j->table[i]->state >= JOB_DONE && (oldest == j->n || j->table[i]->finished < j->table[oldest]->finished))
            oldest = i;
    if (oldest < j->n)
        remove_at(j, oldest);
}

static json_t *job_json_locked(const job *jb)
{
    char url[64], image[80], frames[96];
    snprintf(url, sizeof url, "/v1/jobs/%s", jb->id);
    snprintf(image, sizeof image, "/v1/jobs/%s/image.%s", jb->id, jb->rq.film ? "webp" : "png");
    snprintf(frames, sizeof frames, "/v1/jobs/%s/frames/{k}.png", jb->id);
    double progress = (double)atomic_load(&jb->progress_ppm) / 1e6;
    json_t *o = json_pack("{s:s, s:s, s:f, s:s, s:s, s:s, s:s}", "id", jb->id, "state", state_names[jb->state],
                          "progress", progress, "url", url, "image_url", image, "etag", jb->rq.etag,
                          "canonical_url", jb->rq.canonical_url ? jb->rq.canonical_url : "");
    if (o && jb->rq.film) { /* frame k: the still of its scene, rendered (and cached) when asked for */
        json_object_set_new(o, "frames", json_integer(jb->rq.scene.animation.frames));
        json_object_set_new(o, "frame_url", json_string(frames));
    }
    if (o && jb->state == JOB_DONE && jb->png) {
        json_object_set_new(o, "render_ms", json_real(round(png_render_ms(jb->png) * 10) / 10));
        json_object_set_new(o, "bytes", json_integer((json_int_t)png_size(jb->png)));
    }
    if (o && jb->state == JOB_FAILED) {
        char *text = problem_json(&jb->problem, url);
        json_t *err = text ? json_loads(text, 0, NULL) : NULL;
        free(text);
        json_object_set_new(o, "error", err ? err : json_null());
    }
    return o;
}

int jobs_submit(srv_jobs *j, srv_render_req *rq, const char *client, json_t **out, char *location,
                size_t cap, srv_problem *pb)
{
    *out = NULL;
    job *jb = calloc(1, sizeof *jb);
    if (!jb) {
        problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
        return -1;
    }
    jb->rq = *rq;
    memset(rq, 0, sizeof *rq);
    jb->owner = j;
    jb->created = srv_now();
    atomic_init(&jb->progress_ppm, 0);
    new_id(jb->id);
    ticket_init(&jb->ticket, client, -1, j->app->cfg.job_deadline);
    if (admit_client(j->app->admit, &jb->ticket, pb) != 0) {
        render_req_free(&jb->rq);
        free(jb);
        return -1;
    }

    sr_estimate e;
    sr_estimate_scene(&jb->rq.scene, &e);
    jb->cost = e.cost;
    pthread_mutex_lock(&j->lock);
    make_room_locked(j);
    long mine = 0;
    double mine_cost = 0;
    for (size_t i = 0; i < j->n; i++)
        if (j->table[i]->state < JOB_DONE && strcmp(j->table[i]->ticket.client, jb->ticket.client) == 0) {
            mine++;
            mine_cost += j->table[i]->cost;
        }
    const srv_config *cfg = &j->app->cfg;
    if (mine >= cfg->jobs_per_client || mine_cost + jb->cost > cfg->client_job_cost) {
        pthread_mutex_unlock(&j->lock);
        admit_leave(j->app->admit, &jb->ticket);
        render_req_free(&jb->rq);
        free(jb);
        metrics_reject(j->app->metrics, REJECT_CLIENT);
        if (mine >= cfg->jobs_per_client)
            return problem_limit(pb, PB_TOO_MANY_REQUESTS, "", "jobs-per-client", (double)cfg->jobs_per_client,
                                 "this client already has %ld unfinished jobs (--jobs-per-client %ld): wait for one, "
                                 "or DELETE it",
                                 mine, cfg->jobs_per_client);
        return problem_limit(pb, PB_TOO_MANY_REQUESTS, "", "client-job-cost", cfg->client_job_cost,
                             "this client's unfinished jobs would cost %.3g ray-steps with this one; at most %.3g "
                             "(--client-job-cost)",
                             mine_cost + e.cost, cfg->client_job_cost);
    }
    if (j->n >= j->max) {
        pthread_mutex_unlock(&j->lock);
        admit_leave(j->app->admit, &jb->ticket);
        render_req_free(&jb->rq);
        free(jb);
        metrics_reject(j->app->metrics, REJECT_JOBS_FULL);
        problem_limit(pb, PB_BUSY, "", "max-jobs", (double)j->max,
                      "the job table is full (%zu unfinished jobs; --max-jobs)", j->max);
        pb->retry_after = 5;
        return -1;
    }
    jb->refs = 2; /* the table and the worker */
    j->table[j->n++] = jb;
    j->workers++;
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    pthread_t tid;
    int started = pthread_create(&tid, &attr, worker_main, jb) == 0;
    pthread_attr_destroy(&attr);
    if (!started) {
        j->workers--;
        jb->refs = 1;
        j->table[--j->n] = NULL;
        pthread_mutex_unlock(&j->lock);
        admit_leave(j->app->admit, &jb->ticket);
        render_req_free(&jb->rq);
        free(jb);
        problem_set(pb, PB_BUSY, "", "no thread for the job");
        pb->retry_after = 5;
        return -1;
    }
    snprintf(location, cap, "/v1/jobs/%s", jb->id);
    *out = job_json_locked(jb);
    pthread_mutex_unlock(&j->lock);
    return 0;
}

json_t *jobs_get(srv_jobs *j, const char *id, srv_problem *pb)
{
    pthread_mutex_lock(&j->lock);
    job *jb = find_locked(j, id);
    json_t *o = jb ? job_json_locked(jb) : NULL;
    pthread_mutex_unlock(&j->lock);
    if (!jb)
        not_found(id, pb);
    return o;
}

int jobs_scene(srv_jobs *j, const char *id, sr_scene *scene, int *film, srv_problem *pb)
{
    pthread_mutex_lock(&j->lock);
    job *jb = find_locked(j, id);
    if (jb) {
        *scene = jb->rq.scene;
        *film = jb->rq.film;
    }
    pthread_mutex_unlock(&j->lock);
    return jb ? 0 : not_found(id, pb);
}

int jobs_image(srv_jobs *j, const char *id, srv_png **png, char etag[32], char *canonical, size_t cap,
               srv_problem *pb)
{
    *png = NULL;
    pthread_mutex_lock(&j->lock);
    job *jb = find_locked(j, id);
    int rc = 0;
    if (!jb) {
        rc = not_found(id, pb);
    } else if (jb->state == JOB_DONE) {
        png_retain(jb->png);
        *png = jb->png;
        snprintf(etag, 32, "%s", jb->rq.etag);
        snprintf(canonical, cap, "%s", jb->rq.canonical_url ? jb->rq.canonical_url : "");
    } else if (jb->state == JOB_FAILED) {
        *pb = jb->problem;
        rc = -1;
    } else {
        rc = problem_set(pb, PB_NOT_READY, "", "job %s is %s (progress %.2f); poll GET /v1/jobs/%s",
                         id, state_names[jb->state], (double)atomic_load(&jb->progress_ppm) / 1e6, id);
        pb->retry_after = 1;
    }
    pthread_mutex_unlock(&j->lock);
    return rc;
}

int jobs_delete(srv_jobs *j, const char *id, srv_problem *pb)
{
    pthread_mutex_lock(&j->lock);
    int rc = -1;
    for (size_t i = 0; i < j->n; i++)
        if (strcmp(j->table[i]->id, id) == 0) {
            remove_at(j, i);
            rc = 0;
            break;
        }
    pthread_mutex_unlock(&j->lock);
    return rc == 0 ? 0 : not_found(id, pb);
}

void jobs_counts(srv_jobs *j, long *queued, long *running, long *done, long *failed)
{
    *queued = *running = *done = *failed = 0;
    pthread_mutex_lock(&j->lock);
    for (size_t i = 0; i < j->n; i++)
        switch (j->table[i]->state) {
        case JOB_QUEUED: (*queued)++; break;
        case JOB_RUNNING: (*running)++; break;
        case JOB_DONE: (*done)++; break;
        case JOB_FAILED: (*failed)++; break;
        }
    pthread_mutex_unlock(&j->lock);
}
