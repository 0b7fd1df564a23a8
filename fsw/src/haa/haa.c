/* HAA step 1 and orchestration: parameters (defaults, validation), the aim
 * point from the vehicle state, and the five steps in order. */
#include <math.h>
#include <string.h>

#include "haa/haa_internal.h"

#if HDA_CLASS_ROCK != 0x01u || HDA_CLASS_HOLE != 0x02u || HDA_CLASS_SLOPE != 0x04u || HDA_CLASS_LOWCONF != 0x08u || \
    HDA_CLASS_OUTSIDE != 0x10u
#error "haa.c counts the class bits 0..4"
#endif

#define HAA_PI 3.14159265358979323846
/** Largest accepted score weight. */
#define HAA_MAX_WEIGHT 1.0e6
/** Largest accepted |vehicle position| component, m. */
#define HAA_MAX_POS 1.0e7
/** Tolerance on |q| - 1 of the vehicle attitude. */
#define HAA_QUAT_TOL 1.0e-6

void hda_haa_params_default(hda_haa_params_t *p)
{
    if (p == NULL) {
        return;
    }
    memset(p, 0, sizeof *p);
    p->radius_m = 1.5;
    p->h_tol_m = 0.30;
    p->slope_tol_rad = 10.0 * HAA_PI / 180.0;
    p->c_req = 1u;
    p->step = 1u;
    p->margin_m = 0.0;
    p->vehicle_pos = hda_v3(0.0, 0.0, 500.0);
    p->vehicle_att.w = 0.0; /* 180 deg about x: boresight (+z of S) straight down */
    p->vehicle_att.x = 1.0;
    p->vehicle_att.y = 0.0;
    p->vehicle_att.z = 0.0;
    p->divert_max_m = 30.0;
    p->w_rough = 1.0;
    p->w_slope = 1.0;
    p->w_margin = 1.0;
    p->w_divert = 1.0;
    p->n_sites = (HDA_MAX_SITES < 5) ? (uint32_t)HDA_MAX_SITES : 5u;
    p->h_tol_psf = 0u;
    p->clear_m = HDA_HAA_CLEAR_DEFAULT_M;
}

static int weight_ok(double x)
{
    return isfinite(x) && x >= 0.0 && x <= HAA_MAX_WEIGHT;
}

/* Aim point: the ray pos + t R(q) e_z, t >= 0, meets z = 0. */
static int aim_point(const hda_haa_params_t *p, double *ax, double *ay)
{
    hda_vec3_t pos = p->vehicle_pos, d;
    double t;
    if (!hda_v3_is_finite(pos) || fabs(pos.x) > HAA_MAX_POS || fabs(pos.y) > HAA_MAX_POS ||
        fabs(pos.z) > HAA_MAX_POS || pos.z < 0.0) {
        return HDA_ERR_HAA_STATE;
    }
    if (!hda_q_is_unit(p->vehicle_att, HAA_QUAT_TOL)) {
        return HDA_ERR_HAA_STATE;
    }
    d = hda_q_rotate(hda_q_normalize(p->vehicle_att), hda_v3(0.0, 0.0, 1.0));
    if (!(d.z < 0.0)) {
        return HDA_ERR_HAA_STATE;
    }
    t = pos.z / -d.z;
    *ax = pos.x + t * d.x;
    *ay = pos.y + t * d.y;
    if (!isfinite(*ax) || !isfinite(*ay)) {
        return HDA_ERR_HAA_STATE;
    }
    return HDA_OK;
}

static int grid_check(const hda_grid_t *g)
{
    if (g->rows < 1u || g->cols < 1u || g->rows > (uint32_t)HDA_DEM_MAX_ROWS || g->cols > (uint32_t)HDA_DEM_MAX_COLS) {
        return HDA_ERR_GRID_SIZE;
    }
    if (!isfinite(g->cell) || !(g->cell > 0.0)) {
        return HDA_ERR_CELL_SIZE;
    }
    if (!isfinite(g->x0) || !isfinite(g->y0)) {
        return HDA_ERR_GRID_ORIGIN;
    }
    return HDA_OK;
}

