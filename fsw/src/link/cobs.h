/* Consistent Overhead Byte Stuffing (Cheshire & Baker 1999) with a 0x00 frame
 * delimiter. On the wire a frame is COBS(packet) followed by one 0x00; empty
 * frames (consecutive delimiters) are ignored, so a sender may also lead each
 * frame with a 0x00 to flush a receiver after line noise.
 *
 * The decoder is an incremental byte state machine over a caller-owned
 * buffer: it resynchronises at the next 0x00 after any error (a code byte
 * pointing past the delimiter, or a frame longer than the buffer). */
#ifndef HDA_LINK_COBS_H
#define HDA_LINK_COBS_H

#include <stddef.h>
#include <stdint.h>

/** Worst-case encoded size of n bytes (without the delimiter). */
#define HDA_COBS_MAX_ENCODED(n) ((n) + (n) / 254u + 1u)

/** Encode n bytes of src into dst (no delimiter appended). dst must not overlap src.
 *  Returns HDA_OK, HDA_ERR_NULL or HDA_ERR_OVERFLOW. */
int hda_cobs_encode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len);

/** One-shot decode of an encoded frame without its delimiter (HDA_ERR_FRAMING on
 *  a zero byte or a truncated block). */
int hda_cobs_decode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len);

typedef struct hda_cobs_dec {
    uint8_t *buf;        /**< decoded frame (caller-owned) */
    size_t cap;
    size_t len;          /**< bytes decoded so far / frame length when ready */
    uint8_t left;        /**< data bytes left in the current block */
    uint8_t code;        /**< code byte of the current block */
    uint8_t pending_zero;/**< a zero is owed before the next block */
    uint8_t discarding;  /**< error seen: drop bytes until the delimiter */
    uint8_t in_frame;    /**< at least one byte of a frame seen */
    uint32_t frames;     /**< frames delivered */
    uint32_t err_framing;/**< frames dropped: bad COBS structure */
    uint32_t err_overflow;/**< frames dropped: longer than cap */
    uint32_t empty;      /**< empty frames ignored */
} hda_cobs_dec_t;

void hda_cobs_dec_init(hda_cobs_dec_t *d, uint8_t *buf, size_t cap);
/** Drop any partial frame (e.g. after a timeout). */
void hda_cobs_dec_reset(hda_cobs_dec_t *d);
/** 1 when a partial frame is held. */
int hda_cobs_dec_busy(const hda_cobs_dec_t *d);
/**
 * Feed one byte. Returns 1 when a frame is complete (d->buf, d->len, valid
 * until the next call), 0 when more bytes are needed, HDA_ERR_FRAMING or
 * HDA_ERR_OVERFLOW once per dropped frame (at the delimiter for framing errors,
 * at the first excess byte for overflow).
 */
int hda_cobs_dec_byte(hda_cobs_dec_t *d, uint8_t b);

#endif
