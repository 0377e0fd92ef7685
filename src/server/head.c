/* head.c — the strict request-head reader of head.h (RFC 9112 sections 2-3,
 * 5 and 6), the absolute-form path, percent-decoding without NUL, and the
 * client behind a trusted proxy. One pass over the bytes, deciding at the
 * first byte that settles the answer. Must not: touch a socket, allocate,
 * or put a byte it was sent into a problem's text unless that byte is a
 * printable token character.
 */
#include "head.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ------------------------------------------------------------- the reader */

typedef struct {
    const char *buf;
    size_t len, budget, pos;
    srv_head *h;
    srv_problem *pb;
} reader;

#define OUT_OF_INPUT (-1)
#define OUT_OF_BUDGET (-2)

/* The byte at r->pos; OUT_OF_BUDGET where the budget ends (checked first,
 * so the answer does not depend on how much more was sent), OUT_OF_INPUT
 * where the input does. */
static int byte_at(const reader *r)
{
    size_t lines = r->h->fields * SRV_HEAD_LINE_COST;
    if (lines >= r->budget || r->pos >= r->budget - lines)
        return OUT_OF_BUDGET;
    if (r->pos >= r->len)
        return OUT_OF_INPUT;
    return (unsigned char)r->buf[r->pos];
}

static srv_head_verdict bad(reader *r, srv_problem_kind kind, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static srv_head_verdict bad(reader *r, srv_problem_kind kind, const char *field, const char *fmt, ...)
{
    char detail[sizeof r->pb->detail];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    problem_set(r->pb, kind, field, "%s", detail);
    return SRV_HEAD_BAD;
}

static srv_head_verdict ran_out(reader *r, int why)
{
    if (why == OUT_OF_INPUT)
        return SRV_HEAD_INCOMPLETE;
    if (r->h->line_length == 0)
        return bad(r, PB_URI_TOO_LONG, "request-target",
                   "the request line is longer than this server reads (%zu bytes; --connection-memory)",
                   r->budget);
    return bad(r, PB_HEADERS_TOO_LARGE, "header",
               "the request head is larger than this server reads (%zu bytes, each header line counting %d "
               "more; --connection-memory)",
               r->budget, SRV_HEAD_LINE_COST);
}

/* RFC 9110 5.6.2 */
static int is_tchar(int c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           (c != 0 && strchr("!#$%&'*+-.^_`|~", c) != NULL);
}

/* A host and port, as a Host value or an absolute target's authority
 * (reg-name, IPv4, [IPv6]): no userinfo and no percent-encoding, so
 * decoding cannot turn it into a path. */
static int is_host_char(int c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           (c != 0 && strchr("-._~!$&'()*+,;=:[]", c) != NULL);
}

static int host_ok(const char *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!is_host_char((unsigned char)s[i]))
            return 0;
    return 1;
}

static int starts_ci(const char *s, size_t n, const char *prefix)
{
    size_t k = strlen(prefix);
    return n >= k && strncasecmp(s, prefix, k) == 0;
}

static int equals_ci(const char *s, size_t n, const char *word)
{
    return strlen(word) == n && strncasecmp(s, word, n) == 0;
}

/* ---------------------------------------------------------- request line */

static srv_head_verdict bad_start(reader *r, int c)
{
    if (r->pos == 0 && c == 0x16)
        return bad(r, PB_MALFORMED_REQUEST, "method",
                   "this looks like a TLS handshake: this port speaks plain HTTP/1.1, not HTTPS");
    if (r->pos == 0)
        return bad(r, PB_MALFORMED_REQUEST, "method",
                   "a request starts with a method (a token such as GET); got byte 0x%02x", (unsigned)c);
    return bad(r, PB_MALFORMED_REQUEST, "method",
               "the method must be followed by one space; got byte 0x%02x at offset %zu", (unsigned)c,
               r->pos);
}

