/* table_cache.c — the cache that keeps deflection tables between renders:
 * held tables in one LRU list (lru.h) bounded by max_bytes, reference counts
 * so a table in use outlives its eviction, and the pending builds, so that
 * concurrent requests for one missing table build it once (the others wait
 * on a condition variable). One mutex guards it all. Must not: build or
 * free a table while holding the mutex (a build traces hundreds of rays),
 * or read a table beyond its spec, its size and its cache links.
 */
#include <pthread.h>
#include <stdlib.h>

#include "table_impl.h"

/* The cache key: the whole spec, everything a table depends on. */
static int spec_equal(const sr_table_spec *a, const sr_table_spec *b)
{
    const sr_integration *x = &a->integrator, *y = &b->integrator;
    return a->rg == b->rg && a->observer_r == b->observer_r && a->sky_radius == b->sky_radius &&
           a->tolerance == b->tolerance && x->method == y->method && x->frame == y->frame &&
           x->step == y->step && x->tau == y->tau && x->tolerance == y->tolerance &&
           x->iteration_tolerance == y->iteration_tolerance && x->max_iterations == y->max_iterations &&
           x->max_steps == y->max_steps && a->disk == b->disk && a->disk_inner == b->disk_inner &&
           a->disk_outer == b->disk_outer;
}

typedef struct pending {
    sr_table_spec spec;
    struct pending *next;
} pending;

struct sr_table_cache {
    pthread_mutex_t lock;
    pthread_cond_t done; /* a pending build finished */
    size_t max_bytes;
    lru_list held; /* held tables, most recently used first */
    pending *building;
    sr_table_cache_stats stats;
};

sr_table_cache *sr_table_cache_new(size_t max_bytes)
{
    sr_table_cache *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    if (pthread_mutex_init(&c->lock, NULL) != 0) {
        free(c);
        return NULL;
    }
    if (pthread_cond_init(&c->done, NULL) != 0) {
        pthread_mutex_destroy(&c->lock);
        free(c);
        return NULL;
    }
    c->max_bytes = max_bytes;
    return c;
}

static sr_table *table_of(lru_node *n)
{
    return LRU_ENTRY(n, sr_table, lru);
}

/* Frees every table of a list (one the cache no longer holds, or the cache's
 * own when it goes). */
static void free_tables(lru_list *l)
{
    for (lru_node *n; (n = lru_oldest(l));) {
        lru_unlink(l, n);
        sr_table_free(table_of(n));
    }
}

void sr_table_cache_free(sr_table_cache *c)
{
    if (!c)
        return;
    free_tables(&c->held);
    pthread_cond_destroy(&c->done);
    pthread_mutex_destroy(&c->lock);
    free(c);
}

void sr_table_cache_get_stats(sr_table_cache *c, sr_table_cache_stats *out)
{
    pthread_mutex_lock(&c->lock);
    *out = c->stats;
    pthread_mutex_unlock(&c->lock);
}

static sr_table *find_held(sr_table_cache *c, const sr_table_spec *spec)
{
    for (lru_node *n = c->held.newest; n; n = n->older)
        if (spec_equal(&table_of(n)->spec, spec))
            return table_of(n);
    return NULL;
}

static pending *find_pending(sr_table_cache *c, const sr_table_spec *spec)
{
    for (pending *p = c->building; p; p = p->next)
        if (spec_equal(&p->spec, spec))
            return p;
    return NULL;
}

/* Drops least recently used tables, never keep, until the held bytes fit.
 * The dropped tables nobody uses go to doomed, for the caller to free
 * outside the lock; a dropped table still in use is freed by its last
 * release. */
static void evict_to_fit(sr_table_cache *c, const sr_table *keep, lru_list *doomed)
{
    for (lru_node *n; c->stats.bytes > c->max_bytes && (n = lru_oldest(&c->held)) && n != &keep->lru;) {
        sr_table *t = table_of(n);
        lru_unlink(&c->held, n);
        t->cached = 0;
        c->stats.bytes -= t->info.bytes;
        c->stats.tables--;
        c->stats.evictions++;
        if (t->refs == 0)
            lru_push_newest(doomed, n);
    }
}

sr_status sr_table_acquire(sr_table_cache *c, const sr_table_spec *spec, int threads, const sr_table **table,
                           int *built, sr_error *err)
{
    *table = NULL;
    if (built)
        *built = 0;
    if (!c) {
        sr_table *t;
        sr_status st = sr_table_build(spec, threads, &t, err);
        if (st == SR_OK) {
            *table = t;
            if (built)
                *built = 1;
        }
        return st;
    }
    pthread_mutex_lock(&c->lock);
    c->stats.lookups++;
    for (;;) {
        sr_table *t = find_held(c, spec);
        if (t) {
            lru_touch(&c->held, &t->lru);
            t->refs++;
            c->stats.hits++;
            pthread_mutex_unlock(&c->lock);
            *table = t;
            return SR_OK;
        }
        if (!find_pending(c, spec))
            break;
        pthread_cond_wait(&c->done, &c->lock); /* someone is building it: wait, then look again */
    }
    pending *p = malloc(sizeof *p);
    if (!p) {
        pthread_mutex_unlock(&c->lock);
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory in the table cache");
    }
    p->spec = *spec;
    p->next = c->building;
    c->building = p;
    pthread_mutex_unlock(&c->lock);

    sr_table *t = NULL;
    sr_status st = sr_table_build(spec, threads, &t, err);

    lru_list doomed = {0};
    pthread_mutex_lock(&c->lock);
    for (pending **pp = &c->building; *pp; pp = &(*pp)->next)
        if (*pp == p) {
            *pp = p->next;
            break;
        }
    free(p);
    if (st == SR_OK) {
        c->stats.builds++;
        t->refs = 1;
        if (t->info.bytes <= c->max_bytes) {
            lru_push_newest(&c->held, &t->lru);
            t->cached = 1;
            c->stats.bytes += t->info.bytes;
            c->stats.tables++;
            evict_to_fit(c, t, &doomed);
        }
    }
    pthread_cond_broadcast(&c->done);
    pthread_mutex_unlock(&c->lock);
    free_tables(&doomed);
    if (st == SR_OK) {
        *table = t;
        if (built)
            *built = 1;
    }
    return st;
}

void sr_table_release(sr_table_cache *c, const sr_table *table)
{
    sr_table *t = (sr_table *)table; /* the cache's own object, handed out const */
    if (!t)
        return;
    if (!c) {
        sr_table_free(t);
        return;
    }
    pthread_mutex_lock(&c->lock);
    int last = --t->refs == 0 && !t->cached;
    pthread_mutex_unlock(&c->lock);
    if (last)
        sr_table_free(t);
}
