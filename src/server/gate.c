/* gate.c — the front door of gate.h: the listening socket, one thread with
 * a poll set of connections whose head is still arriving, the per-client
 * counts, and the refusals it answers itself. A head is peeked (MSG_PEEK),
 * never read, so the HTTP daemon gets the connection with every byte still
 * in the kernel; SO_RCVLOWAT keeps poll quiet until more than was seen has
 * arrived, so a trickling client costs a wake-up per piece, not a spin.
 * Must not: include microhttpd.h, consume a byte of a connection it hands
 * over, or wait on one client (every socket is non-blocking).
 */
#define _GNU_SOURCE
#include "gate.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include "problem.h"
#include "util.h"

#define ACCEPTS_PER_WAKE 64
#define LINGER_SECONDS 2.0       /* a refused client may read its answer and close first */
#define PIECES_BEFORE_PAUSE 4    /* a head in more pieces than this is peeked ... */
#define PAUSE_SECONDS 0.01       /* ... at most once per pause (each peek copies it all) */
#define ACCEPT_PAUSE_SECONDS 0.1 /* out of descriptors: stop accepting this long */
#define MAX_WAIT_MS 1000
#define NO_SLOT SIZE_MAX

typedef enum { SLOT_FREE, SLOT_HEAD, SLOT_LINGER } slot_state;

/* One connection the gate holds: its head is arriving, or it was refused
 * and is lingering so the client can read the answer. */
typedef struct {
    int fd;
    slot_state state;
    struct sockaddr_storage sa;
    socklen_t sa_len;
    int counted;     /* holds one of its client's places */
    int lowat;       /* SO_RCVLOWAT was raised */
    double opened;   /* accepted, monotonic seconds */
    double deadline; /* head: min(opened + head timeout, last byte + idle timeout); linger: its end */
    double resume;   /* not peeked again before this */
    size_t seen;     /* bytes peeked so far */
    unsigned pieces; /* peeks that found the head unfinished */
} slot;

typedef struct {
    int family;
    unsigned char addr[16];
    long count;
} client_count;

struct srv_gate {
    srv_gate_config cfg;
    char bind[64];
    srv_cidrs trusted;
    int listen_fd, ipv6;
    unsigned port;
    int wake[2]; /* gate_quiesce writes a byte */
    srv_gate_hand_over hand_over;
    void *ctx;
    pthread_t thread;
    int running;
    /* The HTTP daemon's threads report through these: the lock guards them. */
    pthread_mutex_t lock;
    client_count *clients;
    size_t n_clients, cap_clients;
    long in_daemon; /* connections the HTTP daemon holds */
    long handing;   /* handed over, not yet reported taken */
    /* The gate's thread only. */
    slot *slots;
    size_t n_slots, used, high; /* slots in use are below high */
    size_t *free_slots;         /* a stack of the free ones */
    size_t n_free;
    struct pollfd *pfd;
    size_t *pfd_slot;
    char *peek; /* head_budget + 1 bytes */
    double accept_paused_until;
};

/* ------------------------------------------------------ per-client counts */

/* Lock held. The client's entry; with create, a new one (count 0) if it has none. */
static client_count *find_client(srv_gate *g, const struct sockaddr *sa, int create)
{
    int family;
    unsigned char addr[16];
    if (srv_address_of(sa, &family, addr) != 0)
        return NULL;
    size_t n = family == AF_INET ? 4 : 16;
    for (size_t i = 0; i < g->n_clients; i++)
        if (g->clients[i].family == family && memcmp(g->clients[i].addr, addr, n) == 0)
            return &g->clients[i];
    if (!create)
        return NULL;
    if (g->n_clients == g->cap_clients) {
        size_t cap = g->cap_clients ? g->cap_clients * 2 : 64;
        client_count *grown = realloc(g->clients, cap * sizeof *grown);
        if (!grown)
            return NULL;
        g->clients = grown;
        g->cap_clients = cap;
    }
    client_count *c = &g->clients[g->n_clients++];
    memset(c, 0, sizeof *c);
    c->family = family;
    memcpy(c->addr, addr, n);
    return c;
}

/* Lock held. Takes a place unless the client has cap (cap <= 0: no cap): 0, or -1. */
static int take_place(srv_gate *g, const struct sockaddr *sa, long cap)
{
    client_count *c = find_client(g, sa, 1);
    if (!c) /* out of memory: refuse only where a cap applies */
        return cap > 0 ? -1 : 0;
    if (cap > 0 && c->count >= cap)
        return -1;
    c->count++;
    return 0;
}

