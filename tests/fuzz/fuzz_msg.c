/* Every message decoder of fsw/src/link/msg.c on the same arbitrary body.
 * A body that decodes re-encodes to one that decodes to the same fields. */
#include "fuzz.h"
#include "hda/hda_status.h"
#include "ground/msg_ground.h"
#include "link/msg.h"

static uint8_t out[65536u];
static uint8_t out2[65536u];

#define RD_OK(rc) FZ_CHECK((rc) == HDA_OK || (rc) == HDA_ERR_MSG)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_wr_t w;
    int rc;
    int32_t st, st2;
    uint8_t *b = malloc(size + 1u); /* exact size for ASan */
    FZ_CHECK(b != NULL);
    if (size > 0u) {
        memcpy(b, data, size);
    }
    { /* configure */
        hda_config_t c, c2;
        memset(&c, 0, sizeof c);
        memset(&c2, 0, sizeof c2);
        rc = hda_msg_decode_config(b, size, &c);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_config(&w, &c) == HDA_OK && w.n == HDA_MSG_CONFIG_LEN);
            FZ_CHECK(memcmp(out, b, size) == 0);
            FZ_CHECK(hda_msg_decode_config(out, w.n, &c2) == HDA_OK && memcmp(&c, &c2, sizeof c) == 0);
        }
    }
    { /* frame */
        hda_msg_frame_hdr_t h, h2;
        const uint8_t *payload = NULL;
        memset(&h, 0, sizeof h);
        memset(&h2, 0, sizeof h2);
        rc = hda_msg_decode_frame(b, size, &h, &payload);
        RD_OK(rc);
        if (rc == HDA_OK) {
            size_t cells = (size_t)h.cols * h.nrows;
            float *r = malloc(cells * sizeof *r);
            FZ_CHECK(r != NULL && payload == b + HDA_MSG_FRAME_HDR_LEN);
            FZ_CHECK(size == HDA_MSG_FRAME_HDR_LEN + cells * (hda_msg_range_size(h.format) + h.has_flags));
            hda_msg_ranges_to_float(payload, h.format, h.range_scale, cells, r);
            free(r);
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_frame_hdr(&w, &h) == HDA_OK && w.n == HDA_MSG_FRAME_HDR_LEN);
            hda_wr_bytes(&w, payload, size - HDA_MSG_FRAME_HDR_LEN);
            FZ_CHECK(w.err == 0 && hda_msg_decode_frame(out, w.n, &h2, &payload) == HDA_OK);
            FZ_CHECK(memcmp(&h, &h2, sizeof h) == 0);
        }
    }
    { /* HAA parameters */
        hda_haa_params_t p, p2;
        memset(&p2, 0, sizeof p2);
        rc = hda_msg_decode_haa(b, size, &p);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_haa(&w, &p) == HDA_OK && w.n == HDA_MSG_HAA_LEN);
            FZ_CHECK(hda_msg_decode_haa(out, w.n, &p2) == HDA_OK && memcmp(&p, &p2, sizeof p) == 0);
        }
    }
    { /* pose telemetry */
        hda_frame_result_t r, r2;
        memset(&r2, 0, sizeof r2);
        rc = hda_msg_decode_pose_tm(b, size, &st, &r);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_pose_tm(&w, st, &r) == HDA_OK && w.n == HDA_MSG_POSE_LEN);
            FZ_CHECK(hda_msg_decode_pose_tm(out, w.n, &st2, &r2) == HDA_OK && st == st2);
            /* px_coarse is not on the wire: both decodes leave it 0 */
            FZ_CHECK(memcmp(&r, &r2, sizeof r) == 0);
        }
    }
    { /* sites */
        hda_haa_result_t r, r2;
        memset(&r2, 0, sizeof r2);
        rc = hda_msg_decode_sites(b, size, &st, &r);
        RD_OK(rc);
        if (rc == HDA_OK) {
            FZ_CHECK(r.n_sites <= HDA_MAX_SITES);
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_sites(&w, st, &r) == HDA_OK && w.n == size);
            FZ_CHECK(hda_msg_decode_sites(out, w.n, &st2, &r2) == HDA_OK && st == st2);
            FZ_CHECK(memcmp(&r, &r2, sizeof r) == 0);
        }
    }
    { /* anchor (the map frame against its anchor) */
        hda_reanchor_t r, r2;
        memset(&r2, 0, sizeof r2);
        rc = hda_msg_decode_anchor(b, size, &r);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_anchor(&w, &r) == HDA_OK && w.n == size && memcmp(out, b, size) == 0);
            FZ_CHECK(hda_msg_decode_anchor(out, w.n, &r2) == HDA_OK && memcmp(&r, &r2, sizeof r) == 0);
        }
    }
    { /* ack, reject */
        hda_msg_ack_t a, a2;
        hda_msg_reject_t j, j2;
        rc = hda_msg_decode_ack(b, size, &a);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_ack(&w, &a) == HDA_OK && w.n == size && memcmp(out, b, size) == 0);
            FZ_CHECK(hda_msg_decode_ack(out, w.n, &a2) == HDA_OK);
        }
        rc = hda_msg_decode_reject(b, size, &j);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_reject(&w, &j) == HDA_OK && w.n == size && memcmp(out, b, size) == 0);
            FZ_CHECK(hda_msg_decode_reject(out, w.n, &j2) == HDA_OK);
        }
    }
    { /* map request, map tile */
        hda_msg_map_req_t q, q2;
        hda_msg_map_tile_t t, t2;
        const uint8_t *d = NULL;
        memset(&q, 0, sizeof q);
        memset(&q2, 0, sizeof q2);
        rc = hda_msg_decode_map_req(b, size, &q);
        RD_OK(rc);
        if (rc == HDA_OK) {
            FZ_CHECK(hda_msg_map_elem(q.map) != 0u);
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_map_req(&w, &q) == HDA_OK && w.n == size);
            FZ_CHECK(hda_msg_decode_map_req(out, w.n, &q2) == HDA_OK && memcmp(&q, &q2, sizeof q) == 0);
        }
        memset(&t, 0, sizeof t);
        memset(&t2, 0, sizeof t2);
        rc = hda_msg_decode_map_tile(b, size, &t, &d);
        RD_OK(rc);
        if (rc == HDA_OK) {
            FZ_CHECK(d == b + HDA_MSG_MAP_TILE_HDR_LEN && t.elem == hda_msg_map_elem(t.map));
            FZ_CHECK((uint32_t)t.row0 + t.nrows <= t.rows);
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_map_tile_hdr(&w, &t) == HDA_OK && w.n == HDA_MSG_MAP_TILE_HDR_LEN);
            hda_wr_bytes(&w, d, size - HDA_MSG_MAP_TILE_HDR_LEN);
            FZ_CHECK(w.err == 0 && hda_msg_decode_map_tile(out, w.n, &t2, &d) == HDA_OK);
            FZ_CHECK(memcmp(&t, &t2, sizeof t) == 0);
        }
    }
    { /* load DEM */
        hda_msg_load_dem_t h, h2;
        const uint8_t *d = NULL;
        memset(&h, 0, sizeof h);
        memset(&h2, 0, sizeof h2);
        rc = hda_msg_decode_load_dem(b, size, &h, &d);
        RD_OK(rc);
        if (rc == HDA_OK) {
            FZ_CHECK(d == b + HDA_MSG_LOAD_DEM_HDR_LEN && (uint32_t)h.row0 + h.nrows <= h.rows);
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_load_dem_hdr(&w, &h) == HDA_OK && w.n == HDA_MSG_LOAD_DEM_HDR_LEN);
            hda_wr_bytes(&w, d, size - HDA_MSG_LOAD_DEM_HDR_LEN);
            FZ_CHECK(w.err == 0 && hda_msg_decode_load_dem(out, w.n, &h2, &d) == HDA_OK);
            FZ_CHECK(memcmp(&h, &h2, sizeof h) == 0);
        }
    }
    { /* reset */
        hda_msg_reset_t m, m2;
        rc = hda_msg_decode_reset(b, size, &m);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out, sizeof out);
            FZ_CHECK(hda_msg_encode_reset(&w, &m) == HDA_OK && w.n == size && memcmp(out, b, size) == 0);
            FZ_CHECK(hda_msg_decode_reset(out, w.n, &m2) == HDA_OK && m.mode == m2.mode);
        }
    }
    { /* status */
        hda_msg_status_t s, s2;
        memset(&s2, 0, sizeof s2);
        rc = hda_msg_decode_status(b, size, &s);
        RD_OK(rc);
        if (rc == HDA_OK) {
            hda_wr_init(&w, out2, sizeof out2);
            FZ_CHECK(hda_msg_encode_status(&w, &s) == HDA_OK && w.n == size);
            FZ_CHECK(hda_msg_decode_status(out2, w.n, &s2) == HDA_OK);
            FZ_CHECK(memcmp(&s, &s2, sizeof s) == 0);
        }
    }
    free(b);
    return 0;
}
