/* HAA step 5: candidate landing sites.
 *
 * Candidates: safe lattice nodes within divert_max of the aim point.
 * score = w_rough rough / h_tol + w_slope slope / slope_tol
 *       + w_margin (1 - margin / 8) + w_divert divert / divert_max   (lower is better)
 * margin = safe nodes among the 8 lattice neighbours (step apart).
 * Selection is greedy in (score, row, col) order: a candidate is taken when it
 * lies at least 2 r from every site already taken, i.e. (di^2 + dj^2) s^2 >=
 * 4 r^2 - 1e-9, and no node the safe map marks HDA_SAFE_NO lies closer than
 * clear_m to it ((di^2 + dj^2) s^2 < clear_m^2 - 1e-9); the clearance is
 * searched, in a window of radius clear_m, only for the candidate a pick is
 * about to score exactly, and a candidate without it is excluded for good.
 *
 * Scores are computed exactly (haa_node_exact: the plane and residuals summed
 * directly) only where needed. Every candidate first gets a lower bound of its
 * score: the same expression (monotone in each term) with the lower bounds of
 * roughness and slope from planes.c. A pick takes the candidate of least bound,
 * computes its exact score, and repeats until the best exact score found is
 * below every remaining bound; the exact score, rounded down, then serves as
 * the node's bound in later picks. Kept per lattice row: the least remaining
 * bound; after a pick only the rows within 2 r are rescanned. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "haa/haa_internal.h"

#define HAA_BOUND_MASK (HAA_F_CAND | HAA_F_EXCL | HAA_F_EVAL)

/* Candidates of a lattice row are kept in blocks of HDA_HAA_RBLK columns, each with its least bound
 * (rb_best, rb_j); the row's least bound (row_best, row_best_j) is the least of its blocks, and the
 * rows are the leaves of a tournament tree (row_tree: leaf rows + i, node k the better of 2k and
 * 2k + 1, the root 1), so that a change of one node costs a block, the row's blocks and a path of the
 * tree instead of the row and every row. Ties go to the lower column, then the lower row. */
#if (HDA_DEM_MAX_COLS) > 32767
#error "rb_j holds columns in int16_t"
#endif

static int32_t lower_row(int32_t a, int32_t b)
{
    return (a < b) ? a : b;
}

/* The better of rows a and b: a candidate, the lesser least bound, then the lower row; -1: neither has one. */
static int32_t row_better(const hda_haa_work_t *w, int32_t a, int32_t b)
{
    int ca = (a >= 0 && w->row_best_j[a] >= 0), cb = (b >= 0 && w->row_best_j[b] >= 0);
    if (!ca) {
        return cb ? b : -1;
    }
    if (!cb) {
        return a;
    }
    if (w->row_best[a] != w->row_best[b]) {
        return (w->row_best[b] < w->row_best[a]) ? b : a;
    }
    return lower_row(a, b);
}

/* The tree path of row i after its least bound changed. */
static void tree_update(hda_haa_work_t *w, uint32_t rows, uint32_t i)
{
    uint32_t k;
    for (k = (rows + i) >> 1; k > 0u; k >>= 1) {
        w->row_tree[k] = row_better(w, w->row_tree[2u * k], w->row_tree[2u * k + 1u]);
    }
}

/* The tree of all rows (their row_best, row_best_j set). */
static void tree_build(hda_haa_work_t *w, uint32_t rows)
{
    uint32_t k;
    for (k = 0u; k < rows; k++) {
        w->row_tree[rows + k] = (int32_t)k;
    }
    for (k = rows - 1u; k > 0u; k--) {
        w->row_tree[k] = row_better(w, w->row_tree[2u * k], w->row_tree[2u * k + 1u]);
    }
}

/* The row holding the least bound left (-1: none). */
static int32_t tree_best(const hda_haa_work_t *w, uint32_t rows)
{
    int32_t r = (rows > 1u) ? w->row_tree[1] : 0;
    return (r >= 0 && w->row_best_j[r] >= 0) ? r : -1;
}

