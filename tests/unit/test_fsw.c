/* hda_fsw application logic (OS-free part), driven byte by byte with a fake
 * clock: every rejection reason is counted and the next good packet served. */
#include <stdio.h>
#include "hda_test.h"
#include "../../fsw/src/app/fsw.c"
#include "ground/msg_ground.h"
#include "link/rowasm.h"
#include "link/txq.h"

static uint8_t cap[1u << 20];
static size_t cap_n;

static int capture(void *user, const uint8_t *d, size_t n)
{
    (void)user;
    if (cap_n + n <= sizeof cap) {
        memcpy(cap + cap_n, d, n);
        cap_n += n;
    }
    return 0;
}

/* Telemetry APIDs seen in the captured serial stream, in order. */
static int tm_apids(uint16_t *apids, int max, int32_t *last_reason)
{
    static uint8_t fbuf[HDA_SPP_MAX_PACKET];
    hda_cobs_dec_t d;
    size_t i;
    int n = 0;
    hda_cobs_dec_init(&d, fbuf, sizeof fbuf);
    for (i = 0; i < cap_n; i++) {
        if (hda_cobs_dec_byte(&d, cap[i]) == 1) {
            hda_spp_hdr_t h;
            const uint8_t *b;
            size_t bl;
            assert_int_equal(hda_spp_decode(d.buf, d.len, &h, &b, &bl), HDA_OK);
            assert_int_equal(h.type, HDA_SPP_TYPE_TM);
            if (h.apid == HDA_APID_REJECT && last_reason != NULL) {
                hda_msg_reject_t r;
                assert_int_equal(hda_msg_decode_reject(b, bl, &r), HDA_OK);
                *last_reason = r.reason;
            }
            if (n < max) {
                apids[n] = h.apid;
            }
            n++;
        }
    }
    cap_n = 0;
    return n;
}

static size_t make_tc(uint16_t apid, uint16_t seq, const uint8_t *body, size_t bl, uint8_t *out)
{
    static uint8_t pkt[HDA_SPP_MAX_PACKET];
    size_t n = 0, m = 0;
    assert_int_equal(hda_spp_encode(HDA_SPP_TYPE_TC, apid, seq, body, bl, pkt, sizeof pkt, &n), HDA_OK);
    assert_int_equal(hda_cobs_encode(pkt, n, out, HDA_COBS_MAX_ENCODED(n), &m), HDA_OK);
    out[m++] = 0;
    return m;
}

static uint8_t wire[HDA_COBS_MAX_ENCODED(HDA_SPP_MAX_PACKET) + 8];

static void setup_serial(void)
{
    hda_fsw_cfg_t c;
    hda_fsw_cfg_default(&c);
    assert_int_equal(hda_fsw_init(&c, capture, NULL, 0), HDA_OK);
    cap_n = 0;
}

static void expect_status_ok(uint32_t now)
{
    uint16_t a[8];
    size_t n = make_tc(HDA_APID_STATUS_REQUEST, 0, NULL, 0, wire);
    hda_fsw_rx(wire, n, now);
    assert_int_equal(tm_apids(a, 8, NULL), 2);
    assert_int_equal(a[0], HDA_APID_STATUS);
    assert_int_equal(a[1], HDA_APID_ACK);
}

static void test_status_roundtrip(void **state)
{
    (void)state;
    setup_serial();
    expect_status_ok(1);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_RX_PACKETS], 1);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_TX_PACKETS], 2);
}

static void check_reject(const uint8_t *bytes, size_t n, int reason, int counter)
{
    uint16_t a[8];
    int32_t r = 0;
    uint32_t before = hda_fsw_counters()[counter];
    hda_fsw_rx(bytes, n, 10);
    assert_int_equal(tm_apids(a, 8, &r), 1);
    assert_int_equal(a[0], HDA_APID_REJECT);
    assert_int_equal(r, reason);
    assert_int_equal(hda_fsw_counters()[counter], before + 1u);
    expect_status_ok(11);
}

static void test_each_rejection_counted(void **state)
{
    static uint8_t pkt[HDA_SPP_MAX_PACKET], enc[HDA_COBS_MAX_ENCODED(HDA_SPP_MAX_PACKET) + 2];
    uint8_t body[4] = { 0, 0, 0, 0 };
    size_t n, m;
    (void)state;
    setup_serial();
    /* corrupted byte (body of a RESET) */
    assert_int_equal(hda_spp_encode(1, HDA_APID_RESET, 1, body, 4, pkt, sizeof pkt, &n), HDA_OK);
    pkt[7] ^= 0x10;
    (void)hda_cobs_encode(pkt, n, enc, sizeof enc, &m);
    enc[m++] = 0;
    check_reject(enc, m, HDA_ERR_CRC, HDA_CNT_REJ_CRC);
    /* truncated packet */
    pkt[7] ^= 0x10;
    (void)hda_cobs_encode(pkt, n - 3, enc, sizeof enc, &m);
    enc[m++] = 0;
    check_reject(enc, m, HDA_ERR_LENGTH, HDA_CNT_REJ_LENGTH);
    /* unknown APID */
    m = make_tc(0x155, 2, NULL, 0, enc);
    check_reject(enc, m, HDA_ERR_APID, HDA_CNT_REJ_APID);
    /* telemetry type sent to the FSW */
    assert_int_equal(hda_spp_encode(0, HDA_APID_STATUS_REQUEST, 3, NULL, 0, pkt, sizeof pkt, &n), HDA_OK);
    (void)hda_cobs_encode(pkt, n, enc, sizeof enc, &m);
    enc[m++] = 0;
    check_reject(enc, m, HDA_ERR_APID, HDA_CNT_REJ_APID);
    /* body malformed for its APID */
    m = make_tc(HDA_APID_RESET, 4, body, 3, enc);
    check_reject(enc, m, HDA_ERR_MSG, HDA_CNT_REJ_MSG);
    /* COBS structure broken */
    {
        const uint8_t bad[] = { 0x05, 0x01, 0x02, 0x00 };
        check_reject(bad, sizeof bad, HDA_ERR_FRAMING, HDA_CNT_REJ_FRAMING);
    }
    /* oversize: a frame longer than the largest packet */
    {
        static uint8_t big[HDA_SPP_MAX_PACKET + 600];
        memset(big, 0x41, sizeof big);
        big[sizeof big - 1] = 0;
        check_reject(big, sizeof big, HDA_ERR_OVERFLOW, HDA_CNT_REJ_OVERFLOW);
    }
}

static void test_partial_packet_timeout(void **state)
{
    uint16_t a[8];
    int32_t r = 0;
    size_t n;
    (void)state;
    setup_serial();
    n = make_tc(HDA_APID_STATUS_REQUEST, 0, NULL, 0, wire);
    hda_fsw_rx(wire, n - 4, 100); /* half a packet, then silence */
    hda_fsw_poll(599);
    assert_int_equal(tm_apids(a, 8, &r), 0);
    hda_fsw_poll(600);
    assert_int_equal(tm_apids(a, 8, &r), 1);
    assert_int_equal(r, HDA_ERR_TIMEOUT);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_TIMEOUT], 1);
    expect_status_ok(700);
}

