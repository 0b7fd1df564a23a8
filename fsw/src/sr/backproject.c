/*
 * Back-projection of lidar pixels onto the DEM mesh (multi-frame
 * super-resolution) with the confidence map and outlier rejection.
 *
 * For pixel (u, v) with range r at pose (R, t): the point p = R r d + t; its
 * ground footprint is the pixel square mapped through the corner rays onto
 * the horizontal plane z = p.z, linearised as p.xy + a e_u + b e_v, with
 * (a, b) in pixel units. Every cell whose centre lies at |a|, |b| <= s/2
 * (s = footprint_scale) receives the weight w = g(a) g(b) (g the Gaussian
 * beam profile, relative to its peak) when w >= min_weight:
 *     W += w,  WZ += w p.z,  WZZ += w p.z^2,  hits += 1.
 * See docs/algorithms.md.
 */
#include <math.h>
#include <string.h>

#include "sr/sr.h"

#if HDA_SR_VECTOR_EXT && defined(__SSE2__)
#include <emmintrin.h>
#elif HDA_SR_VECTOR_EXT && defined(__ARM_NEON)
#include <arm_neon.h>
#endif

int hda_sr_check_cfg(const hda_sr_cfg_t *cfg)
{
    if (cfg == NULL) {
        return HDA_ERR_NULL;
    }
    if (cfg->outlier_min_hits < 1u || cfg->outlier_min_hits > 60000u) {
        return HDA_ERR_SR_PARAM;
    }
    if (!isfinite(cfg->outlier_abs_m) || !(cfg->outlier_abs_m > 0.0) || cfg->outlier_abs_m > 1.0e4) {
        return HDA_ERR_SR_PARAM;
    }
    if (!isfinite(cfg->outlier_k_sigma) || !(cfg->outlier_k_sigma > 0.0) || cfg->outlier_k_sigma > 1.0e3) {
        return HDA_ERR_SR_PARAM;
    }
    if (!isfinite(cfg->min_weight) || !(cfg->min_weight > 0.0) || !(cfg->min_weight < 1.0)) {
        return HDA_ERR_SR_PARAM;
    }
    if (!isfinite(cfg->footprint_scale) || cfg->footprint_scale < 0.5 || cfg->footprint_scale > 4.0) {
        return HDA_ERR_SR_PARAM;
    }
    if (cfg->filter_iters > 64u) {
        return HDA_ERR_SR_PARAM;
    }
    if (!isfinite(cfg->filter_gain) || !(cfg->filter_gain > 0.0) || !(cfg->filter_gain < 2.0)) {
        return HDA_ERR_SR_PARAM;
    }
    if (cfg->filter_min_hits < 1u || cfg->filter_min_hits > 60000u) {
        return HDA_ERR_SR_PARAM;
    }
    if (!isfinite(cfg->res_weight_power) || cfg->res_weight_power < 0.0 || cfg->res_weight_power > 4.0) {
        return HDA_ERR_SR_PARAM;
    }
    return HDA_OK;
}

/* Table index of a (pixels) in a table spanning [-half, half]; -1 outside. */
static int lut_index(float a, float half)
{
    float x = (a + half) * ((float)(HDA_SR_LUT_N - 1) / (2.0f * half));
    if (!(x >= 0.0f) || x > (float)(HDA_SR_LUT_N - 1)) {
        return -1;
    }
    return (int)(x + 0.5f);
}

void hda_sr_prepare(hda_sr_t *sr, const hda_sensor_cfg_t *sensor, const hda_sr_cfg_t *cfg)
{
    /* The table spans the measurement square (1/2) plus the back-projection
     * square (scale/2): every lag at which the two kernels overlap. */
    const double s2 = 2.0 * sensor->beam_sigma_px * sensor->beam_sigma_px;
    const double hb = 0.5 * cfg->footprint_scale;
    const double half = 0.5 + hb;
    const int n_int = 256;
    int k, q;
    sr->lut_half = (float)half;
    for (k = 0; k < HDA_SR_LUT_N; k++) {
        double a = -half + 2.0 * half * (double)k / (double)(HDA_SR_LUT_N - 1);
        double acc = 0.0;
        /* A(lag) = integral over the measurement square of g(x) gb(x + lag) dx */
        for (q = 0; q < n_int; q++) {
            double x = -0.5 + ((double)q + 0.5) / (double)n_int;
            double y = x + a;
            if (fabs(y) <= hb) {
                acc += exp(-x * x / s2) * exp(-y * y / s2);
            }
        }
        sr->acorr_lut[k] = (float)(acc / (double)n_int);
    }
}

void hda_sr_clear(hda_sr_t *sr, const hda_grid_t *g)
{
    size_t n = (size_t)g->rows * g->cols;
    size_t k;
    memset(sr->w, 0, n * sizeof sr->w[0]);
    memset(sr->wz, 0, n * sizeof sr->wz[0]);
    memset(sr->wzz, 0, n * sizeof sr->wzz[0]);
    memset(sr->hits, 0, n * sizeof sr->hits[0]);
    for (k = 0; k < n; k++) {
        sr->dem_raw[k] = NAN;
        sr->dem[k] = NAN;
    }
    memset(sr->psf_acc, 0, sizeof sr->psf_acc);
    memset(sr->psf, 0, sizeof sr->psf);
    sr->psf_half = 0u;
    sr->psf_frames_weight = 0.0;
    sr->psf_truncated = 0u;
    sr->rock_gain = 1.0;
}

float hda_sr_cell_mean(const hda_sr_t *sr, uint32_t k)
{
    if (!(sr->w[k] > 0.0f)) {
        return NAN;
    }
    return (float)((double)sr->wz[k] / (double)sr->w[k]);
}

/* ------------------------------------------------------------------ footprints
 *
 * Pixel (u, v) has the corners (u, v), (u+1, v), (u, v+1), (u+1, v+1) (corner (a, b) at pixel
 * position (a - 1/2, b - 1/2)), which adjacent pixels share. Each corner ray c = R n, intersected with
 * the plane z = p.z of the pixel, lands at t.xy + h (c.x / c.z, c.y / c.z) with h = p.z - t.z: a
 * footprint needs only its corners' slopes (c.x / c.z, c.y / c.z) and h. With zone kernels a frame
 * computes footprints only for its zones' centre pixels, its central pixel and the pixels it splats
 * exactly, so the slopes are computed per footprint (pixel_edges_at), not for every corner.
 */

/* Ground edge vectors of a pixel from the ground-plane slopes of its corners g0[0], g0[1] (top, u- and
 * u+) and g1[0], g1[1] (bottom), for the plane at h = p.z - t.z below the sensor:
 * e = (eu_x, eu_y, ev_x, ev_y), and the half extents of the back-projection square. 0 when the pixel
 * has no ground footprint. */
static int edges_from_slopes(const double (*g0)[2], const double (*g1)[2], double h, double scale, double e[4],
                             double *det, hda_sr_footprint_t *fp)
{
    if (!(h < 0.0)) {
        return 0; /* the plane of the pixel is not below the sensor */
    }
    /* corners: 0 (u-,v-), 1 (u+,v-), 2 (u-,v+), 3 (u+,v+); e_u, e_v the mean edge vectors */
    e[0] = 0.5 * h * ((g0[1][0] - g0[0][0]) + (g1[1][0] - g1[0][0]));
    e[1] = 0.5 * h * ((g0[1][1] - g0[0][1]) + (g1[1][1] - g1[0][1]));
    e[2] = 0.5 * h * ((g1[0][0] - g0[0][0]) + (g1[1][0] - g0[1][0]));
    e[3] = 0.5 * h * ((g1[0][1] - g0[0][1]) + (g1[1][1] - g0[1][1]));
    *det = e[0] * e[3] - e[2] * e[1];
    if (!(fabs(*det) > 1.0e-12)) {
        return 0;
    }
    fp->ext_x = 0.5 * scale * (fabs(e[0]) + fabs(e[2]));
    fp->ext_y = 0.5 * scale * (fabs(e[1]) + fabs(e[3]));
    return 1;
}

/* Ground-plane slope (c.x / c.z, c.y / c.z) of corner (a, b): its ray c = R n, n the pinhole direction
 * ((a - 1/2 - cx) / f, (b - 1/2 - cy) / f, 1) (hda_sensor_dir before its normalisation, which the slopes
 * do not see); 0 when the ray does not descend (the unit ray's z = (R n).z / |n| at or above -1e-6). */
static int corner_slope(const hda_sensor_cfg_t *s, const hda_mat3_t *R, uint32_t a, uint32_t b, double xy[2])
{
    const double invf = 1.0 / s->f, x0 = (-0.5 - s->cx) * invf;
    const double ny = ((double)b - 0.5 - s->cy) * invf, nx = x0 + (double)a * invf;
    const double bx = R->m[0][1] * ny + R->m[0][2], by = R->m[1][1] * ny + R->m[1][2], bz = R->m[2][1] * ny + R->m[2][2];
    const double cz = R->m[2][0] * nx + bz;
    if (cz < 0.0 && cz * cz > 1.0e-12 * (nx * nx + (1.0 + ny * ny))) {
        const double iz = 1.0 / cz;
        xy[0] = (R->m[0][0] * nx + bx) * iz;
        xy[1] = (R->m[1][0] * nx + by) * iz;
        return 1;
    }
    return 0;
}

/* Edges of any pixel (u, v), its corners computed here. */
static int pixel_edges_at(const hda_sensor_cfg_t *s, const hda_mat3_t *R, uint32_t u, uint32_t v, double h,
                          double scale, double e[4], double *det, hda_sr_footprint_t *fp)
{
    double g0[2][2], g1[2][2];
    if (!corner_slope(s, R, u, v, g0[0]) || !corner_slope(s, R, u + 1u, v, g0[1]) ||
        !corner_slope(s, R, u, v + 1u, g1[0]) || !corner_slope(s, R, u + 1u, v + 1u, g1[1])) {
        return 0;
    }
    return edges_from_slopes((const double(*)[2])g0, (const double(*)[2])g1, h, scale, e, det, fp);
}

