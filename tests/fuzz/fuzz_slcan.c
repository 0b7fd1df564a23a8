/* SLCAN: the incremental line decoder on arbitrary bytes; every decoded frame
 * re-encodes to a line that decodes to the same frame; decode_line on the
 * whole input. */
#include "fuzz.h"
#include "hda/hda_status.h"
#include "link/can.h"
#include "link/slcan.h"

static void roundtrip(const hda_can_frame_t *f)
{
    char line[HDA_SLCAN_MAX_LINE + 1u];
    size_t n = 0;
    hda_can_frame_t g;
    int rc = hda_slcan_encode(f, line, sizeof line, &n);
    FZ_CHECK(rc == HDA_OK && n >= 2u && n <= HDA_SLCAN_MAX_LINE + 1u && line[n - 1u] == '\r');
    memset(&g, 0, sizeof g);
    rc = hda_slcan_decode_line(line, n - 1u, &g);
    FZ_CHECK(rc == 1);
    FZ_CHECK(g.id == f->id && g.len == f->len && g.ext == f->ext && g.fd == f->fd && g.brs == f->brs &&
             g.rtr == f->rtr);
    FZ_CHECK(f->rtr || memcmp(g.data, f->data, f->len) == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    hda_slcan_dec_t d;
    hda_can_frame_t f;
    size_t i;
    int rc;
    char *line = malloc(size + 1u);
    FZ_CHECK(line != NULL);
    if (size > 0u) {
        memcpy(line, data, size);
    }
    memset(&f, 0, sizeof f);
    rc = hda_slcan_decode_line(line, size, &f);
    FZ_CHECK(rc == 1 || rc == 2 || rc == HDA_ERR_FRAMING);
    if (rc == 1) {
        FZ_CHECK(f.len <= HDA_CAN_MAX_DATA);
        roundtrip(&f);
    }
    free(line);

    hda_slcan_dec_init(&d);
    for (i = 0; i < size; i++) {
        memset(&f, 0, sizeof f);
        rc = hda_slcan_dec_byte(&d, data[i], &f);
        FZ_CHECK(rc == 0 || rc == 1 || rc == 2 || rc == HDA_ERR_FRAMING);
        FZ_CHECK(d.len <= HDA_SLCAN_MAX_LINE);
        if (rc == 1) {
            FZ_CHECK(f.len <= HDA_CAN_MAX_DATA && (f.fd || f.len <= 8u));
            FZ_CHECK(f.ext ? f.id <= HDA_CAN_EFF_MASK : f.id <= HDA_CAN_SFF_MASK);
            roundtrip(&f);
        } else if (rc == 2) {
            FZ_CHECK(strlen(d.line) <= HDA_SLCAN_MAX_LINE);
        }
    }
    return 0;
}
