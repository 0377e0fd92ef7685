/* lru.h — an intrusive doubly linked list kept in order of use, most
 * recently used first: an entry embeds an lru_node and is linked, moved to
 * the front, unlinked and evicted from the oldest end in O(1). Owns the
 * links only: never allocates, frees or locks (its owner's mutex guards a
 * list), and knows nothing of what it links. Private to the core and the
 * server (symray_util): no public header includes it.
 */
#ifndef SR_UTIL_LRU_H
#define SR_UTIL_LRU_H

#include <stddef.h>

typedef struct lru_node {
    struct lru_node *newer, *older; /* NULL at the ends (and when not linked) */
} lru_node;

typedef struct {
    lru_node *newest, *oldest; /* NULL, NULL: empty (a zeroed list is empty) */
} lru_list;

/* The entry of type `type` whose member `member` is node (not NULL). */
#define LRU_ENTRY(node, type, member) ((type *)(void *)((char *)(node)-offsetof(type, member)))

/* Links n, which is in no list, as the most recently used. */
void lru_push_newest(lru_list *l, lru_node *n);

/* Unlinks n from l; its links are NULL after. */
void lru_unlink(lru_list *l, lru_node *n);

/* Marks n, which is in l, as the most recently used. */
void lru_touch(lru_list *l, lru_node *n);

/* The least recently used node, or NULL when l is empty; walk toward the
 * newest with node->newer, or from l->newest toward the oldest with
 * node->older. */
static inline lru_node *lru_oldest(const lru_list *l)
{
    return l->oldest;
}

#endif
