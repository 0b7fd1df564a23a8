/* Unit tests of the requirement-derived operating point: the pure policy (fsw/src/haa/oppoint.c) on
 * analytic noise, PSF and step-response cases, and the map-quality measurement (fsw/src/sr/quality.c)
 * on an analytic separable PSF and exactly known hit moments. Expected values are computed here from
 * the closed forms of docs/algorithms.md ("Operating point from a detection requirement"). */
#include "hda_test.h"
#include "hda/hda.h"
#include "sr/quality.h"

static hda_haa_mapq_t q;
static hda_map_quality_t mq;
static hda_sr_t sr;

/* z of the standard normal at 0.999 (tables: 3.090232306167813) */
#define Z999 3.090232306167813

static double phi(double x) { return 0.5 * erfc(-x / sqrt(2.0)); }

/* height H of a paraboloid cap (height / diameter ratio) whose feature height above its own footprint plane
 * is h: H - H R^2 / (2 r^2) = h, R = H / (2 ratio); by bisection (the cubic is increasing on [h, 2h]) */
static double ref_height(double h, double ratio, double r)
{
    double lo = h, hi = 2.0 * h;
    int it;
    for (it = 0; it < 200; it++) {
        double m = 0.5 * (lo + hi), R = m / (2.0 * ratio);
        if (m - m * R * R / (2.0 * r * r) < h) lo = m; else hi = m;
    }
    return 0.5 * (lo + hi);
}

/* sum of dj^2 (cells) over the disc (di^2 + dj^2) s^2 <= r^2, by brute force */
static double brute_sxx(double r, double s)
{
    double acc = 0.0;
    int di, dj;
    for (di = -100; di <= 100; di++) {
        for (dj = -100; dj <= 100; dj++) {
            if ((di * di + dj * dj) * s * s <= r * r + 1e-9) {
                acc += dj * dj;
            }
        }
    }
    return acc;
}

/* one noise population: every cell's raw standard error sigma_raw (bin centre) */
static double one_population(uint32_t bin, double bin_m, double gain, double noise_gain, double peak)
{
    uint32_t k;
    memset(&q, 0, sizeof q);
    q.ref_gain = gain;
    q.noise_gain = noise_gain;
    q.psf_peak = peak;
    q.noise_bin_m = bin_m;
    q.noise_hist[bin] = 1000u;
    q.noise_ms_m2 = ((bin + 0.5) * bin_m) * ((bin + 0.5) * bin_m);
    for (k = 0; k < HDA_HAA_EDGE_N; k++) {
        q.edge[k] = 1.0;
    }
    return (bin + 0.5) * bin_m;
}

static void test_single_noise_population(void **state)
{
    hda_haa_oppoint_t op;
    const double H = 0.30, ratio = 0.65, r = 1.5, s = 0.07, slope = 10.0 * M_PI / 180.0;
    double sraw = one_population(100u, 1e-4, 0.5, 4.0, 0.01), sig = sraw * 2.0;
    double Hr = ref_height(H, ratio, r), R = 0.5 * Hr / ratio, lift = 0.5 * Hr * R * R / (r * r);
    double mu = 0.5 * Hr - lift;
    double sa;
    (void)state;
    assert_int_equal(hda_haa_oppoint(&q, H, ratio, 0.999, r, s, slope, &op), HDA_OK);
    assert_int_equal(op.met, 1u);
    assert_near(op.ref_peak_m, mu, 1e-12);
    assert_near(op.sigma_dem_m, sig, 1e-12);
    assert_near(op.h_tol_m, mu - Z999 * sig, 1e-9);
    assert_near(op.p_detect, 0.999, 1e-9);
    assert_near(phi((mu - op.h_tol_m) / sig), 0.999, 1e-9);
    assert_near(op.margin_m, 0.0, 0.0); /* ideal edge: flagged from its first cell */
    /* slope: sigma_a = sqrt(sraw^2 / peak / (s^2 sum dj^2)) cos^2(tol) */
    sa = sqrt(sraw * sraw / 0.01 / (s * s * brute_sxx(r, s))) * cos(slope) * cos(slope);
    assert_near(op.sigma_slope_rad, sa, 1e-12);
    assert_near(op.slope_tol_rad, slope - Z999 * sa, 1e-12);
    /* a lower requirement gives a higher tolerance: 0.99 -> z = 2.326347874 */
    assert_int_equal(hda_haa_oppoint(&q, H, ratio, 0.99, r, s, slope, &op), HDA_OK);
    assert_near(op.h_tol_m, mu - 2.326347874040841 * sig, 1e-9);
}

