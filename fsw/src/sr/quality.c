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

uint32_t hda_sr_quality_stride(uint32_t rows, uint32_t cols)
{
    uint32_t s;
    for (s = (uint32_t)HDA_SR_QUALITY_MAX_STRIDE; s > 1u; s--) {
        const uint64_t n = (uint64_t)((rows + s - 1u) / s) * (uint64_t)((cols + s - 1u) / s);
        if (n >= (uint64_t)HDA_SR_QUALITY_MIN_SAMPLES) {
            return s;
        }
    }
    return 1u;
}

/* The noise pass's constants and the cells it takes. */
typedef struct noise_pass {
    const hda_sr_t *sr;
    const hda_grid_t *g;
    uint32_t step;
    double kv, gs2kv, inv_bin; /* kv, and |grad|^2 kv per squared difference over 4 cells */
} noise_pass_t;

/* Standard error squared of the raw mean of a cell with >= 2 hits and w > 0:
 * ((WZZ W - WZ^2) - |grad|^2 kv W^2) / (W^2 hits), 0 when not positive; g2kv = |grad|^2 kv. */
static inline double cell_var(float w, float wz, float wzz, uint16_t hits, double g2kv)
{
    const double wd = (double)w;
    const double num = (double)wzz * wd - (double)wz * (double)wz - g2kv * wd * wd;
    const double var = num / (wd * wd * (double)hits);
    return (var > 0.0) ? var : 0.0;
}

static inline uint32_t var_bin(double var, double inv_bin)
{
    const double x = sqrt(var) * inv_bin;
    const uint32_t last = (uint32_t)HDA_HAA_NOISE_BINS - 1u;
    return (x < (double)last) ? (uint32_t)x : last;
}

/* |grad d|^2 kv at cell j of the row d (dn, ds: the rows 2 above and below) by central differences over
 * +-2 cells (differences of the float elevations, rounded to float: a relative 6e-8 of a difference of a
 * few centimetres), 0 where a neighbour has no data. */
static inline double grad_kv(const noise_pass_t *np, const float *d, const float *dn, const float *ds, uint32_t j)
{
    const float fx = d[j + 2u] - d[j - 2u], fy = ds[j] - dn[j];
    double gx, gy;
    if (!(fx == fx) || !(fy == fy)) {
        return 0.0; /* NaN: a neighbour without data */
    }
    gx = (double)fx;
    gy = (double)fy;
    return (gx * gx + gy * gy) * np->gs2kv;
}

/* Row i of the pass: its arrays, and whether it has both neighbour rows (otherwise no gradient). */
typedef struct noise_row {
    const float *w, *wz, *wzz, *d, *dn, *ds;
    const uint16_t *hits;
    uint32_t jlo, jhi; /* columns with the gradient: jlo <= j < jhi (none: both 0) */
} noise_row_t;

static inline noise_row_t noise_row_at(const noise_pass_t *np, uint32_t i)
{
    const hda_grid_t *g = np->g;
    const size_t cols = g->cols, r0 = (size_t)i * cols;
    const int inner = (i >= 2u && i + 2u < g->rows && g->cols >= 5u);
    noise_row_t r;
    r.w = &np->sr->w[r0];
    r.wz = &np->sr->wz[r0];
    r.wzz = &np->sr->wzz[r0];
    r.hits = &np->sr->hits[r0];
    r.d = &np->sr->dem_raw[r0];
    r.dn = inner ? &np->sr->dem_raw[r0 - 2u * cols] : r.d;
    r.ds = inner ? &np->sr->dem_raw[r0 + 2u * cols] : r.d;
    r.jlo = inner ? 2u : 0u;
    r.jhi = inner ? g->cols - 2u : 0u;
    return r;
}

static void noise_pass_init(noise_pass_t *np, const hda_sr_t *sr, const hda_grid_t *g, uint32_t step)
{
    np->sr = sr;
    np->g = g;
    np->step = step;
    np->kv = kernel_var(sr, g->cell);
    np->gs2kv = np->kv / (16.0 * g->cell * g->cell);
    np->inv_bin = 1.0 / HDA_HAA_NOISE_BIN_M;
}

