/* Telemetry queue: a ring of length-prefixed packets (txq.h). */
#include <string.h>

#include "hda/hda_status.h"
#include "link/txq.h"
#include "link/wire.h"

int hda_txq_init(hda_txq_t *q, uint8_t *buf, size_t cap)
{
    if (q == NULL || buf == NULL) {
        return HDA_ERR_NULL;
    }
    if (cap < HDA_TXQ_LEN_BYTES + 1u) {
        return HDA_ERR_RANGE;
    }
    q->buf = buf;
    q->cap = cap;
    q->head = 0u;
    q->used = 0u;
    q->count = 0u;
    return HDA_OK;
}

int hda_txq_room(const hda_txq_t *q, size_t n)
{
    if (q == NULL || q->buf == NULL || n == 0u) {
        return 0;
    }
    return q->cap - q->used >= HDA_TXQ_LEN_BYTES && q->cap - q->used - HDA_TXQ_LEN_BYTES >= n;
}

/* Copy n bytes into the ring at offset pos (mod cap), at most two segments. */
static void ring_write(hda_txq_t *q, size_t pos, const uint8_t *p, size_t n)
{
    size_t first = q->cap - pos;
    if (first > n) {
        first = n;
    }
    memcpy(q->buf + pos, p, first);
    if (n > first) {
        memcpy(q->buf, p + first, n - first);
    }
}

static void ring_read(const hda_txq_t *q, size_t pos, uint8_t *p, size_t n)
{
    size_t first = q->cap - pos;
    if (first > n) {
        first = n;
    }
    memcpy(p, q->buf + pos, first);
    if (n > first) {
        memcpy(p + first, q->buf, n - first);
    }
}

int hda_txq_put(hda_txq_t *q, const uint8_t *p, size_t n)
{
    uint8_t len[HDA_TXQ_LEN_BYTES];
    size_t tail;
    if (q == NULL || q->buf == NULL || p == NULL) {
        return HDA_ERR_NULL;
    }
    if (n == 0u || n > q->cap - HDA_TXQ_LEN_BYTES || n > 0xFFFFFFFFu) {
        return HDA_ERR_LENGTH;
    }
    if (!hda_txq_room(q, n)) {
        return HDA_ERR_OVERFLOW;
    }
    hda_put_be32(len, (uint32_t)n);
    tail = (q->head + q->used) % q->cap;
    ring_write(q, tail, len, sizeof len);
    tail = (tail + HDA_TXQ_LEN_BYTES) % q->cap;
    ring_write(q, tail, p, n);
    q->used += HDA_TXQ_LEN_BYTES + n;
    q->count++;
    return HDA_OK;
}

int hda_txq_get(hda_txq_t *q, uint8_t *out, size_t cap, size_t *n)
{
    uint8_t len[HDA_TXQ_LEN_BYTES];
    size_t m, body;
    if (q == NULL || q->buf == NULL || out == NULL || n == NULL) {
        return HDA_ERR_NULL;
    }
    *n = 0u;
    if (q->count == 0u || q->used < HDA_TXQ_LEN_BYTES) {
        return HDA_ERR_STATE;
    }
    ring_read(q, q->head, len, sizeof len);
    m = hda_get_be32(len);
    if (m > q->used - HDA_TXQ_LEN_BYTES) {
        /* cannot happen through hda_txq_put: the ring is inconsistent, empty it */
        q->head = 0u;
        q->used = 0u;
        q->count = 0u;
        return HDA_ERR_STATE;
    }
    body = (q->head + HDA_TXQ_LEN_BYTES) % q->cap;
    if (m <= cap) {
        ring_read(q, body, out, m);
    }
    q->head = (body + m) % q->cap;
    q->used -= HDA_TXQ_LEN_BYTES + m;
    q->count--;
    if (m > cap) {
        return HDA_ERR_OVERFLOW;
    }
    *n = m;
    return HDA_OK;
}

size_t hda_txq_count(const hda_txq_t *q) { return (q == NULL) ? 0u : q->count; }
