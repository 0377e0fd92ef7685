/* util.c — the helpers of util.h. Pure functions only. */
#include "util.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "symray.h"

uint64_t srv_fnv1a(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ULL;
    }
    return h;
}

double srv_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int is_unreserved(unsigned char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '.' || c == '_' || c == '~' || c == ',';
}

int srv_url_encode(char *out, size_t cap, size_t *len, const char *text)
{
    static const char hex[] = "0123456789ABCDEF";
    for (const unsigned char *c = (const unsigned char *)text; *c; c++) {
        size_t need = is_unreserved(*c) ? 1 : 3;
        if (*len + need + 1 > cap)
            return -1;
        if (need == 1) {
            out[(*len)++] = (char)*c;
        } else {
            out[(*len)++] = '%';
            out[(*len)++] = hex[*c >> 4];
            out[(*len)++] = hex[*c & 15];
        }
    }
    out[*len] = '\0';
    return 0;
}

static const char *log_escape(const char *s, size_t n, char *out, size_t cap, int keep_space)
{
    static const char hex[] = "0123456789abcdef";
    size_t o = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        int plain = (c > 0x20 || (c == 0x20 && keep_space)) && c < 0x7f && c != '\\';
        if (o + (plain ? 1 : 4) >= cap)
            break;
        if (plain) {
            out[o++] = (char)c;
        } else {
            out[o++] = '\\';
            out[o++] = 'x';
            out[o++] = hex[c >> 4];
            out[o++] = hex[c & 15];
        }
    }
    out[o] = '\0';
    return out;
}

const char *srv_log_escape(const char *s, size_t n, char *out, size_t cap) { return log_escape(s, n, out, cap, 0); }
const char *srv_log_text(const char *s, size_t n, char *out, size_t cap) { return log_escape(s, n, out, cap, 1); }

int srv_sky_name_ok(const char *name) { return sr_sky_name_valid(name); }

json_t *srv_json_number(double x)
{
    if (x == floor(x) && fabs(x) < 9007199254740992.0)
        return json_integer((json_int_t)x);
    return json_real(x);
}
