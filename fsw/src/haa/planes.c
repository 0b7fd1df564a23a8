/* HAA steps 2-3: footprint shape, plane moments over the circular window,
 * reference planes, feature heights, classification map.
 *
 * Moments are taken about the centre node in cell-index units (x = dj, y = di),
 * of z' = z - zref (zref = mean of the finite cells; 0 where no data). The
 * 2m + 1 footprint rows live in a ring (one new DEM row per centre row).
 * Along a centre row the z moments Sz, Syz, Sxz, Szz slide (add_rows_fast):
 * a centre costs O(2m + 1), not O(disk area). When the band of rows holds
 * no-data cells the geometric moments come from row prefix sums P of
 * valid, valid j, valid j^2 over each disk row span [j - w, j + w]:
 *   S1 = sum dP_v, Sy = sum di dP_v, Syy = sum di^2 dP_v,
 *   Sx = sum dP_vj - j S1, Sxx = sum dP_vjj - 2 j sum dP_vj + j^2 S1,
 *   Sxy = sum di dP_vj - j Sy
 * (integer valued, exact in double); otherwise they are those of the full
 * disk: S1 = n, Sx = Sy = Sxy = 0, Sxx, Syy precomputed. */
#include <math.h>
#include <string.h>

#include "haa/haa_internal.h"

enum { P_V = 0, P_VJ = 1, P_VJJ = 2 };
enum { A_Z = 0, A_YZ = 1, A_ZJ = 2, A_ZZ = 3, A_V = 4, A_YV = 5, A_YYV = 6, A_VJ = 7, A_VJJ = 8, A_YVJ = 9 };

#if HDA_HAA_N_PREFIX != 3 || HDA_HAA_N_ACC != 10
#error "planes.c expects 3 prefix rows and 10 accumulators"
#endif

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

/* Row r of the DEM into ring slot `slot`: z' (0 where no data, zero padded)
 * and the prefix sums (leading zero, padded) of the validity moments. */
static void prefix_row(hda_haa_work_t *w, const float *zrow, uint32_t cols, uint32_t slot)
{
    double *restrict zr = w->zr[slot];
    double *restrict pv = w->pre[P_V][slot];
    double *restrict pvj = w->pre[P_VJ][slot];
    double *restrict pvjj = w->pre[P_VJJ][slot];
    double sv = 0.0, svj = 0.0, svjj = 0.0;
    uint32_t j;
    pv[0] = pvj[0] = pvjj[0] = 0.0;
    for (j = 0u; j < cols; j++) {
        float zf = zrow[j];
        if (isfinite(zf)) {
            double fj = (double)j;
            zr[j] = (double)zf - w->zref;
            sv += 1.0;
            svj += fj;
            svjj += fj * fj;
        } else {
            zr[j] = 0.0;
        }
        pv[j + 1u] = sv;
        pvj[j + 1u] = svj;
        pvjj[j + 1u] = svjj;
    }
    for (j = cols; j < (uint32_t)HDA_HAA_PCOLS; j++) { /* padding read by the last block */
        zr[j] = 0.0;
    }
    for (j = cols + 1u; j < (uint32_t)HDA_HAA_PCOLS; j++) {
        pv[j] = sv;
        pvj[j] = svj;
        pvjj[j] = svjj;
    }
}

/* Centres per block of the geometric moments (fixed trip count: packed
 * arithmetic at -O2). */
#define HAA_JB 4u

/* Centres per block of the sliding z moments. */
#define HAA_ZB 4u

/* The per-row terms of the centres j .. j + HAA_ZB - 1 summed over the disk
 * rows: rows rp[k] (di = -f) and rq[k] (di = +f, NULL for the centre row
 * k = m), half-width hwk[k], f = fk[k], w = fwk[k]. Per lane t:
 *   dp = a - b, sp = a + b (row -f), dq, sq (row +f)
 *   d1 += dp + dq;  d2 += f (dq - dp);  d3 += dp sp + dq sq;
 *   d4 += w (sp + sq) + (b_p + b_q).
 * With GCC/Clang the lanes are vectors of two doubles (the generic vector
 * extension: SSE2 / NEON / scalar pairs, whatever the target); otherwise
 * plain C. Both compute every lane with the same IEEE operations in the same
 * order (-ffp-contract=off), so the results are identical. */
