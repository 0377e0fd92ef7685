/* auth.h — the credentials that may change the server's state (store and
 * delete skies) or read its internals (/metrics): bearer tokens read once
 * from --admin-token-file, each with a label that names it in quotas and
 * logs, and compared in constant time. Knows nothing of HTTP beyond the
 * Authorization header's text; never logs a token.
 */
#ifndef SR_SERVER_AUTH_H
#define SR_SERVER_AUTH_H

#include "symray.h"

/* A token's longest and shortest length: long enough not to be guessed,
 * short enough for a fixed-size comparison. */
#define SRV_TOKEN_MAX 255
#define SRV_TOKEN_MIN 16
#define SRV_LABEL_MAX 32

typedef struct srv_auth srv_auth;

/* Reads path: one credential per line, "TOKEN" or "LABEL TOKEN" (LABEL:
 * letters, digits, '-', '_'; without one, lines are "token-1", "token-2",
 * ...); blank lines and lines starting with '#' are skipped. path "" gives
 * NULL with no error: no credential exists, so writes are off. NULL with err
 * filled (naming --admin-token-file and the line) when the file cannot be
 * read or a line breaks the rules. */
srv_auth *auth_load(const char *path, sr_error *err);
void auth_free(srv_auth *a); /* NULL is a no-op */
size_t auth_count(const srv_auth *a);

typedef enum {
    AUTH_OK = 0,
    AUTH_MISSING, /* no Authorization header, or not "Bearer ..." */
    AUTH_WRONG    /* a bearer token that matches no credential */
} srv_auth_result;

/* Checks an Authorization header's value (may be NULL). On AUTH_OK, *label
 * (if not NULL) points at the matching credential's label. Every configured
 * token is compared whatever matches, each in time independent of where
 * the strings differ. */
srv_auth_result auth_check(const srv_auth *a, const char *authorization, const char **label);

#endif