/* (a, b) = m (dx, dy): m the inverse of the edge matrix [e_u e_v]. */
static void footprint_matrix(const double e[4], double det, hda_sr_footprint_t *fp)
{
    const double inv = 1.0 / det;
    fp->m[0][0] = e[3] * inv;
    fp->m[0][1] = -e[2] * inv;
    fp->m[1][0] = -e[1] * inv;
    fp->m[1][1] = e[0] * inv;
}

/* Outlier test of elevation z against the live map at cell k. */
static int is_outlier(const hda_sr_t *sr, const hda_sr_cfg_t *cfg, uint32_t k, double z)
{
    double w = (double)sr->w[k];
    double mean, var, lim;
    if (sr->hits[k] < cfg->outlier_min_hits || !(w > 0.0)) {
        return 0;
    }
    mean = (double)sr->wz[k] / w;
    var = (double)sr->wzz[k] / w - mean * mean;
    if (var < 0.0) {
        var = 0.0;
    }
    lim = cfg->outlier_k_sigma * sqrt(var);
    if (lim < cfg->outlier_abs_m) {
        lim = cfg->outlier_abs_m;
    }
    return fabs(z - mean) > lim;
}

/* PSF value at cell offset (di, dj) for a footprint: separable in (a, b),
 * value = A(a) A(b) with (a, b) = m (dj s, di s), A the correlation table. */
static float psf_value(const hda_sr_t *sr, const hda_grid_t *g, const hda_sr_footprint_t *fp, int di, int dj)
{
    double dx = (double)dj * g->cell, dy = (double)di * g->cell;
    float a = (float)(fp->m[0][0] * dx + fp->m[0][1] * dy);
    float b = (float)(fp->m[1][0] * dx + fp->m[1][1] * dy);
    int ia = lut_index(a, sr->lut_half), ib = lut_index(b, sr->lut_half);
    return (ia < 0 || ib < 0) ? 0.0f : sr->acorr_lut[ia] * sr->acorr_lut[ib];
}

/* Add the frame's (central) footprint to the PSF estimate with weight wgt. */
static void psf_accumulate(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_footprint_t *fp, double wgt)
{
    const int h = HDA_PSF_MAX_HALF;
    const int side = HDA_PSF_MAX_SIDE;
    double sum = 0.0, edge = 0.0, peak = 0.0;
    int di, dj;
    for (di = -h; di <= h; di++) {
        for (dj = -h; dj <= h; dj++) {
            double val = (double)psf_value(sr, g, fp, di, dj);
            sum += val;
            if (val > peak) {
                peak = val;
            }
            if (di == -h || di == h || dj == -h || dj == h) {
                edge += val;
            }
        }
    }
    if (!(sum > 0.0)) {
        return;
    }
    if (edge > 1.0e-3 * peak) {
        sr->psf_truncated++;
    }
    for (di = -h; di <= h; di++) {
        for (dj = -h; dj <= h; dj++) {
            sr->psf_acc[(di + h) * side + (dj + h)] += wgt * (double)psf_value(sr, g, fp, di, dj) / sum;
        }
    }
    sr->psf_frames_weight += wgt;
}

/* ------------------------------------------------------------------ splat
 *
 * Cell (i, j) of the footprint's bounding box, at (s, t) = (i - i0, j - j0), has the pixel
 * coordinates a = a00 + s dai + t daj, b = b00 + s dbi + t dbj (affine), and the beam weight
 * w(s, t) = exp(-Q(s, t)), Q = k (a^2 + b^2).
 *  - Each row's cells form one interval of t, cut from the two strips |a| <= hb, |b| <= hb (their
 *    t bounds are affine in s) and, when it cuts the square, the disc a^2 + b^2 <= r2 (a quadratic
 *    in t): computed in double, so the cell loop has no test.
 *  - The weights follow exact product recurrences: with c = w(s, t+1) / w(s, t) and
 *    r = w(s+1, t) / w(s, t), a step right is w *= c, c *= qj, r *= cij; a step down w *= r, r *= qi,
 *    c *= cij (qj = exp(-2 k |d_j|^2), qi = exp(-2 k |d_i|^2), cij = exp(-2 k d_i.d_j)). A cursor
 *    (w, c, r) in double walks from row start to row start: six exp per pixel, none per row.
 *  - Along a row four float lanes hold the weights of four consecutive cells and their four-cell
 *    ratios: W *= R4, R4 *= qj^16 per block of four cells; the last 1-4 cells take a masked block
 *    (lanes beyond the row add +0.0f and no hit, which leaves every accumulator as it was: none is
 *    ever -0.0). Relative error of a weight against exp(): <= (m^2 + 3m + 1) 2^-24 + 1e-13 to first
 *    order, m the blocks before it in its row (docs/algorithms.md).
 */

/* Beyond this many e-foldings between adjacent cells the recurrences could leave the double range
 * (cells much larger than the pixel footprint): such pixels take exp() per cell. */
#define SPLAT_MAX_STEP_EXPONENT 16.0
/* Steps below this (pixels per cell) make a strip bound parallel to the rows (or columns). */
#define SPLAT_MIN_SLOPE 1.0e-9
/* "No bound" for a strip parallel to the rows: far outside any row, finite. */
#define SPLAT_FAR 1.0e30

/* exp(x) for |x| <= 700 to ~2 ulp: 2^(k/64) from a table times a degree-5 polynomial of the
 * remainder |r| <= ln2 / 128 (truncation < 4e-17). Pure arithmetic: the same on every target. */
static const double exp_tab[64] = {
    0x1.0000000000000p+0, 0x1.02c9a3e778061p+0, 0x1.059b0d3158574p+0, 0x1.0874518759bc8p+0,
    0x1.0b5586cf9890fp+0, 0x1.0e3ec32d3d1a2p+0, 0x1.11301d0125b51p+0, 0x1.1429aaea92de0p+0,
    0x1.172b83c7d517bp+0, 0x1.1a35beb6fcb75p+0, 0x1.1d4873168b9aap+0, 0x1.2063b88628cd6p+0,
    0x1.2387a6e756238p+0, 0x1.26b4565e27cddp+0, 0x1.29e9df51fdee1p+0, 0x1.2d285a6e4030bp+0,
    0x1.306fe0a31b715p+0, 0x1.33c08b26416ffp+0, 0x1.371a7373aa9cbp+0, 0x1.3a7db34e59ff7p+0,
    0x1.3dea64c123422p+0, 0x1.4160a21f72e2ap+0, 0x1.44e086061892dp+0, 0x1.486a2b5c13cd0p+0,
    0x1.4bfdad5362a27p+0, 0x1.4f9b2769d2ca7p+0, 0x1.5342b569d4f82p+0, 0x1.56f4736b527dap+0,
    0x1.5ab07dd485429p+0, 0x1.5e76f15ad2148p+0, 0x1.6247eb03a5585p+0, 0x1.6623882552225p+0,
    0x1.6a09e667f3bcdp+0, 0x1.6dfb23c651a2fp+0, 0x1.71f75e8ec5f74p+0, 0x1.75feb564267c9p+0,
    0x1.7a11473eb0187p+0, 0x1.7e2f336cf4e62p+0, 0x1.82589994cce13p+0, 0x1.868d99b4492edp+0,
    0x1.8ace5422aa0dbp+0, 0x1.8f1ae99157736p+0, 0x1.93737b0cdc5e5p+0, 0x1.97d829fde4e50p+0,
    0x1.9c49182a3f090p+0, 0x1.a0c667b5de565p+0, 0x1.a5503b23e255dp+0, 0x1.a9e6b5579fdbfp+0,
    0x1.ae89f995ad3adp+0, 0x1.b33a2b84f15fbp+0, 0x1.b7f76f2fb5e47p+0, 0x1.bcc1e904bc1d2p+0,
    0x1.c199bdd85529cp+0, 0x1.c67f12e57d14bp+0, 0x1.cb720dcef9069p+0, 0x1.d072d4a07897cp+0,
    0x1.d5818dcfba487p+0, 0x1.da9e603db3285p+0, 0x1.dfc97337b9b5fp+0, 0x1.e502ee78b3ff6p+0,
    0x1.ea4afa2a490dap+0, 0x1.efa1bee615a27p+0, 0x1.f50765b6e4540p+0, 0x1.fa7c1819e90d8p+0,
};

/* x clamped to [-700, 700] (NaN to -700: never reached with finite footprints). */
static double exp_arg(double x)
{
    x = (x < 700.0) ? x : 700.0;
    return (x > -700.0) ? x : -700.0;
}

static double splat_exp(double x)
{
    const double shift = 0x1.8p52;                  /* adding it rounds to an integer, kept in the low bits */
    const double inv_ln2_64 = 0x1.71547652b82fep+6; /* 64 / ln 2 */
    const double ln2_64_hi = 0x1.62e42ff000000p-7;  /* ln 2 / 64, 34 bits: kd * hi is exact */
    const double ln2_64_lo = -0x1.718432a1b0e26p-41;
    double kd, r, p, sc;
    uint64_t ki, sb;
    x = exp_arg(x);
    kd = x * inv_ln2_64 + shift;
    memcpy(&ki, &kd, sizeof ki);
    kd -= shift; /* k = round(x 64 / ln 2), |k| <= 64700 */
    r = (x - kd * ln2_64_hi) - kd * ln2_64_lo;
    /* 2^(k/64) = 2^floor(k/64) tab[k mod 64]; the low bits of ki hold k (two's complement) */
    memcpy(&sb, &exp_tab[ki & 63u], sizeof sb);
    sb += (ki >> 6) << 52; /* the 2^45 of the shift leaves the word */
    memcpy(&sc, &sb, sizeof sc);
    p = r * r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0))));
    return sc + sc * (r + p);
}

/* The GCC vector-extension lanes where HDA_SR_VECTOR_EXT (sr/sr.h); the plain C form elsewhere. Both
 * give the same bits. */

#if HDA_SR_VECTOR_EXT
typedef double lane_d2 __attribute__((vector_size(16)));
typedef uint64_t lane_u2 __attribute__((vector_size(16)));

