/* head.h — reading an HTTP/1.1 request head strictly, before anything acts
 * on it: the request line (a method token, an origin-, absolute- or
 * asterisk-form target of printable ASCII, HTTP/1.0 or HTTP/1.1, CRLF), the
 * header lines (token names, no folding, no control bytes), the framing (at
 * most one Content-Length of digits, Transfer-Encoding only "chunked" and
 * never with Content-Length) and one valid Host. Also the path an
 * absolute-form target names, the daemon's percent-decoding, and who the
 * client is when a trusted proxy forwards the request. Pure functions over
 * bytes: no sockets, no libmicrohttpd; refusals are problems (problem.h).
 */
#ifndef SR_SERVER_HEAD_H
#define SR_SERVER_HEAD_H

#include <stddef.h>
#include <sys/socket.h>

#include "problem.h"

typedef enum {
    SRV_HEAD_INCOMPLETE, /* valid so far; the blank line has not arrived */
    SRV_HEAD_OK,         /* a whole, valid head */
    SRV_HEAD_BAD         /* refused: the problem says why (400, 414, 431, 505) */
} srv_head_verdict;

/* What a header line costs against the budget beyond its own bytes: what
 * libmicrohttpd spends to index it (about 65 bytes, measured), with margin. */
#define SRV_HEAD_LINE_COST 80
#define SRV_METHOD_MAX 32

typedef struct {
    size_t length;                   /* bytes through the blank line (SRV_HEAD_OK) */
    size_t line_length;              /* bytes of the request line with its CRLF; 0 until it is complete */
    size_t fields;                   /* header lines so far */
    char method[SRV_METHOD_MAX + 1]; /* "" until the method is complete */
    size_t target_at, target_len;    /* the request target's bytes in the buffer */
    int minor;                       /* HTTP/1.minor: 0 or 1 */
    int absolute_form;               /* the target is http[s]://authority[/path][?query] */
    int has_host;
    long long content_length; /* -1: none */
    int chunked;              /* Transfer-Encoding: chunked */
} srv_head;

/* Reads buf[0, len) as the start of a request. The verdict depends only on
 * the bytes before the point where it is decided, so a longer buffer never
 * changes an answer already given (a prefix is INCOMPLETE or gets the same
 * refusal). budget bounds the head: its bytes plus SRV_HEAD_LINE_COST per
 * header line; past it, 414 while the request line is unfinished, else 431.
 * Never reads past len. On SRV_HEAD_BAD, pb is filled (field: "method",
 * "request-target", "HTTP-version", "header", or the header's name). */
srv_head_verdict srv_head_parse(const char *buf, size_t len, size_t budget, srv_head *h, srv_problem *pb);

/* The path to route for a decoded target: an absolute-form target
 * ("http://x/healthz?a=1", RFC 9112 3.2.2) gives the part from its first
 * '/' after the authority ("/" when there is none); any other target is
 * returned as it is. The result points into url, or is "/". */
const char *srv_target_path(const char *url);

/* Percent-decodes s in place as libmicrohttpd does, except that %00 stays
 * the three characters "%00" (a decoded NUL would cut a C string short;
 * kept literal, no name or path accepts it). Returns the new length. */
size_t srv_unescape_no_nul(char *s);

/* --------------------------------------------------------- trusted proxies */

#define SRV_CIDRS_MAX 16

typedef struct {
    int family; /* AF_INET or AF_INET6 */
    unsigned char addr[16];
    int bits;
} srv_cidr;

typedef struct {
    srv_cidr items[SRV_CIDRS_MAX];
    size_t n;
} srv_cidrs;

/* Parses "10.0.0.0/8,127.0.0.1,::1/128" (commas or blanks between; no
 * prefix length: the whole address). "" is the empty list. Returns 0, or
 * -1 with a sentence in why. */
int srv_cidrs_parse(const char *text, srv_cidrs *out, char *why, size_t cap);

/* 1 if the address (IPv4-mapped IPv6 counts as IPv4) is in the list. */
int srv_cidrs_match_sa(const srv_cidrs *list, const struct sockaddr *sa);
int srv_cidrs_match_text(const srv_cidrs *list, const char *address);

/* The client behind trusted proxies: walks an X-Forwarded-For value ("a, b,
 * c") from the right, past addresses in trusted, and stops at the first
 * one that is not (that is the client) or at one that is not an address
 * (then the last good one is). Returns 1 with the client, normalised, in
 * out; 0 (out untouched) when the value names no address. */
int srv_forwarded_client(const char *forwarded, const srv_cidrs *trusted, char *out, size_t cap);

/* The peer's address as bytes (family AF_INET or AF_INET6; IPv4-mapped IPv6
 * as IPv4): 0, or -1 for other families. */
int srv_address_of(const struct sockaddr *sa, int *family, unsigned char addr[16]);

/* The peer's address as text ("127.0.0.1", "::1"; IPv4-mapped IPv6 as
 * IPv4), "" for other families. */
void srv_address_text(const struct sockaddr *sa, char *out, size_t cap);

#endif
