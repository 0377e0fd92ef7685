/* cache.c — the PNG cache: a chained hash table over the render key plus an
 * LRU list (lru.h), under one mutex; bytes are counted against
 * max_bytes and the least recently used entries leave first. Must not: hold
 * the mutex while copying or freeing large buffers it does not have to.
 */
#include "cache.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "lru.h"

#define N_BUCKETS 1024

struct srv_png {
    atomic_int refs;
    char *key;      /* NULL: not in a cache */
    uint64_t hash;
    sr_bytes bytes;
    double render_ms;
    sr_render_stats stats;
    srv_png *next_in_bucket;
    lru_node lru; /* in the cache's list while cached */
};

struct srv_cache {
    pthread_mutex_t lock;
    size_t max_bytes, bytes;
    long entries;
    srv_png *buckets[N_BUCKETS];
    lru_list lru; /* most recently used first */
};

srv_cache *cache_new(size_t max_bytes)
{
    srv_cache *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    if (pthread_mutex_init(&c->lock, NULL) != 0) {
        free(c);
        return NULL;
    }
    c->max_bytes = max_bytes;
    return c;
}

void png_retain(srv_png *p) { atomic_fetch_add(&p->refs, 1); }

void png_release(srv_png *p)
{
    if (!p || atomic_fetch_sub(&p->refs, 1) != 1)
        return;
    free(p->key);
    free(p->bytes.data);
    free(p);
}

const uint8_t *png_data(const srv_png *p) { return p->bytes.data; }
size_t png_size(const srv_png *p) { return p->bytes.len; }

const char *png_content_type(const srv_png *p)
{
    const uint8_t *b = p->bytes.data;
    return p->bytes.len >= 12 && memcmp(b, "RIFF", 4) == 0 && memcmp(b + 8, "WEBP", 4) == 0 ? "image/webp"
                                                                                             : "image/png";
}
double png_render_ms(const srv_png *p) { return p->render_ms; }
const sr_render_stats *png_stats(const srv_png *p) { return &p->stats; }

srv_png *png_new(sr_bytes *png, double render_ms, const sr_render_stats *stats)
{
    srv_png *p = calloc(1, sizeof *p);
    if (!p) {
        free(png->data);
        memset(png, 0, sizeof *png);
        return NULL;
    }
    atomic_init(&p->refs, 1);
    p->bytes = *png;
    memset(png, 0, sizeof *png);
    p->render_ms = render_ms;
    if (stats)
        p->stats = *stats;
    return p;
}

/* Unlinks e from the LRU list and its bucket; the caller drops the cache's reference. */
static void unlink_entry(srv_cache *c, srv_png *e)
{
    srv_png **pp = &c->buckets[e->hash % N_BUCKETS];
    while (*pp && *pp != e)
        pp = &(*pp)->next_in_bucket;
    if (*pp)
        *pp = e->next_in_bucket;
    lru_unlink(&c->lru, &e->lru);
    e->next_in_bucket = NULL;
    c->bytes -= e->bytes.len;
    c->entries--;
}

/* The least recently used entry, or NULL. */
static srv_png *oldest(srv_cache *c)
{
    lru_node *n = lru_oldest(&c->lru);
    return n ? LRU_ENTRY(n, srv_png, lru) : NULL;
}

void cache_free(srv_cache *c)
{
    if (!c)
        return;
    for (srv_png *e; (e = oldest(c));) {
        unlink_entry(c, e);
        png_release(e);
    }
    pthread_mutex_destroy(&c->lock);
    free(c);
}

static srv_png *find(srv_cache *c, const char *key, uint64_t hash)
{
    for (srv_png *e = c->buckets[hash % N_BUCKETS]; e; e = e->next_in_bucket)
        if (e->hash == hash && strcmp(e->key, key) == 0)
            return e;
    return NULL;
}

srv_png *cache_get(srv_cache *c, const char *key, uint64_t hash)
{
    if (!c || c->max_bytes == 0)
        return NULL;
    pthread_mutex_lock(&c->lock);
    srv_png *e = find(c, key, hash);
    if (e) {
        png_retain(e);
        lru_touch(&c->lru, &e->lru);
    }
    pthread_mutex_unlock(&c->lock);
    return e;
}

srv_png *cache_put(srv_cache *c, const char *key, uint64_t hash, sr_bytes *png, double render_ms,
                   const sr_render_stats *stats)
{
    srv_png *p = png_new(png, render_ms, stats);
    if (!p || !c || p->bytes.len > c->max_bytes)
        return p;
    p->key = strdup(key);
    p->hash = hash;
    if (!p->key)
        return p;
    srv_png *evicted = NULL;
    pthread_mutex_lock(&c->lock);
    srv_png *old = find(c, key, hash); /* rendered twice at once: keep the newer */
    if (old) {
        unlink_entry(c, old);
        old->next_in_bucket = evicted;
        evicted = old;
    }
    for (srv_png *e; c->bytes + p->bytes.len > c->max_bytes && (e = oldest(c));) {
        unlink_entry(c, e);
        e->next_in_bucket = evicted;
        evicted = e;
    }
    png_retain(p); /* the cache's reference */
    srv_png **bucket = &c->buckets[hash % N_BUCKETS];
    p->next_in_bucket = *bucket;
    *bucket = p;
    lru_push_newest(&c->lru, &p->lru);
    c->bytes += p->bytes.len;
    c->entries++;
    pthread_mutex_unlock(&c->lock);
    while (evicted) { /* free outside the lock */
        srv_png *next = evicted->next_in_bucket;
        png_release(evicted);
        evicted = next;
    }
    return p;
}

void cache_usage(srv_cache *c, long *bytes, long *entries)
{
    pthread_mutex_lock(&c->lock);
    *bytes = (long)c->bytes;
    *entries = c->entries;
    pthread_mutex_unlock(&c->lock);
}
