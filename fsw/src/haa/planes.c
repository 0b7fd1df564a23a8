/* HAA steps 2-3: footprint shape, plane moments over the circular window,
 * reference planes, feature heights, classification map.
 *
 * Moments are taken about the centre node in cell-index units (x = dj, y = di).
 * The z moments are those of quantised heights Z = round((z - zq) / q), q a
 * power of two chosen from the DEM's range so that every footprint sum fits
 * 31 bits: integers, summed exactly in any order with wrapping unsigned
 * arithmetic (4 lanes per 128-bit vector). The 2m + 1 footprint rows live in a
 * ring (one new DEM row per centre row) holding Z, J Z and Z^2 (J the column,
 * all modulo 2^32). Along a centre row the moments slide (add_rows_q): from
 * centre j - 1 to j each disk row gains the cell j + w and loses j - 1 - w, so
 * a centre costs O(2m + 1):
 *   Sz  = sum Z,  Syz = sum di Z,  Sxz = sum J Z - j Sz,  Szz = sum Z^2.
 * Syz needs no multiplication: over the symmetric row pairs di = -f, +f taken
 * from f = m down to 1, T += E_f and Syz += T give sum f E_f.
 * From them a plane of the quantised DEM, with a bound of its distance to the
 * plane of the DEM itself (|z - zq - q Z| <= q / 2 per cell): every decision
 * (slope, feature height) that the bound cannot settle is taken on the exact
 * plane (haa_node_exact: double sums of z - zref over the footprint, the
 * formulas of the reference). The results are those of the exact planes.
 * Szz modulo 2^32 gives a lower bound of the roughness (exact when the
 * quantised residual sum is below 2^32 q^2), which with a bound of the slope
 * lets the ranking compute exact scores only where the bounds cannot decide.
 *
 * When the band of rows holds no-data cells the geometric moments come from
 * row prefix sums P of valid, valid j, valid j^2 over each disk row span
 * [j - w, j + w]:
 *   S1 = sum dP_v, Sy = sum di dP_v, Syy = sum di^2 dP_v,
 *   Sx = sum dP_vj - j S1, Sxx = sum dP_vjj - 2 j sum dP_vj + j^2 S1,
 *   Sxy = sum di dP_vj - j Sy
 * (integer valued, exact in double); otherwise they are those of the full
 * disk: S1 = n, Sx = Sy = Sxy = 0, Sxx, Syy precomputed. */
#include <math.h>
#include <string.h>

#include "haa/haa_internal.h"

enum { P_V = 0, P_VJ = 1, P_VJJ = 2 };
enum { A_V = 0, A_YV = 1, A_YYV = 2, A_VJ = 3, A_VJJ = 4, A_YVJ = 5 };
enum { F_Z = 0, F_JZ = 1, F_ZZ = 2 };
enum { Q_Z = 0, Q_YZ = 1, Q_JZ = 2, Q_ZZ = 3 }; /* Q_JZ holds Sxz = sum J Z - j Sz once chained */

#if HDA_HAA_N_PREFIX != 3 || HDA_HAA_N_ACC != 6 || HDA_HAA_N_QFIELD != 3 || HDA_HAA_N_QACC != 4
#error "planes.c expects 3 prefix rows, 6 geometric and 4 integer accumulators, 3 quantised fields"
#endif

/** rvalid bits */
#define RV_OK 0x01u
#define RV_EXACT 0x02u

/** Slack of the certified decisions: covers the double rounding of the
 * approximate and of the exact computations (both far below it). */
#define HAA_SLACK_H 1.0e-9 /* m */
#define HAA_SLACK_G 1.0e-9 /* m/m */
/** 2^32 */
#define HAA_TWO32 4294967296.0

int haa_shape(double radius, double cell, int32_t *half, uint32_t *m, uint32_t *n)
{
    double lim;
    uint32_t mm = 0u, k, cnt = 0u;
    int32_t di, dj;
    if (!isfinite(radius) || !(radius > 0.0) || !isfinite(cell) || !(cell > 0.0)) {
        return HDA_ERR_HAA_RADIUS;
    }
    if (radius / cell > (double)HDA_HAA_MAX_RADIUS_CELLS + 2.0) {
        return HDA_ERR_HAA_RADIUS;
    }
    lim = radius * radius + HAA_FP_EPS;
    for (k = 1u; k <= (uint32_t)HDA_HAA_MAX_RADIUS_CELLS + 2u; k++) {
        if ((double)(k * k) * cell * cell <= lim) {
            mm = k;
        }
    }
    if (mm < 1u || mm > (uint32_t)HDA_HAA_MAX_RADIUS_CELLS) {
        return HDA_ERR_HAA_RADIUS;
    }
    for (k = 0u; k <= 2u * mm; k++) {
        int32_t wd = -1;
        di = (int32_t)k - (int32_t)mm;
        for (dj = 0; dj <= (int32_t)mm; dj++) {
            if ((double)(di * di + dj * dj) * cell * cell <= lim) {
                wd = dj;
            }
        }
        /* wd >= 0 always: |di| <= mm and (di, 0) is inside */
        if (half != NULL) {
            half[k] = wd;
        }
        cnt += (uint32_t)(2 * wd + 1);
    }
    *m = mm;
    if (n != NULL) {
        *n = cnt;
    }
    return HDA_OK;
}

uint32_t haa_t2(double radius, double cell)
{
    double lim = radius * radius + HAA_FP_EPS;
    double kf = floor(lim / (cell * cell));
    uint32_t k, it;
    if (!(kf >= 0.0)) {
        kf = 0.0;
    }
    if (kf > 4.0e9) {
        kf = 4.0e9;
    }
    k = (uint32_t)kf;
    for (it = 0u; it < 4u; it++) { /* fix the rounding of the division */
        if (k > 0u && (double)k * cell * cell > lim) {
            k--;
        } else if ((double)(k + 1u) * cell * cell <= lim) {
            k++;
        } else {
            break;
        }
    }
    return k;
}

/* Row of the DEM into ring slot `slot`: the prefix sums (leading zero,
 * padded) of the validity moments valid, valid j, valid j^2, modulo 2^32
 * (only when the DEM has no-data cells). */
static void prefix_row(hda_haa_work_t *w, const float *zrow, uint32_t cols, uint32_t slot)
{
    uint32_t *restrict pv = w->pre[P_V][slot];
    uint32_t *restrict pvj = w->pre[P_VJ][slot];
    uint32_t *restrict pvjj = w->pre[P_VJJ][slot];
    uint32_t sv = 0u, svj = 0u, svjj = 0u, j;
    pv[0] = pvj[0] = pvjj[0] = 0u;
    for (j = 0u; j < cols; j++) {
        if (isfinite(zrow[j])) {
            sv += 1u;
            svj += j;
            svjj += j * j;
        }
        pv[j + 1u] = sv;
        pvj[j + 1u] = svj;
        pvjj[j + 1u] = svjj;
    }
    for (j = cols + 1u; j < (uint32_t)HDA_HAA_PCOLS; j++) {
        pv[j] = sv;
        pvj[j] = svj;
        pvjj[j] = svjj;
    }
}

/* Nearest integer of |x| < 2^51 (ties to even, default rounding mode): no
 * library call, exact. */
static double round_nearest(double x)
{
    const double big = 6755399441055744.0; /* 1.5 * 2^52 */
    return (x + big) - big;
}

#if HAA_VECTOR_EXT
/* Lane shifts of four-lane vectors (zero filled) and a broadcast of lane 3. */
#if defined(__clang__)
#define HAA_SHL1(v, z) __builtin_shufflevector((v), (z), 4, 0, 1, 2)
#define HAA_SHL2(v, z) __builtin_shufflevector((v), (z), 4, 4, 0, 1)
#define HAA_BC3(v) __builtin_shufflevector((v), (v), 3, 3, 3, 3)
#else
#define HAA_SHL1(v, z) __builtin_shuffle((v), (z), (haa_u4q){4u, 0u, 1u, 2u})
#define HAA_SHL2(v, z) __builtin_shuffle((v), (z), (haa_u4q){4u, 4u, 0u, 1u})
#define HAA_BC3(v) __builtin_shuffle((v), (haa_u4q){3u, 3u, 3u, 3u})
#endif
#endif

/* Two's complement value of a 32-bit pattern. */
static int32_t s32(uint32_t u)
{
    return (u <= 0x7fffffffu) ? (int32_t)u : (int32_t)(u - 0x80000000u) - 0x7fffffff - 1;
}