static void give_place(srv_gate *g, const struct sockaddr *sa)
{
    client_count *c = find_client(g, sa, 0);
    if (c && --c->count <= 0)
        *c = g->clients[--g->n_clients];
}

/* A connection keeps its client's place from accept to close: the gate hands
 * it over with its place, and the HTTP daemon gives it back when it closes
 * the connection. (Should libmicrohttpd close a handed-over socket without
 * reporting it, out of memory for its pool, that place stays taken.) */
void gate_connection_opened(srv_gate *g, const struct sockaddr *sa)
{
    (void)sa;
    pthread_mutex_lock(&g->lock);
    if (g->handing > 0)
        g->handing--;
    g->in_daemon++;
    pthread_mutex_unlock(&g->lock);
}

void gate_connection_closed(srv_gate *g, const struct sockaddr *sa)
{
    int trusted = gate_trusts(g, sa);
    pthread_mutex_lock(&g->lock);
    g->in_daemon--;
    if (!trusted)
        give_place(g, sa);
    pthread_mutex_unlock(&g->lock);
}

int gate_trusts(const srv_gate *g, const struct sockaddr *sa)
{
    return srv_cidrs_match_sa(&g->trusted, sa);
}

void gate_client(const srv_gate *g, const struct sockaddr *sa, const char *forwarded, char *out, size_t cap)
{
    srv_address_text(sa, out, cap);
    if (forwarded && gate_trusts(g, sa))
        srv_forwarded_client(forwarded, &g->trusted, out, cap);
}

/* ------------------------------------------------------------- answers */

/* One problem+json reply with Connection: close, best effort (a few
 * hundred bytes into an empty send buffer: it fits). */
static size_t send_problem(int fd, const srv_problem *pb, int head_only)
{
    char *body = problem_json(pb, NULL);
    size_t body_len = body ? strlen(body) : 0;
    char date[64], retry[32] = "", head[640];
    struct tm tm;
    time_t now = time(NULL);
    strftime(date, sizeof date, "%a, %d %b %Y %H:%M:%S GMT", gmtime_r(&now, &tm));
    if (pb->retry_after > 0)
        snprintf(retry, sizeof retry, "Retry-After: %d\r\n", pb->retry_after);
    int n = snprintf(
        head, sizeof head,
        "HTTP/1.1 %d %s\r\nDate: %s\r\nConnection: close\r\n"
        "Content-Type: application/problem+json\r\nContent-Length: %zu\r\nCache-Control: no-store\r\n"
        "X-Content-Type-Options: nosniff\r\nAccess-Control-Allow-Origin: *\r\n%s\r\n",
        pb->status, pb->title, date, body_len, retry);
    struct iovec iov[2] = {{head, (size_t)n < sizeof head ? (size_t)n : sizeof head - 1},
                           {body, head_only ? 0 : body_len}};
    struct msghdr msg = {.msg_iov = iov, .msg_iovlen = body ? 2 : 1};
    ssize_t sent = sendmsg(fd, &msg, MSG_NOSIGNAL | MSG_DONTWAIT);
    free(body);
    return sent > 0 ? (size_t)sent : 0;
}

/* A log line in the access log's shape ("client method path status bytes B
 * ms"), every field escaped, then what the gate did. */
static void log_line(const srv_gate *g, const struct sockaddr *sa, const char *method, const char *target,
                     size_t target_len, const char *outcome, double ms, const char *note)
{
    if (!g->cfg.access_log)
        return;
    char client[64], who[260], m[4 * SRV_METHOD_MAX + 4], t[4 * 200 + 4];
    srv_address_text(sa, client, sizeof client);
    srv_log_escape(client, strlen(client), who, sizeof who);
    srv_log_escape(method, strlen(method), m, sizeof m);
    srv_log_escape(target, target_len < 200 ? target_len : 200, t, sizeof t);
    fprintf(stderr, "symray: %s %s %s %s %.1f ms (%s)\n", who[0] ? who : "-", m[0] ? m : "-", t[0] ? t : "-",
            outcome, ms, note);
}

static void count(const srv_gate *g, srv_reject why)
{
    if (g->cfg.metrics)
        metrics_reject(g->cfg.metrics, why);
}

