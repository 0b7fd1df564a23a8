/* The hda_fsw application's byte input path, hda_fsw_rx(), with its real
 * static context, over the serial (COBS) or the CAN (SLCAN + ISO-TP) link.
 *
 * Byte 0: bit 0 CAN link, bit 1 classic CAN (8-byte frames), bit 2 single-packet mode (below).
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
 * The harness sends the flow control for every telemetry first frame on CAN (as the ground does).
 *
 * Oracles:
 *  - every byte the application sends is well-formed telemetry (COBS + space packet with a good
 *    CRC, or SLCAN lines) and it never stops answering: a STATUS request at the end is answered;
 *  - each telecommand gets exactly one ACK or REJECT (none only when telemetry was dropped,
 *    tx_drops, on CAN). Checked on inputs without raw-byte or raw flow-control records, whose
 *    bytes could carry any header;
 *  - the tiles of a download are consistent: each tile's geometry agrees with its tiling, and the
 *    ACK of a request for all tiles follows exactly its tiles 0 .. info - 1 of one tiling (info =
 *    n_tiles when it completed);
 *  - single-packet mode: after CONFIGURE and three normal frames, ONE record of the input (raw
 *    bytes, a packet of any APID but CONFIGURE / FINISH_DEM / LOAD_DEM, a time step, or a frame
 *    with any header), then a normal stream: the order state moved by no more than the
 *    plausibility window, and the next two frames of the stream are accepted (HDA_OK). */
#include "fuzz_hda.h"
#include "app/fsw.h"
#include "ground/msg_ground.h"
#include "hda/hda_status.h"
#include "link/cobs.h"
#include "link/isotp.h"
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
static hda_isotp_t tm_tp; /* the ground's ISO-TP receiver of the telemetry */
static uint8_t tm_tp_rx[HDA_SPP_MAX_PACKET], tm_tp_tx[64];

/* oracle state, per input */
#define SEQ_N HDA_SPP_SEQ_MOD
static uint8_t s_sent[SEQ_N];      /* telecommands sent with this sequence count */
static uint8_t s_answers[SEQ_N];   /* ACKs and REJECTs that carry it */
static uint8_t s_all_tiles[SEQ_N]; /* 1 + map id: a MAP_REQUEST for all tiles */
static int32_t s_status[SEQ_N];    /* status of the last ACK */
static int s_strict;               /* no raw bytes: the one-answer oracle applies */
static int s_single;               /* single-packet mode */
static uint32_t s_fc_due;          /* telemetry first frames waiting for our flow control */
static struct {
    uint8_t map;
    uint16_t n_tiles, rpt, len; /* len: tiles 0 .. len - 1 seen in order */
} s_run;

static void on_map_tile(const uint8_t *b, size_t bl)
{
    hda_msg_map_tile_t t;
    const uint8_t *d;
    uint32_t elem;
    FZ_CHECK(hda_msg_decode_map_tile(b, bl, &t, &d) == HDA_OK);
    elem = hda_msg_map_elem(t.map);
    FZ_CHECK(elem != 0u && t.elem == elem);
    FZ_CHECK(t.n_tiles > 0u && t.tile < t.n_tiles && t.nrows > 0u && (uint32_t)t.row0 + t.nrows <= t.rows);
    FZ_CHECK(bl == HDA_MSG_MAP_TILE_HDR_LEN + (size_t)t.nrows * t.cols * elem);
    if (t.tile + 1u < t.n_tiles) {
        FZ_CHECK(t.row0 == (uint32_t)t.tile * t.nrows);
        FZ_CHECK((uint32_t)t.nrows * (t.tile + 1u) < t.rows);
    } else {
        FZ_CHECK((uint32_t)t.row0 + t.nrows == t.rows);
        FZ_CHECK(t.tile == 0u || t.row0 % t.tile == 0u);
        FZ_CHECK(t.tile == 0u || t.nrows <= t.row0 / t.tile);
    }
    if (t.tile == 0u) {
        s_run.map = t.map;
        s_run.n_tiles = t.n_tiles;
        s_run.rpt = t.nrows;
        s_run.len = 1;
    } else if (s_run.len > 0u && t.map == s_run.map && t.n_tiles == s_run.n_tiles && t.tile == s_run.len &&
               t.row0 == (uint32_t)t.tile * s_run.rpt) {
        s_run.len++;
    } else {
        s_run.len = 0;
    }
}

