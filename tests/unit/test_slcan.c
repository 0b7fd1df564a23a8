/* SLCAN lines: shared vectors (python-can's format), decoder state machine. */
#include <stdio.h>

#include "hda_test.h"
#include "hda/hda_status.h"
#include "link/slcan.h"
#include "../vectors/link_vectors.h"

static void hex_to_bytes(const char *h, uint8_t *out, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        unsigned v = 0;
        sscanf(h + 2 * i, "%2x", &v);
        out[i] = (uint8_t)v;
    }
}

static void test_encode_vectors(void **state)
{
    int i;
    (void)state;
    for (i = 0; i < N_SLCAN_V; i++) {
        hda_can_frame_t f;
        char line[HDA_SLCAN_MAX_LINE + 1];
        size_t n = 0;
        memset(&f, 0, sizeof f);
        f.id = slcan_vec[i].id;
        f.ext = slcan_vec[i].ext;
        f.fd = slcan_vec[i].fd;
        f.brs = slcan_vec[i].brs;
        f.len = slcan_vec[i].len;
        hex_to_bytes(slcan_vec[i].data_hex, f.data, f.len);
        assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &n), HDA_OK);
        assert_int_equal(n, strlen(slcan_vec[i].line));
        assert_memory_equal(line, slcan_vec[i].line, n);
    }
}

static void test_decoder_vectors(void **state)
{
    hda_slcan_dec_t d;
    int i;
    (void)state;
    hda_slcan_dec_init(&d);
    for (i = 0; i < N_SLCAN_V; i++) {
        const char *s = slcan_vec[i].line;
        hda_can_frame_t f;
        uint8_t want[64];
        size_t k;
        int rc = 0;
        for (k = 0; s[k] != '\0'; k++) {
            rc = hda_slcan_dec_byte(&d, (uint8_t)s[k], &f);
        }
        assert_int_equal(rc, 1);
        assert_int_equal(f.id, slcan_vec[i].id);
        assert_int_equal(f.ext, slcan_vec[i].ext);
        assert_int_equal(f.fd, slcan_vec[i].fd);
        assert_int_equal(f.brs, slcan_vec[i].brs);
        assert_int_equal(f.len, slcan_vec[i].len);
        hex_to_bytes(slcan_vec[i].data_hex, want, f.len);
        if (f.len > 0) {
            assert_memory_equal(f.data, want, f.len);
        }
    }
    assert_int_equal(d.frames, N_SLCAN_V);
}

static int feed(hda_slcan_dec_t *d, const char *s, hda_can_frame_t *f)
{
    int rc = 0;
    while (*s != '\0') {
        rc = hda_slcan_dec_byte(d, (uint8_t)*s++, f);
    }
    return rc;
}

static void test_commands_and_errors(void **state)
{
    hda_slcan_dec_t d;
    hda_can_frame_t f;
    int k;
    (void)state;
    hda_slcan_dec_init(&d);
    assert_int_equal(feed(&d, "S8\r", &f), 2);
    assert_string_equal(d.line, "S8");
    assert_int_equal(feed(&d, "O\r", &f), 2);
    assert_int_equal(feed(&d, "t12339AABB\r", &f), HDA_ERR_FRAMING); /* dlc 9 classic */
    assert_int_equal(feed(&d, "t1232AA\r", &f), HDA_ERR_FRAMING);    /* short data */
    assert_int_equal(feed(&d, "d123FXX\r", &f), HDA_ERR_FRAMING);    /* bad hex / length */
    assert_int_equal(feed(&d, "t12\r", &f), HDA_ERR_FRAMING);
    /* an overlong line is dropped at its CR, the next line decodes */
    for (k = 0; k < 300; k++) {
        assert_int_equal(hda_slcan_dec_byte(&d, 'A', &f), 0);
    }
    assert_int_equal(hda_slcan_dec_byte(&d, '\r', &f), HDA_ERR_FRAMING);
    assert_int_equal(feed(&d, "t6A0201ff\r", &f), 1);
    assert_int_equal(f.id, 0x6A0);
    assert_int_equal(f.len, 2);
    assert_int_equal(f.data[1], 0xFF);
    assert_int_equal(feed(&d, "r1233\r", &f), 1);
    assert_int_equal(f.rtr, 1);
    assert_int_equal(d.err_lines, 5);
}

/* Regression (issue 8, clang-tidy narrowing fix): the command letter of every frame kind,
 * encoded then decoded back to the same kind. */
static void test_every_command_letter(void **state)
{
    static const struct { uint8_t ext, fd, brs, rtr; char c; } k[] = {
        { 0, 0, 0, 0, 't' }, { 1, 0, 0, 0, 'T' }, { 0, 0, 0, 1, 'r' }, { 1, 0, 0, 1, 'R' },
        { 0, 1, 0, 0, 'd' }, { 1, 1, 0, 0, 'D' }, { 0, 1, 1, 0, 'b' }, { 1, 1, 1, 0, 'B' },
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof k / sizeof k[0]; i++) {
        hda_can_frame_t f, g;
        char line[HDA_SLCAN_MAX_LINE + 1];
        size_t n = 0;
        memset(&f, 0, sizeof f);
        f.id = 0x12u;
        f.ext = k[i].ext;
        f.fd = k[i].fd;
        f.brs = k[i].brs;
        f.rtr = k[i].rtr;
        f.len = 2;
        f.data[0] = 0xAB;
        assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &n), HDA_OK);
        assert_int_equal(line[0], k[i].c);
        memset(&g, 0, sizeof g);
        assert_int_equal(hda_slcan_decode_line(line, n - 1u, &g), 1);
        assert_int_equal(g.ext, f.ext);
        assert_int_equal(g.fd, f.fd);
        assert_int_equal(g.brs, f.brs);
        assert_int_equal(g.rtr, f.rtr);
        assert_int_equal(g.len, 2);
    }
}

static void test_encode_limits(void **state)
{
    hda_can_frame_t f;
    char line[200];
    size_t n;
    (void)state;
    memset(&f, 0, sizeof f);
    f.id = 0x800;
    assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &n), HDA_ERR_RANGE);
    f.id = 0x100;
    f.fd = 1;
    f.len = 13; /* not an FD length */
    assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &n), HDA_ERR_RANGE);
    f.len = 64;
    assert_int_equal(hda_slcan_encode(&f, line, 100, &n), HDA_ERR_OVERFLOW);
    assert_int_equal(hda_slcan_encode(&f, line, sizeof line, &n), HDA_OK);
    assert_int_equal(n, 1 + 3 + 1 + 128 + 1);
    assert_int_equal(line[4], 'F');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_vectors),
        cmocka_unit_test(test_decoder_vectors),
        cmocka_unit_test(test_commands_and_errors),
        cmocka_unit_test(test_encode_limits),
        cmocka_unit_test(test_every_command_letter),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
