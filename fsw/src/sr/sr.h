/* Internal interface of the super-resolution stage (fsw/src/sr). */
#ifndef HDA_SR_INTERNAL_H
#define HDA_SR_INTERNAL_H

#include "hda/hda.h"

/** 1 where the stage's inner loops use GCC vector extensions: GCC and a target with a vector unit (SSE2,
 *  NEON, AltiVec), unless -DHDA_SR_NO_VECTOR_EXT; 0 (plain C, the same bits) elsewhere (PowerPC 750,
 *  Cortex-R5, LEON). backproject.c and register.c. */
#if defined(__GNUC__) && !defined(HDA_SR_NO_VECTOR_EXT) && \
    (defined(__SSE2__) || defined(__ARM_NEON) || defined(__ALTIVEC__))
#define HDA_SR_VECTOR_EXT 1
#else
#define HDA_SR_VECTOR_EXT 0
#endif

/** Validate the SR configuration: HDA_OK or HDA_ERR_SR_PARAM. */
int hda_sr_check_cfg(const hda_sr_cfg_t *cfg);

/** Precompute the beam and correlation tables from the sensor and SR configuration. */
void hda_sr_prepare(hda_sr_t *sr, const hda_sensor_cfg_t *sensor, const hda_sr_cfg_t *cfg);

/** Clear accumulators and products of the rows*cols cells of g. */
void hda_sr_clear(hda_sr_t *sr, const hda_grid_t *g);

/**
 * Back-projection of a frame, in passes, so that a frame can be split over nparts parts (cores)
 * (hda.c, hda_push_work): hda_sr_bp_begin on one part, then hda_sr_bp_pixels on every part, a barrier,
 * hda_sr_bp_splat on every part, a barrier, and hda_sr_bp_end on one part, which fills the px_* and
 * cells_hit counters of res and adds the frame's footprint to the PSF estimate. The maps do not depend
 * on nparts: a pixel's outlier test reads the map as it stood before the frame, each cell takes its
 * pixels in scan order, and every sum is taken in a fixed order. docs/algorithms.md, Parts.
 */
void hda_sr_bp_begin(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                     const hda_frame_t *frame, const hda_pose_t *pose);
/** Pixel pass of part `part`: work units u = part, part + nparts, ... (zone rows of the FPA). */
void hda_sr_bp_pixels(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                      const hda_frame_t *frame, uint32_t part, uint32_t nparts);
/** Splat pass of part `part`: the grid rows of stripes s = part, part + nparts, ... */
void hda_sr_bp_splat(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                     const hda_frame_t *frame, uint32_t part, uint32_t nparts);
/** Tallies into res, the frame's PSF term; HDA_OK or HDA_ERR_NO_DATA. */
int hda_sr_bp_end(hda_sr_t *sr, const hda_sensor_t *sensor, const hda_grid_t *g, const hda_sr_cfg_t *cfg,
                  const hda_frame_t *frame, uint32_t nparts, hda_frame_result_t *res);

/** Linearised ground footprint of one pixel (backproject.c). */
typedef struct hda_sr_footprint {
    double px, py, pz;   /**< ground point of the pixel centre, L */
    double m[2][2];      /**< pixel coordinates of a ground offset: (a, b) = m (dx, dy) */
    double ext_x, ext_y; /**< half extent of the back-projection square on the ground, m */
} hda_sr_footprint_t;

/** Splat constants of a sensor and SR configuration. */
void hda_sr_splat_prepare(hda_sr_splat_k_t *k, const hda_sensor_cfg_t *sensor, const hda_sr_cfg_t *cfg);

/**
 * Accumulate one pixel (footprint fp, frame weight w_frame) into every cell of g whose centre lies
 * in its back-projection square |a|, |b| <= hb with beam weight w = exp(-k (a^2 + b^2)) >= min_weight:
 * W += w_frame w, WZ += w_frame w z, WZZ += w_frame w z^2, hits += 1 (saturating). Returns the number
 * of cells hit. docs/algorithms.md, Back-projection.
 */
uint32_t hda_sr_splat(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_splat_k_t *k, const hda_sr_footprint_t *fp,
                      float w_frame);