/* Quantum q = 2^-k and reference zq of the heights. The integer sums are
 * modulo 2^32; the true moments of a node are recovered when they fit 31
 * bits: |Sz|, |n Z - Sz| <= 2 n max|Z| (Z = (z - zq) / q, |Z - round| <= 1/2),
 * and, over a full footprint (sum di = sum dj = 0), |Syz|, |Sxz| <= W (range / q + 2)
 * with W = max(sum |di|, sum |dj|) and the range of the footprint's heights;
 * with no-data cells max(2n, W) max|Z|. Bounds per block of 16 x 16 nodes from
 * the ranges of the cell blocks any of their footprints reaches (blk_fast:
 * bit 0 full-data nodes fit, bit 1 any node fits; the others get exact planes).
 * k is the largest value for which at most 1 % of the node blocks fail
 * (a single bad cell then costs a few blocks of exact planes, not a coarse
 * quantum everywhere) and the residual sum of a footprint of roughness up to
 * rmax stays below 2^31 q^2, so that Szz modulo 2^32 gives it exactly
 * (rmax = h_tol / 2: the cells of a safe footprint lie within h_tol of their
 * own planes; safe footprints of the scenarios are below 0.46 h_tol; a rougher
 * one only gets a weaker bound). zq = zref rounded to a multiple of q. */
static void choose_quant(hda_haa_work_t *w, const hda_grid_t *g, double rmax)
{
    double wsx = 0.0, wsy = 0.0, wxy, wall, n = (double)w->n_fp, zref = w->zref;
    uint32_t k, bi, bj, nbr = (g->rows + HDA_HAA_BLK - 1u) / HDA_HAA_BLK, nbc = (g->cols + HDA_HAA_BLK - 1u) / HDA_HAA_BLK;
    uint32_t kb = (w->m + HDA_HAA_BLK - 1u) / HDA_HAA_BLK, hist[128], nblk = 0u;
    int32_t e, emax;
    for (k = 0u; k <= 2u * w->m; k++) {
        double hw = (double)w->half[k], di = fabs((double)k - (double)w->m);
        wsx += hw * (hw + 1.0);
        wsy += di * (2.0 * hw + 1.0);
    }
    wxy = (wsx > wsy) ? wsx : wsy;
    wall = (wxy > 2.0 * n) ? wxy : 2.0 * n;
    /* ranges of the cells the footprints of node block (bi, bj) reach: blocks within kb */
    for (bi = 0u; bi < nbr; bi++) {
        for (bj = 0u; bj < nbc; bj++) {
            uint32_t a0 = (bi > kb) ? bi - kb : 0u, a1 = (bi + kb < nbr) ? bi + kb : nbr - 1u, a;
            uint32_t c0 = (bj > kb) ? bj - kb : 0u, c1 = (bj + kb < nbc) ? bj + kb : nbc - 1u, c;
            float lo = w->blk_lo[bi][c0], hi = w->blk_hi[bi][c0];
            for (a = a0; a <= a1; a++) {
                for (c = c0; c <= c1; c++) {
                    lo = (w->blk_lo[a][c] < lo) ? w->blk_lo[a][c] : lo;
                    hi = (w->blk_hi[a][c] > hi) ? w->blk_hi[a][c] : hi;
                }
            }
            w->nbk_lo[bi][bj] = lo;
            w->nbk_hi[bi][bj] = hi;
        }
    }
    /* per node block the largest k of its full-data bound: histogram */
    memset(hist, 0, sizeof hist);
    emax = 40;
    for (bi = 0u; bi < nbr; bi++) {
        for (bj = 0u; bj < nbc; bj++) {
            double lo = (double)w->nbk_lo[bi][bj], hi = (double)w->nbk_hi[bi][bj];
            double dev = (fabs(lo - zref) > fabs(hi - zref)) ? fabs(lo - zref) : fabs(hi - zref);
            if (!(hi >= lo)) { /* no data: fits at any k */
                continue;
            }
            { /* largest e with (hi - lo) 2^e wxy + 2 wxy <= L and (dev 2^e + 2) 2 n <= L: from frexp, then checked */
                double lim = 2147483647.0, x1 = (lim - 2.0 * wxy) / (wxy * (hi - lo)), x2 = (lim / (2.0 * n) - 2.0) / dev;
                double x = (x1 < x2) ? x1 : x2;
                int ex = 0;
                if (!(x > 0.0)) {
                    e = -80;
                } else if (!(x < 1.0e30)) {
                    e = emax;
                } else {
                    (void)frexp(x, &ex);
                    e = ex - 1; /* 2^e <= x < 2^(e+1) */
                    e = (e > emax) ? emax : ((e < -80) ? -80 : e);
                    while (e > -80 && !((hi - lo) * ldexp(1.0, e) * wxy + 2.0 * wxy <= lim &&
                                        (dev * ldexp(1.0, e) + 2.0) * 2.0 * n <= lim)) {
                        e--; /* rounding of x: at most one step */
                    }
                }
            }
            hist[e + 80]++;
            nblk++;
        }
    }
    /* the largest k with at most 1 % of the blocks below it, and the roughness bound */
    for (e = emax; e > -80; e--) { /* blocks whose own k is below e fail at e */
        uint32_t fail = 0u, t;
        for (t = 0u; t < (uint32_t)(e + 80); t++) {
            fail += hist[t];
        }
        if (100u * fail <= nblk) {
            break;
        }
    }
    while (e > -80 && n * (rmax * ldexp(1.0, e)) * (rmax * ldexp(1.0, e)) > 2147483648.0) {
        e--;
    }
    w->q_inv = ldexp(1.0, e);
    w->q = ldexp(1.0, -e);
    w->zq = (fabs(zref * w->q_inv) < 2.0e15) ? round_nearest(zref * w->q_inv) * w->q : zref;
    /* the flags at this k (zq within q/2 of zref: +1 in the bounds) */
    for (bi = 0u; bi < nbr; bi++) {
        for (bj = 0u; bj < nbc; bj++) {
            double lo = (double)w->nbk_lo[bi][bj], hi = (double)w->nbk_hi[bi][bj], sc = w->q_inv;
            double dev = (fabs(lo - zref) > fabs(hi - zref)) ? fabs(lo - zref) : fabs(hi - zref);
            uint8_t f = 0u;
            if (!(hi >= lo)) {
                f = 3u;
            } else {
                if ((hi - lo) * sc * wxy + 3.0 * wxy <= 2147483647.0 && (dev * sc + 3.0) * 2.0 * n <= 2147483647.0) {
                    f |= 1u;
                }
                if ((dev * sc + 3.0) * wall <= 2147483647.0) {
                    f |= 2u;
                }
            }
            w->blk_fast[bi][bj] = f;
        }
    }
}

/* Row `row` of the DEM into ring slot `slot`: the row prefix sums (leading
 * zero, continued past the row) of Z, J Z, Z^2, all modulo 2^32 (Z = 0 where
 * no data; |Z| clamped at 2e9, which only footprints of non-fast blocks see). */
static void quant_row(hda_haa_work_t *w, const float *zrow, uint32_t cols, uint32_t slot, uint32_t miss, uint32_t row)
{
    uint32_t *restrict pz = w->qz[slot][F_Z];
    uint32_t *restrict pjz = w->qz[slot][F_JZ];
    uint32_t *restrict pzz = w->qz[slot][F_ZZ];
    double zq = w->zq, s = w->q_inv;
    uint32_t j = 0u, a = 0u, b = 0u, c = 0u;
    (void)row; /* the vector path checks the row's range */
    pz[0] = pjz[0] = pzz[0] = 0u;
#if HAA_VECTOR_EXT
    if (miss == 0u && ((double)w->row_hi[row] - zq) * s < 2.0e9 && ((double)w->row_lo[row] - zq) * s > -2.0e9) {
        /* four cells at a time (no clamp needed): the IEEE operations of round_nearest, prefix sums in lanes */
        typedef double haa_d4 __attribute__((vector_size(32)));
        typedef float haa_f4u __attribute__((vector_size(16), aligned(4)));
        typedef int32_t haa_i4q __attribute__((vector_size(16)));
        typedef uint32_t haa_u4q __attribute__((vector_size(16)));
        typedef uint32_t haa_u4qu __attribute__((vector_size(16), aligned(4)));
        const double big = 6755399441055744.0;
        haa_d4 vzq = {zq, zq, zq, zq}, vs = {s, s, s, s}, vbig = {big, big, big, big};
        haa_u4q ca = {0u, 0u, 0u, 0u}, cb = ca, cc = ca, zero = ca, jv = {0u, 1u, 2u, 3u}, four = {4u, 4u, 4u, 4u};
        for (; j + 4u <= cols; j += 4u, jv += four) {
            haa_d4 x = (__builtin_convertvector(*(const haa_f4u *)(const void *)(zrow + j), haa_d4) - vzq) * vs;
            haa_u4q u = (haa_u4q)__builtin_convertvector((x + vbig) - vbig, haa_i4q);
            haa_u4q va = u, vb = u * jv, vc = u * u;
            va += HAA_SHL1(va, zero);
            vb += HAA_SHL1(vb, zero);
            vc += HAA_SHL1(vc, zero);
            va += HAA_SHL2(va, zero);
            vb += HAA_SHL2(vb, zero);
            vc += HAA_SHL2(vc, zero);
            va += ca;
            vb += cb;
            vc += cc;
            *(haa_u4qu *)(void *)(pz + j + 1u) = va;
            *(haa_u4qu *)(void *)(pjz + j + 1u) = vb;
            *(haa_u4qu *)(void *)(pzz + j + 1u) = vc;
            ca = HAA_BC3(va);
            cb = HAA_BC3(vb);
            cc = HAA_BC3(vc);
        }
        a = ca[0];
        b = cb[0];
        c = cc[0];
    }
#endif
    for (; j < cols; j++) {
        float zf = zrow[j];
        double x = ((double)zf - zq) * s;
        uint32_t u;
        x = (x > 2.0e9) ? 2.0e9 : ((x < -2.0e9) ? -2.0e9 : x); /* only in footprints of non-fast blocks */
        u = (miss == 0u || isfinite(zf)) ? (uint32_t)(int32_t)round_nearest(x) : 0u;
        a += u;
        b += u * j;
        c += u * u;
        pz[j + 1u] = a;
        pjz[j + 1u] = b;
        pzz[j + 1u] = c;
    }
    for (j = cols + 1u; j < (uint32_t)HDA_HAA_PCOLS; j++) { /* read by the last block */
        pz[j] = a;
        pjz[j] = b;
        pzz[j] = c;
    }
}

