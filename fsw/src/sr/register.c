/*
 * 6-DoF registration of a frame against the accumulated DEM: a modified
 * Lucas-Kanade (Gauss-Newton) method in which the DEM is the template and
 * elevation plays the role of intensity. Equations: docs/algorithms.md.
 *
 * For a pixel with point p = R r d + t, the residual is e = p.z - D(p.x, p.y)
 * with D the DEM (bilinear). The pose is perturbed by a twist xi = (w, v) in
 * L: p' = exp(w)(p - t) + t + v, so de/dxi = (a x n, n) with a = p - t and
 * n = (-D_x, -D_y, 1). Huber weights, normal equations in double, rotation
 * scaled by the mean range so that all six unknowns are in metres; the step
 * is solved in the eigenbasis of the scaled normal matrix, directions whose
 * eigenvalue is below degeneracy_ratio times the largest are left unchanged
 * (kept at the prediction) and reported. Coarse to fine over a DEM pyramid.
 */
#include <math.h>
#include <string.h>

#include "sr/reg.h"
#include "sr/sr.h"

/** Rebuild the template and its pyramid after this many new frames... */
#ifndef HDA_REG_PYR_INTERVAL
#define HDA_REG_PYR_INTERVAL 8u
#endif
/** ...and after every frame while the map holds fewer frames than this. */
#ifndef HDA_REG_YOUNG_FRAMES
#define HDA_REG_YOUNG_FRAMES 16u
#endif
/** Width of the template's box filter in pixel footprints (0 = no smoothing). */
#ifndef HDA_REG_TEMPLATE_FOOTPRINTS
#define HDA_REG_TEMPLATE_FOOTPRINTS 1.0
#endif
/** Largest half-width of the template's box filter, cells. */
#ifndef HDA_REG_TEMPLATE_MAX_HALF
#define HDA_REG_TEMPLATE_MAX_HALF 32u
#endif
/** Fewest samples for a Gauss-Newton step. */
#define HDA_REG_MIN_SAMPLES 64u
/** Too little map (too_little_map): under the frame, fewer than 1/HDA_REG_MATURE_DIV of its samples
 *  on the map are live; or, for a frame that sees next to none of the map, the whole live map is smaller
 *  than 1/HDA_REG_MATURE_DIV of the ground the frame sees on the grid. */
#ifndef HDA_REG_MATURE_DIV
#define HDA_REG_MATURE_DIV 2u
#endif
#if HDA_REG_MATURE_DIV < 1 || HDA_REG_MATURE_DIV > 16
#error "HDA_REG_MATURE_DIV must be in 1..16"
#endif
/** Variance assigned to an unconstrained direction (scaled units m^2). */
#define HDA_REG_UNCONSTRAINED_VAR 1.0e6

int hda_reg_check_cfg(const hda_reg_cfg_t *c)
{
    if (c == NULL) {
        return HDA_ERR_NULL;
    }
    if (c->enable > 1u || c->anchor_frames < 1u || c->anchor_frames > 100000u || c->min_hits < 1u ||
        c->min_hits > 60000u) {
        return HDA_ERR_REG_PARAM;
    }
    if (c->levels < 1u || c->levels > (uint32_t)HDA_REG_MAX_LEVELS || c->max_iter < 1u ||
        c->max_iter > (uint32_t)HDA_REG_MAX_ITER || c->pixel_stride < 1u || c->pixel_stride > 64u) {
        return HDA_ERR_REG_PARAM;
    }
    if (!isfinite(c->tol_rot_rad) || !(c->tol_rot_rad > 0.0) || !isfinite(c->tol_trans_m) ||
        !(c->tol_trans_m > 0.0) || !isfinite(c->huber_k_m) || !(c->huber_k_m > 0.0) ||
        !isfinite(c->degeneracy_ratio) || !(c->degeneracy_ratio > 0.0) || !(c->degeneracy_ratio < 1.0) ||
        !isfinite(c->max_correction_m) || !(c->max_correction_m > 0.0) || !isfinite(c->max_correction_rad) ||
        !(c->max_correction_rad > 0.0) || !isfinite(c->min_inlier_frac) || c->min_inlier_frac < 0.0 ||
        c->min_inlier_frac > 1.0 || !isfinite(c->pred_rw_m) || !(c->pred_rw_m > 0.0) ||
        !isfinite(c->pred_rw_rad) || !(c->pred_rw_rad > 0.0) || !isfinite(c->noise_sigma_m) ||
        !(c->noise_sigma_m > 0.0)) {
        return HDA_ERR_REG_PARAM;
    }
    return HDA_OK;
}

