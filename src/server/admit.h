/* admit.h — admission for CPU-heavy work: render slots handed out by a
 * scheduler (renders and traces first, from a short bounded queue; job
 * pieces after them, round robin across clients, so a long job yields the
 * slot between pieces and cannot starve the interactive requests), a
 * per-client (IP) cap, and a watchdog thread that raises a ticket's cancel
 * flag when its deadline passes or its client hangs up (the socket polled
 * with MSG_PEEK). Knows nothing of HTTP beyond a socket descriptor;
 * refusals are problems (429, 503).
 */
#ifndef SR_SERVER_ADMIT_H
#define SR_SERVER_ADMIT_H

#include "problem.h"

typedef enum {
    CANCEL_NONE = 0,
    CANCEL_DEADLINE,    /* ran past its deadline */
    CANCEL_CLIENT_GONE, /* the client closed its connection */
    CANCEL_SHUTDOWN,    /* the daemon is stopping */
    CANCEL_USER         /* DELETE /v1/jobs/{id} */
} srv_cancel_reason;

/* One piece of work being admitted; lives on the caller's stack or in a job. */
typedef struct srv_ticket {
    volatile int cancel; /* sr_render_control.cancel points here */
    volatile int reason; /* srv_cancel_reason, set before cancel */
    int fd;              /* client socket watched for hang-up, or -1 */
    double deadline;     /* monotonic seconds; set when it first gets a slot (0: not yet) */
    double run_seconds;  /* how long it may run once it has a slot */
    char client[64];     /* client address, "" for none */
    int counted;         /* holds one of its client's places */
    int has_slot;
    int watched;         /* in the watchdog's list */
    struct srv_ticket *prev, *next;
} srv_ticket;

typedef enum {
    ADMIT_QUEUE, /* a render or trace: no free slot, wait in the bounded queue up to queue_wait, else 503 */
    ADMIT_PIECE  /* a piece of a job: wait, behind every render and trace, until a slot is granted or the
                    ticket is cancelled */
} srv_admit_mode;

typedef struct srv_admit srv_admit;

/* Starts the watchdog. NULL on failure. */
srv_admit *admit_new(int slots, int queue_depth, double queue_wait, int per_client);
void admit_free(srv_admit *a); /* stops the watchdog; NULL is a no-op */

void ticket_init(srv_ticket *t, const char *client, int fd, double run_seconds);

/* Takes one of the client's places: 0, or -1 with a 429 problem. */
int admit_client(srv_admit *a, srv_ticket *t, srv_problem *pb);
/* Takes a slot: 0, or -1 with a 503 problem (busy, draining) or, for a
 * cancelled ticket, a problem the caller replaces by the ticket's reason. */
int admit_slot(srv_admit *a, srv_ticket *t, srv_admit_mode mode, srv_problem *pb);
/* Gives the slot back and keeps the rest (client place, watch, deadline):
 * between a job's pieces. */
void admit_release_slot(srv_admit *a, srv_ticket *t);
/* Gives back the slot and the watch and keeps the client's place: the work
 * is done but its reply still takes memory until it is sent (a trace's;
 * admit_leave then), so one client's unread replies count against
 * --renders-per-client like its work in progress. */
void admit_keep_place(srv_admit *a, srv_ticket *t);
/* Gives back whatever the ticket holds (slot, client place, watch). */
void admit_leave(srv_admit *a, srv_ticket *t);

void admit_cancel(srv_admit *a, srv_ticket *t, srv_cancel_reason why);
void admit_cancel_all(srv_admit *a, srv_cancel_reason why);
void admit_set_draining(srv_admit *a);
void admit_usage(srv_admit *a, long *running, long *queued);

#endif
