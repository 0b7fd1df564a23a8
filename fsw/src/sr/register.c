/*
 * 6-DoF registration of a frame against the accumulated DEM: a modified
 * Lucas-Kanade (Gauss-Newton) method in which the DEM is the template and
 * elevation plays the role of intensity. Equations: docs/algorithms.md.
 *
 * For a pixel with point p = R r d + t, the residual is e = p.z - T(p.x, p.y)
 * with T the registration template (bilinear). The pose is perturbed by a
 * twist xi = (w, v) in L: p' = exp(w)(p - t) + t + v, so de/dxi = (a x n, n)
 * with a = p - t and n = (-T_x, -T_y, 1). Huber weights, normal equations in
 * double, rotation scaled by the mean range so that all six unknowns are in
 * metres, regularised by the prediction (prior + last correction) with its
 * covariance. Coarse to fine over the template's pyramid.
 *
 * Three parts, in this order per frame:
 *   prediction      the pose predicted from the prior and the last correction, and the
 *                   information of that prediction (last covariance + navigation walk);
 *   Gauss-Newton    coarse to fine, level l on every (pixel_stride 2^l)-th valid pixel;
 *   covariance      sigma^2 (H + sigma^2 P)^-1 at the final pose, and the acceptance tests.
 *
 * The template is the live map (cells with at least min_hits hits) as a frame's pixel sees
 * it: the mean of the live cells' means over a box one pixel footprint wide, evaluated on a
 * lattice of k x k-cell blocks (k about a third of the box), so that the box is 2 half + 1
 * blocks. It is refreshed in the background, a bounded number of DEM cells per frame,
 * into a back buffer that replaces the front one when complete (hda_reg_refresh).
 */
#include <math.h>
#include <string.h>

#include "sr/reg.h"
#include "sr/sr.h"

/** Width of the template's box in pixel footprints. */
#ifndef HDA_REG_TEMPLATE_FOOTPRINTS
#define HDA_REG_TEMPLATE_FOOTPRINTS 1.0
#endif
/** Largest half-width of the template's box, DEM cells. */
#ifndef HDA_REG_TEMPLATE_MAX_HALF
#define HDA_REG_TEMPLATE_MAX_HALF 32u
#endif
/** Template refresh work per frame, in DEM cells visited (stage 0; other stages are weighted). */
#ifndef HDA_REG_REFRESH_UNITS
#define HDA_REG_REFRESH_UNITS 131072u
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
/** Smallest reciprocal condition number of a 6 x 6 system that is solved (else: singular). */
#define HDA_REG_RCOND_MIN 1.0e-14
/** Floor added to the prediction covariance's diagonal (scaled units, m^2) to keep it invertible. */
#define HDA_REG_PRED_VAR_FLOOR 1.0e-8
/** Longest gap over which the navigation random walk is propagated, s. */
#define HDA_REG_MAX_GAP_S 1.0e4
/** Coarsest template level: at least this many cells a side. */
#define HDA_REG_MIN_LEVEL_CELLS 8u
/** Range samples (every n-th pixel) for the frame's mean range. */
#define HDA_REG_RANGE_SAMPLE_STEP 7u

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
    memset(reg, 0, sizeof *reg);
    reg->last_dw = hda_v3(0.0, 0.0, 0.0);
    reg->last_dt = hda_v3(0.0, 0.0, 0.0);
}

/* ------------------------------------------------------------------ template */

/*
 * Geometry of the next template from the pixel footprint: box of W = 2h + 1 DEM cells,
 * h = half a footprint (the old full-resolution template's box), blocks of k = W / 3 cells
 * (at least the k that fits HDA_REG_TMPL_CELLS), box of 2 half + 1 blocks ~ W / k.
 */
static void plan_template(hda_reg_tmpl_geom_t *geo, const hda_grid_t *g, uint32_t levels, double footprint_m)
{
    double hw = 0.5 * HDA_REG_TEMPLATE_FOOTPRINTS * footprint_m / g->cell;
    uint32_t h, W, k, rows, cols, half, l;
    if (!(hw >= 0.0) || !isfinite(hw)) {
        hw = 0.0;
    }
    h = (hw >= (double)HDA_REG_TEMPLATE_MAX_HALF) ? HDA_REG_TEMPLATE_MAX_HALF : (uint32_t)(hw + 0.5);
    W = 2u * h + 1u;
    k = (W >= 3u) ? W / 3u : 1u;
    while ((size_t)(g->rows / k) * (size_t)(g->cols / k) > (size_t)HDA_REG_TMPL_CELLS) {
        k++; /* bounded: (rows / k)(cols / k) <= rows cols / 4 at k = 2 */
    }
    rows = g->rows / k;
    cols = g->cols / k;
    half = (uint32_t)(0.5 * ((double)W / (double)k - 1.0) + 0.5);
    if (2u * half + 1u > rows || 2u * half + 1u > cols) {
        half = ((rows < cols ? rows : cols) - 1u) / 2u;
    }
    while (levels > 1u && ((rows >> (levels - 1u)) < HDA_REG_MIN_LEVEL_CELLS ||
                           (cols >> (levels - 1u)) < HDA_REG_MIN_LEVEL_CELLS)) {
        levels--;
    }
    memset(geo, 0, sizeof *geo);
    geo->block = k;
    geo->half = half;
    geo->levels = levels;
    geo->rows[0] = rows;
    geo->cols[0] = cols;
    for (l = 1u; l < levels; l++) {
        geo->off[l] = geo->off[l - 1u] + geo->rows[l - 1u] * geo->cols[l - 1u];
        geo->rows[l] = geo->rows[l - 1u] / 2u;
        geo->cols[l] = geo->cols[l - 1u] / 2u;
    }
}

static void start_cycle(hda_reg_t *reg, const hda_reg_env_t *env)
{
    plan_template(&reg->geom[1u - reg->front], env->map.grid, env->cfg->levels, reg->footprint_m);
    reg->stage = 0u;
    reg->cursor = 0u;
    reg->live_acc = 0u;
}

/* Cells per chunk of the block pass's loops: a fixed trip count that gcc -O2 vectorises. */
#define HDA_REG_CHUNK 16u

/* Adds a DEM row's live cells to the column sums: acc += the cell's live mean, cnt += 1, for each live
 * cell (min_hits hits or more and some weight); a cell that is not live adds 0 and 0. Branch-free,
 * in chunks of a fixed count, so that gcc -O2 vectorises it. (w > 0 and wz finite make the mean
 * finite; a non-finite one would only make its box no-data: accumulate skips non-finite nodes.) */