void hda_reg_clear(hda_reg_t *reg)
{
    reg->pyr_valid = 0u;
    reg->tmpl_half = 0u;
    reg->pyr_frame = 0u;
    reg->live_cells = 0u;
    reg->have_last = 0u;
    reg->last_dw = hda_v3(0.0, 0.0, 0.0);
    reg->last_dt = hda_v3(0.0, 0.0, 0.0);
    memset(reg->last_cov, 0, sizeof reg->last_cov);
    reg->last_time_s = 0.0;
    memset(reg->pyr_off, 0, sizeof reg->pyr_off);
    memset(reg->pyr_rows, 0, sizeof reg->pyr_rows);
    memset(reg->pyr_cols, 0, sizeof reg->pyr_cols);
}

/*
 * Registration template, level 0: the live mean elevation wz / w (cells with
 * at least min_hits) averaged over a (2h + 1)^2 box, h = half the pixel
 * footprint at the frame's mean range, in cells; a cell whose box has fewer
 * than 3/4 valid cells (dead pixels, the edge of the coverage) is no-data. Without it, a map built from few frames is a
 * staircase of pixel-sized plateaus (each cell holds the one pixel that
 * covered it), and Gauss-Newton locks onto the plateau edges instead of the
 * terrain ("pixel locking"). The box is what a pixel of the frame averages,
 * so the template is the map as the frame would see it. Separable running
 * sums: rows into sr.scratch[0] (sums) and sr.scratch[1] (counts), free
 * between frames (hda_sr_finish uses them only after the last frame), then
 * columns by running per-column accumulators.
 */
static void build_template(hda_ctx_t *ctx, double footprint_m)
{
    hda_reg_t *reg = &ctx->reg;
    const hda_grid_t *g = &ctx->cfg.grid;
    const hda_sr_t *sr = &ctx->sr;
    const uint32_t rows = g->rows, cols = g->cols, min_hits = ctx->cfg.reg.min_hits;
    float *hs = ctx->sr.scratch[0], *hn = ctx->sr.scratch[1];
    double hw = 0.5 * HDA_REG_TEMPLATE_FOOTPRINTS * footprint_m / g->cell;
    uint32_t h, i, j, full, live = 0u;
    if (!(hw >= 0.0) || !isfinite(hw)) {
        hw = 0.0;
    }
    h = (hw >= (double)HDA_REG_TEMPLATE_MAX_HALF) ? HDA_REG_TEMPLATE_MAX_HALF : (uint32_t)(hw + 0.5);
    if (2u * h + 1u > rows || 2u * h + 1u > cols) {
        h = ((rows < cols ? rows : cols) - 1u) / 2u;
    }
    reg->tmpl_half = h;
    full = (2u * h + 1u) * (2u * h + 1u);
    /* rows: window sums of the live cells' means. The row's means go to col_acc and its 0/1
     * liveness to col_n (both free until the column pass); a cell that is not live adds 0.0
     * and 0, so the window needs no branch per cell. */
    for (i = 0u; i < rows; i++) {
        const size_t r0 = (size_t)i * cols;
        const float *pw = &sr->w[r0], *pwz = &sr->wz[r0];
        const uint16_t *ph = &sr->hits[r0];
        double *zrow = reg->col_acc;
        uint32_t *vrow = reg->col_n;
        double acc = 0.0;
        uint32_t n = 0u;
        for (j = 0u; j < cols; j++) {
            double z = 0.0;
            uint32_t v = 0u;
            if (ph[j] >= min_hits && pw[j] > 0.0f) {
                z = (double)pwz[j] / (double)pw[j];
                if (isfinite(z)) {
                    v = 1u;
                } else {
                    z = 0.0;
                }
            }
            zrow[j] = z;
            vrow[j] = v;
            live += v;
        }
        for (j = 0u; j < h; j++) { /* cells 0 .. h-1 enter before the first centre */
            acc += zrow[j];
            n += vrow[j];
        }
        for (j = h; j < cols + h; j++) { /* window centred at j - h: cell j enters, j - 2h - 1 leaves */
            if (j < cols) {
                acc += zrow[j];
                n += vrow[j];
            }
            if (j >= 2u * h + 1u) {
                acc -= zrow[j - 2u * h - 1u];
                n -= vrow[j - 2u * h - 1u];
            }
            hs[r0 + j - h] = (float)acc;
            hn[r0 + j - h] = (float)n;
        }
    }
    reg->live_cells = live;
    /* columns: running sums over the row results, one accumulator per column; per column the
     * row entering is added, then the row leaving subtracted, then the centre row written */
    for (j = 0u; j < cols; j++) {
        reg->col_acc[j] = 0.0;
        reg->col_n[j] = 0u;
    }
    for (i = 0u; i < rows + h; i++) {
        const int add = (i < rows), sub = (i >= 2u * h + 1u), out = (i >= h);
        const float *hsa = add ? &hs[(size_t)i * cols] : NULL, *hna = add ? &hn[(size_t)i * cols] : NULL;
        const float *hss = sub ? &hs[(size_t)(i - 2u * h - 1u) * cols] : NULL;
        const float *hns = sub ? &hn[(size_t)(i - 2u * h - 1u) * cols] : NULL;
        float *o = out ? &reg->tmpl[(size_t)(i - h) * cols] : NULL;
        double *ca = reg->col_acc;
        uint32_t *cn = reg->col_n;
        for (j = 0u; j < cols; j++) {
            if (add) {
                ca[j] += (double)hsa[j];
                cn[j] += (uint32_t)hna[j];
            }
            if (sub) {
                ca[j] -= (double)hss[j];
                cn[j] -= (uint32_t)hns[j];
            }
            if (out) {
                o[j] = (4u * cn[j] >= 3u * full) ? (float)(ca[j] / (double)cn[j]) : NAN;
            }
        }
    }
}

