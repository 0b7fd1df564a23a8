/**
 * @file hda.h
 * @brief Public frame-by-frame API of the hda flight library: flash lidar
 *        multi-frame super-resolution and hazard avoidance.
 *
 * Usage:
 *     static hda_ctx_t ctx;               // caller-owned, sizeof(hda_ctx_t) is the budget
 *     hda_config_t cfg; hda_config_default(&cfg); ... fill sensor and grid ...
 *     hda_init(&ctx, &cfg);
 *     for each frame: hda_push_frame(&ctx, &frame, &fres);   // register, back-project
 *     hda_finish_dem(&ctx);                                   // PSF + inverse filter
 *     hda_run_haa(&ctx, &params, &hres);                      // classification, sites
 *     hda_dem(&ctx), hda_confidence(&ctx), hda_class_map(&ctx) ...
 *     hda_reset(&ctx);                                        // next map, same config
 *
 * Every function returns an hda_status_t (0 = HDA_OK, negative = error) and
 * checks all its arguments; a failed call leaves the context unchanged unless
 * its description says otherwise. No function allocates memory, recurses or
 * performs I/O. Not thread-safe: one context per thread.
 */
#ifndef HDA_H
#define HDA_H

#include <stddef.h>
#include <stdint.h>

#include "hda/hda_limits.h"
#include "hda/hda_status.h"
#include "hda/hda_geom.h"
#include "hda/hda_grid.h"
#include "hda/hda_sensor.h"
#include "hda/hda_sr.h"
#include "hda/hda_reg.h"
#include "hda/hda_haa.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HDA_VERSION_MAJOR 0
#define HDA_VERSION_MINOR 1

/** Whole configuration of one map. */
typedef struct hda_config {
    hda_sensor_cfg_t sensor; /**< FPA geometry and range limits */
    hda_grid_t grid;         /**< DEM grid in L */
    hda_sr_cfg_t sr;         /**< back-projection, outliers, inverse filter */
    hda_reg_cfg_t reg;       /**< registration */
} hda_config_t;

/** One lidar frame. range and flags are cols*rows, row-major (index v*cols + u). */
typedef struct hda_frame {
    uint32_t number;      /**< frame number, strictly increasing within a map */
    double time_s;        /**< time tag, s, strictly increasing within a map */
    uint32_t cols, rows;  /**< must equal the configured FPA */
    const float *range;   /**< range per pixel, m; 0 (or non-finite) = no return */
    const uint8_t *flags; /**< HDA_PIX_* per pixel, or NULL when none is known bad */
    hda_pose_t prior;     /**< navigation prior of the sensor pose in L */
} hda_frame_t;

/** Result of one hda_push_frame. */
typedef struct hda_frame_result {
    uint32_t number;          /**< frame number echoed */
    hda_pose_t pose;          /**< registered pose (the prior when not registered; the prediction when
                                   there was too little map) */
    double cov[36];           /**< 6x6 covariance of (rotation vector, translation) in L, rad/m (0 for an
                                   anchor; the prediction's when there was too little map) */
    uint32_t reg_status;      /**< hda_reg_status_t */
    uint32_t degenerate_dirs; /**< number of unconstrained directions kept at the prior */
    uint32_t iterations;      /**< Gauss-Newton iterations, all levels */
    double residual_rms_m;    /**< RMS of the inlier elevation residuals after registration */
    double inlier_frac;       /**< fraction of registration samples within the Huber threshold */
    double correction_m;      /**< |translation| of the registered pose minus the prior */
    double correction_rad;    /**< rotation angle between registered pose and prior */
    uint32_t px_used;         /**< pixels back-projected */
    uint32_t px_flagged;      /**< pixels flagged bad by the sensor */
    uint32_t px_no_return;    /**< range 0, non-finite or outside [range_min, range_max] */
    uint32_t px_off_dem;      /**< footprint wholly outside the DEM */
    uint32_t px_outlier;      /**< rejected as outliers against the map */
    uint32_t px_coarse;       /**< footprint wider than HDA_SR_MAX_FOOTPRINT_CELLS: not used */
    uint32_t cells_hit;       /**< cell hits added */
} hda_frame_result_t;

