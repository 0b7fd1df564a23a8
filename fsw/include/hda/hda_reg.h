/**
 * @file hda_reg.h
 * @brief 6-DoF registration of a frame against the accumulated DEM (modified
 *        Lucas-Kanade / Gauss-Newton with robust weights, coarse to fine).
 */
#ifndef HDA_REG_H
#define HDA_REG_H

#include <stdint.h>
#include "hda/hda_limits.h"
#include "hda/hda_geom.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Registration status of a frame. */
typedef enum hda_reg_status {
    HDA_REG_PRIOR_USED = 0,    /**< not registered, back-projected: anchor frame, disabled, or too little map
                                    (the map under the frame too thin to register against; then on the
                                    prediction, the prior plus the last registered correction) */
    HDA_REG_CONVERGED = 1,     /**< converged in all six directions */
    HDA_REG_DEGENERATE = 2,    /**< converged; unconstrained directions kept at the prior */
    HDA_REG_NOT_CONVERGED = 3  /**< failed (on enough map, or off the map); the prior is reported, the
                                    frame is not back-projected */
} hda_reg_status_t;

typedef struct hda_reg_cfg {
    uint32_t enable;          /**< 0 = use the prior pose for every frame */
    uint32_t anchor_frames;   /**< first frames back-projected on the prior, >= 1 */
    uint32_t min_hits;        /**< DEM cells with fewer hits are not used as template (nor count as
                                   registrable map: too little map, docs/algorithms.md) */
    uint32_t levels;          /**< pyramid levels, 1..HDA_REG_MAX_LEVELS */
    uint32_t max_iter;        /**< Gauss-Newton iterations per level, 1..HDA_REG_MAX_ITER */
    uint32_t pixel_stride;    /**< use every n-th pixel in each direction at the finest level */
    double tol_rot_rad;       /**< convergence: rotation increment below this */
    double tol_trans_m;       /**< convergence: translation increment below this */
    double huber_k_m;         /**< Huber threshold of the elevation residual, m */
    double degeneracy_ratio;  /**< eigenvalue / largest below this: direction unconstrained */
    double max_correction_m;  /**< larger total correction from the prior: not converged */
    double max_correction_rad;/**< same for rotation */
    double min_inlier_frac;   /**< fewer inliers: not converged */
    double pred_rw_m;         /**< growth of the prediction's position 1-sigma (navigation random walk), m/sqrt(s) */
    double pred_rw_rad;       /**< growth of the prediction's attitude 1-sigma, rad/sqrt(s) */
    double noise_sigma_m;     /**< 1-sigma of an elevation residual (range noise), m */
} hda_reg_cfg_t;

#ifdef __cplusplus
}
#endif

#endif /* HDA_REG_H */