/* Centres per block of the moments (two vectors of four lanes). */
#define HAA_QB 8u

/* Offsets (uint32 units from qz[0][0]) of the disk rows for one centre row:
 * pair k (k < m) is row k (di = -f) and row 2m - k (di = +f), f = m - k,
 * k = m the centre row; pa, pb address P(j + w + 1) and P(j - w) of the first
 * centre j0 (P the prefix sums of Z; those of J Z and Z^2 follow at
 * HDA_HAA_PCOLS and 2 HDA_HAA_PCOLS). */
typedef struct haa_qrows {
    ptrdiff_t pa[HDA_HAA_MAX_RADIUS_CELLS + 1], pb[HDA_HAA_MAX_RADIUS_CELLS + 1];
    ptrdiff_t qa[HDA_HAA_MAX_RADIUS_CELLS + 1], qb[HDA_HAA_MAX_RADIUS_CELLS + 1];
} haa_qrows_t;

#define FS ((size_t)HDA_HAA_PCOLS)

/* Moments of the centres j .. j + 7 into w->qacc (base = qz + the block's
 * column offset): per lane, pair f (rows -f, +f; row segment sums dp, dq from
 * the prefix sums):
 *   Sz += dp + dq;  T += dq - dp;  Syz += T  (so Syz = sum f (dq - dp));
 *   sum J Z, and with zz also Szz: the segment sums of their rows.
 * Then Sxz = sum J Z - j Sz. With GCC/Clang the lanes are vectors of four
 * uint32 (the generic vector extension: SSE2 / NEON / scalar); otherwise plain
 * C. Integers modulo 2^32: both give the same bits. */
#if HAA_VECTOR_EXT
typedef uint32_t haa_u4 __attribute__((vector_size(16)));
typedef uint32_t haa_u4u __attribute__((vector_size(16), aligned(4))); /* unaligned loads */
#define HAA_LD(p) (*(const haa_u4u *)(const void *)(p))
#define HAA_ST(p, v) (*(haa_u4u *)(void *)(p) = (v))

static void qmoment_block(hda_haa_work_t *w, const haa_qrows_t *r, uint32_t m, const uint32_t *base, uint32_t j,
                          int zz)
{
    /* zp, zq: running sums of dp, dq over f = m .. 1; yp, yq their sums, so
     * that Sz = zp + zq (+ the centre row) and Syz = yq - yp: every loaded
     * vector is used once (no register copies on two-operand SSE2) */
    haa_u4 p0 = {0u, 0u, 0u, 0u}, p1 = p0, q0 = p0, q1 = p0, yp0 = p0, yp1 = p0, yq0 = p0, yq1 = p0, x0 = p0, x1 = p0;
    haa_u4 jv = {j, j + 1u, j + 2u, j + 3u}, four = {4u, 4u, 4u, 4u}, z0, z1;
    uint32_t k;
    if (zz) {
        haa_u4 s0 = p0, s1 = p0;
        for (k = 0u; k < m; k++) {
            const uint32_t *a = base + r->pa[k], *b = base + r->pb[k], *c = base + r->qa[k], *e = base + r->qb[k];
            p0 += HAA_LD(a) - HAA_LD(b);
            q0 += HAA_LD(c) - HAA_LD(e);
            yp0 += p0;
            yq0 += q0;
            x0 += (HAA_LD(a + FS) - HAA_LD(b + FS)) + (HAA_LD(c + FS) - HAA_LD(e + FS));
            s0 += (HAA_LD(a + 2u * FS) - HAA_LD(b + 2u * FS)) + (HAA_LD(c + 2u * FS) - HAA_LD(e + 2u * FS));
            p1 += HAA_LD(a + 4) - HAA_LD(b + 4);
            q1 += HAA_LD(c + 4) - HAA_LD(e + 4);
            yp1 += p1;
            yq1 += q1;
            x1 += (HAA_LD(a + FS + 4) - HAA_LD(b + FS + 4)) + (HAA_LD(c + FS + 4) - HAA_LD(e + FS + 4));
            s1 += (HAA_LD(a + 2u * FS + 4) - HAA_LD(b + 2u * FS + 4)) + (HAA_LD(c + 2u * FS + 4) - HAA_LD(e + 2u * FS + 4));
        }
        {
            const uint32_t *a = base + r->pa[m], *b = base + r->pb[m];
            s0 += HAA_LD(a + 2u * FS) - HAA_LD(b + 2u * FS);
            s1 += HAA_LD(a + 2u * FS + 4) - HAA_LD(b + 2u * FS + 4);
        }
        HAA_ST(&w->qacc[Q_ZZ][j], s0);
        HAA_ST(&w->qacc[Q_ZZ][j + 4u], s1);
    } else {
        for (k = 0u; k < m; k++) {
            const uint32_t *a = base + r->pa[k], *b = base + r->pb[k], *c = base + r->qa[k], *e = base + r->qb[k];
            p0 += HAA_LD(a) - HAA_LD(b);
            q0 += HAA_LD(c) - HAA_LD(e);
            yp0 += p0;
            yq0 += q0;
            x0 += (HAA_LD(a + FS) - HAA_LD(b + FS)) + (HAA_LD(c + FS) - HAA_LD(e + FS));
            p1 += HAA_LD(a + 4) - HAA_LD(b + 4);
            q1 += HAA_LD(c + 4) - HAA_LD(e + 4);
            yp1 += p1;
            yq1 += q1;
            x1 += (HAA_LD(a + FS + 4) - HAA_LD(b + FS + 4)) + (HAA_LD(c + FS + 4) - HAA_LD(e + FS + 4));
        }
    }
    { /* the centre row, di = 0 */
        const uint32_t *a = base + r->pa[m], *b = base + r->pb[m];
        z0 = p0 + q0 + (HAA_LD(a) - HAA_LD(b));
        z1 = p1 + q1 + (HAA_LD(a + 4) - HAA_LD(b + 4));
        x0 += HAA_LD(a + FS) - HAA_LD(b + FS);
        x1 += HAA_LD(a + FS + 4) - HAA_LD(b + FS + 4);
    }
    HAA_ST(&w->qacc[Q_Z][j], z0);
    HAA_ST(&w->qacc[Q_Z][j + 4u], z1);
    HAA_ST(&w->qacc[Q_YZ][j], yq0 - yp0);
    HAA_ST(&w->qacc[Q_YZ][j + 4u], yq1 - yp1);
    HAA_ST(&w->qacc[Q_JZ][j], x0 - jv * z0);
    HAA_ST(&w->qacc[Q_JZ][j + 4u], x1 - (jv + four) * z1);
}
#else
static void qmoment_block(hda_haa_work_t *w, const haa_qrows_t *r, uint32_t m, const uint32_t *base, uint32_t j,
                          int zz)
{
    uint32_t k, t;
    for (t = 0u; t < HAA_QB; t++) {
        uint32_t dz = 0u, tt = 0u, dy = 0u, dx = 0u, ds = 0u;
        for (k = 0u; k < m; k++) {
            const uint32_t *a = base + r->pa[k] + t, *b = base + r->pb[k] + t;
            const uint32_t *c = base + r->qa[k] + t, *e = base + r->qb[k] + t;
            uint32_t dp = a[0] - b[0], dq = c[0] - e[0];
            dz += dp + dq;
            tt += dq - dp;
            dy += tt;
            dx += (a[FS] - b[FS]) + (c[FS] - e[FS]);
            ds += (a[2u * FS] - b[2u * FS]) + (c[2u * FS] - e[2u * FS]);
        }
        {
            const uint32_t *a = base + r->pa[m] + t, *b = base + r->pb[m] + t;
            dz += a[0] - b[0];
            dx += a[FS] - b[FS];
            ds += a[2u * FS] - b[2u * FS];
        }
        w->qacc[Q_Z][j + t] = dz;
        w->qacc[Q_YZ][j + t] = dy;
        w->qacc[Q_JZ][j + t] = dx - (j + t) * dz;
        if (zz) {
            w->qacc[Q_ZZ][j + t] = ds;
        }
    }
}
#endif