#if defined(__GNUC__) && !defined(HAA_NO_VECTOR_EXT)
typedef double haa_v2 __attribute__((vector_size(16)));
typedef double haa_v2u __attribute__((vector_size(16), aligned(8))); /* unaligned loads */
#define HAA_LD(p) (*(const haa_v2u *)(const void *)(p))
#endif

/* Row pointers and constants of the disk rows for one centre row: pair k
 * (k < m) is row k (di = -f) and row 2m - k (di = +f), k = m the centre row;
 * pa, pb point at a and b of the first centre j0 + 1 of the slide. */
typedef struct haa_rows {
    const double *pa[HDA_HAA_MAX_RADIUS_CELLS + 1], *pb[HDA_HAA_MAX_RADIUS_CELLS + 1];
    const double *qa[HDA_HAA_MAX_RADIUS_CELLS + 1], *qb[HDA_HAA_MAX_RADIUS_CELLS + 1];
#if defined(__GNUC__) && !defined(HAA_NO_VECTOR_EXT)
    haa_v2 fv[HDA_HAA_MAX_RADIUS_CELLS + 1], fwv[HDA_HAA_MAX_RADIUS_CELLS + 1];
#endif
    double fk[HDA_HAA_MAX_RADIUS_CELLS + 1], fwk[HDA_HAA_MAX_RADIUS_CELLS + 1];
} haa_rows_t;

#if defined(__GNUC__) && !defined(HAA_NO_VECTOR_EXT)
static void moment_block(const haa_rows_t *r, uint32_t m, size_t o, double *d1, double *d2, double *d3, double *d4)
{
    haa_v2 x1a = {0.0, 0.0}, x1b = x1a, x2a = x1a, x2b = x1a, x3a = x1a, x3b = x1a, x4a = x1a, x4b = x1a;
    uint32_t k;
    for (k = 0u; k < m; k++) {
        const double *a = r->pa[k] + o, *b = r->pb[k] + o, *c = r->qa[k] + o, *e = r->qb[k] + o;
        haa_v2 pa0 = HAA_LD(a), pb0 = HAA_LD(b), qa0 = HAA_LD(c), qb0 = HAA_LD(e);
        haa_v2 dp = pa0 - pb0, sp = pa0 + pb0, dq = qa0 - qb0, sq = qa0 + qb0;
        x1a += dp + dq;
        x2a += r->fv[k] * (dq - dp);
        x3a += dp * sp + dq * sq;
        x4a += r->fwv[k] * (sp + sq) + (pb0 + qb0);
        pa0 = HAA_LD(a + 2);
        pb0 = HAA_LD(b + 2);
        qa0 = HAA_LD(c + 2);
        qb0 = HAA_LD(e + 2);
        dp = pa0 - pb0;
        sp = pa0 + pb0;
        dq = qa0 - qb0;
        sq = qa0 + qb0;
        x1b += dp + dq;
        x2b += r->fv[k] * (dq - dp);
        x3b += dp * sp + dq * sq;
        x4b += r->fwv[k] * (sp + sq) + (pb0 + qb0);
    }
    { /* the centre row, di = 0 */
        haa_v2 zero = {0.0, 0.0};
        const double *a = r->pa[m] + o, *b = r->pb[m] + o;
        haa_v2 pa0 = HAA_LD(a), pb0 = HAA_LD(b), pa1 = HAA_LD(a + 2), pb1 = HAA_LD(b + 2);
        haa_v2 dp = pa0 - pb0, sp = pa0 + pb0;
        x1a += dp + zero;
        x3a += dp * sp + zero;
        x4a += r->fwv[m] * (sp + zero) + (pb0 + zero);
        dp = pa1 - pb1;
        sp = pa1 + pb1;
        x1b += dp + zero;
        x3b += dp * sp + zero;
        x4b += r->fwv[m] * (sp + zero) + (pb1 + zero);
    }
    d1[0] = x1a[0]; d1[1] = x1a[1]; d1[2] = x1b[0]; d1[3] = x1b[1];
    d2[0] = x2a[0]; d2[1] = x2a[1]; d2[2] = x2b[0]; d2[3] = x2b[1];
    d3[0] = x3a[0]; d3[1] = x3a[1]; d3[2] = x3b[0]; d3[3] = x3b[1];
    d4[0] = x4a[0]; d4[1] = x4a[1]; d4[2] = x4b[0]; d4[3] = x4b[1];
}
#else
static void moment_block(const haa_rows_t *r, uint32_t m, size_t o, double *d1, double *d2, double *d3, double *d4)
{
    uint32_t k, t;
    for (t = 0u; t < HAA_ZB; t++) {
        d1[t] = d2[t] = d3[t] = d4[t] = 0.0;
    }
    for (k = 0u; k <= m; k++) {
        const double *pa = r->pa[k] + o, *pb = r->pb[k] + o, *qa = r->qa[k] + o, *qb = r->qb[k] + o;
        double f = r->fk[k], fw = r->fwk[k];
        for (t = 0u; t < HAA_ZB; t++) {
            double qat = (k < m) ? qa[t] : 0.0, qbt = (k < m) ? qb[t] : 0.0;
            double dp = pa[t] - pb[t], sp = pa[t] + pb[t], dq = qat - qbt, sq = qat + qbt;
            d1[t] += dp + dq;
            d2[t] += f * (dq - dp);
            d3[t] += dp * sp + dq * sq;
            d4[t] += fw * (sp + sq) + (pb[t] + qbt);
        }
    }
}
#endif

