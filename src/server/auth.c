/* auth.c — bearer credentials (auth.h). Tokens live in fixed-size,
 * zero-padded buffers so that comparing one costs the same whatever it
 * holds. Must not: log or return a token, or stop comparing at the first
 * match or difference.
 */
#include "auth.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

typedef struct {
    char label[SRV_LABEL_MAX + 1];
    unsigned char token[SRV_TOKEN_MAX + 1]; /* zero-padded */
    size_t len;
} credential;

struct srv_auth {
    credential *c;
    size_t n;
};

#define MAX_CREDENTIALS 64

static int token_char(int ch) { return ch > 0x20 && ch < 0x7f; } /* visible ASCII: b64token and more */
static int label_char(int ch) { return isalnum(ch) || ch == '-' || ch == '_'; }

/* One line into c. */
static sr_status parse_line(char *line, long no, const char *path, size_t index, credential *c, sr_error *err)
{
    char *fields[3];
    int n = 0;
    for (char *tok = strtok(line, " \t"); tok && n < 3; tok = strtok(NULL, " \t"))
        fields[n++] = tok;
    if (n == 0 || n > 2)
        return sr_fail(err, SR_ERR_RULE, "--admin-token-file", "%s:%ld: expected TOKEN or LABEL TOKEN", path, no);
    const char *label = n == 2 ? fields[0] : NULL, *token = fields[n - 1];
    size_t len = strlen(token);
    if (len < SRV_TOKEN_MIN || len > SRV_TOKEN_MAX)
    {
        char rule[224];
        snprintf(rule, sizeof rule, "%.100s:%ld: a token must be %d to %d characters long", path, no, SRV_TOKEN_MIN,
                 SRV_TOKEN_MAX);
        sr_fail_rule(err, SR_ERR_RANGE, "--admin-token-file", rule, "%zu", len);
        sr_error_bounds(err, SRV_TOKEN_MIN, SRV_TOKEN_MAX, 0);
        return SR_EINVAL;
    }
    for (size_t i = 0; i < len; i++)
        if (!token_char((unsigned char)token[i]))
            return sr_fail(err, SR_ERR_RULE, "--admin-token-file", "%s:%ld: a token is visible ASCII characters",
                           path, no);
    memset(c, 0, sizeof *c);
    if (label) {
        size_t ln = strlen(label);
        for (size_t i = 0; i < ln; i++)
            if (!label_char((unsigned char)label[i]))
                ln = 0;
        if (ln == 0 || ln > SRV_LABEL_MAX)
            return sr_fail(err, SR_ERR_RULE, "--admin-token-file",
                           "%s:%ld: a label is 1 to %d letters, digits, '-' or '_'", path, no, SRV_LABEL_MAX);
        snprintf(c->label, sizeof c->label, "%s", label);
    } else {
        snprintf(c->label, sizeof c->label, "token-%zu", index + 1);
    }
    memcpy(c->token, token, len);
    c->len = len;
    return SR_OK;
}

srv_auth *auth_load(const char *path, sr_error *err)
{
    if (!path || !path[0])
        return NULL;
    FILE *f = fopen(path, "r");
    if (!f) {
        sr_fail(err, SR_ERR_IO, "--admin-token-file", "cannot read %s: %s", path, strerror(errno));
        return NULL;
    }
    srv_auth *a = calloc(1, sizeof *a);
    credential *c = calloc(MAX_CREDENTIALS, sizeof *c);
    if (!a || !c) {
        free(a);
        free(c);
        fclose(f);
        sr_fail(err, SR_ERR_MEMORY, "--admin-token-file", "out of memory");
        return NULL;
    }
    a->c = c;
    char line[1024];
    long no = 0;
    int bad = 0;
    while (!bad && fgets(line, sizeof line, f)) {
        no++;
        line[strcspn(line, "\r\n")] = '\0';
        char *p = line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '\0' || *p == '#')
            continue;
        if (a->n == MAX_CREDENTIALS) {
            sr_fail(err, SR_ERR_LIMIT, "--admin-token-file", "%s holds more than %d credentials", path,
                    MAX_CREDENTIALS);
            bad = 1;
        } else if (parse_line(p, no, path, a->n, &a->c[a->n], err) != SR_OK) {
            bad = 1;
        } else {
            for (size_t k = 0; k < a->n; k++)
                if (strcmp(a->c[k].label, a->c[a->n].label) == 0) {
                    sr_fail(err, SR_ERR_RULE, "--admin-token-file", "%s:%ld: label %s is used twice", path, no,
                            a->c[k].label);
                    bad = 1;
                }
            a->n += !bad;
        }
    }
    fclose(f);
    memset(line, 0, sizeof line);
    if (!bad && a->n == 0) {
        sr_fail(err, SR_ERR_RULE, "--admin-token-file", "%s holds no credential", path);
        bad = 1;
    }
    if (bad) {
        auth_free(a);
        return NULL;
    }
    return a;
}

void auth_free(srv_auth *a)
{
    if (!a)
        return;
    memset(a->c, 0, MAX_CREDENTIALS * sizeof *a->c); /* no token left in freed memory */
    free(a->c);
    free(a);
}

size_t auth_count(const srv_auth *a) { return a ? a->n : 0; }

/* 1 if the first len bytes of given equal c's token and len is c's length:
 * every byte of the buffer is looked at. */
static int same_token(const credential *c, const unsigned char given[SRV_TOKEN_MAX + 1], size_t len)
{
    unsigned diff = (unsigned)(c->len ^ len);
    for (size_t i = 0; i < SRV_TOKEN_MAX + 1; i++)
        diff |= (unsigned)(c->token[i] ^ given[i]);
    return diff == 0;
}

srv_auth_result auth_check(const srv_auth *a, const char *authorization, const char **label)
{
    if (label)
        *label = NULL;
    if (!authorization || strncasecmp(authorization, "Bearer ", 7) != 0)
        return AUTH_MISSING;
    const char *t = authorization + 7;
    while (*t == ' ')
        t++;
    size_t len = strlen(t);
    while (len > 0 && (t[len - 1] == ' ' || t[len - 1] == '\t'))
        len--;
    if (len == 0)
        return AUTH_MISSING;
    if (!a || len > SRV_TOKEN_MAX)
        return AUTH_WRONG;
    unsigned char given[SRV_TOKEN_MAX + 1] = {0};
    memcpy(given, t, len);
    const credential *match = NULL;
    for (size_t k = 0; k < a->n; k++) /* all of them, whatever matched */
        if (same_token(&a->c[k], given, len) && !match)
            match = &a->c[k];
    memset(given, 0, sizeof given);
    if (!match)
        return AUTH_WRONG;
    if (label)
        *label = match->label;
    return AUTH_OK;
}