/** Level-0 capacity of the registration template, in template cells: the template's cells are
 *  blocks of k x k DEM cells (k >= 2 at the largest grid), register.c. */
#define HDA_REG_TMPL_CELLS ((HDA_DEM_MAX_CELLS) / 4)
/** One template with its coarser levels (1/4 + 1/16 + ... < 1/3 of level 0). */
#define HDA_REG_TMPL_TOTAL ((HDA_REG_TMPL_CELLS) + (HDA_REG_TMPL_CELLS) / 3 + 8)

/** Geometry of one registration template (its pyramid levels included). */
typedef struct hda_reg_tmpl_geom {
    uint32_t block;                           /**< k: DEM cells per template cell side */
    uint32_t half;                            /**< half-width of the box, in template cells */
    uint32_t levels;                          /**< pyramid levels built */
    uint32_t off[HDA_REG_MAX_LEVELS];         /**< offset of each level in the template array */
    uint32_t rows[HDA_REG_MAX_LEVELS];
    uint32_t cols[HDA_REG_MAX_LEVELS];
} hda_reg_tmpl_geom_t;

/**
 * Registration work memory, used only while frames are accumulated. It overlays the inverse
 * filter's work arrays (hda_sr_t.scratch), which are used only after the last frame: hda.c,
 * docs/architecture.md (memory by phase). Members of 4-byte alignment at most, like the floats
 * it overlays.
 */
typedef struct hda_reg_work {
    float tmpl[2][HDA_REG_TMPL_TOTAL];        /**< front (in use) and back (being refreshed) templates */
    float bsum[HDA_REG_TMPL_CELLS];           /**< per block of the refresh: sum of the live cells' means */
    float bn[HDA_REG_TMPL_CELLS];             /**< per block: live cells (exact in float) */
    /* per part (hda_push_work): */
    float colsum[HDA_MAX_PARTS][HDA_DEM_MAX_COLS]; /**< box pass: column sums of bsum */
    float racc[HDA_MAX_PARTS][HDA_DEM_MAX_COLS];   /**< block pass: per DEM column, sum of the live means of the block row's rows */
    float rn[HDA_MAX_PARTS][HDA_DEM_MAX_COLS];     /**< block pass: per DEM column, live cells in them */
    float coln[HDA_MAX_PARTS][HDA_DEM_MAX_COLS];   /**< box pass: column sums of bn */
    uint32_t pix[HDA_REG_MAX_LEVELS][HDA_FPA_MAX_PIXELS]; /**< this frame's samples per level */
    uint8_t valid[HDA_FPA_MAX_PIXELS];        /**< this frame: 1 where the pixel carries a usable range */
    uint32_t npix[HDA_REG_MAX_LEVELS];
} hda_reg_work_t;

/** Normal equations of a registration step (register.c): H (6 x 6), b, the weighted residual sum,
 *  the samples used and the inliers among them. */
typedef struct hda_reg_ne {
    double H[36];
    double b[6];
    double rss;
    uint32_t n;
    uint32_t inliers;
} hda_reg_ne_t;

/** The samples of a Gauss-Newton step are summed in this many blocks, each on its own, then in block
 *  order: the same bits whatever the parts that take the blocks (hda_push_work). */
#define HDA_REG_BLOCKS 16

/** State of a frame's Gauss-Newton iterations between its steps (register.c). */
typedef struct hda_reg_gn {
    uint32_t active;                          /**< 1 while steps are to run */
    uint32_t level, iter, total;              /**< level, iteration within it, iterations so far */
    int32_t converged;                        /**< the current level converged */
    int32_t result;                           /**< 1 converged, 0 not, -1 failed (when active is 0) */
    double scale;                             /**< rotation scale of the step (mean range) */
    double last_step;                         /**< length of the level's last step */
    double dev[6];                            /**< deviation from the prediction so far */
    double pinfo[36];                         /**< the prediction's information */
    hda_pose_t cur;                           /**< the pose being refined */
    hda_reg_ne_t ne;                          /**< the last step's normal equations */
    hda_reg_ne_t block[HDA_REG_BLOCKS];       /**< their sums per block of samples */
} hda_reg_gn_t;