/* splat_exp of two values at once: the same operations, lane by lane. */
static lane_d2 splat_exp2(lane_d2 x)
{
    const lane_d2 shift = {0x1.8p52, 0x1.8p52};
    const lane_d2 inv_ln2_64 = {0x1.71547652b82fep+6, 0x1.71547652b82fep+6};
    const lane_d2 ln2_64_hi = {0x1.62e42ff000000p-7, 0x1.62e42ff000000p-7};
    const lane_d2 ln2_64_lo = {-0x1.718432a1b0e26p-41, -0x1.718432a1b0e26p-41};
    lane_d2 kd = x * inv_ln2_64 + shift, r, p, sc;
    lane_u2 ki, sb;
    uint64_t t0, t1;
    memcpy(&ki, &kd, sizeof ki);
    kd -= shift;
    r = (x - kd * ln2_64_hi) - kd * ln2_64_lo;
    memcpy(&t0, &exp_tab[ki[0] & 63u], sizeof t0);
    memcpy(&t1, &exp_tab[ki[1] & 63u], sizeof t1);
    sb = (lane_u2){t0, t1} + ((ki >> 6) << 52);
    memcpy(&sc, &sb, sizeof sc);
    p = r * r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0))));
    return sc + sc * (r + p);
}

/* y[i] = splat_exp(x[i]), i < 6, two at a time. */
static void splat_exp6(const double x[6], double y[6])
{
    uint32_t i;
    for (i = 0; i < 6u; i += 2u) {
        const lane_d2 v = {exp_arg(x[i]), exp_arg(x[i + 1u])};
        const lane_d2 e = splat_exp2(v);
        y[i] = e[0];
        y[i + 1u] = e[1];
    }
}
#else
static void splat_exp6(const double x[6], double y[6])
{
    uint32_t i;
    for (i = 0; i < 6u; i++) {
        y[i] = splat_exp(x[i]);
    }
}
#endif

#if HDA_SR_VECTOR_EXT
/* GCC vector extensions: four float lanes (SSE2 / NEON registers; scalar code elsewhere). */
typedef float lane_f4 __attribute__((vector_size(16)));
typedef int32_t lane_i4 __attribute__((vector_size(16)));
typedef uint16_t lane_h4 __attribute__((vector_size(8)));
typedef int16_t lane_s4 __attribute__((vector_size(8)));
#define LANES_SPLAT(x) ((lane_f4){(x), (x), (x), (x)})
#define LANES_MUL(a, b) ((a) * (b))
#define LANE(v, l) ((v)[l])

/* W, W z and W z^2 of four cells added to the three float accumulators from pw, pwz, pwzz on. */
static inline void lanes_add(float *pw, float *pwz, float *pwzz, lane_f4 W, lane_f4 z, lane_f4 zz)
{
    lane_f4 a, c, e;
    memcpy(&a, pw, sizeof a);
    memcpy(&c, pwz, sizeof c);
    memcpy(&e, pwzz, sizeof e);
    a += W;
    c += W * z;
    e += W * zz;
    memcpy(pw, &a, sizeof a);
    memcpy(pwz, &c, sizeof c);
    memcpy(pwzz, &e, sizeof e);
}

/* One block of four cells from o on: lanes l < rem add weight W[l]. */
static void block4(float *pw, float *pwz, float *pwzz, uint16_t *ph, lane_f4 W, lane_f4 z, lane_f4 zz, int32_t rem)
{
    const lane_h4 full = {UINT16_MAX, UINT16_MAX, UINT16_MAX, UINT16_MAX};
    const lane_i4 idx = {0, 1, 2, 3};
    const lane_s4 idx16 = {0, 1, 2, 3};
    const lane_i4 rv = {rem, rem, rem, rem};
    const lane_s4 rv16 = {(int16_t)rem, (int16_t)rem, (int16_t)rem, (int16_t)rem};
    lane_h4 h;
    W = (lane_f4)((lane_i4)W & (idx < rv));
    lanes_add(pw, pwz, pwzz, W, z, zz);
    memcpy(&h, ph, sizeof h);
    h -= (lane_h4)(h != full) & (lane_h4)(idx16 < rv16); /* +1 below saturation, lanes < rem */
    memcpy(ph, &h, sizeof h);
}

/* Accumulate n >= 1 consecutive cells from the lanes W (the weights of four cells) and R (their
 * four-cell ratios): full blocks, then a masked last block. The row must hold 4 ceil(n / 4) cells
 * from pw on; the lanes beyond n add +0.0f and no hit, which changes no accumulator. */
static void row_accumulate(float *pw, float *pwz, float *pwzz, uint16_t *ph, uint32_t n, lane_f4 W, lane_f4 R,
                           lane_f4 q16, lane_f4 z, lane_f4 zz)
{
    const lane_h4 one = {1u, 1u, 1u, 1u}, zero = {0u, 0u, 0u, 0u};
    uint32_t b = (n - 1u) >> 2; /* full blocks */
    for (; b > 0u; b--) {
        lane_h4 h;
        lanes_add(pw, pwz, pwzz, W, z, zz);
        memcpy(&h, ph, sizeof h);
        h += one;
        h += (lane_h4)(h == zero); /* saturating: 65535 + 1 wraps to 0, back to 65535 */
        memcpy(ph, &h, sizeof h);
        W *= R;
        R *= q16;
        pw += 4;
        pwz += 4;
        pwzz += 4;
        ph += 4;
    }
    block4(pw, pwz, pwzz, ph, W, z, zz, (int32_t)(((n - 1u) & 3u) + 1u));
}
#else
/* The same arithmetic lane by lane, bit for bit (no vector extensions). */
typedef struct lane_f4 {
    float v[4];
} lane_f4;

static lane_f4 lanes_splat(float x)
{
    lane_f4 r;
    uint32_t l;
    for (l = 0; l < 4u; l++) {
        r.v[l] = x;
    }
    return r;
}

static lane_f4 lanes_mul(lane_f4 a, lane_f4 b)
{
    uint32_t l;
    for (l = 0; l < 4u; l++) {
        a.v[l] *= b.v[l];
    }
    return a;
}
#define LANES_SPLAT(x) lanes_splat(x)
#define LANES_MUL(a, b) lanes_mul((a), (b))
#define LANE(x, l) ((x).v[l])

#endif

/* One cell: weight wgt at elevation z. */
static void cell_add(float *pw, float *pwz, float *pwzz, uint16_t *ph, float wgt, float z, float zz)
{
    *pw += wgt;
    *pwz += wgt * z;
    *pwzz += wgt * zz;
    *ph = (uint16_t)(*ph + (*ph < UINT16_MAX ? 1u : 0u));
}

/* The same arithmetic cell by cell, bit for bit: the form without vector extensions, and rows that
 * end within 3 cells of the grid's edge (no room for a last block of four). */
static void row_accumulate_edge(float *pw, float *pwz, float *pwzz, uint16_t *ph, uint32_t n, lane_f4 W, lane_f4 R,
                                lane_f4 q16, lane_f4 z, lane_f4 zz)
{
    const float zs = LANE(z, 0), zzs = LANE(zz, 0), q = LANE(q16, 0);
    float w0 = LANE(W, 0), w1 = LANE(W, 1), w2 = LANE(W, 2), w3 = LANE(W, 3);
    float r0 = LANE(R, 0), r1 = LANE(R, 1), r2 = LANE(R, 2), r3 = LANE(R, 3);
    uint32_t j;
    for (j = 0; j + 4u <= n; j += 4u) {
        cell_add(&pw[j], &pwz[j], &pwzz[j], &ph[j], w0, zs, zzs);
        cell_add(&pw[j + 1u], &pwz[j + 1u], &pwzz[j + 1u], &ph[j + 1u], w1, zs, zzs);
        cell_add(&pw[j + 2u], &pwz[j + 2u], &pwzz[j + 2u], &ph[j + 2u], w2, zs, zzs);
        cell_add(&pw[j + 3u], &pwz[j + 3u], &pwzz[j + 3u], &ph[j + 3u], w3, zs, zzs);
        w0 *= r0;
        w1 *= r1;
        w2 *= r2;
        w3 *= r3;
        r0 *= q;
        r1 *= q;
        r2 *= q;
        r3 *= q;
    }
    if (j < n) {
        cell_add(&pw[j], &pwz[j], &pwzz[j], &ph[j], w0, zs, zzs);
    }
    if (j + 1u < n) {
        cell_add(&pw[j + 1u], &pwz[j + 1u], &pwzz[j + 1u], &ph[j + 1u], w1, zs, zzs);
    }
    if (j + 2u < n) {
        cell_add(&pw[j + 2u], &pwz[j + 2u], &pwzz[j + 2u], &ph[j + 2u], w2, zs, zzs);
    }
}
#if !HDA_SR_VECTOR_EXT
#define row_accumulate row_accumulate_edge
#endif

void hda_sr_splat_prepare(hda_sr_splat_k_t *k, const hda_sensor_cfg_t *sensor, const hda_sr_cfg_t *cfg)
{
    k->hb = 0.5 * cfg->footprint_scale * 1.000001; /* cell centres on the edge count as inside */
    k->k = 1.0 / (2.0 * sensor->beam_sigma_px * sensor->beam_sigma_px);
    k->r2 = -log(cfg->min_weight) / k->k;
    k->disc = (k->r2 < 2.0 * k->hb * k->hb) ? 1 : 0;
}

/* ceil(x) and floor(x) of a finite x with |x| < 2^31 (no libm call: no rounding instruction in SSE2). */
static int32_t ceil_i(double x)
{
    int32_t n = (int32_t)x; /* toward zero */
    return n + (((double)n < x) ? 1 : 0);
}

static int32_t floor_i(double x)
{
    int32_t n = (int32_t)x;
    return n - (((double)n > x) ? 1 : 0);
}

/* x clamped to [lo, hi] (NaN to lo). */
static double clampd(double x, double lo, double hi)
{
    if (!(x > lo)) {
        return lo;
    }
    return (x < hi) ? x : hi;
}

/* The accumulators a splat adds to: the map's (hda_sr_t) or a zone kernel's box (hda_sr_t.kbox_*),
 * and the window of grid rows wlo .. whi it may write (a part's stripe; the whole grid otherwise).
 * The window only suppresses writes: every recurrence runs as without it, so the cells a window lets
 * through get the same bits whatever the window. */
typedef struct splat_acc {
    float *w, *wz, *wzz;
    uint16_t *hits;
    int32_t wlo, whi;
} splat_acc_t;