int hda_haa_check_params(const hda_haa_params_t *p, const hda_grid_t *g)
{
    uint32_t m = 0u, big;
    double ax, ay;
    int st;
    if (p == NULL || g == NULL) {
        return HDA_ERR_NULL;
    }
    st = grid_check(g);
    if (st != HDA_OK) {
        return st;
    }
    big = (g->rows > g->cols) ? g->rows : g->cols;
    /* radius and margin */
    st = haa_shape(p->radius_m, g->cell, NULL, &m, NULL);
    if (st != HDA_OK) {
        return st;
    }
    if (2u * m + 1u > g->rows || 2u * m + 1u > g->cols) {
        return HDA_ERR_HAA_RADIUS;
    }
    if (!isfinite(p->margin_m) || p->margin_m < 0.0 || p->radius_m + p->margin_m > (double)big * g->cell) {
        return HDA_ERR_HAA_RADIUS;
    }
    /* tolerances */
    if (!isfinite(p->h_tol_m) || !(p->h_tol_m > 0.0) || !isfinite(p->slope_tol_rad) || !(p->slope_tol_rad > 0.0) ||
        !(p->slope_tol_rad < 0.5 * HAA_PI)) {
        return HDA_ERR_HAA_TOL;
    }
    if (p->c_req > (uint32_t)UINT16_MAX) {
        return HDA_ERR_HAA_CONF;
    }
    if (p->step < 1u || p->step > big) {
        return HDA_ERR_HAA_STEP;
    }
    st = aim_point(p, &ax, &ay);
    if (st != HDA_OK) {
        return st;
    }
    if (!isfinite(p->divert_max_m) || !(p->divert_max_m > 0.0)) {
        return HDA_ERR_HAA_DIVERT;
    }
    if (!weight_ok(p->w_rough) || !weight_ok(p->w_slope) || !weight_ok(p->w_margin) || !weight_ok(p->w_divert) ||
        !(p->w_rough + p->w_slope + p->w_margin + p->w_divert > 0.0)) {
        return HDA_ERR_HAA_WEIGHTS;
    }
    if (p->h_tol_psf > HDA_HAA_OP_REQUIREMENT) {
        return HDA_ERR_HAA_TOL;
    }
    if (p->n_sites < 1u || p->n_sites > (uint32_t)HDA_MAX_SITES) {
        return HDA_ERR_HAA_SITES;
    }
    if (!isfinite(p->clear_m) || p->clear_m < 0.0 || p->clear_m > (double)HDA_HAA_MAX_RADIUS_CELLS * g->cell) {
        return HDA_ERR_HAA_CLEAR;
    }
    return HDA_OK;
}

int hda_haa_run(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
                const hda_haa_params_t *p, uint8_t *class_map, uint8_t *safe_map, hda_haa_result_t *res)
{
    return haa_run(w, g, dem, hits, p, class_map, safe_map, res, 0u);
}

