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
 * [0, 1]; after N iterations from z_0 = d the overall response to the terrain
 * is 1 - (1 - H)(1 - beta H)^N, in [0, 1] for beta <= 1 (no ringing growth), and
 * the noise gain (that response over H) at most 1 + N beta.
 */
#include <math.h>
#include <stddef.h>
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

/* Power iterations per singular triplet, and the residual that ends the expansion. */
#define HDA_PSF_POWER_ITERS 60
#define HDA_PSF_RANK_TOL 0.01

/*
 * Separable expansion of the PSF, psf ~ sum_k s_k u_k v_k^T (truncated SVD by
 * power iteration with deflation, bounded), so that convolving costs
 * 2 (2h + 1) multiply-adds per cell and term instead of (2h + 1)^2.
 */
static void psf_separate(hda_sr_t *sr)
{
    const int h = (int)sr->psf_half, n = 2 * h + 1, side = HDA_PSF_MAX_SIDE, H = HDA_PSF_MAX_HALF;
    double R[HDA_PSF_MAX_SIDE][HDA_PSF_MAX_SIDE];
    double total = 0.0, resid = 0.0;
    int a, b, k, it;
    for (a = 0; a < n; a++) {
        for (b = 0; b < n; b++) {
            R[a][b] = (double)sr->psf[(a - h + H) * side + (b - h + H)];
            total += R[a][b] * R[a][b];
        }
    }
    sr->psf_rank = 0u;
    resid = total;
    for (k = 0; k < HDA_PSF_MAX_RANK && resid > HDA_PSF_RANK_TOL * HDA_PSF_RANK_TOL * total; k++) {
        double v[HDA_PSF_MAX_SIDE], u[HDA_PSF_MAX_SIDE], nv, sigma = 0.0;
        for (b = 0; b < n; b++) {
            v[b] = 1.0 / (1.0 + (double)((b - h) * (b - h))); /* smooth start, not orthogonal to a PSF */
        }
        for (it = 0; it < HDA_PSF_POWER_ITERS; it++) {
            /* u = R v, v = R^T u, normalise */
            for (a = 0; a < n; a++) {
                double sum = 0.0;
                for (b = 0; b < n; b++) {
                    sum += R[a][b] * v[b];
                }
                u[a] = sum;
            }
            nv = 0.0;
            for (b = 0; b < n; b++) {
                double sum = 0.0;
                for (a = 0; a < n; a++) {
                    sum += R[a][b] * u[a];
                }
                v[b] = sum;
                nv += sum * sum;
            }
            nv = sqrt(nv);
            if (!(nv > 0.0)) {
                break;
            }
            for (b = 0; b < n; b++) {
                v[b] /= nv;
            }
        }
        for (a = 0; a < n; a++) {
            double sum = 0.0;
            for (b = 0; b < n; b++) {
                sum += R[a][b] * v[b];
            }
            u[a] = sum;
            sigma += sum * sum;
        }
        sigma = sqrt(sigma);
        if (!(sigma > 0.0)) {
            break;
        }
        resid = 0.0;
        for (a = 0; a < n; a++) {
            u[a] /= sigma;
            for (b = 0; b < n; b++) {
                R[a][b] -= sigma * u[a] * v[b];
                resid += R[a][b] * R[a][b];
            }
        }
        for (a = 0; a < n; a++) {
            sr->psf_u[k][a] = (float)u[a];
            sr->psf_v[k][a] = (float)v[a];
        }
        sr->psf_s[k] = (float)sigma;
        sr->psf_rank = (uint32_t)k + 1u;
    }
    sr->psf_rank_residual = (total > 0.0) ? sqrt(resid / total) : 0.0;
}

/* Frequency samples per cycle of the PSF tail test (a power of 2). */
#define HDA_PSF_TAIL_NF 64

/*
 * Largest magnitude of the separable PSF's transfer function where |fx| or |fy|
 * is at least a quarter cycle per cell, relative to its value at 0, bounded
 * from the 1-D factors' spectra: max over the two axes of
 * sum_k s_k max_high |U_k| max |V_k| (and the converse), sampled every
 * 1 / HDA_PSF_TAIL_NF cycle per cell.
 */
static double psf_tail(const hda_sr_t *sr)
{
    const int h = (int)sr->psf_half;
    double cs[HDA_PSF_TAIL_NF], sn[HDA_PSF_TAIL_NF];
    double tail_u = 0.0, tail_v = 0.0, dc = 0.0;
    uint32_t k;
    int m, d, f;
    for (m = 0; m < HDA_PSF_TAIL_NF; m++) {
        double a = 2.0 * 3.14159265358979323846 * (double)m / (double)HDA_PSF_TAIL_NF;
        cs[m] = cos(a);
        sn[m] = sin(a);
    }
    for (k = 0; k < sr->psf_rank; k++) {
        double hi[2] = {0.0, 0.0}, mx[2] = {0.0, 0.0}, zero[2] = {0.0, 0.0};
        int t;
        for (t = 0; t < 2; t++) {
            const float *fac = (t == 0) ? sr->psf_u[k] : sr->psf_v[k];
            for (f = 0; f <= HDA_PSF_TAIL_NF / 2; f++) {
                double re = 0.0, im = 0.0, mag;
                for (d = -h; d <= h; d++) {
                    int idx = ((f * d) % HDA_PSF_TAIL_NF + HDA_PSF_TAIL_NF) % HDA_PSF_TAIL_NF;
                    re += (double)fac[d + h] * cs[idx];
                    im -= (double)fac[d + h] * sn[idx];
                }
                mag = sqrt(re * re + im * im);
                if (f == 0) {
                    zero[t] = re;
                }
                if (mag > mx[t]) {
                    mx[t] = mag;
                }
                if (4 * f >= HDA_PSF_TAIL_NF && mag > hi[t]) {
                    hi[t] = mag;
                }
            }
        }
        dc += (double)sr->psf_s[k] * zero[0] * zero[1];
        tail_u += (double)sr->psf_s[k] * hi[0] * mx[1];
        tail_v += (double)sr->psf_s[k] * mx[0] * hi[1];
    }
    if (!(fabs(dc) > 0.0)) {
        return 1.0;
    }
    return ((tail_u > tail_v) ? tail_u : tail_v) / fabs(dc);
}

/*
 * Convolution: out = (sum_k s_k u_k v_k^T) * in over the grid, cells outside
 * contributing 0. Row by row: per term a vertical pass with u_k into a row
 * buffer padded with h zeros on each side, then a horizontal pass with
 * s_k v_k accumulated into the output row. Each output is summed tap by tap
 * in increasing offset, the vertical pass over the rows inside the grid, the
 * horizontal one over every tap (a padding zero adds +-0), the terms in turn:
 * per cell the operation order of the former scalar loops, so the same
 * floats up to the sign of an exactly zero sum.
 *
 * The inner loops work on blocks of HDA_CONV_BLOCK adjacent cells held in as
 * many independent accumulators: a loop body that gcc -O2 vectorises as one
 * basic block (SLP: 8 SSE2 / NEON vectors of 4 floats, each lane doing the
 * scalar loop's operations in its order; -ffp-contract=off keeps the
 * multiply and the add apart). Other compilers or targets run it as scalar
 * code with the same results.
 */
#define HDA_CONV_BLOCK 32
#define HDA_REP32(M) \
    M(0) M(1) M(2) M(3) M(4) M(5) M(6) M(7) M(8) M(9) M(10) M(11) M(12) M(13) M(14) M(15) \
    M(16) M(17) M(18) M(19) M(20) M(21) M(22) M(23) M(24) M(25) M(26) M(27) M(28) M(29) M(30) M(31)

#if (HDA_DEM_MAX_COLS + 2 * HDA_PSF_MAX_HALF) > HDA_DEM_MAX_CELLS
#error "the convolution's row buffer (a scratch array) needs HDA_DEM_MAX_COLS + 2 HDA_PSF_MAX_HALF cells"
#endif

