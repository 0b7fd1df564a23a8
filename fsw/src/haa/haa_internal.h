/**
 * @file haa_internal.h
 * @brief Internal interface between the HAA modules (fsw/src/haa/).
 *
 *   haa.c        parameters, aim point, orchestration of the five steps
 *   planes.c     footprint shape; plane moments of quantised heights by
 *                sliding integer sums over a ring of rows; certified reference
 *                planes (exact double fallback), feature heights,
 *                classification map, lower bounds of roughness and slope
 *   footprint.c  hazard coverage by exact Euclidean distance transform; safe map
 *   rank.c       margin, divert, score lower bounds, greedy top-K with
 *                minimum separation (exact scores only where a bound cannot decide)
 *
 * Criteria: docs/algorithms.md ("HAA"), design brief section 4.
 */
#ifndef HDA_HAA_INTERNAL_H
#define HDA_HAA_INTERNAL_H

#include <stdint.h>

#include "hda/hda_haa.h"
#include "hda/hda_status.h"

/* The HAA's GCC vector-extension loops, where the target has a vector unit (SSE2, NEON, AltiVec); the
 * plain C form elsewhere (PowerPC 750, Cortex-R5, LEON: there GCC would lower the vectors to scalars and
 * pass them in memory, an ABI it warns about) and with -DHAA_NO_VECTOR_EXT. Both forms give the same bits. */
#if defined(__GNUC__) && !defined(HAA_NO_VECTOR_EXT) && \
    (defined(__SSE2__) || defined(__ARM_NEON) || defined(__ALTIVEC__))
#define HAA_VECTOR_EXT 1
#else
#define HAA_VECTOR_EXT 0
#endif

/* Node flags (hda_haa_work_t.flag). */
#define HAA_F_FIT 0x01u   /**< the footprint centred on the node lies inside the DEM */
#define HAA_F_PLANE 0x02u /**< its plane is valid (>= 3 data cells, not singular) */
#define HAA_F_FLAT 0x04u  /**< FIT, PLANE and slope within tolerance */
#define HAA_F_CAND 0x08u  /**< safe, on the lattice, within the divert limit */
#define HAA_F_EXCL 0x10u  /**< closer than 2 r to an already chosen site */
#define HAA_F_EVAL 0x20u  /**< its exact score was computed in the current pick */
#define HAA_F_EXACT 0x40u /**< its plane was computed exactly (planes.c) */
#define HAA_F_LBF 0x80u   /**< lb_rough, lb_grad hold the bounds themselves (else the residue u and S2) */

/** Slack of the footprint test (d^2 s^2 <= r^2 + HAA_FP_EPS), m^2. */
#define HAA_FP_EPS 1.0e-9

/** Confidence reported for a site when no hit map is given (full confidence). */
#define HAA_FULL_CONF 65535.0

/**
 * Footprint shape of radius r on cells of size s: m (max |di|) and, when half
 * is not NULL, the half-width half[di + m] of every disk row. Returns HDA_OK or
 * HDA_ERR_HAA_RADIUS when r is not finite/positive or m is outside
 * [1, HDA_HAA_MAX_RADIUS_CELLS]. n (may be NULL) receives the offset count.
 */
int haa_shape(double radius, double cell, int32_t *half, uint32_t *m, uint32_t *n);

/** Largest integer k with k s s <= r^2 + HAA_FP_EPS (r >= 0, s > 0, r/s bounded). */
uint32_t haa_t2(double radius, double cell);

/** hda_haa_run with a mode: 0 the certified fast path (hda_haa_run), 1 every
 * plane computed exactly (the reference the fast path must equal; tests). */
int haa_run(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits, const hda_haa_params_t *p,
            uint8_t *class_map, uint8_t *safe_map, hda_haa_result_t *res, uint32_t mode);

/** Exact plane of one node: the moments summed directly in double over the
 * footprint (z' = z - zref), the plane solved as in the reference. */
typedef struct haa_node {
    double c[3];  /**< plane z' = c0 dj + c1 di + c2, m, cell units */
    double g2;    /**< squared gradient, (m/m)^2 */
    double ssr;   /**< sum of squared residuals, clamped at 0, m^2 */
    double s1;    /**< data cells */
    int ok;       /**< plane valid */
} haa_node_t;

void haa_node_exact(const hda_haa_work_t *w, const hda_grid_t *g, const float *dem, uint32_t i, uint32_t j,
                    haa_node_t *nd);

/** Step 2-3: planes of every fitting node, the classification map, node flags, and for the
 * flat nodes within the divert circle of (aim_x, aim_y) bounds of roughness and slope. */
int haa_planes(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
               const hda_haa_params_t *p, double aim_x, double aim_y, uint8_t *class_map);

/** Step 4: the safe-centre map (hazard coverage of the step lattice); returns the safe count. */
uint32_t haa_cover(hda_haa_work_t *w, const hda_grid_t *g, const hda_haa_params_t *p, const uint8_t *class_map,
                   uint8_t *safe_map);

/** Step 5: scores and the top-K sites into res (n_sites, sites, n_candidates). */
void haa_rank(hda_haa_work_t *w, const hda_grid_t *g, const float *dem, const uint16_t *hits,
              const hda_haa_params_t *p, const uint8_t *safe_map, double aim_x, double aim_y, hda_haa_result_t *res);

#endif /* HDA_HAA_INTERNAL_H */
