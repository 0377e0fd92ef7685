/* fuzz_http.c — libFuzzer target: bytes as a client sends them to the
 * daemon, through the HTTP layer's own parsing: the gate's request-head
 * reader (srv_head_parse, budget 4096 so the 414 and 431 paths are in
 * reach), then, for a head it passes, what the server does with it — the
 * target's path (srv_target_path, srv_unescape_no_nul), routing
 * (srv_route_resolve), the query split as libmicrohttpd splits it ('&',
 * then '=', '+' as a blank, then the daemon's unescape callback) into
 * srv_scene_from_query, the X-Forwarded-For walk (srv_forwarded_client) and
 * the access log's escaping.
 * Properties beyond "no crash": a refusal is 400, 414, 431 or 505 with a
 * sentence and a field, as valid problem+json; a passed head ends in
 * CRLF CRLF within the input and the budget, has a token method, a target
 * of printable ASCII without '#', one Host for HTTP/1.1 and never both
 * Content-Length and chunked; the answer for any prefix is "incomplete" or
 * the same answer (nothing after the deciding byte changes it); a route's
 * parameter and Allow list fit; a query is a valid scene or a 400/422
 * problem with valid UTF-8; a forwarded client is an address; an escaped
 * log field is printable ASCII without spaces. */
#include <arpa/inet.h>
#include <jansson.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "fuzz_common.h"
#include "head.h"
#include "render.h"
#include "routes.h"
#include "util.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define BUDGET 4096
#define MAX_PAIRS 64

static void check_problem(const srv_problem *pb)
{
    FUZZ_REQUIRE(pb->detail[0] != '\0', "a refusal without a sentence (status %d)", pb->status);
    FUZZ_REQUIRE(fuzz_utf8_ok(pb->detail, strlen(pb->detail)), "detail is not UTF-8: %s", pb->detail);
    FUZZ_REQUIRE(fuzz_utf8_ok(pb->field, strlen(pb->field)), "field is not UTF-8: %s", pb->field);
    char *text = problem_json(pb, NULL);
    FUZZ_REQUIRE(text != NULL, "problem_json returned NULL");
    json_error_t e;
    json_t *j = json_loads(text, 0, &e);
    FUZZ_REQUIRE(j && json_integer_value(json_object_get(j, "status")) == pb->status, "problem JSON: %s",
                 text);
    json_decref(j);
    free(text);
}

static int is_tchar(int c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           (c != 0 && strchr("!#$%&'*+-.^_`|~", c) != NULL);
}

/* The same answer for the first n bytes, or "incomplete" before the point
 * that decided it. */
static void check_prefix(const char *buf, size_t n, srv_head_verdict whole, const srv_head *h,
                         const srv_problem *pb)
{
    srv_head hp;
    srv_problem pp;
    srv_head_verdict v = srv_head_parse(buf, n, BUDGET, &hp, &pp);
    if (v == SRV_HEAD_INCOMPLETE) {
        FUZZ_REQUIRE(whole != SRV_HEAD_OK || n < h->length,
                     "a prefix of %zu bytes of a %zu-byte head is incomplete", n, h->length);
        return;
    }
    FUZZ_REQUIRE(v == whole, "the first %zu bytes get verdict %d, the whole input %d", n, v, whole);
    if (v == SRV_HEAD_OK)
        FUZZ_REQUIRE(hp.length == h->length, "head length %zu for a prefix, %zu for the whole", hp.length,
                     h->length);
    else
        FUZZ_REQUIRE(pp.status == pb->status && strcmp(pp.field, pb->field) == 0 &&
                         strcmp(pp.detail, pb->detail) == 0,
                     "a prefix is refused differently: %d %s (%s) vs %d %s (%s)", pp.status, pp.field,
                     pp.detail, pb->status, pb->field, pb->detail);
}

/* libmicrohttpd's split of "a=1&b&c=%41+x": pairs in order, '+' a blank, each part decoded. */
static size_t split_query(char *q, srv_kv *kv, size_t cap)
{
    size_t n = 0;
    for (char *save = NULL, *pair = strtok_r(q, "&", &save); pair && n < cap;
         pair = strtok_r(NULL, "&", &save)) {
        char *eq = strchr(pair, '=');
        if (eq)
            *eq++ = '\0';
        for (char *p = pair; *p; p++)
            if (*p == '+')
                *p = ' ';
        for (char *p = eq; p && *p; p++)
            if (*p == '+')
                *p = ' ';
        srv_unescape_no_nul(pair);
        if (eq)
            srv_unescape_no_nul(eq);
        kv[n++] = (srv_kv){pair, eq};
    }
    return n;
}

static void check_target(const char *buf, const srv_head *h)
{
    char *target = malloc(h->target_len + 1);
    FUZZ_REQUIRE(target != NULL, "out of memory");
    memcpy(target, buf + h->target_at, h->target_len);
    target[h->target_len] = '\0';
    char *query = strchr(target, '?');
    if (query)
        *query++ = '\0';
    srv_unescape_no_nul(target);
    const char *path = srv_target_path(target);
    FUZZ_REQUIRE(path[0] == '/' || strcmp(path, "*") == 0, "the path to route is \"%s\"", path);

    char param[SRV_PARAM_MAX], allow[160];
    const char *pattern;
    const srv_route *rt = srv_route_resolve(path, h->method, param, allow, sizeof allow, &pattern);
    FUZZ_REQUIRE(memchr(allow, '\0', sizeof allow) != NULL, "Allow is not terminated");
    if (rt) {
        FUZZ_REQUIRE(pattern != NULL, "a route without a pattern for %s %s", h->method, path);
        FUZZ_REQUIRE(memchr(param, '\0', sizeof param) != NULL, "the route parameter is not terminated");
    }
    if (pattern)
        FUZZ_REQUIRE(allow[0] != '\0', "%s matched %s but allows nothing", path, pattern);

    if (query) {
        srv_kv kv[MAX_PAIRS];
        size_t n = split_query(query, kv, MAX_PAIRS);
        sr_scene scene;
        srv_problem pb;
        if (srv_scene_from_query(kv, n, &scene, &pb) == 0) {
            sr_error err = {0};
            FUZZ_REQUIRE(sr_scene_validate(&scene, &err) == SR_OK,
                         "an accepted query is not a valid scene: %s", err.message);
        } else {
            FUZZ_REQUIRE(pb.status == 400 || pb.status == 422, "a query refused with %d: %s", pb.status,
                         pb.detail);
            check_problem(&pb);
        }
    }
    free(target);
}

