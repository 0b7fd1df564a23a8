/* hda message codecs (docs/icd.md section 4): bodies of the space packets,
 * big-endian, field by field. Every decoder checks the exact body length and
 * returns HDA_ERR_MSG on any mismatch; it never reads out of bounds. */
#ifndef HDA_LINK_MSG_H
#define HDA_LINK_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "hda/hda.h"
#include "link/wire.h"

/* Telecommands (ground -> FSW, packet type 1). */
#define HDA_APID_CONFIGURE 0x100u
#define HDA_APID_RESET 0x101u
#define HDA_APID_FRAME 0x102u
#define HDA_APID_FINISH_DEM 0x103u
#define HDA_APID_RUN_HAA 0x104u
#define HDA_APID_LOAD_DEM 0x105u
#define HDA_APID_MAP_REQUEST 0x106u
#define HDA_APID_STATUS_REQUEST 0x107u
#define HDA_APID_SHUTDOWN 0x108u
/* Telemetry (FSW -> ground, packet type 0). */
#define HDA_APID_ACK 0x200u
#define HDA_APID_POSE 0x201u
#define HDA_APID_SITES 0x202u
#define HDA_APID_MAP_TILE 0x203u
#define HDA_APID_STATUS 0x204u
#define HDA_APID_REJECT 0x205u

/* Range encodings of a frame message. */
#define HDA_RANGE_U16 1u  /**< uint16 counts, range = count * scale, 0 = no return */
#define HDA_RANGE_U32 2u  /**< uint32 counts, same rule */
#define HDA_RANGE_F32 3u  /**< IEEE binary32 metres (scale ignored) */

/* Maps of the downlink. */
#define HDA_MAP_DEM 1u       /**< float32, m, NaN = no data */
#define HDA_MAP_DEM_RAW 2u   /**< float32, back-projected before the inverse filter */
#define HDA_MAP_CONF 3u      /**< uint16 hits */
#define HDA_MAP_CLASS 4u     /**< uint8 HDA_CLASS_* bits */
#define HDA_MAP_SAFE 5u      /**< uint8 HDA_SAFE_* */
#define HDA_MAP_DEFAULT_TILE_BYTES 16384u

#define HDA_MSG_CONFIG_LEN 252u
#define HDA_MSG_FRAME_HDR_LEN 88u
#define HDA_MSG_HAA_LEN 144u
#define HDA_MSG_POSE_LEN 420u
#define HDA_MSG_SITES_HDR_LEN 64u
#define HDA_MSG_SITE_LEN 76u
#define HDA_MSG_MAP_REQ_LEN 8u
#define HDA_MSG_MAP_TILE_HDR_LEN 16u
#define HDA_MSG_LOAD_DEM_HDR_LEN 12u
#define HDA_MSG_ACK_LEN 12u
#define HDA_MSG_REJECT_LEN 12u
#define HDA_MSG_RESET_LEN 4u

/* Status counters, in this order on the wire (u32 each). */
enum hda_fsw_counter {
    HDA_CNT_RX_BYTES = 0,
    HDA_CNT_RX_PACKETS,   /**< packets accepted (CRC, length, APID, body all good) */
    HDA_CNT_TX_PACKETS,
    HDA_CNT_CMD_OK,       /**< commands executed with status >= 0 */
    HDA_CNT_CMD_ERR,      /**< commands executed, library returned an error */
    HDA_CNT_REJ_CRC,      /**< rejected: CRC mismatch */
    HDA_CNT_REJ_LENGTH,   /**< rejected: length field inconsistent / oversize */
    HDA_CNT_REJ_APID,     /**< rejected: unknown APID or telemetry type */
    HDA_CNT_REJ_FRAMING,  /**< rejected: COBS / SLCAN / ISO-TP framing */
    HDA_CNT_REJ_OVERFLOW, /**< rejected: frame longer than the receive buffer */
    HDA_CNT_REJ_SEQUENCE, /**< rejected: ISO-TP SN or frame row order */
    HDA_CNT_REJ_VERSION,  /**< rejected: version / secondary header / segmentation flags */
    HDA_CNT_REJ_MSG,      /**< rejected: body malformed for its APID */
    HDA_CNT_REJ_TIMEOUT,  /**< partial packet abandoned after a timeout */
    HDA_CNT_SEQ_GAPS,     /**< telecommand sequence count jumps (packets lost upstream) */
    HDA_CNT_TX_DROPS,     /**< telemetry dropped: queue full */
    HDA_CNT_CAN_FRAMES,   /**< CAN frames received */
    HDA_CNT_SLCAN_CMDS,   /**< SLCAN command lines answered */
    HDA_CNT_N
};
#define HDA_MSG_STATUS_LEN (40u + 4u * (uint32_t)HDA_CNT_N)

typedef struct hda_msg_frame_hdr {
    uint32_t number;
    double time_s;
    uint16_t cols, rows;   /**< full frame size */
    uint16_t row0, nrows;  /**< rows carried by this packet */
    uint8_t format;        /**< HDA_RANGE_* */
    uint8_t has_flags;     /**< 1 = nrows*cols flag bytes follow the ranges */
    double range_scale;    /**< m per count (U16/U32) */
    hda_pose_t prior;
} hda_msg_frame_hdr_t;

