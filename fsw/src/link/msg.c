/* Message body codecs of the flight side (docs/icd.md section 4): the descriptions of msg_desc.h
 * as tables, one walker for all of them, the telecommand decoders and the telemetry encoders. The
 * ground side (ground/msg_ground.c) walks the same tables. */
#include <stddef.h>
#include <string.h>

#include "hda/hda_status.h"
#include "link/msg.h"

/* ------------------------------------------------------------ the descriptions as tables */
/* MSG_S is the structure of the list being expanded (defined around each MSG_DESC). */
#define FX(t, m) { (uint8_t)HDA_WT_SIZE_##t, 0u, 1u, (uint32_t)offsetof(MSG_S, m) },
#define FV(t, m, n) { (uint8_t)HDA_WT_SIZE_##t, 0u, (uint16_t)(n), (uint32_t)offsetof(MSG_S, m) },
#define FR(t) { (uint8_t)HDA_WT_SIZE_##t, 1u, 1u, 0u },
/* compile-time check: each member has the size of its wire type (arrays: n of them); the array
 * size below is negative when any member does not. The terms of a sum: no parentheses around them. */
#define CX(t, m) +(sizeof(((MSG_S *)0)->m) != HDA_WT_SIZE_##t) /* NOLINT(bugprone-macro-parentheses) */
#define CV(t, m, n) +(sizeof(((MSG_S *)0)->m) != (n) * HDA_WT_SIZE_##t) /* NOLINT(bugprone-macro-parentheses) */
#define CR(t)
#define MSG_DESC(name, LIST) \
    typedef char msg_sizes_ok_##name[1 - 2 * (0 LIST(CX, CV, CR))]; \
    static const hda_msg_field_t k_##name[] = { LIST(FX, FV, FR) }; \
    const hda_msg_desc_t hda_msg_desc_##name = { k_##name, (uint32_t)(sizeof k_##name / sizeof k_##name[0]), \
                                                 (uint32_t)HDA_MSG_LEN(LIST), (uint32_t)sizeof(MSG_S) };

