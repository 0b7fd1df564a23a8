/* HAA step 4: hazard coverage and the safe-centre map.
 *
 * A footprint centred on node c holds a hazard cell (ROCK | HOLE | LOWCONF)
 * exactly when the squared Euclidean distance, in cells, from c to the nearest
 * hazard cell is <= t2 (t2 = largest integer k with k s^2 <= r^2 + 1e-9; with a
 * margin, r + margin): the footprint offsets are {di^2 + dj^2 <= t2}. O(1) per
 * cell whatever the radius: a column pass (g = distance in rows to the nearest
 * hazard, down then up) and, per lattice row, min_u (j - u)^2 + g(u)^2 <= t2
 * decided without the distances themselves: column u covers the nodes
 * |j - u| <= hw(g(u)) = floor(sqrt(t2 - g^2)) (a table), so a left-to-right
 * running max of u + hw and a right-to-left running min of u - hw decide every
 * node of the row (the first pass of an exact Euclidean distance transform,
 * Meijster et al. 2000, followed by a threshold instead of the envelope).
 * Hazards outside the grid do not exist, so a margin footprint is clipped to
 * the grid.
 *
 * Integer ranges: g <= rows + cols <= 16384, so every value below fits int32. */
#include <string.h>

#include "haa/haa_internal.h"

#define HAZ_BITS (HDA_CLASS_ROCK | HDA_CLASS_HOLE | HDA_CLASS_LOWCONF)

uint32_t haa_cover(hda_haa_work_t *w, const hda_grid_t *g, const hda_haa_params_t *p, const uint8_t *class_map,
                   uint8_t *safe_map)
{
    int32_t *hwt = w->cover_hw;
    int32_t gmax;
    uint32_t n_safe = 0u;
    uint32_t rows = g->rows, cols = g->cols, m = w->m, step = p->step;
    uint32_t i, j;
    size_t n = (size_t)rows * cols;
    uint16_t inf = (uint16_t)(rows + cols);
    int32_t t2 = (int32_t)w->t2_haz;
    uint16_t *dc = w->dcol;
    memset(safe_map, HDA_SAFE_NA, n);
    /* column pass: rows to the nearest hazard above (south), then below */
    for (j = 0u; j < cols; j++) {
        dc[j] = ((class_map[j] & HAZ_BITS) != 0u) ? (uint16_t)0u : inf;
    }
    for (i = 1u; i < rows; i++) {
        const uint8_t *cr = class_map + (size_t)i * cols;
        uint16_t *d = dc + (size_t)i * cols;
        const uint16_t *dp = d - cols;
        for (j = 0u; j < cols; j++) {
            uint16_t v = (uint16_t)(dp[j] + 1u);
            if (v > inf) {
                v = inf;
            }
            d[j] = ((cr[j] & HAZ_BITS) != 0u) ? (uint16_t)0u : v;
        }
    }
    for (i = rows - 1u; i-- > 0u;) {
        uint16_t *d = dc + (size_t)i * cols;
        const uint16_t *dn = d + cols;
        for (j = 0u; j < cols; j++) {
            uint16_t v = (uint16_t)(dn[j] + 1u);
            if (v < d[j]) {
                d[j] = v;
            }
        }
    }
    /* half-widths of the coverage disk: a hazard at column distance g covers
     * the columns u - hwt[g] .. u + hwt[g] of the row, hwt[g] the largest h with
     * h^2 + g^2 <= t2; g > gmax covers nothing (hwt = -(cols + 1)) */
    {
        int64_t h = 0, t2l = (int64_t)t2;
        int32_t gd;
        gmax = -1;
        while (h * h <= t2l && h <= (int64_t)rows + (int64_t)cols) { /* h = isqrt(t2) + 1, bounded */
            h++;
        }
        h--;
        for (gd = 0; gd < (int32_t)rows; gd++) {
            int64_t g2 = (int64_t)gd * (int64_t)gd;
            if (g2 > t2l) {
                break;
            }
            while (h > 0 && h * h > t2l - g2) { /* h only decreases: O(rows) in all */
                h--;
            }
            hwt[gd] = (int32_t)h;
            gmax = gd;
        }
        hwt[gmax + 1] = -(int32_t)cols - 1;
    }
    /* lattice rows: a node is covered when some column u of its row has
     * |j - u| <= hwt[g(u)]: running max of u + hwt (left to right) and min
     * of u - hwt (right to left); exactly the squared Euclidean distance test
     * min_u (j - u)^2 + g(u)^2 <= t2 */
    for (i = m; i + m < rows; i += step) {
        const uint8_t *fl = w->flag + (size_t)i * cols;
        const uint16_t *gr = dc + (size_t)i * cols;
        uint8_t *sr = safe_map + (size_t)i * cols;
        int32_t *reach = w->dist2;
        int32_t hi = -(int32_t)cols - 2, lo = 2 * (int32_t)cols + 2, u;
        int any = 0;
        for (j = m; j + m < cols; j += step) {
            if ((fl[j] & HAA_F_FLAT) != 0u) {
                any = 1;
                break;
            }
        }
        if (!any) {
            for (j = m; j + m < cols; j += step) {
                sr[j] = (uint8_t)HDA_SAFE_NO;
            }
            continue;
        }
        for (u = 0; u < (int32_t)cols; u++) {
            int32_t gi = (int32_t)gr[u];
            int32_t e;
            gi = (gi > gmax) ? gmax + 1 : gi;
            e = u + hwt[gi];
            hi = (e > hi) ? e : hi;
            reach[u] = hi;
        }
        for (u = (int32_t)cols - 1; u >= 0; u--) {
            int32_t gi = (int32_t)gr[u];
            int32_t e;
            gi = (gi > gmax) ? gmax + 1 : gi;
            e = u - hwt[gi];
            lo = (e < lo) ? e : lo;
            reach[u] = (reach[u] >= u || lo <= u) ? 1 : 0;
        }
        for (j = m; j + m < cols; j += step) {
            int ok = ((fl[j] & HAA_F_FLAT) != 0u) && (reach[j] == 0);
            sr[j] = ok ? (uint8_t)HDA_SAFE_YES : (uint8_t)HDA_SAFE_NO;
            n_safe += ok ? 1u : 0u;
        }
    }
    return n_safe;
}
