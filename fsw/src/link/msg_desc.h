/* Message descriptions as data (docs/icd.md section 4): each body is a list of fields, in wire
 * order. The C codecs (msg.c for the flight side, ground/msg_ground.c for the ground side) walk
 * these lists: encode, decode and the lengths (HDA_MSG_*_LEN, msg.h) all come from them. The Python
 * codec (sil/link/msg.py) is checked against this file by tests/python/test_link_codecs.py, so that
 * the two cannot drift.
 *
 * A list is HDA_MSG_<NAME>_FIELDS(X, V, R), entries:
 *   X(type, member)     one field, member as written after "s." for the message's structure s;
 *   V(type, member, n)  n consecutive fields of one type from the array s.member[0 .. n-1];
 *   R(type)             a reserved field: written 0, ignored on reading, in no structure.
 * Types (big-endian on the wire): U8, U16, U32, I32 (two's complement), U64, F32, F64 (IEEE-754
 * bit patterns). Nothing else goes in a list; the rules a decoder checks beyond the layout (value
 * ranges, the variable parts' lengths) are written in msg.c next to it. */
#ifndef HDA_LINK_MSG_DESC_H
#define HDA_LINK_MSG_DESC_H

/* Bytes on the wire of each type. */
#define HDA_WT_SIZE_U8 1u
#define HDA_WT_SIZE_U16 2u
#define HDA_WT_SIZE_U32 4u
#define HDA_WT_SIZE_I32 4u
#define HDA_WT_SIZE_U64 8u
#define HDA_WT_SIZE_F32 4u
#define HDA_WT_SIZE_F64 8u

/* Length of a list, in bytes: HDA_MSG_LEN(HDA_MSG_ACK_FIELDS). */
#define HDA_MSG_LEN_X(t, m) +HDA_WT_SIZE_##t
#define HDA_MSG_LEN_V(t, m, n) +(unsigned)(n) * HDA_WT_SIZE_##t
#define HDA_MSG_LEN_R(t) +HDA_WT_SIZE_##t
#define HDA_MSG_LEN(LIST) (0u LIST(HDA_MSG_LEN_X, HDA_MSG_LEN_V, HDA_MSG_LEN_R))

/* ------------------------------------------------------------ telecommands */

/* CONFIGURE (0x100): hda_config_t */
#define HDA_MSG_CONFIG_FIELDS(X, V, R) \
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

/* RESET (0x101): hda_msg_reset_t */
#define HDA_MSG_RESET_FIELDS(X, V, R) \
    X(U32, mode)

/* FRAME (0x102) header: hda_msg_frame_hdr_t. Then cols x nrows range samples of the format's
 * element (HDA_MSG_RANGE_FORMATS), then, when has_flags is 1, cols x nrows U8 flags. */
#define HDA_MSG_FRAME_HDR_FIELDS(X, V, R) \
    X(U32, number) \
    X(F64, time_s) \
    X(U16, cols) \
    X(U16, rows) \
    X(U16, row0) \
    X(U16, nrows) \
    X(U8, format) \
    X(U8, has_flags) \
    R(U16) \
    X(F64, range_scale) \
    X(F64, prior.t.x) \
    X(F64, prior.t.y) \
    X(F64, prior.t.z) \
    X(F64, prior.q.w) \
    X(F64, prior.q.x) \
    X(F64, prior.q.y) \
    X(F64, prior.q.z)

/* The range sample of each FRAME format: F(format id, element type). */
#define HDA_MSG_RANGE_FORMATS(F) \
    F(HDA_RANGE_U16, U16) \
    F(HDA_RANGE_U32, U32) \
    F(HDA_RANGE_F32, F32)

/* FRAME flags: one U8 per sample, after the ranges. */
#define HDA_MSG_FRAME_FLAG_TYPE U8

/* FINISH_DEM (0x103), STATUS_REQUEST (0x107), SHUTDOWN (0x108): empty bodies. */
#define HDA_MSG_EMPTY_FIELDS(X, V, R)

/* RUN_HAA (0x104): hda_haa_params_t */
#define HDA_MSG_HAA_FIELDS(X, V, R) \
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
    X(U32, h_tol_psf) \
    X(F64, clear_m)

/* LOAD_DEM (0x105) header: hda_msg_load_dem_t. Then nrows x cols cells of HDA_MSG_LOAD_DEM_CELL,
 * then, when has_hits is 1, nrows x cols of HDA_MSG_LOAD_DEM_HITS (two planes, not interleaved). */
#define HDA_MSG_LOAD_DEM_FIELDS(X, V, R) \
    X(U16, rows) \
    X(U16, cols) \
    X(U16, row0) \
    X(U16, nrows) \
    X(U8, has_hits) \
    R(U8) \
    R(U16)
#define HDA_MSG_LOAD_DEM_CELL F32
#define HDA_MSG_LOAD_DEM_HITS U16

/* MAP_REQUEST (0x106): hda_msg_map_req_t */
#define HDA_MSG_MAP_REQ_FIELDS(X, V, R) \
    X(U8, map) \
    R(U8) \
    X(U16, tile) \
    X(U32, tile_bytes)

/* ------------------------------------------------------------ telemetry */

/* ACK (0x200): hda_msg_ack_t */
#define HDA_MSG_ACK_FIELDS(X, V, R) \
    X(U16, apid) \
    X(U16, seq) \
    X(I32, status) \
    X(U32, info)

/* POSE (0x201) and SITES (0x202) begin with the status of the library call (hda_push_frame,
 * hda_run_haa): hda_msg_call_status_t. */