static void add_live_row(const float *restrict pw, const float *restrict pwz, const uint16_t *restrict ph,
                         float min_hits, uint32_t n, float *restrict acc, float *restrict cnt)
{
    uint32_t j0 = 0u, q;
    for (; j0 + HDA_REG_CHUNK <= n; j0 += HDA_REG_CHUNK) {
        const float *restrict a = pw + j0, *restrict b = pwz + j0;
        const uint16_t *restrict h = ph + j0;
        float *restrict m = acc + j0, *restrict o = cnt + j0;
        for (q = 0u; q < HDA_REG_CHUNK; q++) {
            const float w = a[q];
            const float on = (float)(((float)h[q] >= min_hits) & (w > 0.0f));
            m[q] += on * (b[q] / (w + (1.0f - on)));
            o[q] += on;
        }
    }
    for (; j0 < n; j0++) {
        const float w = pw[j0];
        const float on = (float)(((float)ph[j0] >= min_hits) & (w > 0.0f));
        acc[j0] += on * (pwz[j0] / (w + (1.0f - on)));
        cnt[j0] += on;
    }
}

/* acc += add over n floats, in vectorisable chunks. */
static void add_rows(float *restrict acc, const float *restrict add, uint32_t n)
{
    uint32_t j0 = 0u, q;
    for (; j0 + HDA_REG_CHUNK <= n; j0 += HDA_REG_CHUNK) {
        float *restrict d = acc + j0;
        const float *restrict a = add + j0;
        for (q = 0u; q < HDA_REG_CHUNK; q++) {
            d[q] += a[q];
        }
    }
    for (; j0 < n; j0++) {
        acc[j0] += add[j0];
    }
}

/* Stage 0, template block row B, in part `part`'s scratch: the live means of its k DEM rows summed per
 * column, then the k columns of each block summed into the block (bsum, bn). Returns its live cells. */
static uint32_t block_row(const hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, uint32_t B,
                          uint32_t part)
{
    const hda_reg_tmpl_geom_t *geo = &reg->geom[1u - reg->front];
    const hda_grid_t *g = env->map.grid;
    const uint32_t k = geo->block, cols = geo->cols[0], n = cols * k;
    float *racc = work->racc[part], *rn = work->rn[part];
    float *bs = work->bsum + (size_t)B * cols;
    float *bn = work->bn + (size_t)B * cols;
    uint32_t J, q, i, live = 0u;
    for (J = 0u; J < n; J++) {
        racc[J] = 0.0f;
        rn[J] = 0.0f;
    }
    for (i = B * k; i < B * k + k; i++) {
        const size_t r0 = (size_t)i * g->cols;
        add_live_row(env->map.w + r0, env->map.wz + r0, env->map.hits + r0, (float)env->cfg->min_hits, n, racc, rn);
    }
    for (J = 0u; J < cols; J++) {
        const float *ra = racc + (size_t)J * k, *rc = rn + (size_t)J * k;
        float sm = 0.0f, c = 0.0f;
        for (q = 0u; q < k; q++) {
            sm += ra[q];
            c += rc[q];
        }
        bs[J] = sm;
        bn[J] = c;
        live += (uint32_t)c;
    }
    return live;
}

/* Stage 1, one template row, in part `part`'s scratch: box of (2 half + 1)^2 blocks; no data when under
 * 3/4 of its cells live. */
static void box_row(const hda_reg_t *reg, hda_reg_work_t *work, uint32_t I, uint32_t part)
{
    const uint32_t b = 1u - reg->front;
    const hda_reg_tmpl_geom_t *geo = &reg->geom[b];
    const uint32_t rows = geo->rows[0], cols = geo->cols[0], h = geo->half;
    const uint32_t i0 = (I >= h) ? I - h : 0u, i1 = (I + h < rows) ? I + h : rows - 1u;
    const uint32_t side = (2u * h + 1u) * geo->block;
    const uint32_t full = side * side;
    float *cs = work->colsum[part], *cn = work->coln[part];
    float *out = &work->tmpl[b][(size_t)I * cols];
    double acc = 0.0;
    uint32_t n = 0u, J, ii;
    for (J = 0u; J < cols; J++) {
        cs[J] = 0.0f;
        cn[J] = 0.0f;
    }
    for (ii = i0; ii <= i1; ii++) {
        add_rows(cs, &work->bsum[(size_t)ii * cols], cols);
        add_rows(cn, &work->bn[(size_t)ii * cols], cols);
    }
    for (J = 0u; J < h && J < cols; J++) { /* blocks 0 .. h-1 enter before the first centre */
        acc += (double)cs[J];
        n += (uint32_t)cn[J];
    }
    for (J = h; J < cols + h; J++) { /* window centred at J - h: block J enters, J - 2h - 1 leaves */
        if (J < cols) {
            acc += (double)cs[J];
            n += (uint32_t)cn[J];
        }
        if (J >= 2u * h + 1u) {
            acc -= (double)cs[J - 2u * h - 1u];
            n -= (uint32_t)cn[J - 2u * h - 1u];
        }
        out[J - h] = (4u * n >= 3u * full && n > 0u) ? (float)(acc / (double)n) : NAN;
    }
}

/* Work units of a box row (its cost: the rows of blocks it adds). */
static uint32_t box_row_units(const hda_reg_tmpl_geom_t *geo, uint32_t I)
{
    const uint32_t rows = geo->rows[0], h = geo->half;
    const uint32_t i0 = (I >= h) ? I - h : 0u, i1 = (I + h < rows) ? I + h : rows - 1u;
    return geo->cols[0] * (i1 - i0 + 2u);
}

/* Stage 2, row i of pyramid level l >= 1: 2 x 2 means of level l - 1 (a cell needs 2 of its 4 with
 * data). */
static void pyramid_row(const hda_reg_t *reg, hda_reg_work_t *work, uint32_t l, uint32_t i)
{
    const uint32_t b = 1u - reg->front;
    const hda_reg_tmpl_geom_t *geo = &reg->geom[b];
    const uint32_t c = geo->cols[l], pc = geo->cols[l - 1u];
    const float *src = &work->tmpl[b][geo->off[l - 1u]];
    float *dst = &work->tmpl[b][geo->off[l]];
    uint32_t j;
    for (j = 0u; j < c; j++) {
        const float *p0 = &src[(size_t)(2u * i) * pc + 2u * j], *p1 = p0 + pc;
        double sm = 0.0;
        uint32_t n = 0u;
        if (isfinite(p0[0])) { sm += (double)p0[0]; n++; }
        if (isfinite(p0[1])) { sm += (double)p0[1]; n++; }
        if (isfinite(p1[0])) { sm += (double)p1[0]; n++; }
        if (isfinite(p1[1])) { sm += (double)p1[1]; n++; }
        dst[(size_t)i * c + j] = (n >= 2u) ? (float)(sm / (double)n) : NAN;
    }
}