/* Refused at accept: there is no place to hold it while it reads. */
static void refuse_at_once(srv_gate *g, int fd, const struct sockaddr *sa, const srv_problem *pb)
{
    char sink[4096];
    for (int k = 0; k < 16 && recv(fd, sink, sizeof sink, MSG_DONTWAIT) > 0; k++) {
    } /* what already came, so close() does not reset the answer away */
    size_t sent = send_problem(fd, pb, 0);
    char outcome[64], note[96];
    snprintf(outcome, sizeof outcome, "%d %zu B", pb->status, sent);
    snprintf(note, sizeof note, "gate: %s %s", pb->slug, pb->limit ? pb->limit : "");
    log_line(g, sa, "", "", 0, outcome, 0.0, note);
    shutdown(fd, SHUT_WR);
    close(fd);
}

/* ---------------------------------------------------------------- slots */

static void set_lowat(slot *s, int bytes)
{
    if (setsockopt(s->fd, SOL_SOCKET, SO_RCVLOWAT, &bytes, sizeof bytes) == 0)
        s->lowat = bytes > 1;
}

static void release(srv_gate *g, slot *s)
{
    if (s->counted) {
        pthread_mutex_lock(&g->lock);
        give_place(g, (const struct sockaddr *)&s->sa);
        pthread_mutex_unlock(&g->lock);
        s->counted = 0;
    }
    s->state = SLOT_FREE;
    s->fd = -1;
    g->used--;
    g->free_slots[g->n_free++] = (size_t)(s - g->slots);
    while (g->high > 0 && g->slots[g->high - 1].state == SLOT_FREE)
        g->high--;
}

static void drop(srv_gate *g, slot *s)
{
    close(s->fd);
    release(g, s);
}

/* An answer of the gate's own, then a lingering close (the client reads it). */
static void refuse(srv_gate *g, slot *s, const srv_problem *pb, const srv_head *h, double now)
{
    size_t sent = send_problem(s->fd, pb, strcmp(h->method, "HEAD") == 0);
    char outcome[64], note[128];
    snprintf(outcome, sizeof outcome, "%d %zu B", pb->status, sent);
    snprintf(note, sizeof note, "gate: %s %s", pb->slug, pb->field);
    log_line(g, (const struct sockaddr *)&s->sa, h->method, g->peek + h->target_at, h->target_len, outcome,
             (now - s->opened) * 1e3, note);
    count(g, pb->status == 429 || pb->status == 503 ? REJECT_CONNECTIONS : REJECT_MALFORMED);
    shutdown(s->fd, SHUT_WR);
    if (s->lowat)
        set_lowat(s, 1);
    s->state = SLOT_LINGER;
    s->deadline = now + LINGER_SECONDS;
}

/* A whole head: to the HTTP daemon, unless it serves --max-connections already. */
static void pass_on(srv_gate *g, slot *s, const srv_head *h, double now)
{
    pthread_mutex_lock(&g->lock);
    int full = g->in_daemon + g->handing >= g->cfg.max_connections;
    if (!full)
        g->handing++;
    pthread_mutex_unlock(&g->lock);
    if (full) {
        srv_problem pb;
        problem_limit(&pb, PB_BUSY, "", "max-connections", (double)g->cfg.max_connections,
                      "this server is serving %ld connections already (--max-connections)",
                      g->cfg.max_connections);
        refuse(g, s, &pb, h, now);
        return;
    }
    if (s->lowat)
        set_lowat(s, 1);
    int fd = s->fd, counted = s->counted;
    struct sockaddr_storage sa = s->sa;
    socklen_t len = s->sa_len;
    s->counted = 0; /* the place goes with the connection: gate_connection_closed gives it back */
    release(g, s);
    if (g->hand_over(g->ctx, fd, (const struct sockaddr *)&sa, len) != 0) {
        pthread_mutex_lock(&g->lock);
        g->handing--;
        if (counted)
            give_place(g, (const struct sockaddr *)&sa);
        pthread_mutex_unlock(&g->lock);
    }
}