/* Reference form for pixels whose steps leave the recurrences' range: exp() per cell. */
static uint32_t splat_direct(const splat_acc_t *sr, const hda_grid_t *g, const hda_sr_splat_k_t *k,
                             const hda_sr_footprint_t *fp, float w_frame, int32_t i0, int32_t i1, int32_t j0,
                             int32_t j1)
{
    const float z = (float)fp->pz, zz = (float)(fp->pz * fp->pz);
    uint32_t added = 0u;
    int32_t i, j;
    i0 = (i0 > sr->wlo) ? i0 : sr->wlo;
    i1 = (i1 < sr->whi) ? i1 : sr->whi;
    for (i = i0; i <= i1; i++) {
        const double dy = g->y0 + ((double)i + 0.5) * g->cell - fp->py;
        const size_t row = (size_t)i * g->cols;
        for (j = j0; j <= j1; j++) {
            const double dx = g->x0 + ((double)j + 0.5) * g->cell - fp->px;
            const double a = fp->m[0][0] * dx + fp->m[0][1] * dy;
            const double b = fp->m[1][0] * dx + fp->m[1][1] * dy;
            if (fabs(a) <= k->hb && fabs(b) <= k->hb && a * a + b * b <= k->r2) {
                const size_t c = row + (size_t)j;
                const float wgt = (float)(splat_exp(-k->k * (a * a + b * b)) * (double)w_frame);
                sr->w[c] += wgt;
                sr->wz[c] += wgt * z;
                sr->wzz[c] += wgt * zz;
                sr->hits[c] = (uint16_t)(sr->hits[c] + (sr->hits[c] < UINT16_MAX ? 1u : 0u));
                added++;
            }
        }
    }
    return added;
}

/* The strip |p0 + s dps + t dpt| <= hb: t in [lo0 + s sl, lo0 + s sl + width] when it is not parallel
 * to the rows; otherwise it bounds the rows, s in [*s_lo, *s_hi], and not t. */
static void strip_init(double p0, double dps, double dpt, double hb, double *lo0, double *sl, double *width,
                       int32_t *s_lo, int32_t *s_hi)
{
    if (fabs(dpt) >= SPLAT_MIN_SLOPE) {
        const double inv = 1.0 / dpt;
        const double t1 = (-hb - p0) * inv, t2 = (hb - p0) * inv;
        *lo0 = (t1 < t2) ? t1 : t2;
        *sl = -dps * inv;
        *width = 2.0 * hb * fabs(inv);
        return;
    }
    *lo0 = -SPLAT_FAR;
    *sl = 0.0;
    *width = 2.0 * SPLAT_FAR;
    if (fabs(dps) >= SPLAT_MIN_SLOPE) {
        const double inv = 1.0 / dps;
        const double s1 = (-hb - p0) * inv, s2 = (hb - p0) * inv;
        const double lo = (s1 < s2) ? s1 : s2, hi = (s1 < s2) ? s2 : s1;
        if (lo > (double)*s_lo) {
            *s_lo = ceil_i(clampd(lo, -1.0, (double)*s_hi + 1.0));
        }
        if (hi < (double)*s_hi) {
            *s_hi = floor_i(clampd(hi, -1.0, (double)*s_hi + 1.0));
        }
    } else if (!(fabs(p0) <= hb)) {
        *s_hi = *s_lo - 1; /* the pixel misses every cell centre */
    }
}

static uint32_t splat_core(const splat_acc_t *sr, const hda_grid_t *g, const hda_sr_splat_k_t *k,
                           const hda_sr_footprint_t *fp, float w_frame)
{
    const double hb = k->hb, kk = k->k, cell = g->cell;
    /* (a, b) increments per column (t) and per row (s) */
    const double daj = fp->m[0][0] * cell, dbj = fp->m[1][0] * cell;
    const double dai = fp->m[0][1] * cell, dbi = fp->m[1][1] * cell;
    const double Sj = daj * daj + dbj * dbj, Si = dai * dai + dbi * dbi, Sij = dai * daj + dbi * dbj;
    const size_t gcols = g->cols;
    int32_t i0, i1, j0, j1, s, s_lo, s_hi, s_first = -1, tmax;
    double a00, b00;
    uint32_t added = 0u;

    /* bounding box of the square, clamped to the grid */
    {
        const double ci0 = (fp->py - fp->ext_y - g->y0) / cell - 0.5, ci1 = (fp->py + fp->ext_y - g->y0) / cell - 0.5;
        const double cj0 = (fp->px - fp->ext_x - g->x0) / cell - 0.5, cj1 = (fp->px + fp->ext_x - g->x0) / cell - 0.5;
        i0 = ceil_i(clampd(ci0, -1.0, (double)g->rows));
        i1 = floor_i(clampd(ci1, -1.0, (double)g->rows));
        j0 = ceil_i(clampd(cj0, -1.0, (double)g->cols));
        j1 = floor_i(clampd(cj1, -1.0, (double)g->cols));
    }
    if (i0 < 0) {
        i0 = 0;
    }
    if (j0 < 0) {
        j0 = 0;
    }
    if (i1 > (int32_t)g->rows - 1) {
        i1 = (int32_t)g->rows - 1;
    }
    if (j1 > (int32_t)g->cols - 1) {
        j1 = (int32_t)g->cols - 1;
    }
    if (i0 > i1 || j0 > j1 || i1 < sr->wlo || i0 > sr->whi) {
        return 0u;
    }
    if (kk * (Sj + Si + 2.0 * fabs(Sij)) > SPLAT_MAX_STEP_EXPONENT) {
        return splat_direct(sr, g, k, fp, w_frame, i0, i1, j0, j1);
    }
    {
        const double dx0 = g->x0 + ((double)j0 + 0.5) * cell - fp->px;
        const double dy0 = g->y0 + ((double)i0 + 0.5) * cell - fp->py;
        a00 = fp->m[0][0] * dx0 + fp->m[0][1] * dy0;
        b00 = fp->m[1][0] * dx0 + fp->m[1][1] * dy0;
    }
    tmax = j1 - j0;
    s_lo = 0;
    s_hi = i1 - i0;

    {
        const double tmaxd = (double)tmax, tmax1 = tmaxd + 1.0, r2 = k->r2;
        const int disc = k->disc;
        const int room = (size_t)j0 + (size_t)tmax + 4u <= gcols; /* a last block never leaves the row */
        double la, sla, wa, lb, slb, wb;
        double qj = 0.0, qi = 0.0, cij = 0.0, w = 0.0, c = 0.0, r = 0.0;
        lane_f4 K4 = LANES_SPLAT(0.0f), Q16 = LANES_SPLAT(0.0f);
        const lane_f4 Z = LANES_SPLAT((float)fp->pz), ZZ = LANES_SPLAT((float)(fp->pz * fp->pz));
        int32_t t_cur = 0, s_cur = 0;
        size_t base;
        strip_init(a00, dai, daj, hb, &la, &sla, &wa, &s_lo, &s_hi);
        strip_init(b00, dbi, dbj, hb, &lb, &slb, &wb, &s_lo, &s_hi);
        la += (double)s_lo * sla;
        lb += (double)s_lo * slb;
        base = (size_t)(i0 + s_lo) * gcols + (size_t)j0;
        for (s = s_lo; s <= s_hi; s++, la += sla, lb += slb, base += gcols) {
            /* the row's cells: t in [lo, hi] */
            double lo = (la > lb) ? la : lb, hi = la + wa, hb2 = lb + wb;
            int32_t ta, n;
            hi = (hb2 < hi) ? hb2 : hi;
            if (disc) {
                /* (as + t daj)^2 + (bs + t dbj)^2 <= r2: Sj t^2 + 2 P t + C <= 0 (Sj > 0: m is regular) */
                const double as = a00 + (double)s * dai, bs = b00 + (double)s * dbi;
                const double P = as * daj + bs * dbj, C = as * as + bs * bs - r2;
                const double D = P * P - Sj * C;
                double sq, e;
                if (!(D >= 0.0)) {
                    continue;
                }
                sq = sqrt(D);
                e = (-P - sq) / Sj;
                lo = (e > lo) ? e : lo;
                e = (-P + sq) / Sj;
                hi = (e < hi) ? e : hi;
            }
            lo = (lo > 0.0) ? lo : 0.0;
            lo = (lo < tmax1) ? lo : tmax1;
            hi = (hi < tmaxd) ? hi : tmaxd;
            hi = (hi > -1.0) ? hi : -1.0;
            ta = (tmax + 1) - (int32_t)(tmax1 - lo);   /* ceil(lo) = N - floor(N - lo), lo in [0, tmax + 1] */
            n = (int32_t)(hi + 1.0) - ta;              /* floor(hi) + 1 - ta, hi in [-1, tmax] */
            if (n <= 0) {
                continue;
            }
            /* cursor to (s, ta) */
            if (s_first < 0) {
                const double a = a00 + (double)s * dai + (double)ta * daj, b = b00 + (double)s * dbi + (double)ta * dbj;
                double ex[6], ey[6];
                ex[0] = -2.0 * kk * Sj;
                ex[1] = -2.0 * kk * Si;
                ex[2] = -2.0 * kk * Sij;
                ex[3] = -kk * (a * a + b * b);
                ex[4] = -kk * (2.0 * (a * daj + b * dbj) + Sj);
                ex[5] = -kk * (2.0 * (a * dai + b * dbi) + Si);
                splat_exp6(ex, ey);
                qj = ey[0];
                qi = ey[1];
                cij = ey[2];
                w = ey[3] * (double)w_frame;
                c = ey[4];
                r = ey[5];
                {
                    /* four-cell ratio of lane l: c^4 qj^(4 l + 6); qj^16 its change per block */
                    const double p2 = qj * qj, p4 = p2 * p2, p6 = p4 * p2, p16 = (p4 * p4) * (p4 * p4);
                    LANE(K4, 0) = (float)p6;
                    LANE(K4, 1) = (float)(p6 * p4);
                    LANE(K4, 2) = (float)(p6 * (p4 * p4));
                    LANE(K4, 3) = (float)(p6 * (p4 * p4) * p4);
                    Q16 = LANES_SPLAT((float)p16);
                }
                s_first = s;
            } else {
                int32_t m;
                do {
                    w *= r;
                    r *= qi;
                    c *= cij;
                } while (++s_cur < s);
                for (m = t_cur; m < ta; m++) {
                    w *= c;
                    c *= qj;
                    r *= cij;
                }
                for (m = t_cur; m > ta; m--) {
                    c /= qj;
                    w /= c;
                    r /= cij;
                }
            }
            s_cur = s;
            t_cur = ta;
            if (i0 + s < sr->wlo || i0 + s > sr->whi) {
                continue; /* outside the window: the cursor moved, nothing written */
            }
            {
                /* lanes: weights of cells ta..ta+3, w c^l qj^(l(l-1)/2), and their four-cell ratios c^4 K4 */
                const double wc = w * c, w2 = wc * c * qj, w3 = w2 * c * (qj * qj), c2 = c * c;
                const size_t off = base + (size_t)ta;
                lane_f4 W;
                LANE(W, 0) = (float)w;
                LANE(W, 1) = (float)wc;
                LANE(W, 2) = (float)w2;
                LANE(W, 3) = (float)w3;
                if (room) {
                    row_accumulate(&sr->w[off], &sr->wz[off], &sr->wzz[off], &sr->hits[off], (uint32_t)n, W,
                                   LANES_MUL(LANES_SPLAT((float)(c2 * c2)), K4), Q16, Z, ZZ);
                } else {
                    row_accumulate_edge(&sr->w[off], &sr->wz[off], &sr->wzz[off], &sr->hits[off], (uint32_t)n, W,
                                        LANES_MUL(LANES_SPLAT((float)(c2 * c2)), K4), Q16, Z, ZZ);
                }
            }
            added += (uint32_t)n;
        }
    }
    return added;
}

