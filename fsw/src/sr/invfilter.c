/*
 * DEM finish: mean elevation from the accumulators, the effective point
 * spread function (PSF) and the inverse filter.
 *
 * PSF: every frame adds the normalised cross-correlation of its measurement
 * kernel (beam over the pixel square) with its back-projection kernel, at the
 * footprint geometry of its central pixel, weighted by its number of used
 * pixels (backproject.c). Here it is normalised and truncated where it falls
 * below HDA_PSF_REL_FLOOR of its peak.
 *
 * Inverse filter: masked Van Cittert iterations (docs/algorithms.md)
 *     z_{n+1} = z_n + beta (d - H z_n),   z_0 = d,
 * with H the PSF convolution normalised over the cells that hold data,
 * (H z)(c) = sum_k psf(k) m(c+k) z(c+k) / sum_k psf(k) m(c+k). The PSF is an
 * auto/cross-correlation, so its transfer function H(f) is real and in
 * [0, 1]; after N iterations the overall response is 1 - (1 - beta H)^N, of
 * magnitude <= 1 for beta <= 1: no unbounded noise gain, no ringing growth.
 */
#include <math.h>
#include <string.h>

#include "sr/sr.h"

#define HDA_PSF_REL_FLOOR 1.0e-3

static int iabs(int x) { return x < 0 ? -x : x; }

static void psf_finalise(hda_sr_t *sr)
{
    const int H = HDA_PSF_MAX_HALF, side = HDA_PSF_MAX_SIDE;
    double peak = 0.0, sum = 0.0;
    int di, dj, half = 0;
    for (di = 0; di < side * side; di++) {
        if (sr->psf_acc[di] > peak) {
            peak = sr->psf_acc[di];
        }
    }
    memset(sr->psf, 0, sizeof sr->psf);
    sr->psf_half = 0u;
    if (!(peak > 0.0)) {
        sr->psf[H * side + H] = 1.0f; /* no footprint seen: identity */
        return;
    }
    for (di = -H; di <= H; di++) {
        for (dj = -H; dj <= H; dj++) {
            double v = sr->psf_acc[(di + H) * side + (dj + H)];
            if (v >= HDA_PSF_REL_FLOOR * peak) {
                int r = (iabs(di) > iabs(dj)) ? iabs(di) : iabs(dj);
                if (r > half) {
                    half = r;
                }
                sum += v;
            }
        }
    }
    for (di = -H; di <= H; di++) {
        for (dj = -H; dj <= H; dj++) {
            double v = sr->psf_acc[(di + H) * side + (dj + H)];
            sr->psf[(di + H) * side + (dj + H)] = (v >= HDA_PSF_REL_FLOOR * peak) ? (float)(v / sum) : 0.0f;
        }
    }
    sr->psf_half = (uint32_t)half;
}

/* out(c) = sum_k psf(k) in(c+k) over the grid (cells outside contribute 0). */
static void convolve(const hda_sr_t *sr, const hda_grid_t *g, const float *in, float *out)
{
    const int h = (int)sr->psf_half, side = HDA_PSF_MAX_SIDE, H = HDA_PSF_MAX_HALF;
    const int rows = (int)g->rows, cols = (int)g->cols;
    int i, j, di, dj;
    for (i = 0; i < rows; i++) {
        const int di0 = (i - h < 0) ? -i : -h;
        const int di1 = (i + h > rows - 1) ? rows - 1 - i : h;
        for (j = 0; j < cols; j++) {
            const int dj0 = (j - h < 0) ? -j : -h;
            const int dj1 = (j + h > cols - 1) ? cols - 1 - j : h;
            double acc = 0.0;
            for (di = di0; di <= di1; di++) {
                const float *prow = &sr->psf[(di + H) * side + H];
                const float *zrow = &in[(size_t)(i + di) * (size_t)cols + (size_t)j];
                for (dj = dj0; dj <= dj1; dj++) {
                    acc += (double)prow[dj] * (double)zrow[dj];
                }
            }
            out[(size_t)i * (size_t)cols + (size_t)j] = (float)acc;
        }
    }
}

static int filter_cell(const hda_sr_t *sr, const hda_sr_cfg_t *cfg, size_t k)
{
    return isfinite(sr->dem_raw[k]) && sr->hits[k] >= cfg->filter_min_hits;
}

/*
 * Increment form, for accuracy in float: with e_n = z_n - d,
 *     e_{n+1} = e_n + beta (r_0 - H e_n),  r_0 = d - H d,  e_0 = 0,
 * so the iterations work on centimetre-sized values, not on elevations.
 * Arrays: scratch[0] = e, scratch[1] = 1 / (H m), scratch[2] = H e, dem = r_0.
 */
int hda_sr_inverse_filter(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    const size_t n = (size_t)g->rows * g->cols;
    float *e = sr->scratch[0];
    float *inv_den = sr->scratch[1];
    float *he = sr->scratch[2];
    float *r0 = sr->dem;
    const float beta = (float)cfg->filter_gain;
    size_t k;
    uint32_t it;

    for (k = 0; k < n; k++) {
        e[k] = filter_cell(sr, cfg, k) ? 1.0f : 0.0f;
    }
    convolve(sr, g, e, inv_den); /* H m */
    for (k = 0; k < n; k++) {
        e[k] = filter_cell(sr, cfg, k) ? sr->dem_raw[k] : 0.0f;
    }
    convolve(sr, g, e, he); /* H (m d) */
    for (k = 0; k < n; k++) {
        int ok = filter_cell(sr, cfg, k) && inv_den[k] > 0.0f;
        inv_den[k] = ok ? 1.0f / inv_den[k] : 0.0f;
        r0[k] = ok ? sr->dem_raw[k] - he[k] * inv_den[k] : 0.0f;
        e[k] = 0.0f;
    }
    for (it = 0u; it < cfg->filter_iters; it++) {
        convolve(sr, g, e, he); /* e is 0 outside the mask */
        for (k = 0; k < n; k++) {
            e[k] = (inv_den[k] > 0.0f) ? e[k] + beta * (r0[k] - he[k] * inv_den[k]) : 0.0f;
        }
    }
    for (k = 0; k < n; k++) {
        sr->dem[k] = (inv_den[k] > 0.0f) ? sr->dem_raw[k] + e[k] : sr->dem_raw[k];
    }
    return HDA_OK;
}

int hda_sr_finish(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    const size_t n = (size_t)g->rows * g->cols;
    size_t k, n_data = 0u;
    if (sr == NULL || g == NULL || cfg == NULL) {
        return HDA_ERR_NULL;
    }
    for (k = 0; k < n; k++) {
        if (sr->w[k] > 0.0f && sr->hits[k] > 0u) {
            sr->dem_raw[k] = (float)(sr->wz[k] / (double)sr->w[k]);
            n_data++;
        } else {
            sr->dem_raw[k] = NAN;
        }
    }
    if (n_data == 0u) {
        return HDA_ERR_DEM_EMPTY;
    }
    psf_finalise(sr);
    if (cfg->filter_iters == 0u || sr->psf_half == 0u) {
        memcpy(sr->dem, sr->dem_raw, n * sizeof sr->dem[0]);
        return HDA_OK;
    }
    return hda_sr_inverse_filter(sr, g, cfg);
}
