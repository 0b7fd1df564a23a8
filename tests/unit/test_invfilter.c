/* Unit tests of the DEM finish (fsw/src/sr/invfilter.c): the separable PSF
 * convolution and the Van Cittert inverse filter against the scalar
 * implementations they replace, on random fields. */
#include "hda_test.h"
#include "hda/hda.h"
#include "sr/sr.h"
#include <stdlib.h>

static hda_ctx_t ctx;
#define TR 45 /* rows */
#define TC 77 /* cols: two blocks of 32 and a remainder */
static float in_a[TR * TC], out_a[TR * TC], out_b[TR * TC], tmp_b[TR * TC];
static float dem_ref[TR * TC];

static uint32_t lcg = 12345u;
static double urand(void) /* [0, 1) */
{
    lcg = lcg * 1664525u + 1013904223u;
    return (double)(lcg >> 8) / 16777216.0;
}

/* Random separable PSF of half-width h and the given rank; the factors of odd
 * terms end in exact zeros (trimmed supports). */
static void random_psf(hda_sr_t *sr, uint32_t h, uint32_t rank)
{
    uint32_t k;
    int d;
    memset(sr->psf_u, 0, sizeof sr->psf_u);
    memset(sr->psf_v, 0, sizeof sr->psf_v);
    sr->psf_half = h;
    sr->psf_rank = rank;
    for (k = 0; k < rank; k++) {
        int z = (k % 2u == 1u) ? 2 : 0;
        sr->psf_s[k] = (float)(k == 0u ? 0.06 : 0.001 * (1.0 + urand()));
        for (d = -(int)h; d <= (int)h; d++) {
            int far = (d < -(int)h + z || d > (int)h - z);
            sr->psf_u[k][d + (int)h] = far ? 0.0f : (float)(urand() - (k > 0u ? 0.5 : 0.0));
            sr->psf_v[k][d + (int)h] = (far || d == (int)h - z) ? 0.0f : (float)(urand() - (k > 0u ? 0.5 : 0.0));
        }
    }
}

/* The former convolution (session 3): per term a vertical pass into tmp, then a
 * horizontal pass by tap accumulated into out. */
static void ref_convolve(const hda_sr_t *sr, const hda_grid_t *g, const float *in, float *tmp, float *out)
{
    const int h = (int)sr->psf_half, rows = (int)g->rows, cols = (int)g->cols;
    const size_t n = (size_t)g->rows * g->cols;
    uint32_t k;
    int i, j, d;
    size_t c;
    for (c = 0; c < n; c++) {
        out[c] = 0.0f;
    }
    for (k = 0; k < sr->psf_rank; k++) {
        const float *u = &sr->psf_u[k][h], *v = &sr->psf_v[k][h];
        const double s = (double)sr->psf_s[k];
        for (i = 0; i < rows; i++) {
            const int d0 = (i - h < 0) ? -i : -h;
            const int d1 = (i + h > rows - 1) ? rows - 1 - i : h;
            float *trow = &tmp[(size_t)i * (size_t)cols];
            for (j = 0; j < cols; j++) {
                trow[j] = 0.0f;
            }
            for (d = d0; d <= d1; d++) {
                const float wu = u[d];
                const float *irow = &in[(size_t)(i + d) * (size_t)cols];
                for (j = 0; j < cols; j++) {
                    trow[j] += wu * irow[j];
                }
            }
        }
        for (i = 0; i < rows; i++) {
            const float *trow = &tmp[(size_t)i * (size_t)cols];
            float *orow = &out[(size_t)i * (size_t)cols];
            for (d = -h; d <= h; d++) {
                const float wv = (float)(s * (double)v[d]);
                const int j0 = (d < 0) ? -d : 0;
                const int j1 = (d > 0) ? cols - d : cols;
                const float *src = &trow[d];
                for (j = j0; j < j1; j++) {
                    orow[j] += wv * src[j];
                }
            }
        }
    }
}

