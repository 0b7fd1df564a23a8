/* HAA step 5: candidate landing sites.
 *
 * Candidates: safe lattice nodes within divert_max of the aim point.
 * score = w_rough rough / h_tol + w_slope slope / slope_tol
 *       + w_margin (1 - margin / 8) + w_divert divert / divert_max   (lower is better)
 * margin = safe nodes among the 8 lattice neighbours (step apart).
 * Selection is greedy in (score, row, col) order: a candidate is taken when it
 * lies at least 2 r from every site already taken, i.e. (di^2 + dj^2) s^2 >=
 * 4 r^2 - 1e-9. Kept per lattice row: the best remaining candidate; after a
 * pick only the rows within 2 r are rescanned, so K picks cost
 * O(lattice + K (4 r / s) cols). */
#include <math.h>
#include <stddef.h>

#include "haa/haa_internal.h"

static void row_rescan(hda_haa_work_t *w, uint32_t i, uint32_t cols, uint32_t m, uint32_t step)
{
    const uint8_t *fl = w->flag + (size_t)i * cols;
    const double *sc = w->score + (size_t)i * cols;
    double best = 0.0;
    int32_t bj = -1;
    uint32_t j;
    for (j = m; j + m < cols; j += step) {
        if ((fl[j] & (HAA_F_CAND | HAA_F_EXCL)) == HAA_F_CAND && (bj < 0 || sc[j] < best)) {
            best = sc[j];
            bj = (int32_t)j;
        }
    }
    w->row_best[i] = best;
    w->row_best_j[i] = bj;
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

void haa_rank(hda_haa_work_t *w, const hda_grid_t *g, const uint16_t *hits, const hda_haa_params_t *p,
              const uint8_t *safe_map, double aim_x, double aim_y, hda_haa_result_t *res)
{
    uint32_t rows = g->rows, cols = g->cols, m = w->m, step = p->step;
    uint32_t i, j, k, ncand = 0u;
    double cell = g->cell;
    double excl_lim = 4.0 * p->radius_m * p->radius_m - HAA_FP_EPS;
    uint32_t excl_r = (uint32_t)ceil(2.0 * p->radius_m / cell) + 1u;
    /* scores */
    for (i = m; i + m < rows; i += step) {
        for (j = m; j + m < cols; j += step) {
            size_t idx = (size_t)i * cols + j;
            double x, y, dx, dy, divert, slope, sc;
            uint32_t mg = 0u;
            int32_t a, b;
            w->flag[idx] = (uint8_t)(w->flag[idx] & (uint8_t)~(HAA_F_CAND | HAA_F_EXCL));
            if (safe_map[idx] != HDA_SAFE_YES) {
                continue;
            }
            x = g->x0 + ((double)j + 0.5) * cell; /* hda_grid_centre, inline */
            y = g->y0 + ((double)i + 0.5) * cell;
            dx = x - aim_x;
            dy = y - aim_y;
            divert = sqrt(dx * dx + dy * dy);
            if (!(divert <= p->divert_max_m)) {
                continue;
            }
            if (i >= step && j >= step && i + step < rows && j + step < cols) { /* all 8 neighbours on the grid */
                const uint8_t *su = safe_map + (idx - (size_t)step * cols), *sd = safe_map + (idx + (size_t)step * cols);
                const uint8_t *sm = safe_map + idx;
                mg = (uint32_t)(su[-(ptrdiff_t)step] == HDA_SAFE_YES) + (uint32_t)(su[0] == HDA_SAFE_YES) +
                     (uint32_t)(su[step] == HDA_SAFE_YES) + (uint32_t)(sm[-(ptrdiff_t)step] == HDA_SAFE_YES) +
                     (uint32_t)(sm[step] == HDA_SAFE_YES) + (uint32_t)(sd[-(ptrdiff_t)step] == HDA_SAFE_YES) +
                     (uint32_t)(sd[0] == HDA_SAFE_YES) + (uint32_t)(sd[step] == HDA_SAFE_YES);
            } else {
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
            }
            slope = atan((double)w->grad[idx]);
            sc = p->w_rough * (double)w->rough[idx] / p->h_tol_m + p->w_slope * slope / p->slope_tol_rad +
                 p->w_margin * (1.0 - (double)mg / 8.0) + p->w_divert * divert / p->divert_max_m;
            w->score[idx] = sc;
            w->flag[idx] |= HAA_F_CAND;
            ncand++;
        }
    }
    res->n_candidates = ncand;
    res->n_sites = 0u;
    for (i = m; i + m < rows; i += step) {
        row_rescan(w, i, cols, m, step);
    }
    for (k = 0u; k < p->n_sites && k < (uint32_t)HDA_MAX_SITES; k++) {
        int32_t bi = -1, bj = -1;
        double best = 0.0;
        uint32_t i0, i1;
        hda_haa_site_t *s;
        size_t idx;
        for (i = m; i + m < rows; i += step) {
            if (w->row_best_j[i] >= 0 && (bi < 0 || w->row_best[i] < best)) {
                best = w->row_best[i];
                bi = (int32_t)i;
                bj = w->row_best_j[i];
            }
        }
        if (bi < 0) {
            break;
        }
        idx = (size_t)bi * cols + (size_t)bj;
        s = &res->sites[k];
        hda_grid_centre(g, (uint32_t)bi, (uint32_t)bj, &s->x, &s->y);
        s->z = (double)w->zc[idx] + w->zref;
        s->row = (uint32_t)bi;
        s->col = (uint32_t)bj;
        s->slope_rad = atan((double)w->grad[idx]);
        s->roughness_m = (double)w->rough[idx];
        {
            uint32_t mg = 0u;
            int32_t a, b;
            for (a = -1; a <= 1; a++) {
                for (b = -1; b <= 1; b++) {
                    int64_t ni = (int64_t)bi + (int64_t)a * (int64_t)step;
                    int64_t nj = (int64_t)bj + (int64_t)b * (int64_t)step;
                    if ((a != 0 || b != 0) && ni >= 0 && nj >= 0 && ni < (int64_t)rows && nj < (int64_t)cols &&
                        safe_map[(size_t)ni * cols + (size_t)nj] == HDA_SAFE_YES) {
                        mg++;
                    }
                }
            }
            s->margin = mg;
        }
        s->confidence = site_confidence(w, g, hits, (uint32_t)bi, (uint32_t)bj);
        {
            double dx = s->x - aim_x, dy = s->y - aim_y;
            s->divert_m = sqrt(dx * dx + dy * dy);
        }
        s->score = best;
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
            j0 = ((uint32_t)bj > excl_r) ? (uint32_t)bj - excl_r : 0u;
            j1 = (uint32_t)bj + excl_r;
            for (j = m; j + m < cols; j += step) {
                double dj = (double)j - (double)bj;
                if (j >= j0 && j <= j1 && (di * di + dj * dj) * cell * cell < excl_lim) {
                    w->flag[(size_t)i * cols + j] |= HAA_F_EXCL;
                }
            }
            row_rescan(w, i, cols, m, step);
        }
    }
}
