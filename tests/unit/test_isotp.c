/* ISO-TP: segmentation against shared vectors, reassembly, flow control,
 * sequence errors, overflow and timeouts on a caller-driven clock. */
#include <stdio.h>

#include "hda_test.h"
#include "hda/hda_status.h"
#include "link/isotp.h"
#include "../vectors/link_vectors.h"

#define MAXF 1024
static hda_can_frame_t sent[MAXF];
static int n_sent;
static uint8_t rxb[8192], txb[8192];

static int capture(void *user, const hda_can_frame_t *f)
{
    (void)user;
    if (n_sent < MAXF) {
        sent[n_sent] = *f;
    }
    n_sent++;
    return 0;
}

static void setup_tp(hda_isotp_t *t, int fd, uint8_t bs)
{
    hda_isotp_cfg_t c;
    memset(&c, 0, sizeof c);
    c.rx_id = 0x6A0;
    c.tx_id = 0x6A8;
    c.fd = (uint8_t)fd;
    c.frame_len = fd ? 64 : 8;
    c.block_size = bs;
    c.timeout_ms = 1000;
    assert_int_equal(hda_isotp_init(t, &c, rxb, sizeof rxb, txb, sizeof txb, capture, NULL), HDA_OK);
    n_sent = 0;
}

static hda_can_frame_t mkframe(uint32_t id, const uint8_t *d, size_t n, int fd)
{
    hda_can_frame_t f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = (uint8_t)n;
    f.fd = (uint8_t)fd;
    memcpy(f.data, d, n);
    return f;
}

static const uint8_t *vec_msg[] = { isotp_msg0, isotp_msg1, isotp_msg2, isotp_msg3, isotp_msg4, isotp_msg5, isotp_msg6 };
static const size_t *vec_len[] = { &isotp_msg0_len, &isotp_msg1_len, &isotp_msg2_len, &isotp_msg3_len,
                                   &isotp_msg4_len, &isotp_msg5_len, &isotp_msg6_len };
static const uint8_t *vec_frames[] = { isotp_frames0, isotp_frames1, isotp_frames2, isotp_frames3,
                                       isotp_frames4, isotp_frames5, isotp_frames6 };
static const uint8_t *vec_flen[] = { isotp_flen0, isotp_flen1, isotp_flen2, isotp_flen3, isotp_flen4, isotp_flen5, isotp_flen6 };
static const int vec_nframes[] = { ISOTP_V0_NFRAMES, ISOTP_V1_NFRAMES, ISOTP_V2_NFRAMES, ISOTP_V3_NFRAMES,
                                   ISOTP_V4_NFRAMES, ISOTP_V5_NFRAMES, ISOTP_V6_NFRAMES };
static const int vec_fd[] = { ISOTP_V0_FD, ISOTP_V1_FD, ISOTP_V2_FD, ISOTP_V3_FD, ISOTP_V4_FD, ISOTP_V5_FD, ISOTP_V6_FD };

static void test_segment_vectors(void **state)
{
    int v;
    (void)state;
    assert_int_equal(N_ISOTP_V, 7);
    for (v = 0; v < N_ISOTP_V; v++) {
        hda_isotp_t t;
        const uint8_t *fp = vec_frames[v];
        int i;
        setup_tp(&t, vec_fd[v], 0);
        assert_int_equal(hda_isotp_send(&t, vec_msg[v], *vec_len[v], 0), HDA_OK);
        if (vec_nframes[v] > 1) {
            const uint8_t fc[3] = { 0x30, 0, 0 };
            hda_can_frame_t f = mkframe(0x6A0, fc, 3, vec_fd[v]);
            assert_int_equal(n_sent, 1);
            assert_true(hda_isotp_tx_busy(&t));
            assert_int_equal(hda_isotp_on_frame(&t, &f, 1), 0);
            assert_int_equal(hda_isotp_poll(&t, 1), HDA_OK);
        }
        assert_false(hda_isotp_tx_busy(&t));
        assert_int_equal(n_sent, vec_nframes[v]);
        for (i = 0; i < vec_nframes[v]; i++) {
            assert_int_equal(sent[i].id, 0x6A8);
            assert_int_equal(sent[i].len, vec_flen[v][i]);
            assert_memory_equal(sent[i].data, fp, sent[i].len);
            fp += vec_flen[v][i];
        }
    }
}