static void build_pyramid(hda_ctx_t *ctx, uint32_t levels, double footprint_m)
{
    hda_reg_t *reg = &ctx->reg;
    const hda_grid_t *g = &ctx->cfg.grid;
    uint32_t off = 0u, l, i, j;
    build_template(ctx, footprint_m);
    reg->pyr_rows[0] = g->rows;
    reg->pyr_cols[0] = g->cols;
    for (l = 1u; l < levels; l++) {
        const uint32_t r = reg->pyr_rows[l - 1u] / 2u, c = reg->pyr_cols[l - 1u] / 2u;
        const uint32_t pc = reg->pyr_cols[l - 1u];
        const float *src = (l == 1u) ? reg->tmpl : &reg->pyr[reg->pyr_off[l - 1u]];
        reg->pyr_off[l] = off;
        reg->pyr_rows[l] = r;
        reg->pyr_cols[l] = c;
        for (i = 0u; i < r; i++) {
            for (j = 0u; j < c; j++) {
                double s = 0.0;
                uint32_t n = 0u, a, b;
                for (a = 0u; a < 2u; a++) {
                    for (b = 0u; b < 2u; b++) {
                        const float zf = src[(size_t)(2u * i + a) * pc + 2u * j + b];
                        if (isfinite(zf)) {
                            s += (double)zf;
                            n++;
                        }
                    }
                }
                reg->pyr[off + i * c + j] = (n >= 2u) ? (float)(s / (double)n) : NAN;
            }
        }
        off += r * c;
    }
    reg->pyr_valid = 1u;
    reg->pyr_frame = ctx->frames;
}