/* The head of s so far: hand it over, refuse it, or wait for more. */
static void read_head(srv_gate *g, slot *s, short revents, double now)
{
    ssize_t n = recv(s->fd, g->peek, g->cfg.head_budget + 1, MSG_PEEK | MSG_DONTWAIT);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
        if (revents & (POLLHUP | POLLERR))
            drop(g, s);
        return;
    }
    if (n <= 0) { /* closed (or reset) before a request */
        drop(g, s);
        return;
    }
    srv_head h;
    srv_problem pb;
    srv_head_verdict v = srv_head_parse(g->peek, (size_t)n, g->cfg.head_budget, &h, &pb);
    if (v == SRV_HEAD_OK) {
        pass_on(g, s, &h, now);
        return;
    }
    if (v == SRV_HEAD_BAD) {
        refuse(g, s, &pb, &h, now);
        return;
    }
    if (revents & (POLLRDHUP | POLLHUP | POLLERR)) { /* closed or half-closed mid-head: no more can come */
        drop(g, s);
        return;
    }
    if ((size_t)n == s->seen && revents && s->lowat) {
        /* poll said readable with nothing new past the low-water mark: the
         * kernel buffers no more of this head before it is read (a smaller
         * window than the budget) */
        problem_set(&pb, h.line_length ? PB_HEADERS_TOO_LARGE : PB_URI_TOO_LONG,
                    h.line_length ? "header" : "request-target",
                    "the request head is larger than this server reads before routing (%zd bytes)", n);
        refuse(g, s, &pb, &h, now);
        return;
    }
    if ((size_t)n > s->seen) {
        s->seen = (size_t)n;
        double idle = now + g->cfg.idle_timeout, whole = s->opened + g->cfg.head_timeout;
        s->deadline = idle < whole ? idle : whole;
    }
    set_lowat(s, (int)n + 1);
    if (++s->pieces > PIECES_BEFORE_PAUSE || !s->lowat) /* without the mark, poll would not wait */
        s->resume = now + PAUSE_SECONDS;
}

static void linger(srv_gate *g, slot *s)
{
    char sink[4096];
    for (int k = 0; k < 16; k++) {
        ssize_t n = recv(s->fd, sink, sizeof sink, MSG_DONTWAIT);
        if (n > 0)
            continue;
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR))
            return;
        break; /* the client closed: done */
    }
    drop(g, s);
}

static void expire(srv_gate *g, slot *s, double now)
{
    if (s->state == SLOT_HEAD) {
        count(g, REJECT_HEAD_TIMEOUT);
        char note[160];
        snprintf(
            note, sizeof note,
            "gate: closed, no whole request head within --head-timeout %g s or a gap of --connection-timeout "
            "%g s; %zu bytes came",
            g->cfg.head_timeout, g->cfg.idle_timeout, s->seen);
        log_line(g, (const struct sockaddr *)&s->sa, "", "", 0, "-", (now - s->opened) * 1e3, note);
    }
    drop(g, s);
}

/* ---------------------------------------------------------------- accept */

static void take(srv_gate *g, int fd, const struct sockaddr_storage *sa, socklen_t len, double now)
{
    const struct sockaddr *peer = (const struct sockaddr *)sa;
    int trusted = gate_trusts(g, peer);
    srv_problem pb;
    int refused = 0;
    pthread_mutex_lock(&g->lock);
    if (g->n_free == 0)
        refused =
            problem_limit(&pb, PB_BUSY, "", "max-heads", (double)g->cfg.max_heads,
                          "this server is reading %ld request heads already (--max-heads)", g->cfg.max_heads);
    else if (!trusted && take_place(g, peer, g->cfg.per_client) != 0)
        refused =
            problem_limit(&pb, PB_TOO_MANY_REQUESTS, "", "connections-per-ip", (double)g->cfg.per_client,
                          "this client has %ld connections open (--connections-per-ip)", g->cfg.per_client);
    pthread_mutex_unlock(&g->lock);
    if (refused) {
        count(g, REJECT_CONNECTIONS);
        refuse_at_once(g, fd, peer, &pb);
        return;
    }
    size_t i = g->free_slots[--g->n_free];
    slot *s = &g->slots[i];
    if (i + 1 > g->high)
        g->high = i + 1;
    memset(s, 0, sizeof *s);
    s->fd = fd;
    s->state = SLOT_HEAD;
    s->sa = *sa;
    s->sa_len = len;
    s->counted = !trusted;
    s->opened = now;
    s->deadline = now + fmin(g->cfg.head_timeout, g->cfg.idle_timeout);
    g->used++;
    read_head(g, s, 0, now); /* most clients have sent it already */
}

static void accept_some(srv_gate *g, double now)
{
    for (int k = 0; k < ACCEPTS_PER_WAKE; k++) {
        struct sockaddr_storage sa;
        socklen_t len = sizeof sa;
        int fd = accept4(g->listen_fd, (struct sockaddr *)&sa, &len, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd >= 0) {
            take(g, fd, &sa, len, now);
            continue;
        }
        if (errno == EINTR || errno == ECONNABORTED || errno == EPROTO)
            continue;
        if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
            fprintf(stderr, "symray: cannot accept a connection: %s (pausing %g s)\n", strerror(errno),
                    ACCEPT_PAUSE_SECONDS);
            g->accept_paused_until = now + ACCEPT_PAUSE_SECONDS;
        }
        return;
    }
}

