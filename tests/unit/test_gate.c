/* test_gate.c — the gate's pure parts without a socket: the strict request
 * head reader (what passes, what is refused with which status and field,
 * that an answer never depends on bytes after the point that decided it,
 * and the budget), the path of an absolute-form target, percent-decoding
 * without NUL, trusted-proxy CIDR lists and X-Forwarded-For, and the access
 * log's escaping. The expected answers come from RFC 9112 and the issue's
 * table, not from head.c. */
#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "head.h"
#include "util.h"

#define BUDGET 49152 /* 3/4 of the default --connection-memory */

static srv_head_verdict parse(const char *text, srv_head *h, srv_problem *pb)
{
    return srv_head_parse(text, strlen(text), BUDGET, h, pb);
}

/* Refused with this status and field. */
static int refused(const char *text, int status, const char *field)
{
    srv_head h;
    srv_problem pb;
    srv_head_verdict v = parse(text, &h, &pb);
    int ok = v == SRV_HEAD_BAD && pb.status == status && strcmp(pb.field, field) == 0 && pb.detail[0];
    if (!ok)
        fprintf(stderr, "  %s: verdict %d, status %d, field \"%s\" (%s); want %d \"%s\"\n", text, v,
                v == SRV_HEAD_BAD ? pb.status : 0, v == SRV_HEAD_BAD ? pb.field : "",
                v == SRV_HEAD_BAD ? pb.detail : "", status, field);
    return ok;
}

static int accepted(const char *text)
{
    srv_head h;
    srv_problem pb;
    srv_head_verdict v = parse(text, &h, &pb);
    if (v != SRV_HEAD_OK)
        fprintf(stderr, "  %s: verdict %d (%s)\n", text, v, v == SRV_HEAD_BAD ? pb.detail : "incomplete");
    return v == SRV_HEAD_OK && h.length == strlen(text);
}

/* ---------------------------------------------------------- whole heads */

TEST(a_whole_head_is_read_with_its_method_target_and_framing)
{
    const char *text =
        "POST /v1/render?x=1 HTTP/1.1\r\nHost: example.org:8080\r\nContent-Type: application/json\r\n"
        "Content-Length: 0033\r\n\r\n{\"camera\":{}}";
    srv_head h;
    srv_problem pb;
    CHECK(parse(text, &h, &pb) == SRV_HEAD_OK);
    CHECK(h.length == strlen(text) - strlen("{\"camera\":{}}"));
    CHECK(strcmp(h.method, "POST") == 0);
    CHECK(h.target_len == strlen("/v1/render?x=1") &&
          strncmp(text + h.target_at, "/v1/render?x=1", h.target_len) == 0);
    CHECK(h.minor == 1 && h.has_host && h.fields == 3);
    CHECK(h.content_length == 33 && !h.chunked && !h.absolute_form);
    CHECK(h.line_length == strlen("POST /v1/render?x=1 HTTP/1.1\r\n"));
}

TEST(every_prefix_of_a_valid_head_is_incomplete)
{
    const char *text = "GET /healthz HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\nX-Empty:\r\n\r\n";
    for (size_t n = 0; n < strlen(text); n++) {
        srv_head h;
        srv_problem pb;
        srv_head_verdict v = srv_head_parse(text, n, BUDGET, &h, &pb);
        if (v != SRV_HEAD_INCOMPLETE)
            fprintf(stderr, "  prefix of %zu bytes: verdict %d\n", n, v);
        CHECK(v == SRV_HEAD_INCOMPLETE);
    }
    CHECK(accepted(text));
}

TEST(http_1_0_needs_no_host_and_options_may_ask_for_star)
{
    CHECK(accepted("GET /healthz HTTP/1.0\r\n\r\n"));
    CHECK(accepted("OPTIONS * HTTP/1.1\r\nHost: x\r\n\r\n"));
    CHECK(refused("GET * HTTP/1.1\r\nHost: x\r\n\r\n", 400, "request-target"));
}

/* --------------------------------------------------------------- framing */

TEST(a_second_content_length_is_refused_even_with_the_same_value)
{
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\nContent-Length: 33\r\n\r\n", 400,
                  "Content-Length"));
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\ncontent-length: 5\r\nCONTENT-LENGTH: 5\r\n\r\n", 400,
                  "Content-Length"));
}

