/* CRC-16/CCITT-FALSE and CRC-32C: check values and shared vectors. */
#include "hda_test.h"
#include "link/crc.h"
#include "../vectors/link_vectors.h"

static void test_check_values(void **state)
{
    (void)state;
    assert_int_equal(hda_crc16((const uint8_t *)"123456789", 9), 0x29B1);
    assert_int_equal(hda_crc32c((const uint8_t *)"123456789", 9), 0xE3069283u);
    assert_int_equal(CRC_V0_CRC16, 0x29B1);
    assert_int_equal(CRC_V0_CRC32C, 0xE3069283u);
}

static void test_vectors(void **state)
{
    (void)state;
    assert_int_equal(hda_crc16(crc_v1, crc_v1_len), CRC_V1_CRC16);
    assert_int_equal(hda_crc32c(crc_v1, crc_v1_len), CRC_V1_CRC32C);
}

static void test_incremental(void **state)
{
    uint32_t c = HDA_CRC32C_INIT;
    uint16_t c16 = HDA_CRC16_INIT;
    size_t i;
    (void)state;
    for (i = 0; i < crc_v1_len; i += 37) {
        size_t n = (crc_v1_len - i < 37) ? crc_v1_len - i : 37;
        c = hda_crc32c_update(c, crc_v1 + i, n);
        c16 = hda_crc16_update(c16, crc_v1 + i, n);
    }
    assert_int_equal(hda_crc32c_final(c), CRC_V1_CRC32C);
    assert_int_equal(c16, CRC_V1_CRC16);
}

static void test_empty_and_null(void **state)
{
    (void)state;
    assert_int_equal(hda_crc32c(NULL, 5), 0u);
    assert_int_equal(hda_crc16(NULL, 5), 0xFFFF);
    assert_int_equal(hda_crc32c((const uint8_t *)"", 0), 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check_values),
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_incremental),
        cmocka_unit_test(test_empty_and_null),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
