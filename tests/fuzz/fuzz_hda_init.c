/* hda_init with arbitrary configurations, then one frame, finish and HAA on
 * whatever configuration was accepted.
 *   byte 0 < 64: the configuration is the CONFIGURE message body (220 bytes)
 *   otherwise:   the small valid configuration with fields perturbed, one
 *                [field] [value selector...] pair after another. */
#include "fuzz_hda.h"
#include "link/msg.h"

static hda_ctx_t ctx;
static float rng[HDA_FPA_MAX_PIXELS];

static void perturb(hda_config_t *c, fz_t *z)
{
    int k;
    for (k = 0; k < 8 && fz_left(z) > 0u; k++) {
        uint8_t f = fz_u8(z);
        switch (f % 34u) {
        case 0: c->sensor.cols = fz_u32v(z, c->sensor.cols, HDA_FPA_MAX_COLS); break;
        case 1: c->sensor.rows = fz_u32v(z, c->sensor.rows, HDA_FPA_MAX_ROWS); break;
        case 2: c->sensor.f = fz_f64(z, c->sensor.f); break;
        case 3: c->sensor.cx = fz_f64(z, c->sensor.cx); break;
        case 4: c->sensor.cy = fz_f64(z, c->sensor.cy); break;
        case 5: c->sensor.range_min = fz_f64(z, c->sensor.range_min); break;
        case 6: c->sensor.range_max = fz_f64(z, c->sensor.range_max); break;
        case 7: c->sensor.beam_sigma_px = fz_f64(z, c->sensor.beam_sigma_px); break;
        case 8: c->grid.x0 = fz_f64(z, c->grid.x0); break;
        case 9: c->grid.y0 = fz_f64(z, c->grid.y0); break;
        case 10: c->grid.cell = fz_f64(z, c->grid.cell); break;
        case 11: c->grid.rows = fz_u32v(z, c->grid.rows, HDA_DEM_MAX_ROWS); break;
        case 12: c->grid.cols = fz_u32v(z, c->grid.cols, HDA_DEM_MAX_COLS); break;
        case 13: c->sr.outlier_min_hits = fz_u32v(z, c->sr.outlier_min_hits, 65535u); break;
        case 14: c->sr.outlier_abs_m = fz_f64(z, c->sr.outlier_abs_m); break;
        case 15: c->sr.outlier_k_sigma = fz_f64(z, c->sr.outlier_k_sigma); break;
        case 16: c->sr.min_weight = fz_f64(z, c->sr.min_weight); break;
        case 17: c->sr.footprint_scale = fz_f64(z, c->sr.footprint_scale); break;
        case 18: c->sr.filter_iters = fz_u32v(z, c->sr.filter_iters, 64u); break;
        case 19: c->sr.filter_gain = fz_f64(z, c->sr.filter_gain); break;
        case 20: c->sr.filter_min_hits = fz_u32v(z, c->sr.filter_min_hits, 65535u); break;
        case 21: c->sr.res_weight_power = fz_f64(z, 2.0); break;
        case 22: c->reg.enable = fz_u32v(z, c->reg.enable, 1u); break;
        case 23: c->reg.anchor_frames = fz_u32v(z, c->reg.anchor_frames, 8u); break;
        case 24: c->reg.min_hits = fz_u32v(z, c->reg.min_hits, 65535u); break;
        case 25: c->reg.levels = fz_u32v(z, c->reg.levels, HDA_REG_MAX_LEVELS); break;
        case 26: c->reg.max_iter = fz_u32v(z, c->reg.max_iter, HDA_REG_MAX_ITER); break;
        case 27: c->reg.pixel_stride = fz_u32v(z, c->reg.pixel_stride, 16u); break;
        case 28: c->reg.tol_rot_rad = fz_f64(z, c->reg.tol_rot_rad); break;
        case 29: c->reg.tol_trans_m = fz_f64(z, c->reg.tol_trans_m); break;
        case 30: c->reg.huber_k_m = fz_f64(z, c->reg.huber_k_m); break;
        case 31: c->reg.degeneracy_ratio = fz_f64(z, c->reg.degeneracy_ratio); break;
        case 32: c->reg.max_correction_m = fz_f64(z, c->reg.max_correction_m); break;
        default: c->reg.min_inlier_frac = fz_f64(z, c->reg.min_inlier_frac); break;
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_config_t c;
    hda_frame_t fr;
    hda_frame_result_t res;
    hda_haa_params_t hp;
    hda_haa_result_t hr;
    fz_t z;
    uint32_t u, v, n;
    int rc;
    fz_init(&z, data, size);
    if (size > 0u && data[0] < 64u) {
        uint8_t b[HDA_MSG_CONFIG_LEN];
        size_t m = size - 1u < sizeof b ? size - 1u : sizeof b;
        memset(b, 0, sizeof b);
        memcpy(b, data + 1, m);
        if (hda_msg_decode_config(b, sizeof b, &c) != HDA_OK) {
            return 0;
        }
    } else {
        (void)fz_u8(&z);
        c = fz_small_config();
        perturb(&c, &z);
    }
    ctx.magic = 0u;
    rc = hda_init(&ctx, &c);
    FZ_CHECK(rc <= 0);
    if (rc != HDA_OK) {
        FZ_CHECK(ctx.magic != HDA_CTX_MAGIC);
        FZ_CHECK(hda_push_frame(&ctx, &fr, &res) == HDA_ERR_NOT_INIT);
        return 0;
    }
    /* accepted: it must be within the capacities */
    FZ_CHECK(c.sensor.cols >= 1u && c.sensor.cols <= HDA_FPA_MAX_COLS && c.sensor.rows <= HDA_FPA_MAX_ROWS);
    FZ_CHECK(ctx.cfg.grid.rows <= HDA_DEM_MAX_ROWS && ctx.cfg.grid.cols <= HDA_DEM_MAX_COLS);
    FZ_CHECK(ctx.cfg.grid.cell > 0.0 && isfinite(ctx.cfg.grid.cell));
    n = c.sensor.cols * c.sensor.rows;
    for (v = 0; v < c.sensor.rows; v++) {
        for (u = 0; u < c.sensor.cols; u++) {
            rng[v * c.sensor.cols + u] = (u + v) % 7u == 0u ? 0.0f : (float)(FZ_H * (1.0 + 1e-3 * (u % 5u)));
        }
    }
    (void)n;
    memset(&fr, 0, sizeof fr);
    fr.number = 1;
    fr.time_s = 1.0;
    fr.cols = c.sensor.cols;
    fr.rows = c.sensor.rows;
    fr.range = rng;
    fr.flags = NULL;
    fr.prior = fz_nadir(0.0, 0.0, FZ_H);
    rc = hda_push_frame(&ctx, &fr, &res);
    FZ_CHECK(rc <= 0);
    fr.number = 2;
    fr.time_s = 2.0;
    fr.prior.t.x += 0.05;
    rc = hda_push_frame(&ctx, &fr, &res);
    FZ_CHECK(rc <= 0);
    if (rc == HDA_OK) {
        FZ_CHECK(res.px_used <= c.sensor.cols * c.sensor.rows);
    }
    rc = hda_finish_dem(&ctx);
    FZ_CHECK(rc <= 0);
    hda_haa_params_default(&hp);
    hp.vehicle_pos.z = FZ_H;
    hp.vehicle_att = fz_nadir(0, 0, 0).q;
    hp.radius_m = 2.0 * ctx.cfg.grid.cell;
    rc = hda_run_haa(&ctx, &hp, &hr);
    FZ_CHECK(rc <= 0);
    if (rc == HDA_OK) {
        FZ_CHECK(hr.n_sites <= hp.n_sites);
    }
    FZ_CHECK(hda_reset(&ctx) == HDA_OK);
    return 0;
}
