/* Instruction counts of the library calls, on the bare-metal port (processor-in-the-loop, issue 18).
 *
 * The image is linked with -Wl,--wrap=hda_push_frame,--wrap=hda_finish_dem,--wrap=hda_run_haa: the
 * application's calls (fsw/src/app/fsw.c, unchanged) reach the wrappers below, which read the PMU around
 * the real call and send one CALL_COUNT telemetry packet (APID HDA_APID_CALL_COUNT, docs/icd.md section 6)
 * before the application sends the call's own telemetry and ACK. The application and library code is the
 * same as on POSIX; only the link of the port differs. */
#ifndef HDA_PORT_BAREMETAL_CALLS_H
#define HDA_PORT_BAREMETAL_CALLS_H

#include <stdint.h>

#include "hda/hda.h"

/** Telemetry APID of the port's call counts (the 0x2F0-0x2FF range is kept for port telemetry). */
#define HDA_APID_CALL_COUNT 0x2F0u
/** CALL_COUNT body: u16 call APID, u16 0, i32 status, u32 frame number (0 unless FRAME), u32 instructions
 * retired (INST_RETIRED, mod 2^32), u64 PMCCNTR_EL0 ticks; big-endian like every body. */
#define HDA_CALL_COUNT_LEN 24u

int __real_hda_push_frame(hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res);
int __real_hda_finish_dem(hda_ctx_t *ctx);
int __real_hda_run_haa(hda_ctx_t *ctx, const hda_haa_params_t *params, hda_haa_result_t *res);
int __wrap_hda_push_frame(hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res);
int __wrap_hda_finish_dem(hda_ctx_t *ctx);
int __wrap_hda_run_haa(hda_ctx_t *ctx, const hda_haa_params_t *params, hda_haa_result_t *res);

/** Encode one CALL_COUNT body into out (HDA_CALL_COUNT_LEN bytes). */
void hda_calls_encode(uint8_t out[HDA_CALL_COUNT_LEN], uint16_t call_apid, int status, uint32_t number,
                      uint32_t instr, uint64_t cycles);

#endif
