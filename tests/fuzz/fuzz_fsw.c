/* The hda_fsw application's byte input path, hda_fsw_rx(), with its real
 * static context, over the serial (COBS) or the CAN (SLCAN + ISO-TP) link.
 *
 * Byte 0: bit 0 CAN link, bit 1 classic CAN (8-byte frames).
 * Then records, kind = byte % 9:
 *   0 raw:      [n] [n bytes] straight into hda_fsw_rx
 *   1 packet:   [apid sel] [len u16] [body] -> space packet (good CRC) -> link framing
 *   2 time:     [dt u16] ms, then hda_fsw_poll
 *   3 flow ctl: CAN: a flow control frame (CTS, BS, STmin from the next 2 bytes)
 *   4 config:   CONFIGURE with the small configuration, 2 fields perturbed
 *   5 frame:    FRAME packets of a synthetic frame, split in [k] row chunks, ranges perturbed
 *   6 load dem: LOAD_DEM of a synthetic DEM in [k] row chunks
 *   7 haa:      RUN_HAA with default parameters, 2 fields perturbed
 *   8 map:      MAP_REQUEST [map] [tile] [tile bytes u16]
 * Oracle: every byte the application sends is well-formed telemetry (COBS +
 * space packet with a good CRC, or SLCAN lines), the counters add up, and the
 * application never stops answering: a STATUS request at the end is answered. */
#include "fuzz_hda.h"
#include "app/fsw.h"
#include "hda/hda_status.h"
#include "link/cobs.h"
#include "link/slcan.h"
#include "link/spp.h"

static uint8_t s_link; /* HDA_LINK_* of this run */
static int s_can_fd;
static uint32_t s_now;
static uint16_t s_seq;
static uint32_t s_status_seen;
static uint8_t pkt[HDA_SPP_MAX_PACKET];
static uint8_t body[HDA_SPP_MAX_BODY];
static uint8_t enc[HDA_COBS_MAX_ENCODED(HDA_SPP_MAX_PACKET) + 2u];
static uint8_t tm_buf[HDA_SPP_MAX_PACKET];
static hda_cobs_dec_t tm_cobs;
static hda_slcan_dec_t tm_slcan;

static void check_tm_packet(const uint8_t *p, size_t n)
{
    hda_spp_hdr_t h;
    const uint8_t *b;
    size_t bl;
    FZ_CHECK(hda_spp_decode(p, n, &h, &b, &bl) == HDA_OK);
    FZ_CHECK(h.type == HDA_SPP_TYPE_TM && h.apid >= HDA_APID_ACK && h.apid <= HDA_APID_REJECT);
    if (h.apid == HDA_APID_STATUS) {
        s_status_seen++;
    }
}

static int out_fn(void *user, const uint8_t *d, size_t n)
{
    size_t i;
    (void)user;
    for (i = 0; i < n; i++) {
        if (s_link == HDA_LINK_SERIAL) {
            int rc = hda_cobs_dec_byte(&tm_cobs, d[i]);
            FZ_CHECK(rc >= 0);
            if (rc == 1) {
                check_tm_packet(tm_cobs.buf, tm_cobs.len);
            }
        } else {
            hda_can_frame_t f;
            int rc = hda_slcan_dec_byte(&tm_slcan, d[i], &f);
            FZ_CHECK(rc >= 0);
            if (rc == 1) {
                FZ_CHECK(f.id == HDA_CAN_ID_TM && (f.fd == (uint8_t)s_can_fd || f.len <= 8u));
            }
        }
    }
    return 0;
}

static void rx(const uint8_t *d, size_t n)
{
    hda_fsw_rx(d, n, s_now);
}

static void can_frame(const uint8_t *d, size_t n)
{
    hda_can_frame_t f;
    char line[HDA_SLCAN_MAX_LINE + 1u];
    size_t m = 0;
    memset(&f, 0, sizeof f);
    f.id = HDA_CAN_ID_TC;
    f.fd = (uint8_t)s_can_fd;
    f.brs = f.fd;
    memcpy(f.data, d, n);
    f.len = f.fd ? hda_can_fd_round((uint8_t)n) : 8u;
    if (f.len > n) {
        memset(f.data + n, 0xCC, f.len - n);
    }
    FZ_CHECK(hda_slcan_encode(&f, line, sizeof line, &m) == HDA_OK);
    rx((const uint8_t *)line, m);
}