static void test_commands_before_configure(void **state)
{
    uint16_t a[8];
    (void)state;
    setup_serial();
    {
        size_t n = make_tc(HDA_APID_FINISH_DEM, 0, NULL, 0, wire);
        hda_fsw_rx(wire, n, 1);
        assert_int_equal(tm_apids(a, 8, NULL), 1);
        assert_int_equal(a[0], HDA_APID_ACK);
        assert_int_equal(hda_fsw_counters()[HDA_CNT_CMD_ERR], 1);
    }
    {
        uint8_t q[8] = { HDA_MAP_DEM, 0, 0xFF, 0xFF, 0, 0, 0, 0 };
        size_t n = make_tc(HDA_APID_MAP_REQUEST, 1, q, 8, wire);
        hda_fsw_rx(wire, n, 2);
        assert_int_equal(tm_apids(a, 8, NULL), 1);
        assert_int_equal(a[0], HDA_APID_ACK);
    }
    {
        size_t n = make_tc(HDA_APID_SHUTDOWN, 5, NULL, 0, wire);
        hda_fsw_rx(wire, n, 3);
        assert_true(hda_fsw_shutdown_requested());
        assert_int_equal(hda_fsw_counters()[HDA_CNT_SEQ_GAPS], 1);
    }
}

/* CAN link: SLCAN lines in, ISO-TP reassembly, telemetry as SLCAN lines out. */
static void feed_line(const char *s, uint32_t now) { hda_fsw_rx((const uint8_t *)s, strlen(s), now); }

static void test_can_status(void **state)
{
    hda_fsw_cfg_t c;
    uint8_t pkt[16];
    size_t n = 0, k, ln = 0;
    char line[200];
    hda_can_frame_t f;
    (void)state;
    hda_fsw_cfg_default(&c);
    c.link = HDA_LINK_CAN;
    assert_int_equal(hda_fsw_init(&c, capture, NULL, 0), HDA_OK);
    cap_n = 0;
    feed_line("C\rS8\rY5\rO\r", 0);
    assert_int_equal(cap_n, 4); /* four "\r" answers */
    assert_int_equal(hda_fsw_counters()[HDA_CNT_SLCAN_CMDS], 4);
    cap_n = 0;
    assert_int_equal(hda_spp_encode(1, HDA_APID_STATUS_REQUEST, 0, NULL, 0, pkt, sizeof pkt, &n), HDA_OK);
    memset(&f, 0, sizeof f);
    f.id = HDA_CAN_ID_TC;
    f.fd = 1;
    f.brs = 1;
    f.data[0] = (uint8_t)n;
    memcpy(f.data + 1, pkt, n);
    for (k = n + 1; k < 12; k++) {
        f.data[k] = 0xCC;
    }
    f.len = 12;
    assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &ln), HDA_OK);
    line[ln] = '\0';
    feed_line(line, 1);
    /* the STATUS packet (>62 bytes) starts with a first frame and waits for flow control */
    assert_true(cap_n > 0);
    assert_int_equal(cap[0], 'b');
    assert_true(memcmp(cap + 1, "6A8F10", 6) == 0);
    cap_n = 0;
    feed_line("b6A03300000\r", 2);
    assert_true(cap_n > 0); /* consecutive frames, then the ACK as a single frame */
    assert_int_equal(hda_fsw_counters()[HDA_CNT_TX_PACKETS], 2);
    assert_false(hda_fsw_tx_pending());
    cap_n = 0;
    /* a first frame that is never continued: timeout and counted */
    feed_line("b6A0F10C8" "000102030405060708090A0B0C0D0E0F101112131415161718191A1B1C1D1E1F"
              "202122232425262728292A2B2C2D2E2F303132333435363738393A3B3C3D\r", 10);
    hda_fsw_poll(1009);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_TIMEOUT], 0);
    hda_fsw_poll(1010);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_TIMEOUT], 1);
    /* a malformed SLCAN line */
    feed_line("b6A0Fzz\r", 1100);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_FRAMING], 1);
}


/* ====================================================================== ground station
 * A ground segment for the tests below: telecommands over the serial or the CAN link (a
 * ground-side ISO-TP channel, which sends the flow control for the telemetry), every telemetry
 * packet decoded and kept, with the fake clock g.now. */
#define G_MAX_TM 2048

typedef struct g_tm {
    uint16_t apid;
    hda_msg_ack_t ack;       /* ACK */
    hda_msg_reject_t rej;    /* REJECT */
    hda_msg_map_tile_t tile; /* MAP_TILE */
    int32_t pose_status;     /* POSE */
    hda_reanchor_t anchor;   /* ANCHOR */
} g_tm_t;

static struct {
    uint32_t link;
    uint32_t now;
    uint16_t seq;
    int hold_fc; /* 1: the ground withholds the flow control for telemetry */
    hda_cobs_dec_t cobs;
    hda_slcan_dec_t slcan;
    hda_isotp_t tp;
    g_tm_t tm[G_MAX_TM];
    int n_tm;
} g;
static uint8_t g_cobs_buf[HDA_SPP_MAX_PACKET], g_tp_rx[HDA_SPP_MAX_PACKET], g_tp_tx[HDA_SPP_MAX_PACKET];
static uint8_t g_chunk[1u << 20];

static void g_keep(const uint8_t *p, size_t n)
{
    hda_spp_hdr_t h;
    const uint8_t *b, *d;
    size_t bl;
    g_tm_t *t;
    assert_int_equal(hda_spp_decode(p, n, &h, &b, &bl), HDA_OK);
    assert_int_equal(h.type, HDA_SPP_TYPE_TM);
    assert_true(g.n_tm < G_MAX_TM);
    t = &g.tm[g.n_tm++];
    memset(t, 0, sizeof *t);
    t->apid = h.apid;
    if (h.apid == HDA_APID_ACK) {
        assert_int_equal(hda_msg_decode_ack(b, bl, &t->ack), HDA_OK);
    } else if (h.apid == HDA_APID_REJECT) {
        assert_int_equal(hda_msg_decode_reject(b, bl, &t->rej), HDA_OK);
    } else if (h.apid == HDA_APID_MAP_TILE) {
        assert_int_equal(hda_msg_decode_map_tile(b, bl, &t->tile, &d), HDA_OK);
    } else if (h.apid == HDA_APID_POSE) {
        t->pose_status = (int32_t)hda_get_be32(b);
    } else if (h.apid == HDA_APID_ANCHOR) {
        assert_int_equal(hda_msg_decode_anchor(b, bl, &t->anchor), HDA_OK);
    }
}

static int g_can_out(void *user, const hda_can_frame_t *f)
{
    char line[HDA_SLCAN_MAX_LINE + 1u];
    size_t n = 0;
    (void)user;
    if (g.hold_fc && (f->data[0] >> 4) == 3u) {
        return 0; /* the flow control is "lost" */
    }
    assert_int_equal(hda_slcan_encode(f, line, sizeof line, &n), HDA_OK);
    hda_fsw_rx((const uint8_t *)line, n, g.now);
    return 0;
}