/*
 * The refresh in chunks (a frame's refresh split over parts: hda_reg_refresh_begin, then while
 * hda_reg_refresh_plan gives a chunk: hda_reg_refresh_work on every part, hda_reg_refresh_commit).
 * A chunk is whole template block rows (stage 0) or template rows (stage 1) within the frame's
 * budget, or the rows of one pyramid level (stage 2, once the box pass is complete and budget is
 * left); the swap is done by the plan itself. Rows are independent within
 * a stage, each part has its own scratch rows, and the live count is an integer sum: the template
 * does not depend on the parts.
 */
int hda_reg_refresh_plan(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env)
{
    const hda_reg_tmpl_geom_t *geo = &reg->geom[1u - reg->front];
    if (reg->rf_budget == 0u) {
        return 0;
    }
    if (reg->stage == 0u) {
        const uint32_t per = geo->block * geo->block * geo->cols[0]; /* DEM cells of a block row */
        uint32_t m = reg->rf_budget / per + ((reg->rf_budget % per != 0u) ? 1u : 0u);
        if (m > geo->rows[0] - reg->cursor) {
            m = geo->rows[0] - reg->cursor;
        }
        reg->rf_stage = 0u;
        reg->rf_a = reg->cursor;
        reg->rf_b = reg->cursor + m;
        reg->rf_budget = (m * per < reg->rf_budget) ? reg->rf_budget - m * per : 0u;
        reg->rf_units += m * per;
        memset(reg->rf_live, 0, sizeof reg->rf_live);
        return 1;
    }
    if (reg->stage == 1u) {
        uint32_t I = reg->cursor;
        do {
            const uint32_t u = box_row_units(geo, I);
            reg->rf_budget = (u < reg->rf_budget) ? reg->rf_budget - u : 0u;
            reg->rf_units += u;
            I++;
        } while (I < geo->rows[0] && reg->rf_budget > 0u);
        reg->rf_stage = 1u;
        reg->rf_a = reg->cursor;
        reg->rf_b = I;
        return 1;
    }
    if (reg->cursor + 1u < geo->levels) {
        /* the next coarser level, its rows (stage 2: cursor counts the levels done) */
        const uint32_t l = reg->cursor + 1u;
        reg->rf_stage = 2u;
        reg->rf_a = 0u;
        reg->rf_b = geo->rows[l];
        reg->rf_units += 4u * geo->rows[l] * geo->cols[l];
        return 1;
    }
    (void)work;
    reg->front = 1u - reg->front;
    reg->ready = 1u;
    reg->live_cells = reg->live_acc;
    start_cycle(reg, env);
    reg->rf_budget = 0u; /* a cycle ends the frame's refresh */
    return 0;
}

void hda_reg_refresh_work(const hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, uint32_t part,
                          uint32_t nparts, uint32_t *live)
{
    uint32_t r;
    *live = 0u;
    for (r = reg->rf_a + part; r < reg->rf_b; r += nparts) {
        if (reg->rf_stage == 0u) {
            *live += block_row(reg, work, env, r, part);
        } else if (reg->rf_stage == 1u) {
            box_row(reg, work, r, part);
        } else {
            pyramid_row(reg, work, reg->cursor + 1u, r);
        }
    }
}

void hda_reg_refresh_commit(hda_reg_t *reg, uint32_t nparts)
{
    const hda_reg_tmpl_geom_t *geo = &reg->geom[1u - reg->front];
    uint32_t p;
    if (reg->rf_stage == 2u) {
        reg->cursor += 1u; /* a pyramid level done */
        return;
    }
    if (reg->rf_stage == 0u) {
        for (p = 0; p < nparts && p < (uint32_t)HDA_MAX_PARTS; p++) {
            reg->live_acc += reg->rf_live[p];
        }
    }
    reg->cursor = reg->rf_b;
    if (reg->cursor >= geo->rows[0]) {
        reg->stage += 1u;
        reg->cursor = 0u;
    }
}

/* Refresh within budget units on one part; bounded by one full cycle. Returns the units done. */
static uint32_t refresh(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, uint32_t budget)
{
    const uint32_t max_chunks = 2u * (uint32_t)HDA_DEM_MAX_ROWS + 4u;
    uint32_t c;
    reg->rf_budget = budget;
    reg->rf_units = 0u;
    for (c = 0u; c < max_chunks && hda_reg_refresh_plan(reg, work, env); c++) {
        hda_reg_refresh_work(reg, work, env, 0u, 1u, &reg->rf_live[0]);
        hda_reg_refresh_commit(reg, 1u);
    }
    return reg->rf_units;
}

int hda_reg_refresh_begin(hda_reg_t *reg, const hda_reg_env_t *env)
{
    reg->rf_budget = 0u;
    reg->rf_units = 0u;
    if (!env->cfg->enable) {
        return 0;
    }
    if (reg->stage == 0u && reg->cursor == 0u) {
        /* a cycle not yet begun (the first frame of the map, or the cycle after a swap): its geometry
         * from the footprint of this frame */
        start_cycle(reg, env);
    }
    /* the first template: the whole cycle now (after the anchor frame, which is not registered), so
     * that the next frame registers; later ones a bounded slice per frame */
    reg->rf_budget = (!reg->ready && reg->stage == 0u && reg->cursor == 0u) ? UINT32_MAX : HDA_REG_REFRESH_UNITS;
    return 1;
}

uint32_t hda_reg_refresh(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env)
{
    if (!hda_reg_refresh_begin(reg, env)) {
        return 0u;
    }
    return refresh(reg, work, env, reg->rf_budget);
}

/* ------------------------------------------------------------------ samples */

static int pixel_ok(const hda_sensor_t *s, const hda_frame_t *fr, uint32_t k)
{
    if (fr->flags != NULL && (fr->flags[k] & HDA_PIX_BAD_MASK) != 0u) {
        return 0;
    }
    return hda_sensor_range_ok(&s->cfg, (double)fr->range[k]);
}

/* p = R ray r: the pixel's point relative to the sensor, in L. */
static inline hda_vec3_t ray_point(const hda_mat3_t *R, const float ray[3], double r)
{
    const double x = (double)ray[0], y = (double)ray[1], z = (double)ray[2];
    hda_vec3_t p;
    p.x = r * (R->m[0][0] * x + R->m[0][1] * y + R->m[0][2] * z);
    p.y = r * (R->m[1][0] * x + R->m[1][1] * y + R->m[1][2] * z);
    p.z = r * (R->m[2][0] * x + R->m[2][1] * y + R->m[2][2] * z);
    return p;
}

