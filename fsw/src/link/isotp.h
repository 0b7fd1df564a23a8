/* ISO 15765-2:2016 transport (ISO-TP), normal 11/29-bit addressing, one
 * channel: messages received on rx_id, sent on tx_id (flow control frames for
 * received messages also go out on tx_id). CAN FD frames of 64 bytes (or
 * classic 8-byte frames), escape single frames (> 7 bytes, FD) and the escape
 * first frame for messages over 4095 bytes. Pure state machine: frames come in
 * through hda_isotp_on_frame, frames go out through the send callback, time
 * is a caller-supplied millisecond clock (wrap-safe); no OS calls.
 *
 * Timeouts: N_Cr (receiver waiting for a consecutive frame) and N_Bs (sender
 * waiting for a flow control) are both cfg.timeout_ms; on expiry the transfer
 * is abandoned and counted. */
#ifndef HDA_LINK_ISOTP_H
#define HDA_LINK_ISOTP_H

#include <stddef.h>
#include <stdint.h>

#include "link/can.h"

#define HDA_ISOTP_PAD 0xCCu

/** Send one CAN frame; return 0 on success. */
typedef int (*hda_can_send_fn)(void *user, const hda_can_frame_t *f);

typedef struct hda_isotp_cfg {
    uint32_t rx_id;       /**< identifier of frames addressed to us */
    uint32_t tx_id;       /**< identifier we send on */
    uint8_t ext;          /**< 29-bit identifiers */
    uint8_t fd;           /**< 1 = CAN FD (frame_len up to 64), 0 = classic */
    uint8_t brs;          /**< FD bit-rate switch on sent frames */
    uint8_t frame_len;    /**< TX_DL: 8 classic, 8..64 FD (a valid FD length) */
    uint8_t block_size;   /**< BS we grant as receiver, 0 = no further FC */
    uint8_t st_min;       /**< STmin we ask for as receiver (ms 0..127 code) */
    uint32_t timeout_ms;  /**< N_Cr / N_Bs */
} hda_isotp_cfg_t;

typedef enum hda_isotp_txstate { HDA_ISOTP_TX_IDLE = 0, HDA_ISOTP_TX_WAIT_FC = 1, HDA_ISOTP_TX_SENDING = 2 } hda_isotp_txstate_t;

typedef struct hda_isotp {
    hda_isotp_cfg_t cfg;
    hda_can_send_fn send;
    void *user;
    /* receiver */
    uint8_t *rx_buf;
    size_t rx_cap;
    size_t rx_len;        /**< announced length */
    size_t rx_got;
    uint8_t rx_sn;        /**< next expected sequence number */
    uint8_t rx_active;
    uint8_t rx_discard;   /**< after an abort: drop CFs until the next SF/FF */
    uint32_t rx_bs_left;
    uint32_t rx_deadline;
    /* sender */
    uint8_t *tx_buf;
    size_t tx_cap;
    size_t tx_len;
    size_t tx_off;
    uint8_t tx_sn;
    uint8_t tx_state;     /**< hda_isotp_txstate_t */
    uint32_t tx_bs;       /**< block size granted by the peer, 0 = unlimited */
    uint32_t tx_bs_left;
    uint32_t tx_stmin_ms;
    uint32_t tx_next_ms;
    uint32_t tx_deadline;
    uint32_t tx_wait_frames;
    /* counters */
    uint32_t rx_msgs, tx_msgs;
    uint32_t err_sequence;  /**< wrong SN: reception abandoned */
    uint32_t err_timeout;   /**< N_Cr / N_Bs expiries */
    uint32_t err_overflow;  /**< first frames longer than rx_cap (FC overflow sent) */
    uint32_t err_framing;   /**< malformed PCI, unexpected CF/FC, interrupted reception */
    uint32_t err_tx;        /**< transfers aborted by the peer (FC overflow) or by send errors */
    uint32_t ignored_cf;    /**< CFs of an abandoned reception, dropped silently */
    uint32_t rx_restarts;   /**< receptions dropped for a new first frame (also in err_framing) */
    uint32_t tx_timeouts;   /**< transfers dropped for want of a flow control, N_Bs (also in err_timeout) */
} hda_isotp_t;

/** rx_buf / tx_buf are caller-owned. Returns HDA_OK, HDA_ERR_NULL or HDA_ERR_RANGE. */
int hda_isotp_init(hda_isotp_t *t, const hda_isotp_cfg_t *cfg, uint8_t *rx_buf, size_t rx_cap, uint8_t *tx_buf,
                   size_t tx_cap, hda_can_send_fn send, void *user);

/**
 * Handle one received CAN frame (frames with another identifier are ignored, 0).
 * Returns 1 when a message is complete in t->rx_buf (t->rx_len bytes, valid
 * until the next call), 0 when nothing completed, or a negative code when a
 * reception was abandoned or a frame was bad (HDA_ERR_SEQUENCE, HDA_ERR_FRAMING,
 * HDA_ERR_OVERFLOW).
 */
int hda_isotp_on_frame(hda_isotp_t *t, const hda_can_frame_t *f, uint32_t now_ms);

/** Start sending n bytes (copied). HDA_ERR_STATE when a transfer is in progress. */
int hda_isotp_send(hda_isotp_t *t, const uint8_t *data, size_t n, uint32_t now_ms);

/** Drive timeouts and consecutive frames. Returns HDA_OK or HDA_ERR_TIMEOUT
 *  (a transfer was abandoned this call). */
int hda_isotp_poll(hda_isotp_t *t, uint32_t now_ms);

/** 1 when a message is being received / sent. */
int hda_isotp_rx_busy(const hda_isotp_t *t);
int hda_isotp_tx_busy(const hda_isotp_t *t);

#endif
