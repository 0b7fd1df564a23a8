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
 * Integer ranges: g <= rows + cols <= 16384, so every value below fits int32;
 * g is capped at gmax + 1 (no hazard within gmax rows: covers nothing). */
#include <string.h>

#include "haa/haa_internal.h"

#define HAZ_BITS (HDA_CLASS_ROCK | HDA_CLASS_HOLE | HDA_CLASS_LOWCONF)

#if HDA_SAFE_YES != 1u || HDA_SAFE_NO != 0u || HDA_CLASS_SLOPE != 4u
#error "footprint.c writes the safe decision as 0 / 1 from the slope bit 4"
#endif

#if HAA_VECTOR_EXT
typedef int16_t hv8 __attribute__((vector_size(16)));
typedef int16_t hv8u __attribute__((vector_size(16), aligned(2)));
typedef uint8_t bv8u __attribute__((vector_size(8), aligned(1)));
typedef uint8_t bv16 __attribute__((vector_size(16)));
#define HV_LD(p) ((hv8)(*(const hv8u *)(const void *)(p)))
#define HV_ST(p, v) (*(hv8u *)(void *)(p) = (v))
#endif

#if HAA_VECTOR_EXT
/* Lane shifts of eight int16 (as byte shuffles: pslldq / psrldq), zero fill. */
#if defined(__clang__)
#define SH_L(v, n) ((hv8)__builtin_shufflevector((bv16)(v), zb, SHL_MASK_##n))
#define SH_R(v, n) ((hv8)__builtin_shufflevector((bv16)(v), zb, SHR_MASK_##n))
#else
#define SH_L(v, n) ((hv8)__builtin_shuffle((bv16)(v), zb, (bv16){SHL_MASK_##n}))
#define SH_R(v, n) ((hv8)__builtin_shuffle((bv16)(v), zb, (bv16){SHR_MASK_##n}))
#endif
#define SHL_MASK_1 16, 17, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13
#define SHL_MASK_2 16, 17, 16, 17, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11
#define SHL_MASK_4 16, 17, 16, 17, 16, 17, 16, 17, 0, 1, 2, 3, 4, 5, 6, 7
#define SHR_MASK_1 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17
#define SHR_MASK_2 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 16, 17
#define SHR_MASK_4 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 16, 17, 16, 17, 16, 17

static hv8 hmax8(hv8 a, hv8 b)
{
    hv8 gt = (hv8)(a > b);
    return (a & gt) | (b & ~gt);
}

/* One lattice row, step 1, eight columns at a time: hw(u) of the columns, the
 * running max of u + 1 + hw from the left and of cols + 1 - u + hw from the
 * right (both >= 0, so the zero fill of the lane shifts is neutral), and node
 * j (m <= j < cols - m) is covered when the left max exceeds j or the right
 * max reaches cols + 1 - j. Returns the safe count; same integers as the
 * difference array. */
