/* Telemetry queue: a byte ring of whole packets, each stored as a 4-byte
 * big-endian length and its bytes. Caller-owned storage, no allocation; a
 * packet is queued whole or not at all, and comes out in the order queued. */
#ifndef HDA_LINK_TXQ_H
#define HDA_LINK_TXQ_H

#include <stddef.h>
#include <stdint.h>

#define HDA_TXQ_LEN_BYTES 4u /**< length prefix of each queued packet */

typedef struct hda_txq {
    uint8_t *buf;
    size_t cap;   /**< bytes of buf */
    size_t head;  /**< offset of the oldest byte */
    size_t used;  /**< bytes queued, prefixes included */
    size_t count; /**< packets queued */
} hda_txq_t;

/** cap must hold at least one 1-byte packet. HDA_OK, HDA_ERR_NULL or HDA_ERR_RANGE. */
int hda_txq_init(hda_txq_t *q, uint8_t *buf, size_t cap);

/** 1 when a packet of n bytes can be queued now, else 0. */
int hda_txq_room(const hda_txq_t *q, size_t n);

/** Queue a packet of n (1..cap - 4) bytes: HDA_OK, HDA_ERR_NULL, HDA_ERR_LENGTH
 *  (n = 0 or larger than the whole queue) or HDA_ERR_OVERFLOW (no room now). */
int hda_txq_put(hda_txq_t *q, const uint8_t *p, size_t n);

/** Take the oldest packet into out (cap bytes): HDA_OK with *n set, HDA_ERR_STATE when
 *  empty, HDA_ERR_OVERFLOW when it is longer than cap (it is dropped). */
int hda_txq_get(hda_txq_t *q, uint8_t *out, size_t cap, size_t *n);

/** Packets queued (0 for NULL). */
size_t hda_txq_count(const hda_txq_t *q);

#endif