/** Registration state kept between frames (small: the template lives in hda_reg_work_t). */
typedef struct hda_reg {
    hda_reg_tmpl_geom_t geom[2];              /**< geometry of tmpl[0], tmpl[1] */
    uint32_t front;                           /**< index of the template in use */
    uint32_t ready;                           /**< 1 when the front template holds a map */
    uint32_t stage;                           /**< refresh of the back template: 0 blocks, 1 box, 2 pyramid */
    uint32_t cursor;                          /**< next template row of blocks (stage 0) or of the box (stage 1); pyramid levels done (stage 2) */
    uint32_t rf_stage, rf_a, rf_b;            /**< the refresh's chunk in progress: rows rf_a .. rf_b - 1 of rf_stage */
    uint32_t rf_budget;                       /**< work left to this frame's refresh */
    uint32_t rf_units;                        /**< work done by it */
    uint32_t rf_live[HDA_MAX_PARTS];          /**< live cells of the chunk's block rows, per part */
    uint32_t live_cells;                      /**< live DEM cells (>= min_hits hits) in the front template's pass */
    uint32_t live_acc;                        /**< live DEM cells counted so far by the pass in progress */
    double footprint_m;                       /**< pixel footprint at the last frame's mean range, m */
    hda_vec3_t last_dw, last_dt;              /**< last frame's correction (rotation vector, translation) */
    double last_cov[36];                      /**< covariance of the last correction (rad, m; 0 at the anchor) */
    double last_time_s;                       /**< time of the last registered (or anchor) frame */
    uint32_t have_last;
    hda_reg_gn_t gn;                          /**< the frame's Gauss-Newton iterations in progress */
} hda_reg_t;

/** Map life cycle. */
typedef enum hda_state {
    HDA_STATE_EMPTY = 1,     /**< initialised, no frame yet */
    HDA_STATE_ACCUM = 2,     /**< frames being accumulated */
    HDA_STATE_FINISHED = 3,  /**< DEM finished (filtered); HAA may run */
    HDA_STATE_HAA_DONE = 4,  /**< classification map and sites available */
    HDA_STATE_FRAME = 5,     /**< between hda_push_begin and hda_push_end */
    HDA_STATE_FINISHING = 6  /**< between hda_finish_begin and hda_finish_end */
} hda_state_t;

/** The whole state of the library. Declare it static; never copy it. */

/** The part of a finished map's quality that no HAA parameter changes (docs/algorithms.md, "Operating point
 *  from a detection requirement"), measured once by hda_finish_dem
 *  (hda_sr_quality_measure) so that hda_run_haa only derives from it (hda_sr_quality_derive). */
typedef struct hda_map_quality {
    uint32_t valid;           /**< 1: measured on the map now in the context */
    uint32_t filtered;        /**< 1: the inverse filter changed the map (resp = H G), 0: resp = H */
    uint32_t side;            /**< side of resp, odd */
    uint32_t stride;          /**< the histograms take every stride-th row and column */
    double psf_peak;          /**< as in hda_haa_mapq_t */
    double noise_gain;        /**< as in hda_haa_mapq_t */
    double edge[HDA_HAA_EDGE_N]; /**< as in hda_haa_mapq_t */
    float resp[HDA_SR_QUALITY_MAX_SIDE * HDA_SR_QUALITY_MAX_SIDE]; /**< the DEM's impulse response, centred */
    uint32_t n_one;           /**< sampled cells with data and one hit */
    uint32_t hist[HDA_HAA_NOISE_HCLASSES][HDA_HAA_NOISE_BINS]; /**< sampled cells with >= 2 hits, by class */
    uint32_t cnt[HDA_HAA_NOISE_HCLASSES];  /**< cells of each class */
    double sum2[HDA_HAA_NOISE_HCLASSES];   /**< sum of their standard errors squared, m^2 (in cell order) */
} hda_map_quality_t;

/** How the map frame relates to its anchor (hda_reanchor_t.status). */
typedef enum hda_reanchor_status {
    HDA_REANCHOR_NONE = 0,     /**< no finished map yet */
    HDA_REANCHOR_PRIOR = 1,    /**< not re-registered (registration off, the anchor frame saw no map, or its
                                    re-registration did not converge): the map frame is taken as the anchor's
                                    prior, anchor_map = anchor_prior */
    HDA_REANCHOR_DONE = 2      /**< the anchor frame was re-registered against the finished map: anchor_map is
                                    where the map holds it */
} hda_reanchor_status_t;