static void on_answer(uint16_t seq)
{
    if (seq >= SEQ_N) {
        return; /* 0xFFFF: a transfer or bytes without a header */
    }
    if (s_answers[seq] < 255u) {
        s_answers[seq]++;
    }
    if (s_strict) {
        FZ_CHECK(s_sent[seq] && s_answers[seq] == 1u);
    }
}

static void check_tm_packet(const uint8_t *p, size_t n)
{
    hda_spp_hdr_t h;
    const uint8_t *b;
    size_t bl;
    FZ_CHECK(hda_spp_decode(p, n, &h, &b, &bl) == HDA_OK);
    FZ_CHECK(h.type == HDA_SPP_TYPE_TM && h.apid >= HDA_APID_ACK && h.apid <= HDA_APID_ANCHOR);
    if (h.apid == HDA_APID_STATUS) {
        s_status_seen++;
    } else if (h.apid == HDA_APID_MAP_TILE) {
        on_map_tile(b, bl);
    } else if (h.apid == HDA_APID_REJECT) {
        hda_msg_reject_t r;
        FZ_CHECK(hda_msg_decode_reject(b, bl, &r) == HDA_OK);
        on_answer(r.seq);
    } else if (h.apid == HDA_APID_ACK) {
        hda_msg_ack_t a;
        FZ_CHECK(hda_msg_decode_ack(b, bl, &a) == HDA_OK);
        on_answer(a.seq);
        if (a.seq < SEQ_N) {
            s_status[a.seq] = a.status;
            if (s_all_tiles[a.seq] && a.apid == HDA_APID_MAP_REQUEST &&
                hda_fsw_counters()[HDA_CNT_TX_DROPS] == 0u) {
                /* the tiles just before the ACK of a download are its own, complete when it is */
                if (a.status == HDA_OK) {
                    FZ_CHECK(s_run.len == a.info && s_run.n_tiles == a.info && s_run.map == s_all_tiles[a.seq] - 1u);
                } else if (a.status == HDA_ERR_ABORTED && a.info > 0u) {
                    FZ_CHECK(s_run.len == a.info && s_run.map == s_all_tiles[a.seq] - 1u);
                } else {
                    FZ_CHECK(a.status == HDA_ERR_ABORTED || a.info == 0u);
                }
                s_run.len = 0;
            }
        }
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
                /* (flow control frames are the FSW's for our telecommands, which go out unpaced) */
                rc = ((f.data[0] >> 4) == 3u) ? 0 : hda_isotp_on_frame(&tm_tp, &f, s_now);
                FZ_CHECK(rc >= 0);
                if (rc == 1) {
                    check_tm_packet(tm_tp.rx_buf, tm_tp.rx_len);
                }
            }
        }
    }
    return 0;
}

static void pump_fc(void);

/* The ground receiver's flow control: sent by pump_fc once the FSW call has returned. */
static int tm_tp_send(void *user, const hda_can_frame_t *f)
{
    (void)user;
    FZ_CHECK((f->data[0] >> 4) == 3u);
    s_fc_due++;
    return 0;
}

static void rx(const uint8_t *d, size_t n)
{
    hda_fsw_rx(d, n, s_now);
    pump_fc();
}

static void poll_fsw(void)
{
    hda_fsw_poll(s_now);
    pump_fc();
}