static void test_two_noise_populations(void **state)
{
    hda_haa_oppoint_t op;
    const double H = 0.30, r = 1.5, s = 0.07;
    double s1, s2, mu, p;
    (void)state;
    one_population(50u, 1e-4, 0.8, 1.0, 0.02);
    q.noise_hist[300] = 1000u; /* half the cells 6x noisier */
    s1 = 50.5e-4;
    s2 = 300.5e-4;
    q.noise_ms_m2 = 0.5 * (s1 * s1 + s2 * s2);
    assert_int_equal(hda_haa_oppoint(&q, H, 0.5, 0.999, r, s, 0.17, &op), HDA_OK);
    {
        double Hr = ref_height(H, 0.5, r), R = 0.5 * Hr / 0.5;
        mu = 0.8 * Hr - 0.5 * Hr * R * R / (r * r);
        assert_near(Hr - 0.5 * Hr * R * R / (r * r), H, 1e-12); /* its feature height is the tolerance */
        assert_near(hda_haa_ref_height(H, 0.5, r), Hr, 1e-12);
    }
    p = 0.5 * phi((mu - op.h_tol_m) / s1) + 0.5 * phi((mu - op.h_tol_m) / s2);
    assert_near(p, 0.999, 1e-9);
    /* between what either population alone would need (at 0.999 and at 0.998 for the noisy half) */
    assert_true(op.h_tol_m < mu - Z999 * s1);
    assert_true(op.h_tol_m > mu - Z999 * s2);
    assert_near(phi((mu - op.h_tol_m) / s2), 0.998, 1e-8);
    assert_near(op.sigma_dem_m, sqrt(q.noise_ms_m2), 1e-12);
}

static void test_gaussian_edge_margin(void **state)
{
    hda_haa_oppoint_t op;
    const double H = 0.30, se = 3.0, s = 0.03, r = 1.5;
    double sig, x_expect, h;
    uint32_t k;
    (void)state;
    one_population(20u, 1e-4, 0.95, 1.0, 0.05);
    sig = 20.5e-4;
    /* step blurred by a Gaussian line spread of se cells: the k-th object cell is k + 1/2 from the edge */
    for (k = 0; k < HDA_HAA_EDGE_N; k++) {
        q.edge[k] = phi((k + 0.5) / se);
    }
    assert_int_equal(hda_haa_oppoint(&q, H, 0.65, 0.999, r, s, 0.17, &op), HDA_OK);
    h = op.h_tol_m;
    /* H E(x) - z sigma = h  =>  x = se Phi^-1((h + z sigma) / H) - 1/2; Phi^-1 by bisection here */
    {
        double lo = -10.0, hi = 10.0, t = (h + Z999 * sig) / H;
        int it;
        for (it = 0; it < 200; it++) {
            double m = 0.5 * (lo + hi);
            if (phi(m) < t) lo = m; else hi = m;
        }
        x_expect = se * 0.5 * (lo + hi) - 0.5;
    }
    assert_true(x_expect > 1.0); /* the case really needs a margin */
    /* linear interpolation between cell samples of E: the root moves by at most t (1 - t) / 2 |E''/E'| <=
     * |E''/E'| / 8 = (z_e / se) / 8 cells, z_e = (x + 1/2) / se at the crossing; 0.01 cell of slack */
    assert_near(op.margin_m / s, x_expect, (x_expect + 0.5) / (se * se) / 8.0 + 0.01);
    assert_int_equal(op.met, 1u);
}