uint32_t hda_sr_splat(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_splat_k_t *k, const hda_sr_footprint_t *fp,
                      float w_frame)
{
    const splat_acc_t acc = {sr->w, sr->wz, sr->wzz, sr->hits, 0, (int32_t)g->rows - 1};
    return splat_core(&acc, g, k, fp, w_frame);
}

/* ------------------------------------------------------------------ zone kernels
 *
 * Within one frame the footprint matrix m of a pixel varies slowly over the FPA (with the look angle
 * across the field of view and with the terrain height over the range, both small across a few
 * pixels). The pixels of one zone of HDA_SR_ZONE_PX x HDA_SR_ZONE_PX pixels whose points fall on
 * the same one of HDA_SR_PHASES x HDA_SR_PHASES sub-cell phases share one kernel: the exact splat
 * (splat_core) of the first such pixel's footprint, centred on that phase point, into a small box,
 * tabulated once per frame as rows of four-cell blocks (weights, and a mask of the cells hit). A
 * pixel then adds its kernel at the cell under its point: per pixel only the cell updates remain.
 * The approximation: a pixel's point moves to its phase point (at most 1 / (2 P) cell along each
 * axis) and its footprint is that of its zone. See docs/algorithms.md (back-projection, zone
 * kernels).
 */

/* Footprints whose half extents are below this many cells take the exact splat: there the move of
 * a point to its phase point (up to 1 / (2 HDA_SR_PHASES) cell) would be a sizeable part of the
 * footprint. */
#define SPLAT_KERNEL_MIN_EXT 1.0

#if HDA_SR_VECTOR_EXT
/* hits[0..3] += inc[0..3] (0 or 1), saturating at 65535: one saturating add where the target has one
 * (SSE2 paddusw, NEON uqadd), the same in lanes elsewhere. */
#if defined(__SSE2__)
static inline void hits_add4(uint16_t *ph, const uint16_t *inc)
{
    const __m128i h = _mm_loadl_epi64((const __m128i *)(const void *)ph);
    const __m128i m = _mm_loadl_epi64((const __m128i *)(const void *)inc);
    _mm_storel_epi64((__m128i *)(void *)ph, _mm_adds_epu16(h, m));
}
#elif defined(__ARM_NEON)
static inline void hits_add4(uint16_t *ph, const uint16_t *inc)
{
    vst1_u16(ph, vqadd_u16(vld1_u16(ph), vld1_u16(inc)));
}
#else
static inline void hits_add4(uint16_t *ph, const uint16_t *inc)
{
    const lane_h4 full = {UINT16_MAX, UINT16_MAX, UINT16_MAX, UINT16_MAX};
    lane_h4 h, M;
    memcpy(&h, ph, sizeof h);
    memcpy(&M, inc, sizeof M);
    h += M & (lane_h4)(h != full);
    memcpy(ph, &h, sizeof h);
}
#endif

/* Every row of kernel kn at map offset base (all inside the grid, padding included): blocks of four
 * cells, weights kw and hit increments km (1: the cell is hit). Out of line with its own pointers:
 * inlined, gcc rebuilds every address from the context's base each block. */
__attribute__((noinline)) static void kernel_rows(float *w, float *wz, float *wzz, uint16_t *hits,
                                                  const hda_sr_krow_t *rw, uint32_t nrows, const float *kw,
                                                  const uint16_t *km, lane_f4 z, lane_f4 zz)
{
    uint32_t r, q;
    for (r = 0; r < nrows; r++) {
        const ptrdiff_t o = (ptrdiff_t)rw[r].roff;
        float *pw = w + o, *pwz = wz + o, *pwzz = wzz + o;
        uint16_t *ph = hits + o;
        const float *wt = kw + rw[r].woff;
        const uint16_t *mk = km + rw[r].woff;
        for (q = rw[r].nb; q > 0u; q--) {
            lane_f4 W;
            memcpy(&W, wt, sizeof W);
            lanes_add(pw, pwz, pwzz, W, z, zz);
            hits_add4(ph, mk);
            wt += 4;
            mk += 4;
            pw += 4;
            pwz += 4;
            pwzz += 4;
            ph += 4;
        }
    }
}
#endif

/* The same cell by cell, n cells (the form without vector extensions, and clipped rows): cells not
 * hit have weight +0.0f and increment 0, which change nothing (no accumulator is ever -0.0), as in the
 * lanes. */
static uint32_t kernel_cells(float *restrict pw, float *restrict pwz, float *restrict pwzz, uint16_t *restrict ph,
                             uint32_t n, const float *restrict wt, const uint16_t *restrict mk, float z, float zz)
{
    uint32_t j, hit = 0u;
    for (j = 0; j < n; j++) {
        const float wv = wt[j];
        const uint32_t h = ph[j], m = mk[j];
        pw[j] += wv;
        pwz[j] += wv * z;
        pwzz[j] += wv * zz;
        ph[j] = (uint16_t)(h + ((h < UINT16_MAX) ? m : 0u));
        hit += m;
    }
    return hit; /* the cells hit */
}

/* The same for a row whose n cells are all hit (every row of a kernel: a footprint meets a grid row in one
 * interval), with no mask to read: hits += 1 below 65535. Two cells a step (the loop's overhead is a sixth
 * of a cell's work on a core without SIMD). */
static void kernel_cells_all(float *restrict pw, float *restrict pwz, float *restrict pwzz, uint16_t *restrict ph,
                             uint32_t n, const float *restrict wt, float z, float zz)
{
    uint32_t j;
    for (j = 0; j + 1u < n; j += 2u) {
        const float w0 = wt[j], w1 = wt[j + 1u];
        const uint32_t h0 = ph[j], h1 = ph[j + 1u];
        pw[j] += w0;
        pwz[j] += w0 * z;
        pwzz[j] += w0 * zz;
        ph[j] = (uint16_t)(h0 + (uint32_t)(h0 != UINT16_MAX));
        pw[j + 1u] += w1;
        pwz[j + 1u] += w1 * z;
        pwzz[j + 1u] += w1 * zz;
        ph[j + 1u] = (uint16_t)(h1 + (uint32_t)(h1 != UINT16_MAX));
    }
    if (j < n) {
        const float w0 = wt[j];
        const uint32_t h0 = ph[j];
        pw[j] += w0;
        pwz[j] += w0 * z;
        pwzz[j] += w0 * zz;
        ph[j] = (uint16_t)(h0 + (uint32_t)(h0 != UINT16_MAX));
    }
}

void hda_sr_kernel_reset(hda_sr_t *sr)
{
    const uint16_t st = (HDA_SR_ZONE_PX > 0) ? HDA_SR_ZONE_EMPTY : HDA_SR_ZONE_EXACT;
    uint32_t z;
    for (z = 0; z < (uint32_t)HDA_SR_ZONES; z++) {
        sr->zone[z] = st;
    }
    sr->n_kern = 0u;
    sr->n_krow = 0u;
    sr->n_kw = 0u;
}

/* Kernel `slot` of footprint fp (hda_sr_kernel_build), its rows and weights taken from the pool slice
 * of pl, splatted in the kbox of part `part`: 0, or -1 (nothing of the slice used) when no kernel is
 * possible. */