/* Flow control (CTS, BS 0, STmin 0) for each telemetry first frame the FSW sent. Bounded. */
static void pump_fc(void)
{
    static int depth;
    int guard;
    if (depth > 0 || s_link != HDA_LINK_CAN) {
        return;
    }
    depth++;
    for (guard = 0; guard < 100000 && s_fc_due > 0u; guard++) {
        hda_can_frame_t f;
        char line[HDA_SLCAN_MAX_LINE + 1u];
        size_t m = 0;
        s_fc_due--;
        memset(&f, 0, sizeof f);
        f.id = HDA_CAN_ID_TC;
        f.fd = (uint8_t)s_can_fd;
        f.brs = f.fd;
        f.len = f.fd ? 3u : 8u;
        f.data[0] = 0x30u;
        if (f.len > 3u) {
            memset(f.data + 3, 0xCC, f.len - 3u);
        }
        FZ_CHECK(hda_slcan_encode(&f, line, sizeof line, &m) == HDA_OK);
        hda_fsw_rx((const uint8_t *)line, m, s_now);
    }
    depth--;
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
    s_sent[s_seq] = 1u;
    /* answers are counted from this packet on: hostile raw bytes may have carried a valid packet with
     * the same sequence count, answered before (the regress input crash-a03c46db: a STATUS_REQUEST) */
    s_answers[s_seq] = 0u;
    s_all_tiles[s_seq] = 0u;
    if (apid == HDA_APID_MAP_REQUEST && bl == HDA_MSG_MAP_REQ_LEN && b[2] == 0xFFu && b[3] == 0xFFu) {
        s_all_tiles[s_seq] = (uint8_t)(1u + b[0]);
    }
    s_seq = (uint16_t)((s_seq + 1u) % HDA_SPP_SEQ_MOD);
    if (s_link == HDA_LINK_SERIAL) {
        enc[0] = 0u; /* a leading delimiter, as the ground sends: ends any partial frame */
        FZ_CHECK(hda_cobs_encode(pkt, n, enc + 1, sizeof enc - 2u, &m) == HDA_OK);
        m++;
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
    default: p.clear_m = fz_f64(z, 0.6); break;
    }
    hda_wr_init(&w, body, sizeof body);
    FZ_CHECK(hda_msg_encode_haa(&w, &p) == HDA_OK);
    send_tc(HDA_APID_RUN_HAA, body, w.n);
}

/* One record of the input (kinds of the header comment). */
static void record(fz_t *z, uint8_t kind)
{
    switch (kind % 9u) {
    case 0: {
        size_t n = fz_u8(z);
        const uint8_t *p = fz_bytes(z, &n);
        s_strict = 0;
        hda_fsw_rx(p, n, s_now);
        if (s_single) {
            /* the hostile bytes end here, before the ground's next line (its flow control) */
            rx((const uint8_t *)(s_link == HDA_LINK_SERIAL ? "\0" : "\r"), 1u);
        }
        pump_fc();
        break;
    }
    case 1: {
        uint8_t sel = fz_u8(z);
        uint16_t apid = (sel < 200u) ? tc_apids[sel % N_TC] : (uint16_t)(fz_u16(z) & HDA_SPP_APID_MAX);
        size_t n = fz_u16(z);
        const uint8_t *p = fz_bytes(z, &n);
        if (n > HDA_SPP_MAX_BODY) {
            n = HDA_SPP_MAX_BODY;
        }
        send_tc(apid, p, n);
        break;
    }
    case 2:
        s_now += fz_u16(z);
        poll_fsw();
        break;
    case 3: {
        uint8_t fc[3];
        fc[0] = 0x30u;
        fc[1] = fz_u8(z);
        fc[2] = fz_u8(z);
        if (s_link == HDA_LINK_CAN) {
            s_strict = 0;
            can_frame(fc, 3u);
        }
        break;
    }
    case 4: rec_config(z); break;
    case 5: rec_frame(z); break;
    case 6: rec_load_dem(z); break;
    case 7: rec_haa(z); break;
    default: {
        hda_msg_map_req_t q;
        hda_wr_t w;
        q.map = (uint8_t)(1u + fz_u8(z) % 6u);
        q.tile = fz_u8(z);
        if (q.tile == 0xFFu) {
            q.tile = 0xFFFFu;
        }
        q.tile_bytes = fz_u16(z);
        hda_wr_init(&w, body, sizeof body);
        (void)hda_msg_encode_map_req(&w, &q);
        send_tc(HDA_APID_MAP_REQUEST, body, w.n);
        break;
    }
    }
}

/* A normal frame of the stream (one packet): the status of its ACK. */
static int32_t normal_frame(uint32_t number, double time_s)
{
    hda_msg_frame_hdr_t h;
    hda_wr_t w;
    uint32_t u, v;
    uint16_t seq = s_seq;
    memset(&h, 0, sizeof h);
    h.number = number;
    h.time_s = time_s;
    h.cols = FZ_NC;
    h.rows = FZ_NR;
    h.nrows = FZ_NR;
    h.format = HDA_RANGE_F32;
    h.range_scale = 1.0;
    h.prior = fz_nadir(0.0, 0.0, FZ_H);
    hda_wr_init(&w, body, sizeof body);
    FZ_CHECK(hda_msg_encode_frame_hdr(&w, &h) == HDA_OK);
    for (v = 0; v < FZ_NR; v++) {
        for (u = 0; u < FZ_NC; u++) {
            hda_wr_f32(&w, fz_flat_range(u, v, FZ_H));
        }
    }
    s_status[seq] = 1;
    send_tc(HDA_APID_FRAME, body, w.n);
    FZ_CHECK(s_answers[seq] == 1u);
    return s_status[seq];
}