/*
 * This frame's valid pixels (work->valid) and samples: level l every (pixel_stride 2^l)-th pixel
 * with a valid range, on a centred lattice. (Thinning the finest level to the pixel of largest
 * template gradient in each 2 x 2 block halved its cost but made the registration error grow:
 * docs/algorithms.md, Registration, "Cost".)
 */
static void select_samples(hda_reg_work_t *work, const hda_sensor_t *s, const hda_reg_cfg_t *c,
                          const hda_frame_t *fr, uint32_t levels)
{
    const uint32_t rows = s->cfg.rows, cols = s->cfg.cols;
    uint32_t l, u, v, k;
    for (k = 0u; k < rows * cols; k++) {
        work->valid[k] = (uint8_t)pixel_ok(s, fr, k);
    }
    for (l = 0u; l < levels; l++) {
        const uint32_t stride = c->pixel_stride * (1u << l), off = stride / 2u;
        uint32_t n = 0u;
        for (v = off; v < rows; v += stride) {
            for (u = off; u < cols; u += stride) {
                if (work->valid[v * cols + u]) {
                    work->pix[l][n++] = v * cols + u;
                }
            }
        }
        work->npix[l] = n;
    }
}

static double mean_range(const hda_frame_t *fr, const hda_sensor_t *s)
{
    double sum = 0.0;
    uint32_t n = 0u, k, npx = s->cfg.rows * s->cfg.cols;
    for (k = 0u; k < npx; k += HDA_REG_RANGE_SAMPLE_STEP) {
        const double r = (double)fr->range[k];
        if (hda_sensor_range_ok(&s->cfg, r)) {
            sum += r;
            n++;
        }
    }
    return (n > 0u) ? sum / (double)n : 1.0;
}

/* ------------------------------------------------------------------ 6 x 6 algebra */

/* Inverse of a symmetric positive definite 6 x 6 matrix, column by column, made exactly
 * symmetric. The one SPD inverse of this module. */
static int spd_inverse6(const double A[36], double Ainv[36])
{
    double col[6], x[6];
    int a, b;
    for (b = 0; b < 6; b++) {
        for (a = 0; a < 6; a++) {
            col[a] = (a == b) ? 1.0 : 0.0;
        }
        if (hda_solve6_spd(A, col, x, HDA_REG_RCOND_MIN, NULL) != HDA_OK) {
            return HDA_ERR_SINGULAR;
        }
        for (a = 0; a < 6; a++) {
            Ainv[a * 6 + b] = x[a];
        }
    }
    for (a = 0; a < 6; a++) {
        for (b = a + 1; b < 6; b++) {
            const double m = 0.5 * (Ainv[a * 6 + b] + Ainv[b * 6 + a]);
            Ainv[a * 6 + b] = m;
            Ainv[b * 6 + a] = m;
        }
    }
    return HDA_OK;
}

typedef hda_reg_ne_t normal_eq_t;

/* GCC vector extensions for the normal equations' sums where HDA_SR_VECTOR_EXT (sr/sr.h), plain C
 * elsewhere. Element-wise IEEE operations in the same order: both forms give the same bits. */
#if HDA_SR_VECTOR_EXT
typedef double reg_d2 __attribute__((vector_size(16)));
#endif

/* Accumulate the normal equations of the frame's level-l samples q0, q0 + dq, ... at pose. The innermost
 * loop of registration: the level's geometry is hoisted out of it, divisions are multiplications by
 * reciprocals, and the 21 + 6 sums are local (packed lower triangle) until the end. */
