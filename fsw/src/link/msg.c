/* Message body codecs, big-endian, field by field (docs/icd.md section 4). */
#include <stddef.h>
#include <string.h>

#include "hda/hda_status.h"
#include "link/msg.h"
#include "link/msg_desc.h"

static int wr_done(const hda_wr_t *w) { return w->err != 0 ? w->err : HDA_OK; }

static int rd_done(const hda_rd_t *r)
{
    if (r->err != 0 || r->off != r->n) {
        return HDA_ERR_MSG;
    }
    return HDA_OK;
}

void hda_msg_put_pose(hda_wr_t *w, const hda_pose_t *p)
{
    hda_wr_f64(w, p->t.x);
    hda_wr_f64(w, p->t.y);
    hda_wr_f64(w, p->t.z);
    hda_wr_f64(w, p->q.w);
    hda_wr_f64(w, p->q.x);
    hda_wr_f64(w, p->q.y);
    hda_wr_f64(w, p->q.z);
}

void hda_msg_get_pose(hda_rd_t *r, hda_pose_t *p)
{
    p->t.x = hda_rd_f64(r);
    p->t.y = hda_rd_f64(r);
    p->t.z = hda_rd_f64(r);
    p->q.w = hda_rd_f64(r);
    p->q.x = hda_rd_f64(r);
    p->q.y = hda_rd_f64(r);
    p->q.z = hda_rd_f64(r);
}

/* ------------------------------------------------------------ messages described as data */
/* CONFIGURE and RUN_HAA are walked from their field lists (msg_desc.h): encode, decode and the
 * length all come from the one description. */
typedef enum { FT_U32 = 0, FT_F64 = 1 } field_type_t;
#define FIELD_SIZE_U32 4u
#define FIELD_SIZE_F64 8u

typedef struct msg_field {
    uint8_t type;  /**< field_type_t */
    size_t off;    /**< offsetof the member in its structure */
} msg_field_t;

#define CONFIG_FIELD(t, m) { FT_##t, offsetof(hda_config_t, m) },
#define HAA_FIELD(t, m) { FT_##t, offsetof(hda_haa_params_t, m) },
static const msg_field_t k_config_fields[] = { HDA_MSG_CONFIG_FIELDS(CONFIG_FIELD) };
static const msg_field_t k_haa_fields[] = { HDA_MSG_HAA_FIELDS(HAA_FIELD) };
#define N_FIELDS(a) (sizeof(a) / sizeof((a)[0]))

/* Compile-time checks: each member has the size of its wire type, and the lengths of the ICD. */
#define FIELD_LEN(t, m) +FIELD_SIZE_##t
#define CONFIG_SIZE_OK(t, m) unsigned int : (sizeof(((hda_config_t *)0)->m) == FIELD_SIZE_##t ? 1 : -1);
#define HAA_SIZE_OK(t, m) unsigned int : (sizeof(((hda_haa_params_t *)0)->m) == FIELD_SIZE_##t ? 1 : -1);
struct msg_desc_checks {
    unsigned int config_len_ok : ((0u HDA_MSG_CONFIG_FIELDS(FIELD_LEN)) == HDA_MSG_CONFIG_LEN ? 1 : -1);
    unsigned int haa_len_ok : ((0u HDA_MSG_HAA_FIELDS(FIELD_LEN)) == HDA_MSG_HAA_LEN ? 1 : -1);
    HDA_MSG_CONFIG_FIELDS(CONFIG_SIZE_OK)
    HDA_MSG_HAA_FIELDS(HAA_SIZE_OK)
};

static void put_fields(hda_wr_t *w, const void *s, const msg_field_t *f, size_t n)
{
    const uint8_t *base = (const uint8_t *)s;
    size_t i;
    for (i = 0; i < n; i++) {
        if (f[i].type == FT_U32) {
            uint32_t v;
            memcpy(&v, base + f[i].off, sizeof v);
            hda_wr_u32(w, v);
        } else {
            double v;
            memcpy(&v, base + f[i].off, sizeof v);
            hda_wr_f64(w, v);
        }
    }
}

