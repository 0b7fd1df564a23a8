/* Message descriptions as data (docs/icd.md section 4): each body is a list of fields, in wire
 * order, each a wire type and the member of the C structure it comes from. The C codec
 * (msg.c: encode, decode and the length) walks these tables; the Python codec
 * (sil/link/msg.py) is checked against this file by tests/python/test_link_codecs.py, so that the
 * two cannot drift. Types: U32 (uint32_t), F64 (double), big-endian on the wire.
 *
 * X(type, member) - member as written after "s." for the message's structure s. */
#ifndef HDA_LINK_MSG_DESC_H
#define HDA_LINK_MSG_DESC_H

/* CONFIGURE (0x100): hda_config_t */
#define HDA_MSG_CONFIG_FIELDS(X) \
    X(U32, sensor.cols) \
    X(U32, sensor.rows) \
    X(F64, sensor.f) \
    X(F64, sensor.cx) \
    X(F64, sensor.cy) \
    X(F64, sensor.range_min) \
    X(F64, sensor.range_max) \
    X(F64, sensor.beam_sigma_px) \
    X(F64, grid.x0) \
    X(F64, grid.y0) \
    X(F64, grid.cell) \
    X(U32, grid.rows) \
    X(U32, grid.cols) \
    X(U32, sr.outlier_min_hits) \
    X(F64, sr.outlier_abs_m) \
    X(F64, sr.outlier_k_sigma) \
    X(F64, sr.min_weight) \
    X(F64, sr.footprint_scale) \
    X(U32, sr.filter_iters) \
    X(F64, sr.filter_gain) \
    X(U32, sr.filter_min_hits) \
    X(F64, sr.res_weight_power) \
    X(U32, reg.enable) \
    X(U32, reg.anchor_frames) \
    X(U32, reg.min_hits) \
    X(U32, reg.levels) \
    X(U32, reg.max_iter) \
    X(U32, reg.pixel_stride) \
    X(F64, reg.tol_rot_rad) \
    X(F64, reg.tol_trans_m) \
    X(F64, reg.huber_k_m) \
    X(F64, reg.degeneracy_ratio) \
    X(F64, reg.max_correction_m) \
    X(F64, reg.max_correction_rad) \
    X(F64, reg.min_inlier_frac) \
    X(F64, reg.pred_rw_m) \
    X(F64, reg.pred_rw_rad) \
    X(F64, reg.noise_sigma_m)

/* RUN_HAA (0x104): hda_haa_params_t */
#define HDA_MSG_HAA_FIELDS(X) \
    X(F64, radius_m) \
    X(F64, h_tol_m) \
    X(F64, slope_tol_rad) \
    X(U32, c_req) \
    X(U32, step) \
    X(F64, margin_m) \
    X(F64, vehicle_pos.x) \
    X(F64, vehicle_pos.y) \
    X(F64, vehicle_pos.z) \
    X(F64, vehicle_att.w) \
    X(F64, vehicle_att.x) \
    X(F64, vehicle_att.y) \
    X(F64, vehicle_att.z) \
    X(F64, divert_max_m) \
    X(F64, w_rough) \
    X(F64, w_slope) \
    X(F64, w_margin) \
    X(F64, w_divert) \
    X(U32, n_sites) \
    X(U32, h_tol_psf)

#endif