/* Integer moments of the centres j0..j1 of one centre row (Szz only for
 * the blocks meeting [jz0, jz1]). */
static void add_rows_q(hda_haa_work_t *w, const uint32_t *slot, uint32_t span, uint32_t j0, uint32_t j1,
                       uint32_t jz0, uint32_t jz1)
{
    haa_qrows_t rows_k; /* about 4 KiB of stack at the 64-cell maximum radius */
    haa_qrows_t *r = &rows_k;
    const uint32_t *q0 = &w->qz[0][0][0];
    uint32_t m = w->m, k, j;
    for (k = 0u; k <= m; k++) { /* row k: di = -f, row span - 1 - k: di = +f */
        ptrdiff_t hw = (ptrdiff_t)w->half[k];
        ptrdiff_t zp = w->qz[slot[k]][F_Z] - q0, zqr = w->qz[slot[span - 1u - k]][F_Z] - q0;
        r->pa[k] = zp + (ptrdiff_t)j0 + 1 + hw;
        r->pb[k] = zp + (ptrdiff_t)j0 - hw;
        r->qa[k] = zqr + (ptrdiff_t)j0 + 1 + hw;
        r->qb[k] = zqr + (ptrdiff_t)j0 - hw;
    }
    for (j = j0; j <= j1; j += HAA_QB) {
        qmoment_block(w, r, m, q0 + (j - j0), j, (j + HAA_QB - 1u >= jz0 && j <= jz1) ? 1 : 0);
    }
}

/* Centres per block of the geometric moments (fixed trip count). */
#define HAA_JB 4u

/* The geometric moments (bands with no-data cells), modulo 2^32: the
 * combinations row_planes forms from them (S1, Sy, Syy, Sx, Sxx, Sxy) fit 31
 * bits and come out exact. */
static void add_rows_geom(hda_haa_work_t *w, const uint32_t *slot, uint32_t span, uint32_t j0, uint32_t j1)
{
    uint32_t m = w->m;
    size_t j;
    for (j = j0; j <= (size_t)j1; j += HAA_JB) {
        uint32_t v[HAA_JB] = {0u}, yv[HAA_JB] = {0u}, yyv[HAA_JB] = {0u};
        uint32_t vj[HAA_JB] = {0u}, vjj[HAA_JB] = {0u}, yvj[HAA_JB] = {0u};
        uint32_t k, t;
        for (k = 0u; k < span; k++) {
            size_t hw = (size_t)w->half[k];
            const uint32_t *restrict pv = w->pre[P_V][slot[k]] + (j - hw);
            const uint32_t *restrict pvj = w->pre[P_VJ][slot[k]] + (j - hw);
            const uint32_t *restrict pvjj = w->pre[P_VJJ][slot[k]] + (j - hw);
            size_t len = 2u * hw + 1u;
            uint32_t fdi = (uint32_t)((int32_t)k - (int32_t)m); /* modulo 2^32 */
            uint32_t fdi2 = fdi * fdi;
            for (t = 0u; t < HAA_JB; t++) {
                uint32_t dv = pv[len + t] - pv[t];
                uint32_t dvj = pvj[len + t] - pvj[t];
                v[t] += dv;
                yv[t] += fdi * dv;
                yyv[t] += fdi2 * dv;
                vj[t] += dvj;
                vjj[t] += pvjj[len + t] - pvjj[t];
                yvj[t] += fdi * dvj;
            }
        }
        for (t = 0u; t < HAA_JB && j + t <= (size_t)j1; t++) {
            w->acc[A_V][j + t] = v[t];
            w->acc[A_YV][j + t] = yv[t];
            w->acc[A_YYV][j + t] = yyv[t];
            w->acc[A_VJ][j + t] = vj[t];
            w->acc[A_VJJ][j + t] = vjj[t];
            w->acc[A_YVJ][j + t] = yvj[t];
        }
    }
}

/* Least-squares plane from the normal equations
 *   [Sxx Sxy Sx] [c0]   [Sxz]
 *   [Sxy Syy Sy] [c1] = [Syz]
 *   [Sx  Sy  S1] [c2]   [Sz ]
 * (Cramer). Valid when S1 >= 3 and |det| > 1e-9 max(S1,1)^3 (m^2+1)^2. When
 * inv is not NULL it receives the inverse's entries 00, 11, 22, 01, 02, 12. */
static int solve_plane(double sxx, double sxy, double sx, double syy, double sy, double s1, double sxz, double syz,
                       double sz, double mscale, double c[3], double *inv)
{
    double a00 = syy * s1 - sy * sy;
    double a01 = sx * sy - sxy * s1;
    double a02 = sxy * sy - syy * sx;
    double a11 = sxx * s1 - sx * sx;
    double a12 = sxy * sx - sxx * sy;
    double a22 = sxx * syy - sxy * sxy;
    double det = sxx * a00 + sxy * a01 + sx * a02;
    double sc = (s1 > 1.0) ? s1 : 1.0;
    if (!(s1 >= 3.0) || !(fabs(det) > 1.0e-9 * sc * sc * sc * mscale)) {
        return 0;
    }
    c[0] = (a00 * sxz + a01 * syz + a02 * sz) / det;
    c[1] = (a01 * sxz + a11 * syz + a12 * sz) / det;
    c[2] = (a02 * sxz + a12 * syz + a22 * sz) / det;
    if (inv != NULL) {
        inv[0] = a00 / det;
        inv[1] = a11 / det;
        inv[2] = a22 / det;
        inv[3] = a01 / det;
        inv[4] = a02 / det;
        inv[5] = a12 / det;
    }
    return 1;
}

void haa_node_exact(const hda_haa_work_t *w, const hda_grid_t *g, const float *dem, uint32_t i, uint32_t j,
                    haa_node_t *nd)
{
    uint32_t m = w->m, cols = g->cols, k;
    double s1 = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0, sz = 0.0, sxz = 0.0, syz = 0.0, szz = 0.0;
    double fm = (double)m, n = (double)w->n_fp, zref = w->zref, ssr;
    double mscale = (fm * fm + 1.0) * (fm * fm + 1.0);
    for (k = 0u; k <= 2u * m; k++) {
        int32_t hw = w->half[k], dj;
        double di = (double)k - fm;
        const float *zr = dem + (size_t)(i - m + k) * cols + j;
        double rz = 0.0, rxz = 0.0, rzz = 0.0, rn = 0.0, rx = 0.0, rxx = 0.0;
        if (w->miss[i - m + k] == 0u) { /* a row without no-data cells */
            double x = -(double)hw;
            for (dj = -hw; dj <= hw; dj++) {
                double z = (double)zr[dj] - zref;
                rz += z;
                rxz += x * z;
                rzz += z * z;
                x += 1.0;
            }
            rn = (double)(2 * hw + 1);
            rxx = (double)hw * (double)(hw + 1) * rn / 3.0;
        } else {
            for (dj = -hw; dj <= hw; dj++) {
                float zf = zr[dj];
                if (isfinite(zf)) {
                    double z = (double)zf - zref, x = (double)dj;
                    rz += z;
                    rxz += x * z;
                    rzz += z * z;
                    rn += 1.0;
                    rx += x;
                    rxx += x * x;
                }
            }
        }
        sz += rz;
        syz += di * rz;
        sxz += rxz;
        szz += rzz;
        s1 += rn;
        sy += di * rn;
        syy += di * di * rn;
        sx += rx;
        sxx += rxx;
        sxy += di * rx;
    }
    nd->s1 = s1;
    if (s1 != n) {
        nd->ok = solve_plane(sxx, sxy, sx, syy, sy, s1, sxz, syz, sz, mscale, nd->c, NULL);
    } else {
        double c0[3];
        nd->ok = solve_plane(w->sxx_full, 0.0, 0.0, w->syy_full, 0.0, n, 0.0, 0.0, 0.0, mscale, c0, NULL);
        nd->c[0] = sxz * (1.0 / w->sxx_full);
        nd->c[1] = syz * (1.0 / w->syy_full);
        nd->c[2] = sz * (1.0 / n);
    }
    nd->g2 = 0.0;
    nd->ssr = 0.0;
    if (nd->ok) {
        nd->g2 = (nd->c[0] * nd->c[0] + nd->c[1] * nd->c[1]) * (1.0 / (g->cell * g->cell));
        ssr = szz - nd->c[0] * sxz - nd->c[1] * syz - nd->c[2] * sz;
        nd->ssr = (ssr > 0.0) ? ssr : 0.0;
    }
}

