/* Measured quality of a finished map: reference-hazard response, filter noise gain, step response and
 * per-cell noise histogram (quality.h). Reads the SR accumulators; writes only sr->scratch and q. */
#include <math.h>
#include <string.h>

#include "sr/quality.h"
#include "sr/sr.h"

/* Side of the square patch of the impulse responses: the filter's response reaches (iters + 1) PSF
 * half-widths, most of it within HDA_SR_QUALITY_REACH; odd, and bounded by the grid capacities. */
static uint32_t patch_side(uint32_t half, uint32_t iters)
{
    uint32_t cap = (uint32_t)HDA_DEM_MAX_ROWS, s, reach = iters + 1u;
    if ((uint32_t)HDA_DEM_MAX_COLS < cap) {
        cap = (uint32_t)HDA_DEM_MAX_COLS;
    }
    if (reach > (uint32_t)HDA_SR_QUALITY_REACH) {
        reach = (uint32_t)HDA_SR_QUALITY_REACH; /* the response's tails beyond carry little (docs/algorithms.md) */
    }
    s = 2u * half * reach + 41u;
    if (s > cap) {
        s = cap;
    }
    if ((s & 1u) == 0u) {
        s--;
    }
    while (s > 1u && (size_t)s * s > (size_t)HDA_DEM_MAX_CELLS) {
        s -= 2u;
    }
    return s;
}

/* 1: the finished DEM differs from the back-projected one somewhere (the inverse filter ran) */
static int map_filtered(const hda_sr_t *sr, size_t n)
{
    size_t k;
    for (k = 0u; k < n; k++) {
        if (isfinite(sr->dem[k]) && isfinite(sr->dem_raw[k]) && sr->dem[k] != sr->dem_raw[k]) {
            return 1;
        }
    }
    return 0;
}

/* Second moment per axis of the pixel-centre offsets about a cell, m^2: half the PSF's (the PSF is the
 * autocorrelation of the back-projection kernel, whose variance it doubles); the larger axis. */
static double kernel_var(const hda_sr_t *sr, double cell)
{
    const int H = HDA_PSF_MAX_HALF, side = HDA_PSF_MAX_SIDE;
    double sxx = 0.0, syy = 0.0, sum = 0.0;
    int di, dj;
    for (di = -H; di <= H; di++) {
        for (dj = -H; dj <= H; dj++) {
            double v = (double)sr->psf[(di + H) * side + (dj + H)];
            sum += v;
            sxx += v * (double)(dj * dj);
            syy += v * (double)(di * di);
        }
    }
    if (!(sum > 0.0)) {
        return 0.0;
    }
    return 0.5 * ((sxx > syy) ? sxx : syy) / sum * cell * cell;
}

/* Noise histogram accumulator of one map. */
typedef struct noise_acc {
    uint32_t *hist;
    uint32_t min_hits, last;
    double kv, inv_bin, sum2, cnt;
} noise_acc_t;

/* One cell: the weighted spread of its hits, (WZZ W - WZ^2) / W^2, less g2 kv, over its hits; one division. */
static void noise_cell(noise_acc_t *a, float w, float wz, float wzz, uint16_t hits, double g2)
{
    double wd, num, var, x;
    uint32_t b;
    if (hits < a->min_hits) {
        if (hits > 0u && w > 0.0f) {
            a->hist[a->last]++; /* data, but too few hits to measure a spread */
        }
        return;
    }
    if (!(w > 0.0f)) {
        return;
    }
    wd = (double)w;
    num = (double)wzz * wd - (double)wz * (double)wz - g2 * a->kv * wd * wd;
    var = num / (wd * wd * (double)hits);
    if (!(var > 0.0)) {
        var = 0.0;
    }
    x = sqrt(var) * a->inv_bin;
    b = (x < (double)a->last) ? (uint32_t)x : a->last;
    a->hist[b]++;
    a->sum2 += var;
    a->cnt += 1.0;
}

