/* routes.h — the route table and the libmicrohttpd callbacks that walk it:
 * the access handler (route match, 404 / 405 + Allow / OPTIONS preflight,
 * content type 415, body cap 413, then the handler) and the completion
 * callback (metrics, access log, freeing the request).
 */
#ifndef SR_SERVER_ROUTES_H
#define SR_SERVER_ROUTES_H

#include "http.h"

size_t srv_route_count(void);
const srv_route *srv_route_at(size_t i);

/* The route for (path, method), or NULL. *pattern is the pattern the path
 * matched (NULL: none, a 404); allow (cap bytes) lists that path's methods
 * ("GET, HEAD, OPTIONS"), so a NULL route with a pattern is a 405; param
 * (SRV_PARAM_MAX bytes) gets the pattern's {segment} ("" if it has none).
 * A path outside /v1/ that no row names is the static-file fallback "/ *"
 * (no space). */
const srv_route *srv_route_resolve(const char *path, const char *method, char *param, char *allow, size_t cap,
                                   const char **pattern);

/* The distinct patterns (metrics labels), in table order. */
size_t srv_route_labels(const char *const **labels);

enum MHD_Result srv_dispatch(void *cls, struct MHD_Connection *c, const char *url, const char *method,
                             const char *version, const char *upload_data, size_t *upload_data_size,
                             void **con_cls);
void srv_request_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                           enum MHD_RequestTerminationCode toe);

#endif