/* Everything the FSW wrote so far, through the ground decoders (and back, on CAN). */
static void g_pump(void)
{
    int guard;
    for (guard = 0; guard < 100000; guard++) {
        size_t n = cap_n, i;
        if (n == 0u) {
            if (g.link == HDA_LINK_CAN) {
                (void)hda_isotp_poll(&g.tp, g.now);
            }
            hda_fsw_poll(g.now);
            if (cap_n == 0u) {
                return;
            }
            continue;
        }
        assert_true(n <= sizeof g_chunk);
        memcpy(g_chunk, cap, n);
        cap_n = 0;
        for (i = 0; i < n; i++) {
            if (g.link == HDA_LINK_SERIAL) {
                if (hda_cobs_dec_byte(&g.cobs, g_chunk[i]) == 1) {
                    g_keep(g.cobs.buf, g.cobs.len);
                }
            } else {
                hda_can_frame_t f;
                int rc = hda_slcan_dec_byte(&g.slcan, g_chunk[i], &f);
                if (rc == 1 && hda_isotp_on_frame(&g.tp, &f, g.now) == 1) {
                    g_keep(g.tp.rx_buf, g.tp.rx_len);
                }
            }
        }
        if (g.link == HDA_LINK_CAN) {
            (void)hda_isotp_poll(&g.tp, g.now);
        }
    }
    fail_msg("ground pump did not settle");
}

static void g_start(uint32_t link)
{
    hda_fsw_cfg_t c;
    hda_isotp_cfg_t ic;
    memset(&g, 0, sizeof g);
    g.link = link;
    g.now = 1000;
    hda_fsw_cfg_default(&c);
    c.link = link;
    memset(hda_fsw_ctx(), 0, sizeof(hda_ctx_t));
    assert_int_equal(hda_fsw_init(&c, capture, NULL, g.now), HDA_OK);
    cap_n = 0;
    hda_cobs_dec_init(&g.cobs, g_cobs_buf, sizeof g_cobs_buf);
    hda_slcan_dec_init(&g.slcan);
    memset(&ic, 0, sizeof ic);
    ic.rx_id = HDA_CAN_ID_TM;
    ic.tx_id = HDA_CAN_ID_TC;
    ic.fd = 1;
    ic.brs = 1;
    ic.frame_len = 64;
    ic.timeout_ms = 1000;
    assert_int_equal(hda_isotp_init(&g.tp, &ic, g_tp_rx, sizeof g_tp_rx, g_tp_tx, sizeof g_tp_tx, g_can_out, NULL),
                     HDA_OK);
}

/* The ground lets the telemetry flow again: the flow control it held back goes out now. */
static void g_release_fc(void)
{
    hda_can_frame_t f;
    g.hold_fc = 0;
    memset(&f, 0, sizeof f);
    f.id = HDA_CAN_ID_TC;
    f.fd = 1;
    f.brs = 1;
    f.len = 3;
    f.data[0] = 0x30;
    assert_int_equal(g_can_out(NULL, &f), 0);
    g_pump();
}

/* Encoded telecommand packets, appended to g_tcbuf (serial: COBS frames; CAN: sent one by one). */
static uint16_t g_packet(uint16_t apid, const uint8_t *body, size_t bl, uint8_t *pkt, size_t *n)
{
    uint16_t seq = g.seq;
    g.seq = (uint16_t)((g.seq + 1u) % HDA_SPP_SEQ_MOD);
    assert_int_equal(hda_spp_encode(HDA_SPP_TYPE_TC, apid, seq, body, bl, pkt, HDA_SPP_MAX_PACKET, n), HDA_OK);
    return seq;
}

static uint8_t g_pkt[HDA_SPP_MAX_PACKET];
static uint8_t g_batch[4u * HDA_COBS_MAX_ENCODED(HDA_SPP_MAX_PACKET)];
static size_t g_batch_n;

/* Serial: queue a telecommand to go in one read with the others (g_flush). */
static uint16_t g_queue(uint16_t apid, const uint8_t *body, size_t bl)
{
    size_t n = 0, m = 0;
    uint16_t seq = g_packet(apid, body, bl, g_pkt, &n);
    assert_true(g_batch_n + HDA_COBS_MAX_ENCODED(n) + 1u <= sizeof g_batch);
    assert_int_equal(hda_cobs_encode(g_pkt, n, g_batch + g_batch_n, HDA_COBS_MAX_ENCODED(n), &m), HDA_OK);
    g_batch_n += m;
    g_batch[g_batch_n++] = 0;
    return seq;
}

static void g_flush(void)
{
    hda_fsw_rx(g_batch, g_batch_n, g.now);
    g_batch_n = 0;
}

/* One telecommand, sent whole; the FSW's answers are pumped only when pump is 1. */
static uint16_t g_send_np(uint16_t apid, const uint8_t *body, size_t bl, int pump)
{
    uint16_t seq;
    if (g.link == HDA_LINK_SERIAL) {
        seq = g_queue(apid, body, bl);
        g_flush();
    } else {
        size_t n = 0;
        int guard;
        seq = g_packet(apid, body, bl, g_pkt, &n);
        assert_int_equal(hda_isotp_send(&g.tp, g_pkt, n, g.now), HDA_OK);
        for (guard = 0; guard < 100000 && hda_isotp_tx_busy(&g.tp); guard++) {
            g_pump(); /* the FSW's flow control, then our consecutive frames */
        }
        assert_false(hda_isotp_tx_busy(&g.tp));
    }
    if (pump) {
        g_pump();
    }
    return seq;
}

static uint16_t g_send(uint16_t apid, const uint8_t *body, size_t bl) { return g_send_np(apid, body, bl, 1); }

/* Answers (ACK or REJECT) that carry (apid, seq). */
static int g_answers(uint16_t apid, uint16_t seq, int32_t *status, uint32_t *info)
{
    int i, n = 0;
    for (i = 0; i < g.n_tm; i++) {
        const g_tm_t *t = &g.tm[i];
        if (t->apid == HDA_APID_ACK && t->ack.apid == apid && t->ack.seq == seq) {
            if (status != NULL) {
                *status = t->ack.status;
            }
            if (info != NULL) {
                *info = t->ack.info;
            }
            n++;
        } else if (t->apid == HDA_APID_REJECT && t->rej.apid == apid && t->rej.seq == seq) {
            if (status != NULL) {
                *status = t->rej.reason;
            }
            n++;
        }
    }
    return n;
}

/* The one answer of a telecommand: its status (fails when there is not exactly one). */
static int32_t g_status(uint16_t apid, uint16_t seq)
{
    int32_t st = 1;
    assert_int_equal(g_answers(apid, seq, &st, NULL), 1);
    return st;
}

static int g_count(uint16_t apid)
{
    int i, n = 0;
    for (i = 0; i < g.n_tm; i++) {
        n += g.tm[i].apid == apid;
    }
    return n;
}

/* REJECTs of a transfer (apid, seq 0xFFFF) with a reason. */
static int g_transfer_rejects(uint16_t apid, int32_t reason)
{
    int i, n = 0;
    for (i = 0; i < g.n_tm; i++) {
        n += g.tm[i].apid == HDA_APID_REJECT && g.tm[i].rej.apid == apid && g.tm[i].rej.seq == 0xFFFFu &&
             g.tm[i].rej.reason == reason;
    }
    return n;
}

/* ---------------------------------------------------------------------- test scene */
#define T_NC 16u
#define T_NR 16u
#define T_H 20.0