/* Bilinear sample of level l at (x, y) with gradient; 0 when any corner lacks data. */
static int sample_level(const hda_ctx_t *ctx, uint32_t l, double x, double y, double *z, double grad[2])
{
    const hda_grid_t *g = &ctx->cfg.grid;
    const double cell = g->cell * (double)(1u << l);
    const uint32_t rows = (l == 0u) ? g->rows : ctx->reg.pyr_rows[l];
    const uint32_t cols = (l == 0u) ? g->cols : ctx->reg.pyr_cols[l];
    double u = (x - g->x0) / cell - 0.5, v = (y - g->y0) / cell - 0.5;
    double fu, fv, c[4];
    uint32_t i0, j0, q;
    if (!(u >= 0.0) || !(v >= 0.0) || u >= (double)(cols - 1u) || v >= (double)(rows - 1u)) {
        return 0;
    }
    j0 = (uint32_t)u;
    i0 = (uint32_t)v;
    fu = u - (double)j0;
    fv = v - (double)i0;
    for (q = 0u; q < 4u; q++) {
        uint32_t ii = i0 + (q >> 1), jj = j0 + (q & 1u);
        const float zf = (l == 0u) ? ctx->reg.tmpl[(size_t)ii * cols + jj]
                                   : ctx->reg.pyr[ctx->reg.pyr_off[l] + ii * cols + jj];
        if (!isfinite(zf)) {
            return 0;
        }
        c[q] = (double)zf;
    }
    *z = (1.0 - fv) * ((1.0 - fu) * c[0] + fu * c[1]) + fv * ((1.0 - fu) * c[2] + fu * c[3]);
    grad[0] = ((1.0 - fv) * (c[1] - c[0]) + fv * (c[3] - c[2])) / cell;
    grad[1] = ((1.0 - fu) * (c[2] - c[0]) + fu * (c[3] - c[1])) / cell;
    return 1;
}

typedef struct normal_eq {
    double H[36];
    double b[6];
    double rss;      /* sum of weighted squared residuals */
    uint32_t n;      /* samples */
    uint32_t inliers;
} normal_eq_t;

/* Accumulate the normal equations of the frame at pose on level l. */
static void accumulate(const hda_ctx_t *ctx, const hda_frame_t *fr, const hda_pose_t *pose, uint32_t l,
                       double scale, double huber, normal_eq_t *ne)
{
    const hda_sensor_t *s = &ctx->sensor;
    const hda_mat3_t R = hda_q_to_m3(pose->q);
    const uint32_t stride = ctx->cfg.reg.pixel_stride * (1u << l);
    const uint32_t off = stride / 2u;
    uint32_t u, v;
    int a, b;
    memset(ne, 0, sizeof *ne);
    for (v = off; v < s->cfg.rows; v += stride) {
        for (u = off; u < s->cfg.cols; u += stride) {
            const uint32_t k = v * s->cfg.cols + u;
            const double r = (double)fr->range[k];
            hda_vec3_t d, ap, n, an;
            double px, py, pz, z, grad[2], e, w, J[6];
            if (fr->flags != NULL && (fr->flags[k] & HDA_PIX_BAD_MASK) != 0u) {
                continue;
            }
            if (!isfinite(r) || !(r > 0.0) || r < s->cfg.range_min || r > s->cfg.range_max) {
                continue;
            }
            d = hda_m3_apply(&R, hda_sensor_ray(s, u, v));
            ap = hda_v3_scale(d, r);
            px = pose->t.x + ap.x;
            py = pose->t.y + ap.y;
            pz = pose->t.z + ap.z;
            if (!sample_level(ctx, l, px, py, &z, grad)) {
                continue;
            }
            e = pz - z;
            n = hda_v3(-grad[0], -grad[1], 1.0);
            an = hda_v3_cross(ap, n);
            J[0] = an.x / scale;
            J[1] = an.y / scale;
            J[2] = an.z / scale;
            J[3] = n.x;
            J[4] = n.y;
            J[5] = n.z;
            w = (fabs(e) <= huber) ? 1.0 : huber / fabs(e);
            if (fabs(e) <= huber) {
                ne->inliers++;
            }
            for (a = 0; a < 6; a++) {
                for (b = 0; b <= a; b++) {
                    ne->H[a * 6 + b] += w * J[a] * J[b];
                }
                ne->b[a] += w * J[a] * e;
            }
            ne->rss += w * e * e;
            ne->n++;
        }
    }
    for (a = 0; a < 6; a++) {
        for (b = a + 1; b < 6; b++) {
            ne->H[a * 6 + b] = ne->H[b * 6 + a];
        }
    }
}

/* Number of eigen-directions of H below ratio times its largest eigenvalue
 * (directions the terrain does not constrain). */
