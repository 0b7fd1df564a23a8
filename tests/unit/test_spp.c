/* CCSDS space packet: shared vectors, every rejection reason. */
#include "hda_test.h"
#include "hda/hda_status.h"
#include "link/spp.h"
#include "link/crc.h"
#include "../vectors/link_vectors.h"

static uint8_t buf[HDA_SPP_MAX_PACKET + 16];

static void test_encode_vectors(void **state)
{
    size_t n = 0;
    (void)state;
    assert_int_equal(hda_spp_encode(SPP_V0_TYPE, SPP_V0_APID, SPP_V0_SEQ, NULL, 0, buf, sizeof buf, &n), HDA_OK);
    assert_int_equal(n, spp_pkt0_len);
    assert_memory_equal(buf, spp_pkt0, n);
    assert_int_equal(hda_spp_encode(SPP_V1_TYPE, SPP_V1_APID, SPP_V1_SEQ, spp_body1, spp_body1_len, buf, sizeof buf, &n),
                     HDA_OK);
    assert_int_equal(n, spp_pkt1_len);
    assert_memory_equal(buf, spp_pkt1, n);
}

static void test_decode_vectors(void **state)
{
    hda_spp_hdr_t h;
    const uint8_t *body;
    size_t blen;
    (void)state;
    assert_int_equal(hda_spp_decode(spp_pkt1, spp_pkt1_len, &h, &body, &blen), HDA_OK);
    assert_int_equal(h.apid, SPP_V1_APID);
    assert_int_equal(h.type, SPP_V1_TYPE);
    assert_int_equal(h.seq_count, SPP_V1_SEQ);
    assert_int_equal(h.seq_flags, 3);
    assert_int_equal(blen, spp_body1_len);
    assert_memory_equal(body, spp_body1, blen);
    assert_int_equal(hda_spp_decode(spp_pkt0, spp_pkt0_len, &h, &body, &blen), HDA_OK);
    assert_int_equal(blen, 0);
    assert_int_equal(h.data_len, 4);
}

static void test_rejections(void **state)
{
    hda_spp_hdr_t h;
    const uint8_t *body;
    size_t blen, n = spp_pkt1_len;
    (void)state;
    memcpy(buf, spp_pkt1, n);
    assert_int_equal(hda_spp_decode(buf, n - 1, &h, &body, &blen), HDA_ERR_LENGTH); /* truncated */
    assert_int_equal(hda_spp_decode(buf, 3, &h, &body, &blen), HDA_ERR_LENGTH);
    buf[8] ^= 0x01; /* corrupted body byte */
    assert_int_equal(hda_spp_decode(buf, n, &h, &body, &blen), HDA_ERR_CRC);
    buf[8] ^= 0x01;
    buf[n - 1] ^= 0x80; /* wrong CRC */
    assert_int_equal(hda_spp_decode(buf, n, &h, &body, &blen), HDA_ERR_CRC);
    buf[n - 1] ^= 0x80;
    buf[4] = 0xFF; /* oversize length field */
    assert_int_equal(hda_spp_decode(buf, n, &h, &body, &blen), HDA_ERR_LENGTH);
    assert_int_equal(h.data_len, 0xFF00u + spp_pkt1[5] + 1u);
}

static void test_version_and_flags(void **state)
{
    hda_spp_hdr_t h;
    const uint8_t *body;
    size_t n = 0, blen;
    uint8_t body4[4] = { 1, 2, 3, 4 };
    (void)state;
    assert_int_equal(hda_spp_encode(1, 0x100, 1, body4, 4, buf, sizeof buf, &n), HDA_OK);
    buf[0] |= 0x20; /* version 1, CRC recomputed below */
    {
        uint32_t crc;
        crc = hda_crc32c(buf, n - 4);
        buf[n - 4] = (uint8_t)(crc >> 24);
        buf[n - 3] = (uint8_t)(crc >> 16);
        buf[n - 2] = (uint8_t)(crc >> 8);
        buf[n - 1] = (uint8_t)crc;
    }
    assert_int_equal(hda_spp_decode(buf, n, &h, &body, &blen), HDA_ERR_VERSION);
}

static void test_encode_limits(void **state)
{
    static uint8_t big[HDA_SPP_MAX_BODY + 1];
    size_t n = 0;
    (void)state;
    assert_int_equal(hda_spp_encode(1, 0x800, 0, NULL, 0, buf, sizeof buf, &n), HDA_ERR_RANGE);
    assert_int_equal(hda_spp_encode(1, 0x100, 16384, NULL, 0, buf, sizeof buf, &n), HDA_ERR_RANGE);
    assert_int_equal(hda_spp_encode(1, 0x100, 0, big, sizeof big, buf, sizeof buf, &n), HDA_ERR_LENGTH);
    assert_int_equal(hda_spp_encode(1, 0x100, 0, big, HDA_SPP_MAX_BODY, buf, sizeof buf, &n), HDA_OK);
    assert_int_equal(n, HDA_SPP_MAX_PACKET);
    assert_int_equal(buf[4], 0xFF);
    assert_int_equal(buf[5], 0xFF);
    assert_int_equal(hda_spp_encode(1, 0x100, 0, big, 10, buf, 19, &n), HDA_ERR_OVERFLOW);
    assert_int_equal(hda_spp_encode(1, 0x100, 0, NULL, 0, NULL, 0, &n), HDA_ERR_NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_vectors), cmocka_unit_test(test_decode_vectors),
        cmocka_unit_test(test_rejections),     cmocka_unit_test(test_version_and_flags),
        cmocka_unit_test(test_encode_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