static srv_head_verdict check_target_form(reader *r)
{
    srv_head *h = r->h;
    const char *t = r->buf + h->target_at;
    size_t n = h->target_len;
    if (t[0] == '/')
        return SRV_HEAD_OK;
    if (n == 1 && t[0] == '*') {
        if (strcmp(h->method, "OPTIONS") != 0)
            return bad(r, PB_MALFORMED_REQUEST, "request-target", "the target * is for OPTIONS only");
        return SRV_HEAD_OK;
    }
    size_t skip = starts_ci(t, n, "http://") ? 7 : starts_ci(t, n, "https://") ? 8 : 0;
    if (skip == 0)
        return bad(r, PB_MALFORMED_REQUEST, "request-target",
                   "the target must be a path starting with '/', an absolute URL (http://host/path) or * "
                   "(OPTIONS only)");
    size_t end = skip;
    while (end < n && t[end] != '/' && t[end] != '?')
        end++;
    if (end == skip || !host_ok(t + skip, end - skip))
        return bad(r, PB_MALFORMED_REQUEST, "request-target",
                   "an absolute target's authority must be a host and optional port (no userinfo, no "
                   "percent-encoding)");
    h->absolute_form = 1;
    return SRV_HEAD_OK;
}

static srv_head_verdict request_line(reader *r)
{
    srv_head *h = r->h;
    int c;
    size_t n = 0;
    while ((c = byte_at(r)) >= 0 && is_tchar(c)) {
        if (++n > SRV_METHOD_MAX)
            return bad(r, PB_MALFORMED_REQUEST, "method", "the method is longer than %d characters",
                       SRV_METHOD_MAX);
        r->pos++;
    }
    if (c < 0)
        return ran_out(r, c);
    if (c != ' ' || n == 0)
        return bad_start(r, c);
    memcpy(h->method, r->buf, n);
    h->method[n] = '\0';
    r->pos++;

    h->target_at = r->pos;
    while ((c = byte_at(r)) >= 0 && c != ' ') {
        if (c == '\r' || c == '\n')
            return bad(
                r, PB_MALFORMED_REQUEST, "HTTP-version",
                "the request line ends without a version (it must end with one space, HTTP/1.1 and CRLF)");
        if (c < 0x21 || c > 0x7e || c == '#') {
            h->target_len = r->pos + 1 - h->target_at; /* with the byte, for the log */
            return bad(r, PB_MALFORMED_REQUEST, "request-target",
                       "byte 0x%02x at offset %zu of the request target: a target is printable ASCII without "
                       "a fragment (percent-encode other bytes)",
                       (unsigned)c, r->pos - h->target_at);
        }
        r->pos++;
    }
    if (c < 0)
        return ran_out(r, c);
    h->target_len = r->pos - h->target_at;
    if (h->target_len == 0)
        return bad(r, PB_MALFORMED_REQUEST, "request-target", "the request line has no target");
    r->pos++;

    /* HTTP-version = "HTTP/" DIGIT "." DIGIT, then CRLF (RFC 9112 2.3, 3) */
    static const char shape[] = "HTTP/9.9\r\n";
    int digits[2] = {0, 0}, d = 0;
    for (size_t k = 0; shape[k]; k++, r->pos++) {
        if ((c = byte_at(r)) < 0)
            return ran_out(r, c);
        int ok = shape[k] == '9' ? c >= '0' && c <= '9' : c == shape[k];
        if (!ok)
            return bad(r, PB_MALFORMED_REQUEST, "HTTP-version",
                       "the request line must end with one space, HTTP/1.1 (or HTTP/1.0) and CRLF; got byte "
                       "0x%02x at offset %zu",
                       (unsigned)c, r->pos);
        if (shape[k] == '9')
            digits[d++] = c - '0';
    }
    h->line_length = r->pos;
    if (digits[0] != 1 || digits[1] > 1)
        return bad(r, PB_HTTP_VERSION, "HTTP-version",
                   "this server speaks HTTP/1.1 and HTTP/1.0 (got HTTP/%d.%d)", digits[0], digits[1]);
    h->minor = digits[1];
    return check_target_form(r);
}

/* ---------------------------------------------------------- header lines */

/* One complete header line: name[0, nn), value[0, vn) without its OWS;
 * trailing: whitespace followed the value. */
