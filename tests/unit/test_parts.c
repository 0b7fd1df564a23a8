/* Unit tests of a frame split over parts (hda_push_begin / hda_push_work / hda_push_step /
 * hda_push_end, and the POSIX threads driver fsw/src/port/posix/parts.c): on a tilted, turned sensor
 * over rough terrain, with registration on, the maps, PSF, poses and results of 2, 3 and 4 parts on
 * real threads equal those of hda_push_frame bit for bit; every part does a share of the cell
 * updates; the rounds refuse what does not fit. The DEM finish split over parts (hda_finish_begin /
 * work / step / end, hda_parts_finish): the filtered DEM, the PSF and its separable form, the rock
 * gain of 2, 3 and 4 threads and of 5 parts in reverse order equal hda_finish_dem's bit for bit. */
#define _POSIX_C_SOURCE 200809L
#include "hda_test.h"
#include "hda/hda.h"
#include "port/posix/parts.h"

#define NC 64
#define NR 48
#define NFRAMES 10

static hda_ctx_t ref, par;
static float rng[NFRAMES][NR * NC];
static uint8_t flg[NR * NC];
static hda_pose_t poses[NFRAMES], priors[NFRAMES];

/* FPA 64 x 48, f = 250 px, about 100 m above rough ground: pixels of about 0.4 m over 0.1 m cells,
 * so footprints span 4-8 DEM rows and cross the 16-row stripes of the parts. */
static hda_config_t cfg_parts(void)
{
    hda_config_t c;
    hda_config_default(&c);
    c.sensor.cols = NC;
    c.sensor.rows = NR;
    c.sensor.f = 250.0;
    c.sensor.cx = 31.3;
    c.sensor.cy = 23.6;
    c.sensor.range_min = 1.0;
    c.sensor.range_max = 1000.0;
    c.grid.x0 = -20.0;
    c.grid.y0 = -20.0;
    c.grid.cell = 0.1;
    c.grid.rows = 400;
    c.grid.cols = 400;
    c.reg.enable = 1;
    c.sr.outlier_min_hits = 3;
    return c;
}

static double terrain(double x, double y)
{
    const double r2 = (x - 1.5) * (x - 1.5) + (y + 2.0) * (y + 2.0);
    return 0.4 * sin(0.7 * x) * cos(0.45 * y) + 0.8 * exp(-r2 / 0.5);
}

/* nadir turned by yaw about L z and tilted by tilt about L x */
static hda_pose_t pose_at(double x, double y, double h, double yaw, double tilt)
{
    hda_pose_t p;
    const hda_quat_t down = {0.0, 1.0, 0.0, 0.0}; /* 180 degrees about x: S z -> L -z */
    const hda_quat_t qy = {cos(0.5 * yaw), 0.0, 0.0, sin(0.5 * yaw)};
    const hda_quat_t qt = {cos(0.5 * tilt), sin(0.5 * tilt), 0.0, 0.0};
    p.q = hda_q_normalize(hda_q_mul(qt, hda_q_mul(qy, down)));
    p.t = hda_v3(x, y, h);
    return p;
}

/* ranges of the terrain by fixed-point iteration along each ray */
static void render(const hda_config_t *c, const hda_pose_t *p, float *out)
{
    const hda_mat3_t R = hda_q_to_m3(p->q);
    uint32_t u, v, it;
    for (v = 0; v < NR; v++) {
        for (u = 0; u < NC; u++) {
            const hda_vec3_t d = hda_m3_apply(&R, hda_sensor_dir(&c->sensor, (double)u, (double)v));
            double r = p->t.z / -d.z;
            for (it = 0; it < 40; it++) {
                r = (terrain(p->t.x + r * d.x, p->t.y + r * d.y) - p->t.z) / d.z;
            }
            out[v * NC + u] = (float)r;
        }
    }
}

static hda_frame_t frame_of(uint32_t n)
{
    hda_frame_t f;
    f.number = n + 1u;
    f.time_s = 0.05 * (double)(n + 1u);
    f.cols = NC;
    f.rows = NR;
    f.range = rng[n];
    f.flags = flg;
    f.prior = priors[n];
    return f;
}