/* Cells j0, j0 + step, ... below j1 of row r into the class histograms of m; grad: with the gradient term. */
static inline void class_cells(const noise_pass_t *np, const noise_row_t *r, uint32_t j0, uint32_t j1, int grad,
                               hda_map_quality_t *m)
{
    const uint32_t step = np->step, top = (uint32_t)HDA_HAA_NOISE_HCLASSES - 1u;
    uint32_t j;
    for (j = j0; j < j1; j += step) {
        const uint32_t h = r->hits[j];
        const float wv = r->w[j];
        double var;
        uint32_t k;
        if (h < 2u || !(wv > 0.0f)) {
            m->n_one += (h == 1u && wv > 0.0f) ? 1u : 0u;
            continue; /* no data, or one hit */
        }
        var = cell_var(wv, r->wz[j], r->wzz[j], (uint16_t)h, grad ? grad_kv(np, r->d, r->dn, r->ds, j) : 0.0);
        k = (h - 2u < top) ? h - 2u : top;
        m->hist[k][var_bin(var, np->inv_bin)]++;
        m->cnt[k]++;
        m->sum2[k] += var;
    }
}

/* The measured histograms by hit class (hda_map_quality_t): every step-th row and column; cells with data
 * (hits > 0, W > 0), those with one hit counted, the others binned by their standard error. */
static void noise_classes(const noise_pass_t *np, hda_map_quality_t *m)
{
    const hda_grid_t *g = np->g;
    const uint32_t step = np->step;
    uint32_t i;
    memset(m->hist, 0, sizeof m->hist);
    memset(m->cnt, 0, sizeof m->cnt);
    memset(m->sum2, 0, sizeof m->sum2);
    m->n_one = 0u;
    m->stride = step;
    for (i = 0u; i < g->rows; i += step) {
        const noise_row_t r = noise_row_at(np, i);
        /* the columns of the lattice before, within and after the gradient's [jlo, jhi) */
        const uint32_t a = (r.jlo + step - 1u) / step * step, b = (r.jhi + step - 1u) / step * step;
        if (b > a) {
            class_cells(np, &r, 0u, a, 0, m);
            class_cells(np, &r, a, b, 1, m);
            class_cells(np, &r, b, g->cols, 0, m);
        } else {
            class_cells(np, &r, 0u, g->cols, 0, m);
        }
    }
}

/* The histogram of q for min_hits above the classes, by a pass over the map at the measured stride:
 * cells with data and fewer hits in the open last bin. */
static void noise_histogram(const noise_pass_t *np, uint32_t min_hits, hda_haa_mapq_t *q)
{
    const hda_grid_t *g = np->g;
    const uint32_t step = np->step, last = (uint32_t)HDA_HAA_NOISE_BINS - 1u;
    double sum2 = 0.0, cnt = 0.0;
    uint32_t i, j;
    for (i = 0u; i < g->rows; i += step) {
        const noise_row_t r = noise_row_at(np, i);
        for (j = 0u; j < g->cols; j += step) {
            const uint16_t h = r.hits[j];
            double var;
            if (h == 0u || !(r.w[j] > 0.0f)) {
                continue;
            }
            if (h < min_hits) {
                q->noise_hist[last]++; /* data, but too few hits to measure a spread */
                continue;
            }
            var = cell_var(r.w[j], r.wz[j], r.wzz[j], h, (j >= r.jlo && j < r.jhi) ? grad_kv(np, r.d, r.dn, r.ds, j) : 0.0);
            q->noise_hist[var_bin(var, np->inv_bin)]++;
            sum2 += var;
            cnt += 1.0;
        }
    }
    q->noise_ms_m2 = (cnt > 0.0) ? sum2 / cnt : 0.0;
}

int hda_sr_quality_measure(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, hda_map_quality_t *m)
{
    uint32_t side, it, k0, total;
    int c, i, k, filtered;
    size_t n, idx;
    float *z, *hz, *kr, *work;
    hda_grid_t pg;
    double fnum = 0.0, peak;
    float *lsf[2];
    noise_pass_t np;
    if (sr == NULL || g == NULL || cfg == NULL || m == NULL) {
        return HDA_ERR_NULL;
    }
    m->valid = 0u;
    if (sr->psf_half == 0u || sr->psf_rank == 0u) {
        return HDA_ERR_HAA_QUALITY;
    }
    noise_pass_init(&np, sr, g, hda_sr_quality_stride(g->rows, g->cols));
    noise_classes(&np, m);
    total = m->n_one;
    for (k0 = 0u; k0 < (uint32_t)HDA_HAA_NOISE_HCLASSES; k0++) {
        total += m->cnt[k0];
    }
    if (total == 0u) {
        return HDA_ERR_HAA_QUALITY;
    }
    filtered = map_filtered(sr, (size_t)g->rows * g->cols) && cfg->filter_iters > 0u;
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
    m->psf_peak = peak;
    if (filtered) {
        /* filter impulse response G: z_0 = d = delta, z_{k+1} = z_k + beta (delta - H z_k) */
        const float beta = (float)cfg->filter_gain;
        for (it = 0u; it < cfg->filter_iters; it++) {
            size_t q;
            if (it == 0u) {
                memcpy(hz, kr, n * sizeof hz[0]); /* H z_0 = H delta: the response just computed */
            } else {
                hda_sr_convolve(sr, &pg, z, hz, work);
            }
            for (q = 0u; q < n; q++) {
                z[q] += beta * (((q == idx) ? 1.0f : 0.0f) - hz[q]);
            }
        }
        hda_sr_convolve(sr, &pg, z, kr, work); /* K = H G */
        for (idx = 0u; idx < n; idx++) {
            fnum += (double)z[idx] * (double)kr[idx];
        }
        m->noise_gain = fnum / peak; /* <G, H G> / H(0) */
    } else {
        m->noise_gain = 1.0; /* G = delta, K = H */
    }
    m->filtered = filtered ? 1u : 0u;
    m->side = side;
    memcpy(m->resp, kr, n * sizeof kr[0]);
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
        m->edge[k] = worst;
    }
    m->valid = 1u;
    return HDA_OK;
}

