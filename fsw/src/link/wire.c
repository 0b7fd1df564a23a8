/* Big-endian field writer / reader. */
#include <string.h>

#include "hda/hda_status.h"
#include "link/wire.h"

void hda_put_be16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v >> 8);
    p[1] = (uint8_t)v;
}

void hda_put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

uint16_t hda_get_be16(const uint8_t *p) { return (uint16_t)(((uint32_t)p[0] << 8) | p[1]); }

uint32_t hda_get_be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

void hda_wr_init(hda_wr_t *w, uint8_t *buf, size_t cap)
{
    w->p = buf;
    w->cap = (buf != NULL) ? cap : 0u;
    w->n = 0;
    w->err = 0;
}

uint8_t *hda_wr_reserve(hda_wr_t *w, size_t n)
{
    uint8_t *q;
    if (w->err != 0 || n > w->cap - w->n) {
        w->err = HDA_ERR_OVERFLOW;
        return NULL;
    }
    q = w->p + w->n;
    w->n += n;
    return q;
}

void hda_wr_u8(hda_wr_t *w, uint8_t v)
{
    uint8_t *q = hda_wr_reserve(w, 1);
    if (q != NULL) {
        q[0] = v;
    }
}

void hda_wr_u16(hda_wr_t *w, uint16_t v)
{
    uint8_t *q = hda_wr_reserve(w, 2);
    if (q != NULL) {
        hda_put_be16(q, v);
    }
}

void hda_wr_u32(hda_wr_t *w, uint32_t v)
{
    uint8_t *q = hda_wr_reserve(w, 4);
    if (q != NULL) {
        hda_put_be32(q, v);
    }
}

void hda_wr_i32(hda_wr_t *w, int32_t v) { hda_wr_u32(w, (uint32_t)v); }

void hda_wr_u64(hda_wr_t *w, uint64_t v)
{
    hda_wr_u32(w, (uint32_t)(v >> 32));
    hda_wr_u32(w, (uint32_t)v);
}

void hda_wr_f32(hda_wr_t *w, float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    hda_wr_u32(w, u);
}

void hda_wr_f64(hda_wr_t *w, double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    hda_wr_u64(w, u);
}

void hda_wr_bytes(hda_wr_t *w, const uint8_t *src, size_t n)
{
    uint8_t *q = hda_wr_reserve(w, n);
    if (q != NULL && n > 0u) {
        memcpy(q, src, n);
    }
}

void hda_rd_init(hda_rd_t *r, const uint8_t *buf, size_t n)
{
    r->p = buf;
    r->n = (buf != NULL) ? n : 0u;
    r->off = 0;
    r->err = 0;
}

size_t hda_rd_left(const hda_rd_t *r) { return r->n - r->off; }

const uint8_t *hda_rd_bytes(hda_rd_t *r, size_t n)
{
    const uint8_t *q;
    if (r->err != 0 || n > r->n - r->off) {
        r->err = HDA_ERR_MSG;
        return NULL;
    }
    q = r->p + r->off;
    r->off += n;
    return q;
}

uint8_t hda_rd_u8(hda_rd_t *r)
{
    const uint8_t *q = hda_rd_bytes(r, 1);
    return (q != NULL) ? q[0] : 0u;
}

uint16_t hda_rd_u16(hda_rd_t *r)
{
    const uint8_t *q = hda_rd_bytes(r, 2);
    return (q != NULL) ? hda_get_be16(q) : 0u;
}

uint32_t hda_rd_u32(hda_rd_t *r)
{
    const uint8_t *q = hda_rd_bytes(r, 4);
    return (q != NULL) ? hda_get_be32(q) : 0u;
}

int32_t hda_rd_i32(hda_rd_t *r)
{
    uint32_t u = hda_rd_u32(r);
    int32_t v;
    memcpy(&v, &u, sizeof v);
    return v;
}

uint64_t hda_rd_u64(hda_rd_t *r)
{
    uint64_t hi = hda_rd_u32(r);
    uint64_t lo = hda_rd_u32(r);
    return (hi << 32) | lo;
}

float hda_rd_f32(hda_rd_t *r)
{
    uint32_t u = hda_rd_u32(r);
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}

double hda_rd_f64(hda_rd_t *r)
{
    uint64_t u = hda_rd_u64(r);
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}
