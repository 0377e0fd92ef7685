/* admit.c — the slot scheduler, per-client counts and the watchdog
 * (admit.h). One mutex guards the free-slot count, the two queues (renders
 * and traces first, then job pieces, each round robin across
 * clients), the per-client counts and the watched tickets; a waiter sleeps
 * on a condition until the scheduler grants it a slot. Must not: block while
 * holding the mutex (except on its conditions), grant a job piece while a
 * render waits, or touch a socket it was not given.
 */
#define _GNU_SOURCE
#include "admit.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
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
    unsigned long served; /* when this client's last request or piece got a slot (the scheduler's clock) */
} client_count;

/* One request or job piece waiting for a slot. */
typedef struct waiter {
    struct waiter *next;
    srv_ticket *t;
    int granted;
} waiter;

struct srv_admit {
    int n_slots, free_slots, queue_depth, per_client;
    double queue_wait;
    pthread_mutex_t lock;
    pthread_cond_t wake; /* the watchdog sleeps on it */
    pthread_cond_t turn; /* waiters sleep on it; broadcast when a slot is granted or a ticket cancelled */
    int running, queued, queued_pieces, draining, stopping;
    unsigned long clock; /* counts granted slots, for round robin */
    client_count *clients;
    size_t n_clients, cap_clients;
    srv_ticket *watched; /* tickets queued or holding a slot */
    waiter *fg_head, *fg_tail; /* renders and traces, oldest first */
    waiter *bg;                /* job pieces */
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

static void wake_waiters(srv_admit *a) { pthread_cond_broadcast(&a->turn); }

static void *watchdog_main(void *arg)
{
    srv_admit *a = arg;
    pthread_mutex_lock(&a->lock);
    while (!a->stopping) {
        double now = srv_now();
        for (srv_ticket *t = a->watched; t; t = t->next) {
            if (t->cancel)
                continue;
            if (t->deadline > 0 && now > t->deadline) /* since it first ran: job pieces between slots too */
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
    a->n_slots = a->free_slots = slots;
    a->queue_depth = queue_depth;
    a->queue_wait = queue_wait;
    a->per_client = per_client;
    pthread_mutex_init(&a->lock, NULL);
    pthread_cond_init(&a->wake, NULL);
    pthread_cond_init(&a->turn, NULL);
    if (pthread_create(&a->watchdog, NULL, watchdog_main, a) != 0) {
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
    if (t->watched)
        return;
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
    return problem_set(pb, PB_BUSY, "", "%s (%d slots, queue of %d)", why, a->n_slots, a->queue_depth);
}

/* Realtime now + seconds, for pthread_cond_timedwait. */
static void slice_deadline(struct timespec *ts, double seconds)
{
    clock_gettime(CLOCK_REALTIME, ts);
    long ns = ts->tv_nsec + (long)(seconds * 1e9);
    ts->tv_sec += ns / 1000000000L;
    ts->tv_nsec = ns % 1000000000L;
}

static void unlink_waiter(waiter **head, waiter **tail, waiter *w)
{
    waiter *prev = NULL;
    for (waiter *x = *head; x; prev = x, x = x->next)
        if (x == w) {
            if (prev)
                prev->next = w->next;
            else
                *head = w->next;
            if (tail && *tail == w)
                *tail = prev;
            return;
        }
}

/* The waiter of list to run next: the one whose client was served longest
 * ago (a client's several requests or jobs share its turns), first come
 * among equals; cancelled ones are skipped. Renders and traces go round
 * robin across clients this way, and so do job pieces, so one client's
 * queue cannot hold another's back. */
static waiter *least_recently_served(srv_admit *a, waiter *list)
{
    waiter *best = NULL;
    unsigned long best_served = 0;
    for (waiter *w = list; w; w = w->next) {
        if (w->t->cancel)
            continue;
        client_count *c = client_find(a, w->t->client);
        unsigned long served = c ? c->served : 0;
        if (!best || served < best_served) {
            best = w;
            best_served = served;
        }
    }
    return best;
}

/* Hands free slots out: renders and traces first, round robin across
 * clients; job pieces only when none waits, round robin across clients. */
static void grant_locked(srv_admit *a)
{
    while (a->free_slots > 0) {
        waiter *w = least_recently_served(a, a->fg_head);
        if (w) {
            unlink_waiter(&a->fg_head, &a->fg_tail, w);
        } else if ((w = least_recently_served(a, a->bg)) != NULL) {
            unlink_waiter(&a->bg, NULL, w);
        } else {
            return;
        }
        client_count *c = client_find(a, w->t->client);
        if (c)
            c->served = ++a->clock;
        w->granted = 1;
        a->free_slots--;
        wake_waiters(a);
    }
}

/* Waits (lock held, released while asleep) until w is granted, its ticket
 * cancelled or until passes; 1 if granted. Leaves w off every queue. */
static int wait_for_grant(srv_admit *a, waiter *w, int piece, double until)
{
    while (!w->granted && !w->t->cancel && srv_now() < until) {
        double left = until - srv_now(), slice = WAIT_SLICE_MS / 1000.0;
        struct timespec ts;
        slice_deadline(&ts, left < slice ? left : slice);
        pthread_cond_timedwait(&a->turn, &a->lock, &ts);
    }
    if (!w->granted) {
        if (piece)
            unlink_waiter(&a->bg, NULL, w);
        else
            unlink_waiter(&a->fg_head, &a->fg_tail, w);
    } else if (w->t->cancel) { /* granted as it was cancelled: give it back */
        w->granted = 0;
        a->free_slots++;
        grant_locked(a);
    }
    return w->granted;
}

int admit_slot(srv_admit *a, srv_ticket *t, srv_admit_mode mode, srv_problem *pb)
{
    pthread_mutex_lock(&a->lock);
    if (a->draining) {
        pthread_mutex_unlock(&a->lock);
        return problem_set(pb, PB_DRAINING, "", "the server is shutting down");
    }
    const int piece = mode == ADMIT_PIECE;
    if (!piece && (a->free_slots == 0 || a->fg_head) && (a->queued >= a->queue_depth || a->queue_wait <= 0)) {
        pthread_mutex_unlock(&a->lock);
        return busy(a, pb, "no render slot is free and the queue is full");
    }
    waiter me = {.t = t};
    if (piece) {
        me.next = a->bg;
        a->bg = &me;
        a->queued_pieces++;
    } else {
        if (a->fg_tail)
            a->fg_tail->next = &me;
        else
            a->fg_head = &me;
        a->fg_tail = &me;
        a->queued++;
    }
    watch_locked(a, t); /* a queued client that hangs up is dropped too */
    grant_locked(a);
    int got = wait_for_grant(a, &me, piece, piece ? INFINITY : srv_now() + a->queue_wait);
    if (piece)
        a->queued_pieces--;
    else
        a->queued--;
    wake_waiters(a);
    if (!got) {
        unwatch_locked(a, t);
        int cancelled = t->cancel;
        pthread_mutex_unlock(&a->lock);
        if (cancelled) /* the caller answers by the ticket's reason */
            return problem_set(pb, PB_DRAINING, "", "cancelled while waiting for a slot");
        return busy(a, pb, "no render slot became free in time");
    }
    t->has_slot = 1;
    if (t->deadline == 0)
        t->deadline = srv_now() + t->run_seconds; /* from its first slot: a job's pieces share it */
    a->running++;
    pthread_mutex_unlock(&a->lock);
    return 0;
}

void admit_release_slot(srv_admit *a, srv_ticket *t)
{
    pthread_mutex_lock(&a->lock);
    if (t->has_slot) {
        t->has_slot = 0;
        a->running--;
        a->free_slots++;
        grant_locked(a);
    }
    pthread_mutex_unlock(&a->lock);
}

void admit_keep_place(srv_admit *a, srv_ticket *t)
{
    pthread_mutex_lock(&a->lock);
    unwatch_locked(a, t);
    pthread_mutex_unlock(&a->lock);
    admit_release_slot(a, t);
}

void admit_leave(srv_admit *a, srv_ticket *t)
{
    pthread_mutex_lock(&a->lock);
    unwatch_locked(a, t);
    if (t->has_slot) {
        t->has_slot = 0;
        a->running--;
        a->free_slots++;
        grant_locked(a);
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
    wake_waiters(a);
    pthread_mutex_unlock(&a->lock);
}

void admit_cancel_all(srv_admit *a, srv_cancel_reason why)
{
    pthread_mutex_lock(&a->lock);
    for (srv_ticket *t = a->watched; t; t = t->next)
        cancel_locked(t, why);
    wake_waiters(a);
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
    *queued = a->queued + a->queued_pieces;
    pthread_mutex_unlock(&a->lock);
}