/* Constants of the planes of one run. */
typedef struct haa_pc {
    double tan2, tan_tol, inv_cell2, inv_cell, mscale, n;
    double inv_sxx, inv_syy, inv_n;
    int full_ok;
    double e_int, e_b, eg, lo2, hi2; /* full-disk bounds */
    /* certified tests of the fused rows: T = n Z - Sz (|n h / q - T| <= n) and
     * S2 = Sxz^2 + Syz^2 in float (relative error below 4 2^-24) */
    int fused_ok;         /* full-disk plane valid and Sxx == Syy */
    int32_t t_hi, t_lo;   /* |T| > t_hi: beyond the tolerance; |T| <= t_lo: within */
    float s2_lo, s2_hi;   /* S2 <= s2_lo: flat; S2 > s2_hi: steep */
} haa_pc_t;

static void plane_consts(const hda_haa_work_t *w, const hda_grid_t *g, const hda_haa_params_t *p, haa_pc_t *k)
{
    double fm = (double)w->m, c[3], n = (double)w->n_fp, hq = 0.5 * w->q, lo;
    k->tan_tol = tan(p->slope_tol_rad);
    k->tan2 = k->tan_tol * k->tan_tol;
    k->inv_cell2 = 1.0 / (g->cell * g->cell);
    k->inv_cell = 1.0 / g->cell;
    k->mscale = (fm * fm + 1.0) * (fm * fm + 1.0);
    k->n = n;
    k->full_ok = solve_plane(w->sxx_full, 0.0, 0.0, w->syy_full, 0.0, n, 0.0, 0.0, 0.0, k->mscale, c, NULL);
    k->inv_sxx = 1.0 / w->sxx_full;
    k->inv_syy = 1.0 / w->syy_full;
    k->inv_n = 1.0 / n;
    /* |dc| <= q/2 sqrt(S1 (M^-1)_kk) (Cauchy-Schwarz, |e| <= q/2 per cell) */
    k->e_int = hq + HAA_SLACK_H;
    k->e_b = hq * sqrt(1.0 + n * fm * fm * (k->inv_sxx + k->inv_syy)) + HAA_SLACK_H;
    k->eg = hq * sqrt(n * (k->inv_sxx + k->inv_syy)) * k->inv_cell + HAA_SLACK_G;
    lo = k->tan_tol - k->eg;
    k->lo2 = (lo > 0.0) ? lo * lo : -1.0;
    k->hi2 = (k->tan_tol + k->eg) * (k->tan_tol + k->eg);
    k->fused_ok = k->full_ok && (w->sxx_full == w->syy_full);
    {
        double a = n * p->h_tol_m * w->q_inv, sl = n * HAA_SLACK_H * w->q_inv + 2.0;
        double th = floor(a + n + sl), tl = ceil(a - n - sl) - 1.0;
        double k0 = w->q * k->inv_sxx, l2, h2; /* c0 = Sxz k0 (m per cell), g2 = k0^2 S2 / cell^2 */
        k->t_hi = (th >= 2147483647.0) ? 2147483647 : (int32_t)th;
        k->t_lo = (tl >= 2147483647.0) ? 2147483647 : ((tl < -1.0) ? -1 : (int32_t)tl);
        l2 = k->lo2 * g->cell * g->cell / (k0 * k0);
        h2 = k->hi2 * g->cell * g->cell / (k0 * k0);
        k->s2_lo = (l2 > 0.0) ? (float)(l2 * (1.0 - 1.0e-6)) : -1.0f;
        k->s2_hi = (h2 < 1.0e30) ? (float)(h2 * (1.0 + 1.0e-6)) : 1.0e30f;
    }
}

/* Lower bound of the roughness of a node from its integer moments (q units).
 * R = c . rhs is computed within dr of its exact value; the quantised residual
 * sum is Szz - R. With Ri = floor(R - dr - 1) (so that Szz - Ri > 0), the
 * integer Szz - Ri is known modulo 2^32 as u: it is u when the residual sum is
 * below 2^32 - 2 dr - 2 and larger otherwise, so Szz - R >= u - 2 dr - 2. The
 * roughness of the DEM is within q / 2 (+ slack) of the quantised one; the
 * result is scaled by 1 - 2^-21 to stay below the exact float after both
 * roundings. */
static inline double rough_lb(uint32_t szz, double r, double dr, double inv_s1, double q)
{
    uint32_t u = szz - (uint32_t)(uint64_t)(int64_t)(r - (dr + 1.0)); /* modulo 2^32 */
    double ssr = (double)u - (2.0 * dr + 2.0), rq;
    ssr = (ssr > 0.0) ? ssr : 0.0;
    rq = sqrt(ssr * inv_s1) * q - (0.5 * q + HAA_SLACK_H);
    return ((rq > 0.0) ? rq : 0.0) * (1.0 - 4.76837158203125e-7);
}

/* Bound of the rounding of R: R <= 3 n Zmax^2 <= 3 2^62 / n (Cauchy-Schwarz,
 * Zmax <= 2^31 / n), computed with a relative error below 1e-15. */
static double rough_dr(const hda_haa_work_t *w)
{
    return 1.0e-14 * 1.4e19 / (double)w->n_fp + 16.0;
}

/* The exact plane of node (i, j) into the row arrays; returns its flags. */
static uint8_t row_exact(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, uint32_t i, uint32_t j,
                         const haa_pc_t *k)
{
    haa_node_t nd;
    size_t idx = (size_t)i * g->cols + j;
    uint8_t fl = HAA_F_FIT;
    haa_node_exact(w, g, dem, i, j, &nd);
    w->n_exact_plane++;
    w->rvalid[j] = 0u;
    w->lb_rough[idx] = 0.0f;
    w->lb_grad[idx] = 0.0f;
    fl |= HAA_F_EXACT | HAA_F_LBF;
    if (nd.ok) {
        w->rc0[j] = nd.c[0];
        w->rc1[j] = nd.c[1];
        w->rc2[j] = nd.c[2];
        w->rerr[j] = 0.0;
        w->rerr_b[j] = 0.0;
        w->rvalid[j] = RV_OK | RV_EXACT;
        w->lb_grad[idx] = (float)sqrt(nd.g2);           /* the values the score uses */
        w->lb_rough[idx] = (float)sqrt(nd.ssr / nd.s1);
        fl |= HAA_F_PLANE;
        if (nd.g2 <= k->tan2) {
            fl |= HAA_F_FLAT;
        }
    }
    return fl;
}

/* Planes of the centre row i from the integer moments: row arrays rc0..rc2,
 * rerr, rerr_b, rvalid and the node arrays flag, lb_rough, lb_grad. */