static void test_unreachable_requirement(void **state)
{
    hda_haa_oppoint_t op;
    (void)state;
    one_population(10u, 1e-4, 0.5, 1.0, 0.01);
    q.noise_hist[HDA_HAA_NOISE_BINS - 1] = 20u; /* 2 % of the cells beyond the histogram: P <= 0.98 + ... */
    assert_int_equal(hda_haa_oppoint(&q, 0.30, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_OK);
    assert_int_equal(op.met, 0u);
    assert_near(op.h_tol_m, HDA_HAA_H_TOL_FLOOR_M, 0.0);
    assert_true(op.p_detect < 0.999);
    /* a rock the map cannot lift above the floor: not met either */
    one_population(10u, 1e-4, 0.01, 1.0, 0.01);
    assert_int_equal(hda_haa_oppoint(&q, 0.30, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_OK);
    assert_int_equal(op.met, 0u);
    assert_true(op.p_detect < 0.5);
}

static void test_oppoint_rejects_bad_inputs(void **state)
{
    hda_haa_oppoint_t op;
    (void)state;
    one_population(10u, 1e-4, 0.5, 1.0, 0.01);
    assert_int_equal(hda_haa_oppoint(NULL, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_NULL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, NULL), HDA_ERR_NULL);
    assert_true(isnan(hda_haa_ref_height(0.3, 0.0, 1.5)));
    assert_true(isnan(hda_haa_ref_height(-0.3, 0.5, 1.5)));
    assert_true(isnan(hda_haa_ref_height(3.0, 0.5, 0.5))); /* a rock wider than its footprint */
    assert_int_equal(hda_haa_oppoint(&q, NAN, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, -0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.0, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 1.0, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.4, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.0, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 1.6, &op), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.0, 0.17, &op), HDA_ERR_CELL_SIZE);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 0.01, 0.07, 0.17, &op), HDA_ERR_HAA_RADIUS);
    q.ref_gain = 0.0;
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_QUALITY);
    one_population(10u, 1e-4, 0.5, NAN, 0.01);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_QUALITY);
    one_population(10u, 1e-4, 0.5, 1.0, 1.5);
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_QUALITY);
    one_population(10u, 1e-4, 0.5, 1.0, 0.01);
    q.edge[3] = NAN;
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_QUALITY);
    one_population(10u, 1e-4, 0.5, 1.0, 0.01);
    q.noise_hist[10] = 0u; /* no cell */
    assert_int_equal(hda_haa_oppoint(&q, 0.3, 0.65, 0.999, 1.5, 0.07, 0.17, &op), HDA_ERR_HAA_QUALITY);
}

/* A finished map built by hand: 3 x 3 box PSF (rank 1, exact path), no filter (dem = dem_raw), flat
 * terrain, every cell 16 hits whose weighted spread is 0.04^2 m^2: sigma_raw = 0.01 m. */
static void box_map(hda_grid_t *g)
{
    const int H = HDA_PSF_MAX_HALF, side = HDA_PSF_MAX_SIDE;
    size_t k, n;
    int di, dj;
    assert_int_equal(hda_grid_init(g, 0.0, 0.0, 0.05, 64, 64), HDA_OK);
    memset(&sr, 0, sizeof sr);
    sr.psf_half = 1u;
    sr.psf_rank = 1u;
    sr.psf_s[0] = 1.0f;
    for (di = 0; di < 3; di++) {
        sr.psf_u[0][di] = 1.0f / 3.0f;
        sr.psf_v[0][di] = 1.0f / 3.0f;
    }
    for (di = -1; di <= 1; di++) {
        for (dj = -1; dj <= 1; dj++) {
            sr.psf[(di + H) * side + (dj + H)] = 1.0f / 9.0f;
        }
    }
    sr.psf_coarse = 0u;
    n = (size_t)g->rows * g->cols;
    for (k = 0; k < n; k++) {
        /* W = 2, mean 1.0, E[z^2] = 1 + 0.0016 */
        sr.w[k] = 2.0f;
        sr.wz[k] = 2.0f;
        sr.wzz[k] = (float)(2.0 * (1.0 + 0.0016));
        sr.hits[k] = 16u;
        sr.dem_raw[k] = 1.0f;
        sr.dem[k] = 1.0f;
    }
}

