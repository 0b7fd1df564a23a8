/* Unit tests of the DEM finish (fsw/src/sr/invfilter.c): the separable PSF
 * convolution and the Van Cittert inverse filter against the scalar
 * implementations they replace, on random fields. */
#include "hda_test.h"
#include "hda/hda.h"
#include "sr/sr.h"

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_convolve_equals_former_scalar),
        cmocka_unit_test(test_inverse_filter_equals_former),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