static void test_reassemble_vectors(void **state)
{
    int v;
    (void)state;
    for (v = 0; v < N_ISOTP_V; v++) {
        hda_isotp_t t;
        const uint8_t *fp = vec_frames[v];
        int i, rc = 0;
        setup_tp(&t, vec_fd[v], 0);
        for (i = 0; i < vec_nframes[v]; i++) {
            hda_can_frame_t f = mkframe(0x6A0, fp, vec_flen[v][i], vec_fd[v]);
            fp += vec_flen[v][i];
            rc = hda_isotp_on_frame(&t, &f, (uint32_t)i);
            if (i == 0 && vec_nframes[v] > 1) {
                /* flow control: CTS, BS 0, STmin 0 on the TM identifier */
                assert_int_equal(n_sent, 1);
                assert_int_equal(sent[0].id, 0x6A8);
                assert_int_equal(sent[0].data[0], 0x30);
                assert_int_equal(sent[0].data[1], 0);
            }
        }
        assert_int_equal(rc, 1);
        assert_int_equal(t.rx_len, *vec_len[v]);
        assert_memory_equal(t.rx_buf, vec_msg[v], t.rx_len);
    }
}

static void test_wrong_sn_then_recover(void **state)
{
    hda_isotp_t t;
    hda_can_frame_t f;
    const uint8_t *fp = isotp_frames3; /* 200 bytes, FD: FF + 3 CF */
    (void)state;
    setup_tp(&t, 1, 0);
    f = mkframe(0x6A0, fp, isotp_flen3[0], 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0), 0);
    fp += isotp_flen3[0] + isotp_flen3[1]; /* skip CF 1 */
    f = mkframe(0x6A0, fp, isotp_flen3[2], 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0), HDA_ERR_SEQUENCE);
    fp += isotp_flen3[2];
    f = mkframe(0x6A0, fp, isotp_flen3[3], 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0), 0); /* rest of the abandoned message: ignored */
    assert_int_equal(t.err_sequence, 1);
    assert_int_equal(t.ignored_cf, 1);
    f = mkframe(0x6A0, isotp_frames0, isotp_flen0[0], 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0), 1);
    assert_int_equal(t.rx_len, isotp_msg0_len);
}

static void test_rx_timeout(void **state)
{
    hda_isotp_t t;
    hda_can_frame_t f;
    (void)state;
    setup_tp(&t, 1, 0);
    f = mkframe(0x6A0, isotp_frames3, isotp_flen3[0], 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0xFFFFFF00u), 0); /* deadline wraps */
    assert_true(hda_isotp_rx_busy(&t));
    assert_int_equal(hda_isotp_poll(&t, 0xFFFFFF00u + 999u), HDA_OK);
    assert_int_equal(hda_isotp_poll(&t, 0xFFFFFF00u + 1000u), HDA_ERR_TIMEOUT);
    assert_false(hda_isotp_rx_busy(&t));
    assert_int_equal(t.err_timeout, 1);
}

static void test_tx_timeout_and_overflow_fc(void **state)
{
    hda_isotp_t t;
    hda_can_frame_t f;
    const uint8_t ovfl[3] = { 0x32, 0, 0 };
    (void)state;
    setup_tp(&t, 1, 0);
    assert_int_equal(hda_isotp_send(&t, isotp_msg3, isotp_msg3_len, 10), HDA_OK);
    assert_int_equal(hda_isotp_send(&t, isotp_msg3, isotp_msg3_len, 10), HDA_ERR_STATE);
    assert_int_equal(hda_isotp_poll(&t, 1010), HDA_ERR_TIMEOUT);
    assert_false(hda_isotp_tx_busy(&t));
    assert_int_equal(hda_isotp_send(&t, isotp_msg3, isotp_msg3_len, 2000), HDA_OK);
    f = mkframe(0x6A0, ovfl, 3, 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 2001), HDA_ERR_OVERFLOW);
    assert_false(hda_isotp_tx_busy(&t));
}