/**
 * The start-up offset (docs/algorithms.md, Registration, "Re-anchoring"). The map frame is meant to be the
 * navigation frame L as the first frame's prior P_0 puts it, but the first frames register against a map
 * of one or a few noisy frames, and the map the later frames follow is held a few centimetres off frame 0.
 * At the finish the kept anchor frame is registered once more, against the finished map: Q_0, where the
 * map holds frame 0. The map frame then relates to L by D = P_0 Q_0^-1 (x_L = D x_map), which
 * hda_reanchor_pose / hda_reanchor_point apply to the map's poses and sites.
 */
typedef struct hda_reanchor {
    uint32_t status;          /**< hda_reanchor_status_t */
    uint32_t reg_status;      /**< hda_reg_status_t of the re-registration (HDA_REG_PRIOR_USED when none ran) */
    uint32_t number;          /**< the anchor frame's number */
    uint32_t iterations;      /**< Gauss-Newton iterations of the re-registration */
    hda_pose_t anchor_prior;  /**< P_0: the anchor frame's navigation prior, in L */
    hda_pose_t anchor_map;    /**< Q_0: the anchor frame's pose in the map frame */
    double offset_m;          /**< distance between the ground points Q_0 and P_0 give the anchor frame's central
                                   pixel at its mean range: the map's offset where frame 0 saw it, m */
    double offset_rad;        /**< rotation angle between Q_0 and P_0, rad */
    double residual_rms_m;    /**< the re-registration's inlier residual RMS, m */
    double inlier_frac;       /**< its inlier fraction */
    double cov[36];           /**< covariance of Q_0 (rotation vector, translation), as hda_frame_result_t.cov */
} hda_reanchor_t;

/** The map's first frame, kept for its re-registration at the finish (fixed memory: one FPA of ranges). */
typedef struct hda_anchor_frame {
    uint32_t kept;            /**< 1: holds the first frame of the map now in the context */
    uint32_t has_flags;       /**< 1: flags[] holds the frame's pixel flags */
    uint32_t number;
    double time_s;
    hda_pose_t prior;
    float range[HDA_FPA_MAX_PIXELS];
    uint8_t flags[HDA_FPA_MAX_PIXELS];
} hda_anchor_frame_t;

typedef struct hda_ctx {
    uint32_t magic;                           /**< HDA_CTX_MAGIC after hda_init */
    uint32_t state;                           /**< hda_state_t */
    hda_config_t cfg;
    hda_sensor_t sensor;
    uint32_t frames;                          /**< frames accepted into this map */
    uint32_t last_number;
    double last_time_s;
    hda_sr_t sr;
    hda_reg_t reg;
    hda_haa_work_t haa;
    uint8_t class_map[HDA_DEM_MAX_CELLS];
    uint8_t safe_map[HDA_DEM_MAX_CELLS];
    hda_haa_result_t haa_result;
    hda_map_quality_t mapm;                      /**< the finished map's measured quality (hda_finish_dem) */
    hda_anchor_frame_t anchor;                /**< the map's first frame (hda_push_begin), for the re-anchoring */
    hda_reanchor_t reanchor;                  /**< the map frame against its anchor (hda_finish_begin) */
    /* the frame between hda_push_begin and hda_push_end */
    const hda_frame_t *part_frame;            /**< the frame */
    uint32_t part_n;                          /**< parts it is split over */
    uint32_t part_bp;                         /**< 1: it is back-projected */
    uint32_t part_stage;                      /**< its round (hda.c) */
    hda_frame_result_t part_res;              /**< its result so far */
} hda_ctx_t;

#define HDA_CTX_MAGIC 0x48444131u /* "HDA1" */

/** Defaults for every field; sensor and grid must still be set by the caller. */
void hda_config_default(hda_config_t *cfg);

/** Validate cfg (each invalid field gives its own code) and initialise ctx. */
int hda_init(hda_ctx_t *ctx, const hda_config_t *cfg);