/**
 * Zone kernel of footprint fp (its m, ext_x, ext_y; its centre is not used): the cells of the splat
 * of that footprint centred at (ox, oy) cells from a cell's centre (|ox|, |oy| < 1/2), as offsets
 * from that cell, with their weights times w_frame, appended to the frame's pool (sr->kern, krow,
 * kw). Returns the kernel index, or -1 when the pool is full, the offsets are out of range, or the
 * footprint is wider than HDA_SR_MAX_FOOTPRINT_CELLS or narrower than two cells (a half extent
 * below one cell): such a zone splats each pixel exactly.
 */
int32_t hda_sr_kernel_build(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_splat_k_t *k,
                            const hda_sr_footprint_t *fp, float w_frame, double ox, double oy);

/** Zone states (hda_sr_t.zone): no kernel yet; footprint too coarse; exact splat per pixel. Other
 *  values are a kernel index plus one. */
#define HDA_SR_ZONE_EMPTY 0u
#define HDA_SR_ZONE_COARSE 0xFFFFu
#define HDA_SR_ZONE_EXACT 0xFFFEu

/** Empty the frame's kernel pool and zone table. */
void hda_sr_kernel_reset(hda_sr_t *sr);

/**
 * Splat of kernel `kern` centred on cell (ic, jc) (either may lie outside the grid: the kernel is
 * clipped to it) at elevation pz: W += w, WZ += w z, WZZ += w z^2 (z = (float)pz, z^2 = (float)(pz^2)), hits += 1 on each of its cells.
 * Returns the number of cells updated.
 */
uint32_t hda_sr_kernel_splat(hda_sr_t *sr, const hda_grid_t *g, uint32_t kern, int32_t ic, int32_t jc, double pz);

/** Current (live) mean elevation of cell k, NaN when it has no hit. */
float hda_sr_cell_mean(const hda_sr_t *sr, uint32_t k);

/** DEM from the accumulators, PSF normalisation and inverse filter. */
int hda_sr_finish(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg);

/**
 * out = PSF * in over the cells of g (separable form psf_s, psf_u, psf_v of sr; cells outside g
 * count 0), on the 2 x 2 coarse lattice and interpolated when sr->psf_coarse and the grid allows.
 * work: HDA_DEM_MAX_CELLS floats (a scratch array); in, out and work distinct.
 */
void hda_sr_convolve(const hda_sr_t *sr, const hda_grid_t *g, const float *in, float *out, float *work);

/**
 * out = PSF * (1 on every cell of g) from the factors' sums over the grid, without a convolution:
 * HDA_OK on the coarse path (the same values as hda_sr_convolve of a field of ones, to float
 * rounding), else HDA_ERR_SR_PARAM and out untouched.
 */
int hda_sr_convolve_ones(const hda_sr_t *sr, const hda_grid_t *g, float *out, float *work);

/**
 * The finish in rounds over parts (hda_finish_begin .. end; hda_sr_finish is them on one core).
 * hda_sr_fin_fits: 1 when the per-part work space of nparts fits one scratch array whatever the
 * PSF (nparts 1 always fits). hda_sr_fin_begin opens the rounds; each round every part p < nparts
 * runs hda_sr_fin_work, then one core hda_sr_fin_step: 1 when another round follows, 0 when done
 * (the result in sr->fin.status: HDA_OK or HDA_ERR_DEM_EMPTY). Arguments are the caller's (hda.c)
 * to check.
 */
int hda_sr_fin_fits(const hda_grid_t *g, uint32_t nparts);
void hda_sr_fin_begin(hda_sr_t *sr, uint32_t nparts);
void hda_sr_fin_work(hda_sr_t *sr, const hda_sr_cfg_t *cfg, const hda_grid_t *g, uint32_t part, uint32_t nparts);
int hda_sr_fin_step(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg);
/** 1 while rounds of the finish remain (hda_sr_fin_step has not returned 0). */
int hda_sr_fin_step_more(const hda_sr_t *sr);

/** Van Cittert inverse filter of dem_raw into dem with the estimated PSF. */
int hda_sr_inverse_filter(hda_sr_t *sr, const hda_grid_t *g, const hda_sr_cfg_t *cfg);

#endif