static hda_config_t t_config(uint32_t grid)
{
    hda_config_t c;
    hda_config_default(&c);
    c.sensor.cols = T_NC;
    c.sensor.rows = T_NR;
    c.sensor.f = 64.0;
    c.sensor.cx = (T_NC - 1u) / 2.0;
    c.sensor.cy = (T_NR - 1u) / 2.0;
    c.sensor.range_min = 1.0;
    c.sensor.range_max = 100.0;
    c.sensor.beam_sigma_px = 0.4;
    c.grid.cell = 6.0 / grid;
    c.grid.x0 = -3.0;
    c.grid.y0 = -3.0;
    c.grid.rows = grid;
    c.grid.cols = grid;
    c.reg.enable = 0;
    c.sr.filter_iters = 2u;
    return c;
}

static uint8_t t_body[HDA_SPP_MAX_BODY];

static void t_configure(uint32_t grid)
{
    hda_config_t c = t_config(grid);
    hda_wr_t w;
    uint16_t seq;
    hda_wr_init(&w, t_body, sizeof t_body);
    assert_int_equal(hda_msg_encode_config(&w, &c), HDA_OK);
    seq = g_send(HDA_APID_CONFIGURE, t_body, w.n);
    assert_int_equal(g_status(HDA_APID_CONFIGURE, seq), HDA_OK);
}

/* FRAME body of rows [row0, row0 + nrows) of a nadir view of the plane z = 0 (f32 ranges). */
static size_t t_frame_body(uint32_t number, double time_s, uint32_t row0, uint32_t nrows)
{
    hda_msg_frame_hdr_t h;
    hda_wr_t w;
    uint32_t u, v;
    memset(&h, 0, sizeof h);
    h.number = number;
    h.time_s = time_s;
    h.cols = T_NC;
    h.rows = T_NR;
    h.row0 = (uint16_t)row0;
    h.nrows = (uint16_t)nrows;
    h.format = HDA_RANGE_F32;
    h.range_scale = 1.0;
    h.prior.q.w = 0.0; /* 180 degrees about x: looking down */
    h.prior.q.x = 1.0;
    h.prior.q.y = 0.0;
    h.prior.q.z = 0.0;
    h.prior.t = hda_v3(0.0, 0.0, T_H);
    hda_wr_init(&w, t_body, sizeof t_body);
    assert_int_equal(hda_msg_encode_frame_hdr(&w, &h), HDA_OK);
    for (v = row0; v < row0 + nrows; v++) {
        for (u = 0; u < T_NC; u++) {
            double dx = ((double)u - (T_NC - 1u) / 2.0) / 64.0, dy = ((double)v - (T_NR - 1u) / 2.0) / 64.0;
            hda_wr_f32(&w, (float)(T_H * sqrt(1.0 + dx * dx + dy * dy)));
        }
    }
    assert_int_equal(w.err, 0);
    return w.n;
}

/* A whole frame in one packet: the status of hda_push_frame from its POSE and ACK. */
static int32_t t_frame(uint32_t number, double time_s)
{
    size_t n = t_frame_body(number, time_s, 0, T_NR);
    int before = g_count(HDA_APID_POSE);
    uint16_t seq = g_send(HDA_APID_FRAME, t_body, n);
    int32_t st = g_status(HDA_APID_FRAME, seq);
    assert_int_equal(g_count(HDA_APID_POSE), before + 1);
    assert_int_equal(g.tm[g.n_tm - 2].pose_status, st);
    return st;
}

/* LOAD_DEM body of rows [row0, row0 + nrows) of a rows x cols DEM (z = row index, no hits). */
static size_t t_load_body(uint32_t rows, uint32_t cols, uint32_t row0, uint32_t nrows)
{
    hda_msg_load_dem_t h;
    hda_wr_t w;
    uint32_t i, j;
    memset(&h, 0, sizeof h);
    h.rows = (uint16_t)rows;
    h.cols = (uint16_t)cols;
    h.row0 = (uint16_t)row0;
    h.nrows = (uint16_t)nrows;
    hda_wr_init(&w, t_body, sizeof t_body);
    assert_int_equal(hda_msg_encode_load_dem_hdr(&w, &h), HDA_OK);
    for (i = row0; i < row0 + nrows; i++) {
        for (j = 0; j < cols; j++) {
            hda_wr_f32(&w, (i == 0u) ? 5.0f : 0.01f * (float)j);
        }
    }
    assert_int_equal(w.err, 0);
    return w.n;
}

/* A whole rows x rows DEM in blocks of `block` rows; the status of the last block. */
static int32_t t_load(uint32_t rows, uint32_t cols, uint32_t block)
{
    uint32_t r0;
    int32_t st = 1;
    for (r0 = 0; r0 < rows; r0 += block) {
        uint32_t nr = (rows - r0 < block) ? rows - r0 : block;
        size_t n = t_load_body(rows, cols, r0, nr);
        uint16_t seq = g_send(HDA_APID_LOAD_DEM, t_body, n);
        st = g_status(HDA_APID_LOAD_DEM, seq);
        if (st < 0) {
            break;
        }
    }
    return st;
}

static size_t t_map_req(uint8_t map, uint16_t tile, uint32_t tile_bytes)
{
    hda_msg_map_req_t q;
    hda_wr_t w;
    q.map = map;
    q.tile = tile;
    q.tile_bytes = tile_bytes;
    hda_wr_init(&w, t_body, sizeof t_body);
    assert_int_equal(hda_msg_encode_map_req(&w, &q), HDA_OK);
    return w.n;
}

static uint8_t t_reset_body[4] = { 0, 0, 0, 0 };

/* The tiles of a download, in order, from telemetry index `from`: all of one tiling. */
static int t_tiles_consistent(int from, uint16_t n_tiles, uint16_t rows_per_tile)
{
    int i, k = 0;
    for (i = from; i < g.n_tm; i++) {
        const hda_msg_map_tile_t *t = &g.tm[i].tile;
        if (g.tm[i].apid != HDA_APID_MAP_TILE) {
            continue;
        }
        assert_int_equal(t->tile, k);
        assert_int_equal(t->n_tiles, n_tiles);
        assert_int_equal(t->row0, k * rows_per_tile);
        assert_true(t->nrows == rows_per_tile || t->row0 + t->nrows == t->rows);
        k++;
    }
    return k;
}

/* ---------------------------------------------------------------------- defect 1 */
/* A command that arrives while a download runs: the download still gets its one ACK
 * (HDA_ERR_ABORTED, info = tiles sent), the command its own. Serial: the two in one read (the
 * whole map goes out before the next command is read); CAN on a 256 x 256 map: the ground holds
 * back its flow control, so the download is mid-stream (16 tiles, about 12 fit the queue). */
