/* hda message codecs (docs/icd.md section 4): bodies of the space packets, big-endian, field by
 * field, each walked from its description (link/msg_desc.h). Every decoder checks the exact body
 * length and returns HDA_ERR_MSG on any mismatch; it never reads out of bounds.
 *
 * This header declares the flight side (libhda.a): the telecommand decoders and the telemetry
 * encoders. The ground side (telecommand encoders, telemetry decoders: the harness, the tests) is
 * ground/msg_ground.h, in libhda_ground.a, which the flight application does not link. */
#ifndef HDA_LINK_MSG_H
#define HDA_LINK_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "hda/hda.h"
#include "link/msg_desc.h"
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
#define HDA_APID_ANCHOR 0x206u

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

/* Body lengths, from the descriptions (msg.c checks them against the ICD's figures). */
#define HDA_MSG_CONFIG_LEN HDA_MSG_LEN(HDA_MSG_CONFIG_FIELDS)
#define HDA_MSG_RESET_LEN HDA_MSG_LEN(HDA_MSG_RESET_FIELDS)
#define HDA_MSG_FRAME_HDR_LEN HDA_MSG_LEN(HDA_MSG_FRAME_HDR_FIELDS)
#define HDA_MSG_EMPTY_LEN HDA_MSG_LEN(HDA_MSG_EMPTY_FIELDS)
#define HDA_MSG_HAA_LEN HDA_MSG_LEN(HDA_MSG_HAA_FIELDS)
#define HDA_MSG_LOAD_DEM_HDR_LEN HDA_MSG_LEN(HDA_MSG_LOAD_DEM_FIELDS)
#define HDA_MSG_MAP_REQ_LEN HDA_MSG_LEN(HDA_MSG_MAP_REQ_FIELDS)
#define HDA_MSG_ACK_LEN HDA_MSG_LEN(HDA_MSG_ACK_FIELDS)
#define HDA_MSG_POSE_LEN (HDA_MSG_LEN(HDA_MSG_CALL_STATUS_FIELDS) + HDA_MSG_LEN(HDA_MSG_POSE_FIELDS))
#define HDA_MSG_SITES_HDR_LEN (HDA_MSG_LEN(HDA_MSG_CALL_STATUS_FIELDS) + HDA_MSG_LEN(HDA_MSG_SITES_FIELDS))
#define HDA_MSG_SITE_LEN HDA_MSG_LEN(HDA_MSG_SITE_FIELDS)
#define HDA_MSG_MAP_TILE_HDR_LEN HDA_MSG_LEN(HDA_MSG_MAP_TILE_FIELDS)
#define HDA_MSG_STATUS_LEN HDA_MSG_LEN(HDA_MSG_STATUS_FIELDS)
#define HDA_MSG_REJECT_LEN HDA_MSG_LEN(HDA_MSG_REJECT_FIELDS)
#define HDA_MSG_ANCHOR_LEN HDA_MSG_LEN(HDA_MSG_ANCHOR_FIELDS)

typedef struct hda_msg_reset {
    uint32_t mode;         /**< 0 (the only mode) */
} hda_msg_reset_t;

/** The status of the library call that begins POSE and SITES. */
typedef struct hda_msg_call_status {
    int32_t status;
} hda_msg_call_status_t;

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
    uint32_t cnt[HDA_CNT_N];
} hda_msg_status_t;

/* ------------------------------------------------------------ the description walker */
/** One entry of a description: size bytes (1, 2, 4, 8) at offset off of the structure, count
 *  times (an array), or a reserved field (res 1: written 0, skipped on reading). */
typedef struct hda_msg_field {
    uint8_t size;
    uint8_t res;
    uint16_t count;
    uint32_t off;
} hda_msg_field_t;

/** A message's field list (msg_desc.h) as a table, its structure's size and its length. */
typedef struct hda_msg_desc {
    const hda_msg_field_t *f;
    uint32_t n;        /**< entries */
    uint32_t len;      /**< bytes on the wire */
    uint32_t size;     /**< sizeof the structure */
} hda_msg_desc_t;

