/* test_lru.c — the intrusive LRU list (src/util/lru.h) that the table cache
 * and the PNG cache share: the least recently pushed or touched entry is the
 * oldest, unlinking works at either end and in the middle, and an entry
 * finds its way back from its node.
 */
#include "check.h"
#include "lru.h"

typedef struct {
    int id;
    lru_node node;
} entry;

/* Entries 1..n pushed in that order onto an empty list. */
static void push_all(lru_list *l, entry *e, int n)
{
    for (int i = 0; i < n; i++) {
        e[i].id = i + 1;
        lru_push_newest(l, &e[i].node);
    }
}

/* The ids from the newest to the oldest, as a number (1, 2, 3 -> 123); and
 * the same walked back from the oldest must agree. */
static int order(const lru_list *l)
{
    int fwd = 0, back = 0, scale = 1;
    for (const lru_node *n = l->newest; n; n = n->older)
        fwd = fwd * 10 + LRU_ENTRY(n, entry, node)->id;
    for (const lru_node *n = lru_oldest(l); n; n = n->newer, scale *= 10)
        back += scale * LRU_ENTRY(n, entry, node)->id;
    return fwd == back ? fwd : -1;
}

TEST(the_oldest_is_the_first_pushed)
{
    entry e[3];
    lru_list l = {0};
    CHECK(lru_oldest(&l) == NULL);
    push_all(&l, e, 3);
    CHECK(order(&l) == 321);
    CHECK(LRU_ENTRY(lru_oldest(&l), entry, node) == &e[0]);
}

TEST(a_touched_entry_becomes_the_newest)
{
    entry e[3];
    lru_list l = {0};
    push_all(&l, e, 3);
    lru_touch(&l, &e[0].node); /* the oldest */
    CHECK(order(&l) == 132);
    lru_touch(&l, &e[2].node); /* from the middle */
    CHECK(order(&l) == 312);
    lru_touch(&l, &e[2].node); /* already the newest */
    CHECK(order(&l) == 312);
}

TEST(unlinking_at_either_end_and_in_the_middle_keeps_the_rest_in_order)
{
    entry e[4];
    lru_list l = {0};
    push_all(&l, e, 4);
    lru_unlink(&l, &e[2].node); /* middle */
    CHECK(order(&l) == 421);
    CHECK(e[2].node.newer == NULL && e[2].node.older == NULL);
    lru_unlink(&l, &e[3].node); /* newest */
    CHECK(order(&l) == 21);
    lru_unlink(&l, &e[0].node); /* oldest */
    CHECK(order(&l) == 2);
    lru_unlink(&l, &e[1].node); /* the last */
    CHECK(l.newest == NULL && l.oldest == NULL);
    lru_push_newest(&l, &e[2].node); /* an unlinked node can be linked again */
    CHECK(order(&l) == 3);
}

TEST(evicting_from_the_oldest_end_empties_the_list_in_order_of_use)
{
    entry e[3];
    lru_list l = {0};
    push_all(&l, e, 3);
    lru_touch(&l, &e[1].node);
    int evicted = 0;
    for (lru_node *n; (n = lru_oldest(&l));) {
        lru_unlink(&l, n);
        evicted = evicted * 10 + LRU_ENTRY(n, entry, node)->id;
    }
    CHECK(evicted == 132);
}

int main(void)
{
    RUN(the_oldest_is_the_first_pushed);
    RUN(a_touched_entry_becomes_the_newest);
    RUN(unlinking_at_either_end_and_in_the_middle_keeps_the_rest_in_order);
    RUN(evicting_from_the_oldest_end_empties_the_list_in_order_of_use);
    return CHECK_EXIT();
}