static void dl_then(uint32_t link, uint16_t apid2, const uint8_t *b2, size_t n2)
{
    uint16_t s_map, s2;
    int32_t st = 1;
    uint32_t info = 0;
    uint32_t grid = (link == HDA_LINK_SERIAL) ? 128u : 256u;
    uint16_t nt = (link == HDA_LINK_SERIAL) ? 4u : 16u, rpt = (uint16_t)(grid / nt);
    int i, ack_at = -1;
    g_start(link);
    t_configure(grid);
    assert_int_equal(t_load(grid, grid, 60), HDA_OK);
    g.n_tm = 0;
    if (link == HDA_LINK_SERIAL) {
        s_map = g_queue(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 0));
        s2 = g_queue(apid2, b2, n2);
        g_flush();
        g_pump();
    } else {
        g.hold_fc = 1;
        s_map = g_send_np(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 0), 1);
        assert_true(hda_fsw_tx_pending());
        s2 = g_send_np(apid2, b2, n2, 0);
        g_release_fc();
    }
    assert_int_equal(g_answers(HDA_APID_MAP_REQUEST, s_map, &st, &info), 1);
    for (i = 0; i < g.n_tm; i++) {
        if (g.tm[i].apid == HDA_APID_ACK && g.tm[i].ack.apid == HDA_APID_MAP_REQUEST && g.tm[i].ack.seq == s_map) {
            ack_at = i;
        }
    }
    /* the tiles before the download's ACK are its own, in its own tiling */
    {
        int k = 0;
        for (i = 0; i < ack_at; i++) {
            if (g.tm[i].apid == HDA_APID_MAP_TILE) {
                assert_int_equal(g.tm[i].tile.tile, k);
                assert_int_equal(g.tm[i].tile.n_tiles, nt);
                assert_int_equal(g.tm[i].tile.row0, k * rpt);
                assert_int_equal(g.tm[i].tile.nrows, rpt);
                k++;
            }
        }
        if (st == HDA_OK) {
            assert_int_equal(k, nt);
        } else {
            assert_int_equal(k, info);
        }
    }
    if (link == HDA_LINK_SERIAL) {
        assert_int_equal(st, HDA_OK); /* complete before the next command was read */
        assert_int_equal(info, nt);
        assert_int_equal(g_status(apid2, s2), HDA_OK);
    } else if (apid2 == HDA_APID_MAP_REQUEST) {
        /* refused while the first one runs; the first one completes */
        assert_int_equal(g_status(apid2, s2), HDA_ERR_BUSY);
        assert_int_equal(st, HDA_OK);
        assert_int_equal(info, nt);
    } else {
        assert_int_equal(g_status(apid2, s2), HDA_OK);
        assert_int_equal(st, HDA_ERR_ABORTED);
        assert_true(info > 0u && info < nt);
    }
    assert_int_equal(hda_fsw_counters()[HDA_CNT_TX_DROPS], 0);
}

static void test_dl_reset_mid_download_serial(void **state)
{
    (void)state;
    dl_then(HDA_LINK_SERIAL, HDA_APID_RESET, t_reset_body, 4);
}

static void test_dl_reset_mid_download_can(void **state)
{
    (void)state;
    dl_then(HDA_LINK_CAN, HDA_APID_RESET, t_reset_body, 4);
}

static void test_dl_configure_mid_download(void **state)
{
    hda_config_t c = t_config(256);
    hda_wr_t w;
    static uint8_t cb[HDA_MSG_CONFIG_LEN];
    (void)state;
    hda_wr_init(&w, cb, sizeof cb);
    assert_int_equal(hda_msg_encode_config(&w, &c), HDA_OK);
    dl_then(HDA_LINK_CAN, HDA_APID_CONFIGURE, cb, w.n);
}

static void test_dl_single_tile_mid_download_serial(void **state)
{
    static uint8_t q[HDA_MSG_MAP_REQ_LEN];
    (void)state;
    memcpy(q, t_body, 0);
    {
        hda_msg_map_req_t r = { HDA_MAP_DEM, 3u, 1024u };
        hda_wr_t w;
        hda_wr_init(&w, q, sizeof q);
        assert_int_equal(hda_msg_encode_map_req(&w, &r), HDA_OK);
    }
    dl_then(HDA_LINK_SERIAL, HDA_APID_MAP_REQUEST, q, sizeof q);
}

static void test_dl_single_tile_mid_download_can(void **state)
{
    static uint8_t q[HDA_MSG_MAP_REQ_LEN];
    hda_msg_map_req_t r = { HDA_MAP_DEM, 3u, 1024u };
    hda_wr_t w;
    (void)state;
    hda_wr_init(&w, q, sizeof q);
    assert_int_equal(hda_msg_encode_map_req(&w, &r), HDA_OK);
    dl_then(HDA_LINK_CAN, HDA_APID_MAP_REQUEST, q, sizeof q);
}

/* Idle: a single-tile request has its own tiling and does not touch the next download. */
static void test_dl_single_tile_then_all(void **state)
{
    uint16_t s1, s2;
    uint32_t info = 0;
    int32_t st = 1;
    int i, first;
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(128);
    assert_int_equal(t_load(128, 128, 64), HDA_OK);
    g.n_tm = 0;
    s1 = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 3u, 1024u));
    assert_int_equal(g_answers(HDA_APID_MAP_REQUEST, s1, &st, &info), 1);
    assert_int_equal(st, HDA_OK);
    assert_int_equal(info, 64); /* 2 rows of 512 bytes a tile */
    assert_int_equal(g.tm[0].apid, HDA_APID_MAP_TILE);
    assert_int_equal(g.tm[0].tile.row0, 6);
    assert_int_equal(g.tm[0].tile.nrows, 2);
    first = g.n_tm;
    s2 = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 0));
    assert_int_equal(g_answers(HDA_APID_MAP_REQUEST, s2, &st, &info), 1);
    assert_int_equal(st, HDA_OK);
    assert_int_equal(info, 4);
    assert_int_equal(t_tiles_consistent(first, 4, 32), 4);
    for (i = first; i < g.n_tm; i++) {
        if (g.tm[i].apid == HDA_APID_ACK) {
            assert_int_equal(i, g.n_tm - 1); /* the ACK comes after the last tile */
        }
    }
}

/* ---------------------------------------------------------------------- defect 2 */
static void test_load_dem_shape_checked(void **state)
{
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(128);
    /* 64 x 256 has the cells of 128 x 128 but not its shape */
    assert_int_equal(t_load(64, 256, 32), HDA_ERR_DEM_SHAPE);
    assert_int_equal(hda_fsw_ctx()->state, HDA_STATE_EMPTY);
    assert_int_equal(t_load(128, 128, 64), HDA_OK);
    assert_near(hda_dem(hda_fsw_ctx())[0], 5.0, 0.0);           /* row 0 of the upload is grid row 0 */
    assert_near(hda_dem(hda_fsw_ctx())[128 + 1], 0.01, 1e-6);   /* row 1 is not part of the ridge */
}

/* FINISH_DEM answers ANCHOR (the map frame against its anchor, docs/icd.md 4.7) and then its ACK when the
 * finish succeeds, the ACK alone when it fails (a map without data). */