/* Standard error of the cells' raw means (every HDA_SR_QUALITY_STRIDE-th row and column): the spread of the
 * accepted hits, less what a locally planar terrain puts into it (|grad|^2 times the pixel-centre offset
 * variance kv; grad by central differences over +-2 cells, 0 at the grid's border or where a neighbour has
 * no data), over the hits. (dem_raw has data exactly where W > 0 and hits > 0: hda_sr_finish.) */
static void noise_histogram(const hda_sr_t *sr, const hda_grid_t *g, uint32_t c_req, hda_haa_mapq_t *q)
{
    const uint32_t step = (uint32_t)HDA_SR_QUALITY_STRIDE;
    const size_t cols = g->cols;
    const double gs2 = 1.0 / (16.0 * g->cell * g->cell);
    noise_acc_t a;
    uint32_t i, j;
    memset(q->noise_hist, 0, sizeof q->noise_hist);
    q->noise_bin_m = HDA_HAA_NOISE_BIN_M;
    a.hist = q->noise_hist;
    a.min_hits = (c_req > 2u) ? c_req : 2u;
    a.last = (uint32_t)HDA_HAA_NOISE_BINS - 1u;
    a.kv = kernel_var(sr, g->cell);
    a.inv_bin = 1.0 / HDA_HAA_NOISE_BIN_M;
    a.sum2 = 0.0;
    a.cnt = 0.0;
    for (i = 0u; i < g->rows; i += step) {
        const size_t r0 = (size_t)i * cols;
        const int inner = (i >= 2u && i + 2u < g->rows && g->cols >= 5u);
        const float *d = &sr->dem_raw[r0];
        const float *dn = inner ? &sr->dem_raw[r0 - 2u * cols] : d;
        const float *ds = inner ? &sr->dem_raw[r0 + 2u * cols] : d;
        for (j = 0u; j < g->cols; j += step) {
            double g2 = 0.0;
            if (inner && j >= 2u && j + 2u < g->cols) {
                const double gx = (double)d[j + 2u] - (double)d[j - 2u];
                const double gy = (double)ds[j] - (double)dn[j];
                g2 = (gx * gx + gy * gy) * gs2;
                g2 = (g2 == g2) ? g2 : 0.0; /* NaN: a neighbour without data */
            }
            noise_cell(&a, sr->w[r0 + j], sr->wz[r0 + j], sr->wzz[r0 + j], sr->hits[r0 + j], g2);
        }
    }
    q->noise_ms_m2 = (a.cnt > 0.0) ? a.sum2 / a.cnt : 0.0;
}

