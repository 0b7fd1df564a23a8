/* Unit tests of the back-projection splat and footprints (fsw/src/sr/backproject.c) against
 * straightforward reference implementations written here: every cell of a window tested one by
 * one, the beam weight evaluated by exp() directly, the footprint from hda_sensor_dir corners. */
#include "hda_test.h"
#include "hda/hda.h"
#include "sr/sr.h"

static hda_ctx_t ctx; /* its sr serves the splat tests too */
#define NW (300 * 300)
static float w0[NW], wz0[NW], wzz0[NW];
static uint16_t h0[NW];

#define GR 96
#define GC 96
#define U24 (1.0 / 16777216.0) /* 2^-24: unit roundoff of float */

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

static double urand(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

/* What the reference makes of one cell: 1 in, 0 out, -1 within 1e-9 of an edge (either is right). */
typedef struct ref_cell {
    int in;
    double wgt; /* beam weight times w_frame, exp() directly */
} ref_cell_t;

static ref_cell_t ref_cell(const hda_grid_t *g, const hda_sr_footprint_t *fp, double hb, double sigma, double minw,
                           double w_frame, int i, int j)
{
    const double dx = g->x0 + ((double)j + 0.5) * g->cell - fp->px;
    const double dy = g->y0 + ((double)i + 0.5) * g->cell - fp->py;
    const double a = fp->m[0][0] * dx + fp->m[0][1] * dy;
    const double b = fp->m[1][0] * dx + fp->m[1][1] * dy;
    const double gw = exp(-(a * a + b * b) / (2.0 * sigma * sigma));
    ref_cell_t r;
    r.wgt = gw * w_frame;
    r.in = fabs(a) <= hb && fabs(b) <= hb && gw >= minw;
    if (fabs(fabs(a) - hb) < 1e-9 || fabs(fabs(b) - hb) < 1e-9 || fabs(gw / minw - 1.0) < 1e-9) {
        r.in = -1;
    }
    return r;
}

/* A random linearised footprint: edge vectors e_u, e_v (m) of a rotated, sheared, stretched square. */
static hda_sr_footprint_t random_footprint(const hda_grid_t *g, double cells_per_px, double scale)
{
    const double th = 2.0 * M_PI * urand(), size = cells_per_px * g->cell;
    const double stretch = 0.6 + 0.8 * urand(), shear = 0.8 * (urand() - 0.5);
    const double eux = size * cos(th), euy = size * sin(th);
    const double evx = stretch * size * -sin(th) + shear * eux, evy = stretch * size * cos(th) + shear * euy;
    const double det = eux * evy - evx * euy;
    hda_sr_footprint_t fp;
    /* centres anywhere over the grid and up to a footprint beyond each edge */
    fp.px = g->x0 + (urand() * 1.2 - 0.1) * (double)g->cols * g->cell;
    fp.py = g->y0 + (urand() * 1.2 - 0.1) * (double)g->rows * g->cell;
    fp.pz = 4.0 * (urand() - 0.5);
    fp.m[0][0] = evy / det;
    fp.m[0][1] = -evx / det;
    fp.m[1][0] = -euy / det;
    fp.m[1][1] = eux / det;
    fp.ext_x = 0.5 * scale * (fabs(eux) + fabs(evx));
    fp.ext_y = 0.5 * scale * (fabs(euy) + fabs(evy));
    return fp;
}

/* The splat against the reference on random footprints: the same cells (but for edge cases within
 * 1e-9), the weights within the recurrences' bound (m^2 + 3m + 1) 2^-24 plus the reference's own
 * rounding, every other cell and value untouched bit for bit, hits saturating at 65535. */
static void test_splat_matches_reference(void **state)
{
    static const double sigmas[] = {0.25, 0.4, 0.5, 1.0};
    static const double minws[] = {0.05, 0.3, 0.7};
    static const double scales[] = {0.5, 1.0, 1.7, 3.0};
    static const double sizes[] = {0.6, 2.5, 7.0, 13.0, 22.0};
    hda_grid_t g;
    uint32_t trial, n_cells = 0, n_edge = 0, n_disc = 0;
    double worst = 0.0;
    (void)state;
    memset(&g, 0, sizeof g);
    g.x0 = -3.0;
    g.y0 = 2.0;
    g.cell = 0.07;
    g.rows = GR;
    g.cols = GC;
    for (trial = 0; trial < 1500u; trial++) {
        hda_sensor_cfg_t sc;
        hda_sr_cfg_t cfg;
        hda_sr_splat_k_t k;
        hda_sr_footprint_t fp;
        const int prefill = (trial % 3u) == 2u; /* random accumulators: untouched cells checked bitwise */
        double sigma, minw, scale, w_frame, hb;
        float z, zz;
        uint32_t added, expect = 0, ambiguous = 0;
        int i, j;
        memset(&sc, 0, sizeof sc);
        memset(&cfg, 0, sizeof cfg);
        sigma = sigmas[trial % 4u];
        minw = minws[(trial / 4u) % 3u];
        scale = scales[(trial / 12u) % 4u];
        sc.beam_sigma_px = sigma;
        cfg.min_weight = minw;
        cfg.footprint_scale = scale;
        hda_sr_splat_prepare(&k, &sc, &cfg);
        n_disc += (uint32_t)k.disc;
        hb = 0.5 * scale * 1.000001;
        fp = random_footprint(&g, sizes[(trial / 48u) % 5u] * (0.8 + 0.4 * urand()), scale);
        w_frame = 0.1 + 3.0 * urand();
        z = (float)fp.pz;
        zz = (float)(fp.pz * fp.pz);
        for (i = 0; i < GR * GC; i++) {
            if (prefill) {
                w0[i] = (float)(urand() * 5.0);
                wz0[i] = (float)((urand() - 0.5) * 10.0);
                wzz0[i] = (float)(urand() * 20.0);
                h0[i] = (uint16_t)((urand() < 0.3) ? UINT16_MAX - (uint16_t)(urand() * 2.0) : (uint16_t)(urand() * 100.0));
            } else {
                w0[i] = 0.0f;
                wz0[i] = 0.0f;
                wzz0[i] = 0.0f;
                h0[i] = 0u;
            }
        }
        memcpy(ctx.sr.w, w0, sizeof w0[0] * GR * GC);
        memcpy(ctx.sr.wz, wz0, sizeof wz0[0] * GR * GC);
        memcpy(ctx.sr.wzz, wzz0, sizeof wzz0[0] * GR * GC);
        memcpy(ctx.sr.hits, h0, sizeof h0[0] * GR * GC);
        added = hda_sr_splat(&ctx.sr, &g, &k, &fp, (float)w_frame);
        for (i = 0; i < GR; i++) {
            uint32_t run = 0; /* cells of this row in the footprint so far: the lane block is run / 4 */
            for (j = 0; j < GC; j++) {
                const size_t c = (size_t)i * GC + (size_t)j;
                const ref_cell_t r = ref_cell(&g, &fp, hb, sigma, minw, w_frame, i, j);
                const int got = ctx.sr.hits[c] != h0[c] || (h0[c] == UINT16_MAX && ctx.sr.w[c] != w0[c]);
                if (r.in < 0) {
                    ambiguous++;
                    run += (uint32_t)got;
                    n_edge++;
                    continue;
                }
                if (!r.in) {
                    /* outside: nothing changes, bit for bit */
                    assert_memory_equal(&ctx.sr.w[c], &w0[c], sizeof(float));
                    assert_memory_equal(&ctx.sr.wz[c], &wz0[c], sizeof(float));
                    assert_memory_equal(&ctx.sr.wzz[c], &wzz0[c], sizeof(float));
                    assert_int_equal(ctx.sr.hits[c], h0[c]);
                    continue;
                }
                expect++;
                assert_int_equal(ctx.sr.hits[c], h0[c] == UINT16_MAX ? UINT16_MAX : h0[c] + 1u);
                if (!prefill) {
                    const double m = (double)(run >> 2);
                    const double tol = (m * m + 3.0 * m + 3.0) * U24;
                    const double e = fabs((double)ctx.sr.w[c] - r.wgt) / r.wgt;
                    if (e > worst) {
                        worst = e;
                    }
                    if (!(e <= tol)) {
                        fail_msg("trial %u cell (%d, %d): weight %.9g, exp() gives %.9g: relative %.3g > %.3g", trial,
                                 i, j, (double)ctx.sr.w[c], r.wgt, e, tol);
                    }
                    assert_near(ctx.sr.wz[c], r.wgt * z, (tol + U24) * fabs(r.wgt * z) + 1e-30);
                    assert_near(ctx.sr.wzz[c], r.wgt * zz, (tol + U24) * fabs(r.wgt * zz) + 1e-30);
                }
                run++;
                n_cells++;
            }
        }
        assert_true(added >= expect && added <= expect + ambiguous);
    }
    /* the trials did exercise the cases */
    assert_true(n_cells > 100000u);
    assert_true(n_disc > 100u && n_disc < 1400u);
    assert_true(n_edge < n_cells / 1000u + 10u);
    assert_true(worst > 0.0 && worst < 1e-5);
}

/* A nadir pixel 4 x 4 cells wide, aligned with the cell edges: exactly 16 cells, weights of the
 * cell-centre offsets (+-1/8, +-3/8 px), z and z^2 times them. */
static void test_splat_aligned_square_exact(void **state)
{
    hda_grid_t g;
    hda_sensor_cfg_t sc;
    hda_sr_cfg_t cfg;
    hda_sr_splat_k_t k;
    hda_sr_footprint_t fp;
    int i, j;
    (void)state;
    memset(&g, 0, sizeof g);
    memset(&sc, 0, sizeof sc);
    memset(&cfg, 0, sizeof cfg);
    g.x0 = 0.0;
    g.y0 = 0.0;
    g.cell = 0.1;
    g.rows = 16;
    g.cols = 16;
    sc.beam_sigma_px = 0.4;
    cfg.min_weight = 0.05;
    cfg.footprint_scale = 1.0;
    hda_sr_splat_prepare(&k, &sc, &cfg);
    memset(ctx.sr.w, 0, sizeof ctx.sr.w[0] * 256u);
    memset(ctx.sr.wz, 0, sizeof ctx.sr.wz[0] * 256u);
    memset(ctx.sr.wzz, 0, sizeof ctx.sr.wzz[0] * 256u);
    memset(ctx.sr.hits, 0, sizeof ctx.sr.hits[0] * 256u);
    memset(&fp, 0, sizeof fp);
    fp.px = 0.8; /* the pixel spans cells 6..9 in x and y */
    fp.py = 0.8;
    fp.pz = -2.0;
    fp.m[0][0] = 2.5; /* 0.4 m per pixel */
    fp.m[1][1] = 2.5;
    fp.ext_x = 0.2;
    fp.ext_y = 0.2;
    assert_int_equal(hda_sr_splat(&ctx.sr, &g, &k, &fp, 2.0f), 16);
    for (i = 0; i < 16; i++) {
        for (j = 0; j < 16; j++) {
            const size_t c = (size_t)i * 16u + (size_t)j;
            if (i >= 6 && i <= 9 && j >= 6 && j <= 9) {
                const double a = (j - 7.5) / 4.0, b = (i - 7.5) / 4.0;
                const double wr = 2.0 * exp(-(a * a + b * b) / (2.0 * 0.16));
                assert_int_equal(ctx.sr.hits[c], 1);
                assert_near(ctx.sr.w[c], wr, 8.0 * U24 * wr);
                assert_near(ctx.sr.wz[c], -2.0 * wr, 16.0 * U24 * wr);
                assert_near(ctx.sr.wzz[c], 4.0 * wr, 32.0 * U24 * wr);
            } else {
                assert_int_equal(ctx.sr.hits[c], 0);
                assert_true(ctx.sr.w[c] == 0.0f);
            }
        }
    }
}

/* A zone kernel against the exact splat of the same footprint centred on the kernel's phase point:
 * the same cells, the same weights (to the exact splat's float recurrences), the same hit counts; in
 * the middle of the grid (whole blocks) and across each edge (clipped rows). The kernel builder
 * refuses footprints too fine or too coarse for a kernel, and phase offsets outside the cell. */
static void test_kernel_matches_exact_splat(void **state)
{
    hda_grid_t g;
    hda_sensor_cfg_t sc;
    hda_sr_cfg_t cfg;
    hda_sr_splat_k_t k;
    hda_config_t c;
    uint32_t t;
    (void)state;
    hda_config_default(&c);
    sc = c.sensor;
    cfg = c.sr;
    memset(&g, 0, sizeof g);
    g.rows = GR;
    g.cols = GC;
    g.cell = 0.07;
    g.x0 = -3.0;
    g.y0 = -2.0;
    for (t = 0; t < 300u; t++) {
        const double cells_px = 2.5 + 12.0 * urand();
        hda_sr_footprint_t fp = random_footprint(&g, cells_px, 1.0);
        const int P = HDA_SR_PHASES, pj = (int)(urand() * P), pi = (int)(urand() * P);
        const double ox = ((double)pj + 0.5) / P - 0.5, oy = ((double)pi + 0.5) / P - 0.5;
        /* centre cell: anywhere, up to a footprint beyond each edge (every fifth one in the middle) */
        const int ic = (t % 5u == 0u) ? GR / 2 : (int)(urand() * (GR + 20)) - 10;
        const int jc = (t % 5u == 0u) ? GC / 2 : (int)(urand() * (GC + 20)) - 10;
        const float w_frame = (float)(0.5 + urand());
        uint32_t added_k, added_ref, i;
        int32_t kid;
        sc.beam_sigma_px = 0.3 + 0.4 * urand();
        cfg.footprint_scale = (t % 3u == 0u) ? 1.0 : 0.8 + 1.2 * urand();
        hda_sr_splat_prepare(&k, &sc, &cfg);
        if (!(fp.ext_x >= g.cell && fp.ext_y >= g.cell)) {
            continue;
        }
        fp.px = g.x0 + ((double)jc + 0.5 + ox) * g.cell;
        fp.py = g.y0 + ((double)ic + 0.5 + oy) * g.cell;
        fp.pz = 1.5 * (urand() - 0.5);
        /* the reference: the exact splat on a clear grid, kept aside */
        hda_sr_clear(&ctx.sr, &g);
        added_ref = hda_sr_splat(&ctx.sr, &g, &k, &fp, w_frame);
        memcpy(w0, ctx.sr.w, GR * GC * sizeof w0[0]);
        memcpy(wz0, ctx.sr.wz, GR * GC * sizeof wz0[0]);
        memcpy(h0, ctx.sr.hits, GR * GC * sizeof h0[0]);
        /* the kernel */
        hda_sr_clear(&ctx.sr, &g);
        hda_sr_kernel_reset(&ctx.sr);
        kid = hda_sr_kernel_build(&ctx.sr, &g, &k, &fp, w_frame, ox, oy);
        assert_true(kid == 0);
        added_k = hda_sr_kernel_splat(&ctx.sr, &g, (uint32_t)kid, ic, jc, fp.pz);
        assert_int_equal(added_k, added_ref);
        for (i = 0; i < GR * GC; i++) {
            assert_int_equal(ctx.sr.hits[i], h0[i]);
            assert_near(ctx.sr.w[i], w0[i], 64.0 * U24 * (double)w0[i]);
            assert_near(ctx.sr.wz[i], wz0[i], 64.0 * U24 * fabs((double)wz0[i]) + 1e-30);
        }
    }
    /* refused: too fine (half extent under a cell), too coarse, phase outside the cell */
    {
        hda_sr_footprint_t fp = random_footprint(&g, 5.0, 1.0);
        hda_sr_splat_prepare(&k, &sc, &cfg);
        hda_sr_kernel_reset(&ctx.sr);
        fp.ext_x = 0.9 * g.cell;
        assert_int_equal(hda_sr_kernel_build(&ctx.sr, &g, &k, &fp, 1.0f, 0.0, 0.0), -1);
        fp.ext_x = 0.5 * (double)(HDA_SR_MAX_FOOTPRINT_CELLS + 1) * g.cell;
        assert_int_equal(hda_sr_kernel_build(&ctx.sr, &g, &k, &fp, 1.0f, 0.0, 0.0), -1);
        fp.ext_x = 3.0 * g.cell;
        assert_int_equal(hda_sr_kernel_build(&ctx.sr, &g, &k, &fp, 1.0f, 0.5, 0.0), -1);
        assert_int_equal(hda_sr_kernel_build(&ctx.sr, &g, &k, &fp, 1.0f, 0.0, -0.5), -1);
        assert_int_equal(ctx.sr.n_kern, 0u);
    }
}

/* ------------------------------------------------------------------ whole frames */

#define FC 12
#define FR 10
#define GN 300 /* grid of the frame tests, 21 m */
static float frange[FR * FC];
/* zones of the FPA (HDA_SR_ZONE_PX), each with HDA_SR_PHASES^2 phases: the first footprint of each */
#define ZPX ((uint32_t)HDA_SR_ZONE_SIDE_PX)
#define ZCOLS ((FC + HDA_SR_ZONE_SIDE_PX - 1) / HDA_SR_ZONE_SIDE_PX)
#define NZONE (ZCOLS * ((FR + HDA_SR_ZONE_SIDE_PX - 1) / HDA_SR_ZONE_SIDE_PX) * HDA_SR_PHASES * HDA_SR_PHASES)
static int zone_set[NZONE];
static hda_sr_footprint_t zone_fp[NZONE];

/* Sensor at height h above the plane z = 0 looking down, tilted by tilt about x and turned by yaw
 * about the vertical. */
static hda_pose_t tilted_pose(double h, double tilt, double yaw)
{
    const hda_quat_t down = {0.0, 1.0, 0.0, 0.0}; /* 180 degrees about x: S z -> L -z */
    const hda_quat_t qt = {cos(0.5 * tilt), sin(0.5 * tilt), 0.0, 0.0};
    const hda_quat_t qy = {cos(0.5 * yaw), 0.0, 0.0, sin(0.5 * yaw)};
    hda_pose_t p;
    p.q = hda_q_mul(qy, hda_q_mul(qt, down));
    p.t = hda_v3(0.3, -0.2, h);
    return p;
}

/* The footprint of pixel (u, v) as the old per-pixel code built it, from exact corner rays. */
static int ref_footprint(const hda_sensor_cfg_t *s, const hda_pose_t *pose, uint32_t u, uint32_t v, double r,
                         double scale, hda_sr_footprint_t *fp)
{
    const hda_mat3_t R = hda_q_to_m3(pose->q);
    const hda_vec3_t d = hda_m3_apply(&R, hda_sensor_dir(s, (double)u, (double)v));
    double gx[4], gy[4], eux, euy, evx, evy, det;
    int k;
    fp->px = pose->t.x + r * d.x;
    fp->py = pose->t.y + r * d.y;
    fp->pz = pose->t.z + r * d.z;
    for (k = 0; k < 4; k++) {
        const hda_vec3_t c = hda_m3_apply(&R, hda_sensor_dir(s, (double)u - 0.5 + (double)(k & 1),
                                                              (double)v - 0.5 + (double)(k >> 1)));
        const double sc = (fp->pz - pose->t.z) / c.z;
        if (!(c.z < -1.0e-6) || !(sc > 0.0)) {
            return 0;
        }
        gx[k] = pose->t.x + sc * c.x;
        gy[k] = pose->t.y + sc * c.y;
    }
    eux = 0.5 * ((gx[1] - gx[0]) + (gx[3] - gx[2]));
    euy = 0.5 * ((gy[1] - gy[0]) + (gy[3] - gy[2]));
    evx = 0.5 * ((gx[2] - gx[0]) + (gx[3] - gx[1]));
    evy = 0.5 * ((gy[2] - gy[0]) + (gy[3] - gy[1]));
    det = eux * evy - evx * euy;
    fp->m[0][0] = evy / det;
    fp->m[0][1] = -evx / det;
    fp->m[1][0] = -euy / det;
    fp->m[1][1] = eux / det;
    fp->ext_x = 0.5 * scale * (fabs(eux) + fabs(evx));
    fp->ext_y = 0.5 * scale * (fabs(euy) + fabs(evy));
    return 1;
}

/* A tilted, turned frame of a plane through hda_push_frame against the zone-kernel model written out
 * here: the pixels of one FPA zone (HDA_SR_ZONE_PX) whose points fall on the same sub-cell phase
 * (HDA_SR_PHASES) take the footprint of the zone's centre pixel (exact corner rays), centred on the
 * phase point nearest to their own point; every cell tested one by one against it. The same cells, weights
 * to 2e-6, the same pixel counts. The frame weight (res_weight_power) is 1 so that it does not hide a
 * footprint error. */
static void test_frame_matches_reference_footprints(void **state)
{
    static const double tilts[] = {0.0, 0.35, 0.6};
    static const double yaws[] = {0.0, 0.4, 2.2};
    hda_config_t c;
    uint32_t t;
    (void)state;
    for (t = 0; t < 9u; t++) {
        const hda_pose_t pose = tilted_pose(10.0, tilts[t % 3u], yaws[t / 3u]);
        const hda_mat3_t R = hda_q_to_m3(pose.q);
        const hda_grid_t *g;
        hda_frame_t f;
        hda_frame_result_t res;
        uint32_t u, v, used = 0, cells = 0, ambiguous = 0;
        int i, j;
        hda_config_default(&c);
        c.sensor.cols = FC;
        c.sensor.rows = FR;
        c.sensor.f = 30.0; /* 0.33 m pixels at 10 m: about 5 cells of 0.07 m */
        c.sensor.cx = 5.3;
        c.sensor.cy = 4.6;
        c.sensor.range_min = 1.0;
        c.sensor.range_max = 200.0;
        c.sensor.beam_sigma_px = 0.45;
        /* origins off the pixel lattice: no point on a cell or phase boundary (either side is right) */
        c.grid.x0 = -10.5 + 0.0131;
        c.grid.y0 = -10.5 + 0.0217;
        c.grid.cell = 0.07;
        c.grid.rows = GN;
        c.grid.cols = GN;
        c.reg.enable = 0;
        c.sr.res_weight_power = 0.0;
        c.sr.footprint_scale = (t == 4u) ? 1.8 : 1.0;
        assert_int_equal(hda_init(&ctx, &c), HDA_OK);
        for (v = 0; v < FR; v++) {
            for (u = 0; u < FC; u++) {
                const hda_vec3_t d = hda_m3_apply(&R, hda_sensor_dir(&c.sensor, (double)u, (double)v));
                frange[v * FC + u] = (float)(-pose.t.z / d.z); /* the plane z = 0 */
            }
        }
        memset(&f, 0, sizeof f);
        f.number = 1;
        f.time_s = 1.0;
        f.cols = FC;
        f.rows = FR;
        f.range = frange;
        f.prior = pose;
        {
            assert_int_equal(hda_push_frame(&ctx, &f, &res), HDA_OK);
        }
        /* the reference: every pixel's footprint and cells */
        memset(h0, 0, sizeof h0);
        memset(w0, 0, sizeof w0);
        memset(zone_set, 0, sizeof zone_set);
        g = hda_get_grid(&ctx);
        for (v = 0; v < FR; v++) {
            for (u = 0; u < FC; u++) {
                hda_sr_footprint_t fp;
                uint32_t before = cells;
                memset(&fp, 0, sizeof fp);
                assert_true(ref_footprint(&c.sensor, &pose, u, v, (double)frange[v * FC + u], c.sr.footprint_scale, &fp));
                {
                    /* the zone and phase of the point: the zone's footprint at the phase point */
                    const double fx = (fp.px - g->x0) / g->cell, fy = (fp.py - g->y0) / g->cell;
                    const int P = HDA_SR_PHASES, jc = (int)floor(fx), ic = (int)floor(fy);
                    const int pj = (int)((fx - jc) * P), pi = (int)((fy - ic) * P);
                    const int key = (((int)(v / ZPX) * ZCOLS + (int)(u / ZPX)) * P + pi) * P + pj;
                    assert_true(key >= 0 && key < NZONE);
                    if (!zone_set[key]) {
                        /* the footprint of the zone's centre pixel (of its part of the FPA) */
                        const uint32_t u0 = (u / ZPX) * ZPX, v0 = (v / ZPX) * ZPX;
                        const uint32_t zu = (u0 + (u0 + ZPX < FC ? u0 + ZPX : FC)) / 2u;
                        const uint32_t zv = (v0 + (v0 + ZPX < FR ? v0 + ZPX : FR)) / 2u;
                        zone_set[key] = 1;
                        assert_true(ref_footprint(&c.sensor, &pose, zu, zv, (double)frange[zv * FC + zu],
                                                  c.sr.footprint_scale, &zone_fp[key]));
                    }
                    assert_true(zone_fp[key].ext_x >= g->cell && zone_fp[key].ext_y >= g->cell); /* not exact */
                    {
                        const double pz = fp.pz;
                        fp = zone_fp[key];
                        fp.px = g->x0 + ((double)jc + ((double)pj + 0.5) / P) * g->cell;
                        fp.py = g->y0 + ((double)ic + ((double)pi + 0.5) / P) * g->cell;
                        fp.pz = pz;
                    }
                }
                const int ci = (int)floor((fp.py - g->y0) / g->cell), cj = (int)floor((fp.px - g->x0) / g->cell);
                const int ri = (int)(fp.ext_y / g->cell) + 3, rj = (int)(fp.ext_x / g->cell) + 3;
                for (i = ci - ri; i <= ci + ri; i++) {
                    for (j = cj - rj; j <= cj + rj; j++) {
                        if (i < 0 || j < 0 || i >= (int)g->rows || j >= (int)g->cols) {
                            continue;
                        }
                        const ref_cell_t r = ref_cell(g, &fp, 0.5 * c.sr.footprint_scale * 1.000001,
                                                      c.sensor.beam_sigma_px, c.sr.min_weight, 1.0, i, j);
                        const size_t k = (size_t)i * g->cols + (size_t)j;
                        if (r.in < 0) {
                            ambiguous++;
                            h0[k] = UINT16_MAX; /* either way */
                        } else if (r.in && h0[k] != UINT16_MAX) {
                            h0[k]++;
                            w0[k] += (float)r.wgt;
                            cells++;
                        }
                    }
                }
                used += (cells > before) ? 1u : 0u;
            }
        }
        assert_int_equal(res.px_used, used);
        assert_true(res.cells_hit >= cells && res.cells_hit <= cells + ambiguous);
        assert_true(cells > 300u);
        for (i = 0; i < GN * GN; i++) {
            if (h0[i] == UINT16_MAX) {
                continue;
            }
            assert_int_equal(ctx.sr.hits[i], h0[i]);
            assert_near(ctx.sr.w[i], w0[i], 2e-6 * (double)w0[i] + 1e-12);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_splat_matches_reference),
        cmocka_unit_test(test_splat_aligned_square_exact),
        cmocka_unit_test(test_kernel_matches_exact_splat),
        cmocka_unit_test(test_frame_matches_reference_footprints),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