/* out[t] = (init ? init[t] : 0) + w[0] p[t] + w[1] p[stride + t] + ... + w[nt - 1] p[(nt - 1) stride + t],
 * t < HDA_CONV_BLOCK, added left to right. init may be out. */
#define HDA_CONV_DECL(t) float a##t;
#define HDA_CONV_INIT(t) a##t = init[t];
#define HDA_CONV_ZERO(t) a##t = 0.0f;
#define HDA_CONV_TAP(t) a##t += wd * q[t];
#define HDA_CONV_STORE(t) out[t] = a##t;
static void taps_block(float *out, const float *init, const float *p, size_t stride, const float *w, int nt)
{
    int d;
    HDA_REP32(HDA_CONV_DECL)
    if (init != NULL) {
        HDA_REP32(HDA_CONV_INIT)
    } else {
        HDA_REP32(HDA_CONV_ZERO)
    }
    for (d = 0; d < nt; d++) {
        const float wd = w[d];
        const float *q = p + (size_t)d * stride;
        HDA_REP32(HDA_CONV_TAP)
    }
    HDA_REP32(HDA_CONV_STORE)
}

/* taps_block over count cells: blocks, then the remainder cell by cell (same order). */
static void taps_run(float *out, const float *init, const float *p, size_t stride, const float *w, int nt, int count)
{
    int j = 0, d;
    for (; j + HDA_CONV_BLOCK <= count; j += HDA_CONV_BLOCK) {
        taps_block(&out[j], (init != NULL) ? &init[j] : NULL, &p[j], stride, w, nt);
    }
    for (; j < count; j++) {
        float a = (init != NULL) ? init[j] : 0.0f;
        for (d = 0; d < nt; d++) {
            a += w[d] * p[(size_t)d * stride + (size_t)j];
        }
        out[j] = a;
    }
}

/*
 * Folded taps of an even (op +) or odd (op -) factor, for the coarse path:
 * out[t] = (init ? init[t] : 0) + wc pc[t] + sum_{j < m} w[j] (pa[j stride + t] op pb[-j stride + t]),
 * t < HDA_CONV_BLOCK, pc NULL for no centre tap: half the multiplications of taps_block.
 */