static int kernel_build_in(hda_sr_t *sr, hda_sr_unit_t *pl, uint32_t slot, uint32_t part, const hda_grid_t *g,
                           const hda_sr_splat_k_t *k, const hda_sr_footprint_t *fp, float w_frame, double ox,
                           double oy)
{
    const double cell = g->cell;
    const double maxext = 0.5 * (double)HDA_SR_MAX_FOOTPRINT_CELLS * cell;
    splat_acc_t box;
    const float *kbw;
    const uint16_t *kbh;
    hda_sr_kernel_t *kn;
    hda_sr_footprint_t f;
    hda_grid_t bg;
    int32_t Rx, Ry, sx, sy, i;
    uint32_t nb_cells, kw_start;
    if (!(fp->ext_x <= maxext) || !(fp->ext_y <= maxext) || !(fp->ext_x >= SPLAT_KERNEL_MIN_EXT * cell) ||
        !(fp->ext_y >= SPLAT_KERNEL_MIN_EXT * cell) || !(fabs(ox) < 0.5) || !(fabs(oy) < 0.5) ||
        slot >= (uint32_t)HDA_SR_KERNELS || part >= (uint32_t)HDA_MAX_PARTS) {
        return -1;
    }
    box.w = sr->kbox_w[part];
    box.wz = sr->kbox_wz[part];
    box.wzz = sr->kbox_wzz[part];
    box.hits = sr->kbox_hits[part];
    box.wlo = INT32_MIN;
    box.whi = INT32_MAX;
    kbw = box.w;
    kbh = box.hits;
    /* the box: cells -Rx .. Rx, -Ry .. Ry around the centre cell, whose centre is (ox, oy) cells from
     * the point (the square lies within ext of the point; a cell more for hb's edge tolerance) */
    Rx = (int32_t)(fp->ext_x / cell) + 2;
    Ry = (int32_t)(fp->ext_y / cell) + 2;
    sx = 2 * Rx + 1 + 3; /* three columns more: room for the splat's last block of four */
    sy = 2 * Ry + 1;
    nb_cells = (uint32_t)(sx * sy);
    memset(&bg, 0, sizeof bg);
    bg.rows = (uint32_t)sy;
    bg.cols = (uint32_t)sx;
    bg.cell = cell;
    bg.x0 = -(ox + (double)Rx + 0.5) * cell;
    bg.y0 = -(oy + (double)Ry + 0.5) * cell;
    f = *fp;
    f.px = 0.0;
    f.py = 0.0;
    f.pz = 0.0;
    memset(box.w, 0, nb_cells * sizeof box.w[0]);
    memset(box.wz, 0, nb_cells * sizeof box.wz[0]);
    memset(box.wzz, 0, nb_cells * sizeof box.wzz[0]);
    memset(box.hits, 0, nb_cells * sizeof box.hits[0]);
    (void)splat_core(&box, &bg, k, &f, w_frame);

    kn = &sr->kern[slot];
    kn->row0 = pl->n_krow;
    kw_start = pl->n_kw;
    kn->nrows = 0u;
    kn->cells = 0u;
    kn->di_lo = INT32_MAX;
    kn->di_hi = INT32_MIN;
    kn->dj_lo = INT32_MAX;
    kn->dj_hi = INT32_MIN;
    kn->ext_x = fp->ext_x;
    kn->ext_y = fp->ext_y;
    for (i = 0; i < sy; i++) {
        const uint16_t *hr = &kbh[i * sx];
        const float *wr = &kbw[i * sx];
        int32_t lo = 0, hi = sx - 1;
        uint32_t nb, q;
        hda_sr_krow_t *row;
        while (lo < sx && hr[lo] == 0u) {
            lo++;
        }
        if (lo == sx) {
            continue; /* no cell of this row */
        }
        while (hr[hi] == 0u) {
            hi--; /* stops at lo at the latest */
        }
        nb = (uint32_t)(hi - lo + 4) / 4u;
        if (pl->n_krow >= pl->krow_end || 4u * nb > pl->kw_end - pl->n_kw) {
            pl->n_krow = kn->row0; /* the slice is full: this zone splats exactly */
            pl->n_kw = kw_start;
            return -1;
        }
        row = &sr->krow[pl->n_krow++];
        row->di = i - Ry;
        row->dj0 = lo - Rx;
        row->roff = (int32_t)row->di * (int32_t)g->cols + row->dj0;
        row->nb = nb;
        row->n = (uint32_t)(hi - lo + 1);
        row->woff = pl->n_kw;
        {
            /* the row's cells lo .. hi, then zeros to the end of its last block */
            float *dw = &sr->kw[pl->n_kw];
            uint16_t *dm = &sr->km[pl->n_kw];
            const uint32_t n = (uint32_t)(hi - lo + 1);
            uint32_t cells = 0u;
            for (q = 0; q < n; q++) {
                const uint16_t in = (hr[lo + (int32_t)q] != 0u) ? (uint16_t)1u : (uint16_t)0u;
                dw[q] = (in != 0u) ? wr[lo + (int32_t)q] : 0.0f;
                dm[q] = in;
                cells += in;
            }
            for (; q < 4u * nb; q++) {
                dw[q] = 0.0f;
                dm[q] = 0u;
            }
            kn->cells += cells;
            row->cells = cells;
        }
        pl->n_kw += 4u * nb;
        kn->nrows++;
        kn->di_lo = (row->di < kn->di_lo) ? row->di : kn->di_lo;
        kn->di_hi = (row->di > kn->di_hi) ? row->di : kn->di_hi;
        kn->dj_lo = (row->dj0 < kn->dj_lo) ? row->dj0 : kn->dj_lo;
        kn->dj_hi = (row->dj0 + 4 * (int32_t)nb - 1 > kn->dj_hi) ? row->dj0 + 4 * (int32_t)nb - 1 : kn->dj_hi;
    }
    return 0;
}

int32_t hda_sr_kernel_build(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_splat_k_t *k,
                            const hda_sr_footprint_t *fp, float w_frame, double ox, double oy)
{
    hda_sr_unit_t pl;
    memset(&pl, 0, sizeof pl);
    pl.krow_end = (uint32_t)HDA_SR_KERNEL_ROWS;
    pl.kw_end = (uint32_t)HDA_SR_KERNEL_WEIGHTS;
    pl.n_krow = sr->n_krow;
    pl.n_kw = sr->n_kw;
    if (sr->n_kern >= (uint32_t)HDA_SR_KERNELS || kernel_build_in(sr, &pl, sr->n_kern, 0u, g, k, fp, w_frame, ox, oy) != 0) {
        return -1;
    }
    sr->n_krow = pl.n_krow;
    sr->n_kw = pl.n_kw;
    return (int32_t)(sr->n_kern++);
}

/* Kernel kern centred on cell (ic, jc) at elevation (z, zz), the rows wlo .. whi of the grid only:
 * the cells updated. */
static uint32_t kernel_splat_win(hda_sr_t *sr, const hda_grid_t *g, uint32_t kern, int32_t ic, int32_t jc, float z,
                                 float zz, int32_t wlo, int32_t whi)
{
    const hda_sr_kernel_t *kn = &sr->kern[kern];
    const hda_sr_krow_t *rw = &sr->krow[kn->row0];
    const int32_t rows = (int32_t)g->rows, cols = (int32_t)g->cols;
    uint32_t r, added = 0u;
    if (kn->nrows == 0u) {
        return 0u;
    }
#if HDA_SR_VECTOR_EXT
    if (ic + kn->di_lo >= 0 && ic + kn->di_hi < rows && jc + kn->dj_lo >= 0 && jc + kn->dj_hi < cols) {
        /* inside the grid, padding included: whole blocks, no clipping; the rows in the window */
        const lane_f4 Z = LANES_SPLAT(z), ZZ = LANES_SPLAT(zz);
        const size_t base = (size_t)ic * (size_t)cols + (size_t)jc;
        uint32_t ra = 0u, rb = kn->nrows;
        if (ic + kn->di_lo >= wlo && ic + kn->di_hi <= whi) {
            kernel_rows(&sr->w[base], &sr->wz[base], &sr->wzz[base], &sr->hits[base], rw, kn->nrows, sr->kw, sr->km,
                        Z, ZZ);
            return kn->cells;
        }
        while (ra < rb && ic + rw[ra].di < wlo) {
            ra++;
        }
        while (rb > ra && ic + rw[rb - 1u].di > whi) {
            rb--;
        }
        if (ra == rb) {
            return 0u;
        }
        kernel_rows(&sr->w[base], &sr->wz[base], &sr->wzz[base], &sr->hits[base], &rw[ra], rb - ra, sr->kw, sr->km, Z,
                    ZZ);
        for (r = ra; r < rb; r++) {
            added += rw[r].cells;
        }
        return added;
    }
#endif
    if (jc + kn->dj_lo >= 0 && jc + kn->dj_hi < cols) {
        /* no row clipped at the sides (the form without vector extensions, and kernels that cross only the
         * top or bottom edge): the rows within the grid and the window, each whole */
        const size_t base = (size_t)((int64_t)ic * cols + jc);
        for (r = 0; r < kn->nrows; r++) {
            const int32_t i = ic + rw[r].di;
            size_t off;
            if (i < 0 || i >= rows || i < wlo || i > whi) {
                continue;
            }
            off = (size_t)((ptrdiff_t)base + (ptrdiff_t)rw[r].roff);
            if (rw[r].cells == rw[r].n) {
                kernel_cells_all(&sr->w[off], &sr->wz[off], &sr->wzz[off], &sr->hits[off], rw[r].n,
                                 &sr->kw[rw[r].woff], z, zz);
                added += rw[r].cells;
            } else {
                added += kernel_cells(&sr->w[off], &sr->wz[off], &sr->wzz[off], &sr->hits[off], rw[r].n,
                                      &sr->kw[rw[r].woff], &sr->km[rw[r].woff], z, zz);
            }
        }
        return added;
    }
    for (r = 0; r < kn->nrows; r++) {
        const int32_t i = ic + rw[r].di;
        int32_t j = jc + rw[r].dj0, n = (int32_t)rw[r].n, c0 = 0;
        size_t off;
        if (i < 0 || i >= rows || i < wlo || i > whi) {
            continue;
        }
        if (j < 0) {
            c0 = -j; /* clipped on the left */
            j = 0;
        }
        n -= c0;
        if (n > cols - j) {
            n = cols - j;
        }
        if (n <= 0) {
            continue;
        }
        off = (size_t)i * (size_t)cols + (size_t)j;
        added += kernel_cells(&sr->w[off], &sr->wz[off], &sr->wzz[off], &sr->hits[off], (uint32_t)n,
                              &sr->kw[rw[r].woff + (uint32_t)c0], &sr->km[rw[r].woff + (uint32_t)c0], z, zz);
    }
    return added;
}

uint32_t hda_sr_kernel_splat(hda_sr_t *sr, const hda_grid_t *g, uint32_t kern, int32_t ic, int32_t jc, double pz)
{
    return kernel_splat_win(sr, g, kern, ic, jc, (float)pz, (float)(pz * pz), 0, (int32_t)g->rows - 1);
}

/* ------------------------------------------------------------------ the frame, in passes
 *
 * hda_sr_bp_begin (one part): the pose, the splat constants, the frame weight, the empty zone table
 * and the pool slices of the work units. hda_sr_bp_pixels (every part, its work units: the zone rows
 * of the FPA): each pixel's point, its zone kernel (built by the zone-phase's first pixel in scan
 * order, in the unit's slice of the pool) or its own footprint, and its outlier test against the map
 * as it stood before the frame; the result per pixel in sr->px. hda_sr_bp_splat (every part, its
 * stripes of HDA_SR_STRIPE_ROWS grid rows): every used pixel in scan order, its cells in the part's
 * rows. hda_sr_bp_end (one part): the tallies and the frame's PSF term. Nothing a part computes
 * depends on how many parts there are.
 */

