/* Message codecs: decode the Python-generated bodies, check field placement,
 * re-encode bit for bit, and reject malformed lengths. */
#include "hda_test.h"
#include "hda/hda_status.h"
#include "ground/msg_ground.h"
#include "link/msg.h"
#include "../vectors/link_vectors.h"

static uint8_t out[4096];

static void test_config(void **state)
{
    hda_config_t c;
    hda_wr_t w;
    (void)state;
    assert_int_equal(msg_config_len, HDA_MSG_CONFIG_LEN);
    assert_int_equal(hda_msg_decode_config(msg_config, msg_config_len, &c), HDA_OK);
    assert_int_equal(c.sensor.cols, 32);
    assert_true(c.sensor.f == 80.0);
    assert_true(c.sensor.range_max == 100.0);
    assert_true(c.sensor.beam_sigma_px == 0.4);
    assert_true(c.grid.x0 == -6.4);
    assert_true(c.grid.cell == 0.1);
    assert_int_equal(c.grid.rows, 128);
    assert_int_equal(c.sr.outlier_min_hits, 3);
    assert_int_equal(c.sr.filter_iters, 6);
    assert_int_equal(c.sr.filter_min_hits, 1);
    assert_int_equal(c.reg.enable, 0);
    assert_int_equal(c.reg.pixel_stride, 1);
    assert_true(c.reg.min_inlier_frac == 0.5);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_config(&w, &c), HDA_OK);
    assert_int_equal(w.n, msg_config_len);
    assert_memory_equal(out, msg_config, w.n);
    assert_int_equal(hda_msg_decode_config(msg_config, msg_config_len - 1, &c), HDA_ERR_MSG);
}

static void test_haa(void **state)
{
    hda_haa_params_t p;
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_haa(msg_haa, msg_haa_len, &p), HDA_OK);
    assert_true(p.radius_m == 1.0);
    assert_true(p.h_tol_m == 0.2);
    assert_int_equal(p.c_req, 1);
    assert_true(p.vehicle_pos.y == 2.0);
    assert_true(p.vehicle_att.x == 1.0);
    assert_true(p.divert_max_m == 6.0);
    assert_int_equal(p.n_sites, 3);
    assert_true(p.clear_m == 0.75); /* the last field */
    assert_int_equal(HDA_MSG_HAA_LEN, 152);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_haa(&w, &p), HDA_OK);
    assert_memory_equal(out, msg_haa, msg_haa_len);
}

static void test_frame(void **state)
{
    hda_msg_frame_hdr_t h;
    const uint8_t *pl;
    float r[12];
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_frame(msg_frame, msg_frame_len, &h, &pl), HDA_OK);
    assert_int_equal(h.number, 7);
    assert_true(h.time_s == 1.25);
    assert_int_equal(h.cols, 4);
    assert_int_equal(h.rows, 3);
    assert_int_equal(h.nrows, 3);
    assert_int_equal(h.format, HDA_RANGE_U16);
    assert_int_equal(h.has_flags, 1);
    assert_true(h.range_scale == 0.001);
    assert_true(h.prior.t.x == 0.5);
    assert_true(h.prior.t.z == 30.0);
    assert_true(h.prior.q.x == 1.0);
    hda_msg_ranges_to_float(pl, h.format, h.range_scale, 12, r);
    assert_true(r[0] == (float)(20000.0 * 0.001));
    assert_true(r[6] == 0.0f);
    assert_true(r[11] == (float)(25500.0 * 0.001));
    assert_int_equal(pl[24 + 11], 1); /* flag of the last pixel */
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_frame_hdr(&w, &h), HDA_OK);
    assert_memory_equal(out, msg_frame, HDA_MSG_FRAME_HDR_LEN);
    assert_int_equal(hda_msg_decode_frame(msg_frame, msg_frame_len - 1, &h, &pl), HDA_ERR_MSG);
    {
        /* integer ranges with an unusable scale (bytes 24..31, big-endian f64) are malformed */
        static uint8_t bad[sizeof msg_frame];
        static const uint8_t scales[4][8] = {{0x7F, 0xF8, 0, 0, 0, 0, 0, 0},  /* NaN */
                                             {0x7F, 0xF0, 0, 0, 0, 0, 0, 0},  /* +inf */
                                             {0, 0, 0, 0, 0, 0, 0, 0},        /* 0 */
                                             {0xBF, 0x50, 0x62, 0x4D, 0xD2, 0xF1, 0xA9, 0xFC}}; /* -0.001 */
        int k;
        for (k = 0; k < 4; k++) {
            memcpy(bad, msg_frame, msg_frame_len);
            memcpy(&bad[24], scales[k], 8);
            assert_int_equal(hda_msg_decode_frame(bad, msg_frame_len, &h, &pl), HDA_ERR_MSG);
        }
    }
    assert_int_equal(hda_msg_decode_frame(msg_frame_f32, msg_frame_f32_len, &h, &pl), HDA_OK);
    assert_int_equal(h.row0, 2);
    assert_int_equal(h.nrows, 1);
    hda_msg_ranges_to_float(pl, h.format, h.range_scale, 4, r);
    assert_true(r[1] == 20.5f);
}