#define HDA_FOLD_FN(NAME, OP) \
    static void NAME(float *out, const float *init, const float *pc, float wc, const float *pa, const float *pb, \
                     ptrdiff_t stride, const float *w, int m) \
    { \
        int j; \
        HDA_REP32(HDA_CONV_DECL) \
        if (init != NULL) { \
            HDA_REP32(HDA_CONV_INIT) \
        } else { \
            HDA_REP32(HDA_CONV_ZERO) \
        } \
        if (pc != NULL) { \
            const float wd = wc; \
            const float *q = pc; \
            HDA_REP32(HDA_CONV_TAP) \
        } \
        for (j = 0; j < m; j++) { \
            const float wd = w[j]; \
            const float *qa = pa + (ptrdiff_t)j * stride, *qb = pb - (ptrdiff_t)j * stride; \
            HDA_REP32(HDA_FOLD_TAP_##OP) \
        } \
        HDA_REP32(HDA_CONV_STORE) \
    }
#define HDA_FOLD_TAP_ADD(t) a##t += wd * (qa[t] + qb[t]);
#define HDA_FOLD_TAP_SUB(t) a##t += wd * (qa[t] - qb[t]);
HDA_FOLD_FN(fold_block_even, ADD)
HDA_FOLD_FN(fold_block_odd, SUB)

/* The folded taps over count cells (odd: the odd factor's form), the remainder cell by cell. */
static void fold_run(float *out, const float *init, const float *pc, float wc, const float *pa, const float *pb,
                     ptrdiff_t stride, const float *w, int m, int odd, int count)
{
    int t = 0, j;
    for (; t + HDA_CONV_BLOCK <= count; t += HDA_CONV_BLOCK) {
        const float *in0 = (init != NULL) ? &init[t] : NULL, *c0 = (pc != NULL) ? &pc[t] : NULL;
        if (odd) {
            fold_block_odd(&out[t], in0, c0, wc, &pa[t], &pb[t], stride, w, m);
        } else {
            fold_block_even(&out[t], in0, c0, wc, &pa[t], &pb[t], stride, w, m);
        }
    }
    for (; t < count; t++) {
        float a = (init != NULL) ? init[t] : 0.0f;
        if (pc != NULL) {
            a += wc * pc[t];
        }
        for (j = 0; j < m; j++) {
            const float x = pa[(ptrdiff_t)j * stride + t], y = pb[-(ptrdiff_t)j * stride + t];
            a += w[j] * (odd ? x - y : x + y);
        }
        out[t] = a;
    }
}

/*
 * Two even factors over the same input, sharing its loads (the vertical pass of two terms):
 * outX[t] = wcX pc[t] + sum_{j < m} wX[j] (pa[j stride + t] + pb[-j stride + t]), X = 0, 1,
 * t < HDA_CONV_BLOCK / 2 (16 cells: 8 vector accumulators). The pointers read only (restrict lets
 * gcc vectorise the loop body).
 */
#define HDA_REP16(M) M(0) M(1) M(2) M(3) M(4) M(5) M(6) M(7) M(8) M(9) M(10) M(11) M(12) M(13) M(14) M(15)
#define HDA_DUAL_DECL(t) float a##t = wc0 * pc[t], b##t = wc1 * pc[t];
#define HDA_DUAL_TAP0(t) a##t += w0d * (qa[t] + qb[t]);
#define HDA_DUAL_TAP1(t) b##t += w1d * (qa[t] + qb[t]);
#define HDA_DUAL_STORE(t) out0[t] = a##t; out1[t] = b##t;
static void fold_block_dual(float *restrict out0, float *restrict out1, const float *restrict pc, float wc0,
                            float wc1, const float *restrict pa, const float *restrict pb, ptrdiff_t stride,
                            const float *restrict w0, const float *restrict w1, int m)
{
    int j;
    HDA_REP16(HDA_DUAL_DECL)
    for (j = 0; j < m; j++) {
        const float w0d = w0[j], w1d = w1[j];
        const float *qa = pa + (ptrdiff_t)j * stride, *qb = pb - (ptrdiff_t)j * stride;
        HDA_REP16(HDA_DUAL_TAP0)
        HDA_REP16(HDA_DUAL_TAP1)
    }
    HDA_REP16(HDA_DUAL_STORE)
}

/* fold_block_dual over count cells, the remainder cell by cell. */
static void fold_run_dual(float *out0, float *out1, const float *pc, float wc0, float wc1, const float *pa,
                          const float *pb, ptrdiff_t stride, const float *w0, const float *w1, int m, int count)
{
    int t = 0, j;
    for (; t + HDA_CONV_BLOCK / 2 <= count; t += HDA_CONV_BLOCK / 2) {
        fold_block_dual(&out0[t], &out1[t], &pc[t], wc0, wc1, &pa[t], &pb[t], stride, w0, w1, m);
    }
    for (; t < count; t++) {
        float a = wc0 * pc[t], b = wc1 * pc[t];
        for (j = 0; j < m; j++) {
            const float x = pa[(ptrdiff_t)j * stride + t] + pb[-(ptrdiff_t)j * stride + t];
            a += w0[j] * x;
            b += w1[j] * x;
        }
        out0[t] = a;
        out1[t] = b;
    }
}

/* Offsets [lo, hi] within -h..h outside of which the factor f (indexed -h..h) is exactly 0. */
static void factor_support(const float *f, int h, int *lo, int *hi)
{
    int a = -h, b = h;
    while (a < b && f[a] == 0.0f) {
        a++;
    }
    while (b > a && f[b] == 0.0f) {
        b--;
    }
    *lo = a;
    *hi = b;
}

/*
 * Coarse evaluation: the convolution exactly at the cells of even row and
 * column (and at the lattice points just outside the grid that the
 * interpolator reaches; zero input there), then the other three cells in four
 * by 8-tap Lagrange midpoint interpolation, first along columns, then along
 * rows. It costs 3/8 of the exact taps. Used when the PSF's transfer function
 * is below HDA_PSF_COARSE_TAIL beyond a quarter cycle per cell (the lattice's
 * Nyquist frequency): then H x, whatever x, hardly holds a frequency the
 * lattice cannot carry (docs/algorithms.md).
 */
#define HDA_CONV_IA 4 /* interpolator half-length: 2 HDA_CONV_IA taps */

/* Coarse lattice: rows 2q, q = 1 - HDA_CONV_IA .. qlo + qn - 1; columns 2p likewise. */
typedef struct coarse_dims {
    int qn, pn; /* lattice rows and columns (qlo = plo = 1 - HDA_CONV_IA) */
    int pad;    /* zeros on each side of the row buffer (even) */
    int len;    /* row buffer length, cols + 2 pad */
} coarse_dims_t;

/* 1 when the coarse evaluation of a rows x cols grid fits its work space (one scratch array,
 * and the column-interpolated rows in the output array). */
static int coarse_dims(int rows, int cols, int h, coarse_dims_t *cd)
{
    size_t need;
    cd->qn = (rows - 2) / 2 + 2 * HDA_CONV_IA;
    cd->pn = (cols - 2) / 2 + 2 * HDA_CONV_IA;
    cd->pad = h + 2 * HDA_CONV_IA + ((h % 2 != 0) ? 1 : 0);
    cd->len = cols + 2 * cd->pad;
    need = (size_t)cd->qn * (size_t)cd->pn + 2u * (size_t)cd->len + 2u * (size_t)(cd->len / 2 + 1) +
           (size_t)cd->pn + (size_t)cols;
    return rows >= 8 && cols >= 8 && cd->pn <= cols && need <= (size_t)HDA_DEM_MAX_CELLS;
}

/* ev[j] = row[2 j], od[j] = row[2 j + 1], j < n; blocks that gcc -O2 vectorises. */
static void deinterleave(float *restrict ev, float *restrict od, const float *restrict row, size_t n)
{
    size_t j = 0u, t;
    for (; j + 8u <= n; j += 8u) {
        for (t = 0u; t < 8u; t++) {
            ev[j + t] = row[2u * (j + t)];
            od[j + t] = row[2u * (j + t) + 1u];
        }
    }
    for (; j < n; j++) {
        ev[j] = row[2u * j];
        od[j] = row[2u * j + 1u];
    }
}

/* row[2 j] = ev[j], row[2 j + 1] = od[j], j < n. */
static void interleave(float *restrict row, const float *restrict ev, const float *restrict od, size_t n)
{
    size_t j = 0u, t;
    for (; j + 8u <= n; j += 8u) {
        for (t = 0u; t < 8u; t++) {
            row[2u * (j + t)] = ev[j + t];
            row[2u * (j + t) + 1u] = od[j + t];
        }
    }
    for (; j < n; j++) {
        row[2u * j] = ev[j];
        row[2u * j + 1u] = od[j];
    }
}

/* Relative asymmetry up to which a factor is taken as even or odd (its even or odd part is used). */
#define HDA_CONV_PARITY_TOL 1.0e-3

/*
 * A 1-D factor f (indexed -h..h) for the coarse path: its support [lo, hi]; par = +1 (even) or -1
 * (odd) when f(-d) = par f(d) to HDA_CONV_PARITY_TOL of its largest value, then f replaced by that
 * part (sym, indexed -h..h), else par = 0 and sym = f.
 */
typedef hda_sr_factor_t conv_factor_t; /* hda_sr.h: the plan of a convolution in rounds holds them */

static void factor_prepare(const float *f, int h, double scale, conv_factor_t *cf)
{
    double mx = 0.0, de = 0.0, dodd = 0.0;
    int d, lo, hi;
    for (d = -h; d <= h; d++) {
        double x = scale * (double)f[d + h], y = scale * (double)f[-d + h];
        mx = (fabs(x) > mx) ? fabs(x) : mx;
        de = (fabs(x - y) > de) ? fabs(x - y) : de;
        dodd = (fabs(x + y) > dodd) ? fabs(x + y) : dodd;
    }
    cf->par = (de <= HDA_CONV_PARITY_TOL * mx) ? 1 : ((dodd <= HDA_CONV_PARITY_TOL * mx) ? -1 : 0);
    for (d = -h; d <= h; d++) {
        double x = scale * (double)f[d + h], y = scale * (double)f[-d + h];
        cf->sym[d + h] = (float)((cf->par == 0) ? x : 0.5 * (x + (double)cf->par * y));
    }
    factor_support(&cf->sym[h], h, &lo, &hi);
    cf->lo = (int32_t)lo;
    cf->hi = (int32_t)hi;
    if (cf->par != 0) {
        /* the support of an even or odd factor is symmetric */
        cf->hi = (cf->hi > -cf->lo) ? cf->hi : -cf->lo;
        cf->lo = -cf->hi;
    }
}

/*
 * out[t] = sum_{d = lo..hi} f(d) p[d stride + t] for count cells, p centred (p + lo stride and
 * p + hi stride valid): folded when f is even or odd (pairs d, -d; the centre first), else tap by
 * tap (through f's support only).
 */
static void factor_run(float *out, const float *init, const float *p, ptrdiff_t stride, const conv_factor_t *cf,
                       int h, int count)
{
    const float *f = &cf->sym[h];
    if (cf->par != 0 && cf->hi > 0) {
        fold_run(out, init, (cf->par > 0) ? p : NULL, f[0], p + stride, p - stride, stride, &f[1], cf->hi,
                 cf->par < 0, count);
    } else {
        taps_run(out, init, p + (ptrdiff_t)cf->lo * stride, (size_t)stride, &f[cf->lo], cf->hi - cf->lo + 1, count);
    }
}

/* The 8-tap Lagrange midpoint interpolator folded: pairs (0, 1), (-1, 2), (-2, 3), (-3, 4) around a
 * half position (its response falls short of 1 by 1e-4 at 0.06 and 9e-4 at 0.08 cycle per cell). */
static const float conv_interp_fold[HDA_CONV_IA] = {1225.0f / 2048.0f, -245.0f / 2048.0f, 49.0f / 2048.0f,
                                                    -5.0f / 2048.0f};

/*
 * Horizontal pass of one term at the lattice columns, from the term's vertical pass in row
 * (row index 2p + pad + d for output p and offset d, pad even): added to crow, or written when
 * first. The row's even and odd halves go through ev and od.
 */
static void lattice_row(const conv_factor_t *v, const coarse_dims_t *cd, const float *row, float *ev, float *od,
                        const float *we, const float *wo, int elo, int ne, int olo, int no, float *crow, int first)
{
    const int qlo = 1 - HDA_CONV_IA;
    const float *init = first ? NULL : crow;
    int j;
    deinterleave(ev, od, row, (size_t)(cd->len / 2));
    if (v->par != 0) {
        /* offset d = 2j of output p: ev[p + pad / 2 + j]; d = 2j + 1: od[p + pad / 2 + j],
         * d = -(2j + 1): od[p + pad / 2 - 1 - j] */
        const float *ec = &ev[qlo + cd->pad / 2], *oc = &od[qlo + cd->pad / 2];
        const int me = v->hi / 2, mo = (v->hi + 1) / 2;
        if (me > 0 || v->par > 0) {
            fold_run(crow, init, (v->par > 0) ? ec : NULL, we[0], ec + 1, ec - 1, 1, &we[1], me, v->par < 0, cd->pn);
            init = crow;
        }
        if (mo > 0) {
            fold_run(crow, init, NULL, 0.0f, oc, oc - 1, 1, wo, mo, v->par < 0, cd->pn);
            init = crow;
        }
    } else {
        if (ne > 0) {
            taps_run(crow, init, &ev[qlo + (cd->pad + elo) / 2], 1u, we, ne, cd->pn);
            init = crow;
        }
        if (no > 0) {
            taps_run(crow, init, &od[qlo + (cd->pad + olo - 1) / 2], 1u, wo, no, cd->pn);
            init = crow;
        }
    }
    if (init == NULL) {
        for (j = 0; j < cd->pn; j++) {
            crow[j] = 0.0f;
        }
    }
}

/* work: HDA_DEM_MAX_CELLS floats (coarse_dims true), not in nor out; in NULL: the grid's indicator. */

/*
 * A convolution in passes over rows, each row's output independent of the others', so that the
 * passes can be split over parts (hda_sr_fin_*): conv_plan (one core) prepares the factors; then
 * the coarse path's lattice rows (conv_lattice), the odd grid rows at the lattice columns
 * (conv_cols) and the rows (conv_rows), or the exact path's rows (conv_exact). Each output is
 * computed by the same operations in the same order whatever rows a part takes.
 *
 * Work space (one scratch array): coarse, the lattice (qn x pn), then, when split, the odd rows at
 * the lattice columns (rows / 2 x pn) and one block of row buffers per part (conv_part_floats);
 * unsplit (one part, when the split does not fit) the row buffers follow the lattice and the odd
 * rows lie in out, where the row pass reads them last row first (the former single loop). Exact:
 * one row buffer of cols + 2 h per part.
 */

/* Row buffers of one part on the coarse path: row, row2, ev, od, tmp (pn + cols). */
static size_t conv_part_floats(const coarse_dims_t *cd, int cols)
{
    return 2u * (size_t)cd->len + 2u * (size_t)(cd->len / 2 + 1) + (size_t)cd->pn + (size_t)cols;
}

/* 1 when the split coarse layout of nparts fits one scratch array. */
static int coarse_split_fits(const coarse_dims_t *cd, int rows, int cols, uint32_t nparts)
{
    const size_t need = (size_t)cd->qn * (size_t)cd->pn + (size_t)(rows / 2) * (size_t)cd->pn +
                        (size_t)nparts * conv_part_floats(cd, cols);
    return need <= (size_t)HDA_DEM_MAX_CELLS;
}

/* The coarse evaluation applies when the PSF is smooth enough (sr->psf_coarse) and fits. */
static int use_coarse(const hda_sr_t *sr, const hda_grid_t *g)
{
    coarse_dims_t cd;
    return sr->psf_coarse != 0u && coarse_dims((int)g->rows, (int)g->cols, (int)sr->psf_half, &cd);
}

/*
 * The indicator's horizontal sums (in NULL), rank x pn floats, in part 0's row buffers, which the
 * lattice round of conv_ones does not use (and which hold conv_part_floats >= 4 cols + 56 >=
 * 8 pn floats: HDA_PSF_MAX_RANK <= 8); read by every part in that round, written by the plan.
 */
static float *conv_ones_v(const hda_sr_conv_t *cv)
{
    return cv->work + (size_t)cv->qn * (size_t)cv->pn + ((cv->split != 0u) ? (size_t)(cv->rows / 2) * (size_t)cv->pn : 0u);
}

static void conv_plan(const hda_sr_t *sr, const hda_grid_t *g, const float *in, float *out, float *work,
                      uint32_t nparts, hda_sr_conv_t *cv)
{
    const int h = (int)sr->psf_half;
    uint32_t k;
    int d;
    cv->in = in;
    cv->out = out;
    cv->work = work;
    cv->rows = (int32_t)g->rows;
    cv->cols = (int32_t)g->cols;
    cv->h = (int32_t)h;
    cv->coarse = use_coarse(sr, g) ? 1u : 0u;
    cv->split = 0u;
    if (cv->coarse == 0u) {
        for (k = 0; k < sr->psf_rank; k++) {
            const float *v = &sr->psf_v[k][h];
            int lo, hi;
            for (d = -h; d <= h; d++) {
                cv->wv[k][d + h] = (float)((double)sr->psf_s[k] * (double)v[d]);
            }
            factor_support(&sr->psf_u[k][h], h, &lo, &hi);
            cv->ulo[k] = (int32_t)lo;
            cv->uhi[k] = (int32_t)hi;
            factor_support(&cv->wv[k][h], h, &lo, &hi);
            cv->vlo[k] = (int32_t)lo;
            cv->vhi[k] = (int32_t)hi;
        }
        return;
    }
    {
        coarse_dims_t cd;
        (void)coarse_dims(cv->rows, cv->cols, h, &cd);
        cv->qn = (int32_t)cd.qn;
        cv->pn = (int32_t)cd.pn;
        cv->pad = (int32_t)cd.pad;
        cv->len = (int32_t)cd.len;
        cv->split = coarse_split_fits(&cd, cv->rows, cv->cols, nparts) ? 1u : 0u;
    }
    for (k = 0; k < sr->psf_rank; k++) {
        const conv_factor_t *v = &cv->fv[k];
        factor_prepare(sr->psf_u[k], h, 1.0, &cv->fu[k]);
        factor_prepare(sr->psf_v[k], h, (double)sr->psf_s[k], &cv->fv[k]);
        /* general horizontal factor: its even and odd offsets, each in increasing order */
        cv->elo[k] = (v->lo % 2 == 0) ? v->lo : v->lo + 1;
        cv->olo[k] = (v->lo % 2 == 0) ? v->lo + 1 : v->lo;
        cv->ne[k] = (v->hi >= cv->elo[k]) ? (v->hi - cv->elo[k]) / 2 + 1 : 0;
        cv->no[k] = (v->hi >= cv->olo[k]) ? (v->hi - cv->olo[k]) / 2 + 1 : 0;
        for (d = 0; d < cv->ne[k]; d++) {
            cv->we[k][d] = v->sym[h + cv->elo[k] + 2 * d];
        }
        for (d = 0; d < cv->no[k]; d++) {
            cv->wo[k][d] = v->sym[h + cv->olo[k] + 2 * d];
        }
        if (v->par != 0) {
            /* folded: the even offsets 2j and the odd 2j + 1, j >= 0 */
            for (d = 0; 2 * d <= v->hi; d++) {
                cv->we[k][d] = v->sym[h + 2 * d];
            }
            for (d = 0; 2 * d + 1 <= v->hi; d++) {
                cv->wo[k][d] = v->sym[h + 2 * d + 1];
            }
        }
        if (in == NULL) {
            /* the indicator's horizontal sums at the lattice columns (conv_ones) */
            const int qlo = 1 - HDA_CONV_IA;
            float *pv = conv_ones_v(cv) + (size_t)k * (size_t)cv->pn;
            int pi;
            for (pi = 0; pi < cv->pn; pi++) {
                const int c = 2 * (qlo + pi);
                float a = 0.0f;
                for (d = v->lo; d <= v->hi; d++) {
                    a += (c + d >= 0 && c + d < cv->cols) ? v->sym[h + d] : 0.0f;
                }
                pv[pi] = a;
            }
        }
    }
}

static coarse_dims_t conv_dims(const hda_sr_conv_t *cv)
{
    coarse_dims_t cd;
    cd.qn = (int)cv->qn;
    cd.pn = (int)cv->pn;
    cd.pad = (int)cv->pad;
    cd.len = (int)cv->len;
    return cd;
}

/* Part `part`'s row buffers (coarse): row, row2, ev, od, tmp in turn. */
static float *conv_part_row(const hda_sr_conv_t *cv, uint32_t part)
{
    const coarse_dims_t cd = conv_dims(cv);
    float *base = cv->work + (size_t)cd.qn * (size_t)cd.pn;
    if (cv->split != 0u) {
        base += (size_t)(cv->rows / 2) * (size_t)cd.pn + (size_t)part * conv_part_floats(&cd, (int)cv->cols);
    }
    return base;
}

/* The odd grid row i (odd) at the lattice columns. */
static float *conv_odd_row(const hda_sr_conv_t *cv, int i)
{
    if (cv->split != 0u) {
        return cv->work + (size_t)cv->qn * (size_t)cv->pn + (size_t)((i - 1) / 2) * (size_t)cv->pn;
    }
    return cv->out + (size_t)i * (size_t)cv->pn;
}

/*
 * Lattice values of the PSF applied to the grid's indicator (1 on every cell), lattice rows
 * q0 <= qi < q1: per term the product of the column and row sums of the factors over the grid
 * (the column sums conv_ones_v, from conv_plan), so O(lattice) instead of a convolution; the same
 * values as the lattice pass on a field of ones, to float rounding.
 */
static void conv_ones(const hda_sr_t *sr, const hda_sr_conv_t *cv, int q0, int q1)
{
    const int h = (int)cv->h, rows = (int)cv->rows, pn = (int)cv->pn, qlo = 1 - HDA_CONV_IA;
    uint32_t k;
    int qi, pi, d;
    for (qi = q0; qi < q1; qi++) {
        const int r = 2 * (qlo + qi);
        float *crow = &cv->work[(size_t)qi * (size_t)pn];
        for (pi = 0; pi < pn; pi++) {
            crow[pi] = 0.0f;
        }
        for (k = 0; k < sr->psf_rank; k++) {
            const conv_factor_t *u = &cv->fu[k];
            const float *pv = conv_ones_v(cv) + (size_t)k * (size_t)pn;
            float a = 0.0f;
            for (d = u->lo; d <= u->hi; d++) {
                a += (r + d >= 0 && r + d < rows) ? u->sym[h + d] : 0.0f;
            }
            for (pi = 0; pi < pn; pi++) {
                crow[pi] += a * pv[pi];
            }
        }
    }
}

/* 1. lattice rows q0 <= qi < q1: the vertical pass at row 2q, then the horizontal pass at the even
 * columns from the row's even and odd halves (row index 2p + pad + d, pad even). */
static void conv_lattice(const hda_sr_t *sr, const hda_sr_conv_t *cv, int q0, int q1, uint32_t part)
{
    const int h = (int)cv->h, rows = (int)cv->rows, cols = (int)cv->cols, qlo = 1 - HDA_CONV_IA;
    const coarse_dims_t cd = conv_dims(cv);
    const conv_factor_t *fu = cv->fu, *fv = cv->fv;
    const float *in = cv->in;
    float *cgrid = cv->work, *row, *row2, *ev, *od;
    uint32_t k;
    int qi, j, d;
    row = conv_part_row(cv, part);
    row2 = row + cd.len;
    ev = row2 + cd.len;
    od = ev + (cd.len / 2 + 1);
    for (d = 0; d < cd.len; d++) {
        row[d] = 0.0f;
        row2[d] = 0.0f;
    }
    for (qi = q0; qi < q1; qi++) {
        const int r = 2 * (qlo + qi);
        float *crow = &cgrid[(size_t)qi * (size_t)cd.pn];
        int first = 1;
        for (k = 0; k < sr->psf_rank; k++) {
            const conv_factor_t *u = &fu[k];
            const int d0 = (r + u->lo < 0) ? -r : u->lo;
            const int d1 = (r + u->hi > rows - 1) ? rows - 1 - r : u->hi;
            int pair = 0;
            if (d1 < d0) {
                continue; /* no row of the grid within this term's reach */
            }
            if (k + 1u < sr->psf_rank && u->par > 0 && fu[k + 1u].par > 0) {
                /* two even factors: one pass over the input rows for both (common support) */
                const int m = (u->hi > fu[k + 1u].hi) ? u->hi : fu[k + 1u].hi;
                pair = (r - m >= 0 && r + m <= rows - 1 && m > 0);
                if (pair) {
                    const float *src = &in[(size_t)r * (size_t)cols];
                    fold_run_dual(&row[cd.pad], &row2[cd.pad], src, u->sym[h], fu[k + 1u].sym[h], src + cols,
                                  src - cols, (ptrdiff_t)cols, &u->sym[h + 1], &fu[k + 1u].sym[h + 1], m, cols);
                }
            }
            if (!pair) {
                if (u->par != 0 && d0 == u->lo && d1 == u->hi) {
                    /* the whole (symmetric) support inside the grid: row r is too */
                    factor_run(&row[cd.pad], NULL, &in[(size_t)r * (size_t)cols], (ptrdiff_t)cols, u, h, cols);
                } else {
                    taps_run(&row[cd.pad], NULL, &in[(size_t)(r + d0) * (size_t)cols], (size_t)cols,
                             &u->sym[h + d0], d1 - d0 + 1, cols);
                }
            }
            lattice_row(&fv[k], &cd, row, ev, od, cv->we[k], cv->wo[k], cv->elo[k], cv->ne[k], cv->olo[k],
                        cv->no[k], crow, first);
            first = 0;
            if (pair) {
                k++;
                lattice_row(&fv[k], &cd, row2, ev, od, cv->we[k], cv->wo[k], cv->elo[k], cv->ne[k], cv->olo[k],
                            cv->no[k], crow, 0);
            }
        }
        if (first) {
            for (j = 0; j < cd.pn; j++) {
                crow[j] = 0.0f;
            }
        }
    }
}

/* 2. along columns: the odd grid rows i = 2 m + 1, m0 <= m < m1, at the lattice columns (the even
 * rows are lattice rows). */
static void conv_cols(const hda_sr_conv_t *cv, int m0, int m1)
{
    const int qlo = 1 - HDA_CONV_IA, pn = (int)cv->pn;
    int m;
    for (m = m0; m < m1; m++) {
        const int i = 2 * m + 1;
        const float *c0 = &cv->work[(size_t)((i - 1) / 2 - qlo) * (size_t)pn];
        fold_run(conv_odd_row(cv, i), NULL, NULL, 0.0f, c0 + pn, c0, (ptrdiff_t)pn, conv_interp_fold, HDA_CONV_IA,
                 0, pn);
    }
}

/* 3. along rows, rows i0 <= i < i1, last row first (unsplit, row i of pn floats lies before output
 * row i of cols). */
static void conv_rows(const hda_sr_conv_t *cv, int i0, int i1, uint32_t part)
{
    const int cols = (int)cv->cols, qlo = 1 - HDA_CONV_IA;
    const coarse_dims_t cd = conv_dims(cv);
    float *tmp = conv_part_row(cv, part) + 2u * (size_t)cd.len + 2u * (size_t)(cd.len / 2 + 1);
    float *odd = &tmp[cd.pn];
    int i, j;
    for (i = i1 - 1; i >= i0; i--) {
        float *orow = &cv->out[(size_t)i * (size_t)cols];
        const float *grow = (i % 2 == 0) ? &cv->work[(size_t)(i / 2 - qlo) * (size_t)cd.pn] : conv_odd_row(cv, i);
        if (i % 2 != 0 && cv->split == 0u && (size_t)i * (size_t)cols < (size_t)(i + 1) * (size_t)cd.pn) {
            for (j = 0; j < cd.pn; j++) {
                tmp[j] = grow[j]; /* it overlaps its own output row */
            }
            grow = tmp;
        }
        fold_run(odd, NULL, NULL, 0.0f, grow + HDA_CONV_IA, grow + HDA_CONV_IA - 1, 1, conv_interp_fold,
                 HDA_CONV_IA, 0, cols / 2);
        interleave(orow, &grow[-qlo], odd, (size_t)(cols / 2));
        if (cols % 2 != 0) {
            orow[cols - 1] = grow[(cols - 1) / 2 - qlo];
        }
    }
}

/* Exact path, output rows i0 <= i < i1 (every cell exactly): part's row buffer of cols + 2 h. */
static void conv_exact(const hda_sr_t *sr, const hda_sr_conv_t *cv, int i0, int i1, uint32_t part)
{
    const int h = (int)cv->h, rows = (int)cv->rows, cols = (int)cv->cols;
    float *row = cv->work + (size_t)part * (size_t)(cols + 2 * h);
    uint32_t k;
    int i, d;
    for (d = 0; d < h; d++) {
        row[d] = 0.0f;
        row[h + cols + d] = 0.0f;
    }
    for (i = i0; i < i1; i++) {
        float *orow = &cv->out[(size_t)i * (size_t)cols];
        if (sr->psf_rank == 0u) {
            for (d = 0; d < cols; d++) {
                orow[d] = 0.0f;
            }
        }
        for (k = 0; k < sr->psf_rank; k++) {
            const float *u = &sr->psf_u[k][h]; /* index -h..h */
            const int d0 = (i + cv->ulo[k] < 0) ? -i : cv->ulo[k];
            const int d1 = (i + cv->uhi[k] > rows - 1) ? rows - 1 - i : cv->uhi[k];
            if (d1 < d0) {
                for (d = 0; d < cols; d++) {
                    row[h + d] = 0.0f;
                }
            } else {
                taps_run(&row[h], NULL, &cv->in[(size_t)(i + d0) * (size_t)cols], (size_t)cols, &u[d0], d1 - d0 + 1,
                         cols);
            }
            taps_run(orow, (k > 0u) ? orow : NULL, &row[h + cv->vlo[k]], 1u, &cv->wv[k][h + cv->vlo[k]],
                     cv->vhi[k] - cv->vlo[k] + 1, cols);
        }
    }
}

/* The convolution's passes (CONV_*), in order (the coarse path's lattice rows from the factors'
 * sums when in is NULL: conv_ones). */
enum { CONV_LATTICE = 0, CONV_COLS = 1, CONV_ROWS = 2, CONV_EXACT = 3 };

/* [lo, hi) of part p of n over count items: contiguous, fixed by (count, p, n) only. */
static void part_range(size_t count, uint32_t part, uint32_t nparts, size_t *lo, size_t *hi)
{
    *lo = count * (size_t)part / (size_t)nparts;
    *hi = count * ((size_t)part + 1u) / (size_t)nparts;
}

/* Part `part` of nparts of the convolution's pass `phase`. */
static void conv_work(const hda_sr_t *sr, const hda_sr_conv_t *cv, uint32_t phase, uint32_t part, uint32_t nparts)
{
    size_t lo, hi;
    switch (phase) {
    case CONV_LATTICE:
        part_range((size_t)cv->qn, part, nparts, &lo, &hi);
        if (cv->in == NULL) {
            conv_ones(sr, cv, (int)lo, (int)hi);
        } else {
            conv_lattice(sr, cv, (int)lo, (int)hi, part);
        }
        break;
    case CONV_COLS:
        part_range((size_t)(cv->rows / 2), part, nparts, &lo, &hi);
        conv_cols(cv, (int)lo, (int)hi);
        break;
    case CONV_ROWS:
        part_range((size_t)cv->rows, part, nparts, &lo, &hi);
        conv_rows(cv, (int)lo, (int)hi, part);
        break;
    default:
        part_range((size_t)cv->rows, part, nparts, &lo, &hi);
        conv_exact(sr, cv, (int)lo, (int)hi, part);
        break;
    }
}

/* The whole convolution on one core. */
static void conv_all(const hda_sr_t *sr, const hda_sr_conv_t *cv)
{
    if (cv->coarse == 0u) {
        conv_work(sr, cv, CONV_EXACT, 0u, 1u);
        return;
    }
    conv_work(sr, cv, CONV_LATTICE, 0u, 1u);
    conv_work(sr, cv, CONV_COLS, 0u, 1u);
    conv_work(sr, cv, CONV_ROWS, 0u, 1u);
}

int hda_sr_convolve_ones(const hda_sr_t *sr, const hda_grid_t *g, float *out, float *work)
{
    hda_sr_conv_t cv;
    if (!use_coarse(sr, g)) {
        return HDA_ERR_SR_PARAM;
    }
    conv_plan(sr, g, NULL, out, work, 1u, &cv);
    conv_all(sr, &cv);
    return HDA_OK;
}

void hda_sr_convolve(const hda_sr_t *sr, const hda_grid_t *g, const float *in, float *out, float *work)
{
    hda_sr_conv_t cv;
    conv_plan(sr, g, in, out, work, 1u, &cv);
    conv_all(sr, &cv);
}
/* e[k] += beta (r0[k] - he[k] inv[k]) (inv NULL: beta (r0[k] - he[k])), in blocks gcc -O2
 * vectorises (the same operations per cell). */
static void vc_update(float *restrict e, const float *restrict r0, const float *restrict he,
                      const float *restrict inv, float beta, size_t n)
{
    size_t k = 0u, t;
    if (inv == NULL) {
        for (; k + 8u <= n; k += 8u) {
            for (t = 0u; t < 8u; t++) {
                e[k + t] += beta * (r0[k + t] - he[k + t]);
            }
        }
        for (; k < n; k++) {
            e[k] += beta * (r0[k] - he[k]);
        }
        return;
    }
    for (; k + 8u <= n; k += 8u) {
        for (t = 0u; t < 8u; t++) {
            e[k + t] += beta * (r0[k + t] - he[k + t] * inv[k + t]);
        }
    }
    for (; k < n; k++) {
        e[k] += beta * (r0[k] - he[k] * inv[k]);
    }
}

/* e[k] = beta r0[k] (the first iteration), in blocks gcc -O2 vectorises. */
static void vc_first(float *restrict e, const float *restrict r0, float beta, size_t n)
{
    size_t k = 0u, t;
    for (; k + 8u <= n; k += 8u) {
        for (t = 0u; t < 8u; t++) {
            e[k + t] = beta * r0[k + t];
        }
    }
    for (; k < n; k++) {
        e[k] = beta * r0[k];
    }
}

/* dem[k] = raw[k] + e[k] (raw + 0 = raw, NaN stays NaN), in blocks gcc -O2 vectorises. */
static void vc_final(float *restrict dem, const float *restrict raw, const float *restrict e, size_t n)
{
    size_t k = 0u, t;
    for (; k + 8u <= n; k += 8u) {
        for (t = 0u; t < 8u; t++) {
            dem[k + t] = raw[k + t] + e[k + t];
        }
    }
    for (; k < n; k++) {
        dem[k] = raw[k] + e[k];
    }
}

static int filter_cell(const hda_sr_t *sr, const hda_sr_cfg_t *cfg, size_t k)
{
    return isfinite(sr->dem_raw[k]) && sr->hits[k] >= cfg->filter_min_hits;
}

/*
 * Rock gain: how much of a reference rock (a paraboloid cap of radius
 * HDA_SR_REF_ROCK_RADIUS_M, height 1) the finished DEM keeps at its peak:
 * the cap blurred by the PSF, then put through the same inverse filter, on a
 * patch with full data (zero outside, far enough from the cap). Computed
 * once per map in the scratch arrays, after the DEM is final.
 */
/* Largest odd patch side whose square fits one scratch array (small -D capacities). */
static uint32_t gain_patch_side(uint32_t wanted)
{
    uint32_t s = wanted;
    while (s > 1u && (size_t)s * s > (size_t)HDA_DEM_MAX_CELLS) {
        s -= 2u;
    }
    return s;
}

/* The reference rock on the patch (the rock gain's first input, into scratch[2]); the patch grid. */
static void gain_fill(hda_sr_t *sr, const hda_grid_t *g, hda_grid_t *pg)
{
    const uint32_t side = gain_patch_side(2u * sr->psf_half + 41u);
    const double rr = HDA_SR_REF_ROCK_RADIUS_M;
    const int c = (int)side / 2;
    float *hz = sr->scratch[2];
    int i, j;
    *pg = *g;
    pg->rows = side;
    pg->cols = side;
    for (i = 0; i < (int)side; i++) {
        for (j = 0; j < (int)side; j++) {
            double x = (double)(j - c) * g->cell, y = (double)(i - c) * g->cell;
            double q = (x * x + y * y) / (rr * rr);
            hz[(size_t)i * side + (size_t)j] = (q < 1.0) ? (float)(1.0 - q) : 0.0f;
        }
    }
    hz[(size_t)c * side + (size_t)c] = 1.0f; /* a cap narrower than a cell is that cell */
}

/* The filtered rock's peak (z, or d = H t when no iteration), clamped to [1e-3, 1]. */
static double gain_read(const hda_sr_t *sr, const hda_grid_t *pg, uint32_t iters)
{
    const size_t c = (size_t)(pg->rows / 2u);
    const float *z = (iters > 0u) ? sr->scratch[1] : sr->scratch[0];
    const double gain = (double)z[c * pg->cols + c];
    return (gain > 1.0) ? 1.0 : ((gain < 1.0e-3) ? 1.0e-3 : gain);
}

/*
 * Increment form, for accuracy in float: with e_n = z_n - d,
 *     e_{n+1} = e_n + beta (r_0 - H e_n),  r_0 = d - H d,  e_0 = 0,
 * so the iterations work on centimetre-sized values, not on elevations.
 * e_1 = beta r_0 needs no convolution (H e_0 = 0). Outside the mask r_0 and
 * 1 / (H m) are 0, so e stays 0 there without a test. When every cell is in
 * the mask and the convolution is coarse, H m comes from the PSF factors' sums
 * over the grid (conv_ones) instead of a convolution.
 * Arrays: scratch[0] = e, scratch[1] = 1 / (H m), scratch[2] = H e, dem = the
 * mask m, then r_0, scratch[3] = the convolution's work space.
 */

/*
 * The DEM finish in rounds (hda_finish_begin .. end): every part p < n runs hda_sr_fin_work for its
 * share of the round, then one core runs hda_sr_fin_step (the round's serial part, and the next
 * round's plan). Rounds (FIN_*): the mean DEM (cells split), the copy or the mask (cells), each
 * convolution's passes (rows), the Van Cittert steps (cells). The PSF (normalisation, separable
 * form, transfer tail) and the rock gain's small patch run in the steps. Every cell's value is
 * computed by the same operations whatever part takes it, and the per-part counts are integer sums:
 * the finish does not depend on n.
 */
enum {
    FIN_RAW = 0, FIN_COPY = 1, FIN_MASK = 2, FIN_CONV = 3, FIN_R0 = 4, FIN_UPDATE = 5, FIN_FINAL = 6, FIN_DONE = 7,
    FIN_GCOPY = 8,  /* rock gain: z = d over the patch */
    FIN_GUPDATE = 9 /* rock gain: z += beta (d - H z) over the patch */
};
#define FIN_NEXT_HE0 100u  /* after H m: the convolution H (m d), then FIN_R0 */
#define FIN_NEXT_GAIN 101u /* after the rock gain's d = H t: FIN_GCOPY, or its end */

int hda_sr_fin_fits(const hda_grid_t *g, uint32_t nparts)
{
    coarse_dims_t cd;
    if (g == NULL || nparts < 1u || nparts > (uint32_t)HDA_MAX_PARTS) {
        return 0;
    }
    if (nparts == 1u) {
        return 1; /* the unsplit layouts always fit */
    }
    if ((size_t)nparts * ((size_t)g->cols + 2u * (size_t)HDA_PSF_MAX_HALF) > (size_t)HDA_DEM_MAX_CELLS) {
        return 0; /* exact path: a row buffer per part */
    }
    /* coarse path at the widest PSF (the pad grows with h; the lattice does not) */
    if (coarse_dims((int)g->rows, (int)g->cols, HDA_PSF_MAX_HALF, &cd) &&
        !coarse_split_fits(&cd, (int)g->rows, (int)g->cols, nparts)) {
        return 0;
    }
    return 1;
}

void hda_sr_fin_begin(hda_sr_t *sr, uint32_t nparts)
{
    memset(sr->fin.count, 0, sizeof sr->fin.count);
    sr->fin.op = FIN_RAW;
    sr->fin.phase = 0u;
    sr->fin.next = FIN_DONE;
    sr->fin.it = 0u;
    sr->fin.nparts = nparts;
    sr->fin.status = HDA_OK;
    sr->fin.filter_only = 0u;
}

void hda_sr_fin_work(hda_sr_t *sr, const hda_sr_cfg_t *cfg, const hda_grid_t *g, uint32_t part, uint32_t nparts)
{
    const int patch = (sr->fin.op == FIN_GCOPY || sr->fin.op == FIN_GUPDATE);
    const hda_grid_t *cg = patch ? &sr->fin.pg : g;
    const size_t n = (size_t)cg->rows * cg->cols;
    float *e = sr->scratch[0], *inv_den = sr->scratch[1], *he = sr->scratch[2], *r0 = sr->dem;
    const float beta = (float)cfg->filter_gain;
    size_t lo, hi, k;
    uint32_t cnt = 0u;
    part_range(n, part, nparts, &lo, &hi);
    switch (sr->fin.op) {
    case FIN_RAW:
        for (k = lo; k < hi; k++) {
            if (sr->w[k] > 0.0f && sr->hits[k] > 0u) {
                sr->dem_raw[k] = (float)((double)sr->wz[k] / (double)sr->w[k]);
                cnt++;
            } else {
                sr->dem_raw[k] = NAN;
            }
        }
        sr->fin.count[part] = cnt;
        break;
    case FIN_COPY:
        if (hi > lo) {
            memcpy(&sr->dem[lo], &sr->dem_raw[lo], (hi - lo) * sizeof sr->dem[0]);
        }
        break;
    case FIN_MASK:
        /* dem holds the mask m, then r_0 */
        for (k = lo; k < hi; k++) {
            int in = filter_cell(sr, cfg, k);
            r0[k] = in ? 1.0f : 0.0f;
            e[k] = in ? sr->dem_raw[k] : 0.0f;
            cnt += (uint32_t)in;
        }
        sr->fin.count[part] = cnt;
        break;
    case FIN_CONV:
        conv_work(sr, &sr->fin.conv, sr->fin.phase, part, nparts);
        break;
    case FIN_R0:
        for (k = lo; k < hi; k++) {
            int ok = r0[k] != 0.0f && inv_den[k] > 0.0f;
            inv_den[k] = ok ? 1.0f / inv_den[k] : 0.0f;
            r0[k] = ok ? sr->dem_raw[k] - he[k] * inv_den[k] : 0.0f;
        }
        vc_first(&e[lo], &r0[lo], (cfg->filter_iters > 0u) ? beta : 0.0f, hi - lo);
        break;
    case FIN_UPDATE:
        vc_update(&e[lo], &r0[lo], &he[lo], &inv_den[lo], beta, hi - lo);
        break;
    case FIN_FINAL:
        vc_final(&sr->dem[lo], &sr->dem_raw[lo], &e[lo], hi - lo); /* e = 0 outside the mask: dem = dem_raw */
        break;
    case FIN_GCOPY:
        /* the rock gain: d = scratch[0], z = scratch[1], H z = scratch[2] */
        for (k = lo; k < hi; k++) {
            sr->scratch[1][k] = sr->scratch[0][k];
        }
        break;
    case FIN_GUPDATE:
        vc_update(&sr->scratch[1][lo], &sr->scratch[0][lo], &sr->scratch[2][lo], NULL, beta, hi - lo);
        break;
    default:
        break; /* FIN_DONE: nothing left to split */
    }
}

/* The next round is a convolution of in into out, then `next`. */
static void fin_conv(hda_sr_t *sr, const hda_grid_t *g, const float *in, float *out, uint32_t next)
{
    hda_sr_conv_t *cv = &sr->fin.conv;
    conv_plan(sr, g, in, out, sr->scratch[3], sr->fin.nparts, cv);
    sr->fin.op = FIN_CONV;
    sr->fin.next = next;
    sr->fin.phase = (cv->coarse == 0u) ? CONV_EXACT : CONV_LATTICE;
}

/* The filter or the copy, once the rock gain of the unfiltered map is known. */
static void fin_choose(hda_sr_t *sr, const hda_sr_cfg_t *cfg)
{
    /* A DEM that already keeps most of a reference rock needs no inverse filter: the filter
     * would only amplify noise and ring beside sharp edges. */
    if (cfg->filter_iters == 0u || sr->psf_half == 0u || sr->psf_rank == 0u ||
        sr->rock_gain >= HDA_SR_SHARP_GAIN) {
        sr->fin.op = FIN_COPY;
    } else {
        sr->fin.op = FIN_MASK;
    }
}

/* The rock gain's end: the gain, then the choice (then != 0) or the end of the finish. */
static void fin_gain_end(hda_sr_t *sr, const hda_sr_cfg_t *cfg)
{
    sr->rock_gain = gain_read(sr, &sr->fin.pg, sr->fin.gain_iters);
    if (sr->fin.gain_then != 0u) {
        fin_choose(sr, cfg);
    } else {
        sr->fin.op = FIN_DONE;
    }
}

/*
 * Rock gain: how much of a reference rock (a paraboloid cap of radius HDA_SR_REF_ROCK_RADIUS_M,
 * height 1) the DEM keeps at its peak: the cap blurred by the PSF, d = H t, then put through the
 * same inverse filter with `iters` iterations (z_0 = d, z += beta (d - H z)), on a patch with full
 * data, in rounds like the map's. A PSF of no extent gives 1.
 */
static void fin_gain(hda_sr_t *sr, const hda_grid_t *g, uint32_t iters, uint32_t then)
{
    sr->fin.gain_iters = iters;
    sr->fin.gain_it = 0u;
    sr->fin.gain_then = then;
    if (sr->psf_half == 0u || sr->psf_rank == 0u) {
        sr->rock_gain = 1.0;
        sr->fin.op = FIN_DONE;
        if (then != 0u) {
            sr->fin.op = FIN_COPY; /* fin_choose's answer for such a PSF */
        }
        return;
    }
    gain_fill(sr, g, &sr->fin.pg);
    fin_conv(sr, &sr->fin.pg, sr->scratch[2], sr->scratch[0], FIN_NEXT_GAIN); /* d = H t */
}

/* After the first round: the PSF, the rock gain of the unfiltered map, the filter or the copy. */
static void fin_psf(hda_sr_t *sr, const hda_grid_t *g)
{
    psf_finalise(sr);
    psf_separate(sr);
    sr->psf_tail = (sr->psf_half > 0u && sr->psf_rank > 0u) ? psf_tail(sr) : 1.0;
    {
        /* one mode for the DEM and the rock gain's patch */
        const int side = (int)gain_patch_side(2u * sr->psf_half + 41u);
        coarse_dims_t cd;
        const int fits = coarse_dims((int)g->rows, (int)g->cols, (int)sr->psf_half, &cd) &&
                         coarse_dims(side, side, (int)sr->psf_half, &cd);
        sr->psf_coarse = (sr->psf_tail <= HDA_PSF_COARSE_TAIL && fits) ? 1u : 0u;
    }
    /* the rock gain of the unfiltered map, then the choice (fin_choose) */
    fin_gain(sr, g, 0u, 1u);
}

int hda_sr_fin_step(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    const size_t n = (size_t)g->rows * g->cols;
    size_t total = 0u;
    uint32_t p;
    for (p = 0u; p < sr->fin.nparts; p++) {
        total += (size_t)sr->fin.count[p];
    }
    switch (sr->fin.op) {
    case FIN_RAW:
        if (total == 0u) {
            sr->fin.status = HDA_ERR_DEM_EMPTY;
            sr->fin.op = FIN_DONE;
        } else {
            fin_psf(sr, g);
        }
        break;
    case FIN_COPY:
        sr->fin.op = FIN_DONE;
        break;
    case FIN_MASK:
        /* H m: from the factors' sums when every cell is in the mask (coarse), else a convolution */
        fin_conv(sr, g, (total == n && use_coarse(sr, g)) ? NULL : sr->dem, sr->scratch[1], FIN_NEXT_HE0);
        break;
    case FIN_CONV:
        if (sr->fin.phase == CONV_LATTICE || sr->fin.phase == CONV_COLS) {
            sr->fin.phase++;
        } else if (sr->fin.next == FIN_NEXT_HE0) {
            fin_conv(sr, g, sr->scratch[0], sr->scratch[2], FIN_R0); /* H (m d) */
        } else if (sr->fin.next == FIN_NEXT_GAIN) {
            if (sr->fin.gain_iters > 0u) {
                sr->fin.op = FIN_GCOPY;
            } else {
                fin_gain_end(sr, cfg);
            }
        } else {
            sr->fin.op = sr->fin.next;
        }
        break;
    case FIN_R0:
    case FIN_UPDATE:
        sr->fin.it++;
        if (sr->fin.it < cfg->filter_iters) {
            fin_conv(sr, g, sr->scratch[0], sr->scratch[2], FIN_UPDATE); /* H e */
        } else {
            sr->fin.op = FIN_FINAL;
        }
        break;
    case FIN_FINAL:
        sr->fin.op = FIN_DONE;
        if (sr->fin.filter_only == 0u) {
            fin_gain(sr, g, cfg->filter_iters, 0u); /* the rock gain of the filtered map */
        }
        break;
    case FIN_GCOPY:
    case FIN_GUPDATE:
        if (sr->fin.op == FIN_GUPDATE) {
            sr->fin.gain_it++;
        }
        if (sr->fin.gain_it < sr->fin.gain_iters) {
            fin_conv(sr, &sr->fin.pg, sr->scratch[1], sr->scratch[2], FIN_GUPDATE); /* H z */
        } else {
            fin_gain_end(sr, cfg);
        }
        break;
    default:
        break;
    }
    memset(sr->fin.count, 0, sizeof sr->fin.count);
    return (sr->fin.op == FIN_DONE) ? 0 : 1;
}

int hda_sr_fin_step_more(const hda_sr_t *sr)
{
    return sr->fin.op != FIN_DONE;
}

/* The rounds on one core from the current operation. */
static int fin_run(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    uint32_t guard;
    for (guard = 0u; guard < (uint32_t)HDA_FINISH_MAX_STEPS && sr->fin.op != FIN_DONE; guard++) {
        hda_sr_fin_work(sr, cfg, g, 0u, 1u);
        (void)hda_sr_fin_step(sr, g, cfg);
    }
    return (sr->fin.op == FIN_DONE) ? sr->fin.status : HDA_ERR_SR_PARAM; /* not reached: bounded rounds */
}

int hda_sr_finish(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    if (sr == NULL || g == NULL || cfg == NULL) {
        return HDA_ERR_NULL;
    }
    hda_sr_fin_begin(sr, 1u);
    return fin_run(sr, g, cfg);
}

/* The inverse filter alone (tests): the finish's rounds from the mask to the final sum. */
int hda_sr_inverse_filter(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg)
{
    if (sr == NULL || g == NULL || cfg == NULL) {
        return HDA_ERR_NULL;
    }
    hda_sr_fin_begin(sr, 1u);
    sr->fin.op = FIN_MASK;
    sr->fin.filter_only = 1u;
    return fin_run(sr, g, cfg);
}