static void test_finish_sends_anchor_before_ack(void **state)
{
    uint16_t seq;
    int n0;
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(48);
    n0 = g.n_tm;
    seq = g_send(HDA_APID_FINISH_DEM, NULL, 0);
    assert_true(g_status(HDA_APID_FINISH_DEM, seq) < 0); /* no frame: nothing to finish */
    assert_int_equal(g_count(HDA_APID_ANCHOR), 0);
    assert_int_equal(g.n_tm, n0 + 1);
    assert_int_equal(t_frame(7, 0.1), HDA_OK);
    assert_int_equal(t_frame(8, 0.2), HDA_OK);
    assert_int_equal(t_frame(9, 0.3), HDA_OK);
    n0 = g.n_tm;
    seq = g_send(HDA_APID_FINISH_DEM, NULL, 0);
    assert_int_equal(g_status(HDA_APID_FINISH_DEM, seq), HDA_OK);
    assert_int_equal(g.n_tm, n0 + 2);
    assert_int_equal(g.tm[n0].apid, HDA_APID_ANCHOR);
    assert_int_equal(g.tm[n0 + 1].apid, HDA_APID_ACK);
    assert_int_equal(g.tm[n0].anchor.number, 7); /* the map's first frame */
    assert_true(g.tm[n0].anchor.status == HDA_REANCHOR_PRIOR || g.tm[n0].anchor.status == HDA_REANCHOR_DONE);
    {
        hda_reanchor_t ra;
        assert_int_equal(hda_reanchor_result(hda_fsw_ctx(), &ra), HDA_OK);
        assert_memory_equal(&ra, &g.tm[n0].anchor, sizeof ra); /* the library's record, as it is */
    }
}

/* ---------------------------------------------------------------------- defect 3 */
static void test_bogus_frame_does_not_wedge(void **state)
{
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(48);
    assert_int_equal(t_frame(1, 0.1), HDA_OK);
    assert_int_equal(t_frame(2, 0.2), HDA_OK);
    assert_int_equal(t_frame(3, 1e300), HDA_ERR_FRAME_ORDER); /* refused: outside the window */
    assert_int_equal(t_frame(3, 0.3), HDA_OK);                 /* and the order state did not move */
    assert_int_equal(t_frame(0xFFFFFFFFu, 0.4), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(4, 0.4), HDA_OK);
    assert_int_equal(t_frame(4 + HDA_FSW_FRAME_GAP_MAX + 1u, 0.5), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(5, 0.4 + 1e-3 * HDA_FSW_TIME_GAP_MAX_MS + 0.01), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(4 + HDA_FSW_FRAME_GAP_MAX, 0.5), HDA_OK); /* the edge of the window */
    assert_int_equal(hda_fsw_ctx()->frames, 5);
    /* several refused frames, even consistent ones, never replace a map of more than one frame */
    assert_int_equal(t_frame(1, 0.01), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(2, 0.02), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(3, 0.03), HDA_ERR_FRAME_ORDER);
    assert_int_equal(hda_fsw_ctx()->frames, 5);
}

static void test_bogus_first_frame_resync(void **state)
{
    uint16_t seq;
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(48);
    assert_int_equal(t_frame(0xFFFFFFF0u, 1e300), HDA_OK); /* the first frame of a map orders it */
    assert_int_equal(t_frame(1, 0.1), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(2, 0.2), HDA_OK); /* two consistent frames: the one-frame map restarts */
    assert_int_equal(hda_fsw_ctx()->frames, 1);
    assert_int_equal(hda_fsw_ctx()->last_number, 2);
    assert_int_equal(t_frame(3, 0.3), HDA_OK);
    assert_int_equal(hda_fsw_ctx()->frames, 2);
    seq = g_send(HDA_APID_RESET, t_reset_body, 4);
    assert_int_equal(g_status(HDA_APID_RESET, seq), HDA_OK);
    /* two refused frames that are not consistent with each other do not restart it */
    assert_int_equal(t_frame(1000, 100.0), HDA_OK);
    assert_int_equal(t_frame(1, 0.1), HDA_ERR_FRAME_ORDER);
    assert_int_equal(t_frame(5000, 0.2), HDA_ERR_FRAME_ORDER);
    assert_int_equal(hda_fsw_ctx()->last_number, 1000);
}

/* ---------------------------------------------------------------------- defect 4 */
/* A CONFIGURE that the library refuses, while a frame, a DEM load and a download are in flight:
 * each of them is answered. */
static void test_refused_configure_answers_in_flight(void **state)
{
    hda_config_t c = t_config(256);
    hda_wr_t w;
    static uint8_t cb[HDA_MSG_CONFIG_LEN];
    uint16_t s_f, s_l, s_map, s_c;
    int32_t st = 1;
    (void)state;
    g_start(HDA_LINK_CAN);
    t_configure(256);
    assert_int_equal(t_load(256, 256, 60), HDA_OK);
    c.grid.cell = -1.0;
    hda_wr_init(&w, cb, sizeof cb);
    assert_int_equal(hda_msg_encode_config(&w, &c), HDA_OK);
    g.n_tm = 0;
    s_f = g_send(HDA_APID_FRAME, t_body, t_frame_body(1, 0.1, 0, 8));
    assert_int_equal(g_status(HDA_APID_FRAME, s_f), HDA_OK);
    s_l = g_send(HDA_APID_LOAD_DEM, t_body, t_load_body(256, 256, 0, 60));
    assert_int_equal(g_status(HDA_APID_LOAD_DEM, s_l), HDA_OK);
    g.hold_fc = 1;
    s_map = g_send_np(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 0), 1);
    s_c = g_send_np(HDA_APID_CONFIGURE, cb, w.n, 0);
    g_release_fc();
    assert_int_equal(g_status(HDA_APID_CONFIGURE, s_c), HDA_ERR_CELL_SIZE);
    assert_int_equal(g_answers(HDA_APID_MAP_REQUEST, s_map, &st, NULL), 1);
    assert_int_equal(st, HDA_ERR_ABORTED);
    assert_int_equal(g_transfer_rejects(HDA_APID_FRAME, HDA_ERR_ABORTED), 1);
    assert_int_equal(g_transfer_rejects(HDA_APID_LOAD_DEM, HDA_ERR_ABORTED), 1);
    /* the rest of the frame is out of sequence now */
    s_f = g_send(HDA_APID_FRAME, t_body, t_frame_body(1, 0.1, 8, 8));
    assert_int_equal(g_status(HDA_APID_FRAME, s_f), HDA_ERR_SEQUENCE);
}

static void test_reset_mode_checked(void **state)
{
    uint8_t b[4] = { 0, 0, 0, 7 };
    uint16_t seq;
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(48);
    assert_int_equal(t_frame(1, 0.1), HDA_OK);
    seq = g_send(HDA_APID_RESET, b, 4);
    assert_int_equal(g_status(HDA_APID_RESET, seq), HDA_ERR_MSG);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_MSG], 1);
    assert_int_equal(hda_fsw_ctx()->frames, 1); /* not executed */
}

