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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_recovers_known_increment),
        cmocka_unit_test(test_flat_plane_is_degenerate),
        cmocka_unit_test(test_large_error_not_silently_wrong),
        cmocka_unit_test(test_anchor_frames),
        cmocka_unit_test(test_single_frame_map_no_pixel_locking),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