/* Block b of lattice row i from the flags and bounds. */
static void block_rescan(hda_haa_work_t *w, uint32_t i, uint32_t b, uint32_t cols, uint32_t m, uint32_t step)
{
    const uint8_t *fl = w->flag + (size_t)i * cols;
    const float *sc = w->lb_rough + (size_t)i * cols;
    uint32_t j0 = b * (uint32_t)HDA_HAA_RBLK, j1 = j0 + (uint32_t)HDA_HAA_RBLK - 1u, j;
    float best = 0.0f;
    int32_t bj = -1;
    j0 = (j0 > m) ? m + ((j0 - m + step - 1u) / step) * step : m; /* first lattice column >= j0 */
    j1 = (j1 + m + 1u > cols) ? cols - 1u - m : j1;
    for (j = j0; j <= j1; j += step) {
        if ((fl[j] & HAA_BOUND_MASK) == HAA_F_CAND && (bj < 0 || sc[j] < best)) {
            best = sc[j];
            bj = (int32_t)j;
        }
    }
    w->rb_best[i][b] = best;
    w->rb_j[i][b] = (int16_t)bj;
}

/* Row i's least bound from its blocks, and its tree path. */
static void row_from_blocks(hda_haa_work_t *w, uint32_t i, uint32_t rows, uint32_t cols)
{
    uint32_t nb = (cols + (uint32_t)HDA_HAA_RBLK - 1u) / (uint32_t)HDA_HAA_RBLK, b;
    float best = 0.0f;
    int32_t bj = -1;
    for (b = 0u; b < nb; b++) {
        if (w->rb_j[i][b] >= 0 && (bj < 0 || w->rb_best[i][b] < best)) {
            best = w->rb_best[i][b];
            bj = (int32_t)w->rb_j[i][b];
        }
    }
    w->row_best[i] = (double)best;
    w->row_best_j[i] = bj;
    tree_update(w, rows, i);
}

/* Lattice row i after the flags or bounds of its columns j0..j1 changed. */
static void row_rescan(hda_haa_work_t *w, uint32_t i, uint32_t j0, uint32_t j1, uint32_t rows, uint32_t cols,
                       uint32_t m, uint32_t step)
{
    uint32_t b;
    j1 = (j1 < cols) ? j1 : cols - 1u;
    for (b = j0 / (uint32_t)HDA_HAA_RBLK; b <= j1 / (uint32_t)HDA_HAA_RBLK; b++) {
        block_rescan(w, i, b, cols, m, step);
    }
    row_from_blocks(w, i, rows, cols);
}

static double site_confidence(const hda_haa_work_t *w, const hda_grid_t *g, const uint16_t *hits, uint32_t i,
                              uint32_t j)
{
    uint32_t m = w->m, k, cols = g->cols;
    double s = 0.0;
    int32_t dj;
    if (hits == NULL) {
        return HAA_FULL_CONF;
    }
    for (k = 0u; k <= 2u * m; k++) {
        uint32_t r = i - m + k;
        int32_t hw = w->half[k];
        for (dj = -hw; dj <= hw; dj++) {
            s += (double)hits[(size_t)r * cols + (uint32_t)((int32_t)j + dj)];
        }
    }
    return s / (double)w->n_fp;
}

