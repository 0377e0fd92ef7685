/* admit.c — slots (a POSIX semaphore), the queue count, per-client counts
 * and the watchdog (admit.h). One mutex guards the lists and counts; the
 * semaphore is waited on outside it. Must not: block while holding the
 * mutex, or touch a socket it was not given.
 */
#define _GNU_SOURCE
#include "admit.h"

#include <errno.h>
#include <pthread.h>
#include <semaphore.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "util.h"

#define WATCH_INTERVAL_MS 50
#define WAIT_SLICE_MS 100

typedef struct {
    char client[64];
    int count;
} client_count;

struct srv_admit {
    sem_t slots;
    int n_slots, queue_depth, per_client;
    double queue_wait;
    pthread_mutex_t lock;
    pthread_cond_t wake; /* the watchdog sleeps on it */
    pthread_cond_t turn; /* queued renders wait on it for their turn */
    int running, queued, draining, stopping;
    client_count *clients;
    size_t n_clients, cap_clients;
    srv_ticket *watched; /* tickets queued or holding a slot */
    struct waiter *wait_head, *wait_tail; /* the queue, oldest first */
    pthread_t watchdog;
};

/* 1 if the peer has closed its end (EOF or a socket error); 0 while alive,
 * even with pipelined bytes waiting. */
static int peer_gone(int fd)
{
    char c;
    ssize_t n = recv(fd, &c, 1, MSG_PEEK | MSG_DONTWAIT);
    if (n == 0)
        return 1;
    return n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR;
}

static void cancel_locked(srv_ticket *t, srv_cancel_reason why)
{
    if (t->cancel)
        return;
    t->reason = why;
    __atomic_store_n(&t->cancel, 1, __ATOMIC_RELEASE);
}

static void *watchdog_main(void *arg)
{
    srv_admit *a = arg;
    pthread_mutex_lock(&a->lock);
    while (!a->stopping) {
        double now = srv_now();
        for (srv_ticket *t = a->watched; t; t = t->next) {
            if (t->cancel)
                continue;
            if (t->has_slot && now > t->deadline)
                cancel_locked(t, CANCEL_DEADLINE);
            else if (t->fd >= 0 && peer_gone(t->fd))
                cancel_locked(t, CANCEL_CLIENT_GONE);
        }
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += WATCH_INTERVAL_MS * 1000000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec++;
            until.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&a->wake, &a->lock, &until);
    }
    pthread_mutex_unlock(&a->lock);
    return NULL;
}

srv_admit *admit_new(int slots, int queue_depth, double queue_wait, int per_client)
{
    srv_admit *a = calloc(1, sizeof *a);
    if (!a)
        return NULL;
    a->n_slots = slots;
    a->queue_depth = queue_depth;
    a->queue_wait = queue_wait;
    a->per_client = per_client;
    if (sem_init(&a->slots, 0, (unsigned)slots) != 0) {
        free(a);
        return NULL;
    }
    pthread_mutex_init(&a->lock, NULL);
    pthread_cond_init(&a->wake, NULL);
    pthread_cond_init(&a->turn, NULL);
    if (pthread_create(&a->watchdog, NULL, watchdog_main, a) != 0) {
        sem_destroy(&a->slots);
        pthread_mutex_destroy(&a->lock);
        pthread_cond_destroy(&a->wake);
        pthread_cond_destroy(&a->turn);
        free(a);
        return NULL;
    }
    return a;
}

void admit_free(srv_admit *a)
{
    if (!a)
        return;
    pthread_mutex_lock(&a->lock);
    a->stopping = 1;
    pthread_cond_signal(&a->wake);
    pthread_mutex_unlock(&a->lock);
    pthread_join(a->watchdog, NULL);
    sem_destroy(&a->slots);
    pthread_mutex_destroy(&a->lock);
    pthread_cond_destroy(&a->wake);
    pthread_cond_destroy(&a->turn);
    free(a->clients);
    free(a);
}

void ticket_init(srv_ticket *t, const char *client, int fd, double run_seconds)
{
    memset(t, 0, sizeof *t);
    t->fd = fd;
    t->run_seconds = run_seconds;
    if (client)
        snprintf(t->client, sizeof t->client, "%s", client);
}

static client_count *client_find(srv_admit *a, const char *client)
{
    for (size_t i = 0; i < a->n_clients; i++)
        if (strcmp(a->clients[i].client, client) == 0)
            return &a->clients[i];
    return NULL;
}

int admit_client(srv_admit *a, srv_ticket *t, srv_problem *pb)
{
    if (t->counted || !t->client[0])
        return 0;
    pthread_mutex_lock(&a->lock);
    client_count *c = client_find(a, t->client);
    int rc = 0;
    if (c && c->count >= a->per_client) {
        rc = problem_limit(pb, PB_TOO_MANY_REQUESTS, "", "renders-per-client", a->per_client,
                           "this client already has %d renders, traces or jobs in progress "
                           "(--renders-per-client %d)",
                           c->count, a->per_client);
    } else if (!c) {
        if (a->n_clients == a->cap_clients) {
            size_t cap = a->cap_clients ? a->cap_clients * 2 : 16;
            client_count *grown = realloc(a->clients, cap * sizeof *grown);
            if (!grown) {
                pthread_mutex_unlock(&a->lock);
                problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
                return -1;
            }
            a->clients = grown;
            a->cap_clients = cap;
        }
        c = &a->clients[a->n_clients++];
        snprintf(c->client, sizeof c->client, "%s", t->client);
        c->count = 0;
    }
    if (rc == 0) {
        c->count++;
        t->counted = 1;
    }
    pthread_mutex_unlock(&a->lock);
    return rc;
}