static void make_stream(const hda_config_t *c)
{
    uint32_t n;
    memset(flg, 0, sizeof flg);
    flg[10 * NC + 10] = HDA_PIX_DEAD;
    flg[30 * NC + 50] = HDA_PIX_DEAD;
    for (n = 0; n < NFRAMES; n++) {
        poses[n] = pose_at(0.37 * n, -0.21 * n, 100.0 - 1.5 * n, 0.35 + 0.02 * n, 0.12 - 0.01 * n);
        render(c, &poses[n], rng[n]);
        /* the navigation prior: 4 to 6 cm off in position, 0.2 mrad in attitude */
        priors[n] = pose_at(0.37 * n + 0.04, -0.21 * n - 0.03, 100.0 - 1.5 * n + 0.05, 0.35 + 0.02 * n + 2e-4,
                            0.12 - 0.01 * n);
    }
    rng[4][20 * NC + 33] += 6.0f; /* an outlier, once the map has hits */
    rng[5][7 * NC + 3] = 0.0f;    /* no return */
}

static void assert_same_result(const hda_frame_result_t *a, const hda_frame_result_t *b)
{
    assert_int_equal(a->number, b->number);
    assert_int_equal(a->reg_status, b->reg_status);
    assert_int_equal(a->iterations, b->iterations);
    assert_memory_equal(&a->pose, &b->pose, sizeof a->pose);
    assert_memory_equal(a->cov, b->cov, sizeof a->cov);
    assert_int_equal(a->px_used, b->px_used);
    assert_int_equal(a->px_flagged, b->px_flagged);
    assert_int_equal(a->px_no_return, b->px_no_return);
    assert_int_equal(a->px_off_dem, b->px_off_dem);
    assert_int_equal(a->px_outlier, b->px_outlier);
    assert_int_equal(a->px_coarse, b->px_coarse);
    assert_int_equal(a->cells_hit, b->cells_hit);
}

static void assert_same_map(const hda_ctx_t *a, const hda_ctx_t *b, size_t n)
{
    assert_memory_equal(a->sr.w, b->sr.w, n * sizeof a->sr.w[0]);
    assert_memory_equal(a->sr.wz, b->sr.wz, n * sizeof a->sr.wz[0]);
    assert_memory_equal(a->sr.wzz, b->sr.wzz, n * sizeof a->sr.wzz[0]);
    assert_memory_equal(a->sr.hits, b->sr.hits, n * sizeof a->sr.hits[0]);
    assert_memory_equal(a->sr.psf_acc, b->sr.psf_acc, sizeof a->sr.psf_acc);
}

static void test_threads_equal_one_part(void **state)
{
    const hda_config_t c = cfg_parts();
    const size_t ncell = (size_t)c.grid.rows * c.grid.cols;
    hda_frame_result_t r1[NFRAMES];
    uint32_t n, np, registered = 0u;
    (void)state;
    make_stream(&c);
    assert_int_equal(hda_init(&ref, &c), HDA_OK);
    for (n = 0; n < NFRAMES; n++) {
        const hda_frame_t f = frame_of(n);
        assert_int_equal(hda_push_frame(&ref, &f, &r1[n]), HDA_OK);
        assert_true(r1[n].px_used > NC * NR / 2);
        if (r1[n].reg_status == HDA_REG_CONVERGED && r1[n].iterations > 1u) {
            registered++;
        }
    }
    assert_true(registered >= 3u); /* the Gauss-Newton rounds were split too */
    assert_int_equal(r1[4].px_outlier, 1);
    assert_int_equal(r1[5].px_no_return, 1);
    assert_int_equal(hda_finish_dem(&ref), HDA_OK);
    for (np = 2; np <= 4; np++) {
        hda_parts_pool_t pool;
        assert_int_equal(hda_init(&par, &c), HDA_OK);
        assert_int_equal(hda_parts_start(&pool, &par, np), HDA_OK);
        for (n = 0; n < NFRAMES; n++) {
            const hda_frame_t f = frame_of(n);
            hda_frame_result_t r;
            uint32_t p;
            assert_int_equal(hda_parts_push(&pool, &f, &r), HDA_OK);
            assert_same_result(&r, &r1[n]);
            for (p = 0; p < np; p++) {
                assert_true(par.sr.fr.cells[p] > 0u); /* every part updated cells of its stripes */
            }
        }
        hda_parts_stop(&pool);
        assert_same_map(&ref, &par, ncell);
        assert_int_equal(hda_finish_dem(&par), HDA_OK);
        assert_memory_equal(hda_dem(&ref), hda_dem(&par), ncell * sizeof(float));
        {
            uint32_t h1 = 0u, h2 = 0u;
            const float *p1 = hda_psf(&ref, &h1), *p2 = hda_psf(&par, &h2);
            assert_non_null(p1);
            assert_non_null(p2);
            assert_int_equal(h1, h2);
            assert_memory_equal(p1, p2, sizeof ref.sr.psf);
        }
    }
}