/* The former inverse filter (session 3), on dem_raw / hits of sr, into dem_ref. */
static void ref_inverse_filter(const hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    static float e[TR * TC], inv_den[TR * TC], he[TR * TC], r0[TR * TC];
    const size_t n = (size_t)g->rows * g->cols;
    const float beta = (float)cfg->filter_gain;
    size_t k;
    uint32_t it;
#define REF_CELL(k) (isfinite(sr->dem_raw[k]) && sr->hits[k] >= cfg->filter_min_hits)
    for (k = 0; k < n; k++) {
        e[k] = REF_CELL(k) ? 1.0f : 0.0f;
    }
    ref_convolve(sr, g, e, tmp_b, inv_den);
    for (k = 0; k < n; k++) {
        e[k] = REF_CELL(k) ? sr->dem_raw[k] : 0.0f;
    }
    ref_convolve(sr, g, e, tmp_b, he);
    for (k = 0; k < n; k++) {
        int ok = REF_CELL(k) && inv_den[k] > 0.0f;
        inv_den[k] = ok ? 1.0f / inv_den[k] : 0.0f;
        r0[k] = ok ? sr->dem_raw[k] - he[k] * inv_den[k] : 0.0f;
        e[k] = 0.0f;
    }
    for (it = 0u; it < cfg->filter_iters; it++) {
        ref_convolve(sr, g, e, tmp_b, he);
        for (k = 0; k < n; k++) {
            e[k] = (inv_den[k] > 0.0f) ? e[k] + beta * (r0[k] - he[k] * inv_den[k]) : 0.0f;
        }
    }
    for (k = 0; k < n; k++) {
        dem_ref[k] = (inv_den[k] > 0.0f) ? sr->dem_raw[k] + e[k] : sr->dem_raw[k];
    }
#undef REF_CELL
}

static hda_grid_t grid(uint32_t rows, uint32_t cols)
{
    hda_grid_t g;
    assert_int_equal(hda_grid_init(&g, 0.0, 0.0, 0.07, rows, cols), HDA_OK);
    return g;
}

static void test_convolve_equals_former_scalar(void **state)
{
    static const uint32_t halves[] = {1u, 3u, 16u, 24u};
    static const uint32_t ranks[] = {1u, 2u, 3u, 4u};
    static const uint32_t shapes[][2] = {{TR, TC}, {8u, 8u}, {TR, 64u}, {20u, 33u}};
    size_t t, s, k;
    (void)state;
    for (k = 0; k < (size_t)TR * TC; k++) {
        in_a[k] = (float)(urand() - 0.5);
    }
    for (s = 0; s < 4u; s++) {
        hda_grid_t g = grid(shapes[s][0], shapes[s][1]);
        for (t = 0; t < 4u; t++) {
            const size_t n = (size_t)g.rows * g.cols;
            random_psf(&ctx.sr, halves[t], ranks[t]);
            hda_sr_convolve(&ctx.sr, &g, in_a, out_a, ctx.sr.scratch[3]);
            ref_convolve(&ctx.sr, &g, in_a, tmp_b, out_b);
            for (k = 0; k < n; k++) {
                if (!(out_a[k] == out_b[k])) {
                    fail_msg("grid %ux%u h %u rank %u cell %zu: %.9g != %.9g", g.rows, g.cols, halves[t], ranks[t],
                             k, (double)out_a[k], (double)out_b[k]);
                }
            }
        }
    }
}