/* Safe nodes among the 8 lattice neighbours of (i, j). */
static inline uint32_t margin_of(const hda_grid_t *g, const uint8_t *safe_map, uint32_t i, uint32_t j, uint32_t step)
{
    uint32_t rows = g->rows, cols = g->cols, mg = 0u;
    size_t idx = (size_t)i * cols + j;
    int32_t a, b;
    if (i >= step && j >= step && i + step < rows && j + step < cols) { /* all 8 neighbours on the grid */
        const uint8_t *su = safe_map + (idx - (size_t)step * cols), *sd = safe_map + (idx + (size_t)step * cols);
        const uint8_t *sm = safe_map + idx;
        return (uint32_t)(su[-(ptrdiff_t)step] == HDA_SAFE_YES) + (uint32_t)(su[0] == HDA_SAFE_YES) +
               (uint32_t)(su[step] == HDA_SAFE_YES) + (uint32_t)(sm[-(ptrdiff_t)step] == HDA_SAFE_YES) +
               (uint32_t)(sm[step] == HDA_SAFE_YES) + (uint32_t)(sd[-(ptrdiff_t)step] == HDA_SAFE_YES) +
               (uint32_t)(sd[0] == HDA_SAFE_YES) + (uint32_t)(sd[step] == HDA_SAFE_YES);
    }
    for (a = -1; a <= 1; a++) {
        for (b = -1; b <= 1; b++) {
            int64_t ni = (int64_t)i + (int64_t)a * (int64_t)step;
            int64_t nj = (int64_t)j + (int64_t)b * (int64_t)step;
            if ((a != 0 || b != 0) && ni >= 0 && nj >= 0 && ni < (int64_t)rows && nj < (int64_t)cols &&
                safe_map[(size_t)ni * cols + (size_t)nj] == HDA_SAFE_YES) {
                mg++;
            }
        }
    }
    return mg;
}

/* floor(sqrt(t)), t < 2^32. */
static uint32_t isqrt_u32(uint32_t t)
{
    uint32_t r = (uint32_t)sqrt((double)t), it;
    for (it = 0u; it < 2u; it++) { /* fix the rounding of sqrt */
        if ((uint64_t)r * r > (uint64_t)t) {
            r--;
        } else if ((uint64_t)(r + 1u) * (r + 1u) <= (uint64_t)t) {
            r++;
        } else {
            break;
        }
    }
    return r;
}

/* Clearance window search (docs/algorithms.md, HAA step 5): the least di^2 + dj^2 (cells^2) from
 * node (i, j) to a node that the safe map marks HDA_SAFE_NO, over the disk di^2 + dj^2 <= t2 clipped
 * to the grid; UINT32_MAX when there is none. Rows are visited outward from di = 0 and a row is
 * skipped once di^2 alone reaches the least found. The search returns at once when a node with
 * (di^2 + dj^2) cell^2 < stop_m2 is found (stop_m2 <= 0: never). At most (2 sqrt(t2) + 1)^2 reads. */
static uint32_t unsafe_d2(const hda_grid_t *g, const uint8_t *safe_map, uint32_t i, uint32_t j, uint32_t t2,
                          double stop_m2)
{
    uint32_t rows = g->rows, cols = g->cols, rc = isqrt_u32(t2), best = UINT32_MAX, k;
    double c2 = g->cell * g->cell;
    for (k = 0u; k <= 2u * rc; k++) {
        uint32_t a = (k + 1u) / 2u, a2 = a * a, hw, j0, j1, jj; /* di = 0, -1, +1, -2, +2, ... */
        int64_t r = ((k & 1u) != 0u) ? (int64_t)i - (int64_t)a : (int64_t)i + (int64_t)a;
        const uint8_t *row;
        if (r < 0 || r >= (int64_t)rows || a2 >= best) {
            continue;
        }
        hw = isqrt_u32(t2 - a2);
        j0 = (j > hw) ? j - hw : 0u;
        j1 = (j + hw < cols) ? j + hw : cols - 1u;
        row = safe_map + (size_t)r * cols;
        for (jj = j0; jj <= j1; jj++) {
            if (row[jj] == HDA_SAFE_NO) {
                uint32_t dj = (jj > j) ? jj - j : j - jj, d2 = a2 + dj * dj;
                if (d2 < best) {
                    best = d2;
                    if ((double)d2 * c2 < stop_m2) {
                        return best;
                    }
                }
            }
        }
    }
    return best;
}

/* The site lacks clearance: a node the map classifies unsafe lies closer than clear_m to it. */
static int lacks_clearance(const hda_grid_t *g, const uint8_t *safe_map, uint32_t i, uint32_t j, uint32_t t2_clear,
                           double lim_m2)
{
    uint32_t d2 = unsafe_d2(g, safe_map, i, j, t2_clear, lim_m2);
    return d2 != UINT32_MAX && (double)d2 * g->cell * g->cell < lim_m2;
}