static uint32_t cover_row_vec(hda_haa_work_t *w, const int32_t *hwt, const uint16_t *gr, const uint8_t *cl, uint8_t *sr,
                              uint32_t cols, uint32_t m)
{
    int16_t *hr = w->cover_h, *fw = w->cover_f, *bw = w->cover_b;
    const bv16 zb = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    int16_t cc = (int16_t)(cols + 1u), run;
    uint32_t u, j, n_safe = 0u, nb = cols / 8u;
    hv8 carry = {0, 0, 0, 0, 0, 0, 0, 0}, uv = {1, 2, 3, 4, 5, 6, 7, 8}, eight = {8, 8, 8, 8, 8, 8, 8, 8};
    for (u = 0u; u < cols; u++) {
        hr[u] = (int16_t)hwt[gr[u]];
    }
    for (u = 0u; u < nb * 8u; u += 8u, uv += eight) { /* left to right */
        hv8 e = HV_LD(hr + u) + uv;
        int16_t c;
        e = hmax8(e, SH_L(e, 1));
        e = hmax8(e, SH_L(e, 2));
        e = hmax8(e, SH_L(e, 4));
        e = hmax8(e, carry);
        HV_ST(fw + u, e);
        c = e[7];
        carry = (hv8){c, c, c, c, c, c, c, c};
    }
    run = carry[0];
    for (; u < cols; u++) {
        int16_t e = (int16_t)((int32_t)u + 1 + (int32_t)hr[u]);
        run = (e > run) ? e : run;
        fw[u] = run;
    }
    run = 0; /* right to left: the partial block first */
    for (u = cols; u > nb * 8u; u--) {
        int16_t e = (int16_t)(cc - (int16_t)(u - 1u) + hr[u - 1u]);
        run = (e > run) ? e : run;
        bw[u - 1u] = run;
    }
    {
        hv8 uvb = {0, 1, 2, 3, 4, 5, 6, 7}, ccv = {cc, cc, cc, cc, cc, cc, cc, cc};
        hv8 carry_r = {run, run, run, run, run, run, run, run};
        for (u = nb * 8u; u >= 8u; u -= 8u) {
            hv8 base = uvb + (hv8){(int16_t)(u - 8u), (int16_t)(u - 8u), (int16_t)(u - 8u), (int16_t)(u - 8u),
                                   (int16_t)(u - 8u), (int16_t)(u - 8u), (int16_t)(u - 8u), (int16_t)(u - 8u)};
            hv8 e = ccv - base + HV_LD(hr + u - 8u);
            int16_t c;
            e = hmax8(e, SH_R(e, 1));
            e = hmax8(e, SH_R(e, 2));
            e = hmax8(e, SH_R(e, 4));
            e = hmax8(e, carry_r);
            HV_ST(bw + u - 8u, e);
            c = e[0];
            carry_r = (hv8){c, c, c, c, c, c, c, c};
        }
    }
    { /* the decision, 16 nodes at a time: bytes 1 (safe) / 0 */
        typedef int16_t hv16 __attribute__((vector_size(32)));
        typedef uint8_t bv16u __attribute__((vector_size(16), aligned(1)));
        int16_t jm = (int16_t)m;
        hv8 jv0 = {jm, (int16_t)(jm + 1), (int16_t)(jm + 2), (int16_t)(jm + 3), (int16_t)(jm + 4), (int16_t)(jm + 5),
                   (int16_t)(jm + 6), (int16_t)(jm + 7)};
        hv8 sixteen = {16, 16, 16, 16, 16, 16, 16, 16}, ccv = {cc, cc, cc, cc, cc, cc, cc, cc}, cnt = {0, 0, 0, 0, 0, 0, 0, 0};
        hv8 one = {1, 1, 1, 1, 1, 1, 1, 1};
        const bv16 four = {4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4, 4};
        uint32_t t;
        for (j = m; j + 15u + m < cols; j += 16u, jv0 += sixteen) {
            hv8 jv1 = jv0 + eight;
            hv8 u0 = (hv8)(HV_LD(fw + j) <= jv0) & (hv8)(HV_LD(bw + j) < ccv - jv0) & one;
            hv8 u1 = (hv8)(HV_LD(fw + j + 8u) <= jv1) & (hv8)(HV_LD(bw + j + 8u) < ccv - jv1) & one;
            hv16 uu;
            bv16 ok, c = *(const bv16u *)(const void *)(cl + j);
            memcpy(&uu, &u0, sizeof u0);
            memcpy((int16_t *)(void *)&uu + 8, &u1, sizeof u1);
            ok = __builtin_convertvector(uu, bv16) & (bv16)((c & four) == zb); /* flat: no SLOPE bit */
            *(bv16u *)(void *)(sr + j) = ok;
            cnt += (hv8)ok; /* two byte counts per lane, each below 256 in a row */
        }
        for (t = 0u; t < 8u; t++) {
            n_safe += ((uint32_t)(uint16_t)cnt[t] & 255u) + ((uint32_t)(uint16_t)cnt[t] >> 8);
        }
        for (; j + m < cols; j++) {
            uint32_t ok = (~(uint32_t)cl[j] >> 2) & (uint32_t)(fw[j] <= (int16_t)j) & (uint32_t)(bw[j] < cc - (int16_t)j);
            sr[j] = (uint8_t)ok; /* HDA_SAFE_YES = 1, HDA_SAFE_NO = 0; HDA_CLASS_SLOPE = 4 */
            n_safe += ok;
        }
    }
    return n_safe;
}
#endif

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
        hwt[gmax + 1] = -1; /* covers nothing */
    }
    inf = (uint16_t)(gmax + 1); /* distances are capped: beyond gmax rows a hazard covers nothing */
    /* column pass: rows to the nearest hazard above (south), then below;
     * 8 columns at a time where the vector extension exists (same integers) */
    for (j = 0u; j < cols; j++) {
        dc[j] = ((class_map[j] & HAZ_BITS) != 0u) ? (uint16_t)0u : inf;
    }
    for (i = 1u; i < rows; i++) {
        const uint8_t *cr = class_map + (size_t)i * cols;
        uint16_t *d = dc + (size_t)i * cols;
        const uint16_t *dp = d - cols;
        j = 0u;
#if HAA_VECTOR_EXT
        {
            int16_t si = (int16_t)inf; /* <= 16384 */
            hv8 vinf = {si, si, si, si, si, si, si, si}, one = {1, 1, 1, 1, 1, 1, 1, 1}, hb = {HAZ_BITS, HAZ_BITS, HAZ_BITS, HAZ_BITS, HAZ_BITS, HAZ_BITS, HAZ_BITS, HAZ_BITS}, zero = {0, 0, 0, 0, 0, 0, 0, 0};
            for (; j + 8u <= cols; j += 8u) {
                hv8 v = HV_LD(dp + j) + one;
                hv8 c = __builtin_convertvector(*(const bv8u *)(const void *)(cr + j), hv8);
                hv8 big = (hv8)(v > vinf), haz = (hv8)((c & hb) != zero);
                v = (v & ~big) | (vinf & big);
                HV_ST(d + j, v & ~haz);
            }
        }
#endif
        for (; j < cols; j++) {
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
        j = 0u;
#if HAA_VECTOR_EXT
        {
            hv8 one = {1, 1, 1, 1, 1, 1, 1, 1};
            for (; j + 8u <= cols; j += 8u) {
                hv8 v = HV_LD(dn + j) + one, x = HV_LD(d + j), lt = (hv8)(v < x);
                HV_ST(d + j, (v & lt) | (x & ~lt));
            }
        }
#endif
        for (; j < cols; j++) {
            uint16_t v = (uint16_t)(dn[j] + 1u);
            if (v < d[j]) {
                d[j] = v;
            }
        }
    }
    /* lattice rows: a node is covered when some column u of its row has
     * |j - u| <= hwt[g(u)], i.e. lies in the union of the intervals
     * [u - hwt, u + hwt] of the columns with a hazard within gmax rows: a
     * difference array (+1 at each start, -1 past each end) and its running
     * sum. Exactly the squared Euclidean distance test
     * min_u (j - u)^2 + g(u)^2 <= t2. */
    memset(w->cover_d, 0, sizeof w->cover_d);
    for (i = m; i + m < rows; i += step) {
        const uint8_t *cl = class_map + (size_t)i * cols; /* a fitting node is flat without the SLOPE bit */
        const uint16_t *gr = dc + (size_t)i * cols;
        uint8_t *sr = safe_map + (size_t)i * cols;
        int32_t *dd = w->cover_d;
        int32_t run = 0, u, ic = (int32_t)cols;
        int any = 0;
        for (j = m; j + m < cols; j += step) {
            if ((cl[j] & HDA_CLASS_SLOPE) == 0u) {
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
#if HAA_VECTOR_EXT
        if (step == 1u && cols <= 8192u && gmax < 16000) { /* int16 lanes hold every value */
            n_safe += cover_row_vec(w, hwt, gr, cl, sr, cols, m);
            continue;
        }
#endif
        for (u = 0; u < ic; u++) {
            int32_t hw = hwt[gr[u]];
            if (hw >= 0) {
                int32_t s0 = u - hw, e0 = u + hw + 1;
                dd[(s0 > 0) ? s0 : 0]++;
                dd[(e0 < ic) ? e0 : ic]--;
            }
        }
        /* running sum (the array is left zero for the next row) and the decision */
        for (u = 0; u < (int32_t)m; u++) {
            run += dd[u];
            dd[u] = 0;
        }
        if (step == 1u) {
            for (j = m; j + m < cols; j++) {
                uint32_t ok;
                run += dd[j];
                ok = (~(uint32_t)cl[j] >> 2) & (uint32_t)(run == 0); /* HDA_CLASS_SLOPE = 4 */
                sr[j] = (uint8_t)ok; /* HDA_SAFE_YES = 1, HDA_SAFE_NO = 0 */
                n_safe += ok;
            }
            memset(dd, 0, sizeof w->cover_d);
        } else {
            uint32_t next = m;
            for (j = m; j < cols; j++) {
                run += dd[j];
                dd[j] = 0;
                if (j == next && j + m < cols) {
                    uint32_t ok = (uint32_t)((cl[j] & HDA_CLASS_SLOPE) == 0u) & (uint32_t)(run == 0);
                    sr[j] = (uint8_t)ok;
                    n_safe += ok;
                    next += step;
                }
            }
        }
        {
            dd[cols] = 0;
        }
    }
    return n_safe;
}
