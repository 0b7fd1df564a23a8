/* hda_fsw application logic: bytes in -> deframe (COBS, or SLCAN + ISO-TP)
 * -> space packet -> message -> hda library -> telemetry out. OS-free: the
 * port layer (fsw/src/port/posix) reads the link, supplies a millisecond
 * clock and writes bytes through the output callback. Single-threaded: call
 * hda_fsw_rx() with every chunk read and hda_fsw_poll() at least every few
 * tens of milliseconds. The library context and all buffers are static.
 *
 * Robustness: every rejected packet is counted by reason (HDA_CNT_REJ_*),
 * answered with a REJECT telemetry packet, and the decoder resynchronises
 * for the next packet; a partial packet is abandoned after byte_timeout_ms
 * of silence (COBS / SLCAN line) or the ISO-TP N_Cr timeout. */
#ifndef HDA_APP_FSW_H
#define HDA_APP_FSW_H

#include <stddef.h>
#include <stdint.h>

#include "hda/hda.h"
#include "link/msg.h"

#define HDA_LINK_SERIAL 1u /**< COBS-framed space packets on a byte stream */
#define HDA_LINK_CAN 2u    /**< ISO-TP over CAN (FD) frames carried as SLCAN lines */

/** Default CAN identifiers (11-bit): telecommands ground -> FSW, telemetry FSW -> ground. */
#define HDA_CAN_ID_TC 0x6A0u
#define HDA_CAN_ID_TM 0x6A8u

/** Telemetry queue (CAN link): bytes of queued packets. */
#ifndef HDA_FSW_TXQ_BYTES
#define HDA_FSW_TXQ_BYTES (4u * 65536u)
#endif

/** Plausibility window of the next frame of a map (docs/icd.md 4.2): its number at most
 *  this many above the last frame's, its time tag later by at most this many ms. */
#ifndef HDA_FSW_FRAME_GAP_MAX
#define HDA_FSW_FRAME_GAP_MAX 300u
#endif
#ifndef HDA_FSW_TIME_GAP_MAX_MS
#define HDA_FSW_TIME_GAP_MAX_MS 10000u
#endif
/** Consecutive frames, each in the window of the one before but all outside the map's, that
 *  replace a map of a single frame (its anchor was the outlier). */
#ifndef HDA_FSW_RESYNC_FRAMES
#define HDA_FSW_RESYNC_FRAMES 2u
#endif
#if HDA_FSW_RESYNC_FRAMES < 2u
#error "HDA_FSW_RESYNC_FRAMES must be at least 2"
#endif

/** Write n bytes to the link; return 0 when all were written. */
typedef int (*hda_fsw_out_fn)(void *user, const uint8_t *data, size_t n);

typedef struct hda_fsw_cfg {
    uint32_t link;            /**< HDA_LINK_SERIAL / HDA_LINK_CAN */
    uint32_t can_tc_id;       /**< default HDA_CAN_ID_TC */
    uint32_t can_tm_id;       /**< default HDA_CAN_ID_TM */
    uint32_t can_fd;          /**< 1 = CAN FD 64-byte frames (default), 0 = classic 8 */
    uint32_t isotp_timeout_ms;/**< N_Cr / N_Bs, default 1000 */
    uint32_t byte_timeout_ms; /**< silence that abandons a partial COBS frame / SLCAN line, default 500 */
    uint32_t frame_timeout_ms;/**< time without a block that abandons a partial FRAME / LOAD_DEM, default 5000 */
    uint32_t frame_gap_max;   /**< plausibility window: frame number gap, default HDA_FSW_FRAME_GAP_MAX */
    uint32_t time_gap_max_ms; /**< plausibility window: time tag gap, default HDA_FSW_TIME_GAP_MAX_MS */
    /** How a frame is pushed into the library: NULL (the default) is hda_push_frame on this core; a port
     *  with several cores gives its own (the POSIX port's --parts N: fsw/src/port/posix/parts.c), which
     *  must give hda_push_frame's status, result and map. */
    int (*push)(void *user, hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res);
    void *push_user;          /**< its first argument */
    /** How the DEM is finished (FINISH): NULL (the default) is hda_finish_dem on this core; a port with
     *  several cores gives its own (the POSIX port's --parts N: hda_parts_finish), which must give
     *  hda_finish_dem's status and map. */
    int (*finish)(void *user, hda_ctx_t *ctx);
    void *finish_user;        /**< its first argument */
} hda_fsw_cfg_t;

void hda_fsw_cfg_default(hda_fsw_cfg_t *cfg);

/** Initialise the (single, static) application. Returns HDA_OK, HDA_ERR_NULL or HDA_ERR_RANGE. */
int hda_fsw_init(const hda_fsw_cfg_t *cfg, hda_fsw_out_fn out, void *user, uint32_t now_ms);

/** Feed bytes read from the link. */
void hda_fsw_rx(const uint8_t *data, size_t n, uint32_t now_ms);

/** Timeouts, telemetry queue, map downlink. */
void hda_fsw_poll(uint32_t now_ms);

/** 1 once a SHUTDOWN telecommand was executed and its telemetry went out. */
int hda_fsw_shutdown_requested(void);

/** 1 when telemetry is still queued or being sent. */
int hda_fsw_tx_pending(void);

/** Counters (HDA_CNT_N entries) and the library context, for tests. */
const uint32_t *hda_fsw_counters(void);
hda_ctx_t *hda_fsw_ctx(void);

#endif