static void test_inverse_filter_equals_former(void **state)
{
    hda_grid_t g = grid(TR, TC);
    hda_sr_cfg_t cfg = ctx.cfg.sr;
    size_t k;
    uint32_t iters;
    (void)state;
    hda_config_default(&ctx.cfg);
    cfg = ctx.cfg.sr;
    cfg.filter_min_hits = 2u;
    random_psf(&ctx.sr, 9u, 2u);
    /* a smooth surface with noise, a hole without data and cells with too few hits */
    for (k = 0; k < (size_t)TR * TC; k++) {
        int i = (int)(k / TC), j = (int)(k % TC);
        ctx.sr.dem_raw[k] = (float)(0.3 * sin(0.2 * i) + 0.1 * cos(0.13 * j) + 0.02 * (urand() - 0.5));
        ctx.sr.hits[k] = (uint16_t)(urand() < 0.05 ? 1u : 5u);
        if (i > 10 && i < 18 && j > 40 && j < 52) {
            ctx.sr.dem_raw[k] = NAN;
            ctx.sr.hits[k] = 0u;
        }
    }
    for (iters = 0u; iters <= 6u; iters += 3u) {
        cfg.filter_iters = iters;
        cfg.filter_gain = (iters == 3u) ? 0.7 : 1.0;
        assert_int_equal(hda_sr_inverse_filter(&ctx.sr, &g, &cfg), HDA_OK);
        ref_inverse_filter(&ctx.sr, &g, &cfg);
        for (k = 0; k < (size_t)TR * TC; k++) {
            if (isnan(dem_ref[k])) {
                assert_true(isnan(ctx.sr.dem[k]));
            } else if (!(ctx.sr.dem[k] == dem_ref[k])) {
                fail_msg("iters %u cell %zu: %.9g != %.9g", iters, k, (double)ctx.sr.dem[k], (double)dem_ref[k]);
            }
        }
    }
}

/* Smooth separable PSF terms: a Gaussian of sigma sg shifted by sh cells (sh = 0: even), or its
 * derivative (odd). */
static void smooth_factor(float *f, int h, double sg, double sh, int odd)
{
    int d;
    for (d = -h; d <= h; d++) {
        double x = (double)d - sh;
        double gv = exp(-x * x / (2.0 * sg * sg));
        f[d + h] = (float)(odd ? x / sg * gv : gv);
    }
}

/* Rank 4: two even terms (the shared vertical pass), an odd-odd term and a general one. */
static void smooth_psf(hda_sr_t *sr, int h)
{
    memset(sr->psf_u, 0, sizeof sr->psf_u);
    memset(sr->psf_v, 0, sizeof sr->psf_v);
    sr->psf_half = (uint32_t)h;
    sr->psf_rank = 4u;
    smooth_factor(sr->psf_u[0], h, 4.0, 0.0, 0);
    smooth_factor(sr->psf_v[0], h, 3.5, 0.0, 0);
    smooth_factor(sr->psf_u[1], h, 5.0, 0.0, 0);
    smooth_factor(sr->psf_v[1], h, 4.5, 0.0, 0);
    smooth_factor(sr->psf_u[2], h, 4.0, 0.0, 1);
    smooth_factor(sr->psf_v[2], h, 4.0, 0.0, 1);
    smooth_factor(sr->psf_u[3], h, 4.0, 1.5, 0);
    smooth_factor(sr->psf_v[3], h, 4.0, -0.5, 0);
    sr->psf_s[0] = 0.01f;
    sr->psf_s[1] = -0.002f;
    sr->psf_s[2] = 0.001f;
    sr->psf_s[3] = 0.0005f;
}

/* max |a - b| / max |b| over n cells */
static double rel_diff(const float *a, const float *b, size_t n)
{
    double mx = 0.0, md = 0.0;
    size_t k;
    for (k = 0; k < n; k++) {
        mx = fmax(mx, fabs((double)b[k]));
        md = fmax(md, fabs((double)a[k] - (double)b[k]));
    }
    return md / mx;
}

/* The coarse path (2 x 2 lattice, interpolated, folded factors) against the exact convolution on
 * a smooth PSF, white noise in: on the lattice (even row and column) the same values to float
 * rounding; elsewhere within the interpolator's error on what the PSF passes near a quarter cycle
 * per cell (measured 6.4e-4 of the peak). Grids of odd and even sizes; an 8 x 8 grid does not fit
 * the lattice: exact. */