static srv_head_verdict field(reader *r, const char *name, size_t nn, const char *value, size_t vn,
                              int trailing)
{
    srv_head *h = r->h;
    /* libmicrohttpd keeps trailing whitespace in a value: for the two framing
     * headers it would misread the value (a doubled 400, or a body read to
     * the close), so they must end where their value does */
    if (trailing && (equals_ci(name, nn, "Content-Length") || equals_ci(name, nn, "Transfer-Encoding")))
        return bad(r, PB_MALFORMED_REQUEST,
                   equals_ci(name, nn, "Content-Length") ? "Content-Length" : "Transfer-Encoding",
                   "whitespace after the value of %.*s (this server reads it as part of the value)", (int)nn,
                   name);
    if (equals_ci(name, nn, "Host")) {
        if (h->has_host)
            return bad(r, PB_MALFORMED_REQUEST, "Host", "more than one Host header (RFC 9112 3.2)");
        if (!host_ok(value, vn))
            return bad(r, PB_MALFORMED_REQUEST, "Host",
                       "the Host header must be a host and optional port (RFC 9112 3.2)");
        h->has_host = 1;
    } else if (equals_ci(name, nn, "Content-Length")) {
        if (h->content_length >= 0)
            return bad(r, PB_MALFORMED_REQUEST, "Content-Length",
                       "more than one Content-Length header: the body's length is ambiguous");
        if (h->chunked)
            return bad(r, PB_MALFORMED_REQUEST, "Content-Length",
                       "Content-Length and Transfer-Encoding together: the body's length is ambiguous "
                       "(RFC 9112 6.3)");
        long long x = 0;
        for (size_t i = 0; i < vn; i++) {
            if (value[i] < '0' || value[i] > '9' || i >= 18)
                return bad(r, PB_MALFORMED_REQUEST, "Content-Length",
                           "Content-Length must be one decimal number of at most 18 digits (no sign, list or "
                           "spaces)");
            x = x * 10 + (value[i] - '0');
        }
        if (vn == 0)
            return bad(r, PB_MALFORMED_REQUEST, "Content-Length", "Content-Length is empty");
        h->content_length = x;
    } else if (equals_ci(name, nn, "Transfer-Encoding")) {
        if (h->chunked)
            return bad(r, PB_MALFORMED_REQUEST, "Transfer-Encoding",
                       "more than one Transfer-Encoding header (only one \"chunked\" is accepted)");
        if (h->minor == 0)
            return bad(r, PB_MALFORMED_REQUEST, "Transfer-Encoding",
                       "Transfer-Encoding in an HTTP/1.0 request (RFC 9112 6.1)");
        if (h->content_length >= 0)
            return bad(r, PB_MALFORMED_REQUEST, "Transfer-Encoding",
                       "Content-Length and Transfer-Encoding together: the body's length is ambiguous "
                       "(RFC 9112 6.3)");
        if (!equals_ci(value, vn, "chunked"))
            return bad(r, PB_MALFORMED_REQUEST, "Transfer-Encoding",
                       "the only transfer coding this server reads is \"chunked\", alone");
        h->chunked = 1;
    }
    return SRV_HEAD_OK;
}

static srv_head_verdict line_end(reader *r, const char *where)
{
    int c = byte_at(r);
    if (c < 0)
        return ran_out(r, c);
    if (c != '\n')
        return bad(r, PB_MALFORMED_REQUEST, "header", "a CR not followed by LF %s", where);
    r->pos++;
    return SRV_HEAD_OK;
}

