/* CCSDS Space Packet (CCSDS 133.0-B-2) primary header and the CRC-32C error
 * control field used by every hda packet (docs/icd.md section 2).
 *
 *   bits  0-2  version (0)       3 type (1 = telecommand, 0 = telemetry)
 *         4    secondary header flag (0)   5-15 APID (11 bits)
 *   bits 16-17 sequence flags (3 = unsegmented)  18-31 sequence count (14 bits)
 *   bits 32-47 packet data length = bytes of the data field - 1
 * The data field is the message body followed by the CRC-32C (big-endian) of
 * the header and the body. */
#ifndef HDA_LINK_SPP_H
#define HDA_LINK_SPP_H

#include <stddef.h>
#include <stdint.h>

#define HDA_SPP_HDR_LEN 6u
#define HDA_SPP_CRC_LEN 4u
/** Largest data field the 16-bit length allows. */
#define HDA_SPP_MAX_DATA 65536u
#define HDA_SPP_MAX_PACKET (HDA_SPP_HDR_LEN + HDA_SPP_MAX_DATA)
#define HDA_SPP_MAX_BODY (HDA_SPP_MAX_DATA - HDA_SPP_CRC_LEN)
#define HDA_SPP_MIN_PACKET (HDA_SPP_HDR_LEN + HDA_SPP_CRC_LEN)
#define HDA_SPP_APID_MAX 0x7FFu
#define HDA_SPP_SEQ_MOD 16384u
#define HDA_SPP_SEQ_UNSEGMENTED 3u
#define HDA_SPP_TYPE_TM 0u
#define HDA_SPP_TYPE_TC 1u

typedef struct hda_spp_hdr {
    uint8_t version;    /**< 0 */
    uint8_t type;       /**< HDA_SPP_TYPE_TC / _TM */
    uint8_t sec_hdr;    /**< 0 (no secondary header) */
    uint8_t seq_flags;  /**< 3 */
    uint16_t apid;      /**< 0..0x7FF */
    uint16_t seq_count; /**< 0..16383 */
    uint32_t data_len;  /**< data field bytes (body + CRC), 1..65536 */
} hda_spp_hdr_t;

/** Encode header + body + CRC-32C into out. Returns HDA_OK, HDA_ERR_NULL,
 *  HDA_ERR_RANGE (apid/type/seq), HDA_ERR_LENGTH (body too long) or HDA_ERR_OVERFLOW (cap). */
int hda_spp_encode(uint8_t type, uint16_t apid, uint16_t seq_count, const uint8_t *body, size_t body_len,
                   uint8_t *out, size_t cap, size_t *out_len);

/** Parse the 6 header bytes (no checks beyond field extraction). */
void hda_spp_parse_hdr(const uint8_t *p, hda_spp_hdr_t *h);

/** Check and decode a whole packet of n bytes. Checks in order: n >= 10 and
 *  n == 6 + length + 1 (HDA_ERR_LENGTH), CRC (HDA_ERR_CRC), version 0, no
 *  secondary header, unsegmented (HDA_ERR_VERSION). On success body points
 *  into pkt. h is filled whenever n >= 6. */
int hda_spp_decode(const uint8_t *pkt, size_t n, hda_spp_hdr_t *h, const uint8_t **body, size_t *body_len);

#endif
