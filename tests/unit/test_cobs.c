/* COBS: shared vectors, streaming decoder, resynchronisation and limits. */
#include "hda_test.h"
#include "hda/hda_status.h"
#include "link/cobs.h"
#include "../vectors/link_vectors.h"

static uint8_t enc[2048], dec[2048];

static void test_encode_vectors(void **state)
{
    int i;
    (void)state;
    for (i = 0; i < N_COBS_V; i++) {
        size_t n = 0;
        assert_int_equal(hda_cobs_encode(cobs_data[i], cobs_data_len[i], enc, sizeof enc, &n), HDA_OK);
        assert_int_equal(n, cobs_enc_len[i]);
        assert_memory_equal(enc, cobs_enc[i], n);
        assert_int_equal(hda_cobs_decode(cobs_enc[i], cobs_enc_len[i], dec, sizeof dec, &n), HDA_OK);
        assert_int_equal(n, cobs_data_len[i]);
        if (n > 0) {
            assert_memory_equal(dec, cobs_data[i], n);
        }
    }
}

static void test_stream_decoder(void **state)
{
    hda_cobs_dec_t d;
    int i;
    size_t k;
    (void)state;
    hda_cobs_dec_init(&d, dec, sizeof dec);
    for (i = 0; i < N_COBS_V; i++) {
        int rc = 0;
        for (k = 0; k < cobs_enc_len[i]; k++) {
            assert_int_equal(hda_cobs_dec_byte(&d, cobs_enc[i][k]), 0);
        }
        rc = hda_cobs_dec_byte(&d, 0);
        assert_int_equal(rc, 1);
        assert_int_equal(d.len, cobs_data_len[i]);
        if (d.len > 0) {
            assert_memory_equal(d.buf, cobs_data[i], d.len);
        }
        assert_int_equal(hda_cobs_dec_byte(&d, 0), 0); /* empty frame ignored */
    }
    assert_int_equal(d.frames, N_COBS_V);
    assert_int_equal(d.empty, N_COBS_V);
}

static void test_resync_after_truncation(void **state)
{
    hda_cobs_dec_t d;
    size_t k;
    const uint8_t bad[] = { 0x05, 0x11, 0x22 }; /* block promises 4 bytes, delimiter after 2 */
    (void)state;
    hda_cobs_dec_init(&d, dec, sizeof dec);
    for (k = 0; k < sizeof bad; k++) {
        assert_int_equal(hda_cobs_dec_byte(&d, bad[k]), 0);
    }
    assert_int_equal(hda_cobs_dec_byte(&d, 0), HDA_ERR_FRAMING);
    assert_int_equal(d.err_framing, 1);
    for (k = 0; k < cobs_e3_len; k++) {
        assert_int_equal(hda_cobs_dec_byte(&d, cobs_e3[k]), 0);
    }
    assert_int_equal(hda_cobs_dec_byte(&d, 0), 1);
    assert_int_equal(d.len, cobs_d3_len);
    assert_memory_equal(d.buf, cobs_d3, d.len);
}

static void test_overflow(void **state)
{
    hda_cobs_dec_t d;
    uint8_t small[4];
    size_t k;
    int errs = 0;
    (void)state;
    hda_cobs_dec_init(&d, small, sizeof small);
    for (k = 0; k < cobs_e4_len; k++) {
        if (hda_cobs_dec_byte(&d, cobs_e4[k]) == HDA_ERR_OVERFLOW) {
            errs++;
        }
    }
    assert_int_equal(errs, 1);
    assert_int_equal(hda_cobs_dec_byte(&d, 0), 0); /* already reported */
    assert_int_equal(d.err_overflow, 1);
    /* the next small frame decodes */
    assert_int_equal(hda_cobs_dec_byte(&d, 0x02), 0);
    assert_int_equal(hda_cobs_dec_byte(&d, 0x41), 0);
    assert_int_equal(hda_cobs_dec_byte(&d, 0x00), 1);
    assert_int_equal(d.len, 1);
    assert_int_equal(d.buf[0], 0x41);
}

static void test_encode_limits(void **state)
{
    size_t n;
    (void)state;
    assert_int_equal(hda_cobs_encode(cobs_d4, cobs_d4_len, enc, cobs_d4_len, &n), HDA_ERR_OVERFLOW);
    assert_int_equal(hda_cobs_encode(NULL, 3, enc, sizeof enc, &n), HDA_ERR_NULL);
    assert_int_equal(hda_cobs_decode(cobs_e4, cobs_e4_len, dec, 10, &n), HDA_ERR_OVERFLOW);
    assert_int_equal(hda_cobs_decode((const uint8_t *)"\x03\x01\x00", 3, dec, sizeof dec, &n), HDA_ERR_FRAMING);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_vectors),          cmocka_unit_test(test_stream_decoder),
        cmocka_unit_test(test_resync_after_truncation), cmocka_unit_test(test_overflow),
        cmocka_unit_test(test_encode_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