static void test_quality_of_box_psf_map(void **state)
{
    hda_grid_t g;
    hda_sr_cfg_t cfg;
    const double D = 0.40, R = 0.2;
    double expect = 0.0, mean_se;
    uint32_t b, peak_bin = 0u, peak_n = 0u, k;
    int di, dj;
    (void)state;
    box_map(&g);
    memset(&cfg, 0, sizeof cfg);
    cfg.filter_iters = 6u;
    cfg.filter_gain = 1.0;
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, D, 2u, &mq, &q), HDA_OK);
    /* not filtered (dem == dem_raw): noise gain 1, the response is the PSF itself */
    assert_near(q.noise_gain, 1.0, 0.0);
    assert_near(q.psf_peak, 1.0 / 9.0, 1e-6);
    /* reference cap at the centre: the mean of the cap over the 3 x 3 cells (centre cell 1) */
    for (di = -1; di <= 1; di++) {
        for (dj = -1; dj <= 1; dj++) {
            double u = ((di * di + dj * dj) * 0.05 * 0.05) / (R * R);
            expect += (di == 0 && dj == 0) ? 1.0 : ((u < 1.0) ? 1.0 - u : 0.0);
        }
    }
    assert_near(q.ref_gain, expect / 9.0, 1e-6);
    /* step response of the 3-cell box: first object cell keeps 2/3, the next ones all */
    assert_near(q.edge[0], 2.0 / 3.0, 1e-6);
    assert_near(q.edge[1], 1.0, 1e-6);
    assert_near(q.edge[HDA_HAA_EDGE_N - 1], 1.0, 1e-6);
    /* every cell: sqrt(0.0016 / 16) = 0.01 m (flat: no gradient term) */
    for (b = 0; b < HDA_HAA_NOISE_BINS; b++) {
        if (q.noise_hist[b] > peak_n) {
            peak_n = q.noise_hist[b];
            peak_bin = b;
        }
    }
    assert_int_equal(peak_n, 64u * 64u);
    mean_se = (peak_bin + 0.5) * q.noise_bin_m;
    assert_near(mean_se, 0.01, q.noise_bin_m);
    assert_near(sqrt(q.noise_ms_m2), 0.01, 1e-5);
    /* fewer hits than c_req: counted in the open last bin */
    for (k = 0; k < 10u; k++) {
        sr.hits[k] = 1u;
    }
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, D, 2u, &mq, &q), HDA_OK);
    assert_int_equal(q.noise_hist[HDA_HAA_NOISE_BINS - 1], 10u);
}

static void test_quality_filtered_map_noise_gain(void **state)
{
    hda_grid_t g;
    hda_sr_cfg_t cfg;
    (void)state;
    box_map(&g);
    sr.dem[100] = 1.01f; /* the filter changed the map */
    memset(&cfg, 0, sizeof cfg);
    cfg.filter_iters = 1u;
    cfg.filter_gain = 1.0;
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.4, 2u, &mq, &q), HDA_OK);
    /* one Van Cittert step from z0 = delta: G = 2 delta - H; K = H G = 2H - H^2.
     * <G, H G> / H(0) = (4 <d,H> - 4 <H,H> + <H, H^2>) / H(0) in 1-D factors:
     * in 1-D factors <H, H*H> = (sum_i h_i (h*h)_i)^2 with h = box 1/3:
     * h*h = (1,2,3,2,1)/9, sum_i h_i (h*h)_i = (2+3+2)/27 = 7/27 -> 49/729. */
    assert_near(q.noise_gain, (4.0 / 9.0 - 4.0 / 9.0 + 49.0 / 729.0) * 9.0, 1e-5);
}

