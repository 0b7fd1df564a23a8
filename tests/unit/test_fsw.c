/* hda_fsw application logic (OS-free part), driven byte by byte with a fake
 * clock: every rejection reason is counted and the next good packet served. */
#include "hda_test.h"
#include "../../fsw/src/app/fsw.c"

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_status_roundtrip),       cmocka_unit_test(test_each_rejection_counted),
        cmocka_unit_test(test_partial_packet_timeout), cmocka_unit_test(test_commands_before_configure),
        cmocka_unit_test(test_can_status),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
