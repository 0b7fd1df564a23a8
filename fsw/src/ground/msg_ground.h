/* Ground-side message codecs (docs/icd.md section 4): the telecommand encoders and the telemetry
 * decoders, which only the ground (the harness, the tests, the fuzz harnesses) needs. They are in
 * libhda_ground.a, not in the flight library libhda.a; the flight application hda_fsw does not link
 * them (make check). Both sides walk the same descriptions (link/msg_desc.h, link/msg.c). */
#ifndef HDA_GROUND_MSG_GROUND_H
#define HDA_GROUND_MSG_GROUND_H

#include "link/msg.h"

/* telecommands out */
int hda_msg_encode_config(hda_wr_t *w, const hda_config_t *c);
int hda_msg_encode_reset(hda_wr_t *w, const hda_msg_reset_t *r);
/** The header; the caller appends the ranges and flags. */
int hda_msg_encode_frame_hdr(hda_wr_t *w, const hda_msg_frame_hdr_t *h);
int hda_msg_encode_haa(hda_wr_t *w, const hda_haa_params_t *p);
/** The header; the caller appends the cells and hits. */
int hda_msg_encode_load_dem_hdr(hda_wr_t *w, const hda_msg_load_dem_t *h);
int hda_msg_encode_map_req(hda_wr_t *w, const hda_msg_map_req_t *q);

/* telemetry in */
int hda_msg_decode_ack(const uint8_t *b, size_t n, hda_msg_ack_t *a);
int hda_msg_decode_reject(const uint8_t *b, size_t n, hda_msg_reject_t *a);
int hda_msg_decode_pose_tm(const uint8_t *b, size_t n, int32_t *status, hda_frame_result_t *r);
int hda_msg_decode_sites(const uint8_t *b, size_t n, int32_t *status, hda_haa_result_t *r);
int hda_msg_decode_anchor(const uint8_t *b, size_t n, hda_reanchor_t *r);
/** Decode the header and check the cells' length; *data points at the cells (big-endian). */
int hda_msg_decode_map_tile(const uint8_t *b, size_t n, hda_msg_map_tile_t *t, const uint8_t **data);
int hda_msg_decode_status(const uint8_t *b, size_t n, hda_msg_status_t *s);

#endif