typedef struct hda_msg_ack {
    uint16_t apid;         /**< APID of the telecommand */
    uint16_t seq;          /**< its sequence count */
    int32_t status;        /**< hda_status_t of the execution */
    uint32_t info;         /**< APID-specific (frames accepted, tiles, ...) */
} hda_msg_ack_t;

typedef struct hda_msg_reject {
    int32_t reason;        /**< hda_status_t of the rejection */
    uint16_t apid;         /**< APID as read (0xFFFF when no header) */
    uint16_t seq;          /**< sequence count as read (0xFFFF when no header) */
    uint32_t total;        /**< rejections so far */
} hda_msg_reject_t;

typedef struct hda_msg_map_req {
    uint8_t map;
    uint16_t tile;
    uint32_t tile_bytes;   /**< 0 = HDA_MAP_DEFAULT_TILE_BYTES */
} hda_msg_map_req_t;

typedef struct hda_msg_map_tile {
    uint8_t map, elem;     /**< map id, bytes per cell */
    uint16_t tile, n_tiles;
    uint16_t rows, cols;   /**< whole map */
    uint16_t row0, nrows;  /**< rows in this tile */
} hda_msg_map_tile_t;

typedef struct hda_msg_load_dem {
    uint16_t rows, cols, row0, nrows;
    uint8_t has_hits;
} hda_msg_load_dem_t;

typedef struct hda_msg_status {
    uint32_t state;        /**< hda_state_t, 0 = not configured */
    uint32_t frames;       /**< frames in the map */
    int32_t last_error;    /**< last rejection or command error code */
    uint16_t last_error_apid;
    uint16_t link;         /**< 1 serial (COBS), 2 CAN (SLCAN + ISO-TP) */
    uint64_t ctx_bytes;    /**< sizeof(hda_ctx_t) */
    uint32_t uptime_ms;
    uint32_t version;      /**< HDA_VERSION_MAJOR << 16 | MINOR */
    uint32_t n_counters;   /**< HDA_CNT_N */
    uint32_t reserved;
    uint32_t cnt[HDA_CNT_N];
} hda_msg_status_t;

void hda_msg_put_pose(hda_wr_t *w, const hda_pose_t *p);
void hda_msg_get_pose(hda_rd_t *r, hda_pose_t *p);

int hda_msg_encode_config(hda_wr_t *w, const hda_config_t *c);
int hda_msg_decode_config(const uint8_t *b, size_t n, hda_config_t *c);

int hda_msg_encode_frame_hdr(hda_wr_t *w, const hda_msg_frame_hdr_t *h);
/** Decode the header and check the payload length; *payload points at the ranges. */
int hda_msg_decode_frame(const uint8_t *b, size_t n, hda_msg_frame_hdr_t *h, const uint8_t **payload);
/** Bytes per range sample of a format (0 = unknown). */
uint32_t hda_msg_range_size(uint8_t format);
/** Convert count samples to metres: float((double)count * scale); 0 stays 0. */
void hda_msg_ranges_to_float(const uint8_t *payload, uint8_t format, double scale, size_t count, float *out);

int hda_msg_encode_haa(hda_wr_t *w, const hda_haa_params_t *p);
int hda_msg_decode_haa(const uint8_t *b, size_t n, hda_haa_params_t *p);

int hda_msg_encode_pose_tm(hda_wr_t *w, int32_t status, const hda_frame_result_t *r);
int hda_msg_decode_pose_tm(const uint8_t *b, size_t n, int32_t *status, hda_frame_result_t *r);

int hda_msg_encode_sites(hda_wr_t *w, int32_t status, const hda_haa_result_t *r);
int hda_msg_decode_sites(const uint8_t *b, size_t n, int32_t *status, hda_haa_result_t *r);

int hda_msg_encode_ack(hda_wr_t *w, const hda_msg_ack_t *a);
int hda_msg_decode_ack(const uint8_t *b, size_t n, hda_msg_ack_t *a);
int hda_msg_encode_reject(hda_wr_t *w, const hda_msg_reject_t *a);
int hda_msg_decode_reject(const uint8_t *b, size_t n, hda_msg_reject_t *a);

int hda_msg_encode_map_req(hda_wr_t *w, const hda_msg_map_req_t *q);
int hda_msg_decode_map_req(const uint8_t *b, size_t n, hda_msg_map_req_t *q);
int hda_msg_encode_map_tile_hdr(hda_wr_t *w, const hda_msg_map_tile_t *t);
int hda_msg_decode_map_tile(const uint8_t *b, size_t n, hda_msg_map_tile_t *t, const uint8_t **data);
/** Bytes per cell of a map id (0 = unknown). */
uint32_t hda_msg_map_elem(uint8_t map);

int hda_msg_encode_load_dem_hdr(hda_wr_t *w, const hda_msg_load_dem_t *h);
int hda_msg_decode_load_dem(const uint8_t *b, size_t n, hda_msg_load_dem_t *h, const uint8_t **data);

int hda_msg_encode_status(hda_wr_t *w, const hda_msg_status_t *s);
int hda_msg_decode_status(const uint8_t *b, size_t n, hda_msg_status_t *s);

#endif
