/* Unit tests of the 6-DoF registration (fsw/src/sr/register.c). */
#include "hda_test.h"
#include "hda/hda.h"

static hda_ctx_t ctx;
#define NC 64
#define NR 64
static float rng[NR * NC];

static hda_config_t cfg(void)
{
    hda_config_t c;
    hda_config_default(&c);
    c.sensor.cols = NC;
    c.sensor.rows = NR;
    c.sensor.f = 500.0; /* 0.2 m pixels at 100 m */
    c.sensor.cx = (NC - 1) / 2.0;
    c.sensor.cy = (NR - 1) / 2.0;
    c.grid.x0 = -10.0;
    c.grid.y0 = -10.0;
    c.grid.cell = 0.1;
    c.grid.rows = 200;
    c.grid.cols = 200;
    c.reg.enable = 1;
    c.reg.anchor_frames = 1;
    c.reg.pixel_stride = 1;
    c.reg.levels = 3;
    c.reg.max_iter = 15;
    c.sr.filter_iters = 0;
    /* a poor prediction: the tests below offset it by several sigma of the default */
    c.reg.pred_rw_m = 5.0;
    c.reg.pred_rw_rad = 0.02;
    return c;
}

static double terrain(double x, double y, int textured)
{
    if (!textured) {
        return 0.5;
    }
    return 0.8 * sin(0.9 * x + 0.3) * cos(0.7 * y - 0.2) + 0.4 * sin(0.35 * x - 0.6 * y) + 0.02 * x;
}

