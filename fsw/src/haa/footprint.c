/* HAA step 4: hazard coverage and the safe-centre map.
 *
 * A footprint centred on node c holds a hazard cell (ROCK | HOLE | LOWCONF)
 * exactly when the squared Euclidean distance, in cells, from c to the nearest
 * hazard cell is <= t2 (t2 = largest integer k with k s^2 <= r^2 + 1e-9; with a
 * margin, r + margin): the footprint offsets are {di^2 + dj^2 <= t2}. The exact
 * distance transform (Meijster, Roerdink and Hesselink 2000) costs O(1) per
 * cell whatever the radius: a column pass (distance in rows to the nearest
 * hazard, down then up) and, per lattice row, the lower envelope of the
 * parabolas (j - u)^2 + g(u)^2. Hazards outside the grid do not exist, so a
 * margin footprint is clipped to the grid.
 *
 * Integer ranges: g <= rows + cols <= 16384, so every value below fits int32. */
#include <string.h>

#include "haa/haa_internal.h"

#define HAZ_BITS (HDA_CLASS_ROCK | HDA_CLASS_HOLE | HDA_CLASS_LOWCONF)

static int32_t floor_div(int32_t a, int32_t b) /* b > 0 */
{
    int32_t q = a / b;
    if ((a % b != 0) && (a < 0)) {
        q--;
    }
    return q;
}

/* Squared distance transform of one row from the column distances gc. */
static void row_edt(hda_haa_work_t *w, const uint16_t *gc, int32_t n, int32_t *out)
{
    int32_t *s = w->env_s, *t = w->env_t;
    int32_t q = 0, u;
    s[0] = 0;
    t[0] = 0;
    for (u = 1; u < n; u++) {
        int32_t gu = (int32_t)gc[u];
        int32_t gu2 = gu * gu;
        for (; q >= 0; q--) { /* pop the parabolas that u hides at t[q] */
            int32_t gs = (int32_t)gc[s[q]];
            int32_t a = t[q] - s[q], b = t[q] - u;
            if (a * a + gs * gs <= b * b + gu2) {
                break;
            }
        }
        if (q < 0) {
            q = 0;
            s[0] = u;
        } else {
            int32_t si = s[q];
            int32_t gs = (int32_t)gc[si];
            int32_t sep = floor_div(u * u - si * si + gu2 - gs * gs, 2 * (u - si));
            int32_t wv = 1 + sep;
            if (wv < n) {
                q++;
                s[q] = u;
                t[q] = wv;
            }
        }
    }
    for (u = n - 1; u >= 0; u--) {
        int32_t d = u - s[q], gs = (int32_t)gc[s[q]];
        out[u] = d * d + gs * gs;
        if (u == t[q]) {
            q--;
        }
    }
}

void haa_cover(hda_haa_work_t *w, const hda_grid_t *g, const hda_haa_params_t *p, const uint8_t *class_map,
               uint8_t *safe_map)
{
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
    /* lattice rows: envelope, then the safe test */
    for (i = m; i + m < rows; i += step) {
        const uint8_t *fl = w->flag + (size_t)i * cols;
        uint8_t *sr = safe_map + (size_t)i * cols;
        int any = 0;
        for (j = m; j + m < cols; j += step) {
            if ((fl[j] & HAA_F_FLAT) != 0u) {
                any = 1;
                break;
            }
        }
        if (any) {
            row_edt(w, dc + (size_t)i * cols, (int32_t)cols, w->dist2);
        }
        for (j = m; j + m < cols; j += step) {
            int ok = any && ((fl[j] & HAA_F_FLAT) != 0u) && (w->dist2[j] > t2);
            sr[j] = ok ? (uint8_t)HDA_SAFE_YES : (uint8_t)HDA_SAFE_NO;
        }
    }
}