static srv_head_verdict header_lines(reader *r)
{
    srv_head *h = r->h;
    for (;;) {
        size_t start = r->pos;
        int c = byte_at(r);
        if (c < 0)
            return ran_out(r, c);
        if (c == '\r') {
            r->pos++;
            srv_head_verdict v = line_end(r, "at the end of the head");
            if (v != SRV_HEAD_OK)
                return v;
            h->length = r->pos;
            if (h->minor == 1 && !h->has_host)
                return bad(r, PB_MALFORMED_REQUEST, "Host",
                           "an HTTP/1.1 request needs a Host header (RFC 9112 3.2)");
            return SRV_HEAD_OK;
        }
        if (c == ' ' || c == '\t')
            return bad(r, PB_MALFORMED_REQUEST, "header",
                       "a header line starts with whitespace (obsolete line folding, RFC 9112 5.2)");
        while ((c = byte_at(r)) >= 0 && is_tchar(c))
            r->pos++;
        if (c < 0)
            return ran_out(r, c);
        size_t nn = r->pos - start;
        if (c != ':' || nn == 0)
            return bad(r, PB_MALFORMED_REQUEST, "header", "%s",
                       c == ' ' || c == '\t' ? "whitespace between a field name and its colon (RFC 9112 5.1)"
                       : nn == 0             ? "a header line must start with a field name (a token)"
                                             : "a field name is a token followed by ':'");
        r->pos++;
        size_t v0 = r->pos;
        while ((c = byte_at(r)) >= 0 && c != '\r') {
            if (c == '\n')
                return bad(r, PB_MALFORMED_REQUEST, "header",
                           "a bare LF ends a header line (lines end with CRLF)");
            if ((c < 0x20 && c != '\t') || c == 0x7f)
                return bad(r, PB_MALFORMED_REQUEST, "header", "byte 0x%02x in the value of header %.*s",
                           (unsigned)c, (int)(nn < 40 ? nn : 40), r->buf + start);
            r->pos++;
        }
        if (c < 0)
            return ran_out(r, c);
        size_t v1 = r->pos;
        r->pos++;
        srv_head_verdict v = line_end(r, "in a header line");
        if (v != SRV_HEAD_OK)
            return v;
        h->fields++;
        while (v0 < v1 && (r->buf[v0] == ' ' || r->buf[v0] == '\t'))
            v0++;
        size_t end = v1;
        while (v1 > v0 && (r->buf[v1 - 1] == ' ' || r->buf[v1 - 1] == '\t'))
            v1--;
        if ((v = field(r, r->buf + start, nn, r->buf + v0, v1 - v0, v1 < end)) != SRV_HEAD_OK)
            return v;
    }
}

srv_head_verdict srv_head_parse(const char *buf, size_t len, size_t budget, srv_head *h, srv_problem *pb)
{
    memset(h, 0, sizeof *h);
    h->content_length = -1;
    reader r = {.buf = buf, .len = len, .budget = budget, .pos = 0, .h = h, .pb = pb};
    srv_head_verdict v = request_line(&r);
    return v == SRV_HEAD_OK ? header_lines(&r) : v;
}

/* ------------------------------------------------------------ the target */

const char *srv_target_path(const char *url)
{
    size_t skip = strncasecmp(url, "http://", 7) == 0 ? 7 : strncasecmp(url, "https://", 8) == 0 ? 8 : 0;
    if (skip == 0)
        return url;
    const char *slash = strchr(url + skip, '/');
    return slash ? slash : "/";
}

static int hex_digit(char c)
{
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : -1;
}

size_t srv_unescape_no_nul(char *s)
{
    char *w = s;
    for (const char *p = s; *p;) {
        int hi, lo;
        if (p[0] == '%' && (hi = hex_digit(p[1])) >= 0 && (lo = hex_digit(p[2])) >= 0 && (hi | lo) != 0) {
            *w++ = (char)(hi * 16 + lo);
            p += 3;
        } else {
            *w++ = *p++;
        }
    }
    *w = '\0';
    return (size_t)(w - s);
}

/* ------------------------------------------------------ trusted proxies */

/* An IPv6 address that is IPv4-mapped (::ffff:a.b.c.d) becomes IPv4. */
static void unmap(int *family, unsigned char addr[16])
{
    static const unsigned char mapped[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff};
    if (*family == AF_INET6 && memcmp(addr, mapped, 12) == 0) {
        memmove(addr, addr + 12, 4);
        *family = AF_INET;
    }
}

int srv_address_of(const struct sockaddr *sa, int *family, unsigned char addr[16])
{
    if (sa && sa->sa_family == AF_INET) {
        *family = AF_INET;
        memcpy(addr, &((const struct sockaddr_in *)sa)->sin_addr, 4);
        return 0;
    }
    if (sa && sa->sa_family == AF_INET6) {
        *family = AF_INET6;
        memcpy(addr, ((const struct sockaddr_in6 *)sa)->sin6_addr.s6_addr, 16);
        unmap(family, addr);
        return 0;
    }
    return -1;
}

static int parse_address(const char *text, int *family, unsigned char addr[16])
{
    if (inet_pton(AF_INET, text, addr) == 1) {
        *family = AF_INET;
        return 0;
    }
    if (inet_pton(AF_INET6, text, addr) == 1) {
        *family = AF_INET6;
        unmap(family, addr);
        return 0;
    }
    return -1;
}