static void test_coarse_convolution_equals_exact_on_smooth_psf(void **state)
{
    static const uint32_t shapes[][2] = {{TR, TC}, {44u, 64u}, {21u, 16u}, {8u, 8u}};
    size_t s, k;
    (void)state;
    for (k = 0; k < (size_t)TR * TC; k++) {
        in_a[k] = (float)(urand() - 0.5);
    }
    for (s = 0; s < 4u; s++) {
        hda_grid_t g = grid(shapes[s][0], shapes[s][1]);
        const size_t n = (size_t)g.rows * g.cols;
        double peak = 0.0, d_lat = 0.0, d_all = 0.0;
        smooth_psf(&ctx.sr, 16);
        ctx.sr.psf_coarse = 0u;
        hda_sr_convolve(&ctx.sr, &g, in_a, out_b, ctx.sr.scratch[3]);
        ctx.sr.psf_coarse = 1u;
        hda_sr_convolve(&ctx.sr, &g, in_a, out_a, ctx.sr.scratch[3]);
        for (k = 0; k < n; k++) {
            double d = fabs((double)out_a[k] - (double)out_b[k]);
            peak = fmax(peak, fabs((double)out_b[k]));
            d_all = fmax(d_all, d);
            if ((k / g.cols) % 2u == 0u && (k % g.cols) % 2u == 0u) {
                d_lat = fmax(d_lat, d);
            }
        }
        if (getenv("HDA_TEST_VERBOSE") != NULL) {
            print_message("grid %ux%u: lattice %.3g, all %.3g of the peak\n", g.rows, g.cols, d_lat / peak,
                          d_all / peak);
        }
        if (s == 3u) {
            assert_true(d_all == 0.0); /* does not fit: the exact path */
        } else if (!(d_lat <= 2e-6 * peak && d_all <= 2e-3 * peak)) {
            fail_msg("grid %ux%u: coarse - exact %.3g on the lattice, %.3g anywhere, of the peak", g.rows, g.cols,
                     d_lat / peak, d_all / peak);
        }
    }
}

/* A smooth field (periods of 25 cells and more) away from the grid's edges: the coarse path equals
 * the exact one to the interpolator's error there (8-tap midpoint: 4e-6 at 0.04 cycle per cell). */
static void test_coarse_convolution_of_smooth_field(void **state)
{
    enum { BR = 100, BC = 96, EDGE = 30 };
    static float bin[BR * BC], ba[BR * BC], bb[BR * BC];
    hda_grid_t g = grid(BR, BC);
    double peak = 0.0, d_in = 0.0;
    size_t k;
    (void)state;
    for (k = 0; k < (size_t)BR * BC; k++) {
        int i = (int)(k / BC), j = (int)(k % BC);
        bin[k] = (float)(sin(0.25 * i + 0.15 * j) + cos(0.1 * i - 0.2 * j + 1.0));
    }
    smooth_psf(&ctx.sr, 16);
    ctx.sr.psf_coarse = 0u;
    hda_sr_convolve(&ctx.sr, &g, bin, bb, ctx.sr.scratch[3]);
    ctx.sr.psf_coarse = 1u;
    hda_sr_convolve(&ctx.sr, &g, bin, ba, ctx.sr.scratch[3]);
    for (k = 0; k < (size_t)BR * BC; k++) {
        int i = (int)(k / BC), j = (int)(k % BC);
        peak = fmax(peak, fabs((double)bb[k]));
        if (i >= EDGE && i < BR - EDGE && j >= EDGE && j < BC - EDGE) {
            d_in = fmax(d_in, fabs((double)ba[k] - (double)bb[k]));
        }
    }
    if (getenv("HDA_TEST_VERBOSE") != NULL) {
        print_message("smooth field, interior: %.3g of the peak\n", d_in / peak);
    }
    assert_true(d_in <= 2e-5 * peak);
}

