/* CCSDS Space Packet encode / decode with a CRC-32C error control field. */
#include <string.h>

#include "hda/hda_status.h"
#include "link/crc.h"
#include "link/spp.h"
#include "link/wire.h"

int hda_spp_encode(uint8_t type, uint16_t apid, uint16_t seq_count, const uint8_t *body, size_t body_len,
                   uint8_t *out, size_t cap, size_t *out_len)
{
    size_t total;
    uint32_t crc;
    uint32_t len_field;
    if (out == NULL || out_len == NULL || (body == NULL && body_len > 0u)) {
        return HDA_ERR_NULL;
    }
    if (type > 1u || apid > HDA_SPP_APID_MAX || seq_count >= HDA_SPP_SEQ_MOD) {
        return HDA_ERR_RANGE;
    }
    if (body_len > HDA_SPP_MAX_BODY) {
        return HDA_ERR_LENGTH;
    }
    total = HDA_SPP_HDR_LEN + body_len + HDA_SPP_CRC_LEN;
    if (total > cap) {
        return HDA_ERR_OVERFLOW;
    }
    len_field = (uint32_t)(body_len + HDA_SPP_CRC_LEN - 1u);
    hda_put_be16(out, (uint16_t)(((uint32_t)type << 12) | apid));
    hda_put_be16(out + 2, (uint16_t)((HDA_SPP_SEQ_UNSEGMENTED << 14) | seq_count));
    hda_put_be16(out + 4, (uint16_t)len_field);
    if (body_len > 0u) {
        memmove(out + HDA_SPP_HDR_LEN, body, body_len);
    }
    crc = hda_crc32c(out, HDA_SPP_HDR_LEN + body_len);
    hda_put_be32(out + HDA_SPP_HDR_LEN + body_len, crc);
    *out_len = total;
    return HDA_OK;
}

void hda_spp_parse_hdr(const uint8_t *p, hda_spp_hdr_t *h)
{
    uint16_t w0 = hda_get_be16(p);
    uint16_t w1 = hda_get_be16(p + 2);
    h->version = (uint8_t)(w0 >> 13);
    h->type = (uint8_t)((w0 >> 12) & 1u);
    h->sec_hdr = (uint8_t)((w0 >> 11) & 1u);
    h->apid = (uint16_t)(w0 & HDA_SPP_APID_MAX);
    h->seq_flags = (uint8_t)(w1 >> 14);
    h->seq_count = (uint16_t)(w1 & 0x3FFFu);
    h->data_len = (uint32_t)hda_get_be16(p + 4) + 1u;
}

int hda_spp_decode(const uint8_t *pkt, size_t n, hda_spp_hdr_t *h, const uint8_t **body, size_t *body_len)
{
    uint32_t crc_rx, crc;
    size_t blen;
    if (pkt == NULL || h == NULL || body == NULL || body_len == NULL) {
        return HDA_ERR_NULL;
    }
    *body = NULL;
    *body_len = 0;
    memset(h, 0, sizeof *h);
    if (n < HDA_SPP_HDR_LEN) {
        return HDA_ERR_LENGTH;
    }
    hda_spp_parse_hdr(pkt, h);
    if (n < HDA_SPP_MIN_PACKET || n != HDA_SPP_HDR_LEN + (size_t)h->data_len) {
        return HDA_ERR_LENGTH;
    }
    blen = n - HDA_SPP_HDR_LEN - HDA_SPP_CRC_LEN;
    crc_rx = hda_get_be32(pkt + HDA_SPP_HDR_LEN + blen);
    crc = hda_crc32c(pkt, HDA_SPP_HDR_LEN + blen);
    if (crc != crc_rx) {
        return HDA_ERR_CRC;
    }
    if (h->version != 0u || h->sec_hdr != 0u || h->seq_flags != HDA_SPP_SEQ_UNSEGMENTED) {
        return HDA_ERR_VERSION;
    }
    *body = pkt + HDA_SPP_HDR_LEN;
    *body_len = blen;
    return HDA_OK;
}