static void accumulate(const hda_reg_t *reg, const hda_reg_work_t *work, const hda_reg_env_t *env,
                       const hda_frame_t *fr, const hda_pose_t *pose, uint32_t l, double scale, double huber,
                       uint32_t q0, uint32_t dq, normal_eq_t *ne)
{
    const hda_sensor_t *s = env->sensor;
    const hda_grid_t *g = env->map.grid;
    const hda_reg_tmpl_geom_t *geo = &reg->geom[reg->front];
    const double cell = g->cell * (double)geo->block * (double)(1u << l), inv_cell = 1.0 / cell;
    const double inv_scale = 1.0 / scale;
    const double umax = (double)(geo->cols[l] - 1u), vmax = (double)(geo->rows[l] - 1u);
    const uint32_t cols = geo->cols[l];
    const float *t = &work->tmpl[reg->front][geo->off[l]];
    const hda_mat3_t R = hda_q_to_m3(pose->q);
    const uint32_t n = work->npix[l];
    const uint32_t *pix = work->pix[l];
    const double ux0 = (pose->t.x - g->x0) * inv_cell - 0.5, vy0 = (pose->t.y - g->y0) * inv_cell - 0.5;
    double h[21], bb[6], rss = 0.0;
    uint32_t q, used = 0u, inliers = 0u;
    int a, b;
#if HDA_SR_VECTOR_EXT
    reg_d2 H2[12], B2[3];
    for (a = 0; a < 12; a++) {
        H2[a] = (reg_d2){0.0, 0.0};
    }
    for (a = 0; a < 3; a++) {
        B2[a] = (reg_d2){0.0, 0.0};
    }
#endif
    for (a = 0; a < 21; a++) {
        h[a] = 0.0;
    }
    for (a = 0; a < 6; a++) {
        bb[a] = 0.0;
    }
    for (q = q0; q < n; q += dq) {
        const uint32_t k = pix[q];
        const hda_vec3_t ap = ray_point(&R, s->ray[k], (double)fr->range[k]);
        const double u = ux0 + ap.x * inv_cell, v = vy0 + ap.y * inv_cell;
        double fu, fv, c0, c1, c2, c3, gx, gy, e, w, J[6];
#if !HDA_SR_VECTOR_EXT
        double wJ[6];
#endif
        const float *p0;
        uint32_t i0, j0;
        if (!(u >= 0.0) || !(v >= 0.0) || u >= umax || v >= vmax) {
            continue;
        }
        j0 = (uint32_t)u;
        i0 = (uint32_t)v;
        p0 = &t[(size_t)i0 * cols + j0];
        c0 = (double)p0[0];
        c1 = (double)p0[1];
        c2 = (double)p0[cols];
        c3 = (double)p0[cols + 1u];
        fu = u - (double)j0;
        fv = v - (double)i0;
        e = pose->t.z + ap.z - ((1.0 - fv) * ((1.0 - fu) * c0 + fu * c1) + fv * ((1.0 - fu) * c2 + fu * c3));
        if (!isfinite(e)) {
            continue; /* never across no-data: a NaN corner makes e NaN, even at a bilinear weight of 0 */
        }
        gx = ((1.0 - fv) * (c1 - c0) + fv * (c3 - c2)) * inv_cell;
        gy = ((1.0 - fu) * (c2 - c0) + fu * (c3 - c1)) * inv_cell;
        /* J = (a x n / scale, n), n = (-gx, -gy, 1) */
        J[0] = (ap.y + ap.z * gy) * inv_scale;
        J[1] = (-ap.z * gx - ap.x) * inv_scale;
        J[2] = (-ap.x * gy + ap.y * gx) * inv_scale;
        J[3] = -gx;
        J[4] = -gy;
        J[5] = 1.0;
        if (fabs(e) <= huber) {
            w = 1.0;
            inliers++;
        } else {
            w = huber / fabs(e);
        }
#if HDA_SR_VECTOR_EXT
        {
            /* pairs of lanes; element (a, b) of H2 gets wJ[a] J[b] in sample order, as h[] below */
            const reg_d2 J01 = {J[0], J[1]}, J23 = {J[2], J[3]}, J45 = {J[4], J[5]}, ww = {w, w}, ee = {e, e};
            const reg_d2 W01 = ww * J01, W23 = ww * J23, W45 = ww * J45;
            const reg_d2 w0 = {W01[0], W01[0]}, w1 = {W01[1], W01[1]}, w2 = {W23[0], W23[0]};
            const reg_d2 w3 = {W23[1], W23[1]}, w4 = {W45[0], W45[0]}, w5 = {W45[1], W45[1]};
            B2[0] += W01 * ee;
            B2[1] += W23 * ee;
            B2[2] += W45 * ee;
            H2[0] += w0 * J01;
            H2[1] += w1 * J01;
            H2[2] += w2 * J01;
            H2[3] += w2 * J23;
            H2[4] += w3 * J01;
            H2[5] += w3 * J23;
            H2[6] += w4 * J01;
            H2[7] += w4 * J23;
            H2[8] += w4 * J45;
            H2[9] += w5 * J01;
            H2[10] += w5 * J23;
            H2[11] += w5 * J45;
        }
#else
        for (a = 0; a < 6; a++) {
            wJ[a] = w * J[a];
            bb[a] += wJ[a] * e;
        }
        h[0] += wJ[0] * J[0];
        h[1] += wJ[1] * J[0];
        h[2] += wJ[1] * J[1];
        h[3] += wJ[2] * J[0];
        h[4] += wJ[2] * J[1];
        h[5] += wJ[2] * J[2];
        h[6] += wJ[3] * J[0];
        h[7] += wJ[3] * J[1];
        h[8] += wJ[3] * J[2];
        h[9] += wJ[3] * J[3];
        h[10] += wJ[4] * J[0];
        h[11] += wJ[4] * J[1];
        h[12] += wJ[4] * J[2];
        h[13] += wJ[4] * J[3];
        h[14] += wJ[4] * J[4];
        h[15] += wJ[5] * J[0];
        h[16] += wJ[5] * J[1];
        h[17] += wJ[5] * J[2];
        h[18] += wJ[5] * J[3];
        h[19] += wJ[5] * J[4];
        h[20] += wJ[5] * J[5];
#endif
        rss += w * e * e;
        used++;
    }
#if HDA_SR_VECTOR_EXT
    {
        /* the packed lower triangle from the pairs */
        static const uint8_t src[21][2] = {{0, 0}, {1, 0}, {1, 1}, {2, 0}, {2, 1}, {3, 0}, {4, 0},
                                           {4, 1}, {5, 0}, {5, 1}, {6, 0}, {6, 1}, {7, 0}, {7, 1},
                                           {8, 0}, {9, 0}, {9, 1}, {10, 0}, {10, 1}, {11, 0}, {11, 1}};
        for (a = 0; a < 21; a++) {
            h[a] = H2[src[a][0]][src[a][1]];
        }
        for (a = 0; a < 3; a++) {
            bb[2 * a] = B2[a][0];
            bb[2 * a + 1] = B2[a][1];
        }
    }
#endif
    memset(ne, 0, sizeof *ne);
    q = 0u;
    for (a = 0; a < 6; a++) {
        for (b = 0; b <= a; b++) {
            ne->H[a * 6 + b] = h[q];
            ne->H[b * 6 + a] = h[q];
            q++;
        }
        ne->b[a] = bb[a];
    }
    ne->rss = rss;
    ne->n = used;
    ne->inliers = inliers;
}

/* Number of eigen-directions of H below ratio times its largest eigenvalue
 * (directions the terrain does not constrain). */
