/* gate.h — the daemon's front door: owns the listening socket and one
 * thread that accepts, holds each new connection in a poll set (no thread
 * of its own) while it peeks at the request head until the blank line,
 * and then either refuses it itself (a problem+json 400, 414, 431 or 505,
 * a 429 past --connections-per-ip, a 503 past --max-heads or
 * --max-connections; or a close
 * when the head is not whole within --head-timeout) or hands the socket to
 * the HTTP daemon, which reads the same bytes again. It counts connections
 * per client address for their whole life (the HTTP daemon reports when it
 * takes one and when it closes it) and knows the trusted proxies.
 * Must not: include microhttpd.h, read (consume) a byte of a request it
 * hands over, or block its thread on one client.
 */
#ifndef SR_SERVER_GATE_H
#define SR_SERVER_GATE_H

#include <stddef.h>
#include <sys/socket.h>

#include "head.h"
#include "metrics.h"

typedef struct srv_gate srv_gate;

/* Takes the socket of a connection whose head passed: 0, or -1 if it was
 * refused (the callee has closed it then). Runs on the gate's thread. */
typedef int (*srv_gate_hand_over)(void *ctx, int fd, const struct sockaddr *sa, socklen_t len);

typedef struct {
    const char *bind;     /* IPv4 or IPv6 address */
    long port;            /* 0: any free port */
    long max_connections; /* connections the HTTP daemon serves at once (a thread each) */
    long max_heads;       /* connections whose head is arriving, or that were refused and linger */
    long per_client;      /* open connections per untrusted client address; 0: no cap */
    double head_timeout;  /* seconds from accept to the blank line */
    double idle_timeout;  /* seconds without a new byte while the head is read */
    size_t head_budget;   /* srv_head_parse's budget */
    const char *trusted;  /* --trusted-proxy text */
    int access_log;       /* one line per refusal on stderr */
    srv_metrics *metrics; /* refusals are counted here; may be NULL */
} srv_gate_config;

/* Binds and listens (nothing is accepted until gate_start). NULL with a
 * sentence in why (a bad address or CIDR list, a port in use). */
srv_gate *gate_open(const srv_gate_config *cfg, char *why, size_t cap);
/* The port it listens on, and whether the address is IPv6. */
unsigned gate_port(const srv_gate *g);
int gate_ipv6(const srv_gate *g);

/* Starts the accept thread; heads that pass go to hand_over(ctx, ...). 0 or -1. */
int gate_start(srv_gate *g, srv_gate_hand_over hand_over, void *ctx);
/* Stops accepting: new connections are refused at once (the socket stops
 * listening) and connections whose head is not whole yet are closed. The
 * thread ends; what was handed over is the HTTP daemon's to finish. */
void gate_quiesce(srv_gate *g);
/* After the HTTP daemon has stopped. NULL is a no-op. */
void gate_close(srv_gate *g);

/* The HTTP daemon reports each connection it takes and each it closes
 * (any thread), so a client's count covers the whole connection. */
void gate_connection_opened(srv_gate *g, const struct sockaddr *sa);
void gate_connection_closed(srv_gate *g, const struct sockaddr *sa);

/* 1 if the peer is a --trusted-proxy. */
int gate_trusts(const srv_gate *g, const struct sockaddr *sa);
/* The client of a request from peer sa: the peer's address, or, from a
 * trusted proxy, the one its X-Forwarded-For value names (srv_forwarded_client;
 * forwarded may be NULL). */
void gate_client(const srv_gate *g, const struct sockaddr *sa, const char *forwarded, char *out, size_t cap);

#endif