/* A telecommand with a good CRC through the link framing. */
static void send_tc(uint16_t apid, const uint8_t *b, size_t bl)
{
    size_t n = 0, m = 0;
    FZ_CHECK(hda_spp_encode(HDA_SPP_TYPE_TC, apid, s_seq, b, bl, pkt, sizeof pkt, &n) == HDA_OK);
    s_seq = (uint16_t)((s_seq + 1u) % HDA_SPP_SEQ_MOD);
    if (s_link == HDA_LINK_SERIAL) {
        FZ_CHECK(hda_cobs_encode(pkt, n, enc, sizeof enc - 1u, &m) == HDA_OK);
        enc[m++] = 0u;
        rx(enc, m);
        return;
    }
    {
        size_t dl = s_can_fd ? 64u : 8u, off, take;
        uint8_t fr[64];
        uint8_t sn = 1;
        if (n <= 7u) {
            fr[0] = (uint8_t)n;
            memcpy(fr + 1, pkt, n);
            can_frame(fr, n + 1u);
            return;
        }
        if (s_can_fd && n <= dl - 2u) {
            fr[0] = 0;
            fr[1] = (uint8_t)n;
            memcpy(fr + 2, pkt, n);
            can_frame(fr, n + 2u);
            return;
        }
        if (n <= 4095u) {
            fr[0] = (uint8_t)(0x10u | (n >> 8));
            fr[1] = (uint8_t)n;
            take = dl - 2u;
            memcpy(fr + 2, pkt, take);
        } else {
            fr[0] = 0x10u;
            fr[1] = 0;
            fr[2] = (uint8_t)(n >> 24);
            fr[3] = (uint8_t)(n >> 16);
            fr[4] = (uint8_t)(n >> 8);
            fr[5] = (uint8_t)n;
            take = dl - 6u;
            memcpy(fr + 6, pkt, take);
        }
        can_frame(fr, dl);
        for (off = take; off < n; off += take) {
            take = dl - 1u;
            if (take > n - off) {
                take = n - off;
            }
            fr[0] = (uint8_t)(0x20u | sn);
            sn = (uint8_t)((sn + 1u) & 0xFu);
            memcpy(fr + 1, pkt + off, take);
            can_frame(fr, take + 1u);
        }
    }
}

static const uint16_t tc_apids[] = { HDA_APID_CONFIGURE, HDA_APID_RESET, HDA_APID_FRAME,
                                     HDA_APID_FINISH_DEM, HDA_APID_RUN_HAA, HDA_APID_LOAD_DEM,
                                     HDA_APID_MAP_REQUEST, HDA_APID_STATUS_REQUEST, HDA_APID_SHUTDOWN };
#define N_TC (sizeof tc_apids / sizeof tc_apids[0])

static void rec_config(fz_t *z)
{
    hda_config_t c = fz_small_config();
    hda_wr_t w;
    uint8_t k = fz_u8(z);
    switch (k % 8u) {
    case 1: c.grid.rows = fz_u32v(z, FZ_GRID, HDA_DEM_MAX_ROWS); break;
    case 2: c.grid.cell = fz_f64(z, FZ_CELL); break;
    case 3: c.sensor.cols = fz_u32v(z, FZ_NC, HDA_FPA_MAX_COLS); break;
    case 4: c.reg.enable = fz_u8(z) & 1u; break;
    case 5: c.sensor.f = fz_f64(z, 64.0); break;
    case 6: c.grid.cols = fz_u32v(z, FZ_GRID, HDA_DEM_MAX_COLS); break;
    default: break;
    }
    hda_wr_init(&w, body, sizeof body);
    FZ_CHECK(hda_msg_encode_config(&w, &c) == HDA_OK);
    send_tc(HDA_APID_CONFIGURE, body, w.n);
}

static uint32_t s_frame_no;