/* z moments of the centres j0..j1 of one centre row, sliding along the row.
 * At j0 they are summed directly; from j - 1 to j each disk row (offset di,
 * half-width w) gains a = z'(j + w) and loses b = z'(j - 1 - w):
 *   Sz  += a - b            Syz += di (a - b)         Szz += a^2 - b^2
 *   Sxz  = Sxz - Sz(j - 1) + w a + (w + 1) b   (x = dj measured from the new centre)
 * The disk rows are taken in symmetric pairs di = -f, +f (same half-width),
 * then di = 0. The per-row terms of two consecutive centres are summed over
 * the disk rows first (two independent lanes: one packed register per
 * moment, no spills), then chained along the row. */
static void add_rows_fast(hda_haa_work_t *w, const uint32_t *slot, uint32_t span, uint32_t j0, uint32_t j1)
{
    haa_rows_t rows_k; /* about 5 KiB of stack at the 64-cell maximum radius */
    haa_rows_t *r = &rows_k;
    uint32_t m = w->m, k;
    double sz = 0.0, syz = 0.0, sxz = 0.0, szz = 0.0;
    size_t j;
    int32_t dj;
    for (k = 0u; k < span; k++) {
        int32_t hw = w->half[k];
        double fdi = (double)k - (double)m;
        const double *zr = w->zr[slot[k]];
        for (dj = -hw; dj <= hw; dj++) {
            double z = zr[(size_t)((int32_t)j0 + dj)];
            sz += z;
            syz += fdi * z;
            sxz += (double)dj * z;
            szz += z * z;
        }
    }
    w->acc[A_Z][j0] = sz;
    w->acc[A_YZ][j0] = syz;
    w->acc[A_ZJ][j0] = sxz;
    w->acc[A_ZZ][j0] = szz;
    for (k = 0u; k <= m; k++) { /* row k: di = -f, row span - 1 - k: di = +f */
        size_t hw = (size_t)w->half[k];
        const double *zp = w->zr[slot[k]], *zq = w->zr[slot[span - 1u - k]];
        r->pa[k] = zp + ((size_t)j0 + 1u + hw);
        r->pb[k] = zp + ((size_t)j0 - hw);
        r->qa[k] = zq + ((size_t)j0 + 1u + hw);
        r->qb[k] = zq + ((size_t)j0 - hw);
        r->fk[k] = (double)m - (double)k;
        r->fwk[k] = (double)hw;
#if defined(__GNUC__) && !defined(HAA_NO_VECTOR_EXT)
        r->fv[k][0] = r->fv[k][1] = r->fk[k];
        r->fwv[k][0] = r->fwv[k][1] = r->fwk[k];
#endif
    }
    for (j = (size_t)j0 + 1u; j <= (size_t)j1; j += HAA_ZB) {
        double d1[HAA_ZB], d2[HAA_ZB], d3[HAA_ZB], d4[HAA_ZB];
        uint32_t t;
        moment_block(r, m, j - (size_t)j0 - 1u, d1, d2, d3, d4);
        for (t = 0u; t < HAA_ZB && j + t <= (size_t)j1; t++) {
            sxz = sxz - sz + d4[t];
            sz += d1[t];
            syz += d2[t];
            szz += d3[t];
            w->acc[A_Z][j + t] = sz;
            w->acc[A_YZ][j + t] = syz;
            w->acc[A_ZJ][j + t] = sxz;
            w->acc[A_ZZ][j + t] = szz;
        }
    }
}