static void row_planes(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, uint32_t i, int with_geom,
                       const haa_pc_t *k)
{
    uint32_t m = w->m, cols = g->cols, j;
    double n = k->n, q = w->q, hq = 0.5 * w->q;
    for (j = m; j + m < cols; j++) {
        size_t idx = (size_t)i * cols + j;
        uint32_t szu = w->qacc[Q_Z][j];
        double sz = (double)s32(szu);
        double syz = (double)s32(w->qacc[Q_YZ][j]);
        double sxz = (double)s32(w->qacc[Q_JZ][j]);
        double s1 = n, c[3], g2, eg = k->eg, lo2 = k->lo2, hi2 = k->hi2;
        int ok, flat;
        uint8_t fl = HAA_F_FIT;
        int part = (with_geom && w->acc[A_V][j] != w->n_fp);
        if (w->mode != 0u || (w->blk_fast[i / HDA_HAA_BLK][j / HDA_HAA_BLK] & (part ? 2u : 1u)) == 0u) {
            w->flag[idx] = row_exact(w, g, dem, i, j, k); /* reference mode, or sums that may not fit */
            continue;
        }
        if (part) {
            const uint32_t av = w->acc[A_V][j], ayv = w->acc[A_YV][j], avj = w->acc[A_VJ][j];
            double sy, syy, sx, sxx, sxy, inv[6];
            s1 = (double)av;
            sy = (double)s32(ayv);
            syy = (double)w->acc[A_YYV][j];
            sx = (double)s32(avj - j * av);
            sxx = (double)(uint32_t)(w->acc[A_VJJ][j] - 2u * j * avj + j * j * av);
            sxy = (double)s32(w->acc[A_YVJ][j] - j * ayv);
            ok = solve_plane(sxx, sxy, sx, syy, sy, s1, sxz, syz, sz, k->mscale, c, inv);
            if (ok) {
                double fm = (double)m, lo;
                double vb = fabs(inv[2]) + (fabs(inv[0]) + fabs(inv[1]) + 2.0 * fabs(inv[3])) * fm * fm +
                            2.0 * (fabs(inv[4]) + fabs(inv[5])) * fm;
                w->rerr[j] = hq * sqrt(s1 * fabs(inv[2])) + HAA_SLACK_H;
                w->rerr_b[j] = hq * sqrt(s1 * vb) + HAA_SLACK_H;
                eg = hq * sqrt(s1 * (fabs(inv[0]) + fabs(inv[1]))) * k->inv_cell + HAA_SLACK_G;
                lo = k->tan_tol - eg;
                lo2 = (lo > 0.0) ? lo * lo : -1.0;
                hi2 = (k->tan_tol + eg) * (k->tan_tol + eg);
            }
        } else {
            ok = k->full_ok;
            c[0] = sxz * k->inv_sxx;
            c[1] = syz * k->inv_syy;
            c[2] = sz * k->inv_n;
            w->rerr[j] = k->e_int;
            w->rerr_b[j] = k->e_b;
        }
        if (!ok) {
            w->rvalid[j] = 0u;
            w->flag[idx] = fl;
            continue;
        }
        g2 = (c[0] * c[0] + c[1] * c[1]) * (q * q) * k->inv_cell2;
        if (g2 <= lo2) {
            flat = 1;
        } else if (g2 > hi2) {
            flat = 0;
        } else { /* too close to the tolerance for the bound: exact */
            w->flag[idx] = row_exact(w, g, dem, i, j, k);
            continue;
        }
        w->rc0[j] = c[0] * q;
        w->rc1[j] = c[1] * q;
        w->rc2[j] = c[2] * q;
        w->rvalid[j] = RV_OK;
        fl |= HAA_F_PLANE;
        if (flat) {
            double gl = sqrt(g2) - eg;
            double r = c[0] * sxz + c[1] * syz + c[2] * sz;
            fl |= HAA_F_FLAT | HAA_F_LBF;
            w->lb_grad[idx] = (float)(((gl > 0.0) ? gl : 0.0) * (1.0 - 4.76837158203125e-7));
            w->lb_rough[idx] = (float)rough_lb(w->qacc[Q_ZZ][j], r, 1.0e-6 * fabs(r) + rough_dr(w), 1.0 / s1, q); /* solve rounding */
        }
        w->flag[idx] = fl;
    }
}

/* Classification of DEM row ii with the planes of centre row ci. A height
 * within the plane's error bound of a tolerance is decided on the exact plane. */
static void row_classes(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                        const hda_haa_params_t *p, uint32_t ii, uint32_t ci, uint32_t j0, uint32_t j1,
                        const haa_pc_t *k, uint8_t *class_map)
{
    uint32_t m = w->m, cols = g->cols, rows = g->rows, j;
    int row_fits = (ii >= m) && (ii + m < rows);
    double htol = p->h_tol_m, zq = w->zq, zref = w->zref;
    double fdi = (double)ii - (double)ci;
    for (j = j0; j < j1; j++) {
        size_t idx = (size_t)ii * cols + j;
        uint32_t cj = (j < m) ? m : ((j + m >= cols) ? cols - 1u - m : j);
        float zf = dem[idx];
        uint8_t c = HDA_CLASS_CLEAR;
        if (isfinite(zf)) {
            uint8_t rv = w->rvalid[cj];
            if ((rv & RV_OK) != 0u) {
                double dx = (double)j - (double)cj, h;
                if ((rv & RV_EXACT) == 0u) {
                    double e = (j == cj && ii == ci) ? w->rerr[cj] : w->rerr_b[cj];
                    h = ((double)zf - zq) - (w->rc0[cj] * dx + w->rc1[cj] * fdi + w->rc2[cj]);
                    if (!(fabs(fabs(h) - htol) > e)) { /* undecided: the exact plane of the node */
                        size_t cidx = (size_t)ci * cols + cj;
                        uint8_t fl = row_exact(w, g, dem, ci, cj, k);
                        w->flag[cidx] = (uint8_t)((w->flag[cidx] & (uint8_t)~(HAA_F_PLANE | HAA_F_FLAT)) | fl);
                        rv = w->rvalid[cj];
                    }
                }
                if ((rv & RV_EXACT) != 0u) {
                    h = ((double)zf - zref) - (w->rc0[cj] * dx + w->rc1[cj] * fdi + w->rc2[cj]);
                }
                if (h > htol) {
                    c |= HDA_CLASS_ROCK;
                } else if (h < -htol) {
                    c |= HDA_CLASS_HOLE;
                } else {
                    /* within tolerance */
                }
            }
        } else {
            c |= HDA_CLASS_LOWCONF;
        }
        if (hits != NULL && (uint32_t)hits[idx] < p->c_req) {
            c |= HDA_CLASS_LOWCONF;
        }
        if (row_fits && j >= m && j + m < cols) {
            if ((w->flag[idx] & HAA_F_FLAT) == 0u) {
                c |= HDA_CLASS_SLOPE;
            }
        } else {
            c |= HDA_CLASS_OUTSIDE;
        }
        class_map[idx] = c;
    }
}

/* Flat nodes (not exact) of centre row i in [j0, j1], full-data band
 * (Sxx = Syy): what the ranking needs for their bounds (rank.c, only for the
 * candidates): the residue u = (Szz - floor(R - dr - 1)) modulo 2^32 (see
 * rough_lb) and S2 = Sxz^2 + Syz^2. */
static void row_bounds(hda_haa_work_t *w, const hda_grid_t *g, uint32_t i, uint32_t j0, uint32_t j1,
                       const haa_pc_t *k, const uint8_t *class_map)
{
    size_t o = (size_t)i * g->cols;
    const uint8_t *fr = w->flag + o, *cr = class_map + o;
    float *lbr = w->lb_rough + o, *lbg = w->lb_grad + o;
    const uint32_t *az = w->qacc[Q_Z], *ay = w->qacc[Q_YZ], *ax = w->qacc[Q_JZ], *as = w->qacc[Q_ZZ];
    double d1 = rough_dr(w) + 1.0, inv_sxx = k->inv_sxx, inv_n = k->inv_n;
    uint32_t j;
    for (j = j0; j <= j1; j++) {
        double sz, syz, sxz, s2;
        uint32_t u;
        if (((cr[j] & HDA_CLASS_SLOPE) | (fr[j] & HAA_F_LBF)) != 0u) { /* steep, or bounds already final */
            continue;
        }
        sz = (double)s32(az[j]);
        syz = (double)s32(ay[j]);
        sxz = (double)s32(ax[j]);
        s2 = sxz * sxz + syz * syz;
        u = as[j] - (uint32_t)(uint64_t)(int64_t)((s2 * inv_sxx + sz * sz * inv_n) - d1); /* R = c . rhs */
        memcpy(&lbr[j], &u, sizeof u);
        lbg[j] = (float)s2;
    }
}

/* Node (i, j) of a fused row, one at a time: the certified tests, else the
 * exact plane; class and flag of the node and its cell. Returns 1 when the
 * node is flat by the bounds (it then needs its bounds of roughness and slope). */
static int fused_node(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                      const hda_haa_params_t *p, uint32_t i, uint32_t j, const uint32_t *zrq, const haa_pc_t *k,
                      uint8_t *class_map)
{
    size_t idx = (size_t)i * g->cols + j;
    int32_t t = s32((zrq[j + 1u] - zrq[j]) * w->n_fp - w->qacc[Q_Z][j]);
    int32_t at = (t < 0) ? -t : t;
    float fx = (float)s32(w->qacc[Q_JZ][j]), fy = (float)s32(w->qacc[Q_YZ][j]);
    float s2 = fx * fx + fy * fy;
    int flat = (s2 <= k->s2_lo), steep = (s2 > k->s2_hi), rock, hole;
    uint8_t fl;
    if ((at > k->t_lo && at <= k->t_hi) || !(flat || steep)) { /* the exact plane */
        double h, htol = p->h_tol_m;
        fl = row_exact(w, g, dem, i, j, k);
        flat = ((fl & HAA_F_FLAT) != 0u);
        h = ((double)dem[idx] - w->zref) - w->rc2[j];
        rock = (h > htol);
        hole = (h < -htol);
        class_map[idx] = (uint8_t)((rock ? HDA_CLASS_ROCK : 0u) | (hole ? HDA_CLASS_HOLE : 0u) |
                                   ((hits != NULL && (uint32_t)hits[idx] < p->c_req) ? HDA_CLASS_LOWCONF : 0u) |
                                   (flat ? 0u : HDA_CLASS_SLOPE));
        w->flag[idx] = fl;
        return 0;
    } else {
        fl = (uint8_t)(HAA_F_FIT | HAA_F_PLANE | (flat ? HAA_F_FLAT : 0u));
        rock = (t > k->t_hi);
        hole = (t < -k->t_hi);
    }
    class_map[idx] = (uint8_t)((rock ? HDA_CLASS_ROCK : 0u) | (hole ? HDA_CLASS_HOLE : 0u) |
                               ((hits != NULL && (uint32_t)hits[idx] < p->c_req) ? HDA_CLASS_LOWCONF : 0u) |
                               (flat ? 0u : HDA_CLASS_SLOPE));
    w->flag[idx] = fl;
    return flat;
}

