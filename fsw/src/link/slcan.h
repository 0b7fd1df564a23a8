/* SLCAN (Lawicel ASCII) serial-line protocol with the CAN FD extension of the
 * CANable 2.0 firmware, as python-can 4.6's `slcan` interface speaks it:
 *   tIIIL<data>\r   classic 11-bit, L = 0..8 decimal      TIIIIIIIIL<data>\r 29-bit
 *   rIIIL\r RIIIIIIIIL\r   remote frames
 *   dIIIL<data>\r   FD 11-bit, L = DLC code 0..F (hex)    DIIIIIIIIL<data>\r 29-bit
 *   bIIIL<data>\r   FD 11-bit with bit-rate switch        BIIIIIIIIL<data>\r 29-bit
 * data as two hex digits a byte (upper case sent, either case accepted).
 * Any other line is a command (O open, C close, S0-S8 bit rate, Y2/Y5 FD data
 * rate, V version, ...); the device answers "\r" (OK) or "\a" (error). */
#ifndef HDA_LINK_SLCAN_H
#define HDA_LINK_SLCAN_H

#include <stddef.h>
#include <stdint.h>

#include "link/can.h"

/** Longest line: 'D' + 8 id + 1 dlc + 128 hex + '\r'. */
#define HDA_SLCAN_MAX_LINE 139u

/** Encode f as one line including the trailing '\r'. Returns HDA_OK, HDA_ERR_NULL,
 *  HDA_ERR_RANGE (bad id / len) or HDA_ERR_OVERFLOW. */
int hda_slcan_encode(const hda_can_frame_t *f, char *out, size_t cap, size_t *out_len);

/** Decode one line (without its '\r'): 1 = frame, 2 = command, HDA_ERR_FRAMING. */
int hda_slcan_decode_line(const char *line, size_t n, hda_can_frame_t *f);

typedef struct hda_slcan_dec {
    char line[HDA_SLCAN_MAX_LINE + 1u];
    size_t len;
    uint8_t overflow;   /**< line too long: dropped at its '\r' */
    uint32_t frames;    /**< frame lines decoded */
    uint32_t commands;  /**< command lines seen */
    uint32_t err_lines; /**< malformed or too long lines */
} hda_slcan_dec_t;

void hda_slcan_dec_init(hda_slcan_dec_t *d);
void hda_slcan_dec_reset(hda_slcan_dec_t *d);
int hda_slcan_dec_busy(const hda_slcan_dec_t *d);
/** Feed one byte: 0 more needed, 1 frame in *f, 2 command line in d->line
 *  (NUL-terminated, valid until the next byte), HDA_ERR_FRAMING on a bad or overlong line. '\n' and '\a'
 *  are ignored. */
int hda_slcan_dec_byte(hda_slcan_dec_t *d, uint8_t b, hda_can_frame_t *f);

#endif