/* The same for the geometric moments (bands with no-data cells). */
static void add_rows_geom(hda_haa_work_t *w, const uint32_t *slot, uint32_t span, uint32_t j0, uint32_t j1)
{
    uint32_t m = w->m;
    size_t j;
    for (j = j0; j <= (size_t)j1; j += HAA_JB) {
        double v[HAA_JB] = {0.0}, yv[HAA_JB] = {0.0}, yyv[HAA_JB] = {0.0};
        double vj[HAA_JB] = {0.0}, vjj[HAA_JB] = {0.0}, yvj[HAA_JB] = {0.0};
        uint32_t k, t;
        for (k = 0u; k < span; k++) {
            size_t hw = (size_t)w->half[k];
            const double *restrict pv = w->pre[P_V][slot[k]] + (j - hw);
            const double *restrict pvj = w->pre[P_VJ][slot[k]] + (j - hw);
            const double *restrict pvjj = w->pre[P_VJJ][slot[k]] + (j - hw);
            size_t len = 2u * hw + 1u;
            double fdi = (double)k - (double)m;
            double fdi2 = fdi * fdi;
            for (t = 0u; t < HAA_JB; t++) {
                double dv = pv[len + t] - pv[t];
                double dvj = pvj[len + t] - pvj[t];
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
 * (Cramer). Valid when S1 >= 3 and |det| > 1e-9 max(S1,1)^3 (m^2+1)^2. */
static int solve_plane(double sxx, double sxy, double sx, double syy, double sy, double s1, double sxz, double syz,
                       double sz, double mscale, double c[3])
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
    return 1;
}

/* Planes of the centre row i from the accumulators: row arrays rc0..rc2,
 * rvalid and the node arrays grad, rough, zc, flag. */
static void row_planes(hda_haa_work_t *w, const hda_grid_t *g, uint32_t i, int with_geom, double tan2)
{
    uint32_t m = w->m, cols = g->cols, j;
    double n = (double)w->n_fp;
    double fm = (double)m;
    double mscale = (fm * fm + 1.0) * (fm * fm + 1.0);
    double inv_cell2 = 1.0 / (g->cell * g->cell);
    double c[3] = {0.0, 0.0, 0.0};
    int full_ok;
    double inv_sxx, inv_syy, inv_n;
    full_ok = solve_plane(w->sxx_full, 0.0, 0.0, w->syy_full, 0.0, n, 0.0, 0.0, 0.0, mscale, c);
    inv_sxx = 1.0 / w->sxx_full;
    inv_syy = 1.0 / w->syy_full;
    inv_n = 1.0 / n;
    for (j = m; j + m < cols; j++) {
        size_t idx = (size_t)i * cols + j;
        double fj = (double)j;
        double sz = w->acc[A_Z][j];
        double syz = w->acc[A_YZ][j];
        double sxz = w->acc[A_ZJ][j];
        double szz = w->acc[A_ZZ][j];
        double s1 = n, ssr, g2;
        int ok;
        uint8_t fl = HAA_F_FIT;
        if (with_geom && w->acc[A_V][j] != n) {
            double sy, syy, sx, sxx, sxy, svj = w->acc[A_VJ][j];
            s1 = w->acc[A_V][j];
            sy = w->acc[A_YV][j];
            syy = w->acc[A_YYV][j];
            sx = svj - fj * s1;
            sxx = w->acc[A_VJJ][j] - 2.0 * fj * svj + fj * fj * s1;
            sxy = w->acc[A_YVJ][j] - fj * sy;
            ok = solve_plane(sxx, sxy, sx, syy, sy, s1, sxz, syz, sz, mscale, c);
        } else {
            ok = full_ok;
            c[0] = sxz * inv_sxx;
            c[1] = syz * inv_syy;
            c[2] = sz * inv_n;
        }
        if (ok) {
            g2 = (c[0] * c[0] + c[1] * c[1]) * inv_cell2;
            ssr = szz - c[0] * sxz - c[1] * syz - c[2] * sz;
            if (!(ssr > 0.0)) {
                ssr = 0.0;
            }
            w->rc0[j] = c[0];
            w->rc1[j] = c[1];
            w->rc2[j] = c[2];
            w->rvalid[j] = 1u;
            w->grad[idx] = (float)sqrt(g2);
            w->rough[idx] = (float)sqrt(ssr / s1);
            w->zc[idx] = (float)c[2];
            fl |= HAA_F_PLANE;
            if (g2 <= tan2) {
                fl |= HAA_F_FLAT;
            }
        } else {
            w->rvalid[j] = 0u;
            w->grad[idx] = 0.0f;
            w->rough[idx] = 0.0f;
            w->zc[idx] = 0.0f;
        }
        w->flag[idx] = fl;
    }
}

/* Classification of DEM row ii with the planes of centre row ci. */
static void row_classes(const hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                        const hda_haa_params_t *p, uint32_t ii, uint32_t ci, uint8_t *class_map)
{
    uint32_t m = w->m, cols = g->cols, rows = g->rows, j;
    int row_fits = (ii >= m) && (ii + m < rows);
    double htol = p->h_tol_m;
    double fdi = (double)ii - (double)ci;
    for (j = 0u; j < cols; j++) {
        size_t idx = (size_t)ii * cols + j;
        uint32_t cj = (j < m) ? m : ((j + m >= cols) ? cols - 1u - m : j);
        float zf = dem[idx];
        uint8_t c = HDA_CLASS_CLEAR;
        if (isfinite(zf)) {
            if (w->rvalid[cj]) {
                double h = ((double)zf - w->zref) -
                           (w->rc0[cj] * ((double)j - (double)cj) + w->rc1[cj] * fdi + w->rc2[cj]);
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

int haa_planes(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
               const hda_haa_params_t *p, uint8_t *class_map)
{
    uint32_t rows = g->rows, cols = g->cols, m = w->m, span = 2u * m + 1u;
    uint32_t i, j, k, ii;
    size_t n = (size_t)rows * cols;
    double sum = 0.0, cnt = 0.0, tan_tol = tan(p->slope_tol_rad), tan2 = tan_tol * tan_tol;
    uint32_t band_miss = 0u;
    uint32_t slot[HDA_HAA_SPAN];
    /* mean of the finite cells; no-data count per row */
    for (i = 0u; i < rows; i++) {
        const float *zr = dem + (size_t)i * cols;
        uint32_t miss = 0u;
        double rs = 0.0;
        for (j = 0u; j < cols; j++) {
            if (isfinite(zr[j])) {
                rs += (double)zr[j];
            } else {
                miss++;
            }
        }
        w->miss[i] = miss;
        sum += rs;
        cnt += (double)(cols - miss);
    }
    if (!(cnt > 0.0)) {
        return HDA_ERR_DEM_EMPTY;
    }
    w->zref = sum / cnt;
    memset(w->flag, 0, n);
    for (k = 0u; k + 1u < span; k++) {
        prefix_row(w, dem + (size_t)k * cols, cols, k);
        band_miss += w->miss[k];
    }
    for (i = m; i + m < rows; i++) {
        uint32_t rnew = i + m;
        int geom;
        prefix_row(w, dem + (size_t)rnew * cols, cols, rnew % span);
        band_miss += w->miss[rnew];
        geom = (band_miss != 0u);
        for (k = 0u; k < span; k++) {
            slot[k] = (i - m + k) % span;
        }
        add_rows_fast(w, slot, span, m, cols - 1u - m);
        if (geom) {
            add_rows_geom(w, slot, span, m, cols - 1u - m);
        }
        row_planes(w, g, i, geom, tan2);
        if (i == m) {
            for (ii = 0u; ii < m; ii++) {
                row_classes(w, g, dem, hits, p, ii, m, class_map);
            }
        }
        row_classes(w, g, dem, hits, p, i, i, class_map);
        if (i + m + 1u == rows) {
            for (ii = i + 1u; ii < rows; ii++) {
                row_classes(w, g, dem, hits, p, ii, i, class_map);
            }
        }
        band_miss -= w->miss[i - m];
    }
    return HDA_OK;
}