/* Centre row i inside the DEM with data in its whole band: planes of the
 * nodes and classes of the cells (i, j), m <= j < cols - m, in one pass (the
 * reference plane of an interior cell is its own node's). The tests are
 * certified in integers (heights: T = n Z - Sz, Z the cell's quantised
 * height) and floats (slope), four nodes at a time; a node they cannot decide
 * gets its exact plane. The border nodes j = m and cols - 1 - m keep their
 * planes in the row arrays for the border cells. Bounds of roughness and slope
 * for the flat nodes of [jd0, jd1] (the divert circle). */
static void row_fused(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                      const hda_haa_params_t *p, uint32_t i, uint32_t jd0, uint32_t jd1, const haa_pc_t *k,
                      uint8_t *class_map)
{
    uint32_t m = w->m, cols = g->cols, j, jb = cols - 1u - m, b;
    const uint32_t *zrq = w->qz[i % (2u * m + 1u)][F_Z]; /* prefix sums of Z of row i */
    for (b = 0u; b < 2u; b++) { /* border nodes: approximate planes for the border cells */
        j = (b == 0u) ? m : jb;
        w->rc0[j] = (double)s32(w->qacc[Q_JZ][j]) * (w->q * k->inv_sxx);
        w->rc1[j] = (double)s32(w->qacc[Q_YZ][j]) * (w->q * k->inv_syy);
        w->rc2[j] = (double)s32(w->qacc[Q_Z][j]) * (w->q * k->inv_n);
        w->rerr[j] = k->e_int;
        w->rerr_b[j] = k->e_b;
        w->rvalid[j] = RV_OK;
    }
    j = m;
#if HAA_VECTOR_EXT
    {
        typedef int32_t haa_i4 __attribute__((vector_size(16)));
        typedef int32_t haa_i4u __attribute__((vector_size(16), aligned(4)));
        typedef float haa_f4 __attribute__((vector_size(16)));
        typedef uint16_t haa_h4u __attribute__((vector_size(8), aligned(2)));
        typedef uint16_t haa_h8 __attribute__((vector_size(16)));
        const uint32_t *az = w->qacc[Q_Z];
        const int32_t *ay = (const int32_t *)(const void *)w->qacc[Q_YZ];
        const int32_t *ax = (const int32_t *)(const void *)w->qacc[Q_JZ];
        size_t o = (size_t)i * cols;
        const uint16_t *hr = (hits != NULL) ? hits + o : NULL;
        int32_t nn = (int32_t)w->n_fp, th = k->t_hi, tl = k->t_lo, cq = (hits != NULL) ? (int32_t)p->c_req : 0;
        haa_u4 vnu = {(uint32_t)nn, (uint32_t)nn, (uint32_t)nn, (uint32_t)nn};
        haa_i4 vth = {th, th, th, th}, vnth = {-th, -th, -th, -th}, vtl = {tl, tl, tl, tl};
        haa_i4 vcq = {cq, cq, cq, cq}, one = {1, 1, 1, 1}, two = {2, 2, 2, 2}, four = {4, 4, 4, 4}, eight = {8, 8, 8, 8};
        haa_i4 zero = {0, 0, 0, 0};
        haa_f4 vlo = {k->s2_lo, k->s2_lo, k->s2_lo, k->s2_lo}, vhi = {k->s2_hi, k->s2_hi, k->s2_hi, k->s2_hi};
        for (; j + 3u <= jb; j += 4u) {
            haa_i4 t = (haa_i4)((HAA_LD(zrq + j + 1) - HAA_LD(zrq + j)) * vnu - HAA_LD(az + j)); /* modulo 2^32, |T| < 2^31 */
            haa_i4 sg = t >> 31, at = (t ^ sg) - sg;
            haa_f4 fx = __builtin_convertvector(*(const haa_i4u *)(const void *)(ax + j), haa_f4);
            haa_f4 fy = __builtin_convertvector(*(const haa_i4u *)(const void *)(ay + j), haa_f4);
            haa_f4 s2 = fx * fx + fy * fy;
            haa_i4 flat = (haa_i4)(s2 <= vlo), steep = (haa_i4)(s2 > vhi);
            haa_i4 unc = ((at > vtl) & (at <= vth)) | ~(flat | steep);
            haa_i4 low = zero, cls;
            uint32_t tt;
            if (hr != NULL) {
                low = (haa_i4)(__builtin_convertvector(*(const haa_h4u *)(const void *)(hr + j), haa_i4) < vcq);
            }
            cls = ((haa_i4)(t > vth) & one) | ((haa_i4)(t < vnth) & two) | (~flat & four) | (low & eight);
            { /* lane t's low byte is 16-bit element 2 t (pextrw on SSE2) */
                haa_h8 c8 = (haa_h8)cls; /* the flags stay clear: flat = no SLOPE bit */
                uint8_t *cp = class_map + o + j;
                cp[0] = (uint8_t)c8[0];
                cp[1] = (uint8_t)c8[2];
                cp[2] = (uint8_t)c8[4];
                cp[3] = (uint8_t)c8[6];
            }
            if ((unc[0] | unc[1] | unc[2] | unc[3]) != 0) {
                for (tt = 0u; tt < 4u; tt++) {
                    if (unc[tt] != 0) {
                        (void)fused_node(w, g, dem, hits, p, i, j + tt, zrq, k, class_map);
                    }
                }
            }
        }
    }
#endif
    for (; j <= jb; j++) {
        (void)fused_node(w, g, dem, hits, p, i, j, zrq, k, class_map);
    }
    if (jd0 <= jd1) {
        row_bounds(w, g, i, (jd0 > m) ? jd0 : m, (jd1 < jb) ? jd1 : jb, k, class_map);
    }
}

/* Border cells j0..j1-1 of a fused row i (OUTSIDE; reference plane: node
 * (i, cj), cj = m or cols - 1 - m, at dx = j - cj, dy = 0). */
static void row_classes_border(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                               const hda_haa_params_t *p, uint32_t i, uint32_t cj, uint32_t j0, uint32_t j1,
                               const haa_pc_t *k, uint8_t *class_map)
{
    size_t o = (size_t)i * g->cols;
    double htol = p->h_tol_m, zq = w->zq, zref = w->zref, eb = w->rerr_b[cj];
    uint32_t j;
    for (j = j0; j < j1; j++) {
        double dx = (double)j - (double)cj, h = 0.0; /* no valid plane: no height test */
        uint8_t c = HDA_CLASS_OUTSIDE;
        if (w->rvalid[cj] == RV_OK) { /* approximate plane */
            h = ((double)dem[o + j] - zq) - (w->rc0[cj] * dx + w->rc1[cj] * 0.0 + w->rc2[cj]);
            if (!(fabs(fabs(h) - htol) > eb)) { /* undecided: the exact plane of the node */
                uint8_t fl = row_exact(w, g, dem, i, cj, k);
                w->flag[o + cj] = (uint8_t)((w->flag[o + cj] & (uint8_t)~(HAA_F_PLANE | HAA_F_FLAT)) | fl);
                h = 0.0;
            }
        }
        if (w->rvalid[cj] == (RV_OK | RV_EXACT)) {
            h = ((double)dem[o + j] - zref) - (w->rc0[cj] * dx + w->rc1[cj] * 0.0 + w->rc2[cj]);
        }
        c |= (h > htol) ? HDA_CLASS_ROCK : ((h < -htol) ? HDA_CLASS_HOLE : HDA_CLASS_CLEAR);
        if (hits != NULL && (uint32_t)hits[o + j] < p->c_req) {
            c |= HDA_CLASS_LOWCONF;
        }
        class_map[o + j] = c;
    }
}