extern const hda_msg_desc_t hda_msg_desc_config, hda_msg_desc_reset, hda_msg_desc_frame_hdr, hda_msg_desc_haa,
    hda_msg_desc_load_dem, hda_msg_desc_map_req, hda_msg_desc_ack, hda_msg_desc_call_status, hda_msg_desc_pose,
    hda_msg_desc_sites, hda_msg_desc_site, hda_msg_desc_map_tile, hda_msg_desc_status, hda_msg_desc_reject;
extern const hda_msg_desc_t hda_msg_desc_anchor;

/** Write the fields of s; errors in w->err. */
void hda_msg_put(hda_wr_t *w, const void *s, const hda_msg_desc_t *d);
/** Read the fields into s (members not in the description untouched); errors in r->err. */
void hda_msg_get(hda_rd_t *r, void *s, const hda_msg_desc_t *d);
/** Decode a body that is exactly the description: s cleared, then read; HDA_ERR_MSG on a length mismatch. */
int hda_msg_decode_exact(const uint8_t *b, size_t n, void *s, const hda_msg_desc_t *d);
/** Encode s by the description: HDA_OK or w->err. */
int hda_msg_encode_desc(hda_wr_t *w, const void *s, const hda_msg_desc_t *d);

/* ------------------------------------------------------------ flight side: telecommands in */
int hda_msg_decode_config(const uint8_t *b, size_t n, hda_config_t *c);
int hda_msg_decode_reset(const uint8_t *b, size_t n, hda_msg_reset_t *r);
/** Decode the header and check the payload length; *payload points at the ranges. */
int hda_msg_decode_frame(const uint8_t *b, size_t n, hda_msg_frame_hdr_t *h, const uint8_t **payload);
/** Bytes per range sample of a format (0 = unknown). */
uint32_t hda_msg_range_size(uint8_t format);
/** Convert count samples to metres: float((double)count * scale); 0 stays 0. */
void hda_msg_ranges_to_float(const uint8_t *payload, uint8_t format, double scale, size_t count, float *out);
int hda_msg_decode_haa(const uint8_t *b, size_t n, hda_haa_params_t *p);
int hda_msg_decode_load_dem(const uint8_t *b, size_t n, hda_msg_load_dem_t *h, const uint8_t **data);
/** The cells of a decoded LOAD_DEM block into dem[0 .. nrows x cols - 1] and (has_hits) hits[]. */
void hda_msg_load_dem_cells(const uint8_t *data, const hda_msg_load_dem_t *h, float *dem, uint16_t *hits);
int hda_msg_decode_map_req(const uint8_t *b, size_t n, hda_msg_map_req_t *q);
/** Bytes per cell of a map id (0 = unknown). */
uint32_t hda_msg_map_elem(uint8_t map);

/* ------------------------------------------------------------ flight side: telemetry out */
int hda_msg_encode_ack(hda_wr_t *w, const hda_msg_ack_t *a);
int hda_msg_encode_reject(hda_wr_t *w, const hda_msg_reject_t *a);
int hda_msg_encode_pose_tm(hda_wr_t *w, int32_t status, const hda_frame_result_t *r);
/** HDA_ERR_RANGE (nothing written) when r->n_sites > HDA_MAX_SITES. */
int hda_msg_encode_sites(hda_wr_t *w, int32_t status, const hda_haa_result_t *r);
int hda_msg_encode_map_tile_hdr(hda_wr_t *w, const hda_msg_map_tile_t *t);
/** n cells of a map (float, uint16_t or uint8_t, by the map's element) after a tile header. */
int hda_msg_put_map_cells(hda_wr_t *w, uint8_t map, const void *cells, size_t n);
int hda_msg_encode_status(hda_wr_t *w, const hda_msg_status_t *s);
int hda_msg_encode_anchor(hda_wr_t *w, const hda_reanchor_t *r);

#endif