/* The frame weight (A0 / A)^p of footprint fp, A its area in cells. */
static double frame_weight(const hda_grid_t *g, const hda_sr_cfg_t *cfg, const hda_sr_footprint_t *fp)
{
    const double area = 1.0 / (g->cell * g->cell * fabs(fp->m[0][0] * fp->m[1][1] - fp->m[0][1] * fp->m[1][0]));
    return (cfg->res_weight_power > 0.0) ? pow(area, -cfg->res_weight_power) : 1.0;
}

/* The point of pixel k at range r (fp->px, py, pz) from the frame's pose; returns h = p.z - t.z. */
static double pixel_point(const hda_sr_frame_t *fr, const hda_sensor_t *sensor, uint32_t k, double r,
                          hda_sr_footprint_t *fp)
{
    /* d = R ray, as hda_m3_apply */
    const float *ray = sensor->ray[k];
    const double x = (double)ray[0], y = (double)ray[1], z = (double)ray[2];
    const double dx = fr->R.m[0][0] * x + fr->R.m[0][1] * y + fr->R.m[0][2] * z;
    const double dy = fr->R.m[1][0] * x + fr->R.m[1][1] * y + fr->R.m[1][2] * z;
    const double dz = fr->R.m[2][0] * x + fr->R.m[2][1] * y + fr->R.m[2][2] * z;
    fp->px = fr->t.x + r * dx;
    fp->py = fr->t.y + r * dy;
    fp->pz = fr->t.z + r * dz;
    return fp->pz - fr->t.z;
}

/* 1 when pixel k carries a usable range. */
static int pixel_usable(const hda_sensor_t *sensor, const hda_frame_t *frame, uint32_t k)
{
    if (frame->flags != NULL && (frame->flags[k] & HDA_PIX_BAD_MASK) != 0u) {
        return 0;
    }
    return hda_sensor_range_ok(&sensor->cfg, (double)frame->range[k]);
}

/* The own footprint of pixel k (its point, m and extents): 1, or 0 when it has none. */
static int pixel_footprint(const hda_sr_frame_t *fr, const hda_sensor_t *sensor, const hda_sr_cfg_t *cfg,
                           const hda_frame_t *frame, uint32_t k, hda_sr_footprint_t *fp)
{
    const uint32_t cols = sensor->cfg.cols;
    double e[4], det, h;
    memset(fp, 0, sizeof *fp);
    h = pixel_point(fr, sensor, k, (double)frame->range[k], fp);
    if (!pixel_edges_at(&sensor->cfg, &fr->R, k % cols, k / cols, h, cfg->footprint_scale, e, &det, fp)) {
        return 0;
    }
    footprint_matrix(e, det, fp);
    return 1;
}

/* Grid rows a footprint's square can reach, clamped to the grid: 0 when none. */
static int footprint_rows(const hda_grid_t *g, const hda_sr_footprint_t *fp, int32_t *r_lo, int32_t *r_hi)
{
    const double lo = clampd((fp->py - fp->ext_y - g->y0) / g->cell - 1.0, -1.0, (double)g->rows);
    const double hi = clampd((fp->py + fp->ext_y - g->y0) / g->cell + 1.0, -1.0, (double)g->rows);
    *r_lo = (floor_i(lo) > 0) ? floor_i(lo) : 0;
    *r_hi = (floor_i(hi) < (int32_t)g->rows - 1) ? floor_i(hi) : (int32_t)g->rows - 1;
    return *r_lo <= *r_hi;
}

/* The zone's centre pixel (the centre of its part of the FPA) of pixel (u, v). */
static void zone_centre(const hda_sensor_cfg_t *s, uint32_t u, uint32_t v, uint32_t *zu, uint32_t *zv)
{
    const uint32_t zsp = (uint32_t)HDA_SR_ZONE_SIDE_PX;
    const uint32_t u0 = (u / zsp) * zsp, u1 = (u0 + zsp < s->cols) ? u0 + zsp : s->cols;
    const uint32_t v0 = (v / zsp) * zsp, v1 = (v0 + zsp < s->rows) ? v0 + zsp : s->rows;
    *zu = (u0 + u1) / 2u;
    *zv = (v0 + v1) / 2u;
}

/* The position of a pixel's point in cells of g, (fx, fy) (inv_cell = 1 / g->cell): 1 when it lies
 * within HDA_SR_MAX_FOOTPRINT_CELLS / 2 + 2 cells of the grid, 0 beyond, where no footprint of the
 * point can reach the grid. */
static int point_near_grid(const hda_grid_t *g, double inv_cell, const hda_sr_footprint_t *fp, double *fx,
                           double *fy)
{
    const double lim = 0.5 * (double)HDA_SR_MAX_FOOTPRINT_CELLS + 2.0;
    *fx = (fp->px - g->x0) * inv_cell;
    *fy = (fp->py - g->y0) * inv_cell;
    return *fx > -lim && *fx < (double)g->cols + lim && *fy > -lim && *fy < (double)g->rows + lim;
}

/* The frame weight w_f = (A0 / A)^p from the frame's first footprint in scan order: the first pixel
 * with a usable range whose point lies below the sensor and near the grid gives it, from the
 * footprint of its zone's centre pixel on its plane (the footprint its zone kernel is built from),
 * or its own footprint where the zone's centre pixel has none; 1 when no pixel has a footprint. A
 * pass of its own before the pixel pass, so that every part's kernels carry the same w_f. */
static double frame_first_weight(const hda_sr_frame_t *fr, const hda_sensor_t *sensor, const hda_grid_t *g,
                                 const hda_sr_cfg_t *cfg, const hda_frame_t *frame)
{
    const uint32_t cols = sensor->cfg.cols, npx = cols * sensor->cfg.rows;
    const double inv_cell = 1.0 / g->cell;
    const double maxext = 0.5 * (double)HDA_SR_MAX_FOOTPRINT_CELLS * g->cell;
    uint32_t k;
    for (k = 0; k < npx; k++) {
        const uint32_t u = k % cols, v = k / cols;
        hda_sr_footprint_t fp;
        double e[4], det, h, fx, fy;
        uint32_t zu, zv;
        if (!pixel_usable(sensor, frame, k)) {
            continue;
        }
        memset(&fp, 0, sizeof fp);
        h = pixel_point(fr, sensor, k, (double)frame->range[k], &fp);
        if (!(h < 0.0) || !point_near_grid(g, inv_cell, &fp, &fx, &fy)) {
            continue;
        }
        zone_centre(&sensor->cfg, u, v, &zu, &zv);
        if (pixel_edges_at(&sensor->cfg, &fr->R, zu, zv, h, cfg->footprint_scale, e, &det, &fp)) {
            if (fp.ext_x > maxext || fp.ext_y > maxext) {
                continue; /* a zone too coarse to use: its pixels are not back-projected */
            }
        } else if (!pixel_edges_at(&sensor->cfg, &fr->R, u, v, h, cfg->footprint_scale, e, &det, &fp)) {
            continue;
        }
        footprint_matrix(e, det, &fp);
        return frame_weight(g, cfg, &fp);
    }
    return 1.0;
}

void hda_sr_bp_begin(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                     const hda_frame_t *frame, const hda_pose_t *pose)
{
    hda_sr_frame_t *fr = &sr->fr;
    const uint32_t rows = sensor->cfg.rows;
    const uint32_t nunits = (rows + (uint32_t)HDA_SR_ZONE_SIDE_PX - 1u) / (uint32_t)HDA_SR_ZONE_SIDE_PX;
    uint32_t u;
    fr->R = hda_q_to_m3(pose->q);
    fr->t = pose->t;
    hda_sr_splat_prepare(&fr->sk, &sensor->cfg, cfg);
    hda_sr_kernel_reset(sr);
    fr->nunits = nunits;
    for (u = 0; u < nunits; u++) {
        hda_sr_unit_t *un = &sr->unit[u];
        memset(un, 0, sizeof *un);
        un->n_krow = (uint32_t)(((uint64_t)u * (uint64_t)HDA_SR_KERNEL_ROWS) / nunits);
        un->krow_end = (uint32_t)(((uint64_t)(u + 1u) * (uint64_t)HDA_SR_KERNEL_ROWS) / nunits);
        un->n_kw = (uint32_t)(((uint64_t)u * (uint64_t)HDA_SR_KERNEL_WEIGHTS) / nunits);
        un->kw_end = (uint32_t)(((uint64_t)(u + 1u) * (uint64_t)HDA_SR_KERNEL_WEIGHTS) / nunits);
        un->best_d2 = 1.0e300;
        un->best_k = UINT32_MAX;
    }
    memset(fr->cells, 0, sizeof fr->cells);
    fr->w_frame = frame_first_weight(fr, sensor, g, cfg, frame);
}

/* The zone state of zone-phase zi, building its kernel in the unit's slice when it has none: the
 * footprint of the zone's centre pixel (zu, zv) on the plane h of the pixel that asks
 * (HDA_SR_ZONE_EXACT when the centre pixel has no footprint or no kernel is possible). */
static uint16_t zone_state(hda_sr_t *sr, hda_sr_unit_t *un, uint32_t part, const hda_grid_t *g,
                           const hda_sensor_cfg_t *s, const hda_sr_cfg_t *cfg, uint32_t zi, uint32_t zu, uint32_t zv,
                           double h, double ox, double oy)
{
    const double maxext = 0.5 * (double)HDA_SR_MAX_FOOTPRINT_CELLS * g->cell;
    hda_sr_footprint_t fp;
    double e[4], det;
    if (sr->zone[zi] != HDA_SR_ZONE_EMPTY) {
        return sr->zone[zi];
    }
    memset(&fp, 0, sizeof fp);
    if (!pixel_edges_at(s, &sr->fr.R, zu, zv, h, cfg->footprint_scale, e, &det, &fp)) {
        sr->zone[zi] = HDA_SR_ZONE_EXACT;
        return HDA_SR_ZONE_EXACT;
    }
    if (fp.ext_x > maxext || fp.ext_y > maxext) {
        sr->zone[zi] = HDA_SR_ZONE_COARSE;
        return HDA_SR_ZONE_COARSE;
    }
    footprint_matrix(e, det, &fp);
    sr->zone[zi] = (kernel_build_in(sr, un, zi, part, g, &sr->fr.sk, &fp, (float)sr->fr.w_frame, ox, oy) != 0)
                       ? (uint16_t)HDA_SR_ZONE_EXACT
                       : (uint16_t)(zi + 1u);
    return sr->zone[zi];
}