static int count_degenerate(const normal_eq_t *ne, double ratio, uint32_t *n_degenerate, double evals[6],
                            double evecs[36])
{
    int st = hda_eig6_sym(ne->H, evals, evecs);
    uint32_t nd = 0u;
    int k;
    if (st != HDA_OK) {
        return st;
    }
    for (k = 0; k < 6; k++) {
        if (!(evals[k] >= ratio * evals[5]) || !(evals[5] > 0.0)) {
            nd++;
        }
    }
    *n_degenerate = nd;
    return HDA_OK;
}

/*
 * Regularised Gauss-Newton step (scaled unknowns, rotation times the mean
 * range): (H + s^2 P) delta = -(b + s^2 P d), d the current deviation from
 * the prediction, P the prediction's information, s the residual noise.
 * Along directions the terrain constrains the data dominate; along those it
 * does not (a plane, or the tilt/shift ambiguity of a narrow field of view)
 * the step keeps the prediction instead of drifting.
 */
static int solve_step(const normal_eq_t *ne, const double pinfo[36], const double dev[6], double delta[6])
{
    double A[36], rhs[6];
    int a, b;
    for (a = 0; a < 6; a++) {
        double pd = 0.0;
        for (b = 0; b < 6; b++) {
            A[a * 6 + b] = ne->H[a * 6 + b] + pinfo[a * 6 + b];
            pd += pinfo[a * 6 + b] * dev[b];
        }
        rhs[a] = -(ne->b[a] + pd);
    }
    return hda_solve6_spd(A, rhs, delta, 1.0e-14, NULL);
}

/*
 * Covariance of the prediction: the last registration's covariance plus the
 * navigation random walk since it, rotation rows and columns times scale
 * (scale 1: rad, m), and diag_floor added to the diagonal.
 */
static void prediction_cov(const hda_ctx_t *ctx, double t_s, double scale, double diag_floor, double P[36])
{
    const hda_reg_cfg_t *c = &ctx->cfg.reg;
    double dt = t_s - ctx->reg.last_time_s;
    int a, b;
    if (!(dt >= 0.0)) {
        dt = 0.0;
    }
    if (dt > 1.0e4) {
        dt = 1.0e4;
    }
    for (a = 0; a < 6; a++) {
        const double sa = (a < 3) ? scale : 1.0;
        for (b = 0; b < 6; b++) {
            const double sb = (b < 3) ? scale : 1.0;
            P[a * 6 + b] = ctx->reg.last_cov[a * 6 + b] * sa * sb;
        }
        P[a * 6 + a] += ((a < 3) ? c->pred_rw_rad * c->pred_rw_rad * scale * scale : c->pred_rw_m * c->pred_rw_m) * dt
                        + diag_floor;
    }
}

/*
 * Information of the prediction in scaled units (rotation times the mean
 * range L), times the residual variance s^2: s^2 P_s^-1 with
 *     P = P_last + Q dt,  Q = diag(rw_rad^2 x 3, rw_m^2 x 3),
 * P_last the covariance of the last registered frame's correction (0 for
 * the anchor, which defines the map frame) and dt the time since it: the
 * navigation prior's error is a bias (common to all frames, taken out by
 * the anchor) plus a random walk, so the prediction prior + last correction
 * is as good as the last registration plus the walk since then.
 */
static int prediction_info(const hda_ctx_t *ctx, double t_s, double scale, double pinfo[36])
{
    const double s2 = ctx->cfg.reg.noise_sigma_m * ctx->cfg.reg.noise_sigma_m;
    double P[36], col[6], x[6];
    int a, b;
    prediction_cov(ctx, t_s, scale, 1.0e-8, P); /* floor (0.1 mm) that keeps P invertible */
    for (b = 0; b < 6; b++) {
        for (a = 0; a < 6; a++) {
            col[a] = (a == b) ? s2 : 0.0;
        }
        if (hda_solve6_spd(P, col, x, 1.0e-14, NULL) != HDA_OK) {
            return HDA_ERR_SINGULAR;
        }
        for (a = 0; a < 6; a++) {
            pinfo[a * 6 + b] = x[a];
        }
    }
    for (a = 0; a < 6; a++) { /* exact symmetry for the Cholesky solve */
        for (b = a + 1; b < 6; b++) {
            const double m = 0.5 * (pinfo[a * 6 + b] + pinfo[b * 6 + a]);
            pinfo[a * 6 + b] = m;
            pinfo[b * 6 + a] = m;
        }
    }
    return HDA_OK;
}

