/* hda_push_frame with arbitrary small frames and poses after a valid small
 * init (registration on or off), then hda_finish_dem and hda_run_haa.
 *   byte 0: bit 0 registration, bit 1 flags present, bits 2-3 frame size change
 *   then up to 6 frames: [ctrl] [pose: 7 bytes (+ raw)] [mode] [per-pixel bytes] */
#include "fuzz_hda.h"

static hda_ctx_t ctx;
static float rng[HDA_FPA_MAX_PIXELS];
static uint8_t flg[HDA_FPA_MAX_PIXELS];

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_config_t c = fz_small_config();
    hda_frame_t fr;
    hda_frame_result_t res;
    fz_t z;
    uint8_t b0;
    uint32_t k, n = FZ_NC * FZ_NR, frames = 0, number = 0;
    double t = 0.0;
    int rc;
    fz_init(&z, data, size);
    b0 = fz_u8(&z);
    c.reg.enable = b0 & 1u;
    ctx.magic = 0u;
    FZ_CHECK(hda_init(&ctx, &c) == HDA_OK);
    while (fz_left(&z) > 0u && frames < 6u) {
        uint8_t ctrl = fz_u8(&z);
        uint8_t mode;
        memset(&fr, 0, sizeof fr);
        number += (ctrl & 0x80u) ? 0u : 1u; /* now and then out of order */
        t += (ctrl & 0x40u) ? -0.1 : 0.1;
        fr.number = number;
        fr.time_s = ((ctrl & 0x3Fu) == 0x3Fu) ? (double)NAN : t;
        fr.cols = FZ_NC;
        fr.rows = FZ_NR;
        if ((ctrl & 0x30u) == 0x30u) {
            fr.cols = fz_u8(&z);
        }
        fr.prior = fz_pose(&z);
        mode = fz_u8(&z);
        for (k = 0; k < n; k++) {
            uint8_t b = fz_u8(&z);
            float r = fz_flat_range(k % FZ_NC, k / FZ_NC, fr.prior.t.z);
            switch (mode & 3u) {
            case 0: r += 0.02f * (float)(int8_t)b; break;             /* noise / rocks */
            case 1: r = (b < 16u) ? 0.0f : r + 0.001f * (float)b; break; /* dropouts */
            case 2: r = (b == 0xFFu) ? NAN : (b == 0xFEu) ? INFINITY : (b == 0xFDu) ? -1.0f : r * (float)b / 128.0f; break;
            default: r = (float)b * 0.5f; break;                       /* anything */
            }
            rng[k] = r;
            flg[k] = (mode & 4u) ? (uint8_t)(b >> 5) : 0u;
        }
        fr.range = rng;
        fr.flags = (b0 & 2u) ? flg : NULL;
        memset(&res, 0x5A, sizeof res);
        rc = hda_push_frame(&ctx, &fr, &res);
        FZ_CHECK(rc <= 0);
        if (rc == HDA_OK || rc == HDA_ERR_NO_DATA) {
            FZ_CHECK(res.number == fr.number);
            FZ_CHECK(res.px_used + res.px_flagged + res.px_no_return <= n + n);
            FZ_CHECK(hda_v3_is_finite(res.pose.t));
        }
        frames++;
    }
    rc = hda_finish_dem(&ctx);
    FZ_CHECK(rc <= 0);
    if (rc == HDA_OK) {
        hda_haa_params_t hp;
        hda_haa_result_t hr;
        const float *dem = hda_dem(&ctx);
        for (k = 0; k < FZ_GRID * FZ_GRID; k++) {
            FZ_CHECK(isnan(dem[k]) || fabsf(dem[k]) < 1e7f);
        }
        hda_haa_params_default(&hp);
        hp.radius_m = 0.3;
        hp.vehicle_pos.z = FZ_H;
        hp.vehicle_att = fz_nadir(0, 0, 0).q;
        rc = hda_run_haa(&ctx, &hp, &hr);
        FZ_CHECK(rc == HDA_OK || rc == HDA_ERR_DEM_EMPTY);
    }
    return 0;
}