static int count_degenerate(const normal_eq_t *ne, double ratio, uint32_t *n_degenerate)
{
    double evals[6], evecs[36];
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

/* ------------------------------------------------------------------ prediction */

/*
 * Covariance of the prediction: the last registration's covariance plus the
 * navigation random walk since it, rotation rows and columns times scale
 * (scale 1: rad, m), and diag_floor added to the diagonal.
 */
static void prediction_cov(const hda_reg_t *reg, const hda_reg_cfg_t *c, double t_s, double scale,
                           double diag_floor, double P[36])
{
    double dt = t_s - reg->last_time_s;
    int a, b;
    if (!(dt >= 0.0)) {
        dt = 0.0;
    }
    if (dt > HDA_REG_MAX_GAP_S) {
        dt = HDA_REG_MAX_GAP_S;
    }
    for (a = 0; a < 6; a++) {
        const double sa = (a < 3) ? scale : 1.0;
        for (b = 0; b < 6; b++) {
            const double sb = (b < 3) ? scale : 1.0;
            P[a * 6 + b] = reg->last_cov[a * 6 + b] * sa * sb;
        }
        P[a * 6 + a] += ((a < 3) ? c->pred_rw_rad * c->pred_rw_rad * scale * scale : c->pred_rw_m * c->pred_rw_m) * dt
                        + diag_floor;
    }
}

/*
 * Information of the prediction in scaled units (rotation times the mean range L), times the
 * residual variance s^2: s^2 P_s^-1 with P = P_last + Q dt, Q = diag(rw_rad^2 x 3, rw_m^2 x 3),
 * P_last the covariance of the last registered frame's correction (0 for the anchor, which
 * defines the map frame) and dt the time since it: the navigation prior's error is a bias
 * (common to all frames, taken out by the anchor) plus a random walk, so the prediction
 * prior + last correction is as good as the last registration plus the walk since then.
 */
static int prediction_info(const hda_reg_t *reg, const hda_reg_cfg_t *c, double t_s, double scale, double pinfo[36])
{
    const double s2 = c->noise_sigma_m * c->noise_sigma_m;
    double P[36];
    int a;
    prediction_cov(reg, c, t_s, scale, HDA_REG_PRED_VAR_FLOOR, P);
    if (spd_inverse6(P, pinfo) != HDA_OK) {
        return HDA_ERR_SINGULAR;
    }
    for (a = 0; a < 36; a++) {
        pinfo[a] *= s2;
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
 * The frame's level-1 lattice samples (every 2 pixel_stride-th pixel with a valid range) are
 * put on the grid at the predicted pose and counted: on the grid (n_grid), on a cell with any
 * hit (n_map), on a live cell (>= min_hits hits, what the template is made of) that the template in
 * use covers (n_live; n_live_map without that condition). There is too little map when
 *   1. the frame is over the map (n_map >= HDA_REG_MIN_SAMPLES) but the map there is not yet
 *      mature: n_live < HDA_REG_MIN_SAMPLES, or n_live < n_map / HDA_REG_MATURE_DIV; or
 *   2. the frame sees next to none of the map (n_map < HDA_REG_MIN_SAMPLES) and the whole live
 *      map (live_cells cells in the template's pass) covers less ground than
 *      n_grid / HDA_REG_MATURE_DIV samples (an empty or all but empty anchor: there is no map
 *      yet that the frame could be off).
 * When case 1 holds only because the template in use is older than the map (it would not hold with
 * n_live_map), the verdict is HDA_REG_MAP_STALE_TEMPLATE: the caller refreshes the template at once
 * and asks again.
 * A frame that sees next to none of an established map is off the map (its prior is off, or it
 * looks elsewhere): that is not "too little map"; it goes to Gauss-Newton, which fails, and is
 * kept out of the map. With min_hits = 1 every cell on the map is live (n_live = n_map): case 1
 * cannot arise; case 2 cannot either while the live map covers at least 1/HDA_REG_MATURE_DIV of
 * the ground of all the FPA's samples, and then nothing is counted (the default scenarios).
 */
/* Verdicts of too_little_map. */
#define HDA_REG_MAP_ENOUGH 0
#define HDA_REG_MAP_TOO_LITTLE 1
#define HDA_REG_MAP_STALE_TEMPLATE 2 /* the map is mature under the frame, the template in use not yet */

static int too_little_map(const hda_reg_t *reg, const hda_reg_work_t *work, const hda_reg_env_t *env,
                          const hda_frame_t *fr, const hda_pose_t *pose, double scale)
{
    const hda_sensor_t *s = env->sensor;
    const hda_grid_t *g = env->map.grid;
    const hda_mat3_t R = hda_q_to_m3(pose->q);
    const uint32_t stride = 2u * env->cfg->pixel_stride, off = stride / 2u, min_hits = env->cfg->min_hits;
    const double spacing = (double)stride * scale / s->cfg.f; /* ground distance between samples at nadir, m */
    const double sample_area = spacing * spacing;
    const double live_area = (double)reg->live_cells * g->cell * g->cell;
    const uint32_t nu = (off < s->cfg.cols) ? (s->cfg.cols - off - 1u) / stride + 1u : 0u;
    const uint32_t nv = (off < s->cfg.rows) ? (s->cfg.rows - off - 1u) / stride + 1u : 0u;
    const hda_reg_tmpl_geom_t *geo = &reg->geom[reg->front];
    const float *t = work->tmpl[reg->front];
    uint32_t n_grid = 0u, n_map = 0u, n_live = 0u, n_live_map = 0u, u, v;
    if (min_hits <= 1u && (double)HDA_REG_MATURE_DIV * live_area >= (double)nu * (double)nv * sample_area) {
        return HDA_REG_MAP_ENOUGH;
    }
    for (v = off; v < s->cfg.rows; v += stride) {
        for (u = off; u < s->cfg.cols; u += stride) {
            const uint32_t k = v * s->cfg.cols + u;
            hda_vec3_t ap;
            uint32_t i, j;
            size_t c;
            if (!work->valid[k]) {
                continue;
            }
            ap = ray_point(&R, s->ray[k], (double)fr->range[k]);
            if (!hda_grid_cell_of(g, pose->t.x + ap.x, pose->t.y + ap.y, &i, &j)) {
                continue;
            }
            n_grid++;
            c = (size_t)i * g->cols + j;
            if (env->map.hits[c] >= 1u && env->map.w[c] > 0.0f) {
                const uint32_t I = i / geo->block, J = j / geo->block;
                n_map++;
                /* live: in the map, and in the template in use (which may be some frames older) */
                if (env->map.hits[c] >= min_hits) {
                    n_live_map++;
                    if (I < geo->rows[0] && J < geo->cols[0] && isfinite(t[(size_t)I * geo->cols[0] + J])) {
                        n_live++;
                    }
                }
            }
        }
    }
    if (n_map >= HDA_REG_MIN_SAMPLES) {
        if (n_live >= HDA_REG_MIN_SAMPLES && HDA_REG_MATURE_DIV * n_live >= n_map) {
            return HDA_REG_MAP_ENOUGH;
        }
        return (n_live_map >= HDA_REG_MIN_SAMPLES && HDA_REG_MATURE_DIV * n_live_map >= n_map)
                   ? HDA_REG_MAP_STALE_TEMPLATE
                   : HDA_REG_MAP_TOO_LITTLE;
    }
    return ((double)HDA_REG_MATURE_DIV * live_area < (double)n_grid * sample_area) ? HDA_REG_MAP_TOO_LITTLE
                                                                                   : HDA_REG_MAP_ENOUGH;
}

/* ------------------------------------------------------------------ Gauss-Newton */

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
    return hda_solve6_spd(A, rhs, delta, HDA_REG_RCOND_MIN, NULL);
}

/* ------------------------------------------------------------------ Gauss-Newton in steps
 *
 * Coarse to fine from the prediction. Each step sums the normal equations of the level's samples at
 * the current pose in HDA_REG_BLOCKS interleaved blocks (hda_reg_gn_work: any part may take any block), then
 * adds the blocks in block order and takes the step (hda_reg_gn_step). A level ends when the step is
 * within the tolerances (tol_rot_rad, tol_trans_m: converged), after max_iter steps, or, on a coarse
 * level, once its steps stop shrinking (a cycle of steps as the sample set changes across the map's
 * edge: it has given what it can). gn.result: 1 when the finest level converged, 0 when it did not,
 * -1 on failure (too few samples at the finest level, singular system); gn.ne then holds the finest
 * level's last normal equations, at the pose before the last step, which, on convergence, moved it
 * by less than the tolerances.
 */

static void gn_start_level(hda_reg_gn_t *gn, uint32_t level)
{
    gn->level = level;
    gn->iter = 0u;
    gn->converged = 0;
    gn->last_step = HUGE_VAL;
}

void hda_reg_gn_work(const hda_reg_t *reg, hda_reg_gn_t *gn, const hda_reg_work_t *work, const hda_reg_env_t *env,
                     const hda_frame_t *frame, uint32_t part, uint32_t nparts)
{
    const uint32_t l = gn->level;
    const double huber = env->cfg->huber_k_m * (double)(1u << l);
    uint32_t b;
    /* block b: samples b, b + HDA_REG_BLOCKS, ...: every block spreads over the whole FPA, so that the
     * parts' shares cost alike */
    for (b = part; b < (uint32_t)HDA_REG_BLOCKS; b += nparts) {
        accumulate(reg, work, env, frame, &gn->cur, l, gn->scale, huber, b, (uint32_t)HDA_REG_BLOCKS, &gn->block[b]);
    }
}

/* The level ends: the next finer one starts (1), or the iterations are over (0). */
static int gn_end_level(hda_reg_gn_t *gn)
{
    if (gn->level == 0u) {
        gn->result = gn->converged;
        gn->active = 0u;
        return 0;
    }
    gn_start_level(gn, gn->level - 1u);
    return 1;
}

int hda_reg_gn_step(hda_reg_gn_t *gn, const hda_reg_env_t *env)
{
    const hda_reg_cfg_t *c = env->cfg;
    normal_eq_t *ne = &gn->ne;
    double delta[6], step;
    hda_vec3_t dw, dv;
    uint32_t b, a;
    memset(ne, 0, sizeof *ne);
    for (b = 0; b < (uint32_t)HDA_REG_BLOCKS; b++) {
        const normal_eq_t *nb = &gn->block[b];
        for (a = 0; a < 36u; a++) {
            ne->H[a] += nb->H[a];
        }
        for (a = 0; a < 6u; a++) {
            ne->b[a] += nb->b[a];
        }
        ne->rss += nb->rss;
        ne->n += nb->n;
        ne->inliers += nb->inliers;
    }
    gn->total++;
    if (ne->n < HDA_REG_MIN_SAMPLES) {
        if (gn->level == 0u) {
            gn->result = -1;
            gn->active = 0u;
            return 0;
        }
        return gn_end_level(gn);
    }
    if (solve_step(ne, gn->pinfo, gn->dev, delta) != HDA_OK) {
        gn->result = -1;
        gn->active = 0u;
        return 0;
    }
    for (a = 0; a < 6u; a++) {
        gn->dev[a] += delta[a];
    }
    dw = hda_v3(delta[0] / gn->scale, delta[1] / gn->scale, delta[2] / gn->scale);
    dv = hda_v3(delta[3], delta[4], delta[5]);
    gn->cur = hda_pose_apply_twist(&gn->cur, dw, dv);
    if (hda_v3_norm(dw) < c->tol_rot_rad && hda_v3_norm(dv) < c->tol_trans_m) {
        gn->converged = 1;
        return gn_end_level(gn);
    }
    step = sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2] + delta[3] * delta[3] +
                delta[4] * delta[4] + delta[5] * delta[5]);
    if (gn->level > 0u && !(step < gn->last_step)) {
        return gn_end_level(gn);
    }
    gn->last_step = step;
    if (++gn->iter >= c->max_iter) {
        return gn_end_level(gn);
    }
    return 1;
}

/* ------------------------------------------------------------------ covariance */

/*
 * Statistics of the finest level's last normal equations ne (gauss_newton: within the
 * tolerances of the final pose; a pass of their own at the final pose cost a fifth of the
 * registration and changed the covariance in the fourth digit) and the covariance
 * sigma^2 (H + sigma^2 P_s)^-1 in scaled units, P_s the prediction information per unit
 * residual variance, then unscaled (rotation rows and columns / scale). HDA_OK or an error on too
 * few samples or a singular system.
 */
static int covariance(const hda_reg_cfg_t *c, const normal_eq_t *ne_in, const double pinfo[36], double scale,
                      hda_frame_result_t *res)
{
    const double s2n = c->noise_sigma_m * c->noise_sigma_m;
    const normal_eq_t ne = *ne_in;
    double A[36], Ainv[36], dof, sigma2;
    uint32_t nd = 0u;
    int a, b;
    if (ne.n < HDA_REG_MIN_SAMPLES || count_degenerate(&ne, c->degeneracy_ratio, &nd) != HDA_OK) {
        return HDA_ERR_SINGULAR;
    }
    dof = (double)ne.n > 6.0 ? (double)ne.n - 6.0 : 1.0;
    sigma2 = ne.rss / dof;
    if (!(sigma2 > s2n)) {
        sigma2 = s2n; /* never claim better than the sensor noise */
    }
    for (a = 0; a < 36; a++) {
        A[a] = ne.H[a] + pinfo[a] * sigma2 / s2n;
    }
    if (spd_inverse6(A, Ainv) != HDA_OK) {
        return HDA_ERR_SINGULAR;
    }
    for (a = 0; a < 6; a++) {
        for (b = 0; b < 6; b++) {
            double v = sigma2 * Ainv[a * 6 + b];
            if (a < 3) {
                v /= scale;
            }
            if (b < 3) {
                v /= scale;
            }
            res->cov[a * 6 + b] = v;
        }
    }
    res->residual_rms_m = sqrt(ne.rss / (double)ne.n);
    res->inlier_frac = (double)ne.inliers / (double)ne.n;
    res->degenerate_dirs = nd;
    return HDA_OK;
}

/* ------------------------------------------------------------------ the frame */

/* The pyramid levels a frame's Gauss-Newton runs on: the template's, or the finest alone (env->finest_only). */
static uint32_t gn_levels(const hda_reg_t *reg, const hda_reg_env_t *env)
{
    return (env->finest_only != 0u) ? 1u : reg->geom[reg->front].levels;
}

static void report_not_converged(const hda_frame_t *frame, hda_pose_t *pose, hda_frame_result_t *res)
{
    res->reg_status = HDA_REG_NOT_CONVERGED;
    res->pose = frame->prior;
    *pose = frame->prior;
}

int hda_reg_begin(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, const hda_frame_t *frame,
                  hda_pose_t *pose, hda_frame_result_t *res)
{
    const hda_reg_cfg_t *c;
    hda_pose_t cur;
    double scale, pinfo[36];
    int verdict;

    if (reg == NULL || work == NULL || env == NULL || env->cfg == NULL || env->sensor == NULL ||
        env->map.grid == NULL || env->map.w == NULL || env->map.wz == NULL || env->map.hits == NULL ||
        frame == NULL || frame->range == NULL || pose == NULL || res == NULL) {
        return HDA_ERR_NULL;
    }
    reg->gn.active = 0u;
    c = env->cfg;
    *pose = frame->prior;
    res->pose = frame->prior;
    res->reg_status = HDA_REG_PRIOR_USED;
    memset(res->cov, 0, sizeof res->cov);
    if (!c->enable) {
        return HDA_OK;
    }
    scale = mean_range(frame, env->sensor);
    reg->footprint_m = scale / env->sensor->cfg.f;
    if (env->frames < c->anchor_frames) {
        set_anchor(reg, frame->time_s);
        return HDA_OK;
    }
    if (!reg->have_last) {
        /* registration switched on over a map built on priors: the last frame is the anchor */
        set_anchor(reg, env->last_time_s);
    }
    if (!reg->ready) {
        /* the first template of the map (its block pass normally done after the anchor frame):
         * complete it now, bounded by one refresh cycle */
        if (reg->geom[1u - reg->front].block == 0u) {
            start_cycle(reg, env); /* no frame refreshed it yet: registration switched on mid-map */
        }
        (void)refresh(reg, work, env, UINT32_MAX);
    }

    /* prediction */
    cur = hda_pose_apply_twist(&frame->prior, reg->last_dw, reg->last_dt);
    select_samples(work, env->sensor, c, frame, gn_levels(reg, env));
    verdict = reg->ready ? too_little_map(reg, work, env, frame, &cur, scale) : HDA_REG_MAP_TOO_LITTLE;
    if (verdict == HDA_REG_MAP_STALE_TEMPLATE) {
        /* the map under the frame has become mature, the template in use predates that (a map that
         * starts thin, min_hits > 1): a full refresh now, bounded by one refresh cycle */
        start_cycle(reg, env);
        (void)refresh(reg, work, env, UINT32_MAX);
        select_samples(work, env->sensor, c, frame, gn_levels(reg, env));
        verdict = too_little_map(reg, work, env, frame, &cur, scale);
    }
    if (verdict != HDA_REG_MAP_ENOUGH) {
        /* Too little map to register against: like the anchor, the frame is back-projected
         * unregistered, on the prediction (the prior when nothing has been registered yet), so
         * that the map grows; without it such a map never would (every later frame would fail
         * too). The prediction itself is left as it is: this frame adds nothing to it. The
         * template refresh in progress takes this frame in from the rows it has not read yet. */
        res->pose = cur;
        *pose = cur;
        res->correction_m = hda_v3_norm(hda_v3_sub(cur.t, frame->prior.t));
        res->correction_rad = hda_q_angle_between(frame->prior.q, cur.q);
        prediction_cov(reg, c, frame->time_s, 1.0, 0.0, res->cov);
        return HDA_OK;
    }
    if (prediction_info(reg, c, frame->time_s, scale, pinfo) != HDA_OK) {
        report_not_converged(frame, pose, res);
        return HDA_OK;
    }

    /* Gauss-Newton: the steps follow (hda_reg_gn_work, hda_reg_gn_step), then hda_reg_end */
    {
        hda_reg_gn_t *gn = &reg->gn;
        memset(&gn->ne, 0, sizeof gn->ne);
        memset(gn->dev, 0, sizeof gn->dev);
        memcpy(gn->pinfo, pinfo, sizeof gn->pinfo);
        gn->scale = scale;
        gn->cur = cur;
        gn->total = 0u;
        gn->result = 0;
        gn_start_level(gn, gn_levels(reg, env) - 1u);
        gn->active = 1u;
    }
    return HDA_OK;
}

int hda_reg_end(hda_reg_t *reg, const hda_reg_env_t *env, const hda_frame_t *frame, hda_pose_t *pose,
                hda_frame_result_t *res)
{
    const hda_reg_cfg_t *c = env->cfg;
    const hda_reg_gn_t *gn = &reg->gn;
    const hda_pose_t cur = gn->cur;
    res->iterations = gn->total;

    /* covariance and acceptance */
    if (gn->result < 0 || covariance(c, &gn->ne, gn->pinfo, gn->scale, res) != HDA_OK) {
        report_not_converged(frame, pose, res);
        return HDA_OK;
    }
    res->correction_m = hda_v3_norm(hda_v3_sub(cur.t, frame->prior.t));
    res->correction_rad = hda_q_angle_between(frame->prior.q, cur.q);
    if (res->correction_m > c->max_correction_m || res->correction_rad > c->max_correction_rad ||
        res->inlier_frac < c->min_inlier_frac || gn->result == 0) {
        report_not_converged(frame, pose, res);
        return HDA_OK;
    }
    res->reg_status = (res->degenerate_dirs > 0u) ? HDA_REG_DEGENERATE : HDA_REG_CONVERGED;
    res->pose = cur;
    *pose = cur;
    /* remember the correction to predict the next frame */
    reg->last_dt = hda_v3_sub(cur.t, frame->prior.t);
    reg->last_dw = hda_q_to_rotvec(hda_q_mul(cur.q, hda_q_conj(frame->prior.q)));
    memcpy(reg->last_cov, res->cov, sizeof reg->last_cov);
    reg->last_time_s = frame->time_s;
    reg->have_last = 1u;
    return HDA_OK;
}

int hda_reg_register(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, const hda_frame_t *frame,
                     hda_pose_t *pose, hda_frame_result_t *res)
{
    uint32_t guard;
    int st = hda_reg_begin(reg, work, env, frame, pose, res);
    if (st != HDA_OK || reg->gn.active == 0u) {
        return st;
    }
    /* at most max_iter steps on each level */
    for (guard = 0u; guard < (uint32_t)HDA_REG_MAX_ITER * (uint32_t)HDA_REG_MAX_LEVELS; guard++) {
        hda_reg_gn_work(reg, &reg->gn, work, env, frame, 0u, 1u);
        if (!hda_reg_gn_step(&reg->gn, env)) {
            break;
        }
    }
    if (reg->gn.active != 0u) {
        reg->gn.active = 0u; /* not reached: every level ends within max_iter steps */
        reg->gn.result = 0;
    }
    return hda_reg_end(reg, env, frame, pose, res);
}