/* Distance of node (i, j) from the aim point. */
static double divert_of(const hda_grid_t *g, uint32_t i, uint32_t j, double aim_x, double aim_y)
{
    double x = g->x0 + ((double)j + 0.5) * g->cell; /* hda_grid_centre, inline */
    double y = g->y0 + ((double)i + 0.5) * g->cell;
    double dx = x - aim_x, dy = y - aim_y;
    return sqrt(dx * dx + dy * dy);
}

/* The score expression; monotone non-decreasing in rough and slope. */
static double score_of(const hda_haa_params_t *p, double rough, double slope, uint32_t mg, double divert)
{
    return p->w_rough * rough / p->h_tol_m + p->w_slope * slope / p->slope_tol_rad +
           p->w_margin * (1.0 - (double)mg / 8.0) + p->w_divert * divert / p->divert_max_m;
}

/* A lower bound of atan(x'), x' >= x >= 0, at or below libm's atan(x'):
 * x - x^3/3 + x^5/5 - x^7/7 (an alternating series' partial sum ending on a
 * negative term) for x <= 1, pi/2 - (u - u^3/3 + u^5/5) with u = 1/x above. */
static double atan_lb(double x)
{
    double v;
    if (!(x > 0.0)) {
        return 0.0;
    }
    if (x <= 1.0) {
        double x2 = x * x;
        v = x * (1.0 - x2 * (1.0 / 3.0 - x2 * (0.2 - x2 * (1.0 / 7.0))));
    } else {
        double u = 1.0 / x, u2 = u * u;
        v = 1.5707963267948966 - u * (1.0 - u2 * (1.0 / 3.0 - u2 * 0.2));
    }
    v *= 1.0 - 1.0e-14;
    return (v > 0.0) ? v : 0.0;
}

/* x rounded down to float (x >= 0). */
static float f_down_score(double x)
{
    if (!(x > 1.0e-30)) {
        return 0.0f;
    }
    return (float)(x * (1.0 - 2.384185791015625e-7)); /* 1 - 2^-22: below x after rounding */
}

/* Exact score of candidate (i, j) and its plane values. */
static double exact_score(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const hda_haa_params_t *p,
                          const uint8_t *safe_map, uint32_t i, uint32_t j, double aim_x, double aim_y, float *grad_f,
                          float *rough_f, float *zc_f)
{
    haa_node_t nd;
    haa_node_exact(w, g, dem, i, j, &nd);
    w->n_exact_rank++;
    *grad_f = (float)sqrt(nd.g2);
    *rough_f = (nd.s1 > 0.0) ? (float)sqrt(nd.ssr / nd.s1) : 0.0f;
    *zc_f = (float)nd.c[2];
    return score_of(p, (double)*rough_f, atan((double)*grad_f), margin_of(g, safe_map, i, j, p->step),
                    divert_of(g, i, j, aim_x, aim_y));
}

/* mg[j] = safe nodes among the 8 lattice neighbours of (i, j), j = c0..c1
 * (rows su, sr, sd = i - step, i, i + step of the safe map; all neighbours on
 * the grid), 16 at a time with byte vectors where the extension exists. */
static void row_margins(uint8_t *mg, const uint8_t *su, const uint8_t *sr, const uint8_t *sd, uint32_t step,
                        uint32_t c0, uint32_t c1)
{
    uint32_t j = c0;
#if HAA_VECTOR_EXT
    typedef uint8_t haa_b16 __attribute__((vector_size(16)));
    typedef uint8_t haa_b16u __attribute__((vector_size(16), aligned(1)));
#define HAA_EQ1(p) ((haa_b16)(*(const haa_b16u *)(const void *)(p) == yes)) /* 0xff where safe */
    const haa_b16 yes = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    for (; j + 15u <= c1; j += 16u) {
        haa_b16 t = HAA_EQ1(su + j - step) + HAA_EQ1(su + j) + HAA_EQ1(su + j + step) + HAA_EQ1(sr + j - step) +
                    HAA_EQ1(sr + j + step) + HAA_EQ1(sd + j - step) + HAA_EQ1(sd + j) + HAA_EQ1(sd + j + step);
        *(haa_b16u *)(void *)(mg + j) = -t; /* sum of -1 per safe neighbour */
    }
#undef HAA_EQ1
#endif
    for (; j <= c1; j++) {
        mg[j] = (uint8_t)((su[j - step] == HDA_SAFE_YES) + (su[j] == HDA_SAFE_YES) + (su[j + step] == HDA_SAFE_YES) +
                          (sr[j - step] == HDA_SAFE_YES) + (sr[j + step] == HDA_SAFE_YES) +
                          (sd[j - step] == HDA_SAFE_YES) + (sd[j] == HDA_SAFE_YES) + (sd[j + step] == HDA_SAFE_YES));
    }
}