/** Clear the map (accumulators, DEM, maps), keep the configuration. */
int hda_reset(hda_ctx_t *ctx);

/** Register, back-project and update confidence for one frame. res may not be NULL.
 *  The same as hda_push_begin / hda_push_work / hda_push_step / hda_push_end with one part. */
int hda_push_frame(hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res);

/** hda_push_step: another round of hda_push_work follows. */
#define HDA_PUSH_MORE 1
/** Most rounds of a frame: max_iter steps on each registration level, the pixel pass, the cells,
 *  and the template refresh's chunks (one of blocks, one of the box, one per pyramid level). */
#define HDA_PUSH_MAX_STEPS ((HDA_REG_MAX_ITER) * (HDA_REG_MAX_LEVELS) + 4 + (HDA_REG_MAX_LEVELS))

/**
 * hda_push_frame in rounds, so that a caller with several cores (a GR740 has 4) can split a frame
 * over n of them without the library owning a thread:
 *
 *     if (hda_push_begin(&ctx, &frame, n, &fres) == HDA_OK) {   // one core: checks, prediction
 *         do {
 *             on each core p < n: hda_push_work(&ctx, p, n);   // this round's share
 *             wait until all n have returned;                   // the caller's barrier
 *         } while (hda_push_step(&ctx) == HDA_PUSH_MORE);       // one core, between the rounds
 *         st = hda_push_end(&ctx, &fres);                       // one core: tallies, template refresh
 *     }
 *
 * The rounds: each Gauss-Newton step of registration (its samples in HDA_REG_BLOCKS blocks, part p
 * taking blocks p, p + n, ...), the back-projection's pixel pass (zone rows of the FPA), its cell
 * updates (stripes of HDA_SR_STRIPE_ROWS DEM rows), the registration template's refresh (its rows). The map, the pose and the result are bit for bit
 * those of hda_push_frame, whatever n (1 .. HDA_MAX_PARTS). The frame's arrays must stay unchanged
 * until hda_push_end. hda_push_begin returns HDA_OK when the rounds are to run (the context is then
 * in HDA_STATE_FRAME until hda_push_end), else the error of hda_push_frame, and nothing is opened.
 * hda_push_step returns HDA_PUSH_MORE or HDA_OK (then call hda_push_end). HDA_ERR_STATE outside a
 * frame (and hda_push_end before the last round), HDA_ERR_PART for a part or part count that does
 * not fit. docs/algorithms.md, Parts.
 */
int hda_push_begin(hda_ctx_t *ctx, const hda_frame_t *frame, uint32_t nparts, hda_frame_result_t *res);
int hda_push_work(hda_ctx_t *ctx, uint32_t part, uint32_t nparts);
int hda_push_step(hda_ctx_t *ctx);
int hda_push_end(hda_ctx_t *ctx, hda_frame_result_t *res);

/** Build the DEM from the accumulators, estimate the PSF, apply the inverse filter.
 *  The same as hda_finish_begin / hda_finish_work / hda_finish_step / hda_finish_end with one part. */
int hda_finish_dem(hda_ctx_t *ctx);

/**
 * hda_finish_dem in rounds over n cores, as the push rounds above (no thread in the library):
 *
 *     if (hda_finish_begin(&ctx, n) == HDA_OK) {            // one core: checks
 *         do {
 *             on each core p < n: hda_finish_work(&ctx, p, n);
 *             wait until all n have returned;               // the caller's barrier
 *         } while (hda_finish_step(&ctx) == HDA_PUSH_MORE);  // one core: PSF, plans
 *         st = hda_finish_end(&ctx);                        // hda_finish_dem's status
 *     }
 *
 * The rounds: the mean DEM WZ/W, the filter's mask (or the copy of an unfiltered map) and each Van
 * Cittert step (cells, part p taking the p-th of n contiguous ranges), each convolution's passes
 * (lattice rows, interpolated rows: the p-th of n contiguous ranges of rows), the same for the rock
 * gain's patch. The PSF's estimate (normalisation, separable form, transfer tail) runs in
 * hda_finish_step. DEM, PSF and rock gain are bit for bit those of hda_finish_dem whatever n
 * (1 .. HDA_MAX_PARTS; docs/algorithms.md, Parts). hda_finish_begin: HDA_ERR_STATE unless frames
 * were accumulated (HDA_STATE_ACCUM), HDA_ERR_PART for a part count outside [1, HDA_MAX_PARTS] or
 * whose per-part row buffers do not fit a scratch array (small -D capacities only); on HDA_OK
 * the context is in HDA_STATE_FINISHING until hda_finish_end. hda_finish_step returns
 * HDA_PUSH_MORE or HDA_OK (then call hda_finish_end); hda_finish_end returns HDA_OK (state
 * HDA_STATE_FINISHED) or HDA_ERR_DEM_EMPTY (a map without data: HDA_STATE_ACCUM again, as
 * hda_finish_dem leaves it), HDA_ERR_STATE before the last round. hda_finish_work: HDA_ERR_PART for
 * a part or count other than begin's. Any of them HDA_ERR_STATE outside the rounds.
 */