/* Every X-Forwarded-For line of the head, joined, through the walk. */
static void check_forwarded(const char *buf, const srv_head *h)
{
    static const char name[] = "x-forwarded-for:";
    srv_cidrs trusted;
    char why[160], joined[BUDGET + 8] = "", out[64];
    FUZZ_REQUIRE(srv_cidrs_parse("127.0.0.0/8,::1,10.0.0.0/8", &trusted, why, sizeof why) == 0, "%s", why);
    size_t used = 0;
    for (size_t at = h->line_length; at + 2 < h->length;) {
        const char *line = buf + at, *end = memchr(line, '\r', h->length - at);
        size_t n = (size_t)(end - line);
        if (n > sizeof name - 1 && strncasecmp(line, name, sizeof name - 1) == 0 &&
            used + n + 2 < sizeof joined) {
            used += (size_t)snprintf(joined + used, sizeof joined - used, "%s%.*s", used ? "," : "",
                                     (int)(n - (sizeof name - 1)), line + sizeof name - 1);
        }
        at += n + 2;
    }
    if (srv_forwarded_client(joined, &trusted, out, sizeof out)) {
        unsigned char scratch[16];
        FUZZ_REQUIRE(inet_pton(AF_INET, out, scratch) == 1 || inet_pton(AF_INET6, out, scratch) == 1,
                     "the forwarded client \"%s\" is not an address", out);
    }
}

static void check_log_escape(const char *buf, size_t n)
{
    char out[4 * 256 + 1];
    srv_log_escape(buf, n < 256 ? n : 256, out, sizeof out);
    for (const char *p = out; *p; p++)
        FUZZ_REQUIRE(*p > 0x20 && *p < 0x7f, "an escaped log field holds byte 0x%02x", (unsigned char)*p);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *buf = (const char *)data;
    srv_head h;
    srv_problem pb;
    srv_head_verdict v = srv_head_parse(buf, size, BUDGET, &h, &pb);
    check_log_escape(buf, size);

    if (v == SRV_HEAD_BAD) {
        FUZZ_REQUIRE(pb.status == 400 || pb.status == 414 || pb.status == 431 || pb.status == 505,
                     "the head is refused with %d", pb.status);
        FUZZ_REQUIRE(pb.field[0] != '\0', "a refusal names no field: %s", pb.detail);
        check_problem(&pb);
    } else if (v == SRV_HEAD_OK) {
        FUZZ_REQUIRE(h.length >= 4 && h.length <= size && memcmp(buf + h.length - 4, "\r\n\r\n", 4) == 0,
                     "the head does not end in CRLF CRLF");
        FUZZ_REQUIRE(h.length + h.fields * SRV_HEAD_LINE_COST <= BUDGET, "the head is over the budget");
        FUZZ_REQUIRE(h.line_length > 0 && h.line_length <= h.length, "request line %zu of %zu", h.line_length,
                     h.length);
        FUZZ_REQUIRE(h.method[0] != '\0', "no method");
        for (const char *m = h.method; *m; m++)
            FUZZ_REQUIRE(is_tchar((unsigned char)*m), "method byte 0x%02x", (unsigned char)*m);
        FUZZ_REQUIRE(h.target_len > 0 && h.target_at + h.target_len < h.line_length,
                     "target out of the line");
        for (size_t i = 0; i < h.target_len; i++) {
            unsigned char c = (unsigned char)buf[h.target_at + i];
            FUZZ_REQUIRE(c > 0x20 && c < 0x7f && c != '#', "target byte 0x%02x", c);
        }
        FUZZ_REQUIRE(h.minor == 0 || h.minor == 1, "HTTP/1.%d", h.minor);
        FUZZ_REQUIRE(h.minor == 0 || h.has_host, "HTTP/1.1 without Host");
        FUZZ_REQUIRE(!(h.chunked && h.content_length >= 0), "both chunked and Content-Length");
        FUZZ_REQUIRE(!h.chunked || h.minor == 1, "chunked in HTTP/1.0");
        check_target(buf, &h);
        check_forwarded(buf, &h);
    } else {
        FUZZ_REQUIRE(size < BUDGET, "%zu bytes and still incomplete under a budget of %d", size, BUDGET);
    }

    /* Prefixes: every one for short inputs; for longer ones 32 spread over
     * them and those at the end of a passed head, where the answer turns
     * from "incomplete" to the head. (Every prefix up to 256 bytes halved
     * the executions a second, re-parsing the same bytes, for little new.) */
    size_t step = size <= 64 ? 1 : size / 32;
    for (size_t n = 0; n < size; n += step)
        check_prefix(buf, n, v, &h, &pb);
    if (v == SRV_HEAD_OK && step > 1)
        for (size_t n = h.length > 4 ? h.length - 4 : 0; n < size && n <= h.length + 1; n++)
            check_prefix(buf, n, v, &h, &pb);
    return 0;
}