#define MSG_S hda_config_t
MSG_DESC(config, HDA_MSG_CONFIG_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_reset_t
MSG_DESC(reset, HDA_MSG_RESET_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_frame_hdr_t
MSG_DESC(frame_hdr, HDA_MSG_FRAME_HDR_FIELDS)
#undef MSG_S
#define MSG_S hda_haa_params_t
MSG_DESC(haa, HDA_MSG_HAA_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_load_dem_t
MSG_DESC(load_dem, HDA_MSG_LOAD_DEM_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_map_req_t
MSG_DESC(map_req, HDA_MSG_MAP_REQ_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_ack_t
MSG_DESC(ack, HDA_MSG_ACK_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_call_status_t
MSG_DESC(call_status, HDA_MSG_CALL_STATUS_FIELDS)
#undef MSG_S
#define MSG_S hda_frame_result_t
MSG_DESC(pose, HDA_MSG_POSE_FIELDS)
#undef MSG_S
#define MSG_S hda_haa_result_t
MSG_DESC(sites, HDA_MSG_SITES_FIELDS)
#undef MSG_S
#define MSG_S hda_haa_site_t
MSG_DESC(site, HDA_MSG_SITE_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_map_tile_t
MSG_DESC(map_tile, HDA_MSG_MAP_TILE_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_status_t
MSG_DESC(status, HDA_MSG_STATUS_FIELDS)
#undef MSG_S
#define MSG_S hda_msg_reject_t
MSG_DESC(reject, HDA_MSG_REJECT_FIELDS)
#undef MSG_S
#define MSG_S hda_reanchor_t
MSG_DESC(anchor, HDA_MSG_ANCHOR_FIELDS)
#undef MSG_S

/* The lengths the descriptions give are the ICD's figures. */
#define LEN_IS(name, len, v) typedef char msg_len_is_##name[((len) == (v)) ? 1 : -1];
LEN_IS(config, HDA_MSG_CONFIG_LEN, 252u)
LEN_IS(reset, HDA_MSG_RESET_LEN, 4u)
LEN_IS(frame_hdr, HDA_MSG_FRAME_HDR_LEN, 88u)
LEN_IS(empty, HDA_MSG_EMPTY_LEN, 0u)
LEN_IS(haa, HDA_MSG_HAA_LEN, 152u)
LEN_IS(load_dem, HDA_MSG_LOAD_DEM_HDR_LEN, 12u)
LEN_IS(map_req, HDA_MSG_MAP_REQ_LEN, 8u)
LEN_IS(ack, HDA_MSG_ACK_LEN, 12u)
LEN_IS(pose, HDA_MSG_POSE_LEN, 420u)
LEN_IS(sites, HDA_MSG_SITES_HDR_LEN, 124u)
LEN_IS(site, HDA_MSG_SITE_LEN, 84u)
LEN_IS(map_tile, HDA_MSG_MAP_TILE_HDR_LEN, 16u)
LEN_IS(status, HDA_MSG_STATUS_LEN, 40u + 4u * 18u)
LEN_IS(reject, HDA_MSG_REJECT_LEN, 12u)
LEN_IS(anchor, HDA_MSG_ANCHOR_LEN, 16u + 18u * 8u + 36u * 8u)

/* ------------------------------------------------------------ the walker */
/* One element of `size` bytes at p (host order) to the wire, big-endian. */
static void put_elem(hda_wr_t *w, const uint8_t *p, uint8_t size)
{
    switch (size) {
    case 1u: hda_wr_u8(w, p[0]); break;
    case 2u: { uint16_t v; memcpy(&v, p, sizeof v); hda_wr_u16(w, v); break; }
    case 4u: { uint32_t v; memcpy(&v, p, sizeof v); hda_wr_u32(w, v); break; }
    case 8u: { uint64_t v; memcpy(&v, p, sizeof v); hda_wr_u64(w, v); break; }
    default: w->err = HDA_ERR_MSG; break;
    }
}

static void get_elem(hda_rd_t *r, uint8_t *p, uint8_t size)
{
    switch (size) {
    case 1u: p[0] = hda_rd_u8(r); break;
    case 2u: { uint16_t v = hda_rd_u16(r); memcpy(p, &v, sizeof v); break; }
    case 4u: { uint32_t v = hda_rd_u32(r); memcpy(p, &v, sizeof v); break; }
    case 8u: { uint64_t v = hda_rd_u64(r); memcpy(p, &v, sizeof v); break; }
    default: r->err = HDA_ERR_MSG; break;
    }
}

void hda_msg_put(hda_wr_t *w, const void *s, const hda_msg_desc_t *d)
{
    static const uint8_t zero[8] = { 0 };
    const uint8_t *base = (const uint8_t *)s;
    uint32_t i, k;
    for (i = 0; i < d->n; i++) {
        const hda_msg_field_t *f = &d->f[i];
        for (k = 0; k < f->count; k++) {
            put_elem(w, f->res ? zero : base + f->off + (size_t)k * f->size, f->size);
        }
    }
}

void hda_msg_get(hda_rd_t *r, void *s, const hda_msg_desc_t *d)
{
    uint8_t *base = (uint8_t *)s;
    uint32_t i, k;
    for (i = 0; i < d->n; i++) {
        const hda_msg_field_t *f = &d->f[i];
        for (k = 0; k < f->count; k++) {
            if (f->res) {
                (void)hda_rd_bytes(r, f->size);
            } else {
                get_elem(r, base + f->off + (size_t)k * f->size, f->size);
            }
        }
    }
}

static int wr_done(const hda_wr_t *w) { return w->err != 0 ? w->err : HDA_OK; }

static int rd_done(const hda_rd_t *r) { return (r->err != 0 || r->off != r->n) ? HDA_ERR_MSG : HDA_OK; }

int hda_msg_encode_desc(hda_wr_t *w, const void *s, const hda_msg_desc_t *d)
{
    if (w == NULL || s == NULL || d == NULL) {
        return HDA_ERR_NULL;
    }
    hda_msg_put(w, s, d);
    return wr_done(w);
}

int hda_msg_decode_exact(const uint8_t *b, size_t n, void *s, const hda_msg_desc_t *d)
{
    hda_rd_t r;
    if (b == NULL || s == NULL || d == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != d->len) {
        return HDA_ERR_MSG;
    }
    memset(s, 0, d->size);
    hda_rd_init(&r, b, n);
    hda_msg_get(&r, s, d);
    return rd_done(&r);
}

/* The fixed header of a variable-length body: read it from the first d->len bytes. */
static int decode_head(const uint8_t *b, size_t n, void *s, const hda_msg_desc_t *d)
{
    if (n < d->len) {
        return HDA_ERR_MSG;
    }
    return hda_msg_decode_exact(b, d->len, s, d);
}

/* ------------------------------------------------------------ telecommands in */
int hda_msg_decode_config(const uint8_t *b, size_t n, hda_config_t *c)
{
    return hda_msg_decode_exact(b, n, c, &hda_msg_desc_config);
}

int hda_msg_decode_reset(const uint8_t *b, size_t n, hda_msg_reset_t *r)
{
    return hda_msg_decode_exact(b, n, r, &hda_msg_desc_reset);
}

uint32_t hda_msg_range_size(uint8_t format)
{
#define RANGE_SIZE(id, t) case id: return HDA_WT_SIZE_##t;
    switch (format) {
    HDA_MSG_RANGE_FORMATS(RANGE_SIZE)
    default: return 0u;
    }
#undef RANGE_SIZE
}

int hda_msg_decode_frame(const uint8_t *b, size_t n, hda_msg_frame_hdr_t *h, const uint8_t **payload)
{
    uint32_t es;
    size_t cells;
    if (b == NULL || h == NULL || payload == NULL) {
        return HDA_ERR_NULL;
    }
    *payload = NULL;
    if (decode_head(b, n, h, &hda_msg_desc_frame_hdr) != HDA_OK) {
        return HDA_ERR_MSG;
    }
    es = hda_msg_range_size(h->format);
    if (es == 0u || h->has_flags > 1u || h->cols == 0u || h->rows == 0u || h->nrows == 0u ||
        (uint32_t)h->row0 + h->nrows > h->rows) {
        return HDA_ERR_MSG;
    }
    /* integer ranges need a usable scale: finite, positive, at most 1 m per count */
    if (h->format != HDA_RANGE_F32 && (!(h->range_scale > 0.0) || !(h->range_scale <= 1.0))) {
        return HDA_ERR_MSG;
    }
    cells = (size_t)h->cols * h->nrows;
    if (n != HDA_MSG_FRAME_HDR_LEN + cells * (es + (size_t)h->has_flags * HDA_WT_SIZE_U8)) {
        return HDA_ERR_MSG;
    }
    *payload = b + HDA_MSG_FRAME_HDR_LEN;
    return HDA_OK;
}

void hda_msg_ranges_to_float(const uint8_t *payload, uint8_t format, double scale, size_t count, float *out)
{
    size_t i;
    for (i = 0; i < count; i++) {
        if (format == HDA_RANGE_U16) {
            uint32_t c = hda_get_be16(payload + HDA_WT_SIZE_U16 * i);
            out[i] = (c == 0u) ? 0.0f : (float)((double)c * scale);
        } else if (format == HDA_RANGE_U32) {
            uint32_t c = hda_get_be32(payload + HDA_WT_SIZE_U32 * i);
            out[i] = (c == 0u) ? 0.0f : (float)((double)c * scale);
        } else {
            uint32_t u = hda_get_be32(payload + HDA_WT_SIZE_F32 * i);
            float v;
            memcpy(&v, &u, sizeof v);
            out[i] = v;
        }
    }
}

int hda_msg_decode_haa(const uint8_t *b, size_t n, hda_haa_params_t *p)
{
    return hda_msg_decode_exact(b, n, p, &hda_msg_desc_haa);
}

#define LD_CELL HDA_WT_SIZE_F32 /* HDA_MSG_LOAD_DEM_CELL */
#define LD_HITS HDA_WT_SIZE_U16 /* HDA_MSG_LOAD_DEM_HITS */
typedef char msg_load_dem_cell_ok[(sizeof(float) == LD_CELL) ? 1 : -1];
typedef char msg_load_dem_hits_ok[(sizeof(uint16_t) == LD_HITS) ? 1 : -1];

int hda_msg_decode_load_dem(const uint8_t *b, size_t n, hda_msg_load_dem_t *h, const uint8_t **data)
{
    size_t cells;
    if (b == NULL || h == NULL || data == NULL) {
        return HDA_ERR_NULL;
    }
    *data = NULL;
    if (decode_head(b, n, h, &hda_msg_desc_load_dem) != HDA_OK) {
        return HDA_ERR_MSG;
    }
    cells = (size_t)h->nrows * h->cols;
    if (h->has_hits > 1u || h->nrows == 0u || (uint32_t)h->row0 + h->nrows > h->rows ||
        n != HDA_MSG_LOAD_DEM_HDR_LEN + cells * (LD_CELL + LD_HITS * (size_t)h->has_hits)) {
        return HDA_ERR_MSG;
    }
    *data = b + HDA_MSG_LOAD_DEM_HDR_LEN;
    return HDA_OK;
}

void hda_msg_load_dem_cells(const uint8_t *data, const hda_msg_load_dem_t *h, float *dem, uint16_t *hits)
{
    size_t cells = (size_t)h->nrows * h->cols;
    size_t k;
    for (k = 0; k < cells; k++) {
        uint32_t u = hda_get_be32(data + LD_CELL * k);
        memcpy(&dem[k], &u, sizeof dem[k]);
    }
    if (h->has_hits && hits != NULL) {
        for (k = 0; k < cells; k++) {
            hits[k] = hda_get_be16(data + LD_CELL * cells + LD_HITS * k);
        }
    }
}

uint32_t hda_msg_map_elem(uint8_t map)
{
#define MAP_ELEM(id, t) case id: return HDA_WT_SIZE_##t;
    switch (map) {
    HDA_MSG_MAP_ELEMS(MAP_ELEM)
    default: return 0u;
    }
#undef MAP_ELEM
}

int hda_msg_decode_map_req(const uint8_t *b, size_t n, hda_msg_map_req_t *q)
{
    int rc = hda_msg_decode_exact(b, n, q, &hda_msg_desc_map_req);
    if (rc == HDA_OK && hda_msg_map_elem(q->map) == 0u) {
        return HDA_ERR_MSG;
    }
    return rc;
}

/* ------------------------------------------------------------ telemetry out */
int hda_msg_encode_ack(hda_wr_t *w, const hda_msg_ack_t *a) { return hda_msg_encode_desc(w, a, &hda_msg_desc_ack); }

int hda_msg_encode_reject(hda_wr_t *w, const hda_msg_reject_t *a)
{
    return hda_msg_encode_desc(w, a, &hda_msg_desc_reject);
}

int hda_msg_encode_pose_tm(hda_wr_t *w, int32_t status, const hda_frame_result_t *r)
{
    hda_msg_call_status_t cs;
    if (w == NULL || r == NULL) {
        return HDA_ERR_NULL;
    }
    cs.status = status;
    hda_msg_put(w, &cs, &hda_msg_desc_call_status);
    hda_msg_put(w, r, &hda_msg_desc_pose);
    return wr_done(w);
}

int hda_msg_encode_sites(hda_wr_t *w, int32_t status, const hda_haa_result_t *r)
{
    hda_msg_call_status_t cs;
    uint32_t k;
    if (w == NULL || r == NULL) {
        return HDA_ERR_NULL;
    }
    if (r->n_sites > HDA_MAX_SITES) {
        return HDA_ERR_RANGE;
    }
    cs.status = status;
    hda_msg_put(w, &cs, &hda_msg_desc_call_status);
    hda_msg_put(w, r, &hda_msg_desc_sites);
    for (k = 0; k < r->n_sites; k++) {
        hda_msg_put(w, &r->sites[k], &hda_msg_desc_site);
    }
    return wr_done(w);
}

int hda_msg_encode_anchor(hda_wr_t *w, const hda_reanchor_t *r)
{
    return hda_msg_encode_desc(w, r, &hda_msg_desc_anchor);
}

int hda_msg_encode_map_tile_hdr(hda_wr_t *w, const hda_msg_map_tile_t *t)
{
    return hda_msg_encode_desc(w, t, &hda_msg_desc_map_tile);
}

int hda_msg_put_map_cells(hda_wr_t *w, uint8_t map, const void *cells, size_t n)
{
    const uint8_t *src = (const uint8_t *)cells;
    uint32_t es = hda_msg_map_elem(map);
    uint8_t *q;
    size_t k;
    if (w == NULL || cells == NULL) {
        return HDA_ERR_NULL;
    }
    if (es == 0u || n > (SIZE_MAX / es)) {
        return HDA_ERR_RANGE;
    }
    q = hda_wr_reserve(w, n * es);
    if (q == NULL) {
        return wr_done(w);
    }
    for (k = 0; k < n; k++) {
        if (es == 4u) {
            uint32_t v;
            memcpy(&v, src + 4u * k, sizeof v);
            hda_put_be32(q + 4u * k, v);
        } else if (es == 2u) {
            uint16_t v;
            memcpy(&v, src + 2u * k, sizeof v);
            hda_put_be16(q + 2u * k, v);
        } else {
            q[k] = src[k];
        }
    }
    return HDA_OK;
}

int hda_msg_encode_status(hda_wr_t *w, const hda_msg_status_t *s)
{
    hda_msg_status_t t;
    if (w == NULL || s == NULL) {
        return HDA_ERR_NULL;
    }
    t = *s;
    t.n_counters = (uint32_t)HDA_CNT_N;
    return hda_msg_encode_desc(w, &t, &hda_msg_desc_status);
}