static void test_pose(void **state)
{
    hda_frame_result_t r;
    int32_t st;
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_pose_tm(msg_pose, msg_pose_len, &st, &r), HDA_OK);
    assert_int_equal(st, 0);
    assert_int_equal(r.number, 7);
    assert_true(r.pose.t.y == -0.25);
    assert_true(r.pose.q.x == 1.0);
    assert_true(r.cov[35] == 0.001 * 35);
    assert_int_equal(r.iterations, 9);
    assert_true(r.correction_rad == 1e-4);
    assert_int_equal(r.cells_hit, 20000);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_pose_tm(&w, st, &r), HDA_OK);
    assert_int_equal(w.n, HDA_MSG_POSE_LEN);
    assert_memory_equal(out, msg_pose, w.n);
}

static void test_sites(void **state)
{
    hda_haa_result_t r;
    int32_t st;
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_sites(msg_sites, msg_sites_len, &st, &r), HDA_OK);
    assert_int_equal(r.n_sites, 2);
    assert_true(r.aim_y == -0.5);
    assert_int_equal(r.n_outside, 5);
    assert_int_equal(r.sites[1].row, 44);
    assert_int_equal(r.sites[0].margin, 8);
    assert_true(r.sites[1].score == 0.5);
    assert_true(r.sites[0].clearance_m == 0.625);
    assert_true(r.sites[1].clearance_m == 1.875);
    /* the operating point, as gen_link_vectors.py wrote it */
    assert_true(r.h_tol_used_m == 0.1875);
    assert_true(r.margin_used_m == 0.0625);
    assert_true(r.slope_tol_used_rad == 0.15625);
    assert_true(r.p_detect == 0.9990234375);
    assert_true(r.ref_peak_m == 0.21875);
    assert_true(r.sigma_dem_m == 0.0234375);
    assert_true(r.sigma_dem_p50_m == 0.01953125);
    assert_true(r.sigma_slope_rad == 0.00390625);
    assert_int_equal(r.op_met, 1);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_sites(&w, st, &r), HDA_OK);
    assert_memory_equal(out, msg_sites, msg_sites_len);
    assert_int_equal(hda_msg_decode_sites(msg_sites, msg_sites_len - 84, &st, &r), HDA_ERR_MSG);
    assert_int_equal(hda_msg_decode_sites(msg_sites, msg_sites_len - 1, &st, &r), HDA_ERR_MSG);
    assert_int_equal(hda_msg_decode_sites(msg_sites, HDA_MSG_SITES_HDR_LEN - 1, &st, &r), HDA_ERR_MSG);
}

static uint32_t be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