static void watch_locked(srv_admit *a, srv_ticket *t)
{
    t->prev = NULL;
    t->next = a->watched;
    if (a->watched)
        a->watched->prev = t;
    a->watched = t;
    t->watched = 1;
}

static void unwatch_locked(srv_admit *a, srv_ticket *t)
{
    if (!t->watched)
        return;
    if (t->prev)
        t->prev->next = t->next;
    else
        a->watched = t->next;
    if (t->next)
        t->next->prev = t->prev;
    t->prev = t->next = NULL;
    t->watched = 0;
}

static int busy(srv_admit *a, srv_problem *pb, const char *why)
{
    problem_set(pb, PB_BUSY, "", "%s (%d slots, queue of %d)", why, a->n_slots,
                a->queue_depth);
    return -1;
}

/* Realtime now + seconds (seconds <= a few slices), for sem_timedwait. */
static void slice_deadline(struct timespec *ts, double seconds)
{
    clock_gettime(CLOCK_REALTIME, ts);
    long ns = ts->tv_nsec + (long)(seconds * 1e9);
    ts->tv_sec += ns / 1000000000L;
    ts->tv_nsec = ns % 1000000000L;
}

/* One render waiting for a slot: the queue is FIFO and only its head waits
 * on the semaphore, so a client that just finished cannot barge ahead of
 * the renders that were already waiting. */
typedef struct waiter {
    struct waiter *next;
} waiter;

static void unqueue_locked(srv_admit *a, waiter *me)
{
    waiter **pp = &a->wait_head;
    while (*pp && *pp != me)
        pp = &(*pp)->next;
    if (*pp)
        *pp = me->next;
    a->wait_tail = NULL;
    for (waiter *w = a->wait_head; w; w = w->next)
        a->wait_tail = w;
    a->queued--;
    pthread_cond_broadcast(&a->turn); /* the next one may be head now */
}

/* Waits in the queue (lock held, released while blocked); 1 if it got a slot. */
static int wait_in_queue(srv_admit *a, srv_ticket *t, double until)
{
    waiter me = {NULL};
    if (a->wait_tail)
        a->wait_tail->next = &me;
    else
        a->wait_head = &me;
    a->wait_tail = &me;
    a->queued++;
    watch_locked(a, t); /* a queued client that hangs up is dropped too */
    int got = 0;
    while (!got && !t->cancel && srv_now() < until) {
        double left = until - srv_now(), slice = WAIT_SLICE_MS / 1000.0;
        struct timespec ts;
        slice_deadline(&ts, left < 0 ? 0 : left < slice ? left : slice);
        if (a->wait_head != &me) {
            pthread_cond_timedwait(&a->turn, &a->lock, &ts);
            continue;
        }
        pthread_mutex_unlock(&a->lock);
        got = sem_timedwait(&a->slots, &ts) == 0;
        pthread_mutex_lock(&a->lock);
    }
    unqueue_locked(a, &me);
    unwatch_locked(a, t);
    if (got && t->cancel) { /* too late: give it back */
        sem_post(&a->slots);
        got = 0;
    }
    return got;
}

int admit_slot(srv_admit *a, srv_ticket *t, srv_admit_mode mode, srv_problem *pb)
{
    pthread_mutex_lock(&a->lock);
    if (a->draining) {
        pthread_mutex_unlock(&a->lock);
        problem_set(pb, PB_DRAINING, "", "the server is shutting down");
        return -1;
    }
    int got = !a->wait_head && sem_trywait(&a->slots) == 0;
    if (!got && mode == ADMIT_QUEUE && (a->queued >= a->queue_depth || a->queue_wait <= 0)) {
        pthread_mutex_unlock(&a->lock);
        return busy(a, pb, "no render slot is free and the queue is full");
    }
    if (!got && !wait_in_queue(a, t, srv_now() + (mode == ADMIT_QUEUE ? a->queue_wait : 1e18))) {
        int cancelled = t->cancel;
        pthread_mutex_unlock(&a->lock);
        if (cancelled)
            return problem_set(pb, PB_CANCELLED, "", "cancelled while waiting for a slot");
        return busy(a, pb, "no render slot became free in time");
    }
    t->has_slot = 1;
    t->deadline = srv_now() + t->run_seconds;
    a->running++;
    watch_locked(a, t);
    pthread_mutex_unlock(&a->lock);
    return 0;
}

void admit_leave(srv_admit *a, srv_ticket *t)
{
    pthread_mutex_lock(&a->lock);
    unwatch_locked(a, t);
    if (t->has_slot) {
        t->has_slot = 0;
        a->running--;
        sem_post(&a->slots);
    }
    if (t->counted) {
        client_count *c = client_find(a, t->client);
        if (c && --c->count == 0)
            *c = a->clients[--a->n_clients];
        t->counted = 0;
    }
    pthread_mutex_unlock(&a->lock);
}

void admit_cancel(srv_admit *a, srv_ticket *t, srv_cancel_reason why)
{
    pthread_mutex_lock(&a->lock);
    cancel_locked(t, why);
    pthread_mutex_unlock(&a->lock);
}

void admit_cancel_all(srv_admit *a, srv_cancel_reason why)
{
    pthread_mutex_lock(&a->lock);
    for (srv_ticket *t = a->watched; t; t = t->next)
        cancel_locked(t, why);
    pthread_mutex_unlock(&a->lock);
}

void admit_set_draining(srv_admit *a)
{
    pthread_mutex_lock(&a->lock);
    a->draining = 1;
    pthread_mutex_unlock(&a->lock);
}

void admit_usage(srv_admit *a, long *running, long *queued)
{
    pthread_mutex_lock(&a->lock);
    *running = a->running;
    *queued = a->queued;
    pthread_mutex_unlock(&a->lock);
}