static void get_fields(hda_rd_t *r, void *s, const msg_field_t *f, size_t n)
{
    uint8_t *base = (uint8_t *)s;
    size_t i;
    for (i = 0; i < n; i++) {
        if (f[i].type == FT_U32) {
            uint32_t v = hda_rd_u32(r);
            memcpy(base + f[i].off, &v, sizeof v);
        } else {
            double v = hda_rd_f64(r);
            memcpy(base + f[i].off, &v, sizeof v);
        }
    }
}

/* ------------------------------------------------------------ configure */
int hda_msg_encode_config(hda_wr_t *w, const hda_config_t *c)
{
    if (w == NULL || c == NULL) {
        return HDA_ERR_NULL;
    }
    put_fields(w, c, k_config_fields, N_FIELDS(k_config_fields));
    return wr_done(w);
}

int hda_msg_decode_config(const uint8_t *b, size_t n, hda_config_t *c)
{
    hda_rd_t r;
    if (b == NULL || c == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_CONFIG_LEN) {
        return HDA_ERR_MSG;
    }
    memset(c, 0, sizeof *c);
    hda_rd_init(&r, b, n);
    get_fields(&r, c, k_config_fields, N_FIELDS(k_config_fields));
    return rd_done(&r);
}

/* ------------------------------------------------------------ frame */
uint32_t hda_msg_range_size(uint8_t format)
{
    switch (format) {
    case HDA_RANGE_U16: return 2u;
    case HDA_RANGE_U32: return 4u;
    case HDA_RANGE_F32: return 4u;
    default: return 0u;
    }
}

int hda_msg_encode_frame_hdr(hda_wr_t *w, const hda_msg_frame_hdr_t *h)
{
    if (w == NULL || h == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_u32(w, h->number);
    hda_wr_f64(w, h->time_s);
    hda_wr_u16(w, h->cols);
    hda_wr_u16(w, h->rows);
    hda_wr_u16(w, h->row0);
    hda_wr_u16(w, h->nrows);
    hda_wr_u8(w, h->format);
    hda_wr_u8(w, h->has_flags);
    hda_wr_u16(w, 0);
    hda_wr_f64(w, h->range_scale);
    hda_msg_put_pose(w, &h->prior);
    return wr_done(w);
}

int hda_msg_decode_frame(const uint8_t *b, size_t n, hda_msg_frame_hdr_t *h, const uint8_t **payload)
{
    hda_rd_t r;
    uint32_t es;
    size_t cells;
    if (b == NULL || h == NULL || payload == NULL) {
        return HDA_ERR_NULL;
    }
    *payload = NULL;
    if (n < HDA_MSG_FRAME_HDR_LEN) {
        return HDA_ERR_MSG;
    }
    hda_rd_init(&r, b, HDA_MSG_FRAME_HDR_LEN);
    h->number = hda_rd_u32(&r);
    h->time_s = hda_rd_f64(&r);
    h->cols = hda_rd_u16(&r);
    h->rows = hda_rd_u16(&r);
    h->row0 = hda_rd_u16(&r);
    h->nrows = hda_rd_u16(&r);
    h->format = hda_rd_u8(&r);
    h->has_flags = hda_rd_u8(&r);
    (void)hda_rd_u16(&r);
    h->range_scale = hda_rd_f64(&r);
    hda_msg_get_pose(&r, &h->prior);
    if (rd_done(&r) != HDA_OK) {
        return HDA_ERR_MSG;
    }
    es = hda_msg_range_size(h->format);
    if (es == 0u || h->has_flags > 1u || h->cols == 0u || h->rows == 0u || h->nrows == 0u ||
        (uint32_t)h->row0 + h->nrows > h->rows) {
        return HDA_ERR_MSG;
    }
    /* integer ranges need a usable scale: finite, positive, at most 1 m per count */
    if (h->format != HDA_RANGE_F32 &&
        (!(h->range_scale > 0.0) || !(h->range_scale <= 1.0))) {
        return HDA_ERR_MSG;
    }
    cells = (size_t)h->cols * h->nrows;
    if (n != HDA_MSG_FRAME_HDR_LEN + cells * (es + h->has_flags)) {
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
            uint32_t c = hda_get_be16(payload + 2u * i);
            out[i] = (c == 0u) ? 0.0f : (float)((double)c * scale);
        } else if (format == HDA_RANGE_U32) {
            uint32_t c = hda_get_be32(payload + 4u * i);
            out[i] = (c == 0u) ? 0.0f : (float)((double)c * scale);
        } else {
            uint32_t u = hda_get_be32(payload + 4u * i);
            float v;
            memcpy(&v, &u, sizeof v);
            out[i] = v;
        }
    }
}

