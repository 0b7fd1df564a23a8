/* COBS encoder and incremental decoder. */
#include "hda/hda_status.h"
#include "link/cobs.h"

int hda_cobs_encode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len)
{
    size_t i;
    size_t code_pos = 0;
    size_t o = 1;
    uint8_t code = 1;
    if (dst == NULL || out_len == NULL || (src == NULL && n > 0u)) {
        return HDA_ERR_NULL;
    }
    if (cap < HDA_COBS_MAX_ENCODED(n)) {
        return HDA_ERR_OVERFLOW;
    }
    for (i = 0; i < n; i++) {
        if (src[i] == 0u) {
            dst[code_pos] = code;
            code_pos = o++;
            code = 1;
        } else {
            dst[o++] = src[i];
            code++;
            if (code == 0xFFu) {
                dst[code_pos] = code;
                code_pos = o++;
                code = 1;
            }
        }
    }
    dst[code_pos] = code;
    *out_len = o;
    return HDA_OK;
}

int hda_cobs_decode(const uint8_t *src, size_t n, uint8_t *dst, size_t cap, size_t *out_len)
{
    size_t i = 0;
    size_t o = 0;
    if (src == NULL || dst == NULL || out_len == NULL) {
        return HDA_ERR_NULL;
    }
    while (i < n) {
        uint8_t code = src[i++];
        uint8_t k;
        if (code == 0u) {
            return HDA_ERR_FRAMING;
        }
        for (k = 1; k < code; k++) {
            if (i >= n || src[i] == 0u) {
                return HDA_ERR_FRAMING;
            }
            if (o >= cap) {
                return HDA_ERR_OVERFLOW;
            }
            dst[o++] = src[i++];
        }
        if (code != 0xFFu && i < n) {
            if (o >= cap) {
                return HDA_ERR_OVERFLOW;
            }
            dst[o++] = 0u;
        }
    }
    *out_len = o;
    return HDA_OK;
}

void hda_cobs_dec_reset(hda_cobs_dec_t *d)
{
    d->len = 0;
    d->left = 0;
    d->code = 0;
    d->pending_zero = 0;
    d->discarding = 0;
    d->in_frame = 0;
}

void hda_cobs_dec_init(hda_cobs_dec_t *d, uint8_t *buf, size_t cap)
{
    d->buf = buf;
    d->cap = (buf != NULL) ? cap : 0u;
    d->frames = 0;
    d->err_framing = 0;
    d->err_overflow = 0;
    d->empty = 0;
    hda_cobs_dec_reset(d);
}

int hda_cobs_dec_busy(const hda_cobs_dec_t *d) { return d->in_frame != 0u; }

static int put(hda_cobs_dec_t *d, uint8_t b)
{
    if (d->len >= d->cap) {
        d->discarding = 1;
        d->err_overflow++;
        return HDA_ERR_OVERFLOW;
    }
    d->buf[d->len++] = b;
    return 0;
}

int hda_cobs_dec_byte(hda_cobs_dec_t *d, uint8_t b)
{
    if (b == 0u) {
        int rc;
        if (d->discarding) {
            hda_cobs_dec_reset(d); /* the error was already reported */
            return 0;
        }
        if (!d->in_frame) {
            d->empty++;
            return 0;
        }
        if (d->left != 0u) {
            d->err_framing++;
            hda_cobs_dec_reset(d);
            return HDA_ERR_FRAMING;
        }
        d->frames++;
        rc = 1;
        /* Keep d->len for the caller; the next byte starts a new frame. */
        d->left = 0;
        d->code = 0;
        d->pending_zero = 0;
        d->in_frame = 0;
        return rc;
    }
    if (!d->in_frame) {
        /* First byte of a new frame: the previous frame (if any) was consumed. */
        d->len = 0;
        d->in_frame = 1;
    }
    if (d->discarding) {
        return 0;
    }
    if (d->left == 0u) {
        /* A code byte. */
        if (d->pending_zero) {
            d->pending_zero = 0;
            if (put(d, 0u) != 0) {
                return HDA_ERR_OVERFLOW;
            }
        }
        d->code = b;
        d->left = (uint8_t)(b - 1u);
        if (d->left == 0u && b != 0xFFu) {
            d->pending_zero = 1;
        }
        return 0;
    }
    if (put(d, b) != 0) {
        return HDA_ERR_OVERFLOW;
    }
    d->left--;
    if (d->left == 0u && d->code != 0xFFu) {
        d->pending_zero = 1;
    }
    return 0;
}