/* Exact range of each pixel at pose: bisection on the ray against terrain(). */
static void render(const hda_config_t *c, const hda_pose_t *p, int textured)
{
    hda_mat3_t R = hda_q_to_m3(p->q);
    uint32_t u, v;
    for (v = 0; v < NR; v++) {
        for (u = 0; u < NC; u++) {
            hda_vec3_t d = hda_m3_apply(&R, hda_sensor_dir(&c->sensor, u, v));
            double lo = 50.0, hi = 200.0;
            int it;
            for (it = 0; it < 80; it++) {
                double mid = 0.5 * (lo + hi);
                hda_vec3_t q = hda_v3_add(p->t, hda_v3_scale(d, mid));
                if (q.z > terrain(q.x, q.y, textured)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            rng[v * NC + u] = (float)(0.5 * (lo + hi));
        }
    }
}

static hda_pose_t nadir(double x, double y, double h, hda_vec3_t rotvec)
{
    hda_pose_t p;
    hda_quat_t flip = {0.0, 1.0, 0.0, 0.0};
    p.q = hda_q_normalize(hda_q_mul(hda_q_from_rotvec(rotvec), flip));
    p.t = hda_v3(x, y, h);
    return p;
}

/* Largest distance over the FPA between the ground points of two poses. */
static double ground_err_max(const hda_config_t *c, const hda_pose_t *est, const hda_pose_t *truth)
{
    double worst = 0.0;
    uint32_t u, v;
    for (v = 0; v < NR; v += 3) {
        for (u = 0; u < NC; u += 3) {
            hda_vec3_t d = hda_sensor_dir(&c->sensor, u, v);
            double rr = (double)rng[v * NC + u];
            hda_vec3_t pe = hda_pose_apply(est, hda_v3_scale(d, rr));
            hda_vec3_t pt = hda_pose_apply(truth, hda_v3_scale(d, rr));
            double e = hda_v3_norm(hda_v3_sub(pe, pt));
            worst = e > worst ? e : worst;
        }
    }
    return worst;
}

static int push(uint32_t n, const hda_pose_t *prior, hda_frame_result_t *r)
{
    hda_frame_t f;
    f.number = n;
    f.time_s = 0.05 * n;
    f.cols = NC;
    f.rows = NR;
    f.range = rng;
    f.flags = NULL;
    f.prior = *prior;
    return hda_push_frame(&ctx, &f, r);
}

/* Build a map from a few frames at known poses (priors = truth). */
static void build_map(const hda_config_t *c, int textured)
{
    hda_frame_result_t r;
    uint32_t n;
    for (n = 0; n < 4; n++) {
        hda_pose_t p = nadir(0.07 * n, -0.05 * n, 100.0, hda_v3(0, 0, 0));
        render(c, &p, textured);
        assert_int_equal(push(n + 1, &p, &r), HDA_OK);
        if (n == 0) {
            assert_int_equal(r.reg_status, HDA_REG_PRIOR_USED); /* the anchor */
        }
    }
}

static void test_recovers_known_increment(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t truth, prior;
    (void)state;
    c.reg.enable = 0; /* map from truth first */
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    build_map(&c, 1);
    /* switch registration on for the next frames: same map, new config flag */
    ctx.cfg.reg.enable = 1;
    truth = nadir(0.5, 0.3, 98.0, hda_v3(0.002, -0.0015, 0.004));
    render(&c, &truth, 1);
    /* the prior is off by a known increment: 0.6 m, -0.4 m, 0.3 m and about 3 mrad */
    prior = hda_pose_apply_twist(&truth, hda_v3(-0.001, 0.002, -0.003), hda_v3(0.6, -0.4, 0.3));
    assert_int_equal(push(10, &prior, &r), HDA_OK);
    assert_int_equal(r.reg_status, HDA_REG_CONVERGED);
    assert_int_equal(r.degenerate_dirs, 0);
    assert_near(r.pose.t.x, truth.t.x, 0.01);
    assert_near(r.pose.t.y, truth.t.y, 0.01);
    assert_near(r.pose.t.z, truth.t.z, 0.005);
    assert_true(hda_q_angle_between(r.pose.q, truth.q) < 3e-4);
    /* what matters on the ground: every pixel's point within 1 cm of where truth puts it */
    assert_true(ground_err_max(&c, &r.pose, &truth) < 0.01);
    assert_true(r.residual_rms_m < 0.02);
    assert_true(r.inlier_frac > 0.9);
    assert_true(r.iterations >= 2);
    assert_near(r.correction_m, sqrt(0.36 + 0.16 + 0.09), 0.02);
    /* covariance: symmetric, positive diagonal */
    assert_true(r.cov[0] > 0 && r.cov[35] > 0);
    assert_near(r.cov[1], r.cov[6], 1e-15);
}

static void test_flat_plane_is_degenerate(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t truth, prior;
    (void)state;
    c.reg.enable = 0;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    build_map(&c, 0);
    ctx.cfg.reg.enable = 1;
    truth = nadir(0.2, 0.1, 99.0, hda_v3(0.001, 0.0, 0.0));
    render(&c, &truth, 0);
    prior = hda_pose_apply_twist(&truth, hda_v3(0.0, 0.0, 0.0), hda_v3(0.5, -0.3, 0.2));
    assert_int_equal(push(10, &prior, &r), HDA_OK);
    assert_int_equal(r.reg_status, HDA_REG_DEGENERATE);
    assert_int_equal(r.degenerate_dirs, 3); /* x, y and yaw are not observable on a plane */
    /* horizontal position kept at the prior, height recovered */
    assert_near(r.pose.t.x, prior.t.x, 1e-3);
    assert_near(r.pose.t.y, prior.t.y, 1e-3);
    assert_near(r.pose.t.z, truth.t.z, 0.005);
    /* the unconstrained directions keep the prediction's variance: the random walk
     * (5 m/sqrt(s), 0.02 rad/sqrt(s)) over the 0.3 s since the last map frame (frame 4) */
    assert_near(r.cov[3 * 6 + 3], 25.0 * 0.3, 25.0 * 0.3 * 0.05);
    assert_near(r.cov[4 * 6 + 4], 25.0 * 0.3, 25.0 * 0.3 * 0.05);
    assert_near(r.cov[2 * 6 + 2], 0.02 * 0.02 * 0.3, 0.02 * 0.02 * 0.3 * 0.05);
    /* the constrained ones a small one */
    assert_true(r.cov[5 * 6 + 5] < 1e-4);
    assert_true(r.cov[0] < 1e-6);
}

static void test_large_error_not_silently_wrong(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t truth, prior;
    (void)state;
    c.reg.enable = 0;
    c.reg.max_correction_m = 3.0;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    build_map(&c, 1);
    ctx.cfg.reg.enable = 1;
    truth = nadir(0.1, 0.1, 100.0, hda_v3(0, 0, 0));
    render(&c, &truth, 1);
    /* 8 m off: beyond the basin and the correction limit */
    prior = hda_pose_apply_twist(&truth, hda_v3(0.0, 0.0, 0.0), hda_v3(8.0, 0.0, 0.0));
    assert_int_equal(push(10, &prior, &r), HDA_OK);
    if (r.reg_status == HDA_REG_CONVERGED || r.reg_status == HDA_REG_DEGENERATE) {
        /* if it claims convergence it must be right */
        assert_near(r.pose.t.x, truth.t.x, 0.05);
    } else {
        assert_int_equal(r.reg_status, HDA_REG_NOT_CONVERGED);
        assert_near(r.pose.t.x, prior.t.x, 0); /* the prior is reported */
        assert_int_equal(r.px_used, 0);         /* and the frame is not smeared into the map */
    }
}

static void test_anchor_frames(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t p[3];
    uint32_t n;
    (void)state;
    c.reg.anchor_frames = 2;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    p[0] = nadir(0, 0, 100, hda_v3(0, 0, 0));
    p[1] = nadir(0.13, -0.07, 99.5, hda_v3(0, 0, 0));
    p[2] = nadir(0.05, 0.11, 99.0, hda_v3(0, 0, 0.001));
    for (n = 0; n < 3; n++) {
        render(&c, &p[n], 1);
        assert_int_equal(push(n + 1, &p[n], &r), HDA_OK);
        /* the first two frames anchor the map on their priors; the third is registered */
        assert_int_equal(r.reg_status, n < 2 ? HDA_REG_PRIOR_USED : HDA_REG_CONVERGED);
    }
    /* a map of two frames of 0.2 m pixels: ground points within 2 cm; position within
     * 5 cm (tilt and horizontal shift are nearly interchangeable over a 3.7 deg FOV) */
    assert_true(ground_err_max(&c, &r.pose, &p[2]) < 0.02);
    assert_near(r.pose.t.x, p[2].t.x, 0.05);
    assert_near(r.pose.t.y, p[2].t.y, 0.05);
    assert_near(r.pose.t.z, p[2].t.z, 0.01);
}

/* A map of one frame is a staircase of pixel-sized plateaus (each cell holds the one pixel
 * that covered it). Registering the next frame, shifted by a fraction of a pixel, against it
 * must find the shift, not the plateau edges ("pixel locking"): the template is the map
 * box-averaged over a pixel footprint (docs/algorithms.md). */
static void test_single_frame_map_no_pixel_locking(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t p0, truth, prior;
    int k;
    (void)state;
    c.grid.x0 = -8.0;
    c.grid.y0 = -8.0;
    c.grid.cell = 0.04; /* 5 cells per 0.2 m pixel */
    c.grid.rows = 400;
    c.grid.cols = 400;
    for (k = 0; k < 2; k++) {
        assert_int_equal(hda_init(&ctx, &c), HDA_OK);
        p0 = nadir(0.0, 0.0, 100.0, hda_v3(0, 0, 0));
        render(&c, &p0, 1);
        assert_int_equal(push(1, &p0, &r), HDA_OK);
        /* 0.37 and -0.21 pixel */
        truth = nadir(0.074, -0.042, 99.9, hda_v3(0, 0, 0));
        render(&c, &truth, 1);
        /* prior exact (k = 0), or off by half a pixel (k = 1) */
        prior = (k == 0) ? truth : hda_pose_apply_twist(&truth, hda_v3(0, 0, 0), hda_v3(0.06, 0.08, 0.0));
        assert_int_equal(push(2, &prior, &r), HDA_OK);
        assert_int_equal(r.reg_status, HDA_REG_CONVERGED);
        /* within 0.1 pixel on the ground */
        assert_true(ground_err_max(&c, &r.pose, &truth) < 0.02);
    }
}

/* Sum of the map's hits, and its cells with at least m hits. */
static uint64_t hits_total(const hda_config_t *c)
{
    const uint16_t *h = hda_confidence(&ctx);
    uint64_t s = 0;
    size_t k;
    for (k = 0; k < (size_t)c->grid.rows * c->grid.cols; k++) {
        s += h[k];
    }
    return s;
}

static uint32_t cells_with(const hda_config_t *c, uint16_t m)
{
    const uint16_t *h = hda_confidence(&ctx);
    uint32_t n = 0;
    size_t k;
    for (k = 0; k < (size_t)c->grid.rows * c->grid.cols; k++) {
        n += (h[k] >= m) ? 1u : 0u;
    }
    return n;
}

/* A map too thin to register against must still grow (docs/algorithms.md, Registration, "Too
 * little map"). With min_hits = 4 the anchor alone leaves no live cell: before the fix every later
 * frame ended HDA_REG_NOT_CONVERGED, was kept out of the map, and the map never grew (a deadlock).
 * Now the frames over the immature map are reported HDA_REG_PRIOR_USED and back-projected on the
 * prediction (the prior: nothing has been registered yet), the hits grow with every frame, and
 * once min_hits frames cover the ground the frames are registered again, from priors that are off.
 * FAILS on the code before the fix (frame 2: HDA_REG_NOT_CONVERGED, px_used 0, hits unchanged). */
static void test_thin_map_grows_not_deadlocked(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    uint64_t total = 0;
    uint32_t n;
    (void)state;
    c.reg.min_hits = 4;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    for (n = 0; n < 8; n++) {
        hda_pose_t truth = nadir(0.07 * n, -0.05 * n, 100.0 - 0.1 * n, hda_v3(0, 0, 0.0005 * n));
        /* priors exact while the map is too thin (they build it), then off by 0.3 m and 1 mrad */
        hda_pose_t prior = (n < 4) ? truth : hda_pose_apply_twist(&truth, hda_v3(0.001, 0, 0), hda_v3(0.3, -0.2, 0.1));
        uint64_t t;
        uint32_t mature = cells_with(&c, 4); /* before the frame */
        render(&c, &truth, 1);
        assert_int_equal(push(n + 1, &prior, &r), HDA_OK);
        if (n < 4) {
            /* the anchor, then too little map: under the frame (128 x 128 cells) the cells with 4 hits
             * are none, then a few hundred (a pixel's splat reaches past its edge): under half */
            assert_true(2 * mature < 128 * 128);
            assert_int_equal(r.reg_status, HDA_REG_PRIOR_USED);
            assert_int_equal(r.iterations, 0);
            assert_int_equal(r.px_used, NC * NR);
            assert_true(ground_err_max(&c, &r.pose, &truth) < 1e-6);
            if (n > 0) {
                /* the prediction's covariance: the walk since the anchor (5 m/sqrt(s), 0.02 rad/sqrt(s)) */
                assert_near(r.cov[3 * 6 + 3], 25.0 * 0.05 * n, 1e-9);
                assert_near(r.cov[0], 0.0004 * 0.05 * n, 1e-12);
            } else {
                assert_true(r.cov[0] == 0.0 && r.cov[35] == 0.0);
            }
        } else {
            assert_int_equal(r.reg_status, HDA_REG_CONVERGED);
            assert_true(r.iterations >= 2);
            assert_true(r.px_used > 0);
            assert_true(ground_err_max(&c, &r.pose, &truth) < 0.02);
        }
        /* the map grows with every frame */
        t = hits_total(&c);
        assert_true(t > total);
        total = t;
    }
    /* four frames over the same ground: a mature map of most of the footprint (12.8 m square) */
    assert_true(cells_with(&c, 4) > 100 * 100);
}

/* An empty anchor (the first frame saw nothing: no returns) leaves no map at all. Before the fix
 * every later frame ended HDA_REG_NOT_CONVERGED and the map stayed empty, with the default
 * configuration. Now the second frame is the too-little-map case (HDA_REG_PRIOR_USED, back-
 * projected) and the third is registered against it.
 * FAILS on the code before the fix (frame 2: HDA_REG_NOT_CONVERGED). */
static void test_empty_anchor_map_starts(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t p1 = nadir(0.0, 0.0, 100.0, hda_v3(0, 0, 0)), p2 = nadir(0.08, 0.03, 99.8, hda_v3(0, 0, 0));
    hda_pose_t truth = nadir(0.15, -0.05, 99.6, hda_v3(0, 0, 0.001)), prior;
    uint32_t k;
    (void)state;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    for (k = 0; k < NC * NR; k++) {
        rng[k] = 0.0f; /* no return */
    }
    assert_int_equal(push(1, &p1, &r), HDA_ERR_NO_DATA);
    assert_int_equal(r.reg_status, HDA_REG_PRIOR_USED);
    assert_int_equal(hits_total(&c), 0);
    render(&c, &p2, 1);
    assert_int_equal(push(2, &p2, &r), HDA_OK);
    assert_int_equal(r.reg_status, HDA_REG_PRIOR_USED);
    assert_int_equal(r.px_used, NC * NR);
    assert_true(hits_total(&c) > 0);
    render(&c, &truth, 1);
    prior = hda_pose_apply_twist(&truth, hda_v3(0, 0, 0), hda_v3(0.3, 0.2, 0.0));
    assert_int_equal(push(3, &prior, &r), HDA_OK);
    assert_int_equal(r.reg_status, HDA_REG_CONVERGED);
    assert_true(ground_err_max(&c, &r.pose, &truth) < 0.02);
}

/* The other side of the rule: on an adequate map a frame that fails registration is still
 * HDA_REG_NOT_CONVERGED and kept out of the map, also with min_hits > 1 (a mature map). Here
 * Gauss-Newton finds the 0.6 m error of the prior but the correction limit (5 cm) refuses it. */
static void test_not_converged_on_adequate_map_not_backprojected(void **state)
{
    static uint16_t before[200 * 200];
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t truth, prior;
    uint32_t m;
    (void)state;
    for (m = 1; m <= 4; m += 3) {
        c.reg.enable = 0;
        c.reg.min_hits = m;
        c.reg.max_correction_m = 0.05;
        assert_int_equal(hda_init(&ctx, &c), HDA_OK);
        build_map(&c, 1); /* four frames: with min_hits 4 most of the footprint is live */
        ctx.cfg.reg.enable = 1;
        truth = nadir(0.5, 0.3, 98.0, hda_v3(0.002, -0.0015, 0.004));
        render(&c, &truth, 1);
        prior = hda_pose_apply_twist(&truth, hda_v3(0, 0, 0), hda_v3(0.6, -0.4, 0.3));
        memcpy(before, hda_confidence(&ctx), sizeof before);
        assert_int_equal(push(10, &prior, &r), HDA_OK);
        assert_int_equal(r.reg_status, HDA_REG_NOT_CONVERGED);
        assert_true(r.iterations >= 2);         /* registration ran: the map was adequate */
        assert_true(r.correction_m > 0.5);      /* it found the error, beyond max_correction_m */
        assert_true(r.pose.t.x == prior.t.x && r.pose.t.y == prior.t.y && r.pose.t.z == prior.t.z);
        assert_int_equal(r.px_used, 0);
        assert_int_equal(r.cells_hit, 0);
        assert_memory_equal(before, hda_confidence(&ctx), sizeof before); /* the map untouched */
    }
}

/* "Too little map" is not "off the map": a navigation glitch puts the prior 30 m east, where the
 * grid holds no map, of a map that is established. The frame sees none of the map; it is not
 * let in as too little map (that would draw its ground 30 m off), it is HDA_REG_NOT_CONVERGED and
 * kept out. */
static void test_off_map_frame_still_refused(void **state)
{
    hda_config_t c = cfg();
    hda_frame_result_t r;
    hda_pose_t truth, prior;
    uint64_t total;
    (void)state;
    c.reg.enable = 0;
    c.grid.cols = 600; /* x from -10 to 50 m */
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    build_map(&c, 1);
    ctx.cfg.reg.enable = 1;
    total = hits_total(&c);
    truth = nadir(0.1, 0.1, 100.0, hda_v3(0, 0, 0));
    render(&c, &truth, 1);
    prior = hda_pose_apply_twist(&truth, hda_v3(0, 0, 0), hda_v3(30.0, 0.0, 0.0));
    assert_int_equal(push(10, &prior, &r), HDA_OK);
    assert_int_equal(r.reg_status, HDA_REG_NOT_CONVERGED);
    assert_int_equal(r.px_used, 0);
    assert_true(hits_total(&c) == total);
}

/* Shift (dx, dy, dz) of the finished DEM against the analytic terrain, by least squares (Gauss-Newton on
 * z(x, y) = terrain(x - dx, y - dy) + dz over the cells with data at least 2 m inside the grid): the
 * test's own measure of where the map holds the ground, independent of the registration. */
static hda_vec3_t dem_shift(const hda_config_t *c)
{
    const float *z = hda_dem(&ctx);
    double d[3] = {0.0, 0.0, 0.0};
    int it;
    for (it = 0; it < 4; it++) {
        double A[9] = {0}, b[3] = {0}, x[3];
        uint32_t i, j;
        for (i = 20; i + 20 < c->grid.rows; i++) {
            for (j = 20; j + 20 < c->grid.cols; j++) {
                const double xc = c->grid.x0 + (j + 0.5) * c->grid.cell, yc = c->grid.y0 + (i + 0.5) * c->grid.cell;
                const double e = 1e-4, xs = xc - d[0], ys = yc - d[1];
                const float zz = z[i * c->grid.cols + j];
                double g[3], r;
                int a, k;
                if (!isfinite(zz)) {
                    continue;
                }
                /* d(model)/d(dx, dy, dz) */
                g[0] = -(terrain(xs + e, ys, 1) - terrain(xs - e, ys, 1)) / (2 * e);
                g[1] = -(terrain(xs, ys + e, 1) - terrain(xs, ys - e, 1)) / (2 * e);
                g[2] = 1.0;
                r = (double)zz - (terrain(xs, ys, 1) + d[2]);
                for (a = 0; a < 3; a++) {
                    b[a] += g[a] * r;
                    for (k = 0; k < 3; k++) {
                        A[a * 3 + k] += g[a] * g[k];
                    }
                }
            }
        }
        /* 3 x 3 solve by Cramer's rule */
        {
            const double det = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
                               A[2] * (A[3] * A[7] - A[4] * A[6]);
            int a;
            assert_true(fabs(det) > 0.0);
            for (a = 0; a < 3; a++) {
                double M[9];
                int k;
                memcpy(M, A, sizeof M);
                for (k = 0; k < 3; k++) {
                    M[k * 3 + a] = b[k];
                }
                x[a] = (M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) +
                        M[2] * (M[3] * M[7] - M[4] * M[6])) / det;
            }
            for (a = 0; a < 3; a++) {
                d[a] += x[a];
            }
        }
    }
    return hda_v3(d[0], d[1], d[2]);
}

/* Descent of n frames over the textured terrain: the first anchors frames (anchor_frames of them) on
 * priors off by off from the second on, then registered frames with exact priors; their registered
 * poses in reg[], truths in tru[]. */
#define RA_FRAMES 14
static void reanchor_descent(const hda_config_t *c, hda_vec3_t off, hda_pose_t reg[RA_FRAMES],
                             hda_pose_t tru[RA_FRAMES])
{
    hda_frame_result_t r;
    uint32_t n;
    for (n = 0; n < RA_FRAMES; n++) {
        hda_pose_t prior;
        tru[n] = nadir(0.11 * n, -0.07 * n, 100.0 - 0.3 * n, hda_v3(0.0004 * n, -0.0003 * n, 0.001 * n));
        render(c, &tru[n], 1);
        prior = (n == 0 || n >= c->reg.anchor_frames) ? tru[n] : hda_pose_apply_twist(&tru[n], hda_v3(0, 0, 0), off);
        assert_int_equal(push(n + 1, &prior, &r), HDA_OK);
        assert_int_equal(r.reg_status, n < c->reg.anchor_frames ? HDA_REG_PRIOR_USED : HDA_REG_CONVERGED);
        reg[n] = r.pose;
    }
}

/*
 * The start-up offset (issue 15 item 3): the first frame anchors the map, but the frames after it
 * (here anchors too, their priors 8 cm off; on a real descent: frames registered against a map of one
 * noisy frame) put the map a few centimetres off it, and every later frame registers against that map,
 * not against frame 0. The re-anchoring at the finish must find where the finished map holds frame 0
 * (against the DEM's own least-squares shift from the analytic terrain) and its correction D must take
 * the later frames' poses back onto their truths.
 */
static void test_reanchor_removes_startup_offset(void **state)
{
    static hda_pose_t reg[RA_FRAMES], tru[RA_FRAMES];
    hda_config_t c = cfg();
    const hda_vec3_t off = hda_v3(0.06, -0.05, 0.03);
    hda_reanchor_t ra;
    hda_vec3_t shift, dq;
    double before = 0.0, after = 0.0;
    uint32_t n;
    (void)state;
    c.reg.anchor_frames = 6; /* frame 0 on its truth, frames 1 .. 5 on priors off by off */
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    reanchor_descent(&c, off, reg, tru);
    assert_int_equal(hda_reanchor_result(&ctx, &ra), HDA_ERR_STATE); /* not before the finish */
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    assert_int_equal(hda_reanchor_result(&ctx, &ra), HDA_OK);
    assert_int_equal(ra.status, HDA_REANCHOR_DONE);
    assert_true(ra.reg_status == HDA_REG_CONVERGED || ra.reg_status == HDA_REG_DEGENERATE);
    assert_int_equal(ra.number, 1);
    assert_true(ra.anchor_prior.t.x == tru[0].t.x && ra.anchor_prior.t.y == tru[0].t.y);
    /* where the finished map holds frame 0: Q_0 - P_0 against the DEM's own shift (the terrain moved by
     * the map's offset, seen from frame 0's ground) */
    shift = dem_shift(&c);
    dq = hda_v3_sub(ra.anchor_map.t, ra.anchor_prior.t);
    print_message("DEM shift %.4f %.4f %.4f, Q0 - P0 %.4f %.4f %.4f, offset %.4f m\n", shift.x, shift.y, shift.z,
                  dq.x, dq.y, dq.z, ra.offset_m);
    assert_true(hda_v3_norm(shift) > 0.05); /* the premise: the map is off frame 0 */
    /* compared on the ground (over a 3.7 degree field of view a tilt and a horizontal shift are nearly
     * interchangeable): frame 0's ground points from Q_0 against its true ground points moved by the shift */
    {
        hda_pose_t held = tru[0];
        double e;
        held.t = hda_v3_add(held.t, shift);
        render(&c, &tru[0], 1);
        e = ground_err_max(&c, &ra.anchor_map, &held);
        print_message("frame 0 held by the map: %.4f m from the DEM's shift (%.4f m from its prior)\n", e,
                      ground_err_max(&c, &ra.anchor_map, &tru[0]));
        assert_true(e < 0.01);
    }
    {
        /* the record's offset: frame 0's central ground point by Q_0 against P_0 (at its mean range, about 100 m) */
        const hda_vec3_t p = hda_v3_scale(hda_sensor_dir(&c.sensor, c.sensor.cx, c.sensor.cy), 100.0);
        const double g = hda_v3_norm(hda_v3_sub(hda_pose_apply(&ra.anchor_map, p), hda_pose_apply(&ra.anchor_prior, p)));
        assert_near(ra.offset_m, g, 0.002);
        assert_near(ra.offset_m, hda_v3_norm(shift), 0.01);
    }
    /* the registered frames, in L through D: ground error against their truths */
    for (n = c.reg.anchor_frames; n < RA_FRAMES; n++) {
        hda_pose_t p;
        render(&c, &tru[n], 1);
        before = fmax(before, ground_err_max(&c, &reg[n], &tru[n]));
        assert_int_equal(hda_reanchor_pose(&ra, &reg[n], &p), HDA_OK);
        after = fmax(after, ground_err_max(&c, &p, &tru[n]));
    }
    print_message("registered frames' ground error: %.4f m as registered, %.4f m re-anchored\n", before, after);
    assert_true(before > 0.05);
    assert_true(after < 0.015);
}

/* No offset to remove: with every prior exact the re-anchoring finds the anchor where it was. */
static void test_reanchor_no_offset_no_correction(void **state)
{
    static hda_pose_t reg[RA_FRAMES], tru[RA_FRAMES];
    hda_config_t c = cfg();
    hda_reanchor_t ra;
    hda_vec3_t p0 = hda_v3(1.0, -2.0, 0.5), q;
    (void)state;
    c.reg.anchor_frames = 1;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    reanchor_descent(&c, hda_v3(0, 0, 0), reg, tru);
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    assert_int_equal(hda_reanchor_result(&ctx, &ra), HDA_OK);
    assert_int_equal(ra.status, HDA_REANCHOR_DONE);
    render(&c, &tru[0], 1);
    print_message("without a start-up error: frame 0's ground %.4f m from its prior (Q_0 - P_0 %.4f m, %.2e rad)\n",
                  ground_err_max(&c, &ra.anchor_map, &tru[0]), ra.offset_m, ra.offset_rad);
    assert_true(ground_err_max(&c, &ra.anchor_map, &tru[0]) < 0.01);
    assert_int_equal(hda_reanchor_point(&ra, p0, &q), HDA_OK); /* a ground point near the grid's centre */
    assert_true(hda_v3_norm(hda_v3_sub(q, p0)) < 0.015);
}

/* Registration off: nothing is re-registered, the map frame is the anchor's prior (D = identity); and
 * every bad input of the three calls gets its code. */
static void test_reanchor_prior_and_bad_input(void **state)
{
    hda_config_t c = cfg();
    hda_reanchor_t ra, bad;
    hda_frame_result_t r;
    hda_pose_t p = nadir(0.3, 0.2, 95.0, hda_v3(0.001, 0.0, 0.002)), out;
    hda_vec3_t v;
    uint32_t n;
    (void)state;
    c.reg.enable = 0;
    assert_int_equal(hda_init(&ctx, &c), HDA_OK);
    assert_int_equal(hda_reanchor_result(NULL, &ra), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_result(&ctx, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_result(&ctx, &ra), HDA_ERR_STATE);
    for (n = 0; n < 3; n++) {
        hda_pose_t t = nadir(0.1 * n, 0.0, 100.0, hda_v3(0, 0, 0));
        render(&c, &t, 1);
        assert_int_equal(push(n + 1, &t, &r), HDA_OK);
    }
    assert_int_equal(hda_finish_dem(&ctx), HDA_OK);
    assert_int_equal(hda_reanchor_result(&ctx, &ra), HDA_OK);
    assert_int_equal(ra.status, HDA_REANCHOR_PRIOR);
    assert_int_equal(ra.reg_status, HDA_REG_PRIOR_USED);
    assert_memory_equal(&ra.anchor_map, &ra.anchor_prior, sizeof ra.anchor_map);
    assert_int_equal(hda_reanchor_pose(&ra, &p, &out), HDA_OK);
    assert_near(out.t.x, p.t.x, 1e-12);
    assert_near(out.t.y, p.t.y, 1e-12);
    assert_near(out.t.z, p.t.z, 1e-12);
    assert_true(hda_q_angle_between(out.q, p.q) < 1e-9);
    assert_int_equal(hda_reanchor_pose(NULL, &p, &out), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_pose(&ra, NULL, &out), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_pose(&ra, &p, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_point(NULL, hda_v3(0, 0, 0), &v), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_point(&ra, hda_v3(0, 0, 0), NULL), HDA_ERR_NULL);
    assert_int_equal(hda_reanchor_point(&ra, hda_v3(NAN, 0, 0), &v), HDA_ERR_NOT_FINITE);
    out = p;
    out.q.w = 2.0; /* not unit */
    assert_int_equal(hda_reanchor_pose(&ra, &out, &out), HDA_ERR_POSE);
    bad = ra;
    bad.anchor_map.t.x = INFINITY;
    assert_int_equal(hda_reanchor_pose(&bad, &p, &out), HDA_ERR_POSE);
    assert_int_equal(hda_reanchor_point(&bad, hda_v3(0, 0, 0), &v), HDA_ERR_POSE);
    bad = ra;
    bad.status = HDA_REANCHOR_NONE;
    assert_int_equal(hda_reanchor_pose(&bad, &p, &out), HDA_ERR_STATE);
    bad.status = 7u;
    assert_int_equal(hda_reanchor_point(&bad, hda_v3(0, 0, 0), &v), HDA_ERR_STATE);
    /* a reset forgets the anchor */
    assert_int_equal(hda_reset(&ctx), HDA_OK);
    assert_int_equal(hda_reanchor_result(&ctx, &ra), HDA_ERR_STATE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_recovers_known_increment),
        cmocka_unit_test(test_flat_plane_is_degenerate),
        cmocka_unit_test(test_large_error_not_silently_wrong),
        cmocka_unit_test(test_anchor_frames),
        cmocka_unit_test(test_single_frame_map_no_pixel_locking),
        cmocka_unit_test(test_thin_map_grows_not_deadlocked),
        cmocka_unit_test(test_empty_anchor_map_starts),
        cmocka_unit_test(test_not_converged_on_adequate_map_not_backprojected),
        cmocka_unit_test(test_off_map_frame_still_refused),
        cmocka_unit_test(test_reanchor_removes_startup_offset),
        cmocka_unit_test(test_reanchor_no_offset_no_correction),
        cmocka_unit_test(test_reanchor_prior_and_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