int srv_cidrs_parse(const char *text, srv_cidrs *out, char *why, size_t cap)
{
    memset(out, 0, sizeof *out);
    const char *p = text;
    for (;;) {
        while (*p == ',' || *p == ' ' || *p == '\t')
            p++;
        if (!*p)
            return 0;
        size_t n = strcspn(p, ", \t");
        char item[64];
        if (out->n == SRV_CIDRS_MAX) {
            snprintf(why, cap, "at most %d addresses or CIDRs", SRV_CIDRS_MAX);
            return -1;
        }
        if (n >= sizeof item) {
            snprintf(why, cap, "\"%.40s...\" is not an address or CIDR", p);
            return -1;
        }
        memcpy(item, p, n);
        item[n] = '\0';
        p += n;
        char *slash = strchr(item, '/');
        int bits = -1;
        if (slash) {
            *slash = '\0';
            char *end;
            long b = strtol(slash + 1, &end, 10);
            if (slash[1] < '0' || slash[1] > '9' || *end || b > 128) {
                snprintf(why, cap, "\"%s/%.8s\" has no valid prefix length", item, slash + 1);
                return -1;
            }
            bits = (int)b;
        }
        srv_cidr *c = &out->items[out->n];
        if (parse_address(item, &c->family, c->addr) != 0) {
            snprintf(why, cap, "\"%.40s\" is not an IPv4 or IPv6 address", item);
            return -1;
        }
        int max = c->family == AF_INET ? 32 : 128;
        /* a mapped IPv6 prefix (::ffff:10.0.0.0/104) is an IPv4 prefix */
        if (c->family == AF_INET && bits > 32 && strchr(item, ':'))
            bits -= 96;
        if (bits > max) {
            snprintf(why, cap, "\"%s\" takes a prefix length of at most %d", item, max);
            return -1;
        }
        c->bits = bits < 0 ? max : bits;
        out->n++;
    }
}

static int cidrs_match(const srv_cidrs *list, int family, const unsigned char *addr)
{
    for (size_t i = 0; list && i < list->n; i++) {
        const srv_cidr *c = &list->items[i];
        if (c->family != family)
            continue;
        int whole = c->bits / 8, rest = c->bits % 8;
        if (memcmp(c->addr, addr, (size_t)whole) != 0)
            continue;
        if (rest == 0 || ((c->addr[whole] ^ addr[whole]) & (0xff << (8 - rest)) & 0xff) == 0)
            return 1;
    }
    return 0;
}

int srv_cidrs_match_sa(const srv_cidrs *list, const struct sockaddr *sa)
{
    int family;
    unsigned char addr[16];
    return srv_address_of(sa, &family, addr) == 0 && cidrs_match(list, family, addr);
}

int srv_cidrs_match_text(const srv_cidrs *list, const char *address)
{
    int family;
    unsigned char addr[16];
    return parse_address(address, &family, addr) == 0 && cidrs_match(list, family, addr);
}

static void format_address(int family, const unsigned char *addr, char *out, size_t cap)
{
    if (!inet_ntop(family, addr, out, (socklen_t)cap) && cap)
        out[0] = '\0';
}

int srv_forwarded_client(const char *forwarded, const srv_cidrs *trusted, char *out, size_t cap)
{
    int found = 0;
    size_t end = strlen(forwarded);
    while (end > 0) {
        size_t start = end;
        while (start > 0 && forwarded[start - 1] != ',')
            start--;
        size_t a = start, b = end;
        while (a < b && (forwarded[a] == ' ' || forwarded[a] == '\t'))
            a++;
        while (b > a && (forwarded[b - 1] == ' ' || forwarded[b - 1] == '\t'))
            b--;
        char item[64];
        int family;
        unsigned char addr[16];
        if (b - a >= sizeof item)
            break;
        memcpy(item, forwarded + a, b - a);
        item[b - a] = '\0';
        if (parse_address(item, &family, addr) != 0)
            break;
        format_address(family, addr, out, cap);
        found = 1;
        if (!cidrs_match(trusted, family, addr))
            break;
        end = start > 0 ? start - 1 : 0;
    }
    return found;
}

void srv_address_text(const struct sockaddr *sa, char *out, size_t cap)
{
    int family;
    unsigned char addr[16];
    if (cap)
        out[0] = '\0';
    if (srv_address_of(sa, &family, addr) == 0)
        format_address(family, addr, out, cap);
}
