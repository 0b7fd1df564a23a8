/* Measured quality of a finished map, for the HAA's requirement-derived operating point
 * (fsw/src/sr/quality.c; docs/algorithms.md, "Operating point from a detection requirement"). */
#ifndef HDA_SR_QUALITY_H
#define HDA_SR_QUALITY_H

#include "hda/hda.h"

/** Reach of the impulse-response patch in PSF half-widths (at most filter_iters + 1 are needed exactly). */
#ifndef HDA_SR_QUALITY_REACH
#define HDA_SR_QUALITY_REACH 3
#endif
/** The noise histogram takes every HDA_SR_QUALITY_STRIDE-th row and column (a regular sample of the cells). */
#ifndef HDA_SR_QUALITY_STRIDE
#define HDA_SR_QUALITY_STRIDE 1
#endif
#if (HDA_SR_QUALITY_REACH < 1) || (HDA_SR_QUALITY_REACH > 64) || (HDA_SR_QUALITY_STRIDE < 1) || \
    (HDA_SR_QUALITY_STRIDE > 16)
#error "HDA_SR_QUALITY_REACH in [1, 64], HDA_SR_QUALITY_STRIDE in [1, 16]"
#endif

/**
 * Quality of the finished map in sr (after hda_sr_finish, before any new frame): the DEM's response to the
 * reference hazard (a paraboloid cap of diameter ref_diameter_m, per metre of height) through the estimated
 * PSF and the inverse filter of cfg when the map was filtered, the filter's noise variance gain, the PSF's
 * central value, the step response into an object edge, and the histogram of the per-cell standard error
 * of the raw mean, sqrt((WZZ/W - (WZ/W)^2 - |grad|^2 v) / hits), over every HDA_SR_QUALITY_STRIDE-th row
 * and column, cells with at least max(c_req, 2) hits (cells with data but fewer hits go to the last,
 * open-ended bin). Uses sr->scratch.
 * HDA_OK, HDA_ERR_NULL, HDA_ERR_HAA_TOL (ref_diameter_m), HDA_ERR_HAA_QUALITY (no PSF or no cell with hits:
 * e.g. a DEM loaded with hda_load_dem).
 */
int hda_sr_quality(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg, double ref_diameter_m,
                   uint32_t c_req, hda_haa_mapq_t *q);

#endif