/* The anchor frame defines the map frame: zero correction, zero covariance. */
static void set_anchor(hda_reg_t *reg, double t_s)
{
    reg->last_dw = hda_v3(0.0, 0.0, 0.0);
    reg->last_dt = hda_v3(0.0, 0.0, 0.0);
    memset(reg->last_cov, 0, sizeof reg->last_cov);
    reg->last_time_s = t_s;
    reg->have_last = 1u;
}

/*
 * Too little map to register against (docs/algorithms.md, Registration, "Too little map").
 * The frame's finest-level samples (every pixel_stride-th pixel with a valid range, as
 * Gauss-Newton takes them) are put on the grid at the predicted pose and counted: on the grid
 * (n_grid), on a cell with any hit (n_map), on a live cell (>= min_hits hits, what the template
 * is made of; n_live). There is too little map when
 *   1. the frame is over the map (n_map >= HDA_REG_MIN_SAMPLES) but the map there is not yet
 *      mature: n_live < HDA_REG_MIN_SAMPLES, or n_live < n_map / HDA_REG_MATURE_DIV; or
 *   2. the frame sees next to none of the map (n_map < HDA_REG_MIN_SAMPLES) and the whole live
 *      map (live_cells cells when the template was built) covers less ground than
 *      n_grid / HDA_REG_MATURE_DIV samples (an empty or all but empty anchor: there is no map
 *      yet that the frame could be off).
 * A frame that sees next to none of an established map is off the map (its prior is off, or it
 * looks elsewhere): that is not "too little map"; it goes to Gauss-Newton, which fails, and is
 * kept out of the map. With min_hits = 1 every cell on the map is live (n_live = n_map): case 1
 * cannot arise; case 2 cannot either while the live map covers at least 1/HDA_REG_MATURE_DIV of
 * the ground of all the FPA's samples, and then nothing is counted (the default scenarios).
 */
static int too_little_map(const hda_ctx_t *ctx, const hda_frame_t *fr, const hda_pose_t *pose, double scale)
{
    const hda_sensor_t *s = &ctx->sensor;
    const hda_grid_t *g = &ctx->cfg.grid;
    const hda_mat3_t R = hda_q_to_m3(pose->q);
    const uint32_t stride = ctx->cfg.reg.pixel_stride, off = stride / 2u, min_hits = ctx->cfg.reg.min_hits;
    const double spacing = (double)stride * scale / s->cfg.f; /* ground distance between samples at nadir, m */
    const double sample_area = spacing * spacing;
    const double live_area = (double)ctx->reg.live_cells * g->cell * g->cell;
    const uint32_t nu = (off < s->cfg.cols) ? (s->cfg.cols - off - 1u) / stride + 1u : 0u;
    const uint32_t nv = (off < s->cfg.rows) ? (s->cfg.rows - off - 1u) / stride + 1u : 0u;
    uint32_t n_grid = 0u, n_map = 0u, n_live = 0u, u, v;
    if (min_hits <= 1u && (double)HDA_REG_MATURE_DIV * live_area >= (double)nu * (double)nv * sample_area) {
        return 0;
    }
    for (v = off; v < s->cfg.rows; v += stride) {
        for (u = off; u < s->cfg.cols; u += stride) {
            const uint32_t k = v * s->cfg.cols + u;
            const double r = (double)fr->range[k];
            hda_vec3_t ap;
            uint32_t i, j;
            size_t c;
            if (fr->flags != NULL && (fr->flags[k] & HDA_PIX_BAD_MASK) != 0u) {
                continue;
            }
            if (!isfinite(r) || !(r > 0.0) || r < s->cfg.range_min || r > s->cfg.range_max) {
                continue;
            }
            ap = hda_v3_scale(hda_m3_apply(&R, hda_sensor_ray(s, u, v)), r);
            if (!hda_grid_cell_of(g, pose->t.x + ap.x, pose->t.y + ap.y, &i, &j)) {
                continue;
            }
            n_grid++;
            c = (size_t)i * g->cols + j;
            if (ctx->sr.hits[c] >= 1u && ctx->sr.w[c] > 0.0f) {
                n_map++;
                if (ctx->sr.hits[c] >= min_hits) {
                    n_live++;
                }
            }
        }
    }
    if (n_map >= HDA_REG_MIN_SAMPLES) {
        return n_live < HDA_REG_MIN_SAMPLES || HDA_REG_MATURE_DIV * n_live < n_map;
    }
    return (double)HDA_REG_MATURE_DIV * live_area < (double)n_grid * sample_area;
}