static void test_quality_rejects_map_without_psf(void **state)
{
    hda_grid_t g;
    hda_sr_cfg_t cfg;
    size_t k;
    (void)state;
    box_map(&g);
    memset(&cfg, 0, sizeof cfg);
    assert_int_equal(hda_sr_quality(NULL, &g, &cfg, 0.4, 2u, &mq, &q), HDA_ERR_NULL);
    assert_int_equal(hda_sr_quality(&sr, NULL, &cfg, 0.4, 2u, &mq, &q), HDA_ERR_NULL);
    assert_int_equal(hda_sr_quality(&sr, &g, NULL, 0.4, 2u, &mq, &q), HDA_ERR_NULL);
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.4, 2u, &mq, NULL), HDA_ERR_NULL);
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, NAN, 2u, &mq, &q), HDA_ERR_HAA_TOL);
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.0, 2u, &mq, &q), HDA_ERR_HAA_TOL);
    for (k = 0; k < 64u * 64u; k++) {
        sr.w[k] = 0.0f; /* no accumulated hit: e.g. a DEM loaded with hda_load_dem */
    }
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.4, 2u, &mq, &q), HDA_ERR_HAA_QUALITY);
    box_map(&g);
    sr.psf_half = 0u;
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.4, 2u, &mq, &q), HDA_ERR_HAA_QUALITY);
}

/* The noise histogram of the cells with at least max(c_req, 2) hits, written out cell by cell from the
 * definition (docs/algorithms.md): the reference for the hit-class histograms measured once per map. */
static void direct_histogram(const hda_grid_t *g, uint32_t c_req, uint32_t *hist, double *ms)
{
    const uint32_t min_hits = (c_req > 2u) ? c_req : 2u, last = HDA_HAA_NOISE_BINS - 1u;
    double sum2 = 0.0, cnt = 0.0;
    size_t k, n = (size_t)g->rows * g->cols;
    memset(hist, 0, HDA_HAA_NOISE_BINS * sizeof hist[0]);
    for (k = 0; k < n; k++) {
        double w = sr.w[k], var, x;
        if (sr.hits[k] == 0u || !(w > 0.0)) {
            continue;
        }
        if (sr.hits[k] < min_hits) {
            hist[last]++;
            continue;
        }
        var = ((double)sr.wzz[k] * w - (double)sr.wz[k] * (double)sr.wz[k]) / (w * w * sr.hits[k]);
        var = (var > 0.0) ? var : 0.0;
        x = sqrt(var) / HDA_HAA_NOISE_BIN_M;
        hist[(x < (double)last) ? (uint32_t)x : last]++;
        sum2 += var;
        cnt += 1.0;
    }
    *ms = (cnt > 0.0) ? sum2 / cnt : 0.0;
}

static void test_quality_hit_classes_match_direct_histogram(void **state)
{
    static uint32_t expect[HDA_HAA_NOISE_BINS];
    /* both sides of the classes' end (min_hits HDA_HAA_NOISE_HCLASSES + 1 is the last served by them), the
     * pass over the map beyond it, and c_req 0 and 1 (min_hits 2) */
    const uint32_t creqs[] = {0u, 1u, 2u, 5u, HDA_HAA_NOISE_HCLASSES, HDA_HAA_NOISE_HCLASSES + 1u,
                              HDA_HAA_NOISE_HCLASSES + 2u, 30u, 41u};
    hda_grid_t g;
    hda_sr_cfg_t cfg;
    size_t k, c;
    (void)state;
    box_map(&g);
    for (k = 0; k < 64u * 64u; k++) {
        const double s2 = 1.0e-4 * (double)(1u + k % 7u); /* spread of the hits, m^2 */
        sr.hits[k] = (uint16_t)(1u + k % 40u);              /* 1 .. 40 hits */
        sr.wzz[k] = (float)(2.0 * (1.0 + s2));
        if (k % 97u == 0u) {
            sr.w[k] = 0.0f; /* no weight: no data */
        }
    }
    memset(&cfg, 0, sizeof cfg);
    assert_int_equal(hda_sr_quality_measure(&sr, &g, &cfg, &mq), HDA_OK);
    assert_int_equal(mq.valid, 1u);
    assert_int_equal(mq.stride, 1u); /* 4096 cells: all of them */
    for (c = 0; c < sizeof creqs / sizeof creqs[0]; c++) {
        double ms;
        uint32_t b;
        direct_histogram(&g, creqs[c], expect, &ms);
        assert_int_equal(hda_sr_quality_derive(&sr, &g, &mq, 0.4, creqs[c], &q), HDA_OK);
        for (b = 0; b < HDA_HAA_NOISE_BINS; b++) {
            assert_int_equal(q.noise_hist[b], expect[b]);
        }
        assert_true(fabs(q.noise_ms_m2 - ms) <= 1e-12 * ms);
    }
}