int haa_planes(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
               const hda_haa_params_t *p, double aim_x, double aim_y, uint8_t *class_map)
{
    uint32_t rows = g->rows, cols = g->cols, m = w->m, span = 2u * m + 1u;
    uint32_t i, j, k, ii;
    size_t n = (size_t)rows * cols;
    double sum = 0.0, cnt = 0.0;
    uint32_t band_miss = 0u, any_miss = 0u;
    uint32_t slot[HDA_HAA_SPAN];
    haa_pc_t pc;
    /* mean of the finite cells, no-data count per row (a row whose plain sum is
     * finite has none: NaN and infinities propagate), height range per block */
    for (i = 0u; i < (rows + HDA_HAA_BLK - 1u) / HDA_HAA_BLK; i++) {
        for (j = 0u; j < (cols + HDA_HAA_BLK - 1u) / HDA_HAA_BLK; j++) {
            w->blk_lo[i][j] = INFINITY;
            w->blk_hi[i][j] = -INFINITY;
        }
    }
    for (i = 0u; i < rows; i++) {
        const float *zr = dem + (size_t)i * cols;
        float *blo = w->blk_lo[i / HDA_HAA_BLK], *bhi = w->blk_hi[i / HDA_HAA_BLK];
        float smn[HDA_HAA_BCOLS], smx[HDA_HAA_BCOLS];
        uint32_t miss = 0u, j0;
        double rs = 0.0;
        w->row_lo[i] = INFINITY;
        w->row_hi[i] = -INFINITY;
        for (j0 = 0u; j0 < cols; j0 += HDA_HAA_BLK) { /* sum, and min / max of each 16-column segment */
            uint32_t j1 = (j0 + HDA_HAA_BLK < cols) ? j0 + HDA_HAA_BLK : cols, b = j0 / HDA_HAA_BLK;
            float mn = INFINITY, mx = -INFINITY;
#if HAA_VECTOR_EXT
            if (j1 - j0 == HDA_HAA_BLK) { /* four lanes of min / max (the sum stays in order) */
                typedef float haa_f4m __attribute__((vector_size(16)));
                typedef float haa_f4mu __attribute__((vector_size(16), aligned(4)));
                typedef int32_t haa_i4m __attribute__((vector_size(16)));
                const float *zs = zr + j0;
                haa_f4m vmn = *(const haa_f4mu *)(const void *)zs, vmx = vmn;
                uint32_t t;
                for (t = 0u; t < HDA_HAA_BLK; t += 4u) { /* in order */
                    rs += (double)zs[t];
                    rs += (double)zs[t + 1u];
                    rs += (double)zs[t + 2u];
                    rs += (double)zs[t + 3u];
                }
                for (t = 4u; t < HDA_HAA_BLK; t += 4u) {
                    haa_f4m v = *(const haa_f4mu *)(const void *)(zs + t);
                    haa_i4m lt = (haa_i4m)(v < vmn), gt = (haa_i4m)(v > vmx);
                    vmn = (haa_f4m)(((haa_i4m)v & lt) | ((haa_i4m)vmn & ~lt));
                    vmx = (haa_f4m)(((haa_i4m)v & gt) | ((haa_i4m)vmx & ~gt));
                }
                for (t = 0u; t < 4u; t++) { /* a NaN lane never wins a comparison; the sum then sends the row to the checks */
                    mn = (vmn[t] < mn) ? vmn[t] : mn;
                    mx = (vmx[t] > mx) ? vmx[t] : mx;
                }
            } else
#endif
            {
                for (j = j0; j < j1; j++) {
                    float zf = zr[j];
                    rs += (double)zf;
                    mn = (zf < mn) ? zf : mn;
                    mx = (zf > mx) ? zf : mx;
                }
            }
            smn[b] = mn;
            smx[b] = mx;
        }
        if (isfinite(rs)) {
            uint32_t b;
            for (b = 0u; b < (cols + HDA_HAA_BLK - 1u) / HDA_HAA_BLK; b++) {
                blo[b] = (smn[b] < blo[b]) ? smn[b] : blo[b];
                bhi[b] = (smx[b] > bhi[b]) ? smx[b] : bhi[b];
                w->row_lo[i] = (smn[b] < w->row_lo[i]) ? smn[b] : w->row_lo[i];
                w->row_hi[i] = (smx[b] > w->row_hi[i]) ? smx[b] : w->row_hi[i];
            }
        } else { /* no-data cells (or infinities): again with the checks */
            rs = 0.0;
            w->row_lo[i] = INFINITY;
            w->row_hi[i] = -INFINITY;
            for (j = 0u; j < cols; j++) {
                float zf = zr[j];
                uint32_t b = j / HDA_HAA_BLK;
                if (isfinite(zf)) {
                    rs += (double)zf;
                    blo[b] = (zf < blo[b]) ? zf : blo[b];
                    bhi[b] = (zf > bhi[b]) ? zf : bhi[b];
                    w->row_lo[i] = (zf < w->row_lo[i]) ? zf : w->row_lo[i];
                    w->row_hi[i] = (zf > w->row_hi[i]) ? zf : w->row_hi[i];
                } else {
                    miss++;
                }
            }
        }
        w->miss[i] = miss;
        any_miss += miss;
        sum += rs;
        cnt += (double)(cols - miss);
    }
    if (!(cnt > 0.0)) {
        return HDA_ERR_DEM_EMPTY;
    }
    w->zref = sum / cnt;
    w->any_miss = (any_miss != 0u) ? 1u : 0u;
    w->n_exact_plane = 0u;
    choose_quant(w, g, 0.5 * p->h_tol_m);
    plane_consts(w, g, p, &pc);
    w->rb_kg = w->q * pc.inv_sxx * pc.inv_cell; /* |grad| = sqrt(S2) q / (Sxx cell) */
    w->rb_eg = pc.eg;
    w->rb_e = 2.0 * rough_dr(w) + 2.0;
    memset(w->flag, 0, n);
    for (k = 0u; k + 1u < span; k++) {
        if (w->mode == 0u) {
            quant_row(w, dem + (size_t)k * cols, cols, k, w->miss[k], k);
        }
        if (w->any_miss) {
            prefix_row(w, dem + (size_t)k * cols, cols, k);
        }
        band_miss += w->miss[k];
    }
    for (i = m; i + m < rows; i++) {
        uint32_t rnew = i + m;
        int geom;
        if (w->mode == 0u) {
            quant_row(w, dem + (size_t)rnew * cols, cols, rnew % span, w->miss[rnew], rnew);
        }
        if (w->any_miss) {
            prefix_row(w, dem + (size_t)rnew * cols, cols, rnew % span);
        }
        band_miss += w->miss[rnew];
        geom = (band_miss != 0u);
        for (k = 0u; k < span; k++) {
            slot[k] = (i - m + k) % span;
        }
        {
            /* columns within the divert circle (its radius widened by a cell, its ends by a node) */
            double y = g->y0 + ((double)i + 0.5) * g->cell - aim_y, rw = p->divert_max_m + g->cell, r2 = rw * rw - y * y;
            uint32_t jd0 = 1u, jd1 = 0u;
            int generic = geom || !pc.fused_ok || w->mode != 0u || i == m || i + m + 1u == rows;
            {
                const uint8_t *bf = w->blk_fast[i / HDA_HAA_BLK];
                uint32_t b;
                for (b = m / HDA_HAA_BLK; b <= (cols - 1u - m) / HDA_HAA_BLK; b++) {
                    generic |= ((bf[b] & 1u) == 0u); /* a block with exact planes: the node by node path */
                }
            }
            if (r2 >= 0.0) {
                double half = sqrt(r2), x0 = (aim_x - half - g->x0) / g->cell - 1.5, x1 = (aim_x + half - g->x0) / g->cell + 0.5;
                jd0 = (x0 <= 0.0) ? 0u : ((x0 >= (double)cols) ? cols : (uint32_t)x0);
                jd1 = (x1 < 0.0) ? 0u : ((x1 >= (double)cols) ? cols : (uint32_t)x1 + 1u);
                if (jd1 < jd0) {
                    jd0 = 1u;
                    jd1 = 0u;
                }
            }
            if (w->mode == 0u) {
                add_rows_q(w, slot, span, m, cols - 1u - m, generic ? 0u : jd0, generic ? cols : jd1);
                if (geom) {
                    add_rows_geom(w, slot, span, m, cols - 1u - m);
                }
            }
            if (generic) {
                row_planes(w, g, dem, i, geom, &pc);
                if (i == m) {
                    for (ii = 0u; ii < m; ii++) {
                        row_classes(w, g, dem, hits, p, ii, m, 0u, cols, &pc, class_map);
                    }
                }
                row_classes(w, g, dem, hits, p, i, i, 0u, cols, &pc, class_map);
                if (i + m + 1u == rows) {
                    for (ii = i + 1u; ii < rows; ii++) {
                        row_classes(w, g, dem, hits, p, ii, i, 0u, cols, &pc, class_map);
                    }
                }
            } else {
                row_fused(w, g, dem, hits, p, i, jd0, jd1, &pc, class_map);
                row_classes_border(w, g, dem, hits, p, i, m, 0u, m, &pc, class_map);
                row_classes_border(w, g, dem, hits, p, i, cols - 1u - m, cols - m, cols, &pc, class_map);
            }
        }
        band_miss -= w->miss[i - m];
    }
    return HDA_OK;
}