/* The rounds by hand in one thread, parts in reverse order: the same map (no part depends on another
 * part's share of a round). */
static void test_stages_any_order(void **state)
{
    const hda_config_t c = cfg_parts();
    const size_t ncell = (size_t)c.grid.rows * c.grid.cols;
    const uint32_t np = 5u;
    uint32_t n;
    (void)state;
    make_stream(&c);
    assert_int_equal(hda_init(&ref, &c), HDA_OK);
    assert_int_equal(hda_init(&par, &c), HDA_OK);
    for (n = 0; n < NFRAMES; n++) {
        const hda_frame_t f = frame_of(n);
        hda_frame_result_t r1, r;
        uint32_t round, p;
        int st = HDA_PUSH_MORE;
        assert_int_equal(hda_push_frame(&ref, &f, &r1), HDA_OK);
        assert_int_equal(hda_push_begin(&par, &f, np, &r), HDA_OK);
        assert_int_equal(par.state, HDA_STATE_FRAME);
        assert_int_equal(hda_finish_dem(&par), HDA_ERR_STATE);
        assert_int_equal(hda_push_frame(&par, &f, &r), HDA_ERR_STATE);
        for (round = 0; round < (uint32_t)HDA_PUSH_MAX_STEPS && st == HDA_PUSH_MORE; round++) {
            if (round == 0u) {
                assert_int_equal(hda_push_end(&par, &r), HDA_ERR_STATE); /* rounds are still to run */
            }
            for (p = np; p-- > 0u;) {
                assert_int_equal(hda_push_work(&par, p, np), HDA_OK);
            }
            st = hda_push_step(&par);
        }
        assert_int_equal(st, HDA_OK);
        assert_int_equal(hda_push_end(&par, &r), HDA_OK);
        assert_same_result(&r, &r1);
    }
    assert_same_map(&ref, &par, ncell);
}