static void test_quality_derive_needs_a_measured_map(void **state)
{
    static hda_haa_mapq_t q2;
    hda_grid_t g;
    hda_sr_cfg_t cfg;
    (void)state;
    box_map(&g);
    memset(&cfg, 0, sizeof cfg);
    memset(&mq, 0, sizeof mq);
    assert_int_equal(hda_sr_quality_derive(&sr, &g, &mq, 0.4, 2u, &q), HDA_ERR_HAA_QUALITY);
    assert_int_equal(hda_sr_quality_derive(NULL, &g, &mq, 0.4, 2u, &q), HDA_ERR_NULL);
    assert_int_equal(hda_sr_quality_derive(&sr, &g, NULL, 0.4, 2u, &q), HDA_ERR_NULL);
    assert_int_equal(hda_sr_quality_measure(&sr, &g, &cfg, NULL), HDA_ERR_NULL);
    /* measured once, derived twice for two diameters: each equals the one-call form */
    assert_int_equal(hda_sr_quality_measure(&sr, &g, &cfg, &mq), HDA_OK);
    assert_int_equal(hda_sr_quality_derive(&sr, &g, &mq, 0.4, 2u, &q), HDA_OK);
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.4, 2u, &mq, &q2), HDA_OK);
    assert_memory_equal(&q, &q2, sizeof q);
    assert_int_equal(hda_sr_quality_derive(&sr, &g, &mq, 0.2, 3u, &q), HDA_OK);
    assert_int_equal(hda_sr_quality(&sr, &g, &cfg, 0.2, 3u, &mq, &q2), HDA_OK);
    assert_memory_equal(&q, &q2, sizeof q);
    assert_int_equal(hda_sr_quality_derive(&sr, &g, &mq, NAN, 2u, &q), HDA_ERR_HAA_TOL);
    /* a measurement that failed leaves m unusable */
    sr.psf_half = 0u;
    assert_int_equal(hda_sr_quality_measure(&sr, &g, &cfg, &mq), HDA_ERR_HAA_QUALITY);
    assert_int_equal(mq.valid, 0u);
    assert_int_equal(hda_sr_quality_derive(&sr, &g, &mq, 0.4, 2u, &q), HDA_ERR_HAA_QUALITY);
}

static void test_quality_stride_keeps_enough_samples(void **state)
{
    (void)state;
    /* every cell of maps up to 2^18 sampled cells at stride 2; every other row and column above */
    assert_int_equal(hda_sr_quality_stride(512u, 512u), 1u);       /* the gantry: 262 144 cells */
    assert_int_equal(hda_sr_quality_stride(1000u, 1000u), 1u);     /* 500^2 < 2^18 at stride 2 */
    assert_int_equal(hda_sr_quality_stride(1023u, 1023u), 2u);     /* 512^2 = 2^18 */
    assert_int_equal(hda_sr_quality_stride(1024u, 1024u), 2u);     /* the lunar map */
    assert_int_equal(hda_sr_quality_stride(1024u, 1u), 1u);
    assert_int_equal(hda_sr_quality_stride(1u, 1u), 1u);
    assert_int_equal(hda_sr_quality_stride(0u, 0u), 1u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_single_noise_population),
        cmocka_unit_test(test_two_noise_populations),
        cmocka_unit_test(test_gaussian_edge_margin),
        cmocka_unit_test(test_unreachable_requirement),
        cmocka_unit_test(test_oppoint_rejects_bad_inputs),
        cmocka_unit_test(test_quality_of_box_psf_map),
        cmocka_unit_test(test_quality_filtered_map_noise_gain),
        cmocka_unit_test(test_quality_rejects_map_without_psf),
        cmocka_unit_test(test_quality_hit_classes_match_direct_histogram),
        cmocka_unit_test(test_quality_derive_needs_a_measured_map),
        cmocka_unit_test(test_quality_stride_keeps_enough_samples),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
