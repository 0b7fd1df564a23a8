/* COBS: one-shot and incremental decoders on arbitrary bytes, against each
 * other and against the encoder (round trip). Byte 0 picks the buffer size. */
#include "fuzz.h"
#include "hda/hda_status.h"
#include "link/cobs.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    size_t cap, n = 0, i, frames = 0;
    uint8_t *buf, *one, *enc;
    hda_cobs_dec_t d;
    int rc;
    if (size < 1u) {
        return 0;
    }
    cap = (size_t)data[0] * 4u + 1u; /* 1 .. 1021 */
    data++;
    size--;
    buf = malloc(cap);
    one = malloc(cap);
    FZ_CHECK(buf != NULL && one != NULL);

    /* one-shot decode of the whole input as one encoded frame */
    rc = hda_cobs_decode(data, size, one, cap, &n);
    FZ_CHECK(rc == HDA_OK || rc == HDA_ERR_FRAMING || rc == HDA_ERR_OVERFLOW);
    if (rc == HDA_OK) {
        FZ_CHECK(n <= cap);
    }

    /* incremental decoder over the same bytes (delimiters split frames) */
    hda_cobs_dec_init(&d, buf, cap);
    for (i = 0; i < size; i++) {
        rc = hda_cobs_dec_byte(&d, data[i]);
        FZ_CHECK(rc == 0 || rc == 1 || rc == HDA_ERR_FRAMING || rc == HDA_ERR_OVERFLOW);
        FZ_CHECK(d.len <= cap);
        if (rc == 1) {
            frames++;
        }
    }
    FZ_CHECK(d.frames == frames);
    /* a delimiter-free input that decodes one-shot decodes the same incrementally */
    if (size > 0u && memchr(data, 0, size) == NULL) {
        size_t m = 0;
        int rc1 = hda_cobs_decode(data, size, one, cap, &m);
        rc = hda_cobs_dec_byte(&d, 0u);
        if (rc1 == HDA_OK) {
            FZ_CHECK(rc == 1 && d.len == m && memcmp(d.buf, one, m) == 0);
        }
    }

    /* round trip: encode the raw input, decode both ways */
    enc = malloc(HDA_COBS_MAX_ENCODED(size) + 1u);
    FZ_CHECK(enc != NULL);
    rc = hda_cobs_encode(data, size, enc, HDA_COBS_MAX_ENCODED(size), &n);
    FZ_CHECK(rc == HDA_OK && n <= HDA_COBS_MAX_ENCODED(size));
    FZ_CHECK(memchr(enc, 0, n) == NULL);
    {
        size_t m = 0;
        rc = hda_cobs_decode(enc, n, one, cap, &m);
        if (size <= cap) {
            FZ_CHECK(rc == HDA_OK && m == size && memcmp(one, data, size) == 0);
        } else {
            FZ_CHECK(rc == HDA_ERR_OVERFLOW);
        }
        hda_cobs_dec_init(&d, buf, cap);
        rc = 0;
        for (i = 0; i < n; i++) {
            rc = hda_cobs_dec_byte(&d, enc[i]);
            if (rc != 0) {
                break;
            }
        }
        if (size <= cap) {
            FZ_CHECK(rc == 0);
            rc = hda_cobs_dec_byte(&d, 0u);
            if (size == 0u) {
                FZ_CHECK(rc == 1 && d.len == 0u);
            } else {
                FZ_CHECK(rc == 1 && d.len == size && memcmp(d.buf, data, size) == 0);
            }
        } else {
            FZ_CHECK(rc == HDA_ERR_OVERFLOW);
        }
    }
    free(enc);
    free(one);
    free(buf);
    return 0;
}