/* The hostile record of the single-packet mode: anything but a packet that legitimately ends the
 * map (CONFIGURE, FINISH_DEM, LOAD_DEM). */
static void hostile(fz_t *z)
{
    uint8_t kind = fz_u8(z);
    if (kind % 9u == 1u) {
        uint8_t sel = fz_u8(z);
        uint16_t apid = (sel < 200u) ? tc_apids[sel % N_TC] : (uint16_t)(fz_u16(z) & HDA_SPP_APID_MAX);
        size_t n = fz_u16(z);
        const uint8_t *p = fz_bytes(z, &n);
        if (apid == HDA_APID_CONFIGURE || apid == HDA_APID_FINISH_DEM || apid == HDA_APID_LOAD_DEM) {
            apid = HDA_APID_FRAME;
        }
        send_tc(apid, p, n > HDA_SPP_MAX_BODY ? HDA_SPP_MAX_BODY : n);
    } else if (kind % 9u == 5u) {
        /* a frame with any number and time tag */
        hda_msg_frame_hdr_t h;
        hda_wr_t w;
        uint32_t k;
        memset(&h, 0, sizeof h);
        h.number = fz_u32(z);
        h.time_s = fz_f64(z, 0.4);
        h.cols = FZ_NC;
        h.rows = FZ_NR;
        h.nrows = (uint16_t)(1u + fz_u8(z) % FZ_NR);
        h.format = HDA_RANGE_F32;
        h.range_scale = 1.0;
        h.prior = fz_pose(z);
        hda_wr_init(&w, body, sizeof body);
        FZ_CHECK(hda_msg_encode_frame_hdr(&w, &h) == HDA_OK);
        for (k = 0; k < (uint32_t)h.nrows * FZ_NC; k++) {
            hda_wr_f32(&w, fz_flat_range(k % FZ_NC, k / FZ_NC, FZ_H));
        }
        send_tc(HDA_APID_FRAME, body, w.n);
    } else if (kind % 9u == 0u || kind % 9u == 2u) {
        record(z, kind);
    } else {
        rec_haa(z);
    }
}

static int same_map_config(void)
{
    const hda_ctx_t *x = hda_fsw_ctx();
    return x->magic == HDA_CTX_MAGIC && x->cfg.sensor.cols == FZ_NC && x->cfg.sensor.rows == FZ_NR &&
           (x->state == HDA_STATE_EMPTY || x->state == HDA_STATE_ACCUM);
}