/* The grid indicator's convolution from the factors' sums equals the coarse convolution of ones. */
static void test_convolve_ones_equals_convolution_of_ones(void **state)
{
    hda_grid_t g = grid(TR, TC);
    size_t k;
    (void)state;
    smooth_psf(&ctx.sr, 12);
    for (k = 0; k < (size_t)TR * TC; k++) {
        in_a[k] = 1.0f;
    }
    ctx.sr.psf_coarse = 0u;
    assert_int_equal(hda_sr_convolve_ones(&ctx.sr, &g, out_a, ctx.sr.scratch[3]), HDA_ERR_SR_PARAM);
    ctx.sr.psf_coarse = 1u;
    assert_int_equal(hda_sr_convolve_ones(&ctx.sr, &g, out_a, ctx.sr.scratch[3]), HDA_OK);
    hda_sr_convolve(&ctx.sr, &g, in_a, out_b, ctx.sr.scratch[3]);
    assert_true(rel_diff(out_a, out_b, (size_t)TR * TC) < 1e-6);
}

/* hda_sr_finish picks the coarse path for a wide smooth PSF and the exact one for a narrow PSF,
 * and the coarse inverse filter (full mask: H m from the sums) matches the exact one within the
 * interpolation error (a 0.3 m relief with 2 cm noise: 0.19 mm at most, 0.04 mm RMS measured). */
static void test_finish_selects_coarse_by_psf_tail(void **state)
{
    static float dem_exact[TR * TC];
    const int H = HDA_PSF_MAX_HALF, side = HDA_PSF_MAX_SIDE;
    hda_grid_t g = grid(TR, TC);
    hda_sr_cfg_t cfg;
    double sg;
    size_t k;
    int a, b;
    (void)state;
    hda_config_default(&ctx.cfg);
    cfg = ctx.cfg.sr;
    for (sg = 4.0; sg > 0.5; sg -= 3.0) { /* 4 cells: coarse; 1 cell: exact */
        for (a = -H; a <= H; a++) {
            for (b = -H; b <= H; b++) {
                ctx.sr.psf_acc[(a + H) * side + (b + H)] = exp(-(a * a + b * b) / (2.0 * sg * sg));
            }
        }
        for (k = 0; k < (size_t)TR * TC; k++) {
            int i = (int)(k / TC), j = (int)(k % TC);
            ctx.sr.w[k] = 1.0f;
            ctx.sr.wz[k] = (float)(0.3 * sin(0.2 * i) + 0.1 * cos(0.13 * j) + 0.02 * (urand() - 0.5));
            ctx.sr.hits[k] = 5u;
        }
        assert_int_equal(hda_sr_finish(&ctx.sr, &g, &cfg), HDA_OK);
        assert_true(ctx.sr.psf_half > 0u);
        if (sg > 2.0) {
            assert_true(ctx.sr.psf_tail < HDA_PSF_COARSE_TAIL);
            assert_int_equal(ctx.sr.psf_coarse, 1u);
            memcpy(out_a, ctx.sr.dem, sizeof out_a);
            ctx.sr.psf_coarse = 0u;
            assert_int_equal(hda_sr_inverse_filter(&ctx.sr, &g, &cfg), HDA_OK);
            memcpy(dem_exact, ctx.sr.dem, sizeof dem_exact);
            {
                double md = 0.0, ss = 0.0;
                for (k = 0; k < (size_t)TR * TC; k++) {
                    double d = fabs((double)out_a[k] - (double)dem_exact[k]);
                    md = fmax(md, d);
                    ss += d * d;
                }
                if (getenv("HDA_TEST_VERBOSE") != NULL) {
                    print_message("inverse filter coarse - exact: max %.3g m, rms %.3g m\n", md,
                                  sqrt(ss / (double)(TR * TC)));
                }
                assert_true(md < 1e-3 && sqrt(ss / (double)(TR * TC)) < 1.2e-4);
            }
        } else {
            assert_true(ctx.sr.psf_tail > HDA_PSF_COARSE_TAIL);
            assert_int_equal(ctx.sr.psf_coarse, 0u);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_convolve_equals_former_scalar),
        cmocka_unit_test(test_inverse_filter_equals_former),
        cmocka_unit_test(test_coarse_convolution_equals_exact_on_smooth_psf),
        cmocka_unit_test(test_coarse_convolution_of_smooth_field),
        cmocka_unit_test(test_convolve_ones_equals_convolution_of_ones),
        cmocka_unit_test(test_finish_selects_coarse_by_psf_tail),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