int haa_run(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits, const hda_haa_params_t *p,
            uint8_t *class_map, uint8_t *safe_map, hda_haa_result_t *res, uint32_t mode)
{
    uint32_t k;
    size_t n, idx;
    double ax = 0.0, ay = 0.0, sxx = 0.0, syy = 0.0;
    int st;
    if (w == NULL || g == NULL || dem == NULL || p == NULL || class_map == NULL || safe_map == NULL || res == NULL) {
        return HDA_ERR_NULL;
    }
    st = hda_haa_check_params(p, g);
    if (st != HDA_OK) {
        return st;
    }
    (void)aim_point(p, &ax, &ay); /* checked above */
    w->mode = (mode != 0u) ? 1u : 0u;
    memset(res, 0, sizeof *res);
    res->h_tol_used_m = p->h_tol_m;
    res->margin_used_m = p->margin_m;
    res->slope_tol_used_rad = p->slope_tol_rad;
    res->aim_x = ax;
    res->aim_y = ay;
    /* step 1: footprint shape */
    (void)haa_shape(p->radius_m, g->cell, w->half, &w->m, &w->n_fp); /* checked above */
    w->t2_fp = haa_t2(p->radius_m, g->cell);
    w->t2_haz = (p->margin_m > 0.0) ? haa_t2(p->radius_m + p->margin_m, g->cell) : w->t2_fp;
    for (k = 0u; k <= 2u * w->m; k++) {
        int32_t hw = w->half[k];
        double di = (double)k - (double)w->m;
        double n_row = (double)(2 * hw + 1);
        /* sum of dj^2 over -hw..hw = hw (hw + 1) (2 hw + 1) / 3 */
        sxx += (double)hw * (double)(hw + 1) * n_row / 3.0;
        syy += di * di * n_row;
    }
    w->sxx_full = sxx;
    w->syy_full = syy;
    /* steps 2-3 */
    st = haa_planes(w, g, dem, hits, p, ax, ay, class_map);
    if (st != HDA_OK) {
        return st;
    }
    /* step 4 */
    res->n_safe = haa_cover(w, g, p, class_map, safe_map);
    /* step 5 */
    haa_rank(w, g, dem, hits, p, safe_map, ax, ay, res);
    /* counts of the class bits: per bit a byte counter in each of 16 lanes
     * (flushed before it can overflow) where the vector extension exists */
    n = (size_t)g->rows * g->cols;
    {
        uint32_t cnt[5] = {0u, 0u, 0u, 0u, 0u}, b;
        idx = 0u;
#if HAA_VECTOR_EXT
        {
            typedef uint8_t haa_b16 __attribute__((vector_size(16)));
            typedef uint8_t haa_b16u __attribute__((vector_size(16), aligned(1)));
            const haa_b16 one = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
            while (idx + 16u <= n) {
                haa_b16 a[5] = {{0}, {0}, {0}, {0}, {0}};
                uint32_t t;
                for (t = 0u; t < 255u && idx + 16u <= n; t++, idx += 16u) {
                    haa_b16 v = *(const haa_b16u *)(const void *)(class_map + idx);
                    a[0] += v & one;
                    a[1] += (v >> 1) & one;
                    a[2] += (v >> 2) & one;
                    a[3] += (v >> 3) & one;
                    a[4] += (v >> 4) & one;
                }
                for (b = 0u; b < 5u; b++) {
                    for (t = 0u; t < 16u; t++) {
                        cnt[b] += a[b][t];
                    }
                }
            }
        }
#endif
        for (; idx < n; idx++) {
            for (b = 0u; b < 5u; b++) {
                cnt[b] += ((uint32_t)class_map[idx] >> b) & 1u;
            }
        }
        res->n_rock = cnt[0];    /* HDA_CLASS_ROCK 0x01 */
        res->n_hole = cnt[1];    /* HDA_CLASS_HOLE 0x02 */
        res->n_slope = cnt[2];   /* HDA_CLASS_SLOPE 0x04 */
        res->n_lowconf = cnt[3]; /* HDA_CLASS_LOWCONF 0x08 */
        res->n_outside = cnt[4]; /* HDA_CLASS_OUTSIDE 0x10 */
    }
    /* lattice nodes: ceil((rows - 2m) / step) x ceil((cols - 2m) / step) */
    res->n_evaluated = ((g->rows - 2u * w->m + p->step - 1u) / p->step) * ((g->cols - 2u * w->m + p->step - 1u) / p->step);
    return HDA_OK;
}

size_t hda_haa_work_size(void)
{
    return sizeof(hda_haa_work_t);
}

size_t hda_haa_struct_size(uint32_t which)
{
    switch (which) {
    case 0u:
        return sizeof(hda_grid_t);
    case 1u:
        return sizeof(hda_haa_params_t);
    case 2u:
        return sizeof(hda_haa_site_t);
    case 3u:
        return sizeof(hda_haa_result_t);
    default:
        return 0u;
    }
}