void haa_rank(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
              const hda_haa_params_t *p, const uint8_t *safe_map, double aim_x, double aim_y, hda_haa_result_t *res)
{
    uint32_t rows = g->rows, cols = g->cols, m = w->m, step = p->step;
    uint32_t i, j, k, ncand = 0u;
    double cell = g->cell;
    double excl_lim = 4.0 * p->radius_m * p->radius_m - HAA_FP_EPS;
    uint32_t excl_r = (uint32_t)ceil(2.0 * p->radius_m / cell) + 1u;
    double inv_n = 1.0 / (double)w->n_fp, rsub = 0.5 * w->q + 1.0e-9, fdown = 1.0 - 4.76837158203125e-7;
    double qq = w->q, rb_e = w->rb_e, rb_kg = w->rb_kg, rb_eg = w->rb_eg;
    double k_r = p->w_rough / p->h_tol_m, k_s = p->w_slope / p->slope_tol_rad, k_m = p->w_margin;
    double k_m8 = p->w_margin / 8.0, k_d = p->w_divert / p->divert_max_m;
    /* clearance: a node the map classifies unsafe closer than clear_m, (di^2 + dj^2) s^2 < clear_m^2 - 1e-9,
     * disqualifies a candidate; searched over di^2 + dj^2 <= t2_clear. A site's reported clearance is
     * searched within clear_m + radius_m. */
    int clear_on = (p->clear_m > 0.0);
    double clear_lim = p->clear_m * p->clear_m - HAA_FP_EPS, clear_rep = p->clear_m + p->radius_m;
    uint32_t t2_clear = clear_on ? haa_t2(p->clear_m, cell) : 0u, t2_rep = haa_t2(clear_rep, cell);
    uint32_t nrb = (cols + (uint32_t)HDA_HAA_RBLK - 1u) / (uint32_t)HDA_HAA_RBLK;
    w->n_exact_rank = 0u;
    w->n_clear_rej = 0u;
    for (i = 0u; i < rows; i++) { /* rows off the lattice hold no candidate */
        w->row_best_j[i] = -1;
        w->row_best[i] = 0.0;
    }
    /* score lower bounds, into lb_rough, and the least bound of every lattice
     * row; only the columns of the divert circle (widened by a node; the flags
     * CAND, EXCL, EVAL are clear after planes.c) */
    for (i = m; i + m < rows; i += step) {
        double yy = g->y0 + ((double)i + 0.5) * cell - aim_y, rw = p->divert_max_m + cell, r2 = rw * rw - yy * yy;
        uint8_t *fl = w->flag + (size_t)i * cols;
        const uint8_t *sr = safe_map + (size_t)i * cols;
        float *lb = w->lb_rough + (size_t)i * cols, best = 0.0f;
        const float *lg = w->lb_grad + (size_t)i * cols;
        int32_t bj = -1;
        uint32_t mg_lo = 1u, mg_hi = 0u, b;
        w->row_eval[i] = 0u;
        for (b = 0u; b < nrb; b++) {
            w->rb_j[i][b] = -1;
        }
        if (r2 >= 0.0) {
            double half = sqrt(r2), x0 = (aim_x - half - g->x0) / cell - 1.5, x1 = (aim_x + half - g->x0) / cell + 0.5;
            uint32_t ja = (x0 <= (double)m) ? m : ((x0 >= (double)cols) ? cols : (uint32_t)x0);
            uint32_t jb = (x1 >= (double)(cols - 1u - m)) ? cols - 1u - m : ((x1 < 0.0) ? 0u : (uint32_t)x1 + 1u);
            int fast = (i >= step && i + step < rows); /* rows of all 8 neighbours on the grid */
            const uint8_t *su = sr - (size_t)step * cols, *sd = sr + (size_t)step * cols;
            jb = (jb > cols - 1u - m) ? cols - 1u - m : jb;
            ja = m + ((ja - m + step - 1u) / step) * step; /* first lattice column >= ja */
            if (fast && ja <= jb) { /* margins of the columns ja..jb with all 8 neighbours on the grid */
                uint32_t c0 = (ja > step) ? ja : step, c1 = (jb + step < cols) ? jb : cols - 1u - step;
                if (c0 <= c1) {
                    row_margins(w->row_mg, su, sr, sd, step, c0, c1);
                }
                mg_lo = c0;
                mg_hi = c1;
            }
            for (j = ja; j <= jb; j += step) {
                double divert, rb, gb;
                float v;
                uint32_t mg;
                if (sr[j] != HDA_SAFE_YES) {
                    continue;
                }
                divert = divert_of(g, i, j, aim_x, aim_y);
                if (!(divert <= p->divert_max_m)) {
                    continue;
                }
                if (fast && j >= mg_lo && j <= mg_hi) {
                    mg = w->row_mg[j];
                } else {
                    mg = margin_of(g, safe_map, i, j, step);
                }
                if ((fl[j] & HAA_F_LBF) != 0u) {
                    rb = (double)lb[j];
                    gb = (double)lg[j];
                } else { /* from the residue and S2 (planes.c, rough_lb) */
                    uint32_t u;
                    double ssr, rq, gl;
                    memcpy(&u, &lb[j], sizeof u);
                    ssr = (double)u - rb_e;
                    ssr = (ssr > 0.0) ? ssr : 0.0;
                    rq = sqrt(ssr * inv_n) * qq - rsub;
                    gl = sqrt((double)lg[j] * (1.0 - 2.384185791015625e-7)) * rb_kg - rb_eg;
                    rb = ((rq > 0.0) ? rq : 0.0) * fdown;
                    gb = ((gl > 0.0) ? gl : 0.0) * fdown;
                }
                /* the score with the bounds: the terms within 1e-15 of score_of's, so the
                 * rounding down to float (1 - 2^-22) keeps it below the exact score */
                {
                    double sl = (gb <= 1.0) ? gb * (1.0 - gb * gb * (1.0 / 3.0)) : atan_lb(gb); /* <= atan */
                    v = f_down_score(k_r * rb + k_s * sl + (k_m - k_m8 * (double)mg) + k_d * divert);
                }
                lb[j] = v;
                fl[j] |= HAA_F_CAND;
                ncand++;
                if (bj < 0 || v < best) {
                    best = v;
                    bj = (int32_t)j;
                }
                b = j / (uint32_t)HDA_HAA_RBLK;
                if (w->rb_j[i][b] < 0 || v < w->rb_best[i][b]) {
                    w->rb_best[i][b] = v;
                    w->rb_j[i][b] = (int16_t)j;
                }
            }
        }
        w->row_best[i] = (double)best;
        w->row_best_j[i] = bj;
    }
    tree_build(w, rows);
    res->n_candidates = ncand;
    res->n_sites = 0u;
    for (k = 0u; k < p->n_sites && k < (uint32_t)HDA_MAX_SITES; k++) {
        int32_t bi = -1, bj = -1;
        double best = 0.0;
        float best_grad = 0.0f, best_rough = 0.0f, best_zc = 0.0f;
        uint32_t i0, i1, it;
        hda_haa_site_t *s;
        /* least bound; exact scores until the best is below every bound left */
        for (it = 0u; it <= ncand; it++) {
            int32_t li = tree_best(w, rows), lj;
            double lb = (li >= 0) ? w->row_best[li] : 0.0, sc;
            float gf, rf, zf;
            size_t idx;
            if (li < 0 || (bi >= 0 && best < lb)) {
                break;
            }
            lj = w->row_best_j[li];
            idx = (size_t)li * cols + (size_t)lj;
            if (clear_on && lacks_clearance(g, safe_map, (uint32_t)li, (uint32_t)lj, t2_clear, clear_lim)) {
                w->flag[idx] |= HAA_F_EXCL; /* never a site: out of every later pick */
                w->n_clear_rej++;
                row_rescan(w, (uint32_t)li, (uint32_t)lj, (uint32_t)lj, rows, cols, m, step);
                continue;
            }
            sc = exact_score(w, g, dem, p, safe_map, (uint32_t)li, (uint32_t)lj, aim_x, aim_y, &gf, &rf, &zf);
            w->flag[idx] |= HAA_F_EVAL;
            w->lb_rough[idx] = f_down_score(sc);
            w->row_eval[li] = 1u;
            row_rescan(w, (uint32_t)li, (uint32_t)lj, (uint32_t)lj, rows, cols, m, step);
            if (bi < 0 || sc < best || (sc == best && idx < (size_t)bi * cols + (size_t)bj)) {
                best = sc;
                bi = li;
                bj = lj;
                best_grad = gf;
                best_rough = rf;
                best_zc = zf;
            }
        }
        /* the nodes evaluated in this pick return to their rows, bounded by their exact scores */
        for (i = m; i + m < rows; i += step) {
            if (w->row_eval[i] != 0u) {
                uint8_t *fl = w->flag + (size_t)i * cols;
                for (j = m; j + m < cols; j += step) {
                    fl[j] = (uint8_t)(fl[j] & (uint8_t)~HAA_F_EVAL);
                }
                w->row_eval[i] = 0u;
                row_rescan(w, i, 0u, cols - 1u, rows, cols, m, step);
            }
        }
        if (bi < 0) {
            break;
        }
        s = &res->sites[k];
        hda_grid_centre(g, (uint32_t)bi, (uint32_t)bj, &s->x, &s->y);
        s->z = (double)best_zc + w->zref;
        s->row = (uint32_t)bi;
        s->col = (uint32_t)bj;
        s->slope_rad = atan((double)best_grad);
        s->roughness_m = (double)best_rough;
        s->margin = margin_of(g, safe_map, (uint32_t)bi, (uint32_t)bj, step);
        s->confidence = site_confidence(w, g, hits, (uint32_t)bi, (uint32_t)bj);
        {
            double dx = s->x - aim_x, dy = s->y - aim_y;
            s->divert_m = sqrt(dx * dx + dy * dy);
        }
        s->score = best;
        {
            uint32_t d2 = unsafe_d2(g, safe_map, (uint32_t)bi, (uint32_t)bj, t2_rep, 0.0);
            s->clearance_m = (d2 == UINT32_MAX) ? clear_rep : sqrt((double)d2) * cell;
        }
        res->n_sites = k + 1u;
        /* exclude the nodes closer than 2 r, rescan their rows */
        i0 = ((uint32_t)bi > excl_r) ? (uint32_t)bi - excl_r : 0u;
        i1 = (uint32_t)bi + excl_r;
        for (i = m; i + m < rows; i += step) {
            uint32_t j0, j1;
            double di;
            if (i < i0 || i > i1) {
                continue;
            }
            di = (double)i - (double)bi;
            j0 = ((uint32_t)bj > excl_r + m) ? (uint32_t)bj - excl_r : m;
            j0 = m + ((j0 - m + step - 1u) / step) * step; /* first lattice column >= j0 */
            j1 = (uint32_t)bj + excl_r;
            for (j = j0; j <= j1 && j + m < cols; j += step) {
                double dj = (double)j - (double)bj;
                if ((di * di + dj * dj) * cell * cell < excl_lim) {
                    w->flag[(size_t)i * cols + j] |= HAA_F_EXCL;
                }
            }
            row_rescan(w, i, j0, j1, rows, cols, m, step);
        }
    }
}
