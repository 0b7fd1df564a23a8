/* Unit tests of the public API (fsw/src/hda.c) and the super-resolution stage
 * (fsw/src/sr/backproject.c, invfilter.c) on exactly known frames. */
#include "hda_test.h"
#include "hda/hda.h"

static hda_ctx_t ctx;
#define NC 32
#define NR 32
static float rng[NR * NC];
static uint8_t flg[NR * NC];

/* Nadir sensor, FPA 32 x 32, f = 250 px; at 100 m above z = 0 a pixel covers
 * exactly 0.4 m x 0.4 m = 4 x 4 cells of 0.1 m, aligned with cell edges. */
static hda_config_t small_cfg(void)
{
    hda_config_t c;
    hda_config_default(&c);
    c.sensor.cols = NC;
    c.sensor.rows = NR;
    c.sensor.f = 250.0;
    c.sensor.cx = (NC - 1) / 2.0;
    c.sensor.cy = (NR - 1) / 2.0;
    c.sensor.range_min = 1.0;
    c.sensor.range_max = 1000.0;
    c.grid.x0 = -8.0;
    c.grid.y0 = -8.0;
    c.grid.cell = 0.1;
    c.grid.rows = 160;
    c.grid.cols = 160;
    c.reg.enable = 0;
    return c;
}

static hda_pose_t nadir(double x, double y, double h)
{
    hda_pose_t p;
    p.q.w = 0.0; /* 180 degrees about x: S z -> L -z, S y -> L -y */
    p.q.x = 1.0;
    p.q.y = 0.0;
    p.q.z = 0.0;
    p.t = hda_v3(x, y, h);
    return p;
}

/* ranges of a flat plane z = zp seen from a nadir pose at height h */
static void render_flat(const hda_config_t *c, double h, double zp)
{
    uint32_t u, v;
    for (v = 0; v < NR; v++) {
        for (u = 0; u < NC; u++) {
            double dx = (u - c->sensor.cx) / c->sensor.f, dy = (v - c->sensor.cy) / c->sensor.f;
            rng[v * NC + u] = (float)((h - zp) * sqrt(1.0 + dx * dx + dy * dy));
        }
    }
}

static hda_frame_t make_frame(uint32_t n, hda_pose_t pose)
{
    hda_frame_t f;
    f.number = n;
    f.time_s = 0.1 * n;
    f.cols = NC;
    f.rows = NR;
    f.range = rng;
    f.flags = flg;
    f.prior = pose;
    return f;
}

static void test_config_rejects_each_field(void **state)
{
    hda_config_t c;
    (void)state;
    assert_int_equal(hda_init(NULL, NULL), HDA_ERR_NULL);
    c = small_cfg(); assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    assert_int_equal(hda_init(&ctx, NULL), HDA_ERR_NULL);
    c = small_cfg(); c.sensor.cols = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_FPA_SIZE);
    c = small_cfg(); c.sensor.rows = HDA_FPA_MAX_ROWS + 1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_FPA_SIZE);
    c = small_cfg(); c.sensor.f = -1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_FOCAL);
    c = small_cfg(); c.sensor.cx = 40; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_PRINCIPAL);
    c = small_cfg(); c.sensor.range_max = 0.5; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_RANGE_LIMITS);
    c = small_cfg(); c.sensor.beam_sigma_px = -1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_BEAM);
    c = small_cfg(); c.grid.rows = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_GRID_SIZE);
    c = small_cfg(); c.grid.cols = HDA_DEM_MAX_COLS + 1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_GRID_SIZE);
    c = small_cfg(); c.grid.cell = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_CELL_SIZE);
    c = small_cfg(); c.grid.cell = -0.1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_CELL_SIZE);
    c = small_cfg(); c.grid.cell = NAN; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_CELL_SIZE);
    c = small_cfg(); c.grid.x0 = NAN; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_GRID_ORIGIN);
    c = small_cfg(); c.sr.outlier_min_hits = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.outlier_abs_m = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.outlier_k_sigma = NAN; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.min_weight = 1.0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.footprint_scale = 0.1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.filter_iters = 65; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.filter_gain = 2.0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.sr.filter_min_hits = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_SR_PARAM);
    c = small_cfg(); c.reg.enable = 2; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.anchor_frames = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.levels = HDA_REG_MAX_LEVELS + 1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.max_iter = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.pixel_stride = 0; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.huber_k_m = -1; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.degeneracy_ratio = 1.5; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.tol_trans_m = INFINITY; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
    c = small_cfg(); c.reg.min_inlier_frac = 1.5; assert_int_equal(hda_init(&ctx, &c), HDA_ERR_REG_PARAM);
}

