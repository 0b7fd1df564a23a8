/* HAA steps 2-3: footprint shape, plane moments by row prefix sums over the
 * circular window, reference planes, feature heights, classification map.
 *
 * Moments are taken about the centre node in cell-index units (x = dj, y = di).
 * For each disk row di (half-width w) the row prefix sums P of the quantities
 * give the span sum P[j + w + 1] - P[j - w] in O(1); a centre costs O(2m + 1)
 * per quantity, independent of the disk area. Prefix rows live in a ring of
 * 2m + 1 rows, one new DEM row per centre row.
 *   z' = z - zref (zref = mean of the finite cells, to keep sums small)
 *   Sz   = sum_di dP_z          Syz = sum_di di dP_z
 *   Sxz  = sum_di dP_zj - j Sz  Szz = sum_di dP_zz
 * and when the band of rows holds no-data cells also the geometric moments
 *   S1 = sum dP_v, Sy = sum di dP_v, Syy = sum di^2 dP_v,
 *   Sx = sum dP_vj - j S1, Sxx = sum dP_vjj - 2 j sum dP_vj + j^2 S1,
 *   Sxy = sum di dP_vj - j Sy
 * (integer valued, exact in double). Without missing cells the geometric
 * moments are those of the full disk: S1 = n, Sx = Sy = Sxy = 0. */
#include <math.h>
#include <string.h>

#include "haa/haa_internal.h"

enum { P_Z = 0, P_ZJ = 1, P_ZZ = 2, P_V = 3, P_VJ = 4, P_VJJ = 5 };
enum { A_Z = 0, A_YZ = 1, A_ZJ = 2, A_ZZ = 3, A_V = 4, A_YV = 5, A_YYV = 6, A_VJ = 7, A_VJJ = 8, A_YVJ = 9 };

#if HDA_HAA_N_PREFIX != 6 || HDA_HAA_N_ACC != 10
#error "planes.c expects 6 prefix rows and 10 accumulators"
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

/* Row r of the DEM into ring slot `slot`: prefix sums with a leading zero. */
static void prefix_row(hda_haa_work_t *w, const float *zrow, uint32_t cols, uint32_t slot)
{
    double *restrict pz = w->pre[P_Z][slot];
    double *restrict pzj = w->pre[P_ZJ][slot];
    double *restrict pzz = w->pre[P_ZZ][slot];
    double *restrict pv = w->pre[P_V][slot];
    double *restrict pvj = w->pre[P_VJ][slot];
    double *restrict pvjj = w->pre[P_VJJ][slot];
    double sz = 0.0, szj = 0.0, szz = 0.0, sv = 0.0, svj = 0.0, svjj = 0.0;
    uint32_t j;
    pz[0] = pzj[0] = pzz[0] = pv[0] = pvj[0] = pvjj[0] = 0.0;
    for (j = 0u; j < cols; j++) {
        float zf = zrow[j];
        if (isfinite(zf)) {
            double z = (double)zf - w->zref;
            double fj = (double)j;
            sz += z;
            szj += z * fj;
            szz += z * z;
            sv += 1.0;
            svj += fj;
            svjj += fj * fj;
        }
        pz[j + 1u] = sz;
        pzj[j + 1u] = szj;
        pzz[j + 1u] = szz;
        pv[j + 1u] = sv;
        pvj[j + 1u] = svj;
        pvjj[j + 1u] = svjj;
    }
}

/* Span sums of disk row k (half-width hw, offset fdi) added to the centre-row
 * accumulators for centres j0..j1. */
static void add_row_fast(hda_haa_work_t *w, uint32_t slot, uint32_t hw, double fdi, uint32_t j0, uint32_t j1)
{
    const double *restrict pz = w->pre[P_Z][slot];
    const double *restrict pzj = w->pre[P_ZJ][slot];
    const double *restrict pzz = w->pre[P_ZZ][slot];
    double *restrict az = w->acc[A_Z];
    double *restrict ayz = w->acc[A_YZ];
    double *restrict azj = w->acc[A_ZJ];
    double *restrict azz = w->acc[A_ZZ];
    uint32_t j;
    for (j = j0; j <= j1; j++) {
        uint32_t hi = j + hw + 1u, lo = j - hw;
        double dz = pz[hi] - pz[lo];
        az[j] += dz;
        ayz[j] += fdi * dz;
        azj[j] += pzj[hi] - pzj[lo];
        azz[j] += pzz[hi] - pzz[lo];
    }
}

static void add_row_geom(hda_haa_work_t *w, uint32_t slot, uint32_t hw, double fdi, uint32_t j0, uint32_t j1)
{
    const double *restrict pv = w->pre[P_V][slot];
    const double *restrict pvj = w->pre[P_VJ][slot];
    const double *restrict pvjj = w->pre[P_VJJ][slot];
    double *restrict av = w->acc[A_V];
    double *restrict ayv = w->acc[A_YV];
    double *restrict ayyv = w->acc[A_YYV];
    double *restrict avj = w->acc[A_VJ];
    double *restrict avjj = w->acc[A_VJJ];
    double *restrict ayvj = w->acc[A_YVJ];
    double fdi2 = fdi * fdi;
    uint32_t j;
    for (j = j0; j <= j1; j++) {
        uint32_t hi = j + hw + 1u, lo = j - hw;
        double dv = pv[hi] - pv[lo];
        double dvj = pvj[hi] - pvj[lo];
        av[j] += dv;
        ayv[j] += fdi * dv;
        ayyv[j] += fdi2 * dv;
        avj[j] += dvj;
        avjj[j] += pvjj[hi] - pvjj[lo];
        ayvj[j] += fdi * dvj;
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
        double sxz = w->acc[A_ZJ][j] - fj * sz;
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
        for (k = 0u; k < (geom ? (uint32_t)HDA_HAA_N_ACC : 4u); k++) {
            memset(&w->acc[k][m], 0, (size_t)(cols - 2u * m) * sizeof(double));
        }
        for (k = 0u; k < span; k++) {
            uint32_t slot = (i - m + k) % span;
            uint32_t hw = (uint32_t)w->half[k];
            double fdi = (double)k - (double)m;
            add_row_fast(w, slot, hw, fdi, m, cols - 1u - m);
            if (geom) {
                add_row_geom(w, slot, hw, fdi, m, cols - 1u - m);
            }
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