TEST(content_length_is_one_plain_decimal_number)
{
    static const char *const bad[] = {
        "-1", "+33", "0x21", "33, 33", "", "3 3", "1e2", "99999999999999999999", "1234567890123456789"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char text[160];
        snprintf(text, sizeof text, "POST / HTTP/1.1\r\nHost: x\r\nContent-Length: %s\r\n\r\n", bad[i]);
        CHECK(refused(text, 400, "Content-Length"));
    }
    CHECK(accepted("POST / HTTP/1.1\r\nHost: x\r\nContent-Length:  \t 42\r\n\r\n"));
    /* libmicrohttpd would read the trailing blank as part of the number */
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 42 \r\n\r\n", 400, "Content-Length"));
    CHECK(accepted("POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 123456789012345678\r\n\r\n"));
}

TEST(transfer_encoding_is_chunked_alone_and_never_with_content_length)
{
    CHECK(accepted("POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: Chunked\r\n\r\n"));
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\t\r\n\r\n", 400,
                  "Transfer-Encoding"));
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: identity\r\n\r\n", 400,
                  "Transfer-Encoding"));
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: gzip, chunked\r\n\r\n", 400,
                  "Transfer-Encoding"));
    CHECK(refused(
        "POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n\r\n", 400,
        "Transfer-Encoding"));
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\nTransfer-Encoding: chunked\r\n\r\n",
                  400, "Transfer-Encoding"));
    CHECK(refused("POST / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\nContent-Length: 2\r\n\r\n",
                  400, "Content-Length"));
    CHECK(refused("POST / HTTP/1.0\r\nTransfer-Encoding: chunked\r\n\r\n", 400, "Transfer-Encoding"));
}

/* -------------------------------------------------------- what is not HTTP */

TEST(a_nul_or_control_byte_in_the_target_is_refused_where_it_stands)
{
    static const char bytes[] = {'\0', '\x01', '\x1b', '\x7f', '\t', '#', (char)0xe9};
    for (size_t i = 0; i < sizeof bytes; i++) {
        char text[64] = "GET /index.html";
        size_t n = strlen(text);
        text[n++] = bytes[i];
        srv_head h;
        srv_problem pb;
        /* decided at that byte: nothing after it is needed, or changes it */
        CHECK(srv_head_parse(text, n, BUDGET, &h, &pb) == SRV_HEAD_BAD);
        CHECK(pb.status == 400 && strcmp(pb.field, "request-target") == 0);
        static const char rest[] = ".png HTTP/1.1\r\nHost: x\r\n\r\n";
        memcpy(text + n, rest, sizeof rest);
        CHECK(srv_head_parse(text, n + sizeof rest - 1, BUDGET, &h, &pb) == SRV_HEAD_BAD && pb.status == 400);
    }
}

TEST(a_tls_handshake_or_a_nul_is_refused_at_its_first_byte)
{
    srv_head h;
    srv_problem pb;
    const char hello[] = {0x16, 0x03, 0x01, 0x00, (char)0xa5, 0x01};
    CHECK(srv_head_parse(hello, 1, BUDGET, &h, &pb) == SRV_HEAD_BAD);
    CHECK(pb.status == 400 && strstr(pb.detail, "TLS") != NULL);
    CHECK(srv_head_parse(hello, sizeof hello, BUDGET, &h, &pb) == SRV_HEAD_BAD);
    CHECK(srv_head_parse("\0\r\n\r\n", 5, BUDGET, &h, &pb) == SRV_HEAD_BAD && pb.status == 400);
    CHECK(refused("SSH-2.0-OpenSSH_9.2p1 Debian\r\n", 400, "HTTP-version"));
    CHECK(refused(" GET / HTTP/1.1\r\n", 400, "method"));
}

TEST(versions_other_than_1_0_and_1_1_are_505_and_a_malformed_version_400)
{
    CHECK(refused("PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n", 505, "HTTP-version"));
    CHECK(refused("GET / HTTP/1.2\r\nHost: x\r\n\r\n", 505, "HTTP-version"));
    CHECK(refused("GET / HTTP/0.9\r\n\r\n", 505, "HTTP-version"));
    CHECK(refused("GET / http/1.1\r\nHost: x\r\n\r\n", 400, "HTTP-version"));
    CHECK(refused("GET /\r\n\r\n", 400, "HTTP-version"));
    CHECK(refused("GET /  HTTP/1.1\r\nHost: x\r\n\r\n", 400, "HTTP-version"));
    CHECK(refused("GET / HTTP/1.1 \r\nHost: x\r\n\r\n", 400, "HTTP-version"));
}