static double be_f64(const uint8_t *p)
{
    uint64_t u = ((uint64_t)be32(p) << 32) | (uint64_t)be32(p + 4);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* SITES, field by field at the byte offsets of docs/icd.md 4.3 (written here by hand, not from the
 * description): a field moved, dropped or of another width fails. */
static void test_sites_layout(void **state)
{
    hda_haa_result_t r, d;
    int32_t st;
    hda_wr_t w;
    (void)state;
    memset(&r, 0, sizeof r);
    r.n_sites = 1;
    r.aim_x = 1.5;
    r.aim_y = -2.5;
    r.n_evaluated = 101;
    r.n_safe = 102;
    r.n_candidates = 103;
    r.n_rock = 104;
    r.n_hole = 105;
    r.n_slope = 106;
    r.n_lowconf = 107;
    r.n_outside = 108;
    r.h_tol_used_m = 0.21;
    r.margin_used_m = 0.07;
    r.slope_tol_used_rad = 0.16;
    r.p_detect = 0.9991;
    r.ref_peak_m = 0.27;
    r.sigma_dem_m = 0.031;
    r.sigma_dem_p50_m = 0.029;
    r.sigma_slope_rad = 0.004;
    r.op_met = 1;
    r.sites[0].x = 3.25;
    r.sites[0].score = 0.75;
    r.sites[0].clearance_m = 0.875;
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_sites(&w, -7, &r), HDA_OK);
    assert_int_equal(HDA_MSG_SITES_HDR_LEN, 124);
    assert_int_equal(w.n, 124 + 84);
    assert_int_equal((int32_t)be32(out + 0), -7);
    assert_int_equal(be32(out + 4), 1);
    assert_true(be_f64(out + 8) == 1.5);
    assert_true(be_f64(out + 16) == -2.5);
    assert_int_equal(be32(out + 24), 101);
    assert_int_equal(be32(out + 28), 102);
    assert_int_equal(be32(out + 32), 103);
    assert_int_equal(be32(out + 36), 104);
    assert_int_equal(be32(out + 40), 105);
    assert_int_equal(be32(out + 44), 106);
    assert_int_equal(be32(out + 48), 107);
    assert_int_equal(be32(out + 52), 108);
    assert_true(be_f64(out + 56) == 0.21);
    assert_true(be_f64(out + 64) == 0.07);
    assert_true(be_f64(out + 72) == 0.16);
    assert_true(be_f64(out + 80) == 0.9991);
    assert_true(be_f64(out + 88) == 0.27);
    assert_true(be_f64(out + 96) == 0.031);
    assert_true(be_f64(out + 104) == 0.029);
    assert_true(be_f64(out + 112) == 0.004);
    assert_int_equal(be32(out + 120), 1);
    assert_true(be_f64(out + 124) == 3.25);      /* the first site begins after the header */
    assert_true(be_f64(out + 124 + 68) == 0.75); /* its score */
    assert_true(be_f64(out + 124 + 76) == 0.875); /* its clearance, the last field */
    memset(&d, 0xA5, sizeof d);
    assert_int_equal(hda_msg_decode_sites(out, w.n, &st, &d), HDA_OK);
    assert_int_equal(st, -7);
    assert_true(d.h_tol_used_m == r.h_tol_used_m && d.margin_used_m == r.margin_used_m);
    assert_true(d.slope_tol_used_rad == r.slope_tol_used_rad && d.p_detect == r.p_detect);
    assert_true(d.ref_peak_m == r.ref_peak_m && d.sigma_dem_m == r.sigma_dem_m);
    assert_true(d.sigma_dem_p50_m == r.sigma_dem_p50_m && d.sigma_slope_rad == r.sigma_slope_rad);
    assert_int_equal(d.op_met, 1);
    assert_int_equal(d.n_outside, 108);
    assert_true(d.sites[0].x == 3.25 && d.sites[0].score == 0.75 && d.sites[0].clearance_m == 0.875);
}

static void test_anchor(void **state)
{
    hda_reanchor_t r;
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_anchor(msg_anchor, msg_anchor_len, &r), HDA_OK);
    assert_int_equal(r.status, HDA_REANCHOR_DONE);
    assert_int_equal(r.reg_status, HDA_REG_CONVERGED);
    assert_int_equal(r.number, 1);
    assert_int_equal(r.iterations, 9);
    assert_true(r.anchor_prior.t.y == -549.75);
    assert_true(r.anchor_prior.q.x == -0.96875);
    assert_true(r.anchor_map.t.x == 0.3125);
    assert_true(r.anchor_map.t.z == 952.53125);
    assert_true(r.offset_m == 0.0546875);
    assert_true(r.inlier_frac == 0.97);
    assert_true(r.cov[35] == 1e-6 * 35);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_anchor(&w, &r), HDA_OK);
    assert_int_equal(w.n, HDA_MSG_ANCHOR_LEN);
    assert_memory_equal(out, msg_anchor, msg_anchor_len);
    assert_int_equal(hda_msg_decode_anchor(msg_anchor, msg_anchor_len - 8, &r), HDA_ERR_MSG);
    assert_int_equal(hda_msg_decode_anchor(NULL, msg_anchor_len, &r), HDA_ERR_NULL);
    assert_int_equal(hda_msg_encode_anchor(&w, NULL), HDA_ERR_NULL);
}

