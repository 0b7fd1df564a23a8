/* ISO-TP: a receiver (and a sender waiting for flow control) fed arbitrary
 * CAN frames with arbitrary time steps.
 *   byte 0: bit 0 FD, bits 1-2 frame length choice, bit 3 29-bit ids, bits 4-7 block size
 *   byte 1: receive buffer capacity / 16 (+1); byte 2: transfer to send at start (x 37 bytes)
 *   then records: [flags] [dt ms] [len code] [data...]
 *     flags bit 0 ext, 1 rtr, 2 fd, 3 use the other id, 4 poll, 5 start a send */
#include "fuzz.h"
#include "hda/hda_status.h"
#include "link/can.h"
#include "link/isotp.h"

static uint32_t sent;

static int on_send(void *user, const hda_can_frame_t *f)
{
    const hda_isotp_t *t = user;
    FZ_CHECK(f->len <= HDA_CAN_MAX_DATA);
    FZ_CHECK(t->cfg.fd ? hda_can_fd_round(f->len) == f->len : f->len == 8u);
    FZ_CHECK(f->id == t->cfg.tx_id);
    sent++;
    return (sent % 97u == 0u) ? -1 : 0; /* an occasional send error */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint8_t fd_lens[4] = { 8u, 12u, 32u, 64u };
    static uint8_t txsrc[4096];
    hda_isotp_t t;
    hda_isotp_cfg_t c;
    fz_t z;
    uint8_t b0, *rx, *tx;
    size_t rx_cap, tx_cap = 4096u, i;
    uint32_t now = 0xFFFFF000u; /* wraps during the run */
    int rc;
    fz_init(&z, data, size);
    b0 = fz_u8(&z);
    memset(&c, 0, sizeof c);
    c.fd = (uint8_t)(b0 & 1u);
    c.frame_len = c.fd ? fd_lens[(b0 >> 1) & 3u] : 8u;
    c.ext = (uint8_t)((b0 >> 3) & 1u);
    c.rx_id = c.ext ? 0x18DA00F1u : 0x6A0u;
    c.tx_id = c.ext ? 0x18DAF100u : 0x6A8u;
    c.brs = c.fd;
    c.block_size = (uint8_t)(b0 >> 4);
    c.st_min = 0;
    c.timeout_ms = 50;
    rx_cap = (size_t)fz_u8(&z) * 16u + 1u;
    rx = malloc(rx_cap);
    tx = malloc(tx_cap);
    FZ_CHECK(rx != NULL && tx != NULL);
    for (i = 0; i < sizeof txsrc; i++) {
        txsrc[i] = (uint8_t)(i * 7u);
    }
    sent = 0;
    rc = hda_isotp_init(&t, &c, rx, rx_cap, tx, tx_cap, on_send, &t);
    FZ_CHECK(rc == HDA_OK);
    {
        size_t n0 = (size_t)fz_u8(&z) * 37u % tx_cap;
        if (n0 > 0u) {
            (void)hda_isotp_send(&t, txsrc, n0, now);
        }
    }
    while (fz_left(&z) > 0u) {
        hda_can_frame_t f;
        uint8_t fl = fz_u8(&z);
        uint8_t dt = fz_u8(&z);
        uint8_t lc = fz_u8(&z);
        size_t n;
        const uint8_t *p;
        memset(&f, 0, sizeof f);
        f.ext = (uint8_t)(fl & 1u);
        f.rtr = (uint8_t)((fl >> 1) & 1u);
        f.fd = (uint8_t)((fl >> 2) & 1u);
        f.id = ((fl >> 3) & 1u) ? c.tx_id : c.rx_id;
        f.len = hda_can_dlc_to_len((uint8_t)(lc & 15u), f.fd);
        n = f.len;
        p = fz_bytes(&z, &n);
        memcpy(f.data, p, n);
        now += (uint32_t)dt;
        rc = hda_isotp_on_frame(&t, &f, now);
        FZ_CHECK(rc == 0 || rc == 1 || rc == HDA_ERR_SEQUENCE || rc == HDA_ERR_FRAMING || rc == HDA_ERR_OVERFLOW ||
                 rc == HDA_ERR_TIMEOUT);
        if (rc == 1) {
            FZ_CHECK(t.rx_len <= rx_cap && t.rx_len > 0u);
            FZ_CHECK(!hda_isotp_rx_busy(&t));
        }
        FZ_CHECK(t.rx_got <= t.rx_cap);
        if (hda_isotp_rx_busy(&t)) {
            FZ_CHECK(t.rx_len <= rx_cap && t.rx_got < t.rx_len);
        }
        if (fl & 0x10u) {
            rc = hda_isotp_poll(&t, now);
            FZ_CHECK(rc == HDA_OK || rc == HDA_ERR_TIMEOUT);
        }
        if ((fl & 0x20u) && !hda_isotp_tx_busy(&t)) {
            size_t ns = ((size_t)lc * 131u) % tx_cap;
            rc = hda_isotp_send(&t, txsrc, ns, now);
            FZ_CHECK(rc == HDA_OK || rc == HDA_ERR_LENGTH || rc == HDA_ERR_IO);
        }
        FZ_CHECK(t.tx_off <= t.tx_len || t.tx_state == HDA_ISOTP_TX_IDLE);
    }
    /* everything ends within the timeouts */
    now += 1000u;
    (void)hda_isotp_poll(&t, now);
    (void)hda_isotp_poll(&t, now + 1000u);
    FZ_CHECK(!hda_isotp_rx_busy(&t));
    free(rx);
    free(tx);
    return 0;
}