TEST(bare_lf_folding_and_space_before_a_colon_are_refused)
{
    CHECK(refused("GET / HTTP/1.1\nHost: x\n\n", 400, "HTTP-version"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x\n\r\n", 400, "header"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x\r\nX-a: b\r\n c\r\n\r\n", 400, "header"));
    CHECK(refused("GET / HTTP/1.1\r\nHost : x\r\n\r\n", 400, "header"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x\r\nX-a: b\rc\r\n\r\n", 400, "header"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x\r\nX-a: b\x01\r\n\r\n", 400, "header"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x\r\n: empty name\r\n\r\n", 400, "header"));
    /* HTAB and obs-text are allowed in a value */
    CHECK(accepted("GET / HTTP/1.1\r\nHost: x\r\nX-a: b\tc \xe9\r\n\r\n"));
}

TEST(an_http_1_1_request_needs_exactly_one_valid_host)
{
    CHECK(refused("GET / HTTP/1.1\r\n\r\n", 400, "Host"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x\r\nHost: y\r\n\r\n", 400, "Host"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: a b\r\n\r\n", 400, "Host"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: u@x\r\n\r\n", 400, "Host"));
    CHECK(refused("GET / HTTP/1.1\r\nHost: x/y\r\n\r\n", 400, "Host"));
    CHECK(accepted("GET / HTTP/1.1\r\nHost: [::1]:8080\r\n\r\n"));
    CHECK(accepted("GET / HTTP/1.1\r\nHost:\r\n\r\n")); /* empty is allowed (RFC 9112 3.2) */
}

/* ---------------------------------------------------------------- budget */

TEST(past_the_budget_the_request_line_is_414_and_the_headers_431)
{
    size_t big = 60000;
    char *text = malloc(big + 64);
    memcpy(text, "GET /", 5);
    memset(text + 5, 'a', big);
    strcpy(text + 5 + big, " HTTP/1.1\r\nHost: x\r\n\r\n");
    srv_head h;
    srv_problem pb;
    CHECK(srv_head_parse(text, strlen(text), BUDGET, &h, &pb) == SRV_HEAD_BAD && pb.status == 414);
    /* decided at the budget: a buffer that ends there gets the same answer */
    CHECK(srv_head_parse(text, BUDGET, BUDGET, &h, &pb) == SRV_HEAD_BAD && pb.status == 414);
    CHECK(srv_head_parse(text, BUDGET - 1, BUDGET, &h, &pb) == SRV_HEAD_INCOMPLETE);
    strcpy(text, "GET / HTTP/1.1\r\nHost: x\r\nX-Big: ");
    size_t at = strlen(text);
    memset(text + at, 'a', big);
    strcpy(text + at + big, "\r\n\r\n");
    CHECK(srv_head_parse(text, strlen(text), BUDGET, &h, &pb) == SRV_HEAD_BAD && pb.status == 431);
    free(text);
}

TEST(each_header_line_costs_its_bytes_and_a_fixed_overhead)
{
    /* n lines of "X: v\r\n" (6 bytes): 16 + 9 + 2 + n * 6 bytes and n + 1 lines at SRV_HEAD_LINE_COST */
    char text[8192];
    size_t lines = 40, o = (size_t)snprintf(text, sizeof text, "GET / HTTP/1.1\r\nHost: x\r\n");
    for (size_t i = 0; i < lines; i++)
        o += (size_t)snprintf(text + o, sizeof text - o, "X: v\r\n");
    o += (size_t)snprintf(text + o, sizeof text - o, "\r\n");
    size_t need = o + (lines + 1) * SRV_HEAD_LINE_COST;
    srv_head h;
    srv_problem pb;
    CHECK(srv_head_parse(text, o, need + 1, &h, &pb) == SRV_HEAD_OK);
    CHECK(srv_head_parse(text, o, need - 1, &h, &pb) == SRV_HEAD_BAD && pb.status == 431);
}

/* ---------------------------------------------------------------- targets */

TEST(an_absolute_form_target_is_routed_by_its_path)
{
    CHECK(strcmp(srv_target_path("http://x/healthz"), "/healthz") == 0);
    CHECK(strcmp(srv_target_path("HTTPS://x:8080/v1/render.png"), "/v1/render.png") == 0);
    CHECK(strcmp(srv_target_path("http://x"), "/") == 0);
    CHECK(strcmp(srv_target_path("/v1/skies"), "/v1/skies") == 0);
    CHECK(strcmp(srv_target_path("*"), "*") == 0);
    srv_head h;
    srv_problem pb;
    CHECK(parse("GET http://x/healthz HTTP/1.1\r\nHost: x\r\n\r\n", &h, &pb) == SRV_HEAD_OK &&
          h.absolute_form);
    CHECK(accepted("GET http://x?a=1 HTTP/1.1\r\nHost: x\r\n\r\n"));
}

TEST(an_absolute_target_may_name_only_a_host_and_port)
{
    CHECK(refused("GET http://u@x/healthz HTTP/1.1\r\nHost: x\r\n\r\n", 400, "request-target"));
    CHECK(refused("GET http://x%2fv1/healthz HTTP/1.1\r\nHost: x\r\n\r\n", 400, "request-target"));
    CHECK(refused("GET http:///healthz HTTP/1.1\r\nHost: x\r\n\r\n", 400, "request-target"));
    CHECK(refused("GET ftp://x/ HTTP/1.1\r\nHost: x\r\n\r\n", 400, "request-target"));
    CHECK(refused("CONNECT x:443 HTTP/1.1\r\nHost: x\r\n\r\n", 400, "request-target"));
}

TEST(percent_decoding_keeps_percent_00_as_three_characters)
{
    char s[64] = "/a%2Fb%00c%zz%4";
    CHECK(srv_unescape_no_nul(s) == strlen("/a/b%00c%zz%4"));
    CHECK(strcmp(s, "/a/b%00c%zz%4") == 0);
    char t[16] = "%41%62";
    srv_unescape_no_nul(t);
    CHECK(strcmp(t, "Ab") == 0);
}

/* -------------------------------------------------------- trusted proxies */

static struct sockaddr_storage address(const char *text)
{
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    struct sockaddr_in *v4 = (struct sockaddr_in *)&ss;
    struct sockaddr_in6 *v6 = (struct sockaddr_in6 *)&ss;
    if (inet_pton(AF_INET, text, &v4->sin_addr) == 1)
        v4->sin_family = AF_INET;
    else if (inet_pton(AF_INET6, text, &v6->sin6_addr) == 1)
        v6->sin6_family = AF_INET6;
    return ss;
}

static int trusts(const srv_cidrs *list, const char *text)
{
    struct sockaddr_storage ss = address(text);
    return srv_cidrs_match_sa(list, (const struct sockaddr *)&ss);
}

TEST(a_cidr_list_matches_ipv4_ipv6_and_ipv4_mapped_peers)
{
    srv_cidrs list;
    char why[160];
    CHECK(srv_cidrs_parse("10.0.0.0/8, 192.168.1.7 2001:db8::/32,::1", &list, why, sizeof why) == 0);
    CHECK(list.n == 4);
    CHECK(trusts(&list, "10.255.0.1") && !trusts(&list, "11.0.0.1"));
    CHECK(trusts(&list, "192.168.1.7") && !trusts(&list, "192.168.1.8"));
    CHECK(trusts(&list, "2001:db8:1::5") && !trusts(&list, "2001:db9::5"));
    CHECK(trusts(&list, "::1") && !trusts(&list, "::2"));
    CHECK(trusts(&list, "::ffff:10.1.2.3")); /* an IPv4 client of an IPv6 socket */
    CHECK(srv_cidrs_parse("10.0.0.0/9", &list, why, sizeof why) == 0 && trusts(&list, "10.127.0.1") &&
          !trusts(&list, "10.128.0.1"));
    CHECK(srv_cidrs_parse("", &list, why, sizeof why) == 0 && list.n == 0 && !trusts(&list, "127.0.0.1"));
}

TEST(a_bad_cidr_list_says_what_is_wrong)
{
    srv_cidrs list;
    char why[160];
    CHECK(srv_cidrs_parse("10.0.0.0/33", &list, why, sizeof why) == -1 && strstr(why, "10.0.0.0"));
    CHECK(srv_cidrs_parse("localhost", &list, why, sizeof why) == -1 && strstr(why, "localhost"));
    CHECK(srv_cidrs_parse("10.0.0.0/", &list, why, sizeof why) == -1);
    CHECK(srv_cidrs_parse("10.0.0.0/x", &list, why, sizeof why) == -1);
}

TEST(x_forwarded_for_gives_the_nearest_address_that_is_not_a_trusted_proxy)
{
    srv_cidrs trusted;
    char why[160], out[64];
    CHECK(srv_cidrs_parse("127.0.0.1,10.0.0.0/8", &trusted, why, sizeof why) == 0);
    CHECK(srv_forwarded_client("203.0.113.7", &trusted, out, sizeof out) && strcmp(out, "203.0.113.7") == 0);
    /* the client may send its own entries first: the ones nearest us count */
    CHECK(srv_forwarded_client("1.2.3.4, 203.0.113.7", &trusted, out, sizeof out) &&
          strcmp(out, "203.0.113.7") == 0);
    CHECK(srv_forwarded_client("203.0.113.7, 10.1.1.1,127.0.0.1", &trusted, out, sizeof out) &&
          strcmp(out, "203.0.113.7") == 0);
    /* garbage stops the walk at the last good address */
    CHECK(srv_forwarded_client("evil, 10.1.1.1", &trusted, out, sizeof out) && strcmp(out, "10.1.1.1") == 0);
    strcpy(out, "kept");
    CHECK(!srv_forwarded_client("unknown", &trusted, out, sizeof out) && strcmp(out, "kept") == 0);
    CHECK(!srv_forwarded_client("", &trusted, out, sizeof out));
    CHECK(srv_forwarded_client(" 2001:DB8::1 ", &trusted, out, sizeof out) &&
          strcmp(out, "2001:db8::1") == 0);
}

/* ------------------------------------------------------------- the log */

TEST(a_logged_field_is_one_word_of_plain_ascii)
{
    char out[256];
    const char forged[] = "/x\nsymray: 127.0.0.1 DELETE /v1/skies/a 204\x1b[31m \\ \xe9";
    srv_log_escape(forged, sizeof forged - 1, out, sizeof out);
    const char *want =
        "/x\\x0asymray:\\x20127.0.0.1\\x20DELETE\\x20/v1/skies/a\\x20204\\x1b[31m\\x20\\x5c\\x20\\xe9";
    CHECK(strcmp(out, want) == 0);
    const char nul[] = {'a', '\0', 'b'};
    srv_log_escape(nul, 3, out, sizeof out);
    CHECK(strcmp(out, "a\\x00b") == 0);
    srv_log_escape("abcdef", 6, out, 5); /* cut to fit, never inside an escape */
    CHECK(strcmp(out, "abcd") == 0);
    srv_log_escape("a\nb", 3, out, 5);
    CHECK(strcmp(out, "a") == 0);
    srv_log_text("a b\n", 4, out, sizeof out);
    CHECK(strcmp(out, "a b\\x0a") == 0);
}

int main(void)
{
    RUN(a_whole_head_is_read_with_its_method_target_and_framing);
    RUN(every_prefix_of_a_valid_head_is_incomplete);
    RUN(http_1_0_needs_no_host_and_options_may_ask_for_star);
    RUN(a_second_content_length_is_refused_even_with_the_same_value);
    RUN(content_length_is_one_plain_decimal_number);
    RUN(transfer_encoding_is_chunked_alone_and_never_with_content_length);
    RUN(a_nul_or_control_byte_in_the_target_is_refused_where_it_stands);
    RUN(a_tls_handshake_or_a_nul_is_refused_at_its_first_byte);
    RUN(versions_other_than_1_0_and_1_1_are_505_and_a_malformed_version_400);
    RUN(bare_lf_folding_and_space_before_a_colon_are_refused);
    RUN(an_http_1_1_request_needs_exactly_one_valid_host);
    RUN(past_the_budget_the_request_line_is_414_and_the_headers_431);
    RUN(each_header_line_costs_its_bytes_and_a_fixed_overhead);
    RUN(an_absolute_form_target_is_routed_by_its_path);
    RUN(an_absolute_target_may_name_only_a_host_and_port);
    RUN(percent_decoding_keeps_percent_00_as_three_characters);
    RUN(a_cidr_list_matches_ipv4_ipv6_and_ipv4_mapped_peers);
    RUN(a_bad_cidr_list_says_what_is_wrong);
    RUN(x_forwarded_for_gives_the_nearest_address_that_is_not_a_trusted_proxy);
    RUN(a_logged_field_is_one_word_of_plain_ascii);
    return CHECK_EXIT();
}