static void test_api_bad_arguments_and_states(void **state)
{
    hda_config_t c = small_cfg();
    hda_frame_t f;
    hda_frame_result_t r;
    hda_haa_params_t hp;
    hda_haa_result_t hr;
    static hda_ctx_t fresh; /* zeroed: never initialised */
    (void)state;
    hda_haa_params_default(&hp);
    assert_int_equal(hda_push_frame(&fresh, &f, &r), HDA_ERR_NOT_INIT);
    assert_int_equal(hda_finish_dem(&fresh), HDA_ERR_NOT_INIT);
    assert_int_equal(hda_reset(&fresh), HDA_ERR_NOT_INIT);
    assert_null(hda_dem(&fresh));
    assert_null(hda_confidence(NULL));
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    assert_non_null(hda_dem(&ctx));
    /* nothing accumulated: finish and HAA are out of order */
    assert_int_equal(hda_finish_dem(&ctx), HDA_ERR_STATE);
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_ERR_STATE);
    render_flat(&c, 100.0, 0.0);
    memset(flg, 0, sizeof flg);
    f = make_frame(1, nadir(0, 0, 100));
    assert_int_equal(hda_push_frame(NULL, &f, &r), HDA_ERR_NULL);
    assert_int_equal(hda_push_frame(&ctx, NULL, &r), HDA_ERR_NULL);
    assert_int_equal(hda_push_frame(&ctx, &f, NULL), HDA_ERR_NULL);
    f.range = NULL; assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_NULL); f.range = rng;
    f.cols = NC - 1; assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_FRAME_SIZE); f.cols = NC;
    f.time_s = NAN; assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_NOT_FINITE); f.time_s = 0.1;
    f.prior.q.w = 0.5; assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_POSE); f.prior.q.w = 0.0;
    f.prior.t.z = INFINITY; assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_POSE); f.prior.t.z = 100;
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    /* same number and time again: out of order */
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_FRAME_ORDER);
    f.number = 2; /* time not increasing */
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_FRAME_ORDER);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    assert_int_equal(hda_finish_dem(&ctx), HDA_ERR_STATE);
    f.time_s = 1.0;
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_STATE);
    assert_int_equal(hda_reset(&ctx), HDA_OK);
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    /* load_dem checks */
    {
        static float dem[160 * 160];
        size_t k;
        for (k = 0; k < 160 * 160; k++) {
            dem[k] = NAN;
        }
        assert_int_equal(hda_load_dem(&ctx, NULL, NULL, 160, 160), HDA_ERR_NULL);
        assert_int_equal(hda_load_dem(&ctx, dem, NULL, 10, 10), HDA_ERR_DEM_SHAPE);
        assert_int_equal(hda_load_dem(&ctx, dem, NULL, 160, 160), HDA_ERR_DEM_EMPTY);
        dem[5] = 1e9f;
        assert_int_equal(hda_load_dem(&ctx, dem, NULL, 160, 160), HDA_ERR_RANGE);
        dem[5] = 1.0f;
        assert_int_equal(hda_load_dem(&ctx, dem, NULL, 160, 160), HDA_OK);
        assert_int_equal(hda_confidence(&ctx)[5], UINT16_MAX);
        assert_int_equal(hda_confidence(&ctx)[6], 0);
    }
    assert_true(hda_ctx_size() == sizeof(hda_ctx_t));
    assert_string_equal(hda_status_str(HDA_ERR_FRAME_ORDER), "HDA_ERR_FRAME_ORDER");
    assert_string_equal(hda_status_str(12345), "HDA_ERR_UNKNOWN");
}

/* The footprint of the FPA at 100 m spans x in [-6.4, 6.4] + t.x: cells whose centre is inside. */
static int covered(const hda_config_t *c, uint32_t i, uint32_t j, double tx, double ty)
{
    double x = c->grid.x0 + (j + 0.5) * c->grid.cell, y = c->grid.y0 + (i + 0.5) * c->grid.cell;
    return fabs(x - tx) < 6.4 && fabs(y - ty) < 6.4;
}