/* The pixel pass of pixel k (u, v) of unit un: its record sr->px[k] and its tally. */
static void pixel_pass(hda_sr_t *sr, hda_sr_unit_t *un, uint32_t part, const hda_sensor_t *sensor,
                       const hda_grid_t *g, const hda_sr_cfg_t *cfg, const hda_frame_t *frame, uint32_t u, uint32_t v)
{
    const uint32_t cols = sensor->cfg.cols, k = v * cols + u;
    const uint32_t zsp = (uint32_t)HDA_SR_ZONE_SIDE_PX, zcols = (cols + zsp - 1u) / zsp;
    const double inv_cell = 1.0 / g->cell;
    const double maxext = 0.5 * (double)HDA_SR_MAX_FOOTPRINT_CELLS * g->cell;
    const double gx1 = g->x0 + (double)g->cols * g->cell, gy1 = g->y0 + (double)g->rows * g->cell;
    hda_sr_px_t *rec = &sr->px[k];
    hda_sr_footprint_t fp;
    double h, d2;
    int32_t ic, jc, pi, pj, r_lo, r_hi;
    uint16_t zs;
    rec->zs = 0u;
    if (frame->flags != NULL && (frame->flags[k] & HDA_PIX_BAD_MASK) != 0u) {
        un->px_flagged++;
        return;
    }
    if (!hda_sensor_range_ok(&sensor->cfg, (double)frame->range[k])) {
        un->px_no_return++;
        return;
    }
    memset(&fp, 0, sizeof fp);
    h = pixel_point(&sr->fr, sensor, k, (double)frame->range[k], &fp);
    if (!(h < 0.0)) {
        un->px_off_dem++; /* the plane of the pixel is not below the sensor */
        return;
    }
    {
        /* the cell under the point and the phase point nearest to it */
        double fx, fy;
        if (!point_near_grid(g, inv_cell, &fp, &fx, &fy)) {
            un->px_off_dem++;
            return;
        }
        jc = floor_i(fx);
        ic = floor_i(fy);
        pj = (int32_t)((fx - (double)jc) * (double)HDA_SR_PHASES);
        pi = (int32_t)((fy - (double)ic) * (double)HDA_SR_PHASES);
        pj = (pj < HDA_SR_PHASES) ? pj : HDA_SR_PHASES - 1;
        pi = (pi < HDA_SR_PHASES) ? pi : HDA_SR_PHASES - 1;
    }
    {
        uint32_t zu, zv;
        zone_centre(&sensor->cfg, u, v, &zu, &zv);
        zs = zone_state(sr, un, part, g, &sensor->cfg, cfg,
                        ((v / zsp) * zcols + u / zsp) * (uint32_t)(HDA_SR_PHASES * HDA_SR_PHASES) +
                            (uint32_t)(pi * HDA_SR_PHASES + pj),
                        zu, zv, h, ((double)pj + 0.5) / (double)HDA_SR_PHASES - 0.5,
                        ((double)pi + 0.5) / (double)HDA_SR_PHASES - 0.5);
    }
    if (zs == HDA_SR_ZONE_COARSE) {
        un->px_coarse++;
        return;
    }
    if (zs == HDA_SR_ZONE_EXACT) {
        /* its own footprint */
        double e[4], det;
        uint32_t kc_i, kc_j;
        if (!pixel_edges_at(&sensor->cfg, &sr->fr.R, u, v, h, cfg->footprint_scale, e, &det, &fp) ||
            fp.px + fp.ext_x < g->x0 || fp.px - fp.ext_x > gx1 || fp.py + fp.ext_y < g->y0 || fp.py - fp.ext_y > gy1 ||
            !footprint_rows(g, &fp, &r_lo, &r_hi)) {
            un->px_off_dem++;
            return;
        }
        if (fp.ext_x > maxext || fp.ext_y > maxext) {
            un->px_coarse++;
            return;
        }
        if (hda_grid_cell_of(g, fp.px, fp.py, &kc_i, &kc_j) && is_outlier(sr, cfg, kc_i * g->cols + kc_j, fp.pz)) {
            un->px_outlier++;
            return;
        }
    } else {
        const hda_sr_kernel_t *kn = &sr->kern[zs - 1u];
        if (fp.px + kn->ext_x < g->x0 || fp.px - kn->ext_x > gx1 || fp.py + kn->ext_y < g->y0 ||
            fp.py - kn->ext_y > gy1 || kn->nrows == 0u) {
            un->px_off_dem++;
            return;
        }
        r_lo = (ic + kn->di_lo > 0) ? ic + kn->di_lo : 0;
        r_hi = (ic + kn->di_hi < (int32_t)g->rows - 1) ? ic + kn->di_hi : (int32_t)g->rows - 1;
        if (r_lo > r_hi) {
            un->px_off_dem++;
            return;
        }
        if (ic >= 0 && jc >= 0 && ic < (int32_t)g->rows && jc < (int32_t)g->cols &&
            is_outlier(sr, cfg, (uint32_t)ic * g->cols + (uint32_t)jc, fp.pz)) {
            un->px_outlier++;
            return;
        }
    }
    rec->zs = zs;
    rec->ic = ic;
    rec->jc = jc;
    rec->r_lo = r_lo;
    rec->r_hi = r_hi;
    rec->z = (float)fp.pz;
    rec->zz = (float)(fp.pz * fp.pz);
    un->px_used++;
    d2 = ((double)u - sensor->cfg.cx) * ((double)u - sensor->cfg.cx) +
         ((double)v - sensor->cfg.cy) * ((double)v - sensor->cfg.cy);
    if (d2 < un->best_d2) {
        un->best_d2 = d2; /* the PSF takes the central pixel's own footprint */
        un->best_k = k;
    }
}

void hda_sr_bp_pixels(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                      const hda_frame_t *frame, uint32_t part, uint32_t nparts)
{
    const uint32_t cols = sensor->cfg.cols, rows = sensor->cfg.rows, zsp = (uint32_t)HDA_SR_ZONE_SIDE_PX;
    uint32_t un, u, v;
    for (un = part; un < sr->fr.nunits; un += nparts) {
        const uint32_t v1 = ((un + 1u) * zsp < rows) ? (un + 1u) * zsp : rows;
        for (v = un * zsp; v < v1; v++) {
            for (u = 0; u < cols; u++) {
                pixel_pass(sr, &sr->unit[un], part, sensor, g, cfg, frame, u, v);
            }
        }
    }
}

/* Cells of used pixel k in grid rows wlo .. whi. */
static uint32_t pixel_splat(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                            const hda_frame_t *frame, uint32_t k, int32_t wlo, int32_t whi)
{
    const hda_sr_px_t *rec = &sr->px[k];
    if (rec->zs == HDA_SR_ZONE_EXACT) {
        const splat_acc_t acc = {sr->w, sr->wz, sr->wzz, sr->hits, wlo, whi};
        hda_sr_footprint_t fp;
        if (!pixel_footprint(&sr->fr, sensor, cfg, frame, k, &fp)) {
            return 0u; /* not reached: the pixel pass found its footprint */
        }
        return splat_core(&acc, g, &sr->fr.sk, &fp, (float)sr->fr.w_frame);
    }
    return kernel_splat_win(sr, g, (uint32_t)rec->zs - 1u, rec->ic, rec->jc, rec->z, rec->zz, wlo, whi);
}

void hda_sr_bp_splat(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                     const hda_frame_t *frame, uint32_t part, uint32_t nparts)
{
    const uint32_t npx = sensor->cfg.cols * sensor->cfg.rows, sr_rows = (uint32_t)HDA_SR_STRIPE_ROWS;
    uint32_t k, cells = 0u;
    for (k = 0; k < npx; k++) {
        const hda_sr_px_t *rec = &sr->px[k];
        uint32_t st, s1;
        if (rec->zs == 0u) {
            continue;
        }
        if (nparts == 1u) {
            cells += pixel_splat(sr, sensor, g, cfg, frame, k, rec->r_lo, rec->r_hi);
            continue;
        }
        /* the part's stripes among those the pixel's rows cross */
        st = (uint32_t)rec->r_lo / sr_rows;
        s1 = (uint32_t)rec->r_hi / sr_rows;
        st += (part + nparts - st % nparts) % nparts;
        for (; st <= s1; st += nparts) {
            const int32_t a = (int32_t)(st * sr_rows), b = a + (int32_t)sr_rows - 1;
            cells += pixel_splat(sr, sensor, g, cfg, frame, k, (rec->r_lo > a) ? rec->r_lo : a,
                                 (rec->r_hi < b) ? rec->r_hi : b);
        }
    }
    sr->fr.cells[part] = cells;
}

int hda_sr_bp_end(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                  const hda_frame_t *frame, uint32_t nparts, hda_frame_result_t *res)
{
    hda_sr_footprint_t fc;
    double best_d2 = 1.0e300;
    uint32_t u, p, best_k = UINT32_MAX, cells = 0u;
    for (u = 0; u < sr->fr.nunits; u++) {
        const hda_sr_unit_t *un = &sr->unit[u];
        res->px_flagged += un->px_flagged;
        res->px_no_return += un->px_no_return;
        res->px_off_dem += un->px_off_dem;
        res->px_outlier += un->px_outlier;
        res->px_coarse += un->px_coarse;
        res->px_used += un->px_used;
        if (un->best_d2 < best_d2) {
            best_d2 = un->best_d2;
            best_k = un->best_k;
        }
    }
    for (p = 0; p < nparts && p < (uint32_t)HDA_MAX_PARTS; p++) {
        cells += sr->fr.cells[p];
    }
    res->cells_hit += cells;
    if (res->px_used == 0u || cells == 0u || best_k == UINT32_MAX) {
        return HDA_ERR_NO_DATA;
    }
    if (pixel_footprint(&sr->fr, sensor, cfg, frame, best_k, &fc)) {
        psf_accumulate(sr, g, &fc, sr->fr.w_frame * (double)cells);
    }
    return HDA_OK;
}