/* CAN: a new first frame that interrupts a telecommand's transfer: REJECT and counted. */
static void test_can_interrupted_transfer_reported(void **state)
{
    uint16_t seq;
    size_t n = 0;
    uint32_t before;
    (void)state;
    g_start(HDA_LINK_CAN);
    t_configure(48);
    before = hda_fsw_counters()[HDA_CNT_REJ_SEQUENCE];
    g.n_tm = 0;
    /* a FRAME that stops after its first frame and two consecutive frames */
    (void)g_packet(HDA_APID_FRAME, t_body, t_frame_body(1, 0.1, 0, T_NR), g_pkt, &n);
    assert_int_equal(hda_isotp_send(&g.tp, g_pkt, n, g.now), HDA_OK);
    g_pump();                    /* FC from the FSW: our CFs go out ... */
    assert_false(hda_isotp_tx_busy(&g.tp));
    hda_fsw_init(NULL, NULL, NULL, 0); /* (no-op: refused) */
    /* ... so interrupt a second transfer instead: first frame only, then a new message */
    (void)g_packet(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 0, T_NR), g_pkt, &n);
    {
        hda_can_frame_t f;
        char line[HDA_SLCAN_MAX_LINE + 1u];
        size_t ln = 0;
        memset(&f, 0, sizeof f);
        f.id = HDA_CAN_ID_TC;
        f.fd = 1;
        f.brs = 1;
        f.len = 64;
        f.data[0] = (uint8_t)(0x10u | (n >> 8));
        f.data[1] = (uint8_t)n;
        memcpy(f.data + 2, g_pkt, 62);
        assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &ln), HDA_OK);
        hda_fsw_rx((const uint8_t *)line, ln, g.now);
    }
    g_pump();
    seq = g_send(HDA_APID_STATUS_REQUEST, NULL, 0);
    assert_int_equal(g_status(HDA_APID_STATUS_REQUEST, seq), HDA_OK);
    assert_int_equal(g_transfer_rejects(0xFFFFu, HDA_ERR_ABORTED), 1);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_SEQUENCE], before + 1u);
}

/* CAN: telemetry lost for want of a flow control is a tx_drop, not a rejected telecommand. */
static void test_can_lost_flow_control_is_tx_drop(void **state)
{
    uint32_t rej_to, drops;
    (void)state;
    g_start(HDA_LINK_CAN);
    t_configure(48);
    rej_to = hda_fsw_counters()[HDA_CNT_REJ_TIMEOUT];
    drops = hda_fsw_counters()[HDA_CNT_TX_DROPS];
    g.hold_fc = 1;
    g.n_tm = 0;
    (void)g_send(HDA_APID_STATUS_REQUEST, NULL, 0); /* STATUS needs a first frame and a flow control */
    g.now += 1000;
    hda_fsw_poll(g.now);
    g.hold_fc = 0;
    g_pump();
    assert_int_equal(hda_fsw_counters()[HDA_CNT_REJ_TIMEOUT], rej_to);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_TX_DROPS], drops + 1u);
    assert_int_equal(g_count(HDA_APID_REJECT), 0);
    assert_int_equal(g_count(HDA_APID_ACK), 1); /* the ACK (a single frame) came after it */
}

/* A stalled DEM load times out under its own APID, measured from its own last block. */
static void test_stalled_load_dem_timeout(void **state)
{
    uint16_t seq;
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(128);
    g.n_tm = 0;
    seq = g_send(HDA_APID_LOAD_DEM, t_body, t_load_body(128, 128, 0, 64));
    assert_int_equal(g_status(HDA_APID_LOAD_DEM, seq), HDA_OK);
    g.now += 4000;
    g_pump();
    seq = g_send(HDA_APID_LOAD_DEM, t_body, t_load_body(128, 128, 0, 64)); /* a new start, 4 s later */
    assert_int_equal(g_transfer_rejects(HDA_APID_LOAD_DEM, HDA_ERR_ABORTED), 1);
    g.now += 4999;
    g_pump();
    assert_int_equal(g_count(HDA_APID_REJECT), 1);
    g.now += 1;
    g_pump();
    assert_int_equal(g_transfer_rejects(HDA_APID_LOAD_DEM, HDA_ERR_TIMEOUT), 1);
    assert_int_equal(g_transfer_rejects(HDA_APID_FRAME, HDA_ERR_TIMEOUT), 0);
}

/* ---------------------------------------------------------------------- assembly, downlink */
/* Frames in row blocks: in order they make one frame; out of order, a gap, a changed header or a
 * block past the end are refused and drop the frame; a new row 0 drops the old one (reported). */
static void test_frame_reassembly(void **state)
{
    uint16_t s;
    (void)state;
    g_start(HDA_LINK_SERIAL);
    t_configure(48);
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(1, 0.1, 0, 5));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_OK);
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(1, 0.1, 5, 5));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_OK);
    assert_int_equal(g_count(HDA_APID_POSE), 0);
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(1, 0.1, 10, 6));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_OK);
    assert_int_equal(g_count(HDA_APID_POSE), 1);
    assert_int_equal(hda_fsw_ctx()->frames, 1);
    /* a gap */
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 0, 8));
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 9, 7));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_ERR_SEQUENCE);
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 8, 8));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_ERR_SEQUENCE); /* the frame was dropped */
    /* another frame number in the second block */
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 0, 8));
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(3, 0.2, 8, 8));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_ERR_SEQUENCE);
    /* a restart: the unfinished frame is reported, the new one completes */
    g.n_tm = 0;
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 0, 8));
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 0, 8));
    assert_int_equal(g_transfer_rejects(HDA_APID_FRAME, HDA_ERR_ABORTED), 1);
    s = g_send(HDA_APID_FRAME, t_body, t_frame_body(2, 0.2, 8, 8));
    assert_int_equal(g_status(HDA_APID_FRAME, s), HDA_OK);
    assert_int_equal(hda_fsw_ctx()->frames, 2);
}

/* The assembler itself. */
static void test_rowasm_unit(void **state)
{
    hda_rowasm_t a;
    hda_rowasm_key_t k = { 7u, 10u, 4u, 1u, 0u }, k2 = k;
    uint32_t fl = 9;
    (void)state;
    hda_rowasm_init(&a, 0x102);
    assert_int_equal(hda_rowasm_block(&a, &k, 3, 2, 0, &fl), HDA_ERR_SEQUENCE); /* no start */
    assert_int_equal(fl, 0);
    assert_int_equal(hda_rowasm_block(&a, &k, 0, 0, 0, &fl), HDA_ERR_RANGE);
    assert_int_equal(hda_rowasm_block(&a, &k, 0, 11, 0, &fl), HDA_ERR_RANGE);
    assert_false(a.active);
    assert_int_equal(hda_rowasm_block(&a, &k, 0, 4, 10, &fl), HDA_ROWASM_MORE);
    assert_int_equal(hda_rowasm_block(&a, &k, 4, 7, 11, &fl), HDA_ERR_RANGE); /* past the end: kept */
    assert_true(a.active);
    assert_false(hda_rowasm_expired(&a, 109, 100));
    assert_true(hda_rowasm_expired(&a, 110, 100));
    assert_int_equal(hda_rowasm_block(&a, &k, 4, 3, 20, &fl), HDA_ROWASM_MORE);
    assert_false(hda_rowasm_expired(&a, 110, 100));
    k2.extra = 1;
    assert_int_equal(hda_rowasm_block(&a, &k2, 7, 3, 21, &fl), HDA_ERR_SEQUENCE);
    assert_false(a.active);
    assert_int_equal(hda_rowasm_block(&a, &k, 0, 4, 30, &fl), HDA_ROWASM_MORE);
    assert_int_equal(fl, 0);
    assert_int_equal(hda_rowasm_block(&a, &k, 0, 10, 31, &fl), HDA_ROWASM_DONE);
    assert_int_equal(fl, HDA_ROWASM_FLAG_RESTARTED);
    assert_false(a.active);
    assert_int_equal(hda_rowasm_abort(&a), 0);
    assert_int_equal(hda_rowasm_block(NULL, &k, 0, 1, 0, NULL), HDA_ERR_NULL);
    /* the clock wraps */
    assert_int_equal(hda_rowasm_block(&a, &k, 0, 1, 0xFFFFFFF0u, NULL), HDA_ROWASM_MORE);
    assert_false(hda_rowasm_expired(&a, 0x10u, 100));
    assert_true(hda_rowasm_expired(&a, 0x60u, 100));
    assert_int_equal(hda_rowasm_abort(&a), 1);
}