int hda_sr_quality(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, double ref_diameter_m,
                   uint32_t c_req, hda_haa_mapq_t *q)
{
    size_t n_map;
    uint32_t side, it, b, total = 0u;
    int c, i, j, k, filtered;
    size_t n, idx;
    float *z, *hz, *kr, *work;
    hda_grid_t pg;
    double rr, gain = 0.0, fnum = 0.0, peak;
    float *lsf[2];
    if (sr == NULL || g == NULL || cfg == NULL || q == NULL) {
        return HDA_ERR_NULL;
    }
    if (!isfinite(ref_diameter_m) || !(ref_diameter_m > 0.0) || ref_diameter_m > 1.0e3) {
        return HDA_ERR_HAA_TOL;
    }
    if (sr->psf_half == 0u || sr->psf_rank == 0u) {
        return HDA_ERR_HAA_QUALITY;
    }
    n_map = (size_t)g->rows * g->cols;
    memset(q, 0, sizeof *q);
    noise_histogram(sr, g, c_req, q);
    for (b = 0u; b < (uint32_t)HDA_HAA_NOISE_BINS; b++) {
        total += q->noise_hist[b];
    }
    if (total == 0u) {
        return HDA_ERR_HAA_QUALITY;
    }
    filtered = map_filtered(sr, n_map) && cfg->filter_iters > 0u;
    side = patch_side(sr->psf_half, filtered ? cfg->filter_iters : 0u);
    c = (int)side / 2;
    n = (size_t)side * side;
    pg = *g;
    pg.rows = side;
    pg.cols = side;
    z = sr->scratch[0];
    hz = sr->scratch[1];
    kr = sr->scratch[2];
    work = sr->scratch[3];
    idx = (size_t)c * side + (size_t)c;
    /* PSF impulse response, its central value */
    memset(z, 0, n * sizeof z[0]);
    z[idx] = 1.0f;
    hda_sr_convolve(sr, &pg, z, kr, work);
    peak = (double)kr[idx];
    if (!(peak > 0.0) || peak > 1.0) {
        return HDA_ERR_HAA_QUALITY;
    }
    q->psf_peak = peak;
    if (filtered) {
        /* filter impulse response G: z_0 = d = delta, z_{k+1} = z_k + beta (delta - H z_k) */
        const float beta = (float)cfg->filter_gain;
        for (it = 0u; it < cfg->filter_iters; it++) {
            size_t m;
            hda_sr_convolve(sr, &pg, z, hz, work);
            for (m = 0u; m < n; m++) {
                z[m] += beta * (((m == idx) ? 1.0f : 0.0f) - hz[m]);
            }
        }
        hda_sr_convolve(sr, &pg, z, kr, work); /* K = H G */
        for (idx = 0u; idx < n; idx++) {
            fnum += (double)z[idx] * (double)kr[idx];
        }
        idx = (size_t)c * side + (size_t)c;
        q->noise_gain = fnum / peak; /* <G, H G> / H(0) */
    } else {
        q->noise_gain = 1.0; /* G = delta, K = H */
    }
    /* reference hazard: paraboloid cap of radius R and unit height, DEM value at its centre = sum K t */
    rr = 0.5 * ref_diameter_m;
    {
        int e = (int)ceil(rr / g->cell) + 1;
        const double inv_r2 = 1.0 / (rr * rr);
        if (e > c) {
            e = c;
        }
        for (i = c - e; i <= c + e; i++) {
            for (j = c - e; j <= c + e; j++) {
                double x = (double)(j - c) * g->cell, y = (double)(i - c) * g->cell;
                double u = (x * x + y * y) * inv_r2;
                double t = (u < 1.0) ? 1.0 - u : 0.0;
                if (i == c && j == c) {
                    t = 1.0; /* a cap narrower than a cell is that cell */
                }
                gain += t * (double)kr[(size_t)i * side + (size_t)j];
            }
        }
    }
    q->ref_gain = gain;
    /* step response: line spread along columns (lsf[0]) and rows (lsf[1]), in the convolution's work
     * array (no convolution follows) */
    lsf[0] = work;
    lsf[1] = work + side;
    for (k = 0; k < (int)side; k++) {
        double acc_c = 0.0, acc_r = 0.0;
        for (i = 0; i < (int)side; i++) {
            acc_c += (double)kr[(size_t)i * side + (size_t)k];
            acc_r += (double)kr[(size_t)k * side + (size_t)i];
        }
        lsf[0][k] = (float)acc_c;
        lsf[1][k] = (float)acc_r;
    }
    for (k = 0; k < (int)HDA_HAA_EDGE_N; k++) {
        /* object at offsets >= 0 from the edge: E(k) = sum_{o <= k} lsf(c + o); mirrored: sum_{o >= -k} */
        double worst = 2.0;
        int a;
        for (a = 0; a < 2; a++) {
            double right = 0.0, left = 0.0;
            int o;
            for (o = -c; o <= c; o++) {
                if (o <= k) {
                    right += (double)lsf[a][c + o];
                }
                if (o >= -k) {
                    left += (double)lsf[a][c + o];
                }
            }
            worst = (right < worst) ? right : worst;
            worst = (left < worst) ? left : worst;
        }
        q->edge[k] = worst;
    }
    return HDA_OK;
}
