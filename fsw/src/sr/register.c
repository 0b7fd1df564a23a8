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

/** Rebuild the coarse pyramid levels after this many new frames. */
#ifndef HDA_REG_PYR_INTERVAL
#define HDA_REG_PYR_INTERVAL 8u
#endif
/** Fewest samples for a Gauss-Newton step. */
#define HDA_REG_MIN_SAMPLES 64u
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
        c->min_inlier_frac > 1.0 || !isfinite(c->prior_sigma_m) || !(c->prior_sigma_m > 0.0) ||
        !isfinite(c->prior_sigma_rad) || !(c->prior_sigma_rad > 0.0) || !isfinite(c->noise_sigma_m) ||
        !(c->noise_sigma_m > 0.0)) {
        return HDA_ERR_REG_PARAM;
    }
    return HDA_OK;
}

void hda_reg_clear(hda_reg_t *reg)
{
    reg->pyr_valid = 0u;
    reg->pyr_frame = 0u;
    reg->have_last = 0u;
    reg->last_dw = hda_v3(0.0, 0.0, 0.0);
    reg->last_dt = hda_v3(0.0, 0.0, 0.0);
    memset(reg->pyr_off, 0, sizeof reg->pyr_off);
    memset(reg->pyr_rows, 0, sizeof reg->pyr_rows);
    memset(reg->pyr_cols, 0, sizeof reg->pyr_cols);
}

/* Mean of the live map at cell (i, j) when it has enough hits. */
static int live_cell(const hda_sr_t *sr, const hda_grid_t *g, uint32_t min_hits, uint32_t i, uint32_t j, double *z)
{
    size_t k = (size_t)i * g->cols + j;
    if (sr->hits[k] < min_hits || !(sr->w[k] > 0.0f)) {
        return 0;
    }
    *z = (double)sr->wz[k] / (double)sr->w[k];
    return 1;
}

static void build_pyramid(hda_ctx_t *ctx, uint32_t levels)
{
    hda_reg_t *reg = &ctx->reg;
    const hda_grid_t *g = &ctx->cfg.grid;
    uint32_t off = 0u, l, i, j;
    reg->pyr_rows[0] = g->rows;
    reg->pyr_cols[0] = g->cols;
    for (l = 1u; l < levels; l++) {
        uint32_t r = reg->pyr_rows[l - 1u] / 2u, c = reg->pyr_cols[l - 1u] / 2u;
        reg->pyr_off[l] = off;
        reg->pyr_rows[l] = r;
        reg->pyr_cols[l] = c;
        for (i = 0u; i < r; i++) {
            for (j = 0u; j < c; j++) {
                double s = 0.0, z = 0.0;
                uint32_t n = 0u, a, b;
                for (a = 0u; a < 2u; a++) {
                    for (b = 0u; b < 2u; b++) {
                        uint32_t ii = 2u * i + a, jj = 2u * j + b;
                        int ok;
                        if (l == 1u) {
                            ok = live_cell(&ctx->sr, g, ctx->cfg.reg.min_hits, ii, jj, &z);
                        } else {
                            float zf = reg->pyr[reg->pyr_off[l - 1u] + ii * reg->pyr_cols[l - 1u] + jj];
                            ok = isfinite(zf);
                            z = (double)zf;
                        }
                        if (ok) {
                            s += z;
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
        if (l == 0u) {
            if (!live_cell(&ctx->sr, g, ctx->cfg.reg.min_hits, ii, jj, &c[q])) {
                return 0;
            }
        } else {
            float zf = ctx->reg.pyr[ctx->reg.pyr_off[l] + ii * cols + jj];
            if (!isfinite(zf)) {
                return 0;
            }
            c[q] = (double)zf;
        }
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
static int solve_step(const normal_eq_t *ne, const double pinfo[6], const double dev[6], double delta[6])
{
    double A[36], rhs[6];
    int a, b;
    for (a = 0; a < 6; a++) {
        for (b = 0; b < 6; b++) {
            A[a * 6 + b] = ne->H[a * 6 + b] + ((a == b) ? pinfo[a] : 0.0);
        }
        rhs[a] = -(ne->b[a] + pinfo[a] * dev[a]);
    }
    return hda_solve6_spd(A, rhs, delta, 1.0e-14, NULL);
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
    double evals[6], evecs[36], delta[6], scale, pinfo[6], dev[6];
    uint32_t levels = c->levels, l, it, nd = 0u, total_it = 0u;
    int converged = 0, failed = 0, a, b;

    *pose = frame->prior;
    res->pose = frame->prior;
    res->reg_status = HDA_REG_PRIOR_USED;
    memset(res->cov, 0, sizeof res->cov);
    if (!c->enable || ctx->frames < c->anchor_frames) {
        return HDA_OK;
    }
    /* the coarsest level must keep at least 8 x 8 cells */
    while (levels > 1u && ((ctx->cfg.grid.rows >> (levels - 1u)) < 8u || (ctx->cfg.grid.cols >> (levels - 1u)) < 8u)) {
        levels--;
    }
    if (levels > 1u && (!ctx->reg.pyr_valid || ctx->frames - ctx->reg.pyr_frame >= HDA_REG_PYR_INTERVAL)) {
        build_pyramid(ctx, levels);
    }
    cur = frame->prior;
    if (ctx->reg.have_last) {
        cur = hda_pose_apply_twist(&frame->prior, ctx->reg.last_dw, ctx->reg.last_dt);
    }
    scale = mean_range(frame, &ctx->sensor);
    {
        /* prediction information in scaled units, times the residual variance */
        const double s2 = c->noise_sigma_m * c->noise_sigma_m;
        const double sr = c->prior_sigma_rad * scale;
        for (a = 0; a < 3; a++) {
            pinfo[a] = s2 / (sr * sr);
            pinfo[a + 3] = s2 / (c->prior_sigma_m * c->prior_sigma_m);
        }
    }
    memset(dev, 0, sizeof dev);
    memset(&ne, 0, sizeof ne);
    for (l = levels; l-- > 0u;) {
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
        for (a = 0; a < 6; a++) {
            A[a * 6 + a] += pinfo[a] * sigma2 / (c->noise_sigma_m * c->noise_sigma_m);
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
    ctx->reg.have_last = 1u;
    return HDA_OK;
}