/* ------------------------------------------------------------ HAA */
int hda_msg_encode_haa(hda_wr_t *w, const hda_haa_params_t *p)
{
    if (w == NULL || p == NULL) {
        return HDA_ERR_NULL;
    }
    put_fields(w, p, k_haa_fields, N_FIELDS(k_haa_fields));
    return wr_done(w);
}

int hda_msg_decode_haa(const uint8_t *b, size_t n, hda_haa_params_t *p)
{
    hda_rd_t r;
    if (b == NULL || p == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_HAA_LEN) {
        return HDA_ERR_MSG;
    }
    memset(p, 0, sizeof *p);
    hda_rd_init(&r, b, n);
    get_fields(&r, p, k_haa_fields, N_FIELDS(k_haa_fields));
    return rd_done(&r);
}

/* ------------------------------------------------------------ pose telemetry */
int hda_msg_encode_pose_tm(hda_wr_t *w, int32_t status, const hda_frame_result_t *r)
{
    int k;
    if (w == NULL || r == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_i32(w, status);
    hda_wr_u32(w, r->number);
    hda_msg_put_pose(w, &r->pose);
    for (k = 0; k < 36; k++) {
        hda_wr_f64(w, r->cov[k]);
    }
    hda_wr_u32(w, r->reg_status);
    hda_wr_u32(w, r->degenerate_dirs);
    hda_wr_u32(w, r->iterations);
    hda_wr_f64(w, r->residual_rms_m);
    hda_wr_f64(w, r->inlier_frac);
    hda_wr_f64(w, r->correction_m);
    hda_wr_f64(w, r->correction_rad);
    hda_wr_u32(w, r->px_used);
    hda_wr_u32(w, r->px_flagged);
    hda_wr_u32(w, r->px_no_return);
    hda_wr_u32(w, r->px_off_dem);
    hda_wr_u32(w, r->px_outlier);
    hda_wr_u32(w, r->cells_hit);
    return wr_done(w);
}

int hda_msg_decode_pose_tm(const uint8_t *b, size_t n, int32_t *status, hda_frame_result_t *r)
{
    hda_rd_t rd;
    int k;
    if (b == NULL || r == NULL || status == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_POSE_LEN) {
        return HDA_ERR_MSG;
    }
    memset(r, 0, sizeof *r);
    hda_rd_init(&rd, b, n);
    *status = hda_rd_i32(&rd);
    r->number = hda_rd_u32(&rd);
    hda_msg_get_pose(&rd, &r->pose);
    for (k = 0; k < 36; k++) {
        r->cov[k] = hda_rd_f64(&rd);
    }
    r->reg_status = hda_rd_u32(&rd);
    r->degenerate_dirs = hda_rd_u32(&rd);
    r->iterations = hda_rd_u32(&rd);
    r->residual_rms_m = hda_rd_f64(&rd);
    r->inlier_frac = hda_rd_f64(&rd);
    r->correction_m = hda_rd_f64(&rd);
    r->correction_rad = hda_rd_f64(&rd);
    r->px_used = hda_rd_u32(&rd);
    r->px_flagged = hda_rd_u32(&rd);
    r->px_no_return = hda_rd_u32(&rd);
    r->px_off_dem = hda_rd_u32(&rd);
    r->px_outlier = hda_rd_u32(&rd);
    r->cells_hit = hda_rd_u32(&rd);
    return rd_done(&rd);
}

/* ------------------------------------------------------------ sites */
int hda_msg_encode_sites(hda_wr_t *w, int32_t status, const hda_haa_result_t *r)
{
    uint32_t k, n;
    if (w == NULL || r == NULL) {
        return HDA_ERR_NULL;
    }
    n = (r->n_sites <= HDA_MAX_SITES) ? r->n_sites : HDA_MAX_SITES;
    hda_wr_i32(w, status);
    hda_wr_u32(w, n);
    hda_wr_f64(w, r->aim_x);
    hda_wr_f64(w, r->aim_y);
    hda_wr_u32(w, r->n_evaluated);
    hda_wr_u32(w, r->n_safe);
    hda_wr_u32(w, r->n_candidates);
    hda_wr_u32(w, r->n_rock);
    hda_wr_u32(w, r->n_hole);
    hda_wr_u32(w, r->n_slope);
    hda_wr_u32(w, r->n_lowconf);
    hda_wr_u32(w, r->n_outside);
    hda_wr_f64(w, r->h_tol_used_m);
    for (k = 0; k < n; k++) {
        const hda_haa_site_t *s = &r->sites[k];
        hda_wr_f64(w, s->x);
        hda_wr_f64(w, s->y);
        hda_wr_f64(w, s->z);
        hda_wr_u32(w, s->row);
        hda_wr_u32(w, s->col);
        hda_wr_f64(w, s->slope_rad);
        hda_wr_f64(w, s->roughness_m);
        hda_wr_u32(w, s->margin);
        hda_wr_f64(w, s->confidence);
        hda_wr_f64(w, s->divert_m);
        hda_wr_f64(w, s->score);
    }
    return wr_done(w);
}

int hda_msg_decode_sites(const uint8_t *b, size_t n, int32_t *status, hda_haa_result_t *r)
{
    hda_rd_t rd;
    uint32_t k;
    if (b == NULL || r == NULL || status == NULL) {
        return HDA_ERR_NULL;
    }
    if (n < HDA_MSG_SITES_HDR_LEN) {
        return HDA_ERR_MSG;
    }
    memset(r, 0, sizeof *r);
    hda_rd_init(&rd, b, n);
    *status = hda_rd_i32(&rd);
    r->n_sites = hda_rd_u32(&rd);
    if (r->n_sites > HDA_MAX_SITES || n != HDA_MSG_SITES_HDR_LEN + (size_t)r->n_sites * HDA_MSG_SITE_LEN) {
        return HDA_ERR_MSG;
    }
    r->aim_x = hda_rd_f64(&rd);
    r->aim_y = hda_rd_f64(&rd);
    r->n_evaluated = hda_rd_u32(&rd);
    r->n_safe = hda_rd_u32(&rd);
    r->n_candidates = hda_rd_u32(&rd);
    r->n_rock = hda_rd_u32(&rd);
    r->n_hole = hda_rd_u32(&rd);
    r->n_slope = hda_rd_u32(&rd);
    r->n_lowconf = hda_rd_u32(&rd);
    r->n_outside = hda_rd_u32(&rd);
    r->h_tol_used_m = hda_rd_f64(&rd);
    for (k = 0; k < r->n_sites; k++) {
        hda_haa_site_t *s = &r->sites[k];
        s->x = hda_rd_f64(&rd);
        s->y = hda_rd_f64(&rd);
        s->z = hda_rd_f64(&rd);
        s->row = hda_rd_u32(&rd);
        s->col = hda_rd_u32(&rd);
        s->slope_rad = hda_rd_f64(&rd);
        s->roughness_m = hda_rd_f64(&rd);
        s->margin = hda_rd_u32(&rd);
        s->confidence = hda_rd_f64(&rd);
        s->divert_m = hda_rd_f64(&rd);
        s->score = hda_rd_f64(&rd);
    }
    return rd_done(&rd);
}

/* ------------------------------------------------------------ ack / reject */
int hda_msg_encode_ack(hda_wr_t *w, const hda_msg_ack_t *a)
{
    if (w == NULL || a == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_u16(w, a->apid);
    hda_wr_u16(w, a->seq);
    hda_wr_i32(w, a->status);
    hda_wr_u32(w, a->info);
    return wr_done(w);
}

int hda_msg_decode_ack(const uint8_t *b, size_t n, hda_msg_ack_t *a)
{
    hda_rd_t r;
    if (b == NULL || a == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_ACK_LEN) {
        return HDA_ERR_MSG;
    }
    hda_rd_init(&r, b, n);
    a->apid = hda_rd_u16(&r);
    a->seq = hda_rd_u16(&r);
    a->status = hda_rd_i32(&r);
    a->info = hda_rd_u32(&r);
    return rd_done(&r);
}

int hda_msg_encode_reject(hda_wr_t *w, const hda_msg_reject_t *a)
{
    if (w == NULL || a == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_i32(w, a->reason);
    hda_wr_u16(w, a->apid);
    hda_wr_u16(w, a->seq);
    hda_wr_u32(w, a->total);
    return wr_done(w);
}

int hda_msg_decode_reject(const uint8_t *b, size_t n, hda_msg_reject_t *a)
{
    hda_rd_t r;
    if (b == NULL || a == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_REJECT_LEN) {
        return HDA_ERR_MSG;
    }
    hda_rd_init(&r, b, n);
    a->reason = hda_rd_i32(&r);
    a->apid = hda_rd_u16(&r);
    a->seq = hda_rd_u16(&r);
    a->total = hda_rd_u32(&r);
    return rd_done(&r);
}

/* ------------------------------------------------------------ maps */
uint32_t hda_msg_map_elem(uint8_t map)
{
    switch (map) {
    case HDA_MAP_DEM: return 4u;
    case HDA_MAP_DEM_RAW: return 4u;
    case HDA_MAP_CONF: return 2u;
    case HDA_MAP_CLASS: return 1u;
    case HDA_MAP_SAFE: return 1u;
    default: return 0u;
    }
}

int hda_msg_encode_map_req(hda_wr_t *w, const hda_msg_map_req_t *q)
{
    if (w == NULL || q == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_u8(w, q->map);
    hda_wr_u8(w, 0);
    hda_wr_u16(w, q->tile);
    hda_wr_u32(w, q->tile_bytes);
    return wr_done(w);
}

int hda_msg_decode_map_req(const uint8_t *b, size_t n, hda_msg_map_req_t *q)
{
    hda_rd_t r;
    if (b == NULL || q == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_MAP_REQ_LEN) {
        return HDA_ERR_MSG;
    }
    hda_rd_init(&r, b, n);
    q->map = hda_rd_u8(&r);
    (void)hda_rd_u8(&r);
    q->tile = hda_rd_u16(&r);
    q->tile_bytes = hda_rd_u32(&r);
    if (hda_msg_map_elem(q->map) == 0u) {
        return HDA_ERR_MSG;
    }
    return rd_done(&r);
}

int hda_msg_encode_map_tile_hdr(hda_wr_t *w, const hda_msg_map_tile_t *t)
{
    if (w == NULL || t == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_u8(w, t->map);
    hda_wr_u8(w, t->elem);
    hda_wr_u16(w, t->tile);
    hda_wr_u16(w, t->n_tiles);
    hda_wr_u16(w, t->rows);
    hda_wr_u16(w, t->cols);
    hda_wr_u16(w, t->row0);
    hda_wr_u16(w, t->nrows);
    hda_wr_u16(w, 0);
    return wr_done(w);
}

int hda_msg_decode_map_tile(const uint8_t *b, size_t n, hda_msg_map_tile_t *t, const uint8_t **data)
{
    hda_rd_t r;
    if (b == NULL || t == NULL || data == NULL) {
        return HDA_ERR_NULL;
    }
    *data = NULL;
    if (n < HDA_MSG_MAP_TILE_HDR_LEN) {
        return HDA_ERR_MSG;
    }
    hda_rd_init(&r, b, HDA_MSG_MAP_TILE_HDR_LEN);
    t->map = hda_rd_u8(&r);
    t->elem = hda_rd_u8(&r);
    t->tile = hda_rd_u16(&r);
    t->n_tiles = hda_rd_u16(&r);
    t->rows = hda_rd_u16(&r);
    t->cols = hda_rd_u16(&r);
    t->row0 = hda_rd_u16(&r);
    t->nrows = hda_rd_u16(&r);
    (void)hda_rd_u16(&r);
    if (rd_done(&r) != HDA_OK || t->elem != hda_msg_map_elem(t->map) || (uint32_t)t->row0 + t->nrows > t->rows ||
        n != HDA_MSG_MAP_TILE_HDR_LEN + (size_t)t->nrows * t->cols * t->elem) {
        return HDA_ERR_MSG;
    }
    *data = b + HDA_MSG_MAP_TILE_HDR_LEN;
    return HDA_OK;
}

/* ------------------------------------------------------------ load DEM */
int hda_msg_encode_load_dem_hdr(hda_wr_t *w, const hda_msg_load_dem_t *h)
{
    if (w == NULL || h == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_u16(w, h->rows);
    hda_wr_u16(w, h->cols);
    hda_wr_u16(w, h->row0);
    hda_wr_u16(w, h->nrows);
    hda_wr_u8(w, h->has_hits);
    hda_wr_u8(w, 0);
    hda_wr_u16(w, 0);
    return wr_done(w);
}

int hda_msg_decode_load_dem(const uint8_t *b, size_t n, hda_msg_load_dem_t *h, const uint8_t **data)
{
    hda_rd_t r;
    size_t cells;
    if (b == NULL || h == NULL || data == NULL) {
        return HDA_ERR_NULL;
    }
    *data = NULL;
    if (n < HDA_MSG_LOAD_DEM_HDR_LEN) {
        return HDA_ERR_MSG;
    }
    hda_rd_init(&r, b, HDA_MSG_LOAD_DEM_HDR_LEN);
    h->rows = hda_rd_u16(&r);
    h->cols = hda_rd_u16(&r);
    h->row0 = hda_rd_u16(&r);
    h->nrows = hda_rd_u16(&r);
    h->has_hits = hda_rd_u8(&r);
    (void)hda_rd_u8(&r);
    (void)hda_rd_u16(&r);
    cells = (size_t)h->nrows * h->cols;
    if (rd_done(&r) != HDA_OK || h->has_hits > 1u || h->nrows == 0u || (uint32_t)h->row0 + h->nrows > h->rows ||
        n != HDA_MSG_LOAD_DEM_HDR_LEN + cells * (4u + 2u * (size_t)h->has_hits)) {
        return HDA_ERR_MSG;
    }
    *data = b + HDA_MSG_LOAD_DEM_HDR_LEN;
    return HDA_OK;
}

/* ------------------------------------------------------------ status */
int hda_msg_encode_status(hda_wr_t *w, const hda_msg_status_t *s)
{
    uint32_t k;
    if (w == NULL || s == NULL) {
        return HDA_ERR_NULL;
    }
    hda_wr_u32(w, s->state);
    hda_wr_u32(w, s->frames);
    hda_wr_i32(w, s->last_error);
    hda_wr_u16(w, s->last_error_apid);
    hda_wr_u16(w, s->link);
    hda_wr_u64(w, s->ctx_bytes);
    hda_wr_u32(w, s->uptime_ms);
    hda_wr_u32(w, s->version);
    hda_wr_u32(w, (uint32_t)HDA_CNT_N);
    hda_wr_u32(w, 0);
    for (k = 0; k < (uint32_t)HDA_CNT_N; k++) {
        hda_wr_u32(w, s->cnt[k]);
    }
    return wr_done(w);
}

int hda_msg_decode_status(const uint8_t *b, size_t n, hda_msg_status_t *s)
{
    hda_rd_t r;
    uint32_t k;
    if (b == NULL || s == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_STATUS_LEN) {
        return HDA_ERR_MSG;
    }
    memset(s, 0, sizeof *s);
    hda_rd_init(&r, b, n);
    s->state = hda_rd_u32(&r);
    s->frames = hda_rd_u32(&r);
    s->last_error = hda_rd_i32(&r);
    s->last_error_apid = hda_rd_u16(&r);
    s->link = hda_rd_u16(&r);
    s->ctx_bytes = hda_rd_u64(&r);
    s->uptime_ms = hda_rd_u32(&r);
    s->version = hda_rd_u32(&r);
    s->n_counters = hda_rd_u32(&r);
    s->reserved = hda_rd_u32(&r);
    for (k = 0; k < (uint32_t)HDA_CNT_N; k++) {
        s->cnt[k] = hda_rd_u32(&r);
    }
    if (s->n_counters != (uint32_t)HDA_CNT_N) {
        return HDA_ERR_MSG;
    }
    return rd_done(&r);
}