#define HDA_MSG_CALL_STATUS_FIELDS(X, V, R) \
    X(I32, status)

/* POSE (0x201), after the call status: hda_frame_result_t (px_coarse is not sent) */
#define HDA_MSG_POSE_FIELDS(X, V, R) \
    X(U32, number) \
    X(F64, pose.t.x) \
    X(F64, pose.t.y) \
    X(F64, pose.t.z) \
    X(F64, pose.q.w) \
    X(F64, pose.q.x) \
    X(F64, pose.q.y) \
    X(F64, pose.q.z) \
    V(F64, cov, 36) \
    X(U32, reg_status) \
    X(U32, degenerate_dirs) \
    X(U32, iterations) \
    X(F64, residual_rms_m) \
    X(F64, inlier_frac) \
    X(F64, correction_m) \
    X(F64, correction_rad) \
    X(U32, px_used) \
    X(U32, px_flagged) \
    X(U32, px_no_return) \
    X(U32, px_off_dem) \
    X(U32, px_outlier) \
    X(U32, cells_hit)

/* SITES (0x202), after the call status: the header of hda_haa_result_t (the counts, then the
 * operating point applied: every member after n_outside), then n_sites (at most HDA_MAX_SITES)
 * times HDA_MSG_SITE_FIELDS, best first */
#define HDA_MSG_SITES_FIELDS(X, V, R) \
    X(U32, n_sites) \
    X(F64, aim_x) \
    X(F64, aim_y) \
    X(U32, n_evaluated) \
    X(U32, n_safe) \
    X(U32, n_candidates) \
    X(U32, n_rock) \
    X(U32, n_hole) \
    X(U32, n_slope) \
    X(U32, n_lowconf) \
    X(U32, n_outside) \
    X(F64, h_tol_used_m) \
    X(F64, margin_used_m) \
    X(F64, slope_tol_used_rad) \
    X(F64, p_detect) \
    X(F64, ref_peak_m) \
    X(F64, sigma_dem_m) \
    X(F64, sigma_dem_p50_m) \
    X(F64, sigma_slope_rad) \
    X(U32, op_met)

/* one site of SITES: hda_haa_site_t */
#define HDA_MSG_SITE_FIELDS(X, V, R) \
    X(F64, x) \
    X(F64, y) \
    X(F64, z) \
    X(U32, row) \
    X(U32, col) \
    X(F64, slope_rad) \
    X(F64, roughness_m) \
    X(U32, margin) \
    X(F64, confidence) \
    X(F64, divert_m) \
    X(F64, score) \
    X(F64, clearance_m)

/* MAP_TILE (0x203) header: hda_msg_map_tile_t. Then nrows x cols cells of the map's element
 * (HDA_MSG_MAP_ELEMS), row-major. */
#define HDA_MSG_MAP_TILE_FIELDS(X, V, R) \
    X(U8, map) \
    X(U8, elem) \
    X(U16, tile) \
    X(U16, n_tiles) \
    X(U16, rows) \
    X(U16, cols) \
    X(U16, row0) \
    X(U16, nrows) \
    R(U16)

/* The cell of each map of the downlink: M(map id, element type). */
#define HDA_MSG_MAP_ELEMS(M) \
    M(HDA_MAP_DEM, F32) \
    M(HDA_MAP_DEM_RAW, F32) \
    M(HDA_MAP_CONF, U16) \
    M(HDA_MAP_CLASS, U8) \
    M(HDA_MAP_SAFE, U8)

/* STATUS (0x204): hda_msg_status_t. n_counters is always HDA_CNT_N (the encoder writes it, the
 * decoder requires it). */
#define HDA_MSG_STATUS_FIELDS(X, V, R) \
    X(U32, state) \
    X(U32, frames) \
    X(I32, last_error) \
    X(U16, last_error_apid) \
    X(U16, link) \
    X(U64, ctx_bytes) \
    X(U32, uptime_ms) \
    X(U32, version) \
    X(U32, n_counters) \
    R(U32) \
    V(U32, cnt, HDA_CNT_N)

/* REJECT (0x205): hda_msg_reject_t */
#define HDA_MSG_REJECT_FIELDS(X, V, R) \
    X(I32, reason) \
    X(U16, apid) \
    X(U16, seq) \
    X(U32, total)

/* ANCHOR (0x206): hda_reanchor_t, the map frame against its anchor, sent before the ACK of a FINISH_DEM
 * that succeeded */
#define HDA_MSG_ANCHOR_FIELDS(X, V, R) \
    X(U32, status) \
    X(U32, reg_status) \
    X(U32, number) \
    X(U32, iterations) \
    X(F64, anchor_prior.t.x) \
    X(F64, anchor_prior.t.y) \
    X(F64, anchor_prior.t.z) \
    X(F64, anchor_prior.q.w) \
    X(F64, anchor_prior.q.x) \
    X(F64, anchor_prior.q.y) \
    X(F64, anchor_prior.q.z) \
    X(F64, anchor_map.t.x) \
    X(F64, anchor_map.t.y) \
    X(F64, anchor_map.t.z) \
    X(F64, anchor_map.q.w) \
    X(F64, anchor_map.q.x) \
    X(F64, anchor_map.q.y) \
    X(F64, anchor_map.q.z) \
    X(F64, offset_m) \
    X(F64, offset_rad) \
    X(F64, residual_rms_m) \
    X(F64, inlier_frac) \
    V(F64, cov, 36)

#endif