/* ------------------------------------------------------------ the thread */

static void *gate_main(void *arg)
{
    srv_gate *g = arg;
    for (;;) {
        double now = srv_now(), next = now + MAX_WAIT_MS / 1000.0;
        size_t n = 0;
        g->pfd[n] = (struct pollfd){.fd = g->wake[0], .events = POLLIN};
        g->pfd_slot[n++] = NO_SLOT;
        int listening = now >= g->accept_paused_until;
        if (listening) {
            g->pfd[n] = (struct pollfd){.fd = g->listen_fd, .events = POLLIN};
            g->pfd_slot[n++] = NO_SLOT;
        } else if (g->accept_paused_until < next) {
            next = g->accept_paused_until;
        }
        for (size_t i = 0; i < g->high; i++) {
            slot *s = &g->slots[i];
            if (s->state == SLOT_FREE)
                continue;
            next = fmin(next, s->deadline);
            if (s->state == SLOT_HEAD && s->resume > now) {
                next = fmin(next, s->resume);
                continue;
            }
            g->pfd[n] = (struct pollfd){.fd = s->fd, .events = POLLIN | POLLRDHUP};
            g->pfd_slot[n++] = i;
        }
        double wait = ceil((next - now) * 1e3);
        int r = poll(g->pfd, n, wait < 0 ? 0 : wait > MAX_WAIT_MS ? MAX_WAIT_MS : (int)wait);
        if (r < 0 && errno != EINTR) {
            fprintf(stderr, "symray: gate: poll: %s\n", strerror(errno));
            struct timespec pause = {0, 10000000L};
            nanosleep(&pause, NULL);
            continue;
        }
        if (r > 0 && g->pfd[0].revents)
            break; /* gate_quiesce */
        now = srv_now();
        for (size_t k = 1; r > 0 && k < n; k++) {
            if (!g->pfd[k].revents)
                continue;
            if (g->pfd_slot[k] == NO_SLOT) {
                accept_some(g, now);
                continue;
            }
            slot *s = &g->slots[g->pfd_slot[k]];
            if (s->state == SLOT_HEAD)
                read_head(g, s, g->pfd[k].revents, now);
            else if (s->state == SLOT_LINGER)
                linger(g, s);
        }
        for (size_t i = 0; i < g->high; i++)
            if (g->slots[i].state != SLOT_FREE && now >= g->slots[i].deadline)
                expire(g, &g->slots[i], now);
    }
    /* quiesced: stop listening (new connections are refused, not queued) and
     * let go of every head not yet whole */
    shutdown(g->listen_fd, SHUT_RDWR);
    close(g->listen_fd);
    g->listen_fd = -1;
    for (size_t i = 0; i < g->high; i++)
        if (g->slots[i].state != SLOT_FREE)
            drop(g, &g->slots[i]);
    return NULL;
}

/* ------------------------------------------------------------ lifecycle */

/* Room for every connection's descriptor (the soft limit is often 1024). */
static void raise_descriptor_limit(long connections)
{
    struct rlimit rl;
    rlim_t want = (rlim_t)connections + 256; /* and the data files, the pipes, the logs */
    if (getrlimit(RLIMIT_NOFILE, &rl) != 0 || rl.rlim_cur >= want)
        return;
    rl.rlim_cur = rl.rlim_max == RLIM_INFINITY || rl.rlim_max > want ? want : rl.rlim_max;
    if (setrlimit(RLIMIT_NOFILE, &rl) != 0 || rl.rlim_cur < want)
        fprintf(
            stderr,
            "symray: warning: %llu file descriptors (ulimit -n) for --max-connections + --max-heads = %ld "
            "connections; past them new connections wait\n",
            (unsigned long long)rl.rlim_cur, connections);
}