static void test_flat_frame_exact_dem_and_hits(void **state)
{
    hda_config_t c = small_cfg();
    hda_frame_t f;
    hda_frame_result_t r;
    const float *dem;
    const uint16_t *hits;
    uint32_t i, j, n_cov = 0;
    (void)state;
    c.sr.filter_iters = 4;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    memset(flg, 0, sizeof flg);
    render_flat(&c, 98.0, -2.0); /* 100 m above the plane */
    f = make_frame(1, nadir(0, 0, 98.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(r.px_used, NC * NR);
    assert_int_equal(r.cells_hit, NC * NR * 16); /* every pixel covers exactly 4 x 4 cells */
    assert_int_equal(r.reg_status, HDA_REG_PRIOR_USED);
    f = make_frame(2, nadir(0, 0, 98.0));
    f.time_s = 0.2;
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    dem = hda_dem(&ctx);
    hits = hda_confidence(&ctx);
    for (i = 0; i < c.grid.rows; i++) {
        for (j = 0; j < c.grid.cols; j++) {
            size_t k = (size_t)i * c.grid.cols + j;
            if (covered(&c, i, j, 0, 0)) {
                n_cov++;
                assert_int_equal(hits[k], 2);
                assert_near(dem[k], -2.0, 5e-5); /* float ranges of ~100 m: ulp 7.6e-6 m */
                assert_near(hda_dem_raw(&ctx)[k], -2.0, 5e-5);
            } else {
                assert_int_equal(hits[k], 0);
                assert_true(isnan(dem[k]));
            }
        }
    }
    assert_int_equal(n_cov, 128 * 128);
    /* PSF: normalised, centred, symmetric */
    {
        uint32_t h;
        const float *psf = hda_psf(&ctx, &h);
        double s = 0;
        int a, b;
        assert_non_null(psf);
        assert_true(h >= 3 && h <= 8);
        for (a = -(int)h; a <= (int)h; a++) {
            for (b = -(int)h; b <= (int)h; b++) {
                float v = psf[(a + HDA_PSF_MAX_HALF) * HDA_PSF_MAX_SIDE + b + HDA_PSF_MAX_HALF];
                float m = psf[(-a + HDA_PSF_MAX_HALF) * HDA_PSF_MAX_SIDE - b + HDA_PSF_MAX_HALF];
                s += v;
                assert_near(v, m, 1e-6);
            }
        }
        assert_near(s, 1.0, 1e-5);
    }
}

static void test_dead_pixel_filled_by_motion(void **state)
{
    hda_config_t c = small_cfg();
    hda_frame_t f;
    hda_frame_result_t r;
    const uint16_t *hits;
    uint32_t n, i, j;
    (void)state;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    memset(flg, 0, sizeof flg);
    flg[10 * NC + 10] = HDA_PIX_DEAD;
    flg[20 * NC + 5] = HDA_PIX_DEAD;
    render_flat(&c, 100.0, 0.0);
    for (n = 0; n < 6; n++) {
        /* the sensor drifts 0.13 m east and 0.07 m north per frame: sub-pixel shifts */
        f = make_frame(n + 1, nadir(0.13 * n, 0.07 * n, 100.0));
        assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
        assert_int_equal(r.px_flagged, 2);
        assert_int_equal(r.px_used, NC * NR - 2);
    }
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    hits = hda_confidence(&ctx);
    /* every cell seen by all six FPA footprints has data, including the dead pixels' ground */
    for (i = 0; i < c.grid.rows; i++) {
        for (j = 0; j < c.grid.cols; j++) {
            int all = 1;
            for (n = 0; n < 6; n++) {
                all = all && covered(&c, i, j, 0.13 * n, 0.07 * n);
            }
            if (all) {
                size_t k = (size_t)i * c.grid.cols + j;
                assert_true(hits[k] >= 1);
                assert_near(hda_dem(&ctx)[k], 0.0, 2e-5);
            }
        }
    }
    /* a single frame leaves the dead pixel's 4 x 4 cells empty */
    assert_int_equal(hda_reset(&ctx), HDA_OK);
    f = make_frame(1, nadir(0, 0, 100.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    {
        /* pixel (u=10, v=10): ground x in [0.4(10-16), 0.4(10-15)] = [-2.4, -2.0]; y flipped: [2.0, 2.4] */
        uint32_t ci = (uint32_t)((2.05 + 8.0) / 0.1), cj = (uint32_t)((-2.35 + 8.0) / 0.1);
        assert_int_equal(hda_confidence(&ctx)[ci * c.grid.cols + cj], 0);
        assert_int_equal(hda_confidence(&ctx)[ci * c.grid.cols + cj - 1], 1);
    }
}

static void test_outliers_rejected_not_counted(void **state)
{
    hda_config_t c = small_cfg();
    hda_frame_t f;
    hda_frame_result_t r;
    uint32_t n;
    size_t k;
    (void)state;
    c.sr.outlier_min_hits = 3;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    memset(flg, 0, sizeof flg);
    render_flat(&c, 100.0, 0.0);
    for (n = 0; n < 3; n++) {
        f = make_frame(n + 1, nadir(0, 0, 100.0));
        assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
        assert_int_equal(r.px_outlier, 0);
    }
    rng[5 * NC + 7] += 8.0f;   /* 8 m spike: far */
    rng[25 * NC + 20] -= 3.0f; /* 3 m spike: near */
    rng[15 * NC + 15] += 0.5f; /* within the 1 m floor: accepted */
    f = make_frame(4, nadir(0, 0, 100.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(r.px_outlier, 2);
    assert_int_equal(r.px_used, NC * NR - 2);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    /* cells of the rejected pixels keep 3 hits and the exact elevation */
    {
        uint32_t ci = (uint32_t)((0.4 * (15.5 - 5.0) + 8.0) / 0.1 + 0.5); /* y = 4.2 */
        uint32_t cj = (uint32_t)((0.4 * (7.0 - 15.5) + 8.0) / 0.1 + 0.5); /* x = -3.4 */
        k = (size_t)ci * c.grid.cols + cj;
        assert_int_equal(hda_confidence(&ctx)[k], 3);
        assert_near(hda_dem_raw(&ctx)[k], 0.0, 2e-5);
    }
    /* pixels without a return or out of range are counted apart */
    assert_int_equal(hda_reset(&ctx), HDA_OK);
    render_flat(&c, 100.0, 0.0);
    rng[0] = 0.0f;
    rng[1] = NAN;
    rng[2] = 5000.0f;
    f = make_frame(1, nadir(0, 0, 100.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(r.px_no_return, 3);
    /* a frame entirely off the DEM */
    f = make_frame(2, nadir(500, 0, 100.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_ERR_NO_DATA);
    assert_int_equal(r.px_off_dem, NC * NR - 3);
}

static void test_rock_gain_and_psf_compensated_threshold(void **state)
{
    hda_config_t c = small_cfg();
    hda_frame_t f;
    hda_frame_result_t r;
    hda_haa_params_t hp;
    hda_haa_result_t hr;
    double g_blur, g_filt;
    (void)state;
    /* 0.4 m pixels over 0.1 m cells blur a 0.3 m rock: the raw gain is well below 1 */
    c.sr.filter_iters = 0;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    assert_near(hda_rock_gain(&ctx), 1.0, 0.0); /* nothing finished yet */
    memset(flg, 0, sizeof flg);
    render_flat(&c, 100.0, 0.0);
    f = make_frame(1, nadir(0, 0, 100.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    g_blur = hda_rock_gain(&ctx);
    assert_true(g_blur > 0.05 && g_blur < 0.9);
    /* the inverse filter recovers part of it */
    c.sr.filter_iters = 6;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    g_filt = hda_rock_gain(&ctx);
    assert_true(g_filt > g_blur && g_filt <= 1.0);
    /* h_tol_psf scales the applied tolerance by the gain; 0 leaves it */
    hda_haa_params_default(&hp);
    hp.radius_m = 0.5;
    hp.vehicle_pos = hda_v3(0, 0, 100);
    hp.vehicle_att = nadir(0, 0, 100).q;
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_OK);
    assert_near(hr.h_tol_used_m, hp.h_tol_m, 0.0);
    hp.h_tol_psf = 1u;
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_OK);
    assert_near(hr.h_tol_used_m, hp.h_tol_m * g_filt, 1e-12);
    hp.h_tol_psf = 3u;
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_ERR_HAA_TOL);
    /* requirement-derived operating point on a one-frame map: every cell has a single hit, so no cell's
     * noise can be measured (all in the open bin): the requirement is reported unreachable and the floor
     * tolerance applied, never a tolerance that pretends to meet it */
    hp.h_tol_psf = HDA_HAA_OP_REQUIREMENT;
    /* a footprint narrower than r_min cannot hold a reference rock whose feature height is h_tol: the
     * feature height H - H R^2 / (2 r^2), R = H / (2 k), peaks at (2/3) / sqrt(3 a), a = 1 / (8 k^2 r^2),
     * so it reaches h_tol only from r_min = h_tol sqrt(27 / 32) / k on */
    hp.radius_m = 0.9 * hp.h_tol_m * sqrt(27.0 / 32.0) / HDA_HAA_REF_HD_RATIO;
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_ERR_HAA_TOL);
    hp.radius_m = 1.1 * hp.h_tol_m * sqrt(27.0 / 32.0) / HDA_HAA_REF_HD_RATIO;
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_OK);
    hp.radius_m = 1.5;
    assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_OK);
    assert_int_equal(hr.op_met, 0u);
    assert_near(hr.h_tol_used_m, HDA_HAA_H_TOL_FLOOR_M, 0.0);
    assert_true(hr.p_detect < HDA_HAA_DETECT_PROB);
    assert_true(hr.slope_tol_used_rad <= hp.slope_tol_rad);
    assert_true(hr.margin_used_m >= hp.margin_m);
    /* an external DEM carries no blur knowledge: gain 1, and no measured quality for the requirement */
    {
        static float dem[160 * 160];
        size_t k;
        for (k = 0; k < 160 * 160; k++) {
            dem[k] = 0.0f;
        }
        assert_int_equal(hda_load_dem(&ctx, dem, NULL, 160, 160), HDA_OK);
        assert_near(hda_rock_gain(&ctx), 1.0, 0.0);
        assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_ERR_HAA_QUALITY);
        hp.h_tol_psf = 0u;
        assert_int_equal(hda_run_haa(&ctx, &hp, &hr), HDA_OK);
    }
    /* a DEM sharp enough (pixels no larger than the cells) is not filtered */
    c = small_cfg();
    c.grid.cell = 0.4;
    c.grid.x0 = -32.0;
    c.grid.y0 = -32.0;
    c.sensor.f = 2500.0; /* 4 cm pixels at 100 m over 0.4 m cells */
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    render_flat(&c, 100.0, 0.0);
    f = make_frame(1, nadir(0, 0, 100.0));
    assert_int_equal(hda_push_frame(&ctx, &f, &r), HDA_OK);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    assert_true(hda_rock_gain(&ctx) >= 0.9);
    {
        size_t k;
        const float *d = hda_dem(&ctx), *raw = hda_dem_raw(&ctx);
        for (k = 0; k < (size_t)c.grid.rows * c.grid.cols; k++) {
            if (isfinite(raw[k])) {
                assert_true(d[k] == raw[k]);
            }
        }
    }
}

/* hda_load_dem checks the shape, not only the number of cells (issue 16, defect 2): a 64 x 256 DEM
 * has the cells of a 128 x 128 grid, and used to be loaded into it reshaped (a ridge in its row 0
 * landed in grid rows 0-1). It is refused with its own code and leaves the map as it was. */
static void test_load_dem_shape_checked(void **state)
{
    static float dem[128 * 128];
    hda_config_t c = small_cfg();
    size_t k;
    (void)state;
    c.grid.rows = 128;
    c.grid.cols = 128;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    for (k = 0; k < 128u * 128u; k++) {
        dem[k] = (k < 256u) ? 5.0f : 0.0f; /* a ridge along the uploaded 64 x 256 DEM's row 0 */
    }
    assert_int_equal(hda_load_dem(&ctx, dem, NULL, 64, 256), HDA_ERR_DEM_SHAPE);
    assert_int_equal(hda_load_dem(&ctx, dem, NULL, 256, 64), HDA_ERR_DEM_SHAPE);
    assert_int_equal(hda_load_dem(&ctx, dem, NULL, 128, 127), HDA_ERR_DEM_SHAPE);
    assert_int_equal(hda_load_dem(&ctx, dem, NULL, 0, 0), HDA_ERR_DEM_SHAPE);
    assert_true(ctx.state != HDA_STATE_FINISHED && !(hda_dem(&ctx)[0] == 5.0f)); /* nothing loaded */
    assert_string_equal(hda_status_str(HDA_ERR_DEM_SHAPE), "HDA_ERR_DEM_SHAPE");
    /* the right shape loads, row-major: row 0 and row 1 of the grid both hold the ridge */
    assert_int_equal(hda_load_dem(&ctx, dem, NULL, 128, 128), HDA_OK);
    assert_true(hda_dem(&ctx)[0] == 5.0f && hda_dem(&ctx)[128 + 127] == 5.0f && hda_dem(&ctx)[256] == 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_config_rejects_each_field),
        cmocka_unit_test(test_api_bad_arguments_and_states),
        cmocka_unit_test(test_flat_frame_exact_dem_and_hits),
        cmocka_unit_test(test_dead_pixel_filled_by_motion),
        cmocka_unit_test(test_outliers_rejected_not_counted),
        cmocka_unit_test(test_rock_gain_and_psf_compensated_threshold),
        cmocka_unit_test(test_load_dem_shape_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
