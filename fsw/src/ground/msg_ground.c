/* Ground-side message codecs: the same descriptions (link/msg_desc.h) and walker (link/msg.c) as
 * the flight side, in the other direction. Not part of the flight library. */
#include <stddef.h>
#include <string.h>

#include "ground/msg_ground.h"
#include "hda/hda_status.h"

/* ------------------------------------------------------------ telecommands out */
int hda_msg_encode_config(hda_wr_t *w, const hda_config_t *c)
{
    return hda_msg_encode_desc(w, c, &hda_msg_desc_config);
}

int hda_msg_encode_reset(hda_wr_t *w, const hda_msg_reset_t *r)
{
    return hda_msg_encode_desc(w, r, &hda_msg_desc_reset);
}

int hda_msg_encode_frame_hdr(hda_wr_t *w, const hda_msg_frame_hdr_t *h)
{
    return hda_msg_encode_desc(w, h, &hda_msg_desc_frame_hdr);
}

int hda_msg_encode_haa(hda_wr_t *w, const hda_haa_params_t *p)
{
    return hda_msg_encode_desc(w, p, &hda_msg_desc_haa);
}

int hda_msg_encode_load_dem_hdr(hda_wr_t *w, const hda_msg_load_dem_t *h)
{
    return hda_msg_encode_desc(w, h, &hda_msg_desc_load_dem);
}

int hda_msg_encode_map_req(hda_wr_t *w, const hda_msg_map_req_t *q)
{
    return hda_msg_encode_desc(w, q, &hda_msg_desc_map_req);
}

/* ------------------------------------------------------------ telemetry in */
int hda_msg_decode_ack(const uint8_t *b, size_t n, hda_msg_ack_t *a)
{
    return hda_msg_decode_exact(b, n, a, &hda_msg_desc_ack);
}

int hda_msg_decode_reject(const uint8_t *b, size_t n, hda_msg_reject_t *a)
{
    return hda_msg_decode_exact(b, n, a, &hda_msg_desc_reject);
}

int hda_msg_decode_pose_tm(const uint8_t *b, size_t n, int32_t *status, hda_frame_result_t *r)
{
    hda_msg_call_status_t cs;
    hda_rd_t rd;
    if (b == NULL || r == NULL || status == NULL) {
        return HDA_ERR_NULL;
    }
    if (n != HDA_MSG_POSE_LEN) {
        return HDA_ERR_MSG;
    }
    memset(r, 0, sizeof *r);
    hda_rd_init(&rd, b, n);
    hda_msg_get(&rd, &cs, &hda_msg_desc_call_status);
    hda_msg_get(&rd, r, &hda_msg_desc_pose);
    *status = cs.status;
    return (rd.err != 0 || rd.off != rd.n) ? HDA_ERR_MSG : HDA_OK;
}

int hda_msg_decode_sites(const uint8_t *b, size_t n, int32_t *status, hda_haa_result_t *r)
{
    hda_msg_call_status_t cs;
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
    hda_msg_get(&rd, &cs, &hda_msg_desc_call_status);
    hda_msg_get(&rd, r, &hda_msg_desc_sites);
    *status = cs.status;
    if (r->n_sites > HDA_MAX_SITES || n != HDA_MSG_SITES_HDR_LEN + (size_t)r->n_sites * HDA_MSG_SITE_LEN) {
        return HDA_ERR_MSG;
    }
    for (k = 0; k < r->n_sites; k++) {
        hda_msg_get(&rd, &r->sites[k], &hda_msg_desc_site);
    }
    return (rd.err != 0 || rd.off != rd.n) ? HDA_ERR_MSG : HDA_OK;
}

int hda_msg_decode_map_tile(const uint8_t *b, size_t n, hda_msg_map_tile_t *t, const uint8_t **data)
{
    if (b == NULL || t == NULL || data == NULL) {
        return HDA_ERR_NULL;
    }
    *data = NULL;
    if (n < HDA_MSG_MAP_TILE_HDR_LEN ||
        hda_msg_decode_exact(b, HDA_MSG_MAP_TILE_HDR_LEN, t, &hda_msg_desc_map_tile) != HDA_OK) {
        return HDA_ERR_MSG;
    }
    if (t->elem != hda_msg_map_elem(t->map) || (uint32_t)t->row0 + t->nrows > t->rows ||
        n != HDA_MSG_MAP_TILE_HDR_LEN + (size_t)t->nrows * t->cols * t->elem) {
        return HDA_ERR_MSG;
    }
    *data = b + HDA_MSG_MAP_TILE_HDR_LEN;
    return HDA_OK;
}

int hda_msg_decode_status(const uint8_t *b, size_t n, hda_msg_status_t *s)
{
    int rc = hda_msg_decode_exact(b, n, s, &hda_msg_desc_status);
    if (rc == HDA_OK && s->n_counters != (uint32_t)HDA_CNT_N) {
        return HDA_ERR_MSG;
    }
    return rc;
}

int hda_msg_decode_anchor(const uint8_t *b, size_t n, hda_reanchor_t *r)
{
    if (b == NULL || r == NULL) {
        return HDA_ERR_NULL;
    }
    return hda_msg_decode_exact(b, n, r, &hda_msg_desc_anchor);
}
