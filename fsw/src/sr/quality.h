/* Measured quality of a finished map, for the HAA's requirement-derived operating point
 * (fsw/src/sr/quality.c; docs/algorithms.md, "Operating point from a detection requirement"). */
#ifndef HDA_SR_QUALITY_H
#define HDA_SR_QUALITY_H

#include "hda/hda.h"

/** The noise histograms take every s-th row and column, s the largest stride up to HDA_SR_QUALITY_MAX_STRIDE
 *  whose lattice still holds HDA_SR_QUALITY_MIN_SAMPLES cells (a regular sample; all cells of smaller maps). */
#ifndef HDA_SR_QUALITY_MIN_SAMPLES
#define HDA_SR_QUALITY_MIN_SAMPLES 262144
#endif
#ifndef HDA_SR_QUALITY_MAX_STRIDE
#define HDA_SR_QUALITY_MAX_STRIDE 2
#endif
#if (HDA_SR_QUALITY_REACH < 1) || (HDA_SR_QUALITY_REACH > 64) || (HDA_SR_QUALITY_MAX_STRIDE < 1) || \
    (HDA_SR_QUALITY_MAX_STRIDE > 16) || (HDA_SR_QUALITY_MIN_SAMPLES < 1)
#error "HDA_SR_QUALITY_REACH in [1, 64], HDA_SR_QUALITY_MAX_STRIDE in [1, 16], HDA_SR_QUALITY_MIN_SAMPLES >= 1"
#endif

/** The histograms' stride for a map of rows x cols cells (above). */
uint32_t hda_sr_quality_stride(uint32_t rows, uint32_t cols);

/**
 * The parameter-free quality of the finished map in sr (after hda_sr_finish, before any new frame), into m:
 * the DEM's impulse response K through the estimated PSF H and, when the map was filtered (some cell of dem
 * differs from dem_raw), the inverse filter of cfg (K = H G); the filter's noise variance gain
 * <G, H G> / H(0) (1 unfiltered); the PSF's central value; the step response into an object edge; and, over
 * the sampled cells (hda_sr_quality_stride) with data, the histograms by hit count of the per-cell standard
 * error of the raw mean, sqrt((WZZ/W - (WZ/W)^2 - |grad|^2 v) / hits) (cells of one hit only counted).
 * Uses sr->scratch. m->valid is 1 on HDA_OK, 0 otherwise.
 * HDA_OK, HDA_ERR_NULL, HDA_ERR_HAA_QUALITY (no PSF or no cell with hits: e.g. a DEM loaded with hda_load_dem).
 */
int hda_sr_quality_measure(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, hda_map_quality_t *m);

/**
 * The quality q the operating point needs, from m: the response to the reference hazard (a paraboloid cap of
 * diameter ref_diameter_m, per metre of height), and the noise histogram of the cells with at least
 * max(c_req, 2) hits, cells with data but fewer hits in the last, open-ended bin. A c_req beyond the
 * measured classes (HDA_HAA_NOISE_HCLASSES) takes one pass over sr's cells at m's stride; sr's
 * accumulators must be those m was measured on (hda.c: no frame is accepted after hda_finish_dem).
 * HDA_OK, HDA_ERR_NULL, HDA_ERR_HAA_TOL (ref_diameter_m), HDA_ERR_HAA_QUALITY (m not measured, or no cell).
 */
int hda_sr_quality_derive(const hda_sr_t *sr, const hda_grid_t *g, const hda_map_quality_t *m, double ref_diameter_m,
                          uint32_t c_req, hda_haa_mapq_t *q);

/** hda_sr_quality_measure into m, then hda_sr_quality_derive: the same codes (HDA_ERR_HAA_TOL first). */
int hda_sr_quality(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, double ref_diameter_m, uint32_t c_req,
                   hda_map_quality_t *m, hda_haa_mapq_t *q);

#endif
