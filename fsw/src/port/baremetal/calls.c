/* Library call counters of the bare-metal port: see calls.h. */
#include "port/baremetal/calls.h"

#include "link/cobs.h"
#include "link/msg.h"
#include "link/spp.h"
#include "link/wire.h"
#include "port/baremetal/counter.h"
#include "port/baremetal/pl011.h"

#define PKT_MAX (HDA_SPP_HDR_LEN + HDA_CALL_COUNT_LEN + HDA_SPP_CRC_LEN)

static uint16_t s_seq; /* sequence count of this APID */

void hda_calls_encode(uint8_t out[HDA_CALL_COUNT_LEN], uint16_t call_apid, int status, uint32_t number,
                      uint32_t instr, uint64_t cycles)
{
    hda_wr_t w;
    hda_wr_init(&w, out, HDA_CALL_COUNT_LEN);
    hda_wr_u16(&w, call_apid);
    hda_wr_u16(&w, 0u);
    hda_wr_i32(&w, (int32_t)status);
    hda_wr_u32(&w, number);
    hda_wr_u32(&w, instr);
    hda_wr_u64(&w, cycles);
}

/* One CALL_COUNT packet, COBS-framed, straight to the UART (the serial link's framing, docs/icd.md). */
static void report(uint16_t call_apid, int status, uint32_t number, uint32_t instr, uint64_t cycles)
{
    uint8_t body[HDA_CALL_COUNT_LEN];
    uint8_t pkt[PKT_MAX];
    uint8_t enc[HDA_COBS_MAX_ENCODED(PKT_MAX) + 1u];
    size_t n = 0, m = 0;
    hda_calls_encode(body, call_apid, status, number, instr, cycles);
    if (hda_spp_encode(HDA_SPP_TYPE_TM, HDA_APID_CALL_COUNT, s_seq, body, sizeof body, pkt, sizeof pkt, &n) !=
            HDA_OK ||
        hda_cobs_encode(pkt, n, enc, sizeof enc - 1u, &m) != HDA_OK) {
        return; /* cannot happen: fixed sizes */
    }
    s_seq = (uint16_t)((s_seq + 1u) % HDA_SPP_SEQ_MOD);
    enc[m++] = 0u;
    (void)hda_pl011_write(enc, m);
}

int __wrap_hda_push_frame(hda_ctx_t *ctx, const hda_frame_t *frame, hda_frame_result_t *res)
{
    const uint32_t i0 = hda_counter_instr();
    const uint64_t c0 = hda_counter_cycles();
    const int rc = __real_hda_push_frame(ctx, frame, res);
    const uint64_t c1 = hda_counter_cycles();
    const uint32_t i1 = hda_counter_instr();
    report(HDA_APID_FRAME, rc, (frame != NULL) ? frame->number : 0u, i1 - i0, c1 - c0);
    return rc;
}

int __wrap_hda_finish_dem(hda_ctx_t *ctx)
{
    const uint32_t i0 = hda_counter_instr();
    const uint64_t c0 = hda_counter_cycles();
    const int rc = __real_hda_finish_dem(ctx);
    const uint64_t c1 = hda_counter_cycles();
    const uint32_t i1 = hda_counter_instr();
    report(HDA_APID_FINISH_DEM, rc, 0u, i1 - i0, c1 - c0);
    return rc;
}

int __wrap_hda_run_haa(hda_ctx_t *ctx, const hda_haa_params_t *params, hda_haa_result_t *res)
{
    const uint32_t i0 = hda_counter_instr();
    const uint64_t c0 = hda_counter_cycles();
    const int rc = __real_hda_run_haa(ctx, params, res);
    const uint64_t c1 = hda_counter_cycles();
    const uint32_t i1 = hda_counter_instr();
    report(HDA_APID_RUN_HAA, rc, 0u, i1 - i0, c1 - c0);
    return rc;
}