static int ref_diameter_ok(double ref_diameter_m)
{
    return isfinite(ref_diameter_m) && ref_diameter_m > 0.0 && ref_diameter_m <= 1.0e3;
}

int hda_sr_quality_derive(const hda_sr_t *sr, const hda_grid_t *g, const hda_map_quality_t *m, double ref_diameter_m,
                          uint32_t c_req, hda_haa_mapq_t *q)
{
    const uint32_t min_hits = (c_req > 2u) ? c_req : 2u, last = (uint32_t)HDA_HAA_NOISE_BINS - 1u;
    uint32_t b, k, total = 0u;
    int i, j, c;
    double rr, gain = 0.0;
    if (sr == NULL || g == NULL || m == NULL || q == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ref_diameter_ok(ref_diameter_m)) {
        return HDA_ERR_HAA_TOL;
    }
    if (m->valid != 1u || (m->side & 1u) == 0u || m->side > (uint32_t)HDA_SR_QUALITY_MAX_SIDE) {
        return HDA_ERR_HAA_QUALITY;
    }
    memset(q, 0, sizeof *q);
    q->noise_bin_m = HDA_HAA_NOISE_BIN_M;
    q->psf_peak = m->psf_peak;
    q->noise_gain = m->noise_gain;
    memcpy(q->edge, m->edge, sizeof q->edge);
    if (min_hits - 2u < (uint32_t)HDA_HAA_NOISE_HCLASSES) {
        /* the classes of min_hits and more, in class order; the fewer-hit cells in the open last bin */
        const uint32_t k0 = min_hits - 2u;
        double sum2 = 0.0, cnt = 0.0;
        q->noise_hist[last] = m->n_one;
        for (k = 0u; k < k0; k++) {
            q->noise_hist[last] += m->cnt[k];
        }
        for (k = k0; k < (uint32_t)HDA_HAA_NOISE_HCLASSES; k++) {
            for (b = 0u; b < (uint32_t)HDA_HAA_NOISE_BINS; b++) {
                q->noise_hist[b] += m->hist[k][b];
            }
            sum2 += m->sum2[k];
            cnt += (double)m->cnt[k];
        }
        q->noise_ms_m2 = (cnt > 0.0) ? sum2 / cnt : 0.0;
    } else {
        noise_pass_t np;
        noise_pass_init(&np, sr, g, (m->stride >= 1u) ? m->stride : 1u);
        noise_histogram(&np, min_hits, q);
    }
    for (b = 0u; b < (uint32_t)HDA_HAA_NOISE_BINS; b++) {
        total += q->noise_hist[b];
    }
    if (total == 0u) {
        return HDA_ERR_HAA_QUALITY;
    }
    /* reference hazard: paraboloid cap of radius R and unit height, DEM value at its centre = sum K t */
    c = (int)m->side / 2;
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
                gain += t * (double)m->resp[(size_t)i * m->side + (size_t)j];
            }
        }
    }
    q->ref_gain = gain;
    return HDA_OK;
}

int hda_sr_quality(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, double ref_diameter_m, uint32_t c_req,
                   hda_map_quality_t *m, hda_haa_mapq_t *q)
{
    int st;
    if (sr == NULL || g == NULL || cfg == NULL || m == NULL || q == NULL) {
        return HDA_ERR_NULL;
    }
    if (!ref_diameter_ok(ref_diameter_m)) {
        return HDA_ERR_HAA_TOL;
    }
    st = hda_sr_quality_measure(sr, g, cfg, m);
    if (st != HDA_OK) {
        return st;
    }
    return hda_sr_quality_derive(sr, g, m, ref_diameter_m, c_req, q);
}