static void test_status_ack_reject(void **state)
{
    hda_msg_status_t s;
    hda_msg_reject_t j;
    hda_msg_map_req_t q;
    hda_msg_map_tile_t t;
    hda_msg_load_dem_t l;
    const uint8_t *d;
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_status(msg_status, msg_status_len, &s), HDA_OK);
    assert_int_equal(s.state, 3);
    assert_int_equal(s.last_error, -80);
    assert_int_equal(s.cnt[HDA_CNT_RX_BYTES], 1);
    assert_int_equal(s.cnt[HDA_CNT_REJ_CRC], 6);
    assert_int_equal(s.cnt[HDA_CNT_SLCAN_CMDS], HDA_CNT_N);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_status(&w, &s), HDA_OK);
    assert_memory_equal(out, msg_status, msg_status_len);
    assert_int_equal(hda_msg_decode_reject(msg_reject, msg_reject_len, &j), HDA_OK);
    assert_int_equal(j.reason, -80);
    assert_int_equal(j.apid, 0x102);
    assert_int_equal(hda_msg_decode_map_req(msg_map_request, msg_map_request_len, &q), HDA_OK);
    assert_int_equal(q.map, HDA_MAP_CLASS);
    assert_int_equal(q.tile, 3);
    assert_int_equal(q.tile_bytes, 4096);
    assert_int_equal(hda_msg_decode_map_tile(msg_map_tile, msg_map_tile_len, &t, &d), HDA_OK);
    assert_int_equal(t.elem, 2);
    assert_int_equal(t.row0, 2);
    assert_int_equal(t.nrows, 2);
    assert_int_equal(d[11], 5);
    assert_int_equal(hda_msg_decode_load_dem(msg_load_dem, msg_load_dem_len, &l, &d), HDA_OK);
    assert_int_equal(l.has_hits, 1);
    assert_int_equal(l.rows, 2);
    assert_int_equal(d[4], 0x7F); /* NaN sent as its bit pattern */
}

/* RESET and the cells of MAP_TILE and LOAD_DEM, walked from their descriptions. */
static void test_reset_and_cells(void **state)
{
    static const uint8_t reset7[4] = { 0, 0, 0, 7 };
    static const float f[3] = { 1.5f, -2.0f, 0.0f };
    static const uint16_t h[3] = { 0x0102, 0xFFFF, 0 };
    static const uint8_t c[3] = { 9, 8, 7 };
    hda_msg_reset_t r;
    hda_msg_load_dem_t l;
    const uint8_t *d;
    float dem[4];
    uint16_t hits[4];
    hda_wr_t w;
    (void)state;
    assert_int_equal(hda_msg_decode_reset(reset7, sizeof reset7, &r), HDA_OK);
    assert_int_equal(r.mode, 7);
    assert_int_equal(hda_msg_decode_reset(reset7, 3, &r), HDA_ERR_MSG);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_encode_reset(&w, &r), HDA_OK);
    assert_int_equal(w.n, HDA_MSG_RESET_LEN);
    assert_memory_equal(out, reset7, 4);
    hda_wr_init(&w, out, sizeof out);
    assert_int_equal(hda_msg_put_map_cells(&w, HDA_MAP_DEM, f, 3), HDA_OK);
    assert_int_equal(hda_msg_put_map_cells(&w, HDA_MAP_CONF, h, 3), HDA_OK);
    assert_int_equal(hda_msg_put_map_cells(&w, HDA_MAP_SAFE, c, 3), HDA_OK);
    assert_int_equal(hda_msg_put_map_cells(&w, 9, c, 3), HDA_ERR_RANGE);
    assert_int_equal(w.n, 12 + 6 + 3);
    assert_int_equal(out[0], 0x3F); /* 1.5f = 0x3FC00000, big-endian */
    assert_int_equal(out[1], 0xC0);
    assert_int_equal(out[12], 0x01);
    assert_int_equal(out[13], 0x02);
    assert_int_equal(out[20], 7);
    hda_wr_init(&w, out, 8);
    assert_int_equal(hda_msg_put_map_cells(&w, HDA_MAP_DEM, f, 3), HDA_ERR_OVERFLOW);
    /* the two planes of a LOAD_DEM block (the vector: 2 x 2, f32 [[1, NaN], [2.5, -1]], hits [[1, 0], [2, 3]]) */
    assert_int_equal(hda_msg_decode_load_dem(msg_load_dem, msg_load_dem_len, &l, &d), HDA_OK);
    hda_msg_load_dem_cells(d, &l, dem, hits);
    assert_true(dem[0] == 1.0f && isnan(dem[1]) && dem[2] == 2.5f && dem[3] == -1.0f);
    assert_true(hits[0] == 1 && hits[1] == 0 && hits[2] == 2 && hits[3] == 3);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config), cmocka_unit_test(test_haa),   cmocka_unit_test(test_frame),
        cmocka_unit_test(test_pose),   cmocka_unit_test(test_sites), cmocka_unit_test(test_sites_layout),
        cmocka_unit_test(test_anchor), cmocka_unit_test(test_status_ack_reject),
        cmocka_unit_test(test_reset_and_cells),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
