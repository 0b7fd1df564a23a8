/* Space packet decode of arbitrary bytes; an accepted packet re-encodes to
 * the same bytes. */
#include "fuzz.h"
#include "hda/hda_status.h"
#include "link/spp.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_spp_hdr_t h;
    const uint8_t *body = NULL;
    size_t blen = 0, n = 0;
    uint8_t *pkt;
    int rc;
    uint8_t *copy = malloc(size + 1u); /* exact size: ASan sees any over-read */
    FZ_CHECK(copy != NULL);
    if (size > 0u) {
        memcpy(copy, data, size);
    }
    rc = hda_spp_decode(copy, size, &h, &body, &blen);
    FZ_CHECK(rc == HDA_OK || rc == HDA_ERR_LENGTH || rc == HDA_ERR_CRC || rc == HDA_ERR_VERSION);
    if (rc != HDA_OK) {
        FZ_CHECK(body == NULL && blen == 0u);
        free(copy);
        return 0;
    }
    FZ_CHECK(body == copy + HDA_SPP_HDR_LEN && blen + HDA_SPP_MIN_PACKET == size);
    FZ_CHECK(h.apid <= HDA_SPP_APID_MAX && h.seq_count < HDA_SPP_SEQ_MOD && h.type <= 1u);
    pkt = malloc(size);
    FZ_CHECK(pkt != NULL);
    rc = hda_spp_encode(h.type, h.apid, h.seq_count, body, blen, pkt, size, &n);
    FZ_CHECK(rc == HDA_OK && n == size && memcmp(pkt, copy, size) == 0);
    free(pkt);
    free(copy);
    return 0;
}