static void test_rx_overflow_sends_fc_overflow(void **state)
{
    hda_isotp_t t;
    hda_can_frame_t f;
    hda_isotp_cfg_t c;
    uint8_t small[100];
    (void)state;
    memset(&c, 0, sizeof c);
    c.rx_id = 0x6A0;
    c.tx_id = 0x6A8;
    c.fd = 1;
    c.frame_len = 64;
    c.timeout_ms = 1000;
    assert_int_equal(hda_isotp_init(&t, &c, small, sizeof small, txb, sizeof txb, capture, NULL), HDA_OK);
    n_sent = 0;
    f = mkframe(0x6A0, isotp_frames3, isotp_flen3[0], 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0), HDA_ERR_OVERFLOW);
    assert_int_equal(n_sent, 1);
    assert_int_equal(sent[0].data[0], 0x32);
}

static void test_block_size(void **state)
{
    hda_isotp_t t;
    hda_can_frame_t f;
    const uint8_t fc_bs2[3] = { 0x30, 2, 0 };
    (void)state;
    /* as sender: peer grants BS 2 -> FF, 2 CF, wait, next FC, 1 CF */
    setup_tp(&t, 1, 0);
    assert_int_equal(hda_isotp_send(&t, isotp_msg3, isotp_msg3_len, 0), HDA_OK);
    f = mkframe(0x6A0, fc_bs2, 3, 1);
    assert_int_equal(hda_isotp_on_frame(&t, &f, 0), 0);
    assert_int_equal(hda_isotp_poll(&t, 0), HDA_OK);
    assert_int_equal(n_sent, 3);
    assert_true(hda_isotp_tx_busy(&t));
    assert_int_equal(hda_isotp_on_frame(&t, &f, 1), 0);
    assert_int_equal(hda_isotp_poll(&t, 1), HDA_OK);
    assert_int_equal(n_sent, 4);
    assert_false(hda_isotp_tx_busy(&t));
    /* as receiver with BS 1: an FC after every CF but the last */
    setup_tp(&t, 1, 1);
    {
        const uint8_t *fp = isotp_frames3;
        int i, rc = 0;
        for (i = 0; i < ISOTP_V3_NFRAMES; i++) {
            f = mkframe(0x6A0, fp, isotp_flen3[i], 1);
            fp += isotp_flen3[i];
            rc = hda_isotp_on_frame(&t, &f, 0);
        }
        assert_int_equal(rc, 1);
        assert_int_equal(n_sent, 3); /* after FF, CF1, CF2 */
    }
}

static void test_bad_config(void **state)
{
    hda_isotp_t t;
    hda_isotp_cfg_t c;
    (void)state;
    memset(&c, 0, sizeof c);
    c.rx_id = 1;
    c.tx_id = 2;
    c.frame_len = 64;
    c.timeout_ms = 10;
    assert_int_equal(hda_isotp_init(&t, &c, rxb, sizeof rxb, txb, sizeof txb, capture, NULL), HDA_ERR_RANGE);
    c.fd = 1;
    c.frame_len = 13;
    assert_int_equal(hda_isotp_init(&t, &c, rxb, sizeof rxb, txb, sizeof txb, capture, NULL), HDA_ERR_RANGE);
    assert_int_equal(hda_isotp_init(&t, &c, NULL, 0, txb, sizeof txb, capture, NULL), HDA_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_segment_vectors),  cmocka_unit_test(test_reassemble_vectors),
        cmocka_unit_test(test_wrong_sn_then_recover), cmocka_unit_test(test_rx_timeout),
        cmocka_unit_test(test_tx_timeout_and_overflow_fc), cmocka_unit_test(test_rx_overflow_sends_fc_overflow),
        cmocka_unit_test(test_block_size),       cmocka_unit_test(test_bad_config),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
