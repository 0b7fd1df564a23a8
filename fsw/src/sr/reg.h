/* Internal interface of the registration stage (fsw/src/sr/register.c). */
#ifndef HDA_REG_INTERNAL_H
#define HDA_REG_INTERNAL_H

#include "hda/hda.h"

/** Validate the registration configuration: HDA_OK or HDA_ERR_REG_PARAM. */
int hda_reg_check_cfg(const hda_reg_cfg_t *cfg);

/** Forget the pyramid and the last correction. */
void hda_reg_clear(hda_reg_t *reg);

/**
 * Register frame against the map of ctx. On return *pose is the pose to
 * back-project with (registered, the prior, or the prediction when there is
 * too little map under the frame), and the registration fields of res are
 * filled. Returns HDA_OK whenever *pose is usable (also when the
 * status is HDA_REG_NOT_CONVERGED: the prior is used), or an argument error.
 */
int hda_reg_register(hda_ctx_t *ctx, const hda_frame_t *frame, hda_pose_t *pose, hda_frame_result_t *res);

#endif