static double mean_range(const hda_frame_t *fr, const hda_sensor_t *s)
{
    double sum = 0.0;
    uint32_t n = 0u, k, npx = s->cfg.rows * s->cfg.cols;
    for (k = 0u; k < npx; k += 7u) {
        double r = (double)fr->range[k];
        if (isfinite(r) && r >= s->cfg.range_min && r <= s->cfg.range_max && r > 0.0) {
            sum += r;
            n++;
        }
    }
    return (n > 0u) ? sum / (double)n : 1.0;
}

int hda_reg_register(hda_ctx_t *ctx, const hda_frame_t *frame, hda_pose_t *pose, hda_frame_result_t *res)
{
    const hda_reg_cfg_t *c = &ctx->cfg.reg;
    hda_pose_t cur;
    normal_eq_t ne;
    double evals[6], evecs[36], delta[6], scale, pinfo[36], dev[6];
    uint32_t levels = c->levels, l, it, nd = 0u, total_it = 0u;
    int converged = 0, failed = 0, a, b;

    *pose = frame->prior;
    res->pose = frame->prior;
    res->reg_status = HDA_REG_PRIOR_USED;
    memset(res->cov, 0, sizeof res->cov);
    if (!c->enable) {
        return HDA_OK;
    }
    if (ctx->frames < c->anchor_frames) {
        set_anchor(&ctx->reg, frame->time_s);
        return HDA_OK;
    }
    if (!ctx->reg.have_last) {
        /* registration switched on over a map built on priors: the last frame is the anchor */
        set_anchor(&ctx->reg, ctx->last_time_s);
    }
    /* the coarsest level must keep at least 8 x 8 cells */
    while (levels > 1u && ((ctx->cfg.grid.rows >> (levels - 1u)) < 8u || (ctx->cfg.grid.cols >> (levels - 1u)) < 8u)) {
        levels--;
    }
    scale = mean_range(frame, &ctx->sensor);
    if (!ctx->reg.pyr_valid || ctx->frames < HDA_REG_YOUNG_FRAMES ||
        ctx->frames - ctx->reg.pyr_frame >= HDA_REG_PYR_INTERVAL) {
        build_pyramid(ctx, levels, scale / ctx->sensor.cfg.f);
    }
    cur = hda_pose_apply_twist(&frame->prior, ctx->reg.last_dw, ctx->reg.last_dt);
    if (too_little_map(ctx, frame, &cur, scale)) {
        /* Too little map to register against: like the anchor, the frame is back-projected
         * unregistered, on the prediction (the prior when nothing has been registered yet), so
         * that the map grows; without it such a map never would (every later frame would fail
         * too). The prediction itself is left as it is: this frame adds nothing to it. */
        res->pose = cur;
        *pose = cur;
        res->correction_m = hda_v3_norm(hda_v3_sub(cur.t, frame->prior.t));
        res->correction_rad = hda_q_angle_between(frame->prior.q, cur.q);
        prediction_cov(ctx, frame->time_s, 1.0, 0.0, res->cov);
        ctx->reg.pyr_valid = 0u; /* the map changes under the next frame: rebuild its template */
        return HDA_OK;
    }
    if (prediction_info(ctx, frame->time_s, scale, pinfo) != HDA_OK) {
        failed = 1;
    }
    memset(dev, 0, sizeof dev);
    memset(&ne, 0, sizeof ne);
    for (l = levels; !failed && l-- > 0u;) {
        const double huber = c->huber_k_m * (double)(1u << l);
        converged = 0;
        for (it = 0u; it < c->max_iter; it++) {
            hda_vec3_t dw, dv;
            accumulate(ctx, frame, &cur, l, scale, huber, &ne);
            total_it++;
            if (ne.n < HDA_REG_MIN_SAMPLES) {
                failed = (l == 0u);
                break;
            }
            if (solve_step(&ne, pinfo, dev, delta) != HDA_OK) {
                failed = 1;
                break;
            }
            for (a = 0; a < 6; a++) {
                dev[a] += delta[a];
            }
            dw = hda_v3(delta[0] / scale, delta[1] / scale, delta[2] / scale);
            dv = hda_v3(delta[3], delta[4], delta[5]);
            cur = hda_pose_apply_twist(&cur, dw, dv);
            if (hda_v3_norm(dw) < c->tol_rot_rad && hda_v3_norm(dv) < c->tol_trans_m) {
                converged = 1;
                break;
            }
        }
        if (failed) {
            break;
        }
    }
    res->iterations = total_it;
    if (!failed) {
        /* statistics at the final pose, finest level */
        accumulate(ctx, frame, &cur, 0u, scale, c->huber_k_m, &ne);
        if (ne.n < HDA_REG_MIN_SAMPLES || count_degenerate(&ne, c->degeneracy_ratio, &nd, evals, evecs) != HDA_OK) {
            failed = 1;
        }
    }
    if (!failed) {
        double dof = (double)ne.n > 6.0 ? (double)ne.n - 6.0 : 1.0;
        double sigma2 = ne.rss / dof;
        double A[36], col[6], x[6];
        hda_vec3_t corr_t = hda_v3_sub(cur.t, frame->prior.t);
        res->residual_rms_m = sqrt(ne.rss / (double)ne.n);
        res->inlier_frac = (double)ne.inliers / (double)ne.n;
        res->correction_m = hda_v3_norm(corr_t);
        res->correction_rad = hda_q_angle_between(frame->prior.q, cur.q);
        res->degenerate_dirs = nd;
        /* covariance (scaled units) = sigma^2 (H + sigma^2 P_s)^-1, P_s the prediction
         * information per unit residual variance; then unscale the rotation rows/cols */
        if (!(sigma2 > c->noise_sigma_m * c->noise_sigma_m)) {
            sigma2 = c->noise_sigma_m * c->noise_sigma_m; /* never claim better than the sensor noise */
        }
        for (a = 0; a < 36; a++) {
            A[a] = ne.H[a];
        }
        for (a = 0; a < 36; a++) {
            A[a] += pinfo[a] * sigma2 / (c->noise_sigma_m * c->noise_sigma_m);
        }
        for (b = 0; b < 6 && !failed; b++) {
            for (a = 0; a < 6; a++) {
                col[a] = (a == b) ? 1.0 : 0.0;
            }
            if (hda_solve6_spd(A, col, x, 1.0e-14, NULL) != HDA_OK) {
                failed = 1;
                break;
            }
            for (a = 0; a < 6; a++) {
                double v = sigma2 * x[a];
                if (a < 3) {
                    v /= scale;
                }
                if (b < 3) {
                    v /= scale;
                }
                res->cov[a * 6 + b] = v;
            }
        }
        if (res->correction_m > c->max_correction_m || res->correction_rad > c->max_correction_rad ||
            res->inlier_frac < c->min_inlier_frac || !converged) {
            failed = 1;
        }
    }
    if (failed) {
        res->reg_status = HDA_REG_NOT_CONVERGED;
        res->pose = frame->prior;
        *pose = frame->prior;
        return HDA_OK;
    }
    res->reg_status = (nd > 0u) ? HDA_REG_DEGENERATE : HDA_REG_CONVERGED;
    res->pose = cur;
    *pose = cur;
    /* remember the correction to predict the next frame */
    ctx->reg.last_dt = hda_v3_sub(cur.t, frame->prior.t);
    ctx->reg.last_dw = hda_q_to_rotvec(hda_q_mul(cur.q, hda_q_conj(frame->prior.q)));
    memcpy(ctx->reg.last_cov, res->cov, sizeof ctx->reg.last_cov);
    ctx->reg.last_time_s = frame->time_s;
    ctx->reg.have_last = 1u;
    return HDA_OK;
}