/* The telemetry ring. */
static void test_txq_unit(void **state)
{
    static uint8_t buf[64];
    uint8_t p[40], o[40];
    hda_txq_t q;
    size_t n = 0, i, k;
    (void)state;
    assert_int_equal(hda_txq_init(&q, buf, 4), HDA_ERR_RANGE);
    assert_int_equal(hda_txq_init(&q, buf, sizeof buf), HDA_OK);
    assert_int_equal(hda_txq_get(&q, o, sizeof o, &n), HDA_ERR_STATE);
    assert_int_equal(hda_txq_put(&q, p, 0), HDA_ERR_LENGTH);
    assert_int_equal(hda_txq_put(&q, p, 61), HDA_ERR_LENGTH);
    for (k = 0; k < 50; k++) { /* wrap around many times, packets of changing length */
        size_t len = 1u + (k * 7u) % 25u;
        for (i = 0; i < len; i++) {
            p[i] = (uint8_t)(k + i);
        }
        assert_int_equal(hda_txq_put(&q, p, len), HDA_OK);
        assert_int_equal(hda_txq_count(&q), 1);
        assert_int_equal(hda_txq_get(&q, o, sizeof o, &n), HDA_OK);
        assert_int_equal(n, len);
        assert_memory_equal(o, p, len);
    }
    assert_int_equal(hda_txq_put(&q, p, 30), HDA_OK);
    assert_int_equal(hda_txq_room(&q, 27), 0);
    assert_int_equal(hda_txq_put(&q, p, 27), HDA_ERR_OVERFLOW);
    assert_int_equal(hda_txq_put(&q, p, 26), HDA_OK);
    assert_int_equal(hda_txq_count(&q), 2);
    assert_int_equal(hda_txq_get(&q, o, 10, &n), HDA_ERR_OVERFLOW); /* too long for the caller: dropped */
    assert_int_equal(hda_txq_get(&q, o, sizeof o, &n), HDA_OK);
    assert_int_equal(n, 26);
    assert_int_equal(hda_txq_count(&q), 0);
}

/* The downlink: the tiles of a map request, on both links, and refused requests. */
static void dl_all(uint32_t link)
{
    uint16_t s;
    uint32_t info = 0;
    int32_t st = 1;
    g_start(link);
    s = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 0));
    assert_int_equal(g_status(HDA_APID_MAP_REQUEST, s), HDA_ERR_NOT_INIT);
    t_configure(128);
    s = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_CLASS, 0xFFFFu, 0));
    assert_int_equal(g_status(HDA_APID_MAP_REQUEST, s), HDA_OK); /* the class map exists (all zero) */
    assert_int_equal(t_load(128, 128, 64), HDA_OK);
    g.n_tm = 0;
    s = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 3000u));
    assert_int_equal(g_answers(HDA_APID_MAP_REQUEST, s, &st, &info), 1);
    assert_int_equal(st, HDA_OK);
    assert_int_equal(info, 26); /* 5 rows of 512 bytes a tile */
    assert_int_equal(t_tiles_consistent(0, 26, 5), 26);
    assert_int_equal(g.tm[g.n_tm - 1].apid, HDA_APID_ACK);
    s = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 26u, 3000u));
    assert_int_equal(g_status(HDA_APID_MAP_REQUEST, s), HDA_ERR_RANGE);
    s = g_send(HDA_APID_MAP_REQUEST, t_body, t_map_req(9u, 0xFFFFu, 0));
    assert_int_equal(g_status(HDA_APID_MAP_REQUEST, s), HDA_ERR_MSG);
    assert_false(hda_fsw_tx_pending());
}

static void test_downlink_serial(void **state)
{
    (void)state;
    dl_all(HDA_LINK_SERIAL);
}

static void test_downlink_can(void **state)
{
    (void)state;
    dl_all(HDA_LINK_CAN);
    assert_int_equal(hda_fsw_counters()[HDA_CNT_TX_DROPS], 0);
}

/* Over CAN, a status request in the middle of a download is served and the download goes on. */
static void test_dl_status_served_mid_download_can(void **state)
{
    uint16_t s_map, s_st;
    int32_t st = 1;
    uint32_t info = 0;
    (void)state;
    g_start(HDA_LINK_CAN);
    t_configure(256);
    assert_int_equal(t_load(256, 256, 60), HDA_OK);
    g.n_tm = 0;
    g.hold_fc = 1;
    s_map = g_send_np(HDA_APID_MAP_REQUEST, t_body, t_map_req(HDA_MAP_DEM, 0xFFFFu, 0), 1);
    s_st = g_send_np(HDA_APID_STATUS_REQUEST, NULL, 0, 0);
    g_release_fc();
    assert_int_equal(g_status(HDA_APID_STATUS_REQUEST, s_st), HDA_OK);
    assert_int_equal(g_answers(HDA_APID_MAP_REQUEST, s_map, &st, &info), 1);
    assert_int_equal(st, HDA_OK);
    assert_int_equal(info, 16);
    assert_int_equal(g_count(HDA_APID_MAP_TILE), 16);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_roundtrip),       cmocka_unit_test(test_each_rejection_counted),
        cmocka_unit_test(test_partial_packet_timeout), cmocka_unit_test(test_commands_before_configure),
        cmocka_unit_test(test_can_status),
        cmocka_unit_test(test_dl_reset_mid_download_serial),
        cmocka_unit_test(test_dl_reset_mid_download_can),
        cmocka_unit_test(test_dl_configure_mid_download),
        cmocka_unit_test(test_dl_single_tile_mid_download_serial),
        cmocka_unit_test(test_dl_single_tile_mid_download_can),
        cmocka_unit_test(test_dl_single_tile_then_all),
        cmocka_unit_test(test_load_dem_shape_checked),
        cmocka_unit_test(test_finish_sends_anchor_before_ack),
        cmocka_unit_test(test_bogus_frame_does_not_wedge),
        cmocka_unit_test(test_bogus_first_frame_resync),
        cmocka_unit_test(test_refused_configure_answers_in_flight),
        cmocka_unit_test(test_reset_mode_checked),
        cmocka_unit_test(test_can_interrupted_transfer_reported),
        cmocka_unit_test(test_can_lost_flow_control_is_tx_drop),
        cmocka_unit_test(test_stalled_load_dem_timeout),
        cmocka_unit_test(test_frame_reassembly),
        cmocka_unit_test(test_rowasm_unit),
        cmocka_unit_test(test_txq_unit),
        cmocka_unit_test(test_downlink_serial),
        cmocka_unit_test(test_downlink_can),
        cmocka_unit_test(test_dl_status_served_mid_download_can),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
