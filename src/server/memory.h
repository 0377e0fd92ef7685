/* memory.h — the daemon's memory bound: what its settings let it hold at
 * once, part by part (caches, renders and jobs in flight with their films
 * and PNGs, decoded skies, uploads, request heads and bodies, unsent
 * replies) plus a fixed margin. One owner for the sum: the start-up line
 * prints it, docs/reliability.md quotes it and scripts/load.sh measures
 * the peak RSS against it. Knows nothing of HTTP.
 */
#ifndef SR_SERVER_MEMORY_H
#define SR_SERVER_MEMORY_H

#include <stddef.h>

#include "app.h"

typedef struct {
    const char *name; /* what it holds, for the start-up line */
    double bytes;
} srv_memory_part;

#define SRV_MEMORY_PARTS 12

/* Fills parts (SRV_MEMORY_PARTS of them) and returns their sum in bytes. */
double srv_memory_bound(const srv_app *app, srv_memory_part parts[SRV_MEMORY_PARTS]);

#endif
