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

/* Linearised footprint of one pixel: ground offsets per unit a and b. */
typedef struct footprint {
    double px, py, pz; /* ground point of the pixel centre */
    double m[2][2];    /* (a, b) = m * (dx, dy) */
    double ext_x, ext_y; /* half extent of the back-projection square on the ground */
} footprint_t;

static int pixel_footprint(const hda_sensor_t *s, const hda_mat3_t *R, const hda_pose_t *pose, uint32_t u,
                           uint32_t v, double r, double scale, footprint_t *fp)
{
    hda_vec3_t d = hda_m3_apply(R, hda_sensor_ray(s, u, v));
    hda_vec3_t g[4];
    double eu_x, eu_y, ev_x, ev_y, det;
    int k;
    fp->px = pose->t.x + r * d.x;
    fp->py = pose->t.y + r * d.y;
    fp->pz = pose->t.z + r * d.z;
    for (k = 0; k < 4; k++) {
        uint32_t a = u + (uint32_t)(k & 1);
        uint32_t b = v + (uint32_t)(k >> 1);
        hda_vec3_t c = hda_m3_apply(R, hda_sensor_corner(s, a, b));
        double sc;
        if (!(c.z < -1.0e-6)) {
            return 0; /* corner ray does not descend: no ground footprint */
        }
        sc = (fp->pz - pose->t.z) / c.z;
        if (!(sc > 0.0)) {
            return 0;
        }
        g[k] = hda_v3(pose->t.x + sc * c.x, pose->t.y + sc * c.y, 0.0);
    }
    /* corners: 0 (u-,v-), 1 (u+,v-), 2 (u-,v+), 3 (u+,v+) */
    eu_x = 0.5 * ((g[1].x - g[0].x) + (g[3].x - g[2].x));
    eu_y = 0.5 * ((g[1].y - g[0].y) + (g[3].y - g[2].y));
    ev_x = 0.5 * ((g[2].x - g[0].x) + (g[3].x - g[1].x));
    ev_y = 0.5 * ((g[2].y - g[0].y) + (g[3].y - g[1].y));
    det = eu_x * ev_y - ev_x * eu_y;
    if (!(fabs(det) > 1.0e-12)) {
        return 0;
    }
    fp->m[0][0] = ev_y / det;
    fp->m[0][1] = -ev_x / det;
    fp->m[1][0] = -eu_y / det;
    fp->m[1][1] = eu_x / det;
    fp->ext_x = 0.5 * scale * (fabs(eu_x) + fabs(ev_x));
    fp->ext_y = 0.5 * scale * (fabs(eu_y) + fabs(ev_y));
    return 1;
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
static float psf_value(const hda_sr_t *sr, const hda_grid_t *g, const footprint_t *fp, int di, int dj)
{
    double dx = (double)dj * g->cell, dy = (double)di * g->cell;
    float a = (float)(fp->m[0][0] * dx + fp->m[0][1] * dy);
    float b = (float)(fp->m[1][0] * dx + fp->m[1][1] * dy);
    int ia = lut_index(a, sr->lut_half), ib = lut_index(b, sr->lut_half);
    return (ia < 0 || ib < 0) ? 0.0f : sr->acorr_lut[ia] * sr->acorr_lut[ib];
}

/* Add the frame's (central) footprint to the PSF estimate with weight wgt. */
static void psf_accumulate(hda_sr_t *sr, const hda_grid_t *g, const footprint_t *fp, double wgt)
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

/*
 * Accumulate one pixel into every cell whose centre lies in its footprint
 * square |a|, |b| <= scale/2, (a, b) the pixel coordinates of the cell
 * centre relative to the pixel centre. Over the footprint's bounding box
 * (a, b) is affine in the cell indices (i, j), so the Gaussian beam weight
 * exp(-(a^2 + b^2) / (2 sigma^2)) = exp(-Q(i, j)), Q quadratic, follows an
 * exact product recurrence along rows and columns: a handful of exp() per
 * pixel, multiplications per cell. Returns the number of cells hit.
 */
static uint32_t splat(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, const footprint_t *fp,
                      double inv2s2, float w_frame)
{
    const float hb = (float)(0.5 * cfg->footprint_scale) * 1.000001f;
    const float minw = (float)cfg->min_weight;
    const float z = (float)fp->pz, zz = (float)(fp->pz * fp->pz);
    /* (a, b) increments per column (j) and per row (i) */
    const double daj = fp->m[0][0] * g->cell, dbj = fp->m[1][0] * g->cell;
    const double dai = fp->m[0][1] * g->cell, dbi = fp->m[1][1] * g->cell;
    const double Sj = (daj * daj + dbj * dbj) * inv2s2; /* Q(j+1) - Q(j) = 2 (a daj + b dbj) inv2s2 + Sj */
    const double Si = (dai * dai + dbi * dbi) * inv2s2;
    const double Sij = 2.0 * (daj * dai + dbj * dbi) * inv2s2;
    const float qj = (float)exp(-2.0 * Sj);
    const float qi = (float)exp(-2.0 * Si);
    const float cij = (float)exp(-Sij); /* change of the column ratio per row */
    int32_t i0, i1, j0, j1, i, j;
    double a0, b0;
    float w_row, r_row, rc_row, a_row, b_row;
    uint32_t added = 0u;

    i0 = (int32_t)ceil((fp->py - fp->ext_y - g->y0) / g->cell - 0.5);
    i1 = (int32_t)floor((fp->py + fp->ext_y - g->y0) / g->cell - 0.5);
    j0 = (int32_t)ceil((fp->px - fp->ext_x - g->x0) / g->cell - 0.5);
    j1 = (int32_t)floor((fp->px + fp->ext_x - g->x0) / g->cell - 0.5);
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
    if (i0 > i1 || j0 > j1) {
        return 0u;
    }
    {
        const double dx0 = g->x0 + ((double)j0 + 0.5) * g->cell - fp->px;
        const double dy0 = g->y0 + ((double)i0 + 0.5) * g->cell - fp->py;
        a0 = fp->m[0][0] * dx0 + fp->m[0][1] * dy0;
        b0 = fp->m[1][0] * dx0 + fp->m[1][1] * dy0;
    }
    /* at (i0, j0): weight, its ratio to the next column, and to the next row */
    w_row = (float)exp(-(a0 * a0 + b0 * b0) * inv2s2);
    rc_row = (float)exp(-2.0 * (a0 * daj + b0 * dbj) * inv2s2 - Sj);
    r_row = (float)exp(-2.0 * (a0 * dai + b0 * dbi) * inv2s2 - Si);
    a_row = (float)a0;
    b_row = (float)b0;
    for (i = i0; i <= i1; i++) {
        const size_t row = (size_t)i * g->cols;
        float *pw = &sr->w[row], *pwz = &sr->wz[row], *pwzz = &sr->wzz[row];
        uint16_t *ph = &sr->hits[row];
        float wj = w_row, rj = rc_row, a = a_row, b = b_row;
        for (j = j0; j <= j1; j++) {
            if (fabsf(a) <= hb && fabsf(b) <= hb && wj >= minw) {
                const float wgt = wj * w_frame;
                pw[j] += wgt;
                pwz[j] += wgt * z;
                pwzz[j] += wgt * zz;
                ph[j] = (uint16_t)(ph[j] + (ph[j] < UINT16_MAX ? 1u : 0u));
                added++;
            }
            wj *= rj;
            rj *= qj;
            a += (float)daj;
            b += (float)dbj;
        }
        /* next row: w(i+1, j0) = w(i, j0) r_row; the row ratio and column ratio evolve */
        w_row *= r_row;
        r_row *= qi;
        rc_row *= cij;
        a_row += (float)dai;
        b_row += (float)dbi;
    }
    return added;
}

static int backproject_frame(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g,
                             const hda_sr_cfg_t *cfg, const hda_frame_t *frame, const hda_pose_t *pose,
                             hda_frame_result_t *res)
{
    const uint32_t cols = sensor->cfg.cols, rows = sensor->cfg.rows;
    const hda_mat3_t R = hda_q_to_m3(pose->q);
    const double maxext = 0.5 * (double)HDA_SR_MAX_FOOTPRINT_CELLS * g->cell;
    const double gx1 = g->x0 + (double)g->cols * g->cell, gy1 = g->y0 + (double)g->rows * g->cell;
    const double cell2 = g->cell * g->cell;
    const double inv2s2 = 1.0 / (2.0 * sensor->cfg.beam_sigma_px * sensor->cfg.beam_sigma_px);
    footprint_t fp, fp_central;
    double best_d2 = 1.0e300, w_frame = -1.0;
    uint32_t u, v;

    memset(&fp_central, 0, sizeof fp_central);
    for (v = 0; v < rows; v++) {
        for (u = 0; u < cols; u++) {
            const uint32_t k = v * cols + u;
            const double r = (double)frame->range[k];
            uint32_t kc_i, kc_j;
            double d2;
            if (frame->flags != NULL && (frame->flags[k] & HDA_PIX_BAD_MASK) != 0u) {
                res->px_flagged++;
                continue;
            }
            if (!isfinite(r) || !(r > 0.0) || r < sensor->cfg.range_min || r > sensor->cfg.range_max) {
                res->px_no_return++;
                continue;
            }
            if (!pixel_footprint(sensor, &R, pose, u, v, r, cfg->footprint_scale, &fp)) {
                res->px_off_dem++;
                continue;
            }
            if (fp.px + fp.ext_x < g->x0 || fp.px - fp.ext_x > gx1 || fp.py + fp.ext_y < g->y0 ||
                fp.py - fp.ext_y > gy1) {
                res->px_off_dem++;
                continue;
            }
            if (fp.ext_x > maxext || fp.ext_y > maxext) {
                res->px_coarse++;
                continue;
            }
            if (hda_grid_cell_of(g, fp.px, fp.py, &kc_i, &kc_j) &&
                is_outlier(sr, cfg, kc_i * g->cols + kc_j, fp.pz)) {
                res->px_outlier++;
                continue;
            }
            if (w_frame < 0.0) {
                /* frame weight from the first used pixel's footprint area, in cells */
                double area = 1.0 / (cell2 * fabs(fp.m[0][0] * fp.m[1][1] - fp.m[0][1] * fp.m[1][0]));
                w_frame = (cfg->res_weight_power > 0.0) ? pow(area, -cfg->res_weight_power) : 1.0;
            }
            {
                const uint32_t added = splat(sr, g, cfg, &fp, inv2s2, (float)w_frame);
                if (added == 0u) {
                    res->px_off_dem++;
                    continue;
                }
                res->cells_hit += added;
            }
            res->px_used++;
            d2 = ((double)u - sensor->cfg.cx) * ((double)u - sensor->cfg.cx) +
                 ((double)v - sensor->cfg.cy) * ((double)v - sensor->cfg.cy);
            if (d2 < best_d2) {
                best_d2 = d2;
                fp_central = fp;
            }
        }
    }
    if (res->px_used == 0u) {
        return HDA_ERR_NO_DATA;
    }
    psf_accumulate(sr, g, &fp_central, w_frame * (double)res->cells_hit);
    return HDA_OK;
}

int hda_sr_backproject(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g,
                       const hda_sr_cfg_t *cfg, const hda_frame_t *frame, const hda_pose_t *pose,
                       hda_frame_result_t *res)
{
    if (sr == NULL || sensor == NULL || g == NULL || cfg == NULL || frame == NULL || pose == NULL ||
        res == NULL || frame->range == NULL) {
        return HDA_ERR_NULL;
    }
    return backproject_frame(sr, sensor, g, cfg, frame, pose, res);
}
