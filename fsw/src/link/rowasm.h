/* Row-block assembler: one message too large for a packet (a FRAME of a large
 * FPA, a LOAD_DEM) arrives as packets that each carry rows [row0, row0 + nrows)
 * of a whole of `rows` rows. The assembler decides, block by block, whether a
 * block continues the assembly; the caller copies the block's cells. The same
 * type serves FRAME and LOAD_DEM, so both follow one rule:
 *   - a block with row0 = 0 starts an assembly (an unfinished one is dropped
 *     and reported: HDA_ROWASM_RESTARTED);
 *   - any other block must be the next one (row0 = rows received so far) with
 *     the same key (the header fields every block repeats), else the block is
 *     refused and the assembly dropped (HDA_ERR_SEQUENCE);
 *   - the assembly is complete when row0 + nrows = rows;
 *   - an assembly without a block for timeout_ms is abandoned (hda_rowasm_expired).
 * Pure: no OS, the caller supplies the millisecond clock (wrap-safe). */
#ifndef HDA_LINK_ROWASM_H
#define HDA_LINK_ROWASM_H

#include <stdint.h>

/** Header fields that every block of one message repeats. */
typedef struct hda_rowasm_key {
    uint32_t id;       /**< frame number (FRAME), 0 (LOAD_DEM) */
    uint16_t rows;     /**< rows of the whole message */
    uint16_t cols;
    uint8_t format;    /**< sample format (FRAME), 0 (LOAD_DEM) */
    uint8_t extra;     /**< flags (FRAME) / hits (LOAD_DEM) follow the samples */
} hda_rowasm_key_t;

typedef struct hda_rowasm {
    hda_rowasm_key_t key;
    uint32_t next_row; /**< rows received so far */
    uint32_t last_ms;  /**< time of the last accepted block */
    uint16_t apid;     /**< APID of the message (for reports) */
    uint8_t active;
} hda_rowasm_t;

/** hda_rowasm_block results (besides negative errors). */
#define HDA_ROWASM_MORE 0      /**< block accepted, more rows to come */
#define HDA_ROWASM_DONE 1      /**< block accepted, the message is complete */
#define HDA_ROWASM_FLAG_RESTARTED 1u /**< *flags: an unfinished assembly was dropped for this block */

void hda_rowasm_init(hda_rowasm_t *a, uint16_t apid);

/**
 * Offer a block. Returns HDA_ROWASM_MORE or HDA_ROWASM_DONE when it is accepted (copy its
 * cells to row0), HDA_ERR_RANGE when it is empty or reaches past the last row, HDA_ERR_SEQUENCE
 * when it does not continue the assembly (dropped), HDA_ERR_NULL. *flags (may be NULL) gets
 * HDA_ROWASM_FLAG_RESTARTED when a row0 = 0 block dropped an unfinished assembly.
 * A refused block never starts an assembly.
 */
int hda_rowasm_block(hda_rowasm_t *a, const hda_rowasm_key_t *key, uint32_t row0, uint32_t nrows,
                     uint32_t now_ms, uint32_t *flags);

/** 1 when an assembly is active and its last block is timeout_ms or more old. */
int hda_rowasm_expired(const hda_rowasm_t *a, uint32_t now_ms, uint32_t timeout_ms);

/** Drop the assembly (if any); returns 1 when one was active. */
int hda_rowasm_abort(hda_rowasm_t *a);

#endif