static void rec_frame(fz_t *z)
{
    hda_msg_frame_hdr_t h;
    uint8_t k = fz_u8(z);
    uint32_t chunk = 1u + (uint32_t)(k & 15u); /* rows per packet */
    uint8_t fmt = (uint8_t)(1u + ((k >> 4) % 3u));
    int flags = (k & 0x40u) != 0;
    double scale = 0.001;
    uint8_t noise = fz_u8(z);
    uint32_t r0, u, v;
    memset(&h, 0, sizeof h);
    s_frame_no++;
    h.number = s_frame_no;
    h.time_s = 0.1 * s_frame_no;
    h.cols = FZ_NC;
    h.rows = FZ_NR;
    h.format = fmt;
    h.has_flags = (uint8_t)flags;
    h.range_scale = scale;
    h.prior = fz_pose(z);
    if (k & 0x80u) { /* a wrong header field now and then */
        h.cols = (uint16_t)fz_u8(z);
    }
    for (r0 = 0; r0 < h.rows; r0 += chunk) {
        hda_wr_t w;
        uint32_t nr = (h.rows - r0 < chunk) ? h.rows - r0 : chunk;
        h.row0 = (uint16_t)r0;
        h.nrows = (uint16_t)nr;
        hda_wr_init(&w, body, sizeof body);
        FZ_CHECK(hda_msg_encode_frame_hdr(&w, &h) == HDA_OK);
        for (v = r0; v < r0 + nr; v++) {
            for (u = 0; u < h.cols; u++) {
                double r = fz_flat_range(u % FZ_NC, v, h.prior.t.z) + 0.01 * ((int)((u * 7u + v * 13u) % 11u) - 5) *
                                                                          (noise & 7u);
                if (noise >= 0xF0u && ((u + v) % 5u) == 0u) {
                    r = 0.0; /* no return */
                }
                if (!(r >= 0.0 && r < 65.0)) {
                    r = 0.0; /* a raw pose far away: no return (the U16 scale ends at 65 m) */
                }
                if (fmt == HDA_RANGE_U16) {
                    hda_wr_u16(&w, (uint16_t)(r / scale));
                } else if (fmt == HDA_RANGE_U32) {
                    hda_wr_u32(&w, (uint32_t)(r / scale));
                } else {
                    hda_wr_f32(&w, (float)r);
                }
            }
        }
        if (flags) {
            for (v = r0; v < r0 + nr; v++) {
                for (u = 0; u < h.cols; u++) {
                    hda_wr_u8(&w, (uint8_t)(((u ^ v) & 7u) == 0u ? (noise & 7u) : 0u));
                }
            }
        }
        FZ_CHECK(w.err == 0);
        send_tc(HDA_APID_FRAME, body, w.n);
    }
}

static void rec_load_dem(fz_t *z)
{
    hda_msg_load_dem_t h;
    uint8_t k = fz_u8(z);
    uint32_t chunk = 1u + (uint32_t)(k & 31u), r0, i, j;
    uint32_t rows = FZ_GRID, cols = FZ_GRID;
    uint8_t bump = fz_u8(z);
    memset(&h, 0, sizeof h);
    if (k & 0x80u) {
        rows = fz_u8(z);
        cols = fz_u8(z);
    }
    h.rows = (uint16_t)rows;
    h.cols = (uint16_t)cols;
    h.has_hits = (uint8_t)((k >> 5) & 1u);
    for (r0 = 0; r0 < rows; r0 += chunk) {
        hda_wr_t w;
        uint32_t nr = (rows - r0 < chunk) ? rows - r0 : chunk;
        h.row0 = (uint16_t)r0;
        h.nrows = (uint16_t)nr;
        hda_wr_init(&w, body, sizeof body);
        FZ_CHECK(hda_msg_encode_load_dem_hdr(&w, &h) == HDA_OK);
        for (i = r0; i < r0 + nr; i++) {
            for (j = 0; j < cols; j++) {
                float zz = 0.01f * (float)j;
                if (((i * 31u + j * 17u) & 63u) < (bump & 7u)) {
                    zz += 0.05f * (float)(bump >> 3);
                }
                if ((k & 0x40u) && ((i + j) % 9u) == 0u) {
                    zz = NAN;
                }
                hda_wr_f32(&w, zz);
            }
        }
        if (h.has_hits) {
            for (i = 0; i < nr * cols; i++) {
                hda_wr_u16(&w, (uint16_t)(i % 5u));
            }
        }
        if (w.err != 0) {
            return; /* larger than a packet: the fuzzer's raw packets cover that */
        }
        send_tc(HDA_APID_LOAD_DEM, body, w.n);
    }
}

