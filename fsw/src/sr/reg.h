/* Internal interface of the registration stage (fsw/src/sr/register.c). */
#ifndef HDA_REG_INTERNAL_H
#define HDA_REG_INTERNAL_H

#include "hda/hda.h"

/** Read-only view of the accumulated map that registration works on. */
typedef struct hda_reg_map {
    const hda_grid_t *grid;
    const float *w;        /**< sum of back-projection weights per DEM cell */
    const float *wz;       /**< sum of weight * elevation */
    const uint16_t *hits;  /**< accepted hits */
} hda_reg_map_t;

/** Everything registration reads besides its own state: configuration, sensor, map, map age. */
typedef struct hda_reg_env {
    const hda_reg_cfg_t *cfg;
    const hda_sensor_t *sensor;
    hda_reg_map_t map;
    uint32_t frames;       /**< frames already in the map */
    double last_time_s;    /**< time tag of the last frame in the map */
    uint32_t finest_only;  /**< 1: Gauss-Newton on the finest level only (the re-anchoring, hda.c); 0: coarse to fine */
} hda_reg_env_t;

/** Validate the registration configuration: HDA_OK or HDA_ERR_REG_PARAM. */
int hda_reg_check_cfg(const hda_reg_cfg_t *cfg);

/** Forget the templates, the refresh in progress and the last correction. */
void hda_reg_clear(hda_reg_t *reg);

/**
 * Register frame against the map. On return *pose is the pose to back-project with (registered,
 * the prior, or the prediction when there is too little map under the frame), and the
 * registration fields of res are filled. Returns HDA_OK whenever *pose is usable (also when the
 * status is HDA_REG_NOT_CONVERGED: the prior is used). work is the registration work memory
 * (templates and this frame's samples), which must persist between frames.
 */
int hda_reg_register(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, const hda_frame_t *frame,
                     hda_pose_t *pose, hda_frame_result_t *res);

/**
 * hda_reg_register in steps, for a frame split over parts: hda_reg_begin (everything before the
 * Gauss-Newton iterations; on return reg->gn.active says whether they follow), then while active:
 * hda_reg_gn_work on every part (the blocks b = part, part + nparts, ... of HDA_REG_BLOCKS) and
 * hda_reg_gn_step on one (adds the blocks in block order and takes the step: 1 when another step
 * follows), then hda_reg_end (covariance and acceptance). The result does not depend on nparts.
 */
int hda_reg_begin(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, const hda_frame_t *frame,
                  hda_pose_t *pose, hda_frame_result_t *res);
void hda_reg_gn_work(const hda_reg_t *reg, hda_reg_gn_t *gn, const hda_reg_work_t *work, const hda_reg_env_t *env,
                     const hda_frame_t *frame, uint32_t part, uint32_t nparts);
int hda_reg_gn_step(hda_reg_gn_t *gn, const hda_reg_env_t *env);
int hda_reg_end(hda_reg_t *reg, const hda_reg_env_t *env, const hda_frame_t *frame, hda_pose_t *pose,
                hda_frame_result_t *res);

/**
 * Refresh the registration template after a frame was back-projected: at most
 * HDA_REG_REFRESH_UNITS DEM cells of work (the whole first pass right after the anchor frame).
 * Returns the number of work units done (0 when registration is off).
 */
uint32_t hda_reg_refresh(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env);

/**
 * hda_reg_refresh in chunks, for a frame split over parts: hda_reg_refresh_begin (0: nothing to do),
 * then while hda_reg_refresh_plan returns 1 (a chunk of rows is planned: of blocks, of the box, or of
 * a pyramid level; the swap is done by the plan itself): hda_reg_refresh_work on every part (rows rf_a + part, + nparts, ...;
 * *live gets the live cells of its block rows: pass &reg->rf_live[part]), then
 * hda_reg_refresh_commit. The template does not depend on nparts.
 */
int hda_reg_refresh_begin(hda_reg_t *reg, const hda_reg_env_t *env);
int hda_reg_refresh_plan(hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env);
void hda_reg_refresh_work(const hda_reg_t *reg, hda_reg_work_t *work, const hda_reg_env_t *env, uint32_t part,
                          uint32_t nparts, uint32_t *live);
void hda_reg_refresh_commit(hda_reg_t *reg, uint32_t nparts);

#endif