int hda_finish_begin(hda_ctx_t *ctx, uint32_t nparts);
int hda_finish_work(hda_ctx_t *ctx, uint32_t part, uint32_t nparts);
int hda_finish_step(hda_ctx_t *ctx);
int hda_finish_end(hda_ctx_t *ctx);

/** Load an external DEM of rows x cols cells, row-major (and confidence, NULL = full), in place of the
 *  accumulated one. rows and cols must each equal the configured grid's (HDA_ERR_DEM_SHAPE otherwise:
 *  a 64 x 256 DEM is not a 128 x 128 one). */
int hda_load_dem(hda_ctx_t *ctx, const float *dem, const uint16_t *hits, uint32_t rows, uint32_t cols);

/** Run the hazard avoidance algorithm on the finished DEM. */
int hda_run_haa(hda_ctx_t *ctx, const hda_haa_params_t *params, hda_haa_result_t *res);

/** The map frame against its anchor (hda_reanchor_t), measured at the start of the finish. HDA_ERR_STATE
 *  before hda_finish_dem (or after hda_load_dem: status HDA_REANCHOR_NONE). */
int hda_reanchor_result(const hda_ctx_t *ctx, hda_reanchor_t *out);
/** A pose of the map frame (a frame's registered pose) in L: *out = D *in, D = P_0 Q_0^-1. in == out allowed. */
int hda_reanchor_pose(const hda_reanchor_t *ra, const hda_pose_t *in, hda_pose_t *out);
/** A point of the map frame (a site, a DEM cell) in L: *out = D in. */
int hda_reanchor_point(const hda_reanchor_t *ra, hda_vec3_t in, hda_vec3_t *out);

/** Read-only accessors; NULL when ctx is not initialised. Arrays are rows*cols. */
const float *hda_dem(const hda_ctx_t *ctx);
const float *hda_dem_raw(const hda_ctx_t *ctx);
const uint16_t *hda_confidence(const hda_ctx_t *ctx);
const uint8_t *hda_class_map(const hda_ctx_t *ctx);
const uint8_t *hda_safe_map(const hda_ctx_t *ctx);
/** PSF: HDA_PSF_MAX_SIDE^2 floats centred at [HDA_PSF_MAX_HALF][HDA_PSF_MAX_HALF]; *half_width its extent. */
const float *hda_psf(const hda_ctx_t *ctx, uint32_t *half_width);
const hda_grid_t *hda_get_grid(const hda_ctx_t *ctx);
/** Peak the finished DEM keeps of a reference rock (HDA_SR_REF_ROCK_RADIUS_M), (0, 1]; 1 before
 *  hda_finish_dem or after hda_load_dem; 0 when ctx is not initialised. */
double hda_rock_gain(const hda_ctx_t *ctx);

/** sizeof(hda_ctx_t), for bindings that allocate the context themselves. */
size_t hda_ctx_size(void);
/** sizeof of the public structs, for bindings to check their mirrors. */
size_t hda_config_size(void);
size_t hda_frame_size(void);
size_t hda_frame_result_size(void);
size_t hda_reanchor_size(void);
/** Side of the PSF array returned by hda_psf (HDA_PSF_MAX_SIDE). */
size_t hda_psf_side(void);

#ifdef __cplusplus
}
#endif

#endif /* HDA_H */