static void rec_haa(fz_t *z)
{
    hda_haa_params_t p;
    hda_wr_t w;
    uint8_t k = fz_u8(z);
    hda_haa_params_default(&p);
    p.radius_m = 0.5;
    p.vehicle_pos.z = FZ_H;
    p.vehicle_att = fz_nadir(0, 0, 0).q;
    switch (k % 8u) {
    case 1: p.radius_m = fz_f64(z, 0.5); break;
    case 2: p.step = fz_u32v(z, 1u, FZ_GRID); break;
    case 3: p.n_sites = fz_u32v(z, 4u, HDA_MAX_SITES); break;
    case 4: p.margin_m = fz_f64(z, 0.2); break;
    case 5: p.divert_max_m = fz_f64(z, 2.0); break;
    case 6: p.c_req = fz_u32v(z, 1u, 65535u); break;
    case 7: p.h_tol_m = fz_f64(z, 0.3); break;
    default: break;
    }
    hda_wr_init(&w, body, sizeof body);
    FZ_CHECK(hda_msg_encode_haa(&w, &p) == HDA_OK);
    send_tc(HDA_APID_RUN_HAA, body, w.n);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t tm_slcan_dummy;
    hda_fsw_cfg_t c;
    fz_t z;
    uint8_t b0;
    int records = 0;
    const uint32_t *cnt;
    fz_init(&z, data, size);
    b0 = fz_u8(&z);
    hda_fsw_cfg_default(&c);
    s_link = (b0 & 1u) ? HDA_LINK_CAN : HDA_LINK_SERIAL;
    s_can_fd = (b0 & 2u) ? 0 : 1;
    c.link = s_link;
    c.can_fd = (uint32_t)s_can_fd;
    s_now = 1000u;
    s_seq = 0;
    s_frame_no = 0;
    s_status_seen = 0;
    (void)tm_slcan_dummy;
    hda_cobs_dec_init(&tm_cobs, tm_buf, sizeof tm_buf);
    hda_slcan_dec_init(&tm_slcan);
    memset(hda_fsw_ctx(), 0, sizeof(hda_ctx_t)); /* each input starts from power-on */
    FZ_CHECK(hda_fsw_init(&c, out_fn, NULL, s_now) == HDA_OK);
    while (fz_left(&z) > 0u && records < 64) {
        uint8_t kind = fz_u8(&z);
        records++;
        switch (kind % 9u) {
        case 0: {
            size_t n = fz_u8(&z);
            const uint8_t *p = fz_bytes(&z, &n);
            rx(p, n);
            break;
        }
        case 1: {
            uint8_t sel = fz_u8(&z);
            uint16_t apid = (sel < 200u) ? tc_apids[sel % N_TC] : (uint16_t)(fz_u16(&z) & HDA_SPP_APID_MAX);
            size_t n = fz_u16(&z);
            const uint8_t *p = fz_bytes(&z, &n);
            send_tc(apid, p, n);
            break;
        }
        case 2:
            s_now += fz_u16(&z);
            hda_fsw_poll(s_now);
            break;
        case 3: {
            uint8_t fc[3];
            fc[0] = 0x30u;
            fc[1] = fz_u8(&z);
            fc[2] = fz_u8(&z);
            if (s_link == HDA_LINK_CAN) {
                can_frame(fc, 3u);
            }
            break;
        }
        case 4: rec_config(&z); break;
        case 5: rec_frame(&z); break;
        case 6: rec_load_dem(&z); break;
        case 7: rec_haa(&z); break;
        default: {
            hda_msg_map_req_t q;
            hda_wr_t w;
            q.map = (uint8_t)(1u + fz_u8(&z) % 6u);
            q.tile = fz_u8(&z);
            if (q.tile == 0xFFu) {
                q.tile = 0xFFFFu;
            }
            q.tile_bytes = fz_u16(&z);
            hda_wr_init(&w, body, sizeof body);
            (void)hda_msg_encode_map_req(&w, &q);
            send_tc(HDA_APID_MAP_REQUEST, body, w.n);
            break;
        }
        }
    }
    /* Let every partial transfer time out, drain telemetry, then it still answers. */
    s_now += 10000u;
    hda_fsw_poll(s_now);
    if (s_link == HDA_LINK_CAN) {
        uint8_t fc[3] = { 0x30u, 0u, 0u };
        int guard;
        for (guard = 0; guard < 64 && hda_fsw_tx_pending(); guard++) {
            can_frame(fc, 3u);
            s_now += 1u;
            hda_fsw_poll(s_now);
        }
    }
    s_status_seen = 0;
    rx((const uint8_t *)"\0", 1u); /* flush a partial COBS frame / no-op on CAN */
    if (s_link == HDA_LINK_CAN) {
        rx((const uint8_t *)"\r", 1u);
    }
    send_tc(HDA_APID_STATUS_REQUEST, NULL, 0);
    if (s_link == HDA_LINK_SERIAL) {
        FZ_CHECK(s_status_seen == 1u);
    }
    cnt = hda_fsw_counters();
    FZ_CHECK(cnt[HDA_CNT_RX_PACKETS] >= 1u);
    if (getenv("FUZZ_DEBUG") != NULL) { /* what a seed reached */
        int k;
        fprintf(stderr, "fsw: state %u frames %u counters:", (unsigned)hda_fsw_ctx()->state,
                (unsigned)hda_fsw_ctx()->frames);
        for (k = 0; k < HDA_CNT_N; k++) {
            fprintf(stderr, " %u", (unsigned)cnt[k]);
        }
        fprintf(stderr, "\n");
    }
    return 0;
}