static void test_staged_calls_refuse_misuse(void **state)
{
    const hda_config_t c = cfg_parts();
    hda_frame_result_t r;
    hda_frame_t f;
    (void)state;
    make_stream(&c);
    assert_int_equal(hda_init(&par, &c), HDA_OK);
    f = frame_of(0);
    /* outside a frame */
    assert_int_equal(hda_push_work(&par, 0u, 1u), HDA_ERR_STATE);
    assert_int_equal(hda_push_step(&par), HDA_ERR_STATE);
    assert_int_equal(hda_push_end(&par, &r), HDA_ERR_STATE);
    assert_int_equal(hda_push_work(NULL, 0u, 1u), HDA_ERR_NULL);
    assert_int_equal(hda_push_step(NULL), HDA_ERR_NULL);
    /* part counts */
    assert_int_equal(hda_push_begin(&par, &f, 0u, &r), HDA_ERR_PART);
    assert_int_equal(hda_push_begin(&par, &f, (uint32_t)HDA_MAX_PARTS + 1u, &r), HDA_ERR_PART);
    assert_int_equal(par.state, HDA_STATE_EMPTY);
    assert_int_equal(hda_push_begin(&par, &f, 3u, &r), HDA_OK);
    assert_int_equal(hda_push_work(&par, 3u, 3u), HDA_ERR_PART); /* part beyond the count */
    assert_int_equal(hda_push_work(&par, 0u, 2u), HDA_ERR_PART); /* another count than begin's */
    assert_int_equal(hda_push_begin(&par, &f, 3u, &r), HDA_ERR_STATE); /* a frame is open */
    /* the first frame (the anchor): the pixel pass, the cell updates, the first template's block and
     * box passes; hda_push_end is refused until the last round */
    {
        uint32_t round;
        int st = HDA_PUSH_MORE;
        for (round = 0u; round < (uint32_t)HDA_PUSH_MAX_STEPS && st == HDA_PUSH_MORE; round++) {
            assert_int_equal(hda_push_end(&par, &r), HDA_ERR_STATE);
            assert_int_equal(hda_push_work(&par, 0u, 3u), HDA_OK);
            assert_int_equal(hda_push_work(&par, 1u, 3u), HDA_OK);
            assert_int_equal(hda_push_work(&par, 2u, 3u), HDA_OK);
            st = hda_push_step(&par);
        }
        assert_int_equal(st, HDA_OK);
        assert_true(round >= 4u); /* pixels, cells, blocks, box (and the pyramid levels) */
        assert_true(par.reg.ready); /* the template is complete: the next frame registers */
        assert_int_equal(hda_push_step(&par), HDA_OK); /* nothing more */
    }
    assert_int_equal(hda_push_end(&par, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_push_end(&par, &r), HDA_OK);
    assert_int_equal(par.state, HDA_STATE_ACCUM);
    assert_true(r.px_used > 0u);
    /* an out-of-order frame is refused by begin, nothing opened */
    assert_int_equal(hda_push_begin(&par, &f, 2u, &r), HDA_ERR_FRAME_ORDER);
    assert_int_equal(par.state, HDA_STATE_ACCUM);
    /* the threads driver */
    {
        hda_parts_pool_t pool;
        assert_int_equal(hda_parts_start(&pool, &par, 0u), HDA_ERR_PART);
        assert_int_equal(hda_parts_start(&pool, NULL, 2u), HDA_ERR_NULL);
        assert_int_equal(hda_parts_start(&pool, &par, 2u), HDA_OK);
        assert_int_equal(hda_parts_push(&pool, &f, &r), HDA_ERR_FRAME_ORDER); /* the workers stay parked */
        f = frame_of(1);
        assert_int_equal(hda_parts_push(&pool, &f, &r), HDA_OK);
        assert_int_equal(r.reg_status, HDA_REG_CONVERGED);
        hda_parts_stop(&pool);
    }
}

/* Everything hda_finish_dem produces: the DEMs, confidence, PSF, its separable form, rock gain, the
 * map's measured quality. */
static void assert_same_finish(const hda_ctx_t *a, const hda_ctx_t *b, size_t n)
{
    assert_int_equal(a->state, b->state);
    assert_memory_equal(a->sr.dem_raw, b->sr.dem_raw, n * sizeof a->sr.dem_raw[0]);
    assert_memory_equal(a->sr.dem, b->sr.dem, n * sizeof a->sr.dem[0]);
    assert_memory_equal(a->sr.hits, b->sr.hits, n * sizeof a->sr.hits[0]);
    assert_memory_equal(a->sr.psf, b->sr.psf, sizeof a->sr.psf);
    assert_int_equal(a->sr.psf_half, b->sr.psf_half);
    assert_int_equal(a->sr.psf_rank, b->sr.psf_rank);
    assert_int_equal(a->sr.psf_coarse, b->sr.psf_coarse);
    assert_memory_equal(a->sr.psf_u, b->sr.psf_u, sizeof a->sr.psf_u);
    assert_memory_equal(a->sr.psf_v, b->sr.psf_v, sizeof a->sr.psf_v);
    assert_memory_equal(a->sr.psf_s, b->sr.psf_s, sizeof a->sr.psf_s);
    assert_memory_equal(&a->sr.psf_tail, &b->sr.psf_tail, sizeof a->sr.psf_tail);
    assert_memory_equal(&a->sr.rock_gain, &b->sr.rock_gain, sizeof a->sr.rock_gain);
    assert_memory_equal(&a->mapm, &b->mapm, sizeof a->mapm); /* the map quality measured at the end */
}

/* The stream pushed on one core into c (fresh), ready to finish. */
static void accumulate(hda_ctx_t *c, const hda_config_t *cfg)
{
    uint32_t n;
    assert_int_equal(hda_init(c, cfg), HDA_OK);
    for (n = 0; n < NFRAMES; n++) {
        const hda_frame_t f = frame_of(n);
        hda_frame_result_t r;
        assert_int_equal(hda_push_frame(c, &f, &r), HDA_OK);
    }
    assert_int_equal(c->state, HDA_STATE_ACCUM);
}

/* Cells where the filtered DEM differs from the back-projected one (the filter ran). */
static size_t filtered_cells(const hda_ctx_t *c, size_t n)
{
    size_t k, m = 0u;
    for (k = 0; k < n; k++) {
        m += (isfinite(c->sr.dem[k]) && c->sr.dem[k] != c->sr.dem_raw[k]) ? 1u : 0u;
    }
    return m;
}

/* The finish on 2, 3 and 4 threads and 5 parts by hand (reverse order) equals hda_finish_dem. */
static void finish_equal_one_core(const hda_config_t *c)
{
    const size_t ncell = (size_t)c->grid.rows * c->grid.cols;
    uint32_t np;
    accumulate(&ref, c);
    assert_int_equal(hda_finish_dem(&ref), HDA_OK);
    assert_int_equal(ref.state, HDA_STATE_FINISHED);
    assert_true(ref.sr.psf_half >= 2u);
    assert_true(filtered_cells(&ref, ncell) > ncell / 3u); /* the inverse filter ran */
    for (np = 2; np <= 4; np++) {
        hda_parts_pool_t pool;
        accumulate(&par, c);
        assert_int_equal(hda_parts_start(&pool, &par, np), HDA_OK);
        assert_int_equal(hda_parts_finish(&pool), HDA_OK);
        hda_parts_stop(&pool);
        assert_same_finish(&ref, &par, ncell);
    }
    {
        /* 5 parts in one thread, the parts of each round in reverse order */
        const uint32_t n5 = 5u;
        uint32_t round, p;
        int st = HDA_PUSH_MORE;
        accumulate(&par, c);
        assert_int_equal(hda_finish_begin(&par, n5), HDA_OK);
        assert_int_equal(par.state, HDA_STATE_FINISHING);
        for (round = 0; round < (uint32_t)HDA_FINISH_MAX_STEPS && st == HDA_PUSH_MORE; round++) {
            if (round == 0u) {
                assert_int_equal(hda_finish_end(&par), HDA_ERR_STATE); /* rounds are still to run */
            }
            for (p = n5; p-- > 0u;) {
                assert_int_equal(hda_finish_work(&par, p, n5), HDA_OK);
            }
            st = hda_finish_step(&par);
        }
        assert_int_equal(st, HDA_OK);
        assert_true(round > 8u); /* the mean, the mask, the convolutions' passes, the iterations */
        assert_int_equal(hda_finish_end(&par), HDA_OK);
        assert_same_finish(&ref, &par, ncell);
    }
}

/* The coarse convolution path: 5 cm cells, a PSF of half-width 9 whose transfer tail is below
 * HDA_PSF_COARSE_TAIL. */
static void test_finish_threads_equal_one_core(void **state)
{
    hda_config_t c = cfg_parts();
    (void)state;
    c.grid.cell = 0.05;
    c.grid.x0 = -10.0;
    c.grid.y0 = -10.0;
    make_stream(&c);
    finish_equal_one_core(&c);
    assert_int_equal(ref.sr.psf_coarse, 1u);
    assert_true(ref.sr.psf_half >= 8u);
}

/* The exact convolution path: 10 cm cells, a PSF of half-width 4 with 4 separable terms whose
 * transfer tail is above HDA_PSF_COARSE_TAIL. */
static void test_finish_exact_path_equal_one_core(void **state)
{
    const hda_config_t c = cfg_parts();
    (void)state;
    make_stream(&c);
    finish_equal_one_core(&c);
    assert_int_equal(ref.sr.psf_coarse, 0u);
    assert_true(ref.sr.psf_rank >= 2u);
}

static void test_finish_calls_refuse_misuse(void **state)
{
    const hda_config_t c = cfg_parts();
    hda_frame_result_t r;
    hda_frame_t f;
    (void)state;
    make_stream(&c);
    assert_int_equal(hda_init(&par, &c), HDA_OK);
    /* no frame yet: nothing to finish */
    assert_int_equal(hda_finish_begin(&par, 2u), HDA_ERR_STATE);
    assert_int_equal(hda_finish_begin(NULL, 2u), HDA_ERR_NULL);
    assert_int_equal(hda_finish_work(&par, 0u, 1u), HDA_ERR_STATE);
    assert_int_equal(hda_finish_step(&par), HDA_ERR_STATE);
    assert_int_equal(hda_finish_end(&par), HDA_ERR_STATE);
    assert_int_equal(hda_finish_work(NULL, 0u, 1u), HDA_ERR_NULL);
    assert_int_equal(hda_finish_step(NULL), HDA_ERR_NULL);
    assert_int_equal(hda_finish_end(NULL), HDA_ERR_NULL);
    f = frame_of(0);
    assert_int_equal(hda_push_frame(&par, &f, &r), HDA_OK);
    /* part counts */
    assert_int_equal(hda_finish_begin(&par, 0u), HDA_ERR_PART);
    assert_int_equal(hda_finish_begin(&par, (uint32_t)HDA_MAX_PARTS + 1u), HDA_ERR_PART);
    assert_int_equal(par.state, HDA_STATE_ACCUM);
    assert_int_equal(hda_finish_begin(&par, 3u), HDA_OK);
    assert_int_equal(hda_finish_work(&par, 3u, 3u), HDA_ERR_PART); /* part beyond the count */
    assert_int_equal(hda_finish_work(&par, 0u, 2u), HDA_ERR_PART); /* another count than begin's */
    assert_int_equal(hda_finish_begin(&par, 3u), HDA_ERR_STATE);   /* the rounds are open */
    assert_int_equal(hda_finish_dem(&par), HDA_ERR_STATE);
    f = frame_of(1);
    assert_int_equal(hda_push_frame(&par, &f, &r), HDA_ERR_STATE); /* no frame during the finish */
    {
        uint32_t round;
        int st = HDA_PUSH_MORE;
        for (round = 0u; round < (uint32_t)HDA_FINISH_MAX_STEPS && st == HDA_PUSH_MORE; round++) {
            assert_int_equal(hda_finish_end(&par), HDA_ERR_STATE);
            assert_int_equal(hda_finish_work(&par, 0u, 3u), HDA_OK);
            assert_int_equal(hda_finish_work(&par, 1u, 3u), HDA_OK);
            assert_int_equal(hda_finish_work(&par, 2u, 3u), HDA_OK);
            st = hda_finish_step(&par);
        }
        assert_int_equal(st, HDA_OK);
        assert_int_equal(hda_finish_step(&par), HDA_OK); /* nothing more */
    }
    assert_int_equal(hda_finish_end(&par), HDA_OK);
    assert_int_equal(par.state, HDA_STATE_FINISHED);
    assert_int_equal(hda_finish_begin(&par, 1u), HDA_ERR_STATE); /* finished once */
    /* a map without data: HDA_ERR_DEM_EMPTY from the rounds as from hda_finish_dem, and the context
     * stays open to frames */
    {
        hda_parts_pool_t pool;
        uint8_t dead[NR * NC];
        memset(dead, HDA_PIX_DEAD, sizeof dead);
        assert_int_equal(hda_init(&par, &c), HDA_OK);
        f = frame_of(0);
        f.flags = dead;
        (void)hda_push_frame(&par, &f, &r);
        assert_int_equal(par.state, HDA_STATE_ACCUM);
        assert_int_equal(hda_parts_start(&pool, &par, 2u), HDA_OK);
        assert_int_equal(hda_parts_finish(&pool), HDA_ERR_DEM_EMPTY);
        assert_int_equal(par.state, HDA_STATE_ACCUM);
        assert_int_equal(hda_finish_dem(&par), HDA_ERR_DEM_EMPTY);
        f = frame_of(1);
        assert_int_equal(hda_parts_push(&pool, &f, &r), HDA_OK); /* the same pool takes frames again */
        assert_int_equal(hda_parts_finish(&pool), HDA_OK);
        assert_int_equal(par.state, HDA_STATE_FINISHED);
        assert_int_equal(hda_parts_finish(&pool), HDA_ERR_STATE);
        hda_parts_stop(&pool);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threads_equal_one_part),
        cmocka_unit_test(test_stages_any_order),
        cmocka_unit_test(test_staged_calls_refuse_misuse),
        cmocka_unit_test(test_finish_threads_equal_one_core),
        cmocka_unit_test(test_finish_exact_path_equal_one_core),
        cmocka_unit_test(test_finish_calls_refuse_misuse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
