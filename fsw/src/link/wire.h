/* Network byte order (big-endian) field writer and reader over caller buffers.
 * Explicit field by field: no struct casting. IEEE-754 values are sent as their
 * bit patterns (binary32 / binary64), big-endian. A writer or reader that runs
 * out of room sets err (HDA_ERR_OVERFLOW / HDA_ERR_MSG) and stops; check err
 * once at the end. */
#ifndef HDA_LINK_WIRE_H
#define HDA_LINK_WIRE_H

#include <stddef.h>
#include <stdint.h>

typedef struct hda_wr {
    uint8_t *p;
    size_t cap;
    size_t n;
    int err;
} hda_wr_t;

typedef struct hda_rd {
    const uint8_t *p;
    size_t n;
    size_t off;
    int err;
} hda_rd_t;

void hda_wr_init(hda_wr_t *w, uint8_t *buf, size_t cap);
void hda_wr_u8(hda_wr_t *w, uint8_t v);
void hda_wr_u16(hda_wr_t *w, uint16_t v);
void hda_wr_u32(hda_wr_t *w, uint32_t v);
void hda_wr_i32(hda_wr_t *w, int32_t v);
void hda_wr_u64(hda_wr_t *w, uint64_t v);
void hda_wr_f32(hda_wr_t *w, float v);
void hda_wr_f64(hda_wr_t *w, double v);
void hda_wr_bytes(hda_wr_t *w, const uint8_t *src, size_t n);
/** Reserve n bytes and return a pointer to them (NULL and err on overflow). */
uint8_t *hda_wr_reserve(hda_wr_t *w, size_t n);

void hda_rd_init(hda_rd_t *r, const uint8_t *buf, size_t n);
uint8_t hda_rd_u8(hda_rd_t *r);
uint16_t hda_rd_u16(hda_rd_t *r);
uint32_t hda_rd_u32(hda_rd_t *r);
int32_t hda_rd_i32(hda_rd_t *r);
uint64_t hda_rd_u64(hda_rd_t *r);
float hda_rd_f32(hda_rd_t *r);
double hda_rd_f64(hda_rd_t *r);
/** Pointer to the next n bytes, consumed (NULL and err when short). */
const uint8_t *hda_rd_bytes(hda_rd_t *r, size_t n);
/** Bytes left. */
size_t hda_rd_left(const hda_rd_t *r);

/* Raw big-endian helpers. */
void hda_put_be16(uint8_t *p, uint16_t v);
void hda_put_be32(uint8_t *p, uint32_t v);
uint16_t hda_get_be16(const uint8_t *p);
uint32_t hda_get_be32(const uint8_t *p);

#endif