static int listen_on(srv_gate *g, char *why, size_t cap)
{
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    struct sockaddr_in *v4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *v6 = (struct sockaddr_in6 *)&ss;
    socklen_t len;
    if (inet_pton(AF_INET, g->bind, &v4->sin_addr) == 1) {
        v4->sin_family = AF_INET;
        v4->sin_port = htons((uint16_t)g->cfg.port);
        len = sizeof *v4;
    } else if (inet_pton(AF_INET6, g->bind, &v6->sin6_addr) == 1) {
        v6->sin6_family = AF_INET6;
        v6->sin6_port = htons((uint16_t)g->cfg.port);
        len = sizeof *v6;
        g->ipv6 = 1;
    } else {
        snprintf(why, cap, "--bind must be an IPv4 or IPv6 address (got \"%s\")", g->bind);
        return -1;
    }
    g->listen_fd = socket(ss.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    int one = 1;
    if (g->listen_fd < 0 || setsockopt(g->listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0 ||
        (g->ipv6 && setsockopt(g->listen_fd, IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one) != 0) ||
        bind(g->listen_fd, (struct sockaddr *)&ss, len) != 0 || listen(g->listen_fd, SOMAXCONN) != 0) {
        snprintf(why, cap, "cannot listen on %s port %ld: %s", g->bind, g->cfg.port, strerror(errno));
        return -1;
    }
    len = sizeof ss;
    if (getsockname(g->listen_fd, (struct sockaddr *)&ss, &len) == 0)
        g->port = ntohs(ss.ss_family == AF_INET ? v4->sin_port : v6->sin6_port);
    return 0;
}

srv_gate *gate_open(const srv_gate_config *cfg, char *why, size_t cap)
{
    srv_gate *g = calloc(1, sizeof *g);
    if (!g) {
        snprintf(why, cap, "out of memory");
        return NULL;
    }
    g->cfg = *cfg;
    g->listen_fd = g->wake[0] = g->wake[1] = -1;
    snprintf(g->bind, sizeof g->bind, "%s", cfg->bind);
    g->cfg.bind = g->bind;
    g->cfg.trusted = NULL;
    pthread_mutex_init(&g->lock, NULL);
    char cidr_why[160];
    if (srv_cidrs_parse(cfg->trusted ? cfg->trusted : "", &g->trusted, cidr_why, sizeof cidr_why) != 0) {
        snprintf(why, cap, "--trusted-proxy: %s", cidr_why);
        gate_close(g);
        return NULL;
    }
    g->n_slots = (size_t)cfg->max_heads;
    g->slots = calloc(g->n_slots, sizeof *g->slots);
    g->free_slots = calloc(g->n_slots, sizeof *g->free_slots);
    g->pfd = calloc(g->n_slots + 2, sizeof *g->pfd);
    g->pfd_slot = calloc(g->n_slots + 2, sizeof *g->pfd_slot);
    g->peek = malloc(cfg->head_budget + 1);
    if (!g->slots || !g->free_slots || !g->pfd || !g->pfd_slot || !g->peek ||
        pipe2(g->wake, O_CLOEXEC | O_NONBLOCK) != 0) {
        snprintf(why, cap, "out of memory starting the gate");
        gate_close(g);
        return NULL;
    }
    if (listen_on(g, why, cap) != 0) {
        gate_close(g);
        return NULL;
    }
    for (size_t i = g->n_slots; i > 0; i--)
        g->free_slots[g->n_free++] = i - 1;
    raise_descriptor_limit(cfg->max_connections + cfg->max_heads);
    return g;
}

unsigned gate_port(const srv_gate *g)
{
    return g->port;
}
int gate_ipv6(const srv_gate *g)
{
    return g->ipv6;
}

int gate_start(srv_gate *g, srv_gate_hand_over hand_over, void *ctx)
{
    g->hand_over = hand_over;
    g->ctx = ctx;
    if (pthread_create(&g->thread, NULL, gate_main, g) != 0)
        return -1;
    g->running = 1;
    return 0;
}

void gate_quiesce(srv_gate *g)
{
    if (!g || !g->running)
        return;
    if (write(g->wake[1], "q", 1) < 0)
        fprintf(stderr, "symray: gate: cannot wake the accept thread: %s\n", strerror(errno));
    pthread_join(g->thread, NULL);
    g->running = 0;
}

void gate_close(srv_gate *g)
{
    if (!g)
        return;
    gate_quiesce(g);
    if (g->listen_fd >= 0)
        close(g->listen_fd);
    for (int k = 0; k < 2; k++)
        if (g->wake[k] >= 0)
            close(g->wake[k]);
    pthread_mutex_destroy(&g->lock);
    free(g->clients);
    free(g->slots);
    free(g->free_slots);
    free(g->pfd);
    free(g->pfd_slot);
    free(g->peek);
    free(g);
}