static void single_packet(fz_t *z)
{
    const hda_ctx_t *x = hda_fsw_ctx();
    hda_config_t c = fz_small_config();
    hda_wr_t w;
    uint32_t n, n1;
    double t1;
    c.reg.enable = fz_u8(z) & 1u;
    hda_wr_init(&w, body, sizeof body);
    FZ_CHECK(hda_msg_encode_config(&w, &c) == HDA_OK);
    send_tc(HDA_APID_CONFIGURE, body, w.n);
    for (n = 1; n <= 3u; n++) {
        FZ_CHECK(normal_frame(n, 0.1 * n) == HDA_OK);
    }
    hostile(z);
    /* end whatever the hostile packet left half done on the line, as the ground's next packet does */
    rx((const uint8_t *)(s_link == HDA_LINK_SERIAL ? "\0" : "\r"), 1u);
    if (!same_map_config()) {
        return; /* e.g. a RUN_HAA cannot end a map; only packets that may, were left out */
    }
    n1 = (x->state == HDA_STATE_ACCUM) ? x->last_number : 0u;
    t1 = (x->state == HDA_STATE_ACCUM) ? x->last_time_s : 0.0;
    if (x->state == HDA_STATE_ACCUM && x->frames > 3u) {
        /* the hostile frame was accepted: then it lay in the plausibility window */
        FZ_CHECK(n1 > 3u && n1 - 3u <= HDA_FSW_FRAME_GAP_MAX);
        FZ_CHECK(t1 > 0.3 && t1 - 0.3 <= 1e-3 * HDA_FSW_TIME_GAP_MAX_MS);
    } else if (x->state == HDA_STATE_ACCUM) {
        FZ_CHECK(n1 == 3u && t1 == 0.1 * 3u); /* refused: the order state did not move */
    }
    /* the stream goes on after the last frame of the map and is accepted */
    FZ_CHECK(normal_frame(n1 + 1u, t1 + 0.1) == HDA_OK);
    FZ_CHECK(normal_frame(n1 + 2u, t1 + 0.2) == HDA_OK);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_fsw_cfg_t c;
    fz_t z;
    uint8_t b0;
    int records = 0;
    uint32_t k;
    int guard;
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
    s_strict = 1;
    s_single = (b0 & 4u) != 0u;
    s_fc_due = 0;
    memset(s_sent, 0, sizeof s_sent);
    memset(s_answers, 0, sizeof s_answers);
    memset(s_all_tiles, 0, sizeof s_all_tiles);
    memset(&s_run, 0, sizeof s_run);
    hda_cobs_dec_init(&tm_cobs, tm_buf, sizeof tm_buf);
    hda_slcan_dec_init(&tm_slcan);
    {
        hda_isotp_cfg_t ic;
        memset(&ic, 0, sizeof ic);
        ic.rx_id = HDA_CAN_ID_TM;
        ic.tx_id = HDA_CAN_ID_TC;
        ic.fd = (uint8_t)s_can_fd;
        ic.brs = ic.fd;
        ic.frame_len = ic.fd ? 64u : 8u;
        ic.timeout_ms = 0x7FFFFFFFu;
        FZ_CHECK(hda_isotp_init(&tm_tp, &ic, tm_tp_rx, sizeof tm_tp_rx, tm_tp_tx, sizeof tm_tp_tx, tm_tp_send, NULL) ==
                 HDA_OK);
    }
    memset(hda_fsw_ctx(), 0, sizeof(hda_ctx_t)); /* each input starts from power-on */
    FZ_CHECK(hda_fsw_init(&c, out_fn, NULL, s_now) == HDA_OK);
    if (b0 & 4u) {
        single_packet(&z);
    } else {
        while (fz_left(&z) > 0u && records < 64) {
            records++;
            record(&z, fz_u8(&z));
        }
    }
    /* Let every partial transfer time out, drain telemetry, then it still answers. */
    s_now += 10000u;
    poll_fsw();
    for (guard = 0; guard < 1000 && hda_fsw_tx_pending(); guard++) {
        s_now += 1u;
        poll_fsw();
    }
    FZ_CHECK(!hda_fsw_tx_pending());
    cnt = hda_fsw_counters();
    /* each telecommand had exactly one answer (on CAN none, when telemetry was dropped) */
    for (k = 0; k < SEQ_N; k++) {
        if (s_sent[k] && s_strict) {
            FZ_CHECK(s_answers[k] == 1u || (s_link == HDA_LINK_CAN && cnt[HDA_CNT_TX_DROPS] > 0u && s_answers[k] == 0u));
        }
    }
    s_status_seen = 0;
    rx((const uint8_t *)"\0", 1u); /* flush a partial COBS frame / no-op on CAN */
    if (s_link == HDA_LINK_CAN) {
        rx((const uint8_t *)"\r", 1u);
    }
    send_tc(HDA_APID_STATUS_REQUEST, NULL, 0);
    FZ_CHECK(s_status_seen == 1u);
    FZ_CHECK(cnt[HDA_CNT_RX_PACKETS] >= 1u);
    if (getenv("FUZZ_DEBUG") != NULL) { /* what a seed reached */
        int i;
        fprintf(stderr, "fsw: state %u frames %u strict %d counters:", (unsigned)hda_fsw_ctx()->state,
                (unsigned)hda_fsw_ctx()->frames, s_strict);
        for (i = 0; i < HDA_CNT_N; i++) {
            fprintf(stderr, " %u", (unsigned)cnt[i]);
        }
        fprintf(stderr, "\n");
    }
    return 0;
}
